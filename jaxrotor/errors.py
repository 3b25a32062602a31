"""The exceptions jaxrotor raises on purpose: one base, and a type for each kind of failure.

    JaxrotorError
    ├── ParameterError      a value out of range or not allowed (a physical parameter, a protocol,
    │   │                   an option, a target): the message names it and what is allowed
    │   └── MachineFileError    a machine file's key (jaxrotor.model.machine_file)
    ├── RecordError         a recorded signal that cannot be read as asked
    (jaxrotor.measurement.records) ├── CallError           a call the function cannot take: a
    traced value where a concrete one │                       is needed, a callback that is not
    callable, arguments that conflict ├── MissingExtra        an optional dependency is not
    installed: the message names the extra ├── InvalidStart        the run cannot start: no static
    equilibrium inside the damper, or a │                       given initial state outside the
    model's domain (before any step) ├── SimulationDiverged  the integration left the model's
    domain during the run └── JournalAtClearance  a damper force asked for at or beyond the
    clearance

Each also derives from the built-in it refines (ValueError, TypeError, ImportError,
RuntimeError), so that ``except ValueError`` still catches a bad value.
"""

from __future__ import annotations


class JaxrotorError(Exception):
    """The base of every exception jaxrotor raises on purpose."""


class ParameterError(JaxrotorError, ValueError):
    """A value out of range or not allowed; the message names it, its value and what is
    allowed."""


class RecordError(JaxrotorError, ValueError):
    """A record that cannot be read as asked: names the file, the field and what is there."""


class CallError(JaxrotorError, TypeError):
    """A call the function cannot take (a traced value where a concrete one is needed, a
    callback that is not callable, arguments that conflict)."""


class MissingExtra(JaxrotorError, ImportError):
    """An optional dependency is not installed; the message says which extra brings it."""


class InvalidStart(JaxrotorError, ValueError):
    """A run that cannot start (before any step): ``state`` is the start that was refused."""

    def __init__(self, message, state=None):
        super().__init__(message)
        self.state = state


class SimulationDiverged(JaxrotorError, RuntimeError):
    """The integration left the model's domain; ``time`` [s], ``state`` and ``cause`` say how."""

    def __init__(self, message, time, state, cause):
        super().__init__(message)
        self.time, self.state, self.cause = time, state, cause


class JournalAtClearance(JaxrotorError, ValueError):
    """A squeeze-film force asked for with the journal at or beyond the clearance (eps >= 1)."""
