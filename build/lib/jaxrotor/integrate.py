"""Fixed-step explicit Runge–Kutta integration as data, run by ``lax.scan``.

A method is a Butcher tableau (numpy, checked on construction); :func:`rk_step` is the one generic
step; :func:`integrate` runs ``n_samples`` outer scan iterations of ``steps_per_sample`` inner
steps each and returns the state after each outer iteration (decimated output). Time is computed
from the integer step index, t_n = n dt, never accumulated, so the shaft, cage and defect phases
stay exact over millions of steps.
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


VectorField = Callable[[Any, jax.Array, Any], jax.Array]  # f(t [s], y, args) -> dy/dt


def rk_step(f: VectorField, tableau: ButcherTableau, t, y, dt, args):
    """One explicit RK step from (t, y) of size dt; ``f(t, y, args)``."""
    ks = []
    for i in range(len(tableau.b)):
        yi = y
        for j, aij in enumerate(tableau.a[i][:i]):
            if aij != 0.0:
                yi = yi + (dt * aij) * ks[j]
        ks.append(f(t + tableau.c[i] * dt, yi, args))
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
):
    """Advance ``n_samples * steps_per_sample`` steps from step index ``first_step``.

    Returns ``(y_final, samples)`` with ``samples[i]`` the state after
    ``(i + 1) * steps_per_sample`` steps; the time of step n is ``t0 + n * dt``.
    ``first_step`` may be traced (an integer array), so chunks reuse one compilation.
    """
    first_step = jnp.asarray(first_step)

    def inner(y, n):
        return rk_step(f, tableau, t0 + n * dt, y, dt, args), None

    def outer(y, i):
        steps = first_step + i * steps_per_sample + jnp.arange(steps_per_sample)
        y, _ = jax.lax.scan(inner, y, steps)
        return y, y

    return jax.lax.scan(outer, y0, jnp.arange(n_samples))
