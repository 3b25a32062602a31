"""jaxrotor: differentiable rotor / ball-bearing / squeeze-film-damper simulation in JAX.

The system of Zhang et al., "Dynamic Analysis of a Rotor-Bearing-SFD System with the Bearing Inner
Race Defect": a Jeffcott rotor on two ball bearings, a localized defect (the paper's on the inner
race of bearing B; outer-race and ball defects on either bearing too), and an optional
short-bearing squeeze-film damper under bearing A or B. Beyond it: machines assembled from
components (:mod:`jaxrotor.model.machine`) and the diagnosis of recorded vibration
(:mod:`jaxrotor.measurement.diagnosis`). SI units throughout.

The packages, from the bottom up (each imports only those below it; ``tests/test_layout.py``):
:mod:`~jaxrotor.model` (components, assembly, dynamics), :mod:`~jaxrotor.lines` (line
estimation), :mod:`~jaxrotor.runs` (simulate, sweeps, run-ups, the jump, clusters),
:mod:`~jaxrotor.linear` (modes, Campbell, Bode, API 684, settling), :mod:`~jaxrotor.gradients`
(sensitivities, design, identification, uncertainty), :mod:`~jaxrotor.measurement` (records,
diagnosis), :mod:`~jaxrotor.study` (the paper reproduced) and :mod:`~jaxrotor.cli`; beside them
the modules :mod:`~jaxrotor.errors`, :mod:`~jaxrotor.files`, :mod:`~jaxrotor.runtime` and
:mod:`~jaxrotor.paper` (ground floor), :mod:`~jaxrotor.plots` and :mod:`~jaxrotor.explorer`.
The public names below are exported here and nowhere else.

Importing jaxrotor changes no global state: no JAX option, no environment variable. Call
:func:`jaxrotor.runtime.setup` first (float64 and one XLA:CPU kernel per time-stepping loop; the
``jaxrotor`` command, the tests and the notebooks do), see :mod:`jaxrotor.runtime`.
"""

import importlib
from typing import TYPE_CHECKING

from ._lazy import exports

# The public names are the imports of the TYPE_CHECKING block below, the one list of them: type
# checkers and editors read it as written, and at run time each name is imported on first use
# (PEP 562), so that `import jaxrotor` and the command's --help, --version and argument errors do
# not import JAX (3 s). {name: its module relative to the package; "" for a package or module}
_EXPORTS = exports(__file__)


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'jaxrotor' has no attribute {name!r}")
    module = importlib.import_module(f".{_EXPORTS[name] or name}", __name__)
    value = module if not _EXPORTS[name] else getattr(module, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})


if TYPE_CHECKING:  # the public API (read by `exports` at run time)
    from . import (
        cli,
        errors,
        explorer,
        files,
        gradients,
        linear,
        lines,
        measurement,
        model,
        paper,
        plots,
        runs,
        runtime,
        study,
    )
    from .errors import (
        CallError,
        InvalidStart,
        JaxrotorError,
        MissingExtra,
        ParameterError,
        RecordError,
        SimulationDiverged,
    )
    from .gradients.design import design
    from .gradients.sensitivity import FaultLineObjective, make_objective, sensitivities
    from .model.bearing import characteristic_frequencies, contact_law
    from .model.damper import squeeze_film_force
    from .model.machine import Machine, MachineModel, static_equilibrium
    from .model.machines import centre_damper
    from .model.params import (
        BearingParams,
        DamperParams,
        DefectParams,
        RotorParams,
        SystemParams,
        all_defects,
        describe,
        get,
        healthy,
        leaf_paths,
        paper_parameters,
        replace,
        validate,
    )
    from .runs.simulate import (
        CHANNEL_UNITS,
        PlausibilityWarning,
        Protocol,
        SimulationResult,
        build_model,
        check_resolution,
        make_protocol,
        simulate,
    )
    from .runs.sweeps import sweep

__version__ = "0.1.0"

__all__ = sorted(_EXPORTS)  # pyright: ignore[reportUnsupportedDunderAll]
