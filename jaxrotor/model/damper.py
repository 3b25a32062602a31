"""Short-bearing pi-film squeeze-film damper (paper Eqs. 1–4, read as docs/model.md §1).

The journal (outer race of the damper-mounted bearing) sits at (x, y) [m] in a clearance c_s and
moves with velocity (vx, vy) [m/s]; it does not spin. In the frame of the line of centres the film
is h = c_s (1 + eps cos theta) and the short-bearing Reynolds pressure is Eq. 2 with p = 0 at the
open ends x = ±l_s/2. The pi-film keeps the half where the film is squeezed, theta in
[theta_1, theta_1 + pi] with theta_1 = pi - atan2(eps_dot, eps Omega) (Eq. 4 as corrected).

Right-handed convention (docs/model.md on Eq. 3): Omega = (x vy - y vx)/e^2 and, with
K = mu R l^3 / c^2, the radial and tangential forces on the journal are

    F_r = -K (eps_dot I_1 + eps Omega I_2),    F_t = -K (eps_dot I_2 + eps Omega I_3),

i.e. F = -(K/c) [[I1, I2], [I2, I3]] (v_r, v_t) in the (radial, tangential) basis. The matrix is
positive semi-definite (Cauchy–Schwarz), so the film never does positive work on the journal.

Beyond the paper (docs/model.md §12): end seals (``end_seal``, a pressure p_end = -(l/2) dh/dt /
C_e at each end, C_e the seal's flow conductance, as a ratio to the film's centre pressure) add a
linear damping (3/2) sigma_e C_0 exactly; fluid inertia (``inertia``) adds, to first order in the
squeeze Reynolds number rho omega c^2 / mu (:func:`first_order_inertia`), the temporal term, an
added mass M(q) = (a rho R l^3 / 12) ∫ n n^T / h dtheta over the pressurised arc, and the axial
convective term, -(b rho R l^3 / 12) ∫ (v.n)^2 / h^2 n dtheta, with a = 6/5 and b = 102/35.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxrotor.errors import JournalAtClearance, ParameterError
from jaxrotor.model.choices import FILM_MODELS
from jaxrotor.model.params import DamperParams


class SommerfeldIntegrals(NamedTuple):
    """I_1 = ∫cos²/D³, I_2 = ∫sin cos/D³, I_3 = ∫sin²/D³ over [theta_1, theta_1 + pi],
    D = 1 + eps cos."""

    i1: jax.Array
    i2: jax.Array
    i3: jax.Array


def sommerfeld_integrals(eps, sin_t1, cos_t1) -> SommerfeldIntegrals:
    """Closed forms of the pi-film Sommerfeld integrals (Eq. 4), for 0 <= eps < 1.

    With q = sqrt(1 - eps^2), s = sin theta_1, c = cos theta_1, D = 1 - eps^2 c^2 and
    Phi = pi + 2 atan(eps s / q) (the continuous antiderivative of 1/(1 + eps cos) over a
    half-period):

        I_1 = (1 + 2 eps^2) Phi / (2 q^5) + eps s (5 D - 2 s^2) / (q^4 D^2)
        I_2 = -2 eps c^3 / D^2
        I_3 = Phi / (2 q^3) + eps s ((eps^2 - 3) D + 2 q^2 + 2 s^2) / (q^4 D^2)

    I_1 and I_1 + I_3 follow from d²/d eps² and d²/d lambda² of ∫dθ/(lambda + eps cos θ); none has
    a 1/eps, so they are exact and smooth through eps = 0 (where I_1 = I_3 = pi/2, I_2 = 0).
    """
    e2, s2 = eps * eps, sin_t1 * sin_t1
    q2 = 1.0 - e2
    inv_q = 1.0 / jnp.sqrt(q2)
    d = 1.0 - e2 * cos_t1 * cos_t1
    phi = np.pi + 2.0 * jnp.arctan(eps * sin_t1 * inv_q)
    inv_q2 = inv_q * inv_q
    inv_d2 = 1.0 / (d * d)
    es_over = eps * sin_t1 * inv_q2 * inv_q2 * inv_d2
    i1 = (0.5 + e2) * phi * inv_q2 * inv_q2 * inv_q + es_over * (5.0 * d - 2.0 * s2)
    i2 = -2.0 * eps * cos_t1 * cos_t1 * cos_t1 * inv_d2
    i3 = 0.5 * phi * inv_q2 * inv_q + es_over * ((e2 - 3.0) * d + 2.0 * q2 + 2.0 * s2)
    return SommerfeldIntegrals(i1, i2, i3)


def full_film_integrals(eps) -> SommerfeldIntegrals:
    """The Sommerfeld integrals over the whole film [0, 2 pi] (no cavitation):
    I_1 = pi (1 + 2 eps^2) / (1 - eps^2)^{5/2}, I_2 = 0, I_3 = pi / (1 - eps^2)^{3/2}; linear in
    the velocity, and twice the mean of the pi-film's over the film's position theta_1."""
    return _full_film(1.0 - eps * eps, 1.0 + 2.0 * eps * eps, eps)


def full_film_integrals_of_square(e2) -> SommerfeldIntegrals:
    """:func:`full_film_integrals` from eps^2 (smooth in the position at the centre, where eps
    itself is not differentiable)."""
    return _full_film(1.0 - e2, 1.0 + 2.0 * e2, e2)


def _full_film(q2, lead, like) -> SommerfeldIntegrals:
    """The full film's closed forms from q^2 = 1 - eps^2 and 1 + 2 eps^2."""
    inv_q3 = 1.0 / (q2 * jnp.sqrt(q2))
    return SommerfeldIntegrals(np.pi * lead * inv_q3 / q2, jnp.zeros_like(like), np.pi * inv_q3)


# ----------------------------------------------------------------------------- film models


class FilmModel:
    """Which part of the film carries pressure, as a component: its Sommerfeld integrals, its
    quadrature arc, its small-velocity share and its forces on a centred circular orbit. The
    damper's force, its linearisation (:mod:`jaxrotor.linear.modal`) and the jump analysis
    (:mod:`jaxrotor.runs.jump`) ask the film model; none of them names one."""

    name: str
    # the film's response to a small velocity, averaged over its directions, over the full
    # film's: 1 for the full film (linear in v), 1/2 for the pi-film (homogeneous, not linear)
    share: float

    def integrals(self, eps, sin_t1, cos_t1) -> SommerfeldIntegrals:
        """I_1, I_2, I_3 at eccentricity ``eps`` and film position theta_1 (its sin, cos)."""
        raise NotImplementedError

    def arc(self, vx, vy):
        """Quadrature nodes (cos, sin) and weights over the pressurised arc at velocity (vx, vy)."""
        raise NotImplementedError

    def circular_orbit_forces(self, big_k, whirl, eps):
        """(F_r, F_t) [N] on a centred circular orbit of eccentricity ``eps`` whirling forward at
        ``whirl`` [rad/s], K = ``big_k`` [N s] (numpy: a CCO analysis evaluates it on grids):
        the integrals at v_r = 0 (theta_1 = pi), F = -K eps w (I_2, I_3)."""
        raise NotImplementedError


class PiFilm(FilmModel):
    """The paper's: the squeezed half film [theta_1, theta_1 + pi] (Eq. 4)."""

    name, share = "pi", 0.5

    def integrals(self, eps, sin_t1, cos_t1):
        return sommerfeld_integrals(eps, sin_t1, cos_t1)

    def arc(self, vx, vy):
        """Gauss-Legendre over the half film centred on the velocity's direction."""
        u, w = np.polynomial.legendre.leggauss(FILM_NODES)
        speed2 = vx**2 + vy**2
        still = speed2 == 0.0
        inv = jnp.where(still, 0.0, 1.0 / jnp.sqrt(jnp.where(still, 1.0, speed2)))
        cv, sv = jnp.where(still, 1.0, vx * inv), vy * inv  # direction of v (any, if v = 0)
        half = 0.5 * np.pi * u
        ch, sh = jnp.asarray(np.cos(half)), jnp.asarray(np.sin(half))
        return cv * ch - sv * sh, sv * ch + cv * sh, jnp.asarray(0.5 * np.pi * w)

    def circular_orbit_forces(self, big_k, whirl, eps):
        """I_2 = 2 eps / q^4, I_3 = pi / (2 q^3) at theta_1 = pi (q^2 = 1 - eps^2)."""
        q2 = 1.0 - eps**2
        return -big_k * whirl * 2.0 * eps**2 / q2**2, -big_k * whirl * np.pi * eps / (2.0 * q2**1.5)


class FullFilm(FilmModel):
    """The uncavitated film over [0, 2 pi]: linear in the velocity."""

    name, share = "full", 1.0

    def integrals(self, eps, sin_t1, cos_t1):
        return full_film_integrals(eps)

    def arc(self, vx, vy):
        """The trapezoid rule over the whole film (periodic: it converges geometrically)."""
        theta = 2.0 * np.pi * np.arange(2 * FILM_NODES) / (2 * FILM_NODES)
        weight = np.full(2 * FILM_NODES, np.pi / FILM_NODES)
        return jnp.asarray(np.cos(theta)), jnp.asarray(np.sin(theta)), jnp.asarray(weight)

    def circular_orbit_forces(self, big_k, whirl, eps):
        """I_2 = 0 (no radial force), I_3 = pi / q^3."""
        q2 = 1.0 - eps**2
        return 0.0 * eps, -big_k * whirl * np.pi * eps / q2**1.5


FILMS: dict[str, FilmModel] = {f.name: f for f in (PiFilm(), FullFilm())}
if tuple(FILMS) != FILM_MODELS:  # the command line offers what the model has
    raise ImportError(f"film models {tuple(FILMS)} != jaxrotor.model.choices.FILM_MODELS")


def film_model(sfd: DamperParams) -> FilmModel:
    """The film model of ``sfd.film`` ('pi' or 'full')."""
    try:
        return FILMS[sfd.film]
    except (KeyError, TypeError):
        raise ParameterError(f"damper.film = {sfd.film!r}; allowed: {tuple(FILMS)}") from None


def force_coefficient(sfd: DamperParams):
    """K = mu_s R_s l_s^3 / c_s^2 [N s] of Eq. 3."""
    return sfd.viscosity * sfd.radius * sfd.length**3 / sfd.radial_clearance**2


def linear_damping(sfd: DamperParams):
    """The damper's e -> 0 limit [N s/m] (linear, isotropic): C_0 = pi mu R l^3 / (2 c^3) for the
    pi-film, 2 C_0 for the full film."""
    return film_model(sfd).share * np.pi * force_coefficient(sfd) / sfd.radial_clearance


def eccentricity_ratio(sfd: DamperParams, x, y):
    """eps = sqrt(x^2 + y^2) / c_s [-]."""
    return jnp.sqrt(x**2 + y**2) / sfd.radial_clearance


def squeeze_film_force(sfd: DamperParams, x, y, vx, vy):
    """Film force (F_x, F_y) [N] on the journal at (x, y) [m] moving at (vx, vy) [m/s] (Eq. 3):
    the pi-film (the paper's) or, with ``sfd.film == "full"``, the uncavitated 2 pi film; with
    the end seals' damping (:func:`seal_damping`) and, with ``sfd.inertia``, the convective
    inertia force (the added mass, :func:`added_mass`, is the equations of motion's).

    Finite and differentiable as e -> 0 (it tends to -C_0 v) and as v -> 0 (it tends to 0).
    For eps >= 1 (journal at the clearance) the result is NaN; the integrator reports it as
    "journal reached the damper clearance". Use :func:`checked_squeeze_film_force` for a raised
    error on concrete inputs.
    """
    r2 = x**2 + y**2
    centred = r2 == 0.0
    # "double where": finite gradients at e = 0; at e = 0 any direction gives the same force
    # (-C_0 v), take the radial direction +x
    inv_e = jnp.where(centred, 0.0, 1.0 / jnp.sqrt(jnp.where(centred, 1.0, r2)))
    nx, ny = jnp.where(centred, 1.0, x * inv_e), y * inv_e
    v_r = nx * vx + ny * vy  # = c eps_dot
    v_t = nx * vy - ny * vx  # = c eps Omega (right-handed)
    w2 = vx**2 + vy**2  # = v_r^2 + v_t^2 (a rotation keeps the norm)
    still = w2 == 0.0
    inv_speed = jnp.where(still, 0.0, 1.0 / jnp.sqrt(jnp.where(still, 1.0, w2)))
    # theta_1 = pi - atan2(eps_dot, eps Omega): sin theta_1 = v_r/|v|, cos theta_1 = -v_t/|v|;
    # at v = 0 the force is 0 whatever theta_1 (take theta_1 = pi).
    sin_t1, cos_t1 = v_r * inv_speed, jnp.where(still, -1.0, -v_t * inv_speed)
    eps = r2 * inv_e / sfd.radial_clearance
    eps = jnp.where(eps < 1.0, eps, jnp.nan)
    ints = film_model(sfd).integrals(eps, sin_t1, cos_t1)  # the full film ignores theta_1
    scale = force_coefficient(sfd) / sfd.radial_clearance
    f_r = -scale * (ints.i1 * v_r + ints.i2 * v_t)
    f_t = -scale * (ints.i2 * v_r + ints.i3 * v_t)
    seal = seal_damping(sfd)
    fx, fy = f_r * nx - f_t * ny - seal * vx, f_r * ny + f_t * nx - seal * vy
    if sfd.inertia:  # the velocity-dependent part; the added mass acts in the equations of motion
        cx, cy = convective_force(sfd, x, y, vx, vy)
        fx, fy = fx + cx, fy + cy
    return fx, fy


def checked_squeeze_film_force(sfd: DamperParams, x, y, vx, vy):
    """:func:`squeeze_film_force` on concrete values; :class:`JournalAtClearance` if eps >= 1."""
    eps = np.asarray(eccentricity_ratio(sfd, x, y))
    if np.any(eps >= 1.0):
        raise JournalAtClearance(
            f"damper journal at eccentricity ratio eps = {float(np.max(eps)):.4f} >= 1: it touches "
            f"the clearance c_s = {float(sfd.radial_clearance):.3e} m; the film model no longer "
            "applies"
        )
    return squeeze_film_force(sfd, x, y, vx, vy)


def radial_squeeze_damping(sfd: DamperParams, eps):
    """Upper bound of the radial damping coefficient (K/c) I_1 [N s/m] at eccentricity ``eps``.

    I_1 over the most loaded half-film (theta_1 = pi/2, pure radial squeeze towards the wall), or
    over the whole film for ``sfd.film == "full"``.
    """
    ints = film_model(sfd).integrals(eps, 1.0, 0.0)
    return force_coefficient(sfd) / sfd.radial_clearance * ints.i1


# Explicit RK4 is stable for a damped mode with dt * c / m below 2.785 (its real stability limit).
RK4_STABILITY_LIMIT = 2.785


def squeeze_step_ratio(sfd: DamperParams, eps, dt):
    """dt * c_rr / m_s [-]: the RK4 step against the journal's radial squeeze time at ``eps``.

    The film's radial damping c_rr (:func:`radial_squeeze_damping`) grows without bound as
    eps -> 1; explicit RK4 is stable below :data:`RK4_STABILITY_LIMIT` and accurate well below 1.
    ``eps`` is clipped just below 1.
    """
    c_rr = radial_squeeze_damping(sfd, jnp.minimum(eps, 1.0 - 1e-6))
    return dt * c_rr / sfd.journal_mass


# ----------------------------------------------------------------------------- beyond the paper
# End seals and fluid inertia (docs/model.md §12). In the fixed frame the film is
# h = c - x cos(theta) - y sin(theta), dh/dt = -(v . n), n = (cos theta, sin theta); the axial flow
# of the short damper is q = -z dh/dt (continuity). To first order in the squeeze Reynolds number
# the axial pressure gradient gains rho z (a h_tt / h - b h_t^2 / h^2), a = 6/5, b = 102/35
# (:func:`first_order_inertia`), so that with p = p_end at z = +-l/2
# F = R (l^3/12) ∫ [12 mu h_t / h^3 + rho (a h_tt / h - b h_t^2 / h^2)] n dtheta + seal term,
# over the arc where the film is squeezed (v . n > 0; the whole film for the full-film model).

TEMPORAL_INERTIA = 6.0 / 5.0  # a: the added mass's coefficient (first_order_inertia("planar"))
CONVECTIVE_INERTIA = 102.0 / 35.0  # b: the convective term's (first_order_inertia("planar"))


def first_order_inertia(geometry: str = "planar", nodes: int = 16) -> tuple[float, float]:
    """The first-order inertia coefficients (a, b) of a squeeze film, by the perturbation of the
    creeping flow in the squeeze Reynolds number (docs/model.md §12):

    - the zeroth-order flow across the film (s = y/h in [0, 1], phi = h_t/h) is
      u0 = -F x phi s(1 - s) and v0 = h_t (3 s^2 - 2 s^3), with F = 6 for a planar squeeze
      (flow q = -x h_t) and F = 3 for an axisymmetric one (q = -r h_t / 2);
    - the first-order correction u1 solves mu u1_yy = p1_x + rho (u0_t + u0 u0_x + v0 u0_y) with
      no slip and no net flow, which gives p1_x = -6 rho ∫ I(s) s (1 - s) ds, I the inertia term;
    - so p1_x = rho x (a h_tt/h - b h_t^2/h^2): (6/5, 102/35) planar, (3/5, 15/14) axisymmetric
      (the parallel disks' first-order force -3 pi rho R^4 h_tt/(20 h) + 15 pi rho R^4 h_t^2 /
      (56 h^2)).

    Evaluated by Gauss-Legendre quadrature in s (exact for these polynomials)."""
    if geometry not in ("planar", "axisymmetric"):
        raise ParameterError(f"geometry = {geometry!r}; allowed: 'planar' or 'axisymmetric'")
    f = 6.0 if geometry == "planar" else 3.0
    u, w = np.polynomial.legendre.leggauss(nodes)
    s, w = 0.5 * (u + 1.0), 0.5 * w
    g, dg = s * (1 - s), 1 - 2 * s
    # I / x = -F phi_t g + phi^2 [F s g' + F^2 g^2 - F g' (3 s^2 - 2 s^3)]; phi_t = h_tt/h - phi^2
    unsteady = -f * g  # the coefficient of phi_t
    steady = f * s * dg + f * f * g * g - f * dg * (3 * s**2 - 2 * s**3)  # of phi^2
    a = float(-6.0 * np.sum(w * unsteady * g))
    b_phi2 = float(-6.0 * np.sum(w * steady * g))
    return a, a - b_phi2  # p1_x / (rho x) = a (h_tt/h - phi^2) + b_phi2 phi^2


FILM_NODES = 24  # Gauss-Legendre nodes over the pressurised arc


def squeeze_reynolds_number(sfd: DamperParams, speed):
    """Re_s = rho omega c^2 / mu [-] at whirl frequency ``speed`` [rad/s]: fluid inertia against
    viscosity in the film (lubrication theory assumes Re_s << 1; 0.41 for the paper's damper at
    1500 rad/s with rho = 860 kg/m^3)."""
    return sfd.density * speed * sfd.radial_clearance**2 / sfd.viscosity


def seal_damping(sfd: DamperParams):
    """The end seals' linear damping [N s/m]: (3/2) sigma_e C_film, C_film the film's own linear
    limit (:func:`linear_damping`). The seal pressure p_end = -(l/2) dh/dt / C_e is uniform in z;
    over a squeezed half film ∫ (v.n) n dtheta = (pi/2) v for any position, so the force is
    exactly linear and isotropic; sigma_e = c^3 / (3 mu l C_e) is p_end over the film's centre
    pressure at h = c (0: open ends)."""
    return 1.5 * sfd.end_seal * linear_damping(sfd)


def _arc(sfd: DamperParams, vx, vy):
    """Quadrature nodes (cos, sin) and weights over the pressurised arc of the film model."""
    return film_model(sfd).arc(vx, vy)


def _inertia_scale(sfd: DamperParams):
    return sfd.density * sfd.radius * sfd.length**3 / 12.0


def added_mass(sfd: DamperParams, x, y, vx, vy):
    """The film's added mass [kg], a 2x2 matrix: M = (a rho R l^3 / 12) ∫ n n^T / h dtheta over
    the pressurised arc, a = 6/5 (temporal inertia: the force -M a). At the centre
    a pi rho R l^3 / (12 c) for the full film, half that for the pi-film."""
    cos_t, sin_t, w = _arc(sfd, vx, vy)
    h = sfd.radial_clearance - x * cos_t - y * sin_t
    g = w / h
    m = jnp.array(
        [[jnp.sum(g * cos_t * cos_t), jnp.sum(g * cos_t * sin_t)], [0.0, jnp.sum(g * sin_t**2)]]
    )
    m = m.at[1, 0].set(m[0, 1])
    return TEMPORAL_INERTIA * _inertia_scale(sfd) * m


def convective_force(sfd: DamperParams, x, y, vx, vy):
    """(F_x, F_y) [N] of the axial convective inertia of the film:
    -(b rho R l^3 / 12) ∫ (v.n)^2 / h^2 n dtheta over the pressurised arc, b = 102/35."""
    cos_t, sin_t, w = _arc(sfd, vx, vy)
    h = sfd.radial_clearance - x * cos_t - y * sin_t
    vn = vx * cos_t + vy * sin_t
    g = w * vn * vn / (h * h)
    scale = -CONVECTIVE_INERTIA * _inertia_scale(sfd)
    return scale * jnp.sum(g * cos_t), scale * jnp.sum(g * sin_t)


# ----------------------------------------------------------------------------- linearised film


def film_damping(sfd, x, y):
    """2x2 damping matrix [N s/m] of the damper film at journal position (x, y) [m], v -> 0.

    The full (2 pi) film is linear in v: (K/c) diag(I_1, I_3) in the radial/tangential basis. The
    pi-film is homogeneous in v but not linear: the mean over velocity directions of its
    response, half the full film's (module docstring)."""
    e2 = (x**2 + y**2) / sfd.radial_clearance**2
    scale = force_coefficient(sfd) / sfd.radial_clearance
    scale = scale * film_model(sfd).share
    full = full_film_integrals_of_square(e2)
    c_rr, c_tt = scale * full.i1, scale * full.i3
    r = jnp.sqrt(x**2 + y**2)
    safe = jnp.where(r > 0, r, 1.0)
    nx, ny = jnp.where(r > 0, x / safe, 1.0), jnp.where(r > 0, y / safe, 0.0)
    n = jnp.stack([nx, ny])
    t = jnp.stack([-ny, nx])
    seal = seal_damping(sfd) * jnp.eye(2)  # the end seals: linear, isotropic
    return c_rr * jnp.outer(n, n) + c_tt * jnp.outer(t, t) + seal


def film_mass(sfd, x, y):
    """2x2 added mass [kg] of a film with fluid inertia at journal position (x, y) [m], v -> 0:
    the full film's, or for the pi-film its mean over velocity directions (half the full
    film's, as for the damping); zeros without ``sfd.inertia``."""
    if not sfd.inertia:
        return jnp.zeros((2, 2))
    share = film_model(sfd).share
    full = dataclasses.replace(sfd, film="full")
    return share * added_mass(full, x, y, 0.0, 0.0)
