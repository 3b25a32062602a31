"""Damper design by gradients on any machine (:mod:`jaxrotor.machine`): the loop of
:mod:`jaxrotor.design_loop` (optax in sigmoid-log coordinates within bounds, smooth penalties on
the journal's eccentricity over the record and at rest, forward-mode gradients), with the
objective measured on the machine's own run.

The objective J [m] is the root-mean-square amplitude of the defect's lines in the y of the node
that carries the faulty ball bearing, each line at its exact frequency
(:func:`jaxrotor.analysis.line_amplitude`), from a short run: RK4 from the static equilibrium,
a transient, then a record. The design variables are paths into the machine, e.g.
``"supports.2.damper.radial_clearance"`` (:func:`damper_paths` lists a damper's).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
import optax

from . import analysis
from . import machine as mc
from .components import BallBearing
from .design_loop import (
    DEFAULT_BOUNDS,
    DesignResult,
    as_floats,
    minimise,
    smooth_max,
    to_physical,
    to_unconstrained,
    with_values,
)
from .params import ParameterError, get

DEFAULT_VARIABLES = ("radial_clearance", "retainer_stiffness", "viscosity")
DEFAULT_LINES = ("f_i-f", "f_i", "f_i+f", "2f_i-f", "2f_i", "2f_i+f")


def damper_index(machine: mc.Machine) -> int:
    """Index in ``machine.supports`` of its (first) squeeze-film damper."""
    for i, s in enumerate(machine.supports):
        if s.has_film:
            return i
    raise ParameterError("the machine has no [[damper]]: there is nothing to design")


def damper_paths(machine: mc.Machine, names=DEFAULT_VARIABLES) -> tuple[str, ...]:
    """The paths of the damper's ``names`` (e.g. ``supports.2.damper.viscosity``)."""
    i = damper_index(machine)
    return tuple(f"supports.{i}.damper.{n}" for n in names)


def faulty_bearing(machine: mc.Machine) -> BallBearing:
    """The first ball bearing with a defect (its node's y is measured, its lines named)."""
    for s in machine.supports:
        if s.defect_kinds():
            return s
    raise ParameterError("the machine has no ball bearing with a [[bearing.defect]]")


def line_amplitudes(machine: mc.Machine, speed, frequencies, *, dt, skip, n_samples, every):
    """Amplitudes [m] of the faulty bearing's node y at ``frequencies`` [Hz], and the damper
    journal's eccentricity ratio over the record (traceable: ``machine`` may hold tracers)."""
    states, t, q0 = mc.traced_positions(
        machine, speed, dt=dt, skip=skip, n_samples=n_samples, every=every
    )
    lay = mc.layout(machine)
    y = states[:, int(lay.translation(faulty_bearing(machine).node)[1])]
    amps = jnp.stack([analysis.line_amplitude(y, t, f) for f in frequencies])
    d = machine.supports[damper_index(machine)]
    jx, jy = lay.translation(d.journal)
    eps = jnp.sqrt(states[:, jx] ** 2 + states[:, jy] ** 2) / d.damper.radial_clearance
    static_eps = jnp.sqrt(q0[jx] ** 2 + q0[jy] ** 2) / d.damper.radial_clearance
    return amps, eps, static_eps


def _short_run(dt: float, sample_rate: float, transient_seconds: float, record_seconds: float):
    """(skip, n_samples, every) of the objective's short run."""
    every = round(1.0 / (sample_rate * dt))
    if abs(every * dt * sample_rate - 1.0) > 1e-9:
        raise ParameterError(f"sample_rate = {sample_rate:g} Hz; allowed: 1/(dt n), n an integer")
    skip, n_samples = round(transient_seconds / (every * dt)), round(record_seconds / (every * dt))
    if n_samples < 8:
        raise ParameterError(f"record_seconds = {record_seconds:g} s; allowed: >= 8 samples")
    return skip, n_samples, every


def _objective_terms(values, machine, wrt, speed, frequencies, run):
    """(J [m], the RMS of the line amplitudes at ``frequencies`` [Hz], the journal's eccentricity
    ratio over the record, at rest) with the leaves ``wrt`` set to ``values``; ``run`` = (dt,
    skip, n_samples, every) (traceable)."""
    dt, skip, n_samples, every = run
    amps, eps, static_eps = line_amplitudes(
        with_values(machine, wrt, values),
        speed,
        frequencies,
        dt=dt,
        skip=skip,
        n_samples=n_samples,
        every=every,
    )
    return jnp.sqrt(jnp.mean(amps**2)), eps, static_eps


def _objective_at(values, machine, wrt, speed, frequencies, run):
    """J [m] of :func:`_objective_terms`."""
    return _objective_terms(values, machine, wrt, speed, frequencies, run)[0]


_STATIC = ("wrt", "speed", "frequencies", "run")
_objective = jax.jit(_objective_at, static_argnames=_STATIC)


@functools.partial(jax.jit, static_argnames=_STATIC)
def _objective_gradient(values, machine, wrt, speed, frequencies, run):
    """(dJ/d values, J) from one forward-mode evaluation (J the jacfwd's aux output)."""

    def twice(v):
        j = _objective_at(v, machine, wrt, speed, frequencies, run)
        return j, j

    return jax.jacfwd(twice, has_aux=True)(values)


def sensitivities(
    machine: mc.Machine,
    speed: float,
    wrt=None,
    *,
    lines=DEFAULT_LINES,
    transient_seconds: float = 0.1,
    record_seconds: float = 0.2,
    dt: float = 1e-5,
    sample_rate: float = 10_000.0,
    check: bool = True,
    relative_step: float = 1e-3,
    tolerance: float = 0.05,
):
    """The gradient of J, the RMS amplitude [m] of the defect's ``lines`` in the y of the
    faulty bearing's node (the design objective, :func:`design`), with respect to any leaves
    ``wrt`` of the machine (paths, default the damper's clearance, retainer stiffness and
    viscosity; a shaft element's diameter or a support's stiffness as well), by forward mode,
    and d ln J / d ln p; with ``check`` against central differences
    (:func:`jaxrotor.sensitivity.checked_gradient`). Returns a
    :class:`jaxrotor.sensitivity.Sensitivity`."""
    from .sensitivity import checked_gradient

    mc.check_step(machine, speed, dt)
    run = (float(dt), *_short_run(dt, sample_rate, transient_seconds, record_seconds))
    wrt = tuple(wrt) if wrt is not None else damper_paths(machine)
    bearing = faulty_bearing(machine).bearing
    freqs = tuple(float(analysis.line_frequency(label, bearing, speed)) for label in lines)
    values = jnp.array([float(get(machine, p)) for p in wrt])
    speed = float(speed)
    return checked_gradient(
        lambda v: _objective_gradient(v, machine, wrt, speed, freqs, run),
        lambda v: _objective(v, machine, wrt, speed, freqs, run),
        values,
        wrt,
        check=check,
        relative_step=relative_step,
        tolerance=tolerance,
    )


def design(
    machine: mc.Machine,
    speed: float,
    *,
    lines=DEFAULT_LINES,
    wrt=None,
    bounds: dict | None = None,
    steps: int = 10,
    transient_seconds: float = 0.1,
    record_seconds: float = 0.2,
    dt: float = 1e-5,
    sample_rate: float = 10_000.0,
    eccentricity_limit: float = 0.8,
    optimizer=None,
    progress=None,
) -> DesignResult:
    """Lower the RMS amplitude of the defect's ``lines`` (labels of the n f_i + m f grammar,
    :func:`jaxrotor.analysis.line_frequency`, from the faulty bearing's geometry) at ``speed``
    [rad/s] over the damper variables ``wrt`` (default: the damper's clearance, retainer
    stiffness and viscosity) within ``bounds`` ({name or path: (lo, hi)}, default
    :data:`jaxrotor.design_loop.DEFAULT_BOUNDS`). Returns a
    :class:`~jaxrotor.design_loop.DesignResult` whose ``params`` is the designed machine."""
    mc.check_step(machine, speed, dt)
    skip, n_samples, every = _short_run(dt, sample_rate, transient_seconds, record_seconds)
    wrt = tuple(wrt) if wrt is not None else damper_paths(machine)
    names = {p: p.split(".")[-1] for p in wrt}
    bounds = bounds or {}
    b = []
    for p in wrt:
        box = bounds.get(p, bounds.get(names[p], DEFAULT_BOUNDS.get(f"damper.{names[p]}")))
        if box is None:
            raise ParameterError(f"bounds: none for {p!r}; give (lo, hi) in its SI unit")
        b.append(box)
    b = np.array(b, float)
    if np.any(b[:, 0] <= 0) or np.any(b[:, 1] <= b[:, 0]):
        given = dict(zip(wrt, b.tolist(), strict=True))
        raise ParameterError(f"bounds must be 0 < lo < hi for every variable: {given}")
    bearing = faulty_bearing(machine).bearing
    freqs = [analysis.line_frequency(label, bearing, speed) for label in lines]
    bj = jnp.asarray(b)

    def terms(u):
        v = to_physical(u, bj)
        j, eps, sag = _objective_terms(v, machine, wrt, speed, freqs, (dt, skip, n_samples, every))
        return j, smooth_max(eps), sag, v

    u0 = to_unconstrained(np.array([float(get(machine, p)) for p in wrt]), b)
    j0, history = minimise(
        terms, u0, wrt, steps, optimizer or optax.adam(0.2), eccentricity_limit, progress
    )
    best = min(history, key=lambda r: r["loss"])
    final = as_floats(with_values(machine, wrt, jnp.asarray([best["params"][p] for p in wrt])))
    return DesignResult(final, history, j0, best["objective"], wrt)


def objective_with_uncertainty(estimates: dict, mean: bool = True) -> tuple[float, float]:
    """(J, sigma_J) of J = sqrt(c sum a_i^2) of line estimates {label: (a_i, sigma_i)}, c = 1/n
    (the RMS, ``mean``) or 1 (the paper path's objective): sigma_J = c sqrt(sum (a_i sigma_i)^2)
    / J (first order, independent errors)."""
    a = np.array([e[0] for e in estimates.values()], float)
    sig = np.array([e[1] for e in estimates.values()], float)
    c = 1.0 / len(a) if mean else 1.0
    j = float(np.sqrt(c * np.sum(a**2)))
    return j, float(c * np.sqrt(np.sum((a * sig) ** 2)) / j) if j > 0 else 0.0


def verdict(before: tuple[float, float], after: tuple[float, float]) -> str:
    """'lower', 'higher' or 'undecided': whether the one-sigma intervals of J after and before
    the design are apart."""
    (jb, sb), (ja, sa) = before, after
    if ja + sa < jb - sb:
        return "lower"
    if ja - sa > jb + sb:
        return "higher"
    return "undecided"


def verify(
    machine: mc.Machine,
    designed: mc.Machine,
    speed: float,
    lines=DEFAULT_LINES,
    signals: dict | None = None,
) -> dict:
    """The design checked by concrete runs longer than the objective's: each machine from its
    static equilibrium with the settled transient (:func:`jaxrotor.settling.settled_over`) and
    a record that resolves the faulty bearing's lattice (:func:`jaxrotor.lattice
    .resolving_record`); the objective's lines fitted with their uncertainty by the lattice
    estimator in that bearing node's y, J and sigma_J (:func:`objective_with_uncertainty`) and
    the :func:`verdict`. ``signals``: a dict that receives, for "before" and "after", (the
    channel's name, its samples [m], the sample rate [Hz]), for the figures."""
    from . import lattice, settling
    from .simulate import make_protocol, simulate

    reference = faulty_bearing(machine)
    bearing, kinds = reference.bearing, tuple(dict.fromkeys(d.kind for d in reference.defects))
    transient = settling.settled_over(machine, [speed])
    record = lattice.resolving_record(bearing, speed, kinds)
    protocol = make_protocol(speed, transient_seconds=transient.seconds, record_seconds=record)
    parsed = [analysis.parse_line(label) for label in lines]
    freqs = [float(line.frequency(bearing, speed)) for line in parsed]
    band = lattice.band_for(freqs, record, protocol.sample_rate)
    channel = mc.coordinate_names(machine)[int(mc.layout(machine).translation(reference.node)[1])]
    out: dict = {"protocol": protocol.as_dict(), "transient": transient.as_dict()}
    for tag, m in (("before", machine), ("after", designed)):
        run = simulate(m, speed, protocol=protocol)
        x = np.asarray(run.channels[channel])
        if signals is not None:
            signals[tag] = (channel, x, protocol.sample_rate)
        fit = lattice.fit_lattice(
            x, np.asarray(run.absolute_time), bearing, speed, kinds, f_max=band, extra=parsed
        )
        found = {}
        for label, line in zip(lines, parsed, strict=True):
            e = fit.estimate(line, bearing.n_balls)
            if e is not None:
                found[label] = (e.amplitude, e.uncertainty)
        j, sigma = objective_with_uncertainty(found)
        out[tag] = {
            "lines": {k: {"amplitude_m": a, "uncertainty_m": u} for k, (a, u) in found.items()},
            "objective_m": j,
            "objective_uncertainty_m": sigma,
        }
    out["verdict"] = verdict(
        (out["before"]["objective_m"], out["before"]["objective_uncertainty_m"]),
        (out["after"]["objective_m"], out["after"]["objective_uncertainty_m"]),
    )
    return out


__all__ = [
    "DEFAULT_LINES",
    "damper_index",
    "damper_paths",
    "design",
    "faulty_bearing",
    "line_amplitudes",
    "objective_with_uncertainty",
    "sensitivities",
    "verdict",
    "verify",
]
