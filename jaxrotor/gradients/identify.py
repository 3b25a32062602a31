"""Identification: the parameters that make measured spectral lines (docs/model.md §10).

Given target line amplitudes — each a line label (the grammar of :mod:`jaxrotor.lines.analysis`), a
channel, a shaft speed [rad/s], an amplitude [m] and its standard uncertainty sigma [m] — fit
chosen continuous leaves of the parameters by Levenberg–Marquardt in log space, within bounds:

- residuals r_k = (A_k(p) - A_k,target) / sigma_k, A_k the line's amplitude at its exact
  frequency (Hann-weighted projection, :func:`jaxrotor.lines.analysis.line_amplitude`) in a run of
  the model at that speed (one run per distinct speed);
- the Jacobian J = d r / d ln p by forward-mode autodiff (``jax.jacfwd``) through the RK4 runs;
- each step solves (J^T J + lambda diag(J^T J)) dz = -J^T r, clipped to the bounds; lambda falls
  on success and grows on failure; the fit stops when the cost or ln p stops moving (relative
  drop or step below ``tolerance``), or when the proposed step itself is below it (a minimum);
- standard errors from the covariance (J^T J)^-1 of ln p at the fit (sigma taken as given, not
  rescaled by the fit's chi^2; both are reported), stderr(p) = p stderr(ln p);
- the singular values of J and their directions: a direction whose singular value is below
  1 (its ln-combination is uncertain by more than a factor e) is not identifiable from these
  targets, and is reported as such with its combination of parameters;
- a discrete unknown (the number of balls) is enumerated: every value is fitted, and the best is
  the one of least cost.

Runs are short (``transient_seconds`` then a record of whole shaft periods): targets are
steady-state line amplitudes, and the transient of the fitted machine must have decayed.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxrotor.lines.analysis import line_amplitude, line_frequency, parse_line
from jaxrotor.model.params import ParameterError, SystemParams, describe, get, leaf_paths, replace
from jaxrotor.runs.simulate import CHANNEL_UNITS, check_system, simulate

if TYPE_CHECKING:
    from jaxrotor.model.machine import Machine

UNIDENTIFIABLE_SINGULAR_VALUE = 1.0  # below: the ln-combination is uncertain by > a factor e
DEFAULT_BOUND_FACTOR = 10.0  # other free leaves without bounds may move by this factor
# Plausible ranges of the leaves one usually fits [SI]: a machine outside them is not this one.
PLAUSIBLE_BOUNDS = {
    "rotor.unbalance_eccentricity": (1.0e-6, 2.0e-4),  # G 0.4 to beyond G 40 at these speeds
    "rotor.disk_damping": (150.0, 15000.0),  # 0.1x to 10x the paper's c
    "rotor.station_damping": (210.0, 21000.0),
    "bearing.radial_clearance": (1.0e-6, 2.0e-5),  # per-ball gap: ISO C2 to beyond C4 (47 mm)
    "bearing.oil_viscosity": (2.0e-3, 0.2),
    "damper.radial_clearance": (4.0e-5, 2.5e-4),  # the design bounds
    "damper.viscosity": (2.0e-3, 0.2),
    "damper.retainer_stiffness": (5.0e5, 2.0e7),
}


class Target(NamedTuple):
    """One measured line: ``line`` label (e.g. "2f_i+f"), ``channel`` (e.g. "disk_y"), ``speed``
    [rad/s], ``amplitude`` [m] and its standard uncertainty ``sigma`` [m]."""

    line: str
    channel: str
    speed: float
    amplitude: float
    sigma: float


TARGET_KEYS = ("line", "channel", "speed", "amplitude", "sigma")


def parse_targets(items, channels=None) -> list[Target]:
    """Targets from a list of ``{"line", "channel", "speed", "amplitude", "sigma"}`` objects;
    :class:`~jaxrotor.ParameterError` naming the entry and the key for anything wrong.
    ``channels``: the allowed channel names (default: the paper's machine's)."""
    allowed = tuple(CHANNEL_UNITS) if channels is None else tuple(channels)
    if not isinstance(items, list) or not items:
        raise ParameterError("targets: allowed a non-empty JSON list of objects")
    out = []
    for i, item in enumerate(items):
        where = f"targets[{i}]"
        if not isinstance(item, dict) or set(TARGET_KEYS) - set(item):
            missing = sorted(set(TARGET_KEYS) - set(item)) if isinstance(item, dict) else []
            raise ParameterError(
                f"{where}: allowed an object with keys {TARGET_KEYS}; missing {missing}"
            )
        try:
            parse_line(item["line"])
        except ValueError as err:
            raise ParameterError(f"{where}.line: {err}") from None
        if item["channel"] not in allowed:
            raise ParameterError(f"{where}.channel = {item['channel']!r}; allowed: {allowed}")
        numbers = {}
        for key in ("speed", "amplitude", "sigma"):  # a line amplitude is a magnitude: > 0
            value = item[key]
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            if not ok or not math.isfinite(value) or value <= 0:
                raise ParameterError(f"{where}.{key} = {value!r}; allowed: a finite number > 0")
            numbers[key] = float(value)
        out.append(Target(item["line"], item["channel"], **numbers))
    return out


def load_targets(path, channels=None) -> list[Target]:
    """:func:`parse_targets` of a JSON file."""
    try:
        items = json.loads(Path(path).read_text())
    except json.JSONDecodeError as err:
        raise ParameterError(f"targets file {path}: not JSON ({err})") from None
    return parse_targets(items, channels)


def target_dicts(targets: Sequence[Target]) -> list[dict]:
    """The JSON form of ``targets`` (the inverse of :func:`parse_targets`)."""
    return [t._asdict() for t in targets]


PAPER_READING_SIGMA = 0.1  # relative: the paper prints two digits, read off its figures


def paper_targets(which: str = "fundamental") -> list[Target]:
    """Targets from the paper's quoted amplitudes (``jaxrotor.paper``, no SFD, L = 1 mm,
    the disk's vertical displacement), sigma 10 % of each value:

    - ``"fundamental"``: the 1x line at 100 rad/s (Fig. 8, 2.2e-7 m), which the unbalance sets;
    - ``"figs7-9"``: with it, every line amplitude the paper quotes for Figs. 7-9 (4f_i+f at
      50 rad/s, 2f_i+f, 2f_i, 2f_i+2f at 100, 2f_i-2f at 150, f_i at 250 rad/s).
    Figs. 10-11 quote amplitudes at other defect widths, which a target does not carry.
    """
    from jaxrotor.paper import PAPER

    def target(line, speed, value):
        return Target(line, "disk_y", speed, value, PAPER_READING_SIGMA * value)

    out = [target("f", 100.0, PAPER["fig8.fundamental"].value)]
    if which == "fundamental":
        return out
    if which != "figs7-9":
        raise ParameterError(f"paper targets {which!r}; allowed: 'fundamental', 'figs7-9'")
    for key, speed in (("fig7.top_50", 50.0), ("fig8.top", 100.0), ("fig9.top", 150.0)):
        line, value = PAPER[key].value
        out.append(target(line, speed, value))
    for key in ("fig12.2f_i", "fig12.2f_i+2f"):  # their "from" values: Fig. 8, no damper
        out.append(target(key.split(".")[1], 100.0, PAPER[key].value[0]))
    line, value = PAPER["fig7.top_250"].value
    out.append(target(line, 250.0, value))
    return out


# ----------------------------------------------------------------------------- the model


def _plan(targets, bearing, transient_seconds: float, min_record: float):
    """(keys, protocols): each target's (line, channel, speed), and one short protocol per
    distinct speed in sorted order (:func:`jaxrotor.gradients.sensitivity.short_protocols`)."""
    from jaxrotor.gradients.sensitivity import short_protocols

    keys = tuple((t.line, t.channel, float(t.speed)) for t in targets)
    speeds = sorted({k[2] for k in keys})
    protocols = short_protocols(
        speeds, bearing, transient_seconds=transient_seconds, min_record=min_record
    )
    return keys, protocols


def _reference(system):
    """(the bearing whose geometry names the lines, its defect kinds): the system's machine's
    reference bearing (:func:`jaxrotor.model.machine.reference_bearing`; the paper's bearing B)."""
    from jaxrotor.model import machine as mc
    from jaxrotor.model.machines import as_machine

    reference, kinds = mc.reference_bearing(as_machine(system))
    if reference is None:
        raise ParameterError("the machine has no ball bearing to name the target lines by")
    return reference.bearing, kinds


def bearing_of(system):
    """The bearing whose geometry names the lines (:func:`_reference`)."""
    return _reference(system)[0]


def _runs(system, speed, proto):
    """({channel: record}, time since the start [s]) of one traced run of ``system``."""
    res = simulate(system, speed, protocol=proto)
    return res.channels, res.time + proto.transient_seconds


def _amplitudes(params, ln_p, free, keys, protocols):
    """The model's amplitude [m] of each (line, channel, speed) of ``keys`` with the leaves
    ``free`` at exp(ln_p); ``protocols`` one per distinct speed, in sorted order. ``params``:
    SystemParams or a :class:`jaxrotor.model.machine.Machine`."""
    q = params
    for i, path in enumerate(free):
        q = replace(q, path, jnp.exp(ln_p[i]))
    speeds = sorted({k[2] for k in keys})
    runs = zip(speeds, protocols, strict=True)
    by_speed = {speed: _runs(q, speed, proto) for speed, proto in runs}
    bearing = bearing_of(q)
    out = []
    for line, channel, speed in keys:
        channels, time = by_speed[speed]
        out.append(line_amplitude(channels[channel], time, line_frequency(line, bearing, speed)))
    return jnp.stack(out)


def predictor(
    params: SystemParams | Machine,
    free: Sequence[str],
    targets: Sequence[Target],
    *,
    transient_seconds: float = 0.3,
    min_record: float = 0.5,
) -> Callable:
    """``amplitudes(ln_p)`` [m]: the model's amplitude of each target's line for the free leaves
    at exp(ln_p), one short run per distinct speed (traceable: jit, jacfwd)."""
    keys, protocols = _plan(targets, bearing_of(params), transient_seconds, min_record)
    return lambda ln_p: _amplitudes(params, ln_p, tuple(free), keys, protocols)


@functools.partial(jax.jit, static_argnames=("free", "keys", "protocols"))
def _jacobian(ln_p, params, measured, sigma, free, keys, protocols):
    """(d r / d ln p, r) with r = (A(p) - measured) / sigma: one compilation per structure
    (free paths, target lines, protocols), whatever the values."""

    def residuals(z):
        r = (_amplitudes(params, z, free, keys, protocols) - measured) / sigma
        return r, r

    return jax.jacfwd(residuals, has_aux=True)(ln_p)


# ----------------------------------------------------------------------------- the fit


@dataclasses.dataclass
class Fit:
    """The result of :func:`identify` (values in the leaves' SI units)."""

    free: tuple[str, ...]
    values: dict  # {path: fitted value}
    stderr: dict  # {path: standard error}, sigma as given
    initial: dict  # {path: start}
    bounds: dict  # {path: (low, high)}
    at_bound: list  # paths that ended on a bound (their stderr is not meaningful)
    cost: float  # sum of squared normalised residuals, chi^2
    degrees_of_freedom: int  # targets - free
    singular_values: list  # of J = d r / d ln p at the fit, decreasing (zeros for missing ranks)
    directions: list  # [{path: coefficient}] the right singular vectors, same order
    unidentifiable: list  # the directions with singular value < 1, in words
    residuals: list  # [{target..., "model", "normalized"}]
    iterations: int  # of the Levenberg-Marquardt loop; 1 when the start is a minimum already
    n_balls: int
    params: Any  # the fitted parameters (SystemParams, or a Machine)
    warnings: list = dataclasses.field(default_factory=list)  # what the fit cannot resolve

    @property
    def stderr_scaled(self) -> dict:
        """{path: standard error x sqrt(chi^2 / nu)}: the errors if the targets' sigma were
        scaled so that the fit's chi^2 per degree of freedom is 1 (nu = targets - free > 0;
        NaN otherwise)."""
        nu = self.degrees_of_freedom
        factor = math.sqrt(self.cost / nu) if nu > 0 else math.nan
        return {p: e * factor for p, e in self.stderr.items()}

    def as_dict(self) -> dict:
        """The JSON of ``identify.json`` (without the full parameter set)."""
        units = describe(self.params)
        return {
            "fitted": {
                p: {
                    "value": self.values[p],
                    "stderr": self.stderr[p] if math.isfinite(self.stderr[p]) else None,
                    "stderr_scaled": _finite_or_none(self.stderr_scaled[p]),
                    "unit": units[p]["unit"],
                    "initial": self.initial[p],
                    "bounds": list(self.bounds[p]),
                }
                for p in self.free
            },
            "at_bound": self.at_bound,
            "n_balls": self.n_balls,
            "chi2": self.cost,
            "degrees_of_freedom": self.degrees_of_freedom,
            "singular_values": self.singular_values,
            "directions": self.directions,
            "unidentifiable": self.unidentifiable,
            "residuals": self.residuals,
            "iterations": self.iterations,
            "warnings": self.warnings,
        }


def _finite_or_none(x: float):
    return float(x) if math.isfinite(x) else None


# the defect lines of the fit's short runs (0.3 s transient, 0.5 s records) sit about 0.7 % from
# those of the paper's protocol (docs/model.md §10): a sigma below it asks more than they hold
SHORT_RUN_SHIFT = 0.007


def sigma_warnings(targets, transient_seconds: float, min_record: float) -> list[str]:
    """A warning for each target whose relative sigma is below :data:`SHORT_RUN_SHIFT`."""
    out = []
    for t in targets:
        share = t.sigma / t.amplitude
        if share < SHORT_RUN_SHIFT:
            out.append(
                f"target {t.line} at {t.speed:g} rad/s ({t.channel}): sigma = {100 * share:.2g} % "
                f"of the amplitude, below the ~{100 * SHORT_RUN_SHIFT:g} % by which the fit's "
                f"short runs ({transient_seconds:g} s transient, {min_record:g} s records) move "
                "the defect lines; the fit may chase that shift: use longer runs "
                "(--transient-seconds, --record) or a sigma of at least 1 %"
            )
    return out


def model_estimates(
    system, targets: Sequence[Target], transient_seconds: float = 0.3, min_record: float = 0.5
) -> list[dict]:
    """For each target, the fitted model's own line with its uncertainty: one concrete run per
    speed with the fit's protocols, each channel's lattice fit (:func:`jaxrotor.lines.lattice.
    fit_lattice`, the target lines among its lines), ``{"amplitude_m", "uncertainty_m"}`` (None
    where the fit did not reach the line). The fit's residuals use the projection; this says how
    far the model's short runs can place a line, to set beside the target's sigma."""
    from jaxrotor.lines import lattice

    bearing, kinds = _reference(system)
    keys, protocols = _plan(targets, bearing, transient_seconds, min_record)
    speeds = sorted({k[2] for k in keys})
    fits: dict = {}
    out = []
    for t in targets:
        key = (float(t.speed), t.channel)
        line = parse_line(t.line)
        if key not in fits:
            proto = protocols[speeds.index(float(t.speed))]
            channels, time = _concrete_run(system, float(t.speed), proto)
            wanted = [parse_line(u.line) for u in targets if (float(u.speed), u.channel) == key]
            freqs = [float(w.frequency(bearing, t.speed)) for w in wanted]
            band = lattice.band_for(freqs, proto.record_seconds, proto.sample_rate)
            fits[key] = lattice.fit_lattice(
                channels[t.channel], time, bearing, float(t.speed), kinds, f_max=band, extra=wanted
            )
        e = fits[key].estimate(line, bearing.n_balls)
        out.append(
            None if e is None else {"amplitude_m": e.amplitude, "uncertainty_m": e.uncertainty}
        )
    return out


def _concrete_run(system, speed: float, proto):
    """({channel: record}, time since the start [s]) of a concrete run with ``proto``."""
    res = simulate(system, speed, protocol=proto)
    return {k: np.asarray(v) for k, v in res.channels.items()}, np.asarray(res.absolute_time)


def _bounds_for(params, free, bounds) -> np.ndarray:
    out = []
    for path in free:
        if path not in leaf_paths(params):
            raise ParameterError(
                f"free parameter {path!r} is not a float leaf; allowed: one of "
                f"{', '.join(leaf_paths(params))}"
            )
        value = float(np.asarray(get(params, path)))
        if bounds and path in bounds:
            lo, hi = (float(x) for x in bounds[path])
        elif path in PLAUSIBLE_BOUNDS:
            lo, hi = PLAUSIBLE_BOUNDS[path]
        else:
            lo, hi = value / DEFAULT_BOUND_FACTOR, value * DEFAULT_BOUND_FACTOR
        if not (0 < lo < hi and math.isfinite(hi)):
            raise ParameterError(
                f"bounds of {path} = ({lo:g}, {hi:g}); allowed: 0 < low < high (finite); a free "
                "parameter is fitted in log space, so its start must be > 0"
            )
        out.append((lo, hi))
    return np.asarray(out)


def _combination(direction, free) -> str:
    terms = [(c, p) for c, p in zip(direction, free, strict=True) if abs(c) >= 0.05]
    return " ".join(f"{'+' if c >= 0 else '-'} {abs(c):.2f} ln({p})" for c, p in terms).lstrip("+ ")


def _covariance(jac: np.ndarray):
    """(singular values padded with zeros to n, V rows, pseudo-inverse covariance of ln p)."""
    n = jac.shape[1]
    _, s, vt = np.linalg.svd(jac, full_matrices=True)
    s = np.concatenate([s, np.zeros(n - len(s))])
    inv = np.where(s > 1e-300, 1.0 / np.where(s > 1e-300, s, 1.0) ** 2, np.inf)
    cov = (vt.T * inv) @ vt
    return s, vt, cov


def identify(
    params: SystemParams | Machine,
    targets: Sequence[Target],
    free: Sequence[str],
    *,
    bounds: dict | None = None,
    transient_seconds: float = 0.3,
    min_record: float = 0.5,
    max_iterations: int = 25,
    tolerance: float = 1e-8,
    progress: Callable[[str], None] | None = None,
) -> Fit:
    """Fit the leaves ``free`` (dotted paths) of ``params`` to ``targets`` (module docstring).
    ``params``: SystemParams, or a :class:`jaxrotor.model.machine.Machine` (its leaf paths, its
    coordinate names as channels, its reference bearing's lines; runs from its equilibrium).

    ``bounds``: {path: (low, high)} in the leaf's unit (default: :data:`PLAUSIBLE_BOUNDS`, else
    a factor 10 about the start).
    ``progress``: called with a line of text after each iteration.
    """
    check_system(params)
    targets = list(targets)
    free = tuple(free)
    if not free:
        raise ParameterError("free: allowed at least one parameter path to fit")
    box = _bounds_for(params, free, bounds)
    lo, hi = np.log(box[:, 0]), np.log(box[:, 1])
    start = np.array([float(np.asarray(get(params, p))) for p in free])
    z = np.clip(np.log(start), lo, hi)
    keys, protocols = _plan(targets, bearing_of(params), transient_seconds, min_record)
    measured = jnp.asarray([t.amplitude for t in targets])
    sigma = jnp.asarray([t.sigma for t in targets])

    def evaluate(zz):
        jac, r = _jacobian(jnp.asarray(zz), params, measured, sigma, free, keys, protocols)
        jac, r = np.asarray(jac), np.asarray(r)
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(jac))):
            raise ParameterError(
                "identify: the model gave a non-finite amplitude or gradient at "
                + ", ".join(f"{p} = {math.exp(v):.4g}" for p, v in zip(free, zz, strict=True))
                + "; narrow the bounds"
            )
        return jac, r

    jac, r = evaluate(z)
    cost, lam, it = float(r @ r), 1e-3, 0
    for it in range(1, max_iterations + 1):
        a, g = jac.T @ jac, jac.T @ r
        step = np.linalg.solve(a + lam * np.diag(np.diag(a)) + 1e-30 * np.eye(len(z)), -g)
        if float(np.max(np.abs(step))) < tolerance:  # at a minimum: the step would not move ln p
            break
        trial = np.clip(z + step, lo, hi)
        jac_t, r_t = evaluate(trial)
        cost_t = float(r_t @ r_t)
        if cost_t < cost:
            drop = (cost - cost_t) / max(cost, 1e-300)
            moved = float(np.max(np.abs(trial - z)))
            z, jac, r, cost, lam = trial, jac_t, r_t, cost_t, lam / 3.0
            if progress:
                progress(f"identify: iteration {it}, chi2 = {cost:.4g}")
            if drop < tolerance or moved < tolerance:
                break
        else:
            lam *= 4.0
            if lam > 1e8:
                break
    s, vt, cov = _covariance(jac)
    values = np.exp(z)
    stderr_ln = np.sqrt(np.diag(cov))
    model = np.asarray(measured) + np.asarray(r) * np.asarray(sigma)
    fitted = params
    for path, v in zip(free, values, strict=True):
        fitted = replace(fitted, path, float(v))
    margin = 1e-6
    return Fit(
        free=free,
        values={p: float(v) for p, v in zip(free, values, strict=True)},
        stderr={p: float(v * e) for p, v, e in zip(free, values, stderr_ln, strict=True)},
        initial={p: float(v) for p, v in zip(free, start, strict=True)},
        bounds={p: (float(b[0]), float(b[1])) for p, b in zip(free, box, strict=True)},
        at_bound=[
            p
            for p, zi, a, b in zip(free, z, lo, hi, strict=True)
            if zi <= a + margin or zi >= b - margin
        ],
        cost=cost,
        degrees_of_freedom=len(targets) - len(free),
        singular_values=[float(x) for x in s],
        directions=[{p: float(c) for p, c in zip(free, v, strict=True)} for v in vt],
        unidentifiable=[
            f"{_combination(v, free)} (singular value {x:.3g}: known to a factor "
            + (f"{math.exp(1.0 / x):.3g})" if x > 1.0 / 700 else "beyond 1e300)")
            for x, v in zip(s, vt, strict=True)
            if x < UNIDENTIFIABLE_SINGULAR_VALUE
        ],
        residuals=[
            {**t._asdict(), "model": float(m), "normalized": float(ri)}
            for t, m, ri in zip(targets, model, r, strict=True)
        ],
        iterations=it,
        n_balls=int(bearing_of(params).n_balls),
        params=fitted,
        warnings=sigma_warnings(targets, transient_seconds, min_record),
    )


def identify_discrete(
    system,
    targets: Sequence[Target],
    free: Sequence[str],
    n_balls: Sequence[int] | None = None,
    **kwargs,
) -> tuple[Fit, dict[int, Fit]]:
    """:func:`identify` for each number of balls in ``n_balls`` (a discrete unknown, enumerated,
    set on every ball bearing of the system, :func:`jaxrotor.model.machines.with_n_balls`); None:
    the system's own. ``(the fit of least chi^2, {N: fit})``."""
    from jaxrotor.model.machines import with_n_balls

    if n_balls is None:
        fit = identify(system, targets, free, **kwargs)
        return fit, {fit.n_balls: fit}
    fits = {}
    for n in n_balls:
        fits[int(n)] = identify(with_n_balls(system, int(n)), targets, free, **kwargs)
    best = min(fits.values(), key=lambda f: f.cost)
    return best, fits


__all__ = [
    "Fit",
    "Target",
    "identify",
    "identify_discrete",
    "load_targets",
    "paper_targets",
    "parse_targets",
    "predictor",
    "target_dicts",
]
