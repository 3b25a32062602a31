"""jaxrotor: differentiable rotor / ball-bearing / squeeze-film-damper simulation in JAX.

The system of Zhang et al., "Dynamic Analysis of a Rotor-Bearing-SFD System with the Bearing Inner
Race Defect": a Jeffcott rotor on two ball bearings, an inner-race defect on bearing B, and an
optional short-bearing pi-film squeeze-film damper under bearing A or B. SI units throughout.

64-bit floats are not switched on at import; call ``jax.config.update("jax_enable_x64", True)``
first (the CLI, the tests and the notebooks do).

Importing jaxrotor adds one XLA:CPU option to ``XLA_FLAGS`` (see :mod:`jaxrotor.xla_cpu`): each
time-stepping loop compiles into a single kernel, 2.5–3.6x faster on a CPU for the EHL model.
"""

from .xla_cpu import add_loop_kernel_flag as _add_loop_kernel_flag

_add_loop_kernel_flag()  # before anything starts JAX's backend

from . import bearing, damper, integrate, rotor
from .bearing import characteristic_frequencies, contact_law
from .damper import squeeze_film_force
from .params import (BearingParams, DamperParams, DefectParams, ParameterError, RotorParams,
                     SystemParams, describe, get, leaf_paths, paper_parameters, replace, validate)
from .rotor import (SystemModel, build_model, centre_damper, linear_matrices,
                    static_equilibrium)
from .simulate import (CHANNEL_UNITS, Protocol, SimulationDiverged, SimulationResult,
                       make_protocol, simulate)
from . import analysis, plots  # noqa: E402  (plots imports matplotlib lazily)
from .sensitivity import FaultLineObjective, make_objective, sensitivities
from .sweeps import sweep
from .design_loop import design

__version__ = "0.1.0"

__all__ = [
    "BearingParams", "DamperParams", "DefectParams", "RotorParams", "SystemParams",
    "ParameterError", "SimulationDiverged", "SimulationResult", "Protocol", "CHANNEL_UNITS",
    "paper_parameters", "validate", "describe", "get", "replace", "leaf_paths",
    "simulate", "make_protocol", "SystemModel", "build_model", "static_equilibrium",
    "centre_damper",
    "linear_matrices",
    "characteristic_frequencies", "contact_law", "squeeze_film_force",
    "bearing", "damper", "rotor", "integrate", "analysis", "plots",
    "sweep", "sensitivities", "make_objective", "FaultLineObjective", "design",
]
