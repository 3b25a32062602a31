"""The ball contact law Q(delta) and its inverse (paper Eqs. 5-10, read as docs/model.md).

A ball's load-approach law: the geometric approach delta [m] of the inner race towards the outer
race, along the ball's direction, as a function of the inner-contact load Q [N],

    delta(Q) = a_i Q^(2/3) + a_o (Q + F_c)^(2/3) - a_o F_c^(2/3) - C_i Q^-p - C_o (Q + F_c)^-p,

two Hertz contacts in series with the outer one also carrying the centrifugal load F_c, minus the
two Hamrock-Dowson central films h = C Q^-p (p = 0.067). delta(Q) is strictly increasing, so the
load of a ball is unique for every approach; its tangent stiffness dQ/d delta is exactly the
series stiffness of Eqs. 5, 7-9.

This module inverts that law, at every ball and RK4 stage:

- dry law (C_i = C_o = 0): 4 Newton steps with square roots only;
- EHL law: ln Q read from a per-run table against xi = asinh(delta / (C_i + C_o)) by quintic
  Hermite interpolation, then 0 or 1 Halley steps (the table choice ``bearing.ehl_table``,
  :data:`EHL_TABLES`);
- derivatives by the implicit function theorem (``jax.custom_jvp``): the solver's iterations are
  never differentiated, and dQ/d delta is exactly Eq. 9.

All loads in N, approaches and films in m.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
from jax.custom_derivatives import SymbolicZero

from jaxrotor.model.choices import EHL_TABLE_NAMES


class EhlTable(NamedTuple):
    """How the EHL load-approach law is inverted (:mod:`jaxrotor.model.contact`): ``nodes`` of the
    per-run table of ln Q, then ``halley_steps`` Halley steps."""

    nodes: int
    halley_steps: int


# bearing.ehl_table -> its inversion. 'fine' (the default; 393 KB, built in ~25 ms per run): the
# quintic Hermite read alone is within ~3e-14, no iteration, the fastest when trajectories run one
# per kernel (a CPU). 'coarse' (16 KB): within ~1e-7, then one Halley step (cubic convergence)
# reaches rounding; it stays in cache when vmap interleaves many trajectories, each with its own
# table (wide batches on a GPU). Both within 1e-12 of the exact law (tests/test_contact.py).
EHL_TABLES: dict[str, EhlTable] = {
    "coarse": EhlTable(nodes=1024, halley_steps=1),
    "fine": EhlTable(nodes=16384, halley_steps=0),
}
assert tuple(EHL_TABLES) == EHL_TABLE_NAMES  # the command's choices (jaxrotor.model.choices)

FILM_LOAD_EXPONENT = 0.067  # h ∝ Q^-0.067 (Hamrock–Dowson, paper Eq. 6)


class ContactLaw(NamedTuple):
    """Constants of the ball load–approach law at one speed (computed once per run).

    Dry part (docs/model.md, Eq. 5), with a_i = K_i^(-2/3), a_o = K_o^(-2/3):
        delta_H(Q) = a_i Q^(2/3) + a_o (Q + F_c)^(2/3) - a_o F_c^(2/3).
    Films (docs/model.md, Eqs. 5-10): delta = delta_H(Q) - C_i Q^-p - C_o (Q + F_c)^-p,
    p = 0.067; C_i = C_o = 0 for the dry law. The reference delta = 0 is the dry contact onset
    with the ball seated on the outer race by F_c (mu_b is the running clearance).

    ``guess_table`` (EHL only) tabulates the inverse law Q(delta) (:func:`make_contact_law`); it is
    never differentiated (derivatives come from the implicit function theorem).
    """

    inner_stiffness: jax.Array  # K_i [N/m^1.5]
    outer_stiffness: jax.Array  # K_o [N/m^1.5]
    centrifugal: jax.Array  # F_c [N]
    inner_film: jax.Array  # C_i [m N^p]
    outer_film: jax.Array  # C_o [m N^p]
    inner_compliance: jax.Array  # a_i = K_i^(-2/3) [m N^(-2/3)]
    outer_compliance: jax.Array  # a_o = K_o^(-2/3) [m N^(-2/3)]
    seated_offset: jax.Array  # a_o F_c^(2/3) [m]
    guess_table: jax.Array  # (nodes, 3): the tabulated inverse law, see _film_guess


def make_contact_law(
    inner_stiffness, outer_stiffness, centrifugal, inner_film, outer_film, table: str | None = None
) -> ContactLaw:
    """The law from its constants: Hertz constants K_i, K_o [N/m^1.5], centrifugal load F_c [N],
    film coefficients C_i, C_o [m N^p] (zero for the dry law). ``table`` names the EHL inverse
    table of :data:`EHL_TABLES` ('fine' or 'coarse'; None for the dry law)."""
    a_i = inner_stiffness ** (-2.0 / 3.0)
    a_o = outer_stiffness ** (-2.0 / 3.0)
    law = ContactLaw(
        inner_stiffness,
        outer_stiffness,
        centrifugal,
        inner_film,
        outer_film,
        a_i,
        a_o,
        a_o * centrifugal ** (2.0 / 3.0),
        jnp.zeros((2, 3)),
    )
    if table is not None:
        nodes = EHL_TABLES[table].nodes
        law = law._replace(guess_table=_film_guess_table(jax.lax.stop_gradient(law), nodes))
    return law


_TINY_LOAD = 1e-300
_P = FILM_LOAD_EXPONENT


class _LawPowers(NamedTuple):
    q: jax.Array  # Q [N] (floored at a tiny positive value)
    s: jax.Array  # Q + F_c [N], the outer contact's load
    q23: jax.Array  # Q^(2/3)
    s23: jax.Array  # (Q + F_c)^(2/3)
    qp: jax.Array  # Q^-p
    sp: jax.Array  # (Q + F_c)^-p


def _law_powers(load, law: ContactLaw) -> _LawPowers:
    """The powers of the load that the law and its derivatives use: 2 log + 4 exp per ball."""
    q = jnp.maximum(load, _TINY_LOAD)
    s = q + law.centrifugal
    log_q, log_s = jnp.log(q), jnp.log(s)
    return _LawPowers(
        q,
        s,
        jnp.exp(log_q * (2.0 / 3.0)),
        jnp.exp(log_s * (2.0 / 3.0)),
        jnp.exp(-_P * log_q),
        jnp.exp(-_P * log_s),
    )


def approach_of_load(load, law: ContactLaw, powers: _LawPowers | None = None):
    """Geometric approach delta(Q) [m] of a ball carrying inner-contact load Q [N] > 0."""
    w = powers or _law_powers(load, law)
    hertz = law.inner_compliance * w.q23 + law.outer_compliance * w.s23 - law.seated_offset
    return hertz - law.inner_film * w.qp - law.outer_film * w.sp


def tangent_compliance(load, law: ContactLaw, powers: _LawPowers | None = None):
    """d delta / dQ [m/N] = 1/k_H + 1/k_E,i + 1/k_E,o (Eqs. 5, 7, 8, 9 as corrected).

    k_H is Eq. 5 (inner and outer Hertz contacts in series, outer loaded by Q + F_c);
    k_E = Q/(0.067 h) is the magnitude of Eq. 7 for each film.
    """
    w = powers or _law_powers(load, law)
    hertz = (2.0 / 3.0) * (law.inner_compliance * w.q23 / w.q + law.outer_compliance * w.s23 / w.s)
    films = _P * (law.inner_film * w.qp / w.q + law.outer_film * w.sp / w.s)
    return hertz + films


def _approach_law_tangent(law: ContactLaw, d_law: ContactLaw, w: _LawPowers):
    """d delta at fixed Q for a tangent ``d_law`` of the law's constants (the JVP of
    :func:`approach_of_load` in its second argument, written out to share ``w``)."""
    ds_term = ((2.0 / 3.0) * law.outer_compliance * w.s23 + _P * law.outer_film * w.sp) / w.s
    return (
        d_law.inner_compliance * w.q23
        + d_law.outer_compliance * w.s23
        - d_law.seated_offset
        - d_law.inner_film * w.qp
        - d_law.outer_film * w.sp
        + ds_term * d_law.centrifugal
    )


def _dry_load(approach, law: ContactLaw, iterations: int):
    """Q for the dry law with square roots only.

    Unknowns y = Q^(2/3) (inner contact) and z = (Q+F_c)^(2/3) (outer): a_i y + a_o z = delta +
    a_o F_c^(2/3) is linear, so z(y) is explicit and the ball's balance y^1.5 + F_c = z^1.5 is
    one increasing equation in y, bracketed by [0, delta/a_i]. Newton starts from the F_c = 0
    solution delta/(a_i + a_o).
    """
    a_i, a_o, fc = law.inner_compliance, law.outer_compliance, law.centrifugal
    d = jnp.maximum(approach, 0.0)
    y_max = d / a_i
    rhs = d + law.seated_offset
    y = d / (a_i + a_o)
    for _ in range(iterations):
        z = (rhs - a_i * y) / a_o
        ry, rz = jnp.sqrt(y), jnp.sqrt(z)
        g = y * ry + fc - z * rz
        dg = 1.5 * (ry + rz * a_i / a_o)
        y = jnp.clip(y - g / jnp.maximum(dg, 1e-300), 0.0, y_max)
    return jnp.where(approach > 0.0, y * jnp.sqrt(y), 0.0)


def _film_load_from_estimate(approach, law: ContactLaw, iterations: int):
    """Q for the EHL law by damped Newton in w = ln Q from a closed-form estimate (robust, slow).

    Used once per run to build the solver's table (:func:`_film_guess_table`), with enough
    iterations to converge everywhere; delta(Q) is increasing, Q > 0 for every approach.
    """
    a_i, a_o = law.inner_compliance, law.outer_compliance
    # Start from the exact inverse of the reduced law delta = A Q^(2/3) - C Q^-p (F_c = 0,
    # C = C_i + C_o): with Q* = (C/A)^(1/(2/3+p)) and delta* = A Q*^(2/3) it reads
    # eta = x^(2/3) - x^-p (x = Q/Q*, eta = delta/delta*), whose inverse is close to
    # x = (1+eta)^1.5 for eta >= 0 and x = (1-eta)^(-1/p) for eta < 0 (both exact at 0 and ∞).
    film = jnp.maximum(law.inner_film + law.outer_film, 1e-300)
    a = a_i + a_o
    log_q_star = (jnp.log(film) - jnp.log(a)) / (2.0 / 3.0 + _P)
    eta = approach / (a * jnp.exp((2.0 / 3.0) * log_q_star))
    w = log_q_star + jnp.where(
        eta >= 0.0, 1.5 * jnp.log1p(jnp.maximum(eta, 0.0)), -jnp.log1p(jnp.maximum(-eta, 0.0)) / _P
    )

    def newton(_, w):
        g, dg, _ = _film_residual(w, approach, law)
        return w - jnp.clip(g / dg, -4.0, 4.0)

    return jnp.exp(jax.lax.fori_loop(0, iterations, newton, w))


def _film_residual(w, approach, law: ContactLaw):
    """g = delta(e^w) - approach [m] and its first two derivatives in w (all from 5 exp + 1 log)."""
    q = jnp.exp(w)
    s = q + law.centrifugal
    log_s = jnp.log(s)
    r = q / s  # d ln s / dw
    yi, yo = (
        law.inner_compliance * jnp.exp(w * (2.0 / 3.0)),
        law.outer_compliance * jnp.exp(log_s * (2.0 / 3.0)),
    )
    hi, ho = law.inner_film * jnp.exp(-_P * w), law.outer_film * jnp.exp(-_P * log_s)
    g = yi + yo - law.seated_offset - hi - ho - approach
    outer_1 = (2.0 / 3.0) * yo + _P * ho
    dg = (2.0 / 3.0) * yi + _P * hi + r * outer_1  # = Q d delta/dQ
    d2g = (
        (4.0 / 9.0) * yi
        - _P**2 * hi
        + r * (1.0 - r) * outer_1
        + r * r * ((4.0 / 9.0) * yo - _P**2 * ho)
    )
    return g, dg, d2g


# The EHL load is read from a per-run table of the exact inverse law: ln Q against
# xi = asinh(delta / s), s = C_i + C_o (the film scale), on uniform nodes over GUESS_XI.
# In xi the knee of the law (films and Hertz comparable, |delta| ~ s) is resolved evenly and both
# tails, ln Q ~ 1.5 ln delta in contact and ln Q ~ -(1/p) ln(-delta) out of it, are nearly
# straight. Each node holds ln Q and its first two derivatives (exact, from the implicit function
# theorem), and a quintic Hermite interpolant between nodes reads ln Q (tested against an
# independent solve). Beyond the table (loads below ~1e-40 N or above ~1e5 N) the value is
# extrapolated linearly; ``iterations`` Halley steps polish it to float64 precision anywhere.
# The table sizes and their Halley steps: EHL_TABLES.
GUESS_XI = (-10.0, 11.0)
_HALLEY_STEPS = {t.nodes: t.halley_steps for t in EHL_TABLES.values()}  # by table size


def _guess_step(nodes: int) -> float:
    return (GUESS_XI[1] - GUESS_XI[0]) / (nodes - 1)


def _film_scale(law: ContactLaw):
    return jnp.maximum(law.inner_film + law.outer_film, 1e-300)


def _asinh_coordinate(approach, scale):
    x = approach / scale
    return jnp.sign(x) * jnp.log(jnp.abs(x) + jnp.sqrt(x * x + 1.0))


def _film_guess_table(law: ContactLaw, nodes: int):
    """(nodes, 3): ln Q [ln N] at the nodes and its 1st and 2nd derivatives per node step."""
    step = _guess_step(nodes)
    xi = GUESS_XI[0] + step * jnp.arange(nodes)
    scale = _film_scale(law)
    approach = scale * jnp.sinh(xi)
    w = jnp.log(_film_load_from_estimate(approach, law, 60))
    g, dg, _ = _film_residual(w, approach, law)
    w = w - g / dg  # one more Newton step: converged to rounding
    _, dg, d2g = _film_residual(w, approach, law)
    w_d = 1.0 / dg  # d ln Q / d delta
    w_dd = -d2g * w_d**3
    d_xi, d2_xi = scale * jnp.cosh(xi), scale * jnp.sinh(xi)  # d delta / d xi, d2 delta / d xi2
    return jnp.stack([w, w_d * d_xi * step, (w_dd * d_xi**2 + w_d * d2_xi) * step**2], axis=-1)


def _table_nodes(law: ContactLaw) -> int:
    """The node count of the law's table (one law's (nodes, 3), or a stack's (k, nodes, 3))."""
    return law.guess_table.shape[-2]


def _film_guess(approach, law: ContactLaw):
    """ln Q from the table: quintic Hermite inside, linear beyond the ends. A stack of k laws
    (:func:`stack_laws`) reads row i of ``approach`` (k, N) from law i's table: one gather
    from the tables laid end to end."""
    nodes = _table_nodes(law)
    x = (_asinh_coordinate(approach, _film_scale(law)) - GUESS_XI[0]) / _guess_step(nodes)
    k = jnp.clip(jnp.floor(x), 0, nodes - 2)
    t = x - k
    k = k.astype(jnp.int32)
    table = law.guess_table
    if table.ndim == 3:  # a stack: law i's nodes start at row i * nodes
        k = k + (nodes * jnp.arange(table.shape[0], dtype=jnp.int32))[:, None]
        table = table.reshape(-1, table.shape[-1])
    lo, hi = jnp.take(table, k, axis=0), jnp.take(table, k + 1, axis=0)
    u = jnp.clip(t, 0.0, 1.0)
    u2 = u * u
    u3 = u2 * u
    v = 1.0 - u
    # quintic Hermite basis on [0, 1] (value, slope, curvature at both ends), factored
    b0 = v * v * v * (1.0 + 3.0 * u + 6.0 * u2)
    b1 = v * v * v * u * (1.0 + 3.0 * u)
    b2 = 0.5 * v * v * v * u2
    c0 = u3 * (10.0 - 15.0 * u + 6.0 * u2)
    c1 = u3 * v * (-4.0 + 3.0 * u)
    c2 = 0.5 * u3 * v * v
    w = (
        b0 * lo[..., 0]
        + b1 * lo[..., 1]
        + b2 * lo[..., 2]
        + c0 * hi[..., 0]
        + c1 * hi[..., 1]
        + c2 * hi[..., 2]
    )
    return (
        w
        + jnp.where(t < 0.0, lo[..., 1] * t, 0.0)
        + jnp.where(t > 1.0, hi[..., 1] * (t - 1.0), 0.0)
    )


def _film_load(approach, law: ContactLaw, iterations: int):
    """Q for the EHL law: the tabulated inverse, then ``iterations`` Halley steps in w = ln Q."""
    w = _film_guess(approach, law)
    for _ in range(iterations):
        g, dg, d2g = _film_residual(w, approach, law)
        w = w - jnp.clip(2.0 * g * dg / (2.0 * dg * dg - g * d2g), -4.0, 4.0)
    return jnp.exp(w)


@functools.partial(jax.custom_jvp, nondiff_argnums=(2, 3))
def _solve_load(approach, law: ContactLaw, iterations: int, film: bool):
    if film:
        return _film_load(approach, law, iterations)
    return _dry_load(approach, law, iterations)


def _zero_tangent(t) -> bool:
    return isinstance(t, SymbolicZero)


def _solve_load_jvp(iterations, film, primals, tangents):
    # Implicit function theorem on delta(Q) - approach = 0: dQ = k (d approach - d delta|_Q),
    # so the solver's iterations are never differentiated and dQ/d approach is exactly Eq. 9.
    # Symbolic zeros skip the terms that vanish (the law's constants do not vary in a static
    # equilibrium solve, or for a gradient with respect to damper parameters).
    approach, law = primals
    d_approach, d_law = tangents
    load = _solve_load(approach, law, iterations, film)
    w = _law_powers(load, law)  # shared by the law's tangent and the stiffness
    stiffness = tangent_stiffness(load, law, w)
    d_load = jnp.zeros_like(load) if _zero_tangent(d_approach) else stiffness * d_approach
    if not all(_zero_tangent(t) for t in d_law):
        d_law = ContactLaw(
            *(jnp.zeros_like(p) if _zero_tangent(t) else t for p, t in zip(law, d_law, strict=True))
        )
        d_delta = _approach_law_tangent(law, d_law, w)
        d_load = d_load - stiffness * jnp.where(load > 0.0, d_delta, 0.0)
    return load, d_load


_solve_load.defjvp(_solve_load_jvp, symbolic_zeros=True)


def tangent_stiffness(load, law: ContactLaw, powers: _LawPowers | None = None):
    """k_b = dQ/d delta [N/m] (Eq. 9); 0 for an unloaded dry contact."""
    compliance = tangent_compliance(load, law, powers)
    return jnp.where(load > 0.0, 1.0 / compliance, 0.0)


def stack_laws(laws) -> ContactLaw:
    """k contact laws of one kind (the same table size) as one, for approaches of shape (k, N):
    each constant (k, 1), the tables (k, nodes, 3). :func:`ball_load` of the stack equals each
    law's on its row (one solve for several bearings)."""
    stacked = [jnp.stack([jnp.asarray(c, float) for c in cs]) for cs in zip(*laws, strict=True)]
    return ContactLaw(*(c[:, None] for c in stacked[:-1]), guess_table=stacked[-1])


def ball_load(approach, law: ContactLaw, *, ehl: bool, iterations: int | None = None):
    """Inner-contact load Q [N] of a ball for a geometric approach ``approach`` [m].

    Unique for every approach: delta(Q) is strictly increasing. Dry (``ehl=False``): Q = 0 for
    approach <= 0. With the films Q > 0 for every approach (it decays like (-delta)^-15 out of
    contact). Derivatives come from the implicit function theorem, so dQ/d delta is exactly the
    series stiffness of Eq. 9 and gradients are finite at contact onset.

    ``iterations``: Newton steps of the dry solve (default 4), or Halley steps after the EHL
    table lookup (default: what ``bearing.ehl_table`` needs for 1e-12, 1 coarse, 0 fine).
    """
    if iterations is None:
        iterations = _HALLEY_STEPS[_table_nodes(law)] if ehl else 4
    return _solve_load(approach, law, iterations, bool(ehl))
