"""Deep-groove ball bearings with localized defects (paper Eqs. 5–17, read as docs/model.md §1).

Pieces, in the order the force is built:

1. kinematics — cage and ball speeds, the characteristic frequencies FTF, BPFI, BPFO, BSF;
2. Hertz point-contact constants K [N/m^1.5] of the inner and outer contacts, derived from the
   geometry and the material (complete elliptic integrals; no hard-coded stiffness);
3. the centrifugal ball load F_c and the Hamrock–Dowson EHL central film h = C Q^-0.067 per contact;
4. the contact law Q(delta) at one speed: the unique load of a ball for a geometric approach
   delta, dry Hertz or Hertz with both EHL films in series, its tangent stiffness exactly Eq. 9
   (built here; solved and differentiated in :mod:`jaxrotor.model.contact`);
5. the defects: on the inner race, turning with the shaft (the paper's; rectangular, Eq. 17, or
   a smooth geometric profile), on the outer race, or on a ball (:mod:`jaxrotor.model.defects`, each
   kind's window and drop; the raceways' radii in :mod:`jaxrotor.model.raceways`);
6. the bearing force as a sum over balls (Eq. 11 as corrected), and per-ball loads.

All lengths in m, forces in N, angles in rad, speeds in rad/s.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxrotor.model.contact import FILM_LOAD_EXPONENT, ContactLaw, ball_load, make_contact_law
from jaxrotor.model.params import BearingParams
from jaxrotor.model.raceways import cage_speed_ratio, inner_raceway_radius, outer_raceway_radius

# ----------------------------------------------------------------------------- 1. kinematics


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


# ISO 76 defines a ball bearing's basic static load rating as the load under which the most
# heavily loaded ball reaches this maximum contact pressure (beyond it, permanent deformation of
# about 1e-4 ball diameter).
STATIC_CONTACT_PRESSURE = 4.2e9  # Pa
# Above this a ball load means the run has diverged: at 5e4 N the Hertz peak pressure of these
# contacts exceeds 10 GPa, beyond any steel raceway (static limit about 4 GPa).
MAX_PHYSICAL_BALL_LOAD = 5.0e4  # N


def max_contact_pressure(contact: HertzContact, load, reduced_modulus):
    """Maximum Hertz pressure p_max = 3 Q / (2 pi a b) [Pa] of a point contact under load Q [N].

    Semi-axes (Hamrock & Dowson): a = (6 k^2 E(m) Q R / (pi E'))^(1/3) (transverse),
    b = (6 E(m) Q R / (pi k E'))^(1/3) (rolling), 1/R = 1/R_x + 1/R_y, m = 1 - 1/k^2; for a sphere
    on a flat this is p_0 = (6 Q E*^2 / (pi^3 R_s^2))^(1/3) with E* = E'/2.
    """
    k = contact.ellipticity
    _, e = complete_elliptic_integrals(1.0 - 1.0 / k**2)
    r_eq = (
        contact.rolling_radius
        * contact.transverse_radius
        / (contact.rolling_radius + contact.transverse_radius)
    )
    ab = (36.0 * k * e**2 * load**2 * r_eq**2 / (np.pi**2 * reduced_modulus**2)) ** (1.0 / 3.0)
    return 3.0 * load / (2.0 * np.pi * ab)


def static_load_capacity(b: BearingParams):
    """The ball load [N] at which the more heavily stressed contact (inner or outer race)
    reaches :data:`STATIC_CONTACT_PRESSURE`: a static capacity estimate per ball (p_max grows as
    Q^(1/3), so Q = (p_limit / p_max(1 N))^3 N)."""
    e_prime = reduced_modulus(b)
    per_newton = [max_contact_pressure(c, 1.0, e_prime) for c in race_contacts(b)]
    return (STATIC_CONTACT_PRESSURE / jnp.maximum(*per_newton)) ** 3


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
    return (
        2.69
        * rx
        * speed_group**0.67
        * material**0.53
        * (e_prime * rx**2) ** FILM_LOAD_EXPONENT
        * ellipticity_factor
    )


def contact_law(b: BearingParams, shaft_speed) -> ContactLaw:
    """The ball contact law of bearing ``b`` at ``shaft_speed`` [rad/s] (Eqs. 5-10)."""
    inner, outer = race_contacts(b)
    f_c = centrifugal_load(b, shaft_speed)
    if b.contact_law == "ehl":
        c_i, c_o = film_coefficient(b, inner, shaft_speed), film_coefficient(b, outer, shaft_speed)
    else:
        c_i = c_o = jnp.zeros_like(inner.stiffness)
    return make_contact_law(
        inner.stiffness,
        outer.stiffness,
        f_c,
        c_i,
        c_o,
        b.ehl_table if b.contact_law == "ehl" else None,
    )


# ----------------------------------------------------------------------------- 6. bearing force


def ball_directions(b: BearingParams, cage_angle_cos, cage_angle_sin):
    """cos, sin of each ball angle theta_j = theta_c + 2 pi (j-1)/N (Eq. 14 as corrected).

    Built from one cos/sin of the cage angle theta_c by angle addition (no per-ball trig).
    """
    phase = 2.0 * np.pi * np.arange(b.n_balls) / b.n_balls
    cp, sp = jnp.asarray(np.cos(phase)), jnp.asarray(np.sin(phase))
    return cage_angle_cos * cp - cage_angle_sin * sp, cage_angle_sin * cp + cage_angle_cos * sp


class BearingKinematics(NamedTuple):
    """The angles of one instant, as cos/sin pairs (computed once per RK4 stage by
    :func:`kinematics`)."""

    cage_cos: jax.Array  # cage angle theta_0 + (omega_c/omega) phi
    cage_sin: jax.Array
    shaft_cos: jax.Array  # shaft angle phi (omega t at a constant speed): the unbalance direction
    shaft_sin: jax.Array
    # per defect, (cos, sin) of its angle: an inner-race defect's centre theta_d0 + phi, an outer
    # race defect's fixed angle, a ball pit's spin angle psi_0 + (BSF/f) phi
    defects: tuple = ()


def turning_angles(b: BearingParams, defects, shaft_angle):
    """The angles [rad] whose cos and sin :func:`kinematics` needs, shape (2 + k,): the shaft
    angle phi, the cage angle theta_0 + (omega_c/omega) phi (Eq. 16), and the turned angle
    (BSF/f) phi of each of the k ball defects (in the order of ``defects``)."""
    cage = b.initial_cage_angle + cage_speed_ratio(b) * shaft_angle
    turned = [g.turn_ratio * shaft_angle for g in defects if g.model.own_angle]
    return jnp.stack([jnp.asarray(a, dtype=float) for a in (shaft_angle, cage, *turned)])


def kinematics_from_trig(b: BearingParams, defects, cos, sin) -> BearingKinematics:
    """:func:`kinematics` from the cos and sin of :func:`turning_angles` (no trig here)."""
    angles, own = [], 2  # the kinds with an angle of their own follow the shaft and the cage
    for g in defects:
        kind = g.model
        turned = (cos[own], sin[own]) if kind.own_angle else (None, None)
        angles.append(kind.angle(g.initial_cos, g.initial_sin, cos[0], sin[0], *turned))
        own += kind.own_angle
    return BearingKinematics(cos[1], sin[1], cos[0], sin[0], tuple(angles))


def kinematics(b: BearingParams, defects, shaft_angle) -> BearingKinematics:
    """Cage, shaft and defect angles for a shaft angle phi [rad] (omega t at a constant speed).

    Pure rolling with the outer race fixed: the cage turns by (omega_c/omega) phi (Eq. 16), ball j
    sits at theta_0 + (omega_c/omega) phi + 2 pi (j-1)/N (Eq. 14 as corrected), an inner-race
    defect's centre at theta_d0 + phi (Eq. 17 as corrected; by angle addition, no trig), an
    outer-race defect stays where it is, a ball's pit spins at BSF relative to the cage.
    ``defects``: a tuple of :class:`jaxrotor.model.defects.DefectGeometry`. One vector cos and sin
    of :func:`turning_angles`, then :func:`kinematics_from_trig`.
    """
    angles = turning_angles(b, defects, shaft_angle)
    return kinematics_from_trig(b, defects, jnp.cos(angles), jnp.sin(angles))


def defect_depths(b: BearingParams, defects, kin: BearingKinematics, station: str, cos_j, sin_j):
    """The summed depths [m], shape (N,), of the defects of bearing ``station`` ('A' or 'B') under
    each ball at ball directions (cos_j, sin_j): a function of time only (the angles)."""
    total = jnp.zeros(b.n_balls)
    for g, (cd, sd) in zip(defects, kin.defects, strict=True):
        if g.bearing != station:
            continue
        total = total + g.model.depths(b, g, cd, sd, cos_j, sin_j)
    return total


def ball_approaches(
    b: BearingParams, defects, kin: BearingKinematics, station: str, dx, dy, cos_j, sin_j
):
    """delta_j [m] of each ball (Eq. 12 as corrected): dx cos theta_j + dy sin theta_j - mu_b -
    the depths of the defects of bearing ``station`` ('A' or 'B') under ball j, for the inner
    race displaced by (dx, dy) [m] from the outer race. Several defects' depths add up."""
    depth = defect_depths(b, defects, kin, station, cos_j, sin_j)
    return dx * cos_j + dy * sin_j - b.radial_clearance - depth


class BallGeometry(NamedTuple):
    """Where the balls of both bearings are at one instant, a function of time only (built from
    that instant's kinematics by :func:`ball_geometry`; the state enters later, in
    :func:`pair_loads`)."""

    cos: jax.Array  # (N,) cos theta_j, shared by both bearings (one cage angle)
    sin: jax.Array  # (N,) sin theta_j
    depth: jax.Array  # (2, N) defect depth under each ball of bearings A and B [m]


def ball_geometry(b: BearingParams, defects, kin: BearingKinematics) -> BallGeometry:
    """Ball directions (Eq. 14) and the defect depths under them (Eqs. 15–17) for both bearings."""
    cos_j, sin_j = ball_directions(b, kin.cage_cos, kin.cage_sin)
    depth = jnp.stack([defect_depths(b, defects, kin, s, cos_j, sin_j) for s in ("A", "B")])
    return BallGeometry(cos_j, sin_j, depth)


def pair_loads(b: BearingParams, law: ContactLaw, balls: BallGeometry, rel_a, rel_b):
    """Inner-contact loads Q_j [N], shape (2, N), of bearings A and B with their inner races
    displaced by rel_a, rel_b [m] from their outer races, the balls at ``balls``: one contact
    solve over all 2N balls (both bearings share geometry, contact law and cage angle)."""
    rel = jnp.stack([rel_a, rel_b])  # (2, 2)
    approach = rel[:, :1] * balls.cos + rel[:, 1:] * balls.sin - b.radial_clearance - balls.depth
    return ball_load(approach, law, ehl=b.contact_law == "ehl")


def forces_from_loads(balls: BallGeometry, loads):
    """Forces [N], shape (2,) each, on the inner races of A and B from their ball loads (2, N):
    F = -sum_j Q_j (cos theta_j, sin theta_j) (Eq. 11)."""
    fx, fy = -jnp.sum(loads * balls.cos, axis=-1), -jnp.sum(loads * balls.sin, axis=-1)
    return jnp.stack([fx[0], fy[0]]), jnp.stack([fx[1], fy[1]])


def pair_forces(b: BearingParams, law: ContactLaw, balls: BallGeometry, rel_a, rel_b):
    """Forces [N], shape (2,) each, on the inner races of bearings A and B: :func:`pair_loads`
    summed by :func:`forces_from_loads`."""
    return forces_from_loads(balls, pair_loads(b, law, balls, rel_a, rel_b))


def ball_loads(
    b: BearingParams, defects, law: ContactLaw, kin: BearingKinematics, station: str, dx, dy
):
    """Per-ball inner-contact loads Q_j [N], shape (N,), and the ball directions (cos, sin).

    (dx, dy) [m]: inner race relative to outer race of bearing ``station`` (Eq. 12; with an SFD
    on this bearing, station minus journal); ``defects=()`` is a healthy bearing.
    """
    cos_j, sin_j = ball_directions(b, kin.cage_cos, kin.cage_sin)
    approach = ball_approaches(b, defects, kin, station, dx, dy, cos_j, sin_j)
    loads = ball_load(approach, law, ehl=b.contact_law == "ehl")
    return loads, cos_j, sin_j


def bearing_force(
    b: BearingParams, defects, law: ContactLaw, kin: BearingKinematics, station: str, dx, dy
):
    """Force on the inner race (shaft) [N]: F_x = -sum Q_j cos theta_j, F_y = -sum Q_j sin theta_j.

    Eq. 11 as corrected (docs/model.md); the outer race receives the opposite force.
    """
    loads, cos_j, sin_j = ball_loads(b, defects, law, kin, station, dx, dy)
    return -jnp.sum(loads * cos_j), -jnp.sum(loads * sin_j)
