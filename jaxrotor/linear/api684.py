"""Critical speeds as API 684 and API 617 read them from an unbalance response: amplification
factors by the half-power method, separation margins and the margins the standard requires,
and the undamped critical-speed map (critical speeds against support stiffness).

- **Amplification factor** (API 684 §2.8, the half-power method): at a peak of the response
  amplitude at speed N_c, with N_1 < N_c < N_2 where the amplitude is the peak's / sqrt(2),
  AF = N_c / (N_2 - N_1). For a lightly damped mode AF = 1 / (2 zeta) to first order.
- **Required separation margin** (API 617, as quoted in API 684 §2.8): none when AF < 2.5 (the
  mode is critically damped); otherwise, for a critical speed below the operating range,
  SM = 17 (1 - 1/(AF - 1.5)) % of the minimum operating speed, and above it
  SM = 10 + 17 (1 - 1/(AF - 1.5)) % of the maximum continuous speed.
- **Actual separation margin**: 100 (N_min - N_c)/N_min below the range,
  100 (N_c - N_max)/N_max above it, and negative (inside the range) when N_min < N_c < N_max.

Speeds are in any one unit (rad/s in jaxrotor); amplitudes in any unit.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from jaxrotor.model.params import ParameterError


class Critical(NamedTuple):
    """One peak of an unbalance response: its speed, amplitude, half-power speeds (None where
    the record ends first), amplification factor, and the separation margins [%]."""

    speed: float
    amplitude: float
    half_power: tuple[float | None, float | None]
    amplification_factor: float | None
    separation_margin: float | None  # actual [%]; None without an operating range
    required_margin: float | None  # API 617 [%]; 0 when AF < 2.5
    meets: bool | None  # actual >= required


def _crossing(x0, y0, x1, y1, level) -> float:
    return float(x0 + (level - y0) * (x1 - x0) / (y1 - y0))


def required_margin(af: float, below: bool) -> float:
    """API 617's separation margin [%] for a critical speed with amplification factor ``af``,
    below (``below``) or above the operating range: 0 for AF < 2.5."""
    if af < 2.5:
        return 0.0
    base = 17.0 * (1.0 - 1.0 / (af - 1.5))
    return base if below else 10.0 + base


def criticals(
    speeds: Sequence[float] | np.ndarray,
    amplitude: Sequence[float] | np.ndarray,
    operating: tuple[float, float] | None = None,
) -> list[Critical]:
    """Every local maximum of ``amplitude`` over ``speeds`` (increasing), each with its
    half-power points (linear interpolation between grid points), AF, and, with an
    ``operating`` range (N_min, N_max), the actual and required separation margins."""
    w, a = np.asarray(speeds, float), np.asarray(amplitude, float)
    if w.ndim != 1 or len(w) < 3 or w.shape != a.shape or np.any(np.diff(w) <= 0):
        raise ParameterError("speeds: at least 3 increasing values, one amplitude each")
    if operating is not None and not (0 <= operating[0] <= operating[1]):
        raise ParameterError(f"operating = {operating!r}; allowed: 0 <= N_min <= N_max")
    out = []
    for i in range(1, len(w) - 1):
        if not (a[i] > a[i - 1] and a[i] >= a[i + 1]):
            continue
        # the peak refined by the parabola through the three grid points
        den = a[i - 1] - 2 * a[i] + a[i + 1]
        shift = 0.5 * (a[i - 1] - a[i + 1]) / den if den != 0 else 0.0
        shift = min(max(shift, -0.5), 0.5)
        peak_w = float(w[i] + shift * (w[i + 1] - w[i - 1]) / 2)
        peak_a = float(a[i] - 0.25 * (a[i - 1] - a[i + 1]) * shift)
        level = peak_a / math.sqrt(2.0)
        lo = hi = None
        for j in range(i, 0, -1):
            if a[j - 1] <= level < a[j] or a[j - 1] < level <= a[j]:
                lo = _crossing(w[j - 1], a[j - 1], w[j], a[j], level)
                break
        for j in range(i, len(w) - 1):
            if a[j + 1] <= level < a[j] or a[j + 1] < level <= a[j]:
                hi = _crossing(w[j], a[j], w[j + 1], a[j + 1], level)
                break
        af = peak_w / (hi - lo) if lo is not None and hi is not None and hi > lo else None
        margin = required = meets = None
        if operating is not None:
            n_min, n_max = operating
            below = peak_w <= n_min
            if below:
                margin = 100.0 * (n_min - peak_w) / n_min if n_min > 0 else 0.0
            elif peak_w >= n_max:
                margin = 100.0 * (peak_w - n_max) / n_max
            else:
                margin = -100.0 * min(peak_w - n_min, n_max - peak_w) / n_max
            required = required_margin(af, below) if af is not None else None
            meets = None if required is None else bool(margin >= required)
        out.append(Critical(peak_w, peak_a, (lo, hi), af, margin, required, meets))
    return out


def critical_speed_map(
    machine, stiffnesses: Sequence[float] | np.ndarray, count: int = 4, iterations: int = 30
):
    """Undamped critical speeds [rad/s] against the support stiffness [N/m]: every linear
    bearing's direct stiffness set to each value (cross terms, damping off), and for each of the
    first ``count`` forward or planar modes the speed at which 1x meets it, found by the
    fixed-point iteration omega <- omega_n(omega) (the gyroscopic coupling moves omega_n with
    speed). Returns an array (len(stiffnesses), count); NaN where it does not converge.
    A machine with nonlinear supports is refused (their stiffness is not one number)."""
    from jaxrotor.model import machine as mc

    if mc.nonlinear_supports(machine):
        raise ParameterError(
            "critical_speed_map: the machine has ball bearings or dampers; allowed: linear "
            "bearings only (the map varies one support stiffness)"
        )
    out = np.full((len(stiffnesses), count), np.nan)
    for r, k in enumerate(stiffnesses):
        supports = tuple(s.with_direct_stiffness(k) for s in machine.supports)
        springs = tuple(dataclasses.replace(s, damping=0.0) for s in machine.springs)
        stiff = dataclasses.replace(machine, supports=supports, springs=springs, torsion=False)
        lin0 = mc.linearize(stiff, 0.0)
        for j in range(count):
            # start at 1 rad/s: at rest the whirl of each degenerate pair is arbitrary
            w = 2 * np.pi * _forward_frequencies(lin0, stiff, 1.0)[j]
            for _ in range(iterations):
                lin = lin0._replace(speed=w)
                w_new = 2 * np.pi * _forward_frequencies(lin, stiff, w)[j]
                if abs(w_new - w) < 1e-9 * max(w, 1.0):
                    w = w_new
                    break
                w = w_new
            else:
                w = np.nan
            out[r, j] = w
    return out


def _forward_frequencies(lin, machine, speed) -> np.ndarray:
    """Frequencies [Hz] of the modes that do not whirl backward, at ``speed`` [rad/s]."""
    from jaxrotor.model import machine as mc

    found = mc.modes(lin._replace(speed=speed), machine)
    keep = [i for i, wh in enumerate(found.whirl) if wh != "backward"]
    return found.modes.frequency_hz[keep]


__all__ = ["Critical", "critical_speed_map", "criticals", "required_margin"]
