"""jaxrotor: differentiable rotor / ball-bearing / squeeze-film-damper simulation in JAX.

The system of Zhang et al., "Dynamic Analysis of a Rotor-Bearing-SFD System with the Bearing Inner
Race Defect": a Jeffcott rotor on two ball bearings, a localized defect (the paper's on the inner
race of bearing B; outer-race and ball defects on either bearing too), and an optional
short-bearing squeeze-film damper under bearing A or B. Beyond it: machines assembled from
components (:mod:`jaxrotor.machine`) and the diagnosis of recorded vibration
(:mod:`jaxrotor.diagnosis`). SI units throughout.

Importing jaxrotor changes no global state: no JAX option, no environment variable. Call
:func:`jaxrotor.runtime.setup` first (float64 and one XLA:CPU kernel per time-stepping loop; the
``jaxrotor`` command, the tests and the notebooks do), see :mod:`jaxrotor.runtime`.
"""

import importlib
import sys
import types
from typing import TYPE_CHECKING

# Names are imported on first use (PEP 562), so that `import jaxrotor` and the command's --help,
# --version and argument errors do not import JAX (3 s): {name: the module that defines it}.
_EXPORTS = {
    "characteristic_frequencies": "bearing",
    "contact_law": "bearing",
    "squeeze_film_force": "damper",
    "design": "design_loop",
    **dict.fromkeys(
        (
            "BearingParams",
            "DamperParams",
            "DefectParams",
            "ParameterError",
            "RotorParams",
            "SystemParams",
            "all_defects",
            "describe",
            "get",
            "healthy",
            "leaf_paths",
            "paper_parameters",
            "replace",
            "validate",
        ),
        "params",
    ),
    "SimulationDiverged": "errors",
    **dict.fromkeys(("Machine", "MachineModel", "static_equilibrium"), "machine"),
    **dict.fromkeys(("centre_damper",), "machines"),
    **dict.fromkeys(("FaultLineObjective", "make_objective", "sensitivities"), "sensitivity"),
    **dict.fromkeys(
        (
            "CHANNEL_UNITS",
            "PlausibilityWarning",
            "Protocol",
            "SimulationResult",
            "build_model",
            "check_resolution",
            "make_protocol",
            "simulate",
        ),
        "simulate",
    ),
    "sweep": "sweeps",
    **dict.fromkeys(
        ("JaxrotorError", "CallError", "InvalidStart", "MissingExtra", "RecordError"), "errors"
    ),
}


class _Package(types.ModuleType):
    """The package's module type: a submodule named like an export (``simulate``) leaves the
    export its name, as an eager ``from .simulate import simulate`` would."""

    def __setattr__(self, name: str, value) -> None:
        if name in _EXPORTS and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    else:  # a submodule: jaxrotor.machine, jaxrotor.study, ...
        try:
            value = importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as err:
            if err.name != f"{__name__}.{name}":
                raise
            raise AttributeError(f"module 'jaxrotor' has no attribute {name!r}") from None
    globals()[name] = value
    return value


if TYPE_CHECKING:  # what the names are, for type checkers and editors
    from . import analysis, bearing, damper, integrate, machine, machines, plots, runtime
    from .bearing import characteristic_frequencies, contact_law
    from .damper import squeeze_film_force
    from .design_loop import design
    from .errors import (
        CallError,
        InvalidStart,
        JaxrotorError,
        MissingExtra,
        RecordError,
        SimulationDiverged,
    )
    from .machine import Machine, MachineModel, static_equilibrium
    from .machines import centre_damper
    from .params import (
        BearingParams,
        DamperParams,
        DefectParams,
        ParameterError,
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
    from .sensitivity import FaultLineObjective, make_objective, sensitivities
    from .simulate import (
        CHANNEL_UNITS,
        PlausibilityWarning,
        Protocol,
        SimulationResult,
        build_model,
        check_resolution,
        make_protocol,
        simulate,
    )
    from .sweeps import sweep

__version__ = "0.1.0"

__all__ = [
    "CHANNEL_UNITS",
    "BearingParams",
    "CallError",
    "DamperParams",
    "DefectParams",
    "FaultLineObjective",
    "InvalidStart",
    "JaxrotorError",
    "Machine",
    "MachineModel",
    "MissingExtra",
    "ParameterError",
    "PlausibilityWarning",
    "Protocol",
    "RecordError",
    "RotorParams",
    "SimulationDiverged",
    "SimulationResult",
    "SystemParams",
    "all_defects",
    "analysis",
    "bearing",
    "build_model",
    "centre_damper",
    "characteristic_frequencies",
    "check_resolution",
    "contact_law",
    "damper",
    "describe",
    "design",
    "get",
    "healthy",
    "integrate",
    "leaf_paths",
    "machine",
    "machines",
    "make_objective",
    "make_protocol",
    "paper_parameters",
    "plots",
    "replace",
    "runtime",
    "sensitivities",
    "simulate",
    "squeeze_film_force",
    "static_equilibrium",
    "sweep",
    "validate",
]
