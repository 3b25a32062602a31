"""Damper design by gradients: optax over log-parameters within bounds, smooth constraints.

Each design variable p in [lo, hi] is p = lo (hi/lo)^sigmoid(u): the bounds hold at every iterate
by construction and the optimizer moves in log space. The loss is J/J_0 plus smooth penalties:

- journal eccentricity: the smooth maximum (log-sum-exp) of eps over the record stays below
  ``eccentricity_limit`` (e.g. 0.8);
- static sag: the journal's static eccentricity (from the static equilibrium) stays below the
  same limit, so the damper is not resting on its wall.

Penalty = weight * softplus((g - limit)/width)^2, zero well inside, smooth everywhere. One
jitted step (forward-mode gradient, ``jax.jacfwd``) is reused for every iteration.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import optax

from .errors import CallError, ParameterError
from .params import SystemParams, get, replace
from .sensitivity import FaultLineObjective, evaluate

DEFAULT_BOUNDS = {
    "damper.radial_clearance": (4.0e-5, 2.5e-4),
    "damper.retainer_stiffness": (5.0e5, 2.0e7),
    "damper.viscosity": (2.0e-3, 0.2),
}
UNITS = {
    "damper.radial_clearance": "m",
    "damper.retainer_stiffness": "N/m",
    "damper.viscosity": "Pa s",
    "damper.length": "m",
    "damper.radius": "m",
    "damper.journal_mass": "kg",
}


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
    from .simulate import _initial, _observe_start, build_model

    model = build_model(system, speed)
    seen = _observe_start(model, _initial(model, "equilibrium"))
    ratios = [x for k, x in seen.items() if k.endswith("_eccentricity_ratio")]
    return jnp.max(jnp.stack(ratios)) if ratios else jnp.zeros(())


def smooth_max(x, width=0.01):
    """A smooth maximum of ``x`` (log-sum-exp at ``width``), within ``width`` ln n of max."""
    return width * jax.scipy.special.logsumexp(x / width) - width * jnp.log(x.shape[0])


@dataclasses.dataclass
class DesignResult:
    params: Any  # the final design: SystemParams, or a Machine (jaxrotor.machine_design)
    history: list  # one dict per iteration
    initial_objective: float
    final_objective: float
    wrt: tuple


def design(
    objective: FaultLineObjective,
    params: SystemParams,
    *,
    wrt=("damper.radial_clearance", "damper.retainer_stiffness", "damper.viscosity"),
    bounds: dict | None = None,
    steps: int = 20,
    optimizer=None,
    eccentricity_limit: float = 0.8,
    progress=None,
) -> DesignResult:
    """Minimise the fault-line objective over the damper parameters ``wrt`` within ``bounds``.

    ``optimizer``: any optax ``GradientTransformation`` (default ``optax.adam(0.2)``, in the
    sigmoid-log coordinates). ``progress`` (None: silent): called after every iteration with its
    record (the dict appended to ``history``: objective, loss, parameters [SI], gradient norm).
    """
    if progress is not None and not callable(progress):
        raise CallError(f"progress = {progress!r}; allowed: None or a callable")
    if params.damper.location == "none":
        raise ParameterError("design needs a damper: params.damper.location must be 'A' or 'B'")
    bounds = {**DEFAULT_BOUNDS, **(bounds or {})}
    b = np.array([bounds[p] for p in wrt], float)
    if np.any(b[:, 0] <= 0) or np.any(b[:, 1] <= b[:, 0]):
        raise ParameterError(f"bounds must be 0 < lo < hi for every parameter: {bounds}")
    bj = jnp.asarray(b)
    optimizer = optimizer or optax.adam(0.2)

    def terms(u):
        v = to_physical(u, bj)
        q = with_values(params, wrt, v)
        value, _, details = evaluate(objective, q, return_details=True)
        eps = jnp.concatenate([res.channels["journal_eccentricity_ratio"] for res, _ in details])
        eps_max = smooth_max(eps)
        sag = static_eccentricity(q, objective.speeds[0])
        return value, eps_max, sag, v

    u0 = to_unconstrained(np.array([float(get(params, p)) for p in wrt]), b)
    j0, history = minimise(terms, u0, wrt, steps, optimizer, eccentricity_limit, progress)
    best = min(history, key=lambda r: r["loss"])
    final = as_floats(with_values(params, wrt, jnp.asarray([best["params"][p] for p in wrt])))
    return DesignResult(final, history, j0, best["objective"], tuple(wrt))
