"""How long a run's transient lasts: settled (the default of the commands) or the paper's.

The paper discards 500 shaft periods (63 s of simulated time at 50 rad/s). The response has
settled long before: what is left of the start decays at least as fast as the slowest mode of
the linearised system, e^{-sigma t}. The settled transient is the time in which that mode falls
by ``SETTLING_TOLERANCE``:

    T = ln(1 / tolerance) / sigma_min,   capped at the paper's 500 periods,

with sigma_min = min over the eigenvalues lambda of -Re(lambda) [1/s], at the run's speed
(:func:`jaxrotor.linear.modal.linearize` of the healthy system about its static equilibrium, or
:func:`jaxrotor.model.machine.linearize`). docs/model.md §14 says what this assumes: the nonlinear
response decays no slower than the linearised one. BENCHMARKS.md compares the line amplitudes
after both transients, case by case, for the study's 24 cases (``benchmarks/settled.py``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from jaxrotor.errors import ParameterError
from jaxrotor.model.choices import PROTOCOL, TRANSIENT_RULES

SETTLING_TOLERANCE = 1e-6  # what is left of the slowest mode when the record starts


class Transient(NamedTuple):
    """A run's transient and why it is that long."""

    seconds: float  # [s]
    periods: float  # the same in shaft periods
    rule: str  # "settled", "paper" or "given"
    decay_rate: float | None = None  # sigma_min [1/s] (settled)
    capped: bool = False  # True: the paper's 500 periods were shorter than the settled time

    def as_dict(self) -> dict:
        return {
            "rule": self.rule,
            "seconds": self.seconds,
            "periods": self.periods,
            "slowest_decay_rate_1_per_s": self.decay_rate,
            "tolerance": SETTLING_TOLERANCE if self.rule == "settled" else None,
            "capped_at_paper": self.capped,
        }


def slowest_decay_rate(system, speed: float) -> float:
    """sigma_min = min -Re(lambda) [1/s] of the linearised ``system`` (SystemParams or a
    :class:`jaxrotor.model.machine.Machine`) at ``speed`` [rad/s]."""
    from jaxrotor.linear import modal

    if hasattr(system, "supports"):  # a Machine
        from jaxrotor.model import machine

        found = machine.modes(machine.linearize(system, speed), system).modes
    else:
        _, found = modal.system_modes(system, speed)
    return decay_rate_of(found, speed)


def decay_rate_of(found, speed: float) -> float:
    """sigma_min [1/s] of computed modes (``eigen.Modes``; ``speed`` [rad/s] for the message):
    the least of -Re(lambda) and of the overdamped rates."""
    rates = np.concatenate(
        [-np.real(np.asarray(found.eigenvalues)), -np.asarray(found.overdamped, float).ravel()]
    )
    rates = rates[np.isfinite(rates)]
    if rates.size == 0 or rates.min() <= 0:
        raise ParameterError(
            f"the linearised system at speed = {speed:g} rad/s has a mode that does not decay "
            f"(slowest decay rate {rates.min() if rates.size else float('nan'):.3g} 1/s): it has "
            "no settled transient; allowed: --transient paper or a transient in seconds"
        )
    return float(rates.min())


def paper_transient(speed: float) -> Transient:
    """The paper's 500 shaft periods at ``speed`` [rad/s]."""
    periods = PROTOCOL.transient_periods
    return Transient(periods * 2 * math.pi / float(speed), float(periods), "paper")


def settled_transient(system, speed: float, tolerance: float = SETTLING_TOLERANCE) -> Transient:
    """ln(1/tolerance)/sigma_min at ``speed`` [rad/s], capped at the paper's 500 periods."""
    return settled_after(slowest_decay_rate(system, speed), speed, tolerance)


def settled_after(sigma: float, speed: float, tolerance: float = SETTLING_TOLERANCE) -> Transient:
    """The settled transient of a slowest decay rate ``sigma`` [1/s] at ``speed`` [rad/s]."""
    seconds = math.log(1.0 / tolerance) / sigma
    cap = paper_transient(speed)
    period = 2 * math.pi / float(speed)
    if seconds >= cap.seconds:
        return Transient(cap.seconds, cap.periods, "settled", sigma, True)
    return Transient(seconds, seconds / period, "settled", sigma)


def settled_over(system, speeds) -> Transient:
    """The longest settled transient of ``speeds`` [rad/s] (one protocol for them all), capped
    at 500 periods of the slowest; ``periods`` in the slowest speed's periods."""
    speeds = [float(s) for s in speeds]
    slowest = min(speeds)
    longest = max(
        (settled_transient(system, s) for s in dict.fromkeys(speeds)), key=lambda t: t.seconds
    )
    cap = paper_transient(slowest)
    if longest.seconds >= cap.seconds:
        return longest._replace(seconds=cap.seconds, periods=cap.periods, capped=True)
    return longest._replace(periods=longest.seconds * slowest / (2 * math.pi))


def transient(system, speed: float, rule: str = "settled") -> Transient:
    """The transient of ``rule`` ('settled' or 'paper') at ``speed`` [rad/s]."""
    if rule not in TRANSIENT_RULES:
        raise ParameterError(f"transient = {rule!r}; allowed: {TRANSIENT_RULES}")
    return paper_transient(speed) if rule == "paper" else settled_transient(system, speed)


def given_transient(speed: float, periods=None, seconds=None) -> Transient:
    """A transient asked for in periods or seconds at ``speed`` [rad/s]."""
    period = 2 * math.pi / float(speed)
    if seconds is None:
        if periods is None:
            raise ParameterError("a given transient needs periods or seconds")
        seconds = float(periods) * period
    return Transient(float(seconds), float(seconds) / period, "given")
