"""Fixed-step explicit Runge–Kutta integration as data, run by ``lax.scan``.

A method is a Butcher tableau (numpy, checked on construction); :func:`rk_step` is the one generic
step; :func:`integrate` runs ``n_samples`` outer scan iterations of ``steps_per_sample`` inner
steps each and returns the state after each outer iteration (decimated output). Time is computed
from the integer step index, t_n = n dt, never accumulated, so the shaft, cage and defect phases
stay exact over millions of steps. A vector field may take its time-only values (angles, say)
from an ``inputs`` function, which :func:`integrate` evaluates once per stage time and carries.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np


class ButcherTableau(NamedTuple):
    """Explicit RK method: stages c, strictly lower-triangular a, weights b."""

    c: np.ndarray
    a: np.ndarray
    b: np.ndarray
    order: int

    def check(self) -> ButcherTableau:
        a, b, c = np.asarray(self.a), np.asarray(self.b), np.asarray(self.c)
        s = len(b)
        assert a.shape == (s, s) and c.shape == (s,), "tableau shapes"
        assert np.allclose(np.triu(a), 0.0), "explicit methods need a strictly lower-triangular a"
        assert np.allclose(a.sum(axis=1), c), "row sums of a must equal c"
        assert np.isclose(b.sum(), 1.0), "weights must sum to 1"
        return self


RK4 = ButcherTableau(
    c=np.array([0.0, 0.5, 0.5, 1.0]),
    a=np.array([[0.0, 0, 0, 0], [0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 1.0, 0]]),
    b=np.array([1.0, 2.0, 2.0, 1.0]) / 6.0,
    order=4,
).check()


VectorField = Callable[..., jax.Array]  # f(t [s], y, args) -> dy/dt, or f(t, y, args, u)


class Trig(NamedTuple):
    """The cos and sin of a vector of angles (each (A,), or (S, A) stacked over stage times)."""

    cos: jax.Array
    sin: jax.Array


class RotatingInputs(NamedTuple):
    """Time inputs that are the cos and sin (:class:`Trig`) of angles linear in time,
    ``angles(t, args)`` (A,) [rad] turning at ``rates(args)`` (A,) [rad/s]: evaluated once per
    step and carried to the step's other stage times by angle addition with the constant
    rotations cos, sin(rate c dt), which :func:`integrate` computes once before its loop
    (RK4: one evaluation where three stage times would take three)."""

    angles: Callable[[Any, Any], jax.Array]
    rates: Callable[[Any], jax.Array]


# inputs(t [s], args) -> a pytree of time-only values, or a RotatingInputs
TimeInputs = Callable[[Any, Any], Any] | RotatingInputs


def stage_times(tableau: ButcherTableau) -> tuple[np.ndarray, tuple[int, ...]]:
    """The distinct stage offsets c (in units of dt) and, per stage, the index of its offset
    (RK4: offsets (0, 1/2, 1), stages (0, 1, 1, 2))."""
    offsets, index = np.unique(np.asarray(tableau.c, dtype=float), return_inverse=True)
    return offsets, tuple(int(i) for i in index)


def stage_rotations(inputs: RotatingInputs, tableau: ButcherTableau, dt, args) -> Trig:
    """cos and sin (S - 1, A) of each angle's turn from a step's start to each distinct stage
    time after it (rate c dt; the first offset is c = 0, no turn)."""
    offsets, _ = stage_times(tableau)
    turn = jnp.asarray(offsets[1:])[:, None] * dt * inputs.rates(args)[None, :]
    return Trig(jnp.cos(turn), jnp.sin(turn))


def step_inputs(inputs: TimeInputs, tableau: ButcherTableau, t, dt, args, rotations=None):
    """``inputs`` at the distinct stage times t + c dt of one step, stacked on a leading axis:
    one vectorised evaluation (``vmap``), or for :class:`RotatingInputs` one evaluation at t
    turned by ``rotations`` (:func:`stage_rotations`, computed here when not given)."""
    if isinstance(inputs, RotatingInputs):
        turn = stage_rotations(inputs, tableau, dt, args) if rotations is None else rotations
        assert stage_times(tableau)[0][0] == 0.0, "rotating inputs start at the step's time"
        a = inputs.angles(t, args)
        c, s = jnp.cos(a)[None, :], jnp.sin(a)[None, :]
        cos = jnp.concatenate([c, c * turn.cos - s * turn.sin])
        return Trig(cos, jnp.concatenate([s, s * turn.cos + c * turn.sin]))
    offsets, _ = stage_times(tableau)
    times = t + jnp.asarray(offsets) * dt
    return jax.vmap(inputs, in_axes=(0, None))(times, args)


def rk_step(f: VectorField, tableau: ButcherTableau, t, y, dt, args, u=None):
    """One explicit RK step from (t, y) of size dt; ``f(t, y, args)``, or ``f(t, y, args, u_i)``
    when ``u`` (from :func:`step_inputs`) gives the time-only inputs of each stage."""
    _, index = stage_times(tableau)
    ks = []
    for i in range(len(tableau.b)):
        yi = y
        for j, aij in enumerate(tableau.a[i][:i]):
            if aij != 0.0:
                yi = yi + (dt * aij) * ks[j]
        ti = t + tableau.c[i] * dt
        if u is None:
            ks.append(f(ti, yi, args))
        else:
            ks.append(f(ti, yi, args, jax.tree.map(lambda a, i=index[i]: a[i], u)))
    incr = sum(float(bi) * k for bi, k in zip(tableau.b, ks, strict=True) if bi != 0.0)
    return y + dt * incr


def integrate(
    f: VectorField,
    y0,
    first_step,
    dt: float,
    n_samples: int,
    steps_per_sample: int,
    args,
    tableau: ButcherTableau = RK4,
    t0=0.0,
    inputs: TimeInputs | None = None,
    skip_samples: int = 0,
):
    """Advance ``(skip_samples + n_samples) * steps_per_sample`` steps from step index
    ``first_step``.

    Returns ``(y_final, samples)`` with ``samples[i]`` the state after
    ``(skip_samples + i + 1) * steps_per_sample`` steps; the time of step n is ``t0 + n * dt``.
    ``first_step`` may be traced (an integer array), so chunks reuse one compilation.

    ``skip_samples``: outer iterations run first and not returned (a transient), in the same
    loop as the samples: one copy of the step in the program, where a separate transient loop
    would be a second copy for XLA to compile. The samples are written into a buffer carried by
    the loop (index ``max(i - skip_samples, 0)``), so the memory is that of the samples alone.

    ``inputs(t, args)``: the vector field's time-only values (angles, say), then passed as
    ``f(t, y, args, u)``; or a :class:`RotatingInputs` (their trig once per step). They are
    evaluated for the next step's stage times inside each step
    and carried by the scan, so that each is computed once per stage time, in one vectorised
    block, and read by every stage that needs it (XLA would otherwise recompute them inside
    each fused consumer).
    """
    first_step = jnp.asarray(first_step)
    rotations = None  # of rotating inputs: once, outside the loop
    if isinstance(inputs, RotatingInputs):
        rotations = stage_rotations(inputs, tableau, dt, args)

    def inputs_at(n):  # of step n; None (an empty pytree in the carry) without ``inputs``
        if inputs is None:
            return None
        return step_inputs(inputs, tableau, t0 + n * dt, dt, args, rotations)

    def inner(carry, n):
        y, u = carry
        return (rk_step(f, tableau, t0 + n * dt, y, dt, args, u), inputs_at(n + 1)), None

    def block(carry, i):  # the steps of outer iteration i
        steps = first_step + i * steps_per_sample + jnp.arange(steps_per_sample)
        carry, _ = jax.lax.scan(inner, carry, steps)
        return carry

    carry0 = (y0, inputs_at(first_step))
    if not skip_samples:

        def sampled(carry, i):
            carry = block(carry, i)
            return carry, carry[0]

        (y, _), samples = jax.lax.scan(sampled, carry0, jnp.arange(n_samples))
        return y, samples

    def written(state, i):
        carry, samples = state
        carry = block(carry, i)
        slot = jnp.maximum(i - skip_samples, 0)  # the transient overwrites slot 0
        return (carry, jax.lax.dynamic_update_index_in_dim(samples, carry[0], slot, 0)), None

    samples0 = jnp.zeros((n_samples, *jnp.shape(y0)), jnp.result_type(y0))
    ((y, _), samples), _ = jax.lax.scan(
        written, (carry0, samples0), jnp.arange(skip_samples + n_samples)
    )
    return y, samples
