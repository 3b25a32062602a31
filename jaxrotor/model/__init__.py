"""The model: what a machine is and the forces it feels (SI units throughout).

Components, each answering its own questions: the shaft (:mod:`.shaft`), ball bearings with
Hertz contact, clearance, cage kinematics, centrifugal load and the EHL film
(:mod:`.contact`, :mod:`.raceways`, :mod:`.bearing`), defect kinds (:mod:`.defects`), the
squeeze-film damper (:mod:`.damper`), the catalogue of deep-groove bearings (:mod:`.catalogue`)
and the elements of a machine (:mod:`.components`). Assembly: :mod:`.machine` (the
:class:`~jaxrotor.model.machine.Machine`, its vector field, equilibrium and linearisation),
built by :mod:`.machines` (the paper's rig, the jump rig, ...) or read from a file
(:mod:`.machine_file`). Dynamics: :mod:`.integrate` (RK4 as a ``lax.scan``) and :mod:`.eigen`
(the modes of a linear system). The paper's parameters as a PyTree: :mod:`.params`; the named
choices: :mod:`.choices`.

Nothing here imports a run, an analysis or the command line."""

from jaxrotor._lazy import submodules

__getattr__ = submodules(__name__)
