"""Damper design by gradients: optax over log-parameters within bounds, smooth constraints.

Each design variable p in [lo, hi] is p = lo (hi/lo)^sigmoid(u): the bounds hold at every iterate
by construction and the optimizer moves in log space. The loss is J/J_0 plus smooth penalties:

- journal eccentricity: the smooth maximum (log-sum-exp) of eps over the record stays below
  ``eccentricity_limit`` (e.g. 0.8);
- static sag: the journal's static eccentricity (from the static equilibrium) stays below the
  same limit, so the damper is not resting on its wall.

Penalty = weight * softplus((g - limit)/width)^2, zero well inside, smooth everywhere. One
jitted step (forward-mode gradient, ``jax.jacfwd``) is reused for every iteration.

Any system with a damper: a :class:`jaxrotor.Machine` (the variables its paths,
``supports.2.damper.viscosity``) or the paper's parameters (``damper.viscosity``). The design is
then checked by longer concrete runs (:func:`verify`) and under the other damper models
(:func:`model_robustness`).
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import optax

from jaxrotor.errors import CallError, ParameterError
from jaxrotor.gradients.sensitivity import FaultLineObjective, evaluate
from jaxrotor.model.machines import as_machine, damper_paths
from jaxrotor.model.params import get, replace

# by a damper variable's name (the last part of its path)
DEFAULT_BOUNDS = {
    "radial_clearance": (4.0e-5, 2.5e-4),
    "retainer_stiffness": (5.0e5, 2.0e7),
    "viscosity": (2.0e-3, 0.2),
}
UNITS = {
    "radial_clearance": "m",
    "retainer_stiffness": "N/m",
    "viscosity": "Pa s",
    "length": "m",
    "radius": "m",
    "journal_mass": "kg",
}


def unit_of(path: str) -> str:
    """The SI unit of a damper variable's path (:data:`UNITS`, by its last part), or ''."""
    return UNITS.get(path.split(".")[-1], "")


def bounds_for(wrt, bounds: dict | None) -> np.ndarray:
    """(len(wrt), 2) bounds [SI]: each path's from ``bounds`` by its path or its name (the
    path's last part), else :data:`DEFAULT_BOUNDS`; 0 < lo < hi for each."""
    bounds = bounds or {}
    rows = []
    for p in wrt:
        name = p.split(".")[-1]
        box = bounds.get(p, bounds.get(name, DEFAULT_BOUNDS.get(name)))
        if box is None:
            raise ParameterError(f"bounds: none for {p!r}; give (lo, hi) in its SI unit")
        rows.append(box)
    b = np.array(rows, float)
    if np.any(b[:, 0] <= 0) or np.any(b[:, 1] <= b[:, 0]):
        given = dict(zip(wrt, b.tolist(), strict=True))
        raise ParameterError(f"bounds must be 0 < lo < hi for every variable: {given}")
    return b


def to_physical(u, bounds):
    lo, hi = jnp.log(bounds[:, 0]), jnp.log(bounds[:, 1])
    return jnp.exp(lo + (hi - lo) * jax.nn.sigmoid(u))


def to_unconstrained(p, bounds):
    lo, hi = np.log(bounds[:, 0]), np.log(bounds[:, 1])
    z = (np.log(p) - lo) / (hi - lo)
    z = np.clip(z, 1e-6, 1 - 1e-6)
    return jnp.asarray(np.log(z / (1 - z)))


def _penalty(g, limit, width=0.02, weight=10.0):
    return weight * jax.nn.softplus((g - limit) / width) ** 2 * width**2 / 0.01**2


def minimise(terms, u0, wrt, steps, optimizer, eccentricity_limit, progress):
    """The loop shared by every design: ``terms(u) -> (J, eps_max, sag, v)`` of the sigmoid-log
    coordinates u; the loss J/J_0 + penalties, one jitted forward-mode step reused for every
    iteration. Returns ``(J_0, history)``, one record per iteration."""
    j0 = float(jax.jit(lambda u: terms(u)[0])(u0))

    def loss(u):
        value, eps_max, sag, v = terms(u)
        total = (
            value / j0 + _penalty(eps_max, eccentricity_limit) + _penalty(sag, eccentricity_limit)
        )
        return total, (value, eps_max, sag, v)

    def loss_twice(x):  # (loss, (loss, terms)): one evaluation, the second without tangents
        out = loss(x)
        return out[0], out

    def step(u, state):
        grad, (total, aux) = jax.jacfwd(loss_twice, has_aux=True)(u)
        updates, state = optimizer.update(grad, state, u)
        return optax.apply_updates(u, updates), state, total, aux, grad

    step = jax.jit(step)
    state = optimizer.init(u0)
    u, history, start = u0, [], time.perf_counter()
    for k in range(steps):
        u_new, state, total, (value, eps_max, sag, v), grad = step(u, state)
        rec = {
            "iteration": k,
            "loss": float(total),
            "objective": float(value),
            "relative_objective": float(value) / j0,
            "max_eccentricity": float(eps_max),
            "static_sag": float(sag),
            "gradient_norm": float(jnp.linalg.norm(grad)),
            "params": {p: float(x) for p, x in zip(wrt, np.asarray(v), strict=True)},
            "elapsed_s": time.perf_counter() - start,
        }
        history.append(rec)
        if progress is not None:
            progress(rec)
        u = u_new
    return j0, history


def with_values(tree, wrt, values):
    """``tree`` with the leaf at each dotted path of ``wrt`` set to the matching ``values``."""
    for i, path in enumerate(wrt):
        tree = replace(tree, path, values[i])
    return tree


def as_floats(tree):
    """``tree`` with its scalar arrays as Python floats (a design result, ready to save)."""
    return jax.tree_util.tree_map(
        lambda x: float(x) if isinstance(x, jax.Array) and x.ndim == 0 else x, tree
    )


def static_eccentricity(system, speed):
    """The largest eccentricity ratio [-] of a damper journal at the system's static
    equilibrium at ``speed`` [rad/s] (its sag on the retainer spring; 0 without a damper);
    traceable."""
    from jaxrotor.runs.simulate import _initial, _observe_start, build_model

    model = build_model(system, speed)
    seen = _observe_start(model, _initial(model, "equilibrium"))
    ratios = [x for k, x in seen.items() if k.endswith("_eccentricity_ratio")]
    return jnp.max(jnp.stack(ratios)) if ratios else jnp.zeros(())


def smooth_max(x, width=0.01):
    """A smooth maximum of ``x`` (log-sum-exp at ``width``), within ``width`` ln n of max."""
    return width * jax.scipy.special.logsumexp(x / width) - width * jnp.log(x.shape[0])


@dataclasses.dataclass
class DesignResult:
    params: Any  # the final design: the system it was given (a Machine or SystemParams)
    history: list  # one dict per iteration
    initial_objective: float
    final_objective: float
    wrt: tuple


def design(
    objective: FaultLineObjective,
    system,
    *,
    wrt=None,
    bounds: dict | None = None,
    steps: int = 20,
    optimizer=None,
    eccentricity_limit: float = 0.8,
    progress=None,
) -> DesignResult:
    """Minimise the fault-line objective over the damper variables ``wrt`` of ``system`` (a
    machine or the paper's parameters; paths, default :func:`jaxrotor.model.machines.damper_paths`)
    within ``bounds`` ({path or name: (lo, hi)} [SI], default :data:`DEFAULT_BOUNDS`).

    ``optimizer``: any optax ``GradientTransformation`` (default ``optax.adam(0.2)``, in the
    sigmoid-log coordinates). ``progress`` (None: silent): called after every iteration with its
    record (the dict appended to ``history``: objective, loss, parameters [SI], gradient norm).
    """
    if progress is not None and not callable(progress):
        raise CallError(f"progress = {progress!r}; allowed: None or a callable")
    if not any(s.has_film for s in as_machine(system).supports):
        raise ParameterError("design needs a damper: the system has none (no film to tune)")
    wrt = tuple(wrt) if wrt is not None else damper_paths(system)
    b = bounds_for(wrt, bounds)
    bj = jnp.asarray(b)
    optimizer = optimizer or optax.adam(0.2)

    def terms(u):
        v = to_physical(u, bj)
        q = with_values(system, wrt, v)
        value, _, details = evaluate(objective, q, return_details=True)
        eps = jnp.concatenate([res.channels["journal_eccentricity_ratio"] for res, _ in details])
        eps_max = smooth_max(eps)
        sag = static_eccentricity(q, objective.speeds[0])
        return value, eps_max, sag, v

    u0 = to_unconstrained(np.array([float(get(system, p)) for p in wrt]), b)
    j0, history = minimise(terms, u0, wrt, steps, optimizer, eccentricity_limit, progress)
    best = min(history, key=lambda r: r["loss"])
    final = as_floats(with_values(system, wrt, jnp.asarray([best["params"][p] for p in wrt])))
    return DesignResult(final, history, j0, best["objective"], tuple(wrt))


# ----------------------------------------------------------------------------- verification


def objective_with_uncertainty(estimates: dict, mean: bool = False) -> tuple[float, float]:
    """(J, sigma_J) of J = sqrt(c sum a_i^2) of line estimates {label: (a_i, sigma_i)}, c = 1
    (the objective's J, the default) or 1/n (their RMS, ``mean``): sigma_J = c sqrt(sum (a_i
    sigma_i)^2) / J (first order, independent errors)."""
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


def verification_protocol(system, speed: float, transient_periods: float | None = None):
    """(protocol, transient) of a verification run at ``speed`` [rad/s]: the settled transient
    (:func:`jaxrotor.linear.settling.settled_over`), or ``transient_periods`` shaft periods, then a
    record that resolves the reference bearing's lattice (:func:`jaxrotor.lines.lattice
    .resolving_record`)."""
    from jaxrotor.linear import settling
    from jaxrotor.lines import lattice
    from jaxrotor.model import machine as mc
    from jaxrotor.runs.simulate import make_protocol

    machine = as_machine(system)
    reference, kinds = mc.reference_bearing(machine)
    if reference is None:
        raise ParameterError(f"{machine.name}: no ball bearing whose lines could be verified")
    if transient_periods is None:
        transient = settling.settled_over(system, [speed])
    else:
        transient = settling.given_transient(speed, transient_periods, None)
    record = lattice.resolving_record(reference.bearing, speed, kinds)
    protocol = make_protocol(speed, transient_seconds=transient.seconds, record_seconds=record)
    return protocol, transient


def verify(
    objective: FaultLineObjective,
    initial,
    final,
    *,
    transient_periods: float | None = None,
    signals: dict | None = None,
) -> dict:
    """The design checked by concrete runs longer than the objective's, at each of its speeds
    (:func:`verification_protocol`): the objective's lines measured at their exact frequencies
    (its quantity) and fitted by the lattice estimator in its channel's displacement, with
    their one-sigma uncertainty; J and sigma_J (:func:`objective_with_uncertainty`) and the
    :func:`verdict`, before and after. Returns ``{str(speed): {"before", "after", "verdict",
    "protocol", "transient"}}``. ``signals``: a dict that receives ``(speed, tag)`` -> (the
    channel's samples [m], the sample rate [Hz]) for the figures."""
    from jaxrotor.gradients.sensitivity import line_amplitudes
    from jaxrotor.lines import analysis, lattice
    from jaxrotor.model import machine as mc
    from jaxrotor.runs.simulate import simulate

    out = {}
    for speed in objective.speeds:
        protocol, transient = verification_protocol(initial, speed, transient_periods)
        row: dict = {"protocol": protocol.as_dict(), "transient": transient.as_dict()}
        for tag, system in (("before", initial), ("after", final)):
            run = simulate(system, speed, protocol=protocol)
            reference, kinds = mc.reference_bearing(run.machine)
            assert reference is not None  # verification_protocol refused a machine without
            bearing = reference.bearing
            x = np.asarray(run.channels[objective.channel])
            if signals is not None:
                signals[(speed, tag)] = (x, protocol.sample_rate)
            amps = np.asarray(line_amplitudes(run, objective, speed))
            parsed = [analysis.parse_line(label) for label in objective.lines]
            freqs = [float(line.frequency(bearing, speed)) for line in parsed]
            band = lattice.band_for(freqs, protocol.record_seconds, protocol.sample_rate)
            fit = lattice.fit_lattice(
                x, np.asarray(run.absolute_time), bearing, speed, kinds, f_max=band, extra=parsed
            )
            estimates, rows = {}, {}
            for label, line, a, f in zip(objective.lines, parsed, amps, freqs, strict=True):
                e = fit.estimate(line, bearing.n_balls)
                if e is not None:
                    estimates[label] = {"amplitude_m": e.amplitude, "uncertainty_m": e.uncertainty}
                sigma = float(a) if e is None else e.uncertainty  # unreached: its own size
                if objective.quantity == "acceleration":
                    sigma *= (2 * np.pi * f) ** 2
                rows[label] = (float(a), sigma)
            j, sigma_j = objective_with_uncertainty(rows)
            row[tag] = {
                "line_amplitudes": {
                    k: float(v) for k, v in zip(objective.lines, amps, strict=True)
                },
                "line_estimates": estimates,
                "objective": j,
                "objective_uncertainty": sigma_j,
                "max_eccentricity_ratio": run.diagnostics["max_eccentricity_ratio"],
            }
        row["verdict"] = verdict(
            (row["before"]["objective"], row["before"]["objective_uncertainty"]),
            (row["after"]["objective"], row["after"]["objective_uncertainty"]),
        )
        out[str(speed)] = row
    return out


DAMPER_MODELS = {  # name -> (film, inertia, end_seal)
    "pi film": ("pi", False, 0.0),
    "full film": ("full", False, 0.0),
    "pi film + fluid inertia": ("pi", True, 0.0),
    "pi film + end seals (sigma_e = 1)": ("pi", False, 1.0),
}


def model_robustness(objective: FaultLineObjective, initial, final) -> dict:
    """The objective [m] of the initial and the final design under each of :data:`DAMPER_MODELS`
    (every damper of the system set to it, :func:`jaxrotor.model.machine.with_model`; the
    objective's short protocol): how much of the design's gain survives a different damper model.
    ``{name: {"initial", "final", "ratio", "design_model"}}``; the design's own model is
    marked."""
    from jaxrotor.model import machine as mc

    own = next(s.damper for s in as_machine(initial).supports if s.has_film)
    own = (own.film, own.inertia, float(own.end_seal))
    out = {}
    for name, (film, inertia, seal) in DAMPER_MODELS.items():
        choices = {"damper.film": film, "damper.inertia": inertia, "damper.end_seal": seal}
        row = {}
        for tag, system in (("initial", initial), ("final", final)):
            machine, _ = mc.with_model(as_machine(system), choices)
            row[tag] = float(np.asarray(evaluate(objective, machine)))
        row["ratio"] = row["final"] / row["initial"]
        row["design_model"] = (film, inertia, seal) == own
        out[name] = row
    return out
