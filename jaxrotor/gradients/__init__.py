"""What derivatives give: sensitivities of line amplitudes to any parameter
(:mod:`.sensitivity`), the damper designed by gradients with optax (:mod:`.design`), parameters
identified from measured lines (:mod:`.identify`) and uncertainty propagated to the lines
(:mod:`.uncertainty`)."""

from jaxrotor._lazy import submodules

__getattr__ = submodules(__name__)
