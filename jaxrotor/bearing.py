"""Deep-groove ball bearing with an inner-race defect (paper Eqs. 5–17, read as MODEL-NOTES §1).

Pieces, in the order the force is built:

1. kinematics — cage and ball speeds, the characteristic frequencies FTF, BPFI, BPFO, BSF;
2. Hertz point-contact constants K [N/m^1.5] of the inner and outer contacts, derived from the
   geometry and the material (complete elliptic integrals; no hard-coded stiffness);
3. the centrifugal ball load F_c and the Hamrock–Dowson EHL central film h = C Q^-0.067 per contact;
4. the contact law Q(delta): the unique load of a ball for a geometric approach delta, dry Hertz or
   Hertz with both EHL films in series; its tangent stiffness is exactly Eq. 9;
5. the inner-race defect that turns with the shaft (rectangular, Eq. 17, or a smooth geometric
   profile);
6. the bearing force as a sum over balls (Eq. 11 as corrected), and per-ball loads.

All lengths in m, forces in N, angles in rad, speeds in rad/s.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .params import BearingParams, DefectParams

FILM_LOAD_EXPONENT = 0.067  # h ∝ Q^-0.067 (Hamrock–Dowson, paper Eq. 6)


# ----------------------------------------------------------------------------- 1. kinematics

def inner_raceway_radius(b: BearingParams):
    """Inner raceway (groove bottom) radius r = (d_m - D_b)/2 [m] (MODEL-NOTES on Eq. 16)."""
    return 0.5 * (b.pitch_diameter - b.ball_diameter)


def outer_raceway_radius(b: BearingParams):
    """Outer raceway (groove bottom) radius R = (d_m + D_b)/2 [m] (MODEL-NOTES on Eq. 16)."""
    return 0.5 * (b.pitch_diameter + b.ball_diameter)


def cage_speed_ratio(b: BearingParams):
    """omega_cage / omega_shaft = r/(R + r) = (1 - D_b/d_m)/2, outer race not rotating (Eq. 16)."""
    return 0.5 * (1.0 - b.ball_diameter / b.pitch_diameter)


class CharacteristicFrequencies(NamedTuple):
    """Bearing defect frequencies [Hz] at zero contact angle, outer race stationary."""

    shaft: float  # f
    cage: float  # FTF = f (1 - gamma)/2
    ball_pass_outer: float  # BPFO = N f (1 - gamma)/2 = N FTF (varying compliance frequency)
    ball_pass_inner: float  # BPFI = f_i = N f (1 + gamma)/2 (Eq. 19)
    ball_spin: float  # BSF = f d_m/(2 D_b) (1 - gamma^2)


def characteristic_frequencies(b: BearingParams, shaft_speed) -> CharacteristicFrequencies:
    """FTF, BPFO, BPFI, BSF [Hz] for a shaft speed [rad/s]; gamma = D_b/d_m."""
    f = shaft_speed / (2.0 * np.pi)
    gamma = b.ball_diameter / b.pitch_diameter
    n = b.n_balls
    return CharacteristicFrequencies(
        shaft=f,
        cage=0.5 * f * (1.0 - gamma),
        ball_pass_outer=0.5 * n * f * (1.0 - gamma),
        ball_pass_inner=0.5 * n * f * (1.0 + gamma),
        ball_spin=0.5 * f * b.pitch_diameter / b.ball_diameter * (1.0 - gamma**2),
    )


def entrainment_speed(b: BearingParams, shaft_speed):
    """Mean rolling (entrainment) speed u = omega d_m (1 - gamma^2)/4 [m/s] at both contacts.

    In pure rolling the inner race moves at (omega - omega_c) r and the outer at omega_c R relative
    to the ball centre; both equal this value.
    """
    gamma = b.ball_diameter / b.pitch_diameter
    return 0.25 * shaft_speed * b.pitch_diameter * (1.0 - gamma**2)


# ----------------------------------------------------------------------------- 2. Hertz contact

def complete_elliptic_integrals(m, iterations: int = 8):
    """(K(m), E(m)) of parameter m = k^2 in [0, 1) by the arithmetic–geometric mean.

    K = pi / (2 AGM(1, sqrt(1-m))); E = K (1 - sum_n 2^(n-1) c_n^2), c_0^2 = m. Quadratic
    convergence: 8 iterations reach float64 precision for m <= 1 - 1e-12.
    """
    a = jnp.ones_like(m)
    g = jnp.sqrt(1.0 - m)
    total = 0.5 * m
    power = 0.5
    for _ in range(iterations):
        c = 0.5 * (a - g)
        a, g = 0.5 * (a + g), jnp.sqrt(a * g)
        power = power * 2.0
        total = total + power * c**2
    k = 0.5 * np.pi / a
    return k, k * (1.0 - total)


class HertzContact(NamedTuple):
    """One elliptical point contact. Q = stiffness * delta^1.5."""

    stiffness: jax.Array  # K [N/m^1.5]
    ellipticity: jax.Array  # k = a/b >= 1 (transverse over rolling semi-axis)
    rolling_radius: jax.Array  # R_x [m], effective radius in the rolling direction
    transverse_radius: jax.Array  # R_y [m]


def hertz_point_contact(rolling_radius, transverse_radius, reduced_modulus, newton_iterations=30):
    """Hertz constant of a point contact with R_y >= R_x (Hamrock & Dowson's formulation).

    The ellipticity k = a/b solves R_y/R_x = (k^2 E(m) - K(m)) / (K(m) - E(m)), m = 1 - 1/k^2
    (Newton from the Hamrock–Brewe estimate k = 1.0339 (R_y/R_x)^0.636). Then
    delta = K(m) [9/(2 E(m) R) (Q/(pi k E'))^2]^(1/3), 1/R = 1/R_x + 1/R_y, i.e.
    Q = pi k E' sqrt(2 E(m) R / 9) K(m)^-1.5 delta^1.5. ``reduced_modulus`` is
    E' = 2/((1-nu_a^2)/E_a + (1-nu_b^2)/E_b) [Pa]. For R_x = R_y it is the sphere result
    Q = (4/3) E* sqrt(R) delta^1.5 with E* = E'/2.
    """
    rx, ry = jnp.asarray(rolling_radius), jnp.asarray(transverse_radius)
    ratio = ry / rx
    near_circular = ratio < 1.0 + 1e-9
    safe_ratio = jnp.where(near_circular, 2.0, ratio)

    def residual(log_k):
        k = jnp.exp(log_k)
        kk, ee = complete_elliptic_integrals(1.0 - 1.0 / k**2)
        return (k**2 * ee - kk) / (kk - ee) - safe_ratio

    def newton(_, log_k):
        r, dr = jax.jvp(residual, (log_k,), (jnp.ones_like(log_k),))
        return log_k - r / dr

    log_k0 = jnp.log(1.0339) + 0.636 * jnp.log(safe_ratio)
    log_k = jax.lax.fori_loop(0, newton_iterations, newton, log_k0)
    k = jnp.where(near_circular, 1.0, jnp.exp(log_k))
    kk, ee = complete_elliptic_integrals(jnp.where(near_circular, 0.0, 1.0 - 1.0 / k**2))
    r_eq = rx * ry / (rx + ry)
    stiffness = np.pi * k * reduced_modulus * jnp.sqrt(2.0 * ee * r_eq / 9.0) / kk**1.5
    return HertzContact(stiffness, k, rx, ry)


def reduced_modulus(b: BearingParams):
    """E' = E/(1 - nu^2) [Pa] for identical steel bodies (paper Eq. 6)."""
    return b.youngs_modulus / (1.0 - b.poisson_ratio**2)


def race_contacts(b: BearingParams) -> tuple[HertzContact, HertzContact]:
    """(inner, outer) Hertz contacts of a ball with its grooves (Harris' curvature sums).

    Inner: 1/R_x = 2/D_b + 1/r, 1/R_y = 2/D_b - 1/(f_i D_b); outer: 1/R_x = 2/D_b - 1/R,
    1/R_y = 2/D_b - 1/(f_o D_b), with r, R the raceway radii.
    """
    ball_curv = 2.0 / b.ball_diameter
    e_prime = reduced_modulus(b)
    inner = hertz_point_contact(
        1.0 / (ball_curv + 1.0 / inner_raceway_radius(b)),
        1.0 / (ball_curv - 1.0 / (b.inner_groove_curvature * b.ball_diameter)),
        e_prime,
    )
    outer = hertz_point_contact(
        1.0 / (ball_curv - 1.0 / outer_raceway_radius(b)),
        1.0 / (ball_curv - 1.0 / (b.outer_groove_curvature * b.ball_diameter)),
        e_prime,
    )
    return inner, outer


# ----------------------------------------------------------------------------- 3. loads on a ball

def ball_mass(b: BearingParams):
    """m_b = rho pi D_b^3 / 6 [kg]."""
    return b.ball_density * np.pi * b.ball_diameter**3 / 6.0


def centrifugal_load(b: BearingParams, shaft_speed):
    """F_c = m_b (d_m/2) omega_cage^2 [N], pressing each ball on the outer race (Eq. 5)."""
    omega_cage = cage_speed_ratio(b) * shaft_speed
    return 0.5 * ball_mass(b) * b.pitch_diameter * omega_cage**2


def film_coefficient(b: BearingParams, contact: HertzContact, shaft_speed):
    """C [m N^0.067] of the EHL central film h = C Q^-0.067 of one contact (paper Eq. 6).

    Hamrock–Dowson: h/R_x = 2.69 U^0.67 G^0.53 W^-0.067 (1 - 0.61 exp(-0.73 k)) with
    U = mu u/(E' R_x), G = alpha E', W = Q/(E' R_x^2), u the mean entrainment speed. (The paper's
    U = mu u/(2 E' R) uses u as the sum of both surface speeds, 2x ours: the same number.)
    """
    e_prime = reduced_modulus(b)
    rx = contact.rolling_radius
    u = jnp.abs(entrainment_speed(b, shaft_speed))
    speed_group = b.oil_viscosity * u / (e_prime * rx)
    material = b.pressure_viscosity * e_prime
    ellipticity_factor = 1.0 - 0.61 * jnp.exp(-0.73 * contact.ellipticity)
    return (2.69 * rx * speed_group**0.67 * material**0.53 * (e_prime * rx**2) ** FILM_LOAD_EXPONENT
            * ellipticity_factor)


class ContactLaw(NamedTuple):
    """Constants of the ball load–approach law at one speed (computed once per run).

    Dry part (MODEL-NOTES on Eq. 5), with a_i = K_i^(-2/3), a_o = K_o^(-2/3):
        delta_H(Q) = a_i Q^(2/3) + a_o (Q + F_c)^(2/3) - a_o F_c^(2/3).
    Films (MODEL-NOTES on Eqs. 5–10): delta = delta_H(Q) - C_i Q^-p - C_o (Q + F_c)^-p,
    p = 0.067; C_i = C_o = 0 for the dry law. The reference delta = 0 is the dry contact onset
    with the ball seated on the outer race by F_c (mu_b is the running clearance).

    ``guess_table`` (EHL only) tabulates the inverse law Q(delta) (see ``_film_guess``); it is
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


def contact_law(b: BearingParams, shaft_speed) -> ContactLaw:
    """The ball contact law of bearing ``b`` at ``shaft_speed`` [rad/s]."""
    inner, outer = race_contacts(b)
    f_c = centrifugal_load(b, shaft_speed)
    if b.contact_law == "ehl":
        c_i, c_o = film_coefficient(b, inner, shaft_speed), film_coefficient(b, outer, shaft_speed)
    else:
        c_i = c_o = jnp.zeros_like(inner.stiffness)
    a_i = inner.stiffness ** (-2.0 / 3.0)
    a_o = outer.stiffness ** (-2.0 / 3.0)
    law = ContactLaw(inner.stiffness, outer.stiffness, f_c, c_i, c_o, a_i, a_o,
                     a_o * f_c ** (2.0 / 3.0), jnp.zeros((2, 3)))
    if b.contact_law == "ehl":
        nodes = EHL_TABLES[b.ehl_table][0]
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
    return _LawPowers(q, s, jnp.exp(log_q * (2.0 / 3.0)), jnp.exp(log_s * (2.0 / 3.0)),
                      jnp.exp(-_P * log_q), jnp.exp(-_P * log_s))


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
    return (d_law.inner_compliance * w.q23 + d_law.outer_compliance * w.s23
            - d_law.seated_offset - d_law.inner_film * w.qp - d_law.outer_film * w.sp
            + ds_term * d_law.centrifugal)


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
    a_i, a_o, fc = law.inner_compliance, law.outer_compliance, law.centrifugal
    # Start from the exact inverse of the reduced law delta = A Q^(2/3) - C Q^-p (F_c = 0,
    # C = C_i + C_o): with Q* = (C/A)^(1/(2/3+p)) and delta* = A Q*^(2/3) it reads
    # eta = x^(2/3) - x^-p (x = Q/Q*, eta = delta/delta*), whose inverse is close to
    # x = (1+eta)^1.5 for eta >= 0 and x = (1-eta)^(-1/p) for eta < 0 (both exact at 0 and ∞).
    film = jnp.maximum(law.inner_film + law.outer_film, 1e-300)
    a = a_i + a_o
    log_q_star = (jnp.log(film) - jnp.log(a)) / (2.0 / 3.0 + _P)
    eta = approach / (a * jnp.exp((2.0 / 3.0) * log_q_star))
    w = log_q_star + jnp.where(eta >= 0.0, 1.5 * jnp.log1p(jnp.maximum(eta, 0.0)),
                               -jnp.log1p(jnp.maximum(-eta, 0.0)) / _P)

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
    yi, yo = law.inner_compliance * jnp.exp(w * (2.0 / 3.0)), law.outer_compliance * jnp.exp(log_s * (2.0 / 3.0))
    hi, ho = law.inner_film * jnp.exp(-_P * w), law.outer_film * jnp.exp(-_P * log_s)
    g = yi + yo - law.seated_offset - hi - ho - approach
    outer_1 = (2.0 / 3.0) * yo + _P * ho
    dg = (2.0 / 3.0) * yi + _P * hi + r * outer_1  # = Q d delta/dQ
    d2g = ((4.0 / 9.0) * yi - _P**2 * hi + r * (1.0 - r) * outer_1
           + r * r * ((4.0 / 9.0) * yo - _P**2 * ho))
    return g, dg, d2g


# The EHL load is read from a per-run table of the exact inverse law: ln Q against
# xi = asinh(delta / s), s = C_i + C_o (the film scale), on uniform nodes over GUESS_XI.
# In xi the knee of the law (films and Hertz comparable, |delta| ~ s) is resolved evenly and both
# tails, ln Q ~ 1.5 ln delta in contact and ln Q ~ -(1/p) ln(-delta) out of it, are nearly
# straight. Each node holds ln Q and its first two derivatives (exact, from the implicit function
# theorem), and a quintic Hermite interpolant between nodes reads ln Q (tested against an
# independent solve). Beyond the table (loads below ~1e-40 N or above ~1e5 N) the value is
# extrapolated linearly; ``iterations`` Halley steps polish it to float64 precision anywhere.
GUESS_XI = (-10.0, 11.0)
# bearing.ehl_table -> (nodes, Halley steps). 'fine': the quintic alone is within ~3e-14;
# 'coarse': within ~1e-7, and one Halley step (cubic convergence) reaches rounding. 'fine' (the
# default; 393 KB, built in ~25 ms) saves the Halley step's 5 exp + 1 log per ball: the fastest
# when trajectories run one per kernel (a CPU). The coarse table (16 KB) stays in cache when vmap
# interleaves many trajectories, each with its own table (wide batches on a GPU).
EHL_TABLES = {"coarse": (1024, 1), "fine": (16384, 0)}
_HALLEY_STEPS = {nodes: steps for nodes, steps in EHL_TABLES.values()}  # by table size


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


def _film_guess(approach, law: ContactLaw):
    """ln Q from the table: quintic Hermite inside, linear beyond the ends."""
    nodes = law.guess_table.shape[0]
    x = (_asinh_coordinate(approach, _film_scale(law)) - GUESS_XI[0]) / _guess_step(nodes)
    k = jnp.clip(jnp.floor(x), 0, nodes - 2)
    t = x - k
    k = k.astype(jnp.int32)
    lo, hi = jnp.take(law.guess_table, k, axis=0), jnp.take(law.guess_table, k + 1, axis=0)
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
    w = (b0 * lo[..., 0] + b1 * lo[..., 1] + b2 * lo[..., 2]
         + c0 * hi[..., 0] + c1 * hi[..., 1] + c2 * hi[..., 2])
    return w + jnp.where(t < 0.0, lo[..., 1] * t, 0.0) + jnp.where(t > 1.0, hi[..., 1] * (t - 1.0), 0.0)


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


@_solve_load.defjvp
def _solve_load_jvp(iterations, film, primals, tangents):
    # Implicit function theorem on delta(Q) - approach = 0: dQ = k (d approach - d delta|_Q),
    # so the solver's iterations are never differentiated and dQ/d approach is exactly Eq. 9.
    approach, law = primals
    d_approach, d_law = tangents
    load = _solve_load(approach, law, iterations, film)
    w = _law_powers(load, law)  # shared by the law's tangent and the stiffness
    d_delta = _approach_law_tangent(law, d_law, w)
    stiffness = tangent_stiffness(load, law, w)
    return load, stiffness * (d_approach - jnp.where(load > 0.0, d_delta, 0.0))


def tangent_stiffness(load, law: ContactLaw, powers: _LawPowers | None = None):
    """k_b = dQ/d delta [N/m] (Eq. 9); 0 for an unloaded dry contact."""
    compliance = tangent_compliance(load, law, powers)
    return jnp.where(load > 0.0, 1.0 / compliance, 0.0)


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
        iterations = _HALLEY_STEPS[law.guess_table.shape[0]] if ehl else 4
    return _solve_load(approach, law, iterations, bool(ehl))


# ----------------------------------------------------------------------------- 5. defect

def defect_max_depth(b: BearingParams, d: DefectParams):
    """Extra radial freedom c_d [m] of a ball over a slot of width L (Eq. 13 as corrected).

    c_d = r_b - sqrt(r_b^2 - L^2/4), r_b = D_b/2, capped by the spall depth.
    """
    rb = 0.5 * b.ball_diameter
    drop = rb - jnp.sqrt(rb**2 - 0.25 * d.width**2)
    return jnp.minimum(drop, d.depth)


def defect_half_angle(b: BearingParams, d: DefectParams):
    """Half the angular width of the defect seen from the bearing centre, arcsin(L/(2r)) [rad]
    (Eq. 15 is this half-width; MODEL-NOTES)."""
    return jnp.arcsin(0.5 * d.width / inner_raceway_radius(b))


@functools.partial(jax.tree_util.register_dataclass,
                   data_fields=["half_width", "ball_radius", "raceway_radius", "max_depth",
                                "depth_cap"], meta_fields=["profile"])
@dataclasses.dataclass(frozen=True)
class DefectGeometry:
    """Derived defect constants [m] (computed once per run from Bearing/DefectParams)."""

    half_width: jax.Array  # L/2
    ball_radius: jax.Array  # r_b
    raceway_radius: jax.Array  # r, inner raceway radius
    max_depth: jax.Array  # c_d (Eq. 13 as corrected), capped by the spall depth
    depth_cap: jax.Array  # spall depth
    profile: str


def defect_geometry(b: BearingParams, d: DefectParams) -> DefectGeometry:
    return DefectGeometry(0.5 * d.width, 0.5 * b.ball_diameter, inner_raceway_radius(b),
                          defect_max_depth(b, d), d.depth, d.profile)


def defect_depth_under_balls(geom: DefectGeometry, cos_rel, sin_rel):
    """Extra clearance of each ball [m] given cos/sin of its angle relative to the defect centre.

    The defect turns with the shaft (MODEL-NOTES on Eq. 17), so the relative angle is
    theta_j - (theta_d0 + omega t). A ball is over the slot when it is on the defect's side
    (cos > 0) and its chord distance s = r sin(rel) from the defect centre is below L/2 — the same
    window as mod(theta_j - theta_d, 2 pi) within the angular width of Eq. 15, without ``mod``.

    ``rectangular`` (paper, Eq. 17): c_d inside the window, 0 outside.
    ``smooth``: the ball centre follows the slot's edges: it rests on the nearer edge at distance
    L/2 - |s|, so the drop is r_b - sqrt(r_b^2 - (L/2 - |s|)^2), continuous, c_d at the centre.
    """
    chord = geom.raceway_radius * jnp.abs(sin_rel)
    inside = (cos_rel > 0.0) & (chord < geom.half_width)
    if geom.profile == "rectangular":
        drop = geom.max_depth
    else:
        edge = jnp.where(inside, geom.half_width - chord, 0.0)
        rb = geom.ball_radius
        drop = jnp.minimum(rb - jnp.sqrt(rb**2 - edge**2), geom.depth_cap)
    return jnp.where(inside, drop, 0.0)


# ----------------------------------------------------------------------------- 6. bearing force

def ball_directions(b: BearingParams, cage_angle_cos, cage_angle_sin):
    """cos, sin of each ball angle theta_j = theta_c + 2 pi (j-1)/N (Eq. 14 as corrected).

    Built from one cos/sin of the cage angle theta_c by angle addition (no per-ball trig).
    """
    phase = 2.0 * np.pi * np.arange(b.n_balls) / b.n_balls
    cp, sp = jnp.asarray(np.cos(phase)), jnp.asarray(np.sin(phase))
    return cage_angle_cos * cp - cage_angle_sin * sp, cage_angle_sin * cp + cage_angle_cos * sp


class BearingKinematics(NamedTuple):
    """Angles at one instant, as cos/sin pairs (rad)."""

    cage_cos: jax.Array  # cage angle theta_0 + omega_c t
    cage_sin: jax.Array
    defect_cos: jax.Array  # defect centre theta_d0 + omega t (turns with the shaft)
    defect_sin: jax.Array


def kinematics_from_angles(b: BearingParams, d: DefectParams, cage_cos, cage_sin, shaft_cos,
                           shaft_sin) -> BearingKinematics:
    """Kinematics from cos/sin of the cage angle and of the shaft angle omega t (angle addition)."""
    c0, s0 = jnp.cos(d.initial_angle), jnp.sin(d.initial_angle)
    return BearingKinematics(cage_cos, cage_sin, shaft_cos * c0 - shaft_sin * s0,
                             shaft_sin * c0 + shaft_cos * s0)


def kinematics_at(b: BearingParams, d: DefectParams, shaft_speed, t) -> BearingKinematics:
    """Cage angle theta_0 + omega_c t and defect angle theta_d0 + omega t at time t [s]."""
    cage = b.initial_cage_angle + cage_speed_ratio(b) * shaft_speed * t
    shaft = shaft_speed * t
    return kinematics_from_angles(b, d, jnp.cos(cage), jnp.sin(cage), jnp.cos(shaft),
                                  jnp.sin(shaft))


def ball_approaches(b: BearingParams, defect: DefectGeometry | None, kin: BearingKinematics,
                    dx, dy, cos_j, sin_j):
    """delta_j [m] of each ball (Eq. 12 as corrected): dx cos theta_j + dy sin theta_j - mu_b -
    defect depth_j, for the inner race displaced by (dx, dy) [m] from the outer race."""
    approach = dx * cos_j + dy * sin_j - b.radial_clearance
    if defect is not None:
        cos_rel = cos_j * kin.defect_cos + sin_j * kin.defect_sin
        sin_rel = sin_j * kin.defect_cos - cos_j * kin.defect_sin
        approach = approach - defect_depth_under_balls(defect, cos_rel, sin_rel)
    return approach


def ball_loads(b: BearingParams, defect: DefectGeometry | None, law: ContactLaw,
               kin: BearingKinematics, dx, dy):
    """Per-ball inner-contact loads Q_j [N], shape (N,), and the ball directions (cos, sin).

    (dx, dy) [m]: inner race relative to outer race (Eq. 12; with an SFD on this bearing,
    station minus journal). ``defect=None`` is a healthy bearing.
    """
    cos_j, sin_j = ball_directions(b, kin.cage_cos, kin.cage_sin)
    approach = ball_approaches(b, defect, kin, dx, dy, cos_j, sin_j)
    loads = ball_load(approach, law, ehl=b.contact_law == "ehl")
    return loads, cos_j, sin_j


def bearing_force(b: BearingParams, defect: DefectGeometry | None, law: ContactLaw,
                  kin: BearingKinematics, dx, dy):
    """Force on the inner race (shaft) [N]: F_x = -sum Q_j cos theta_j, F_y = -sum Q_j sin theta_j.

    Eq. 11 as corrected (MODEL-NOTES); the outer race receives the opposite force.
    """
    loads, cos_j, sin_j = ball_loads(b, defect, law, kin, dx, dy)
    return -jnp.sum(loads * cos_j), -jnp.sum(loads * sin_j)


def bearing_pair_forces(b: BearingParams, defect: DefectGeometry, law: ContactLaw,
                        kin: BearingKinematics, healthy_rel, faulty_rel):
    """Forces [N], shape (2,) each, on the inner races of the healthy and the faulty bearing.

    The same as two :func:`bearing_force` calls (both bearings share geometry, contact law and
    cage angle), with one contact solve over all 2N balls: half the per-call work of the solver.
    """
    cos_j, sin_j = ball_directions(b, kin.cage_cos, kin.cage_sin)
    approach = jnp.stack([
        ball_approaches(b, None, kin, healthy_rel[0], healthy_rel[1], cos_j, sin_j),
        ball_approaches(b, defect, kin, faulty_rel[0], faulty_rel[1], cos_j, sin_j)])
    loads = ball_load(approach, law, ehl=b.contact_law == "ehl")
    fx, fy = -jnp.sum(loads * cos_j, axis=-1), -jnp.sum(loads * sin_j, axis=-1)
    return jnp.stack([fx[0], fy[0]]), jnp.stack([fx[1], fy[1]])
