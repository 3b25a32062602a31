"""Equations of motion of the rotor–bearing–SFD system (paper Eq. 18, read as docs/model.md §1).

Generalised coordinates, all translations [m] in the bearing plane (x horizontal, y up):

    q = (x_r, y_r, x_A, y_A, x_B, y_B[, x_s, y_s])

disk, bearing stations A and B (the paper's inner-race defect is on B; defects of any kind may be
on either) and, with a damper, the damper
journal that carries the outer race of the damper-mounted bearing. The state is (q, dq/dt).

Layouts (``params.damper.location``):

- ``"none"``: both outer races grounded, 6 DOF;
- ``"B"``: bearing B's outer race on the journal, F_B = F_B(x_B - x_s, y_B - y_s) and
  m_s a_s + k_a q_s = F_s - F_B - m_s g (Eq. 18 as printed); A grounded; 8 DOF;
- ``"A"``: the mirror image, damper under the healthy bearing A; 8 DOF.

Gravity acts along -y on every mass (Eq. 18 with m_r g in the disk equation); the unbalance force
m_r e omega^2 (cos omega t, sin omega t) turns with the shaft. Note that Eq. 18 joins the disk to
each station by its own spring k, so the static load splits between A and B in proportion to the
stiffness of each path: a soft damper side carries less than half the disk weight.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp

from . import bearing as brg
from . import damper as sfd_model
from .params import SystemParams, all_defects

# The coordinates of each mass in q (and in v = dq/dt): named once, used everywhere.
DISK = slice(0, 2)  # (x_r, y_r) [m]
STATION_A = slice(2, 4)  # (x_A, y_A) [m], bearing A's inner race
STATION_B = slice(4, 6)  # (x_B, y_B) [m], bearing B's inner race
JOURNAL = slice(6, 8)  # (x_s, y_s) [m], the damper journal (with a damper only)
JOURNAL_X, JOURNAL_Y = 6, 7


def n_dof(params: SystemParams) -> int:
    """6 without a damper, 8 with one."""
    return 6 if params.damper.location == "none" else 8


class SystemModel(NamedTuple):
    """Everything the right-hand side needs at one speed, derived once per run (MJX-style).

    Built by :func:`build_model` from the parameters, differentiably, so that per-run constants
    (Hertz constants, films, masses, defect geometry) are not recomputed at every RK4 stage.
    """

    params: SystemParams
    speed: jax.Array  # omega at t = 0 [rad/s]
    law: brg.ContactLaw
    defects: tuple  # of brg.DefectGeometry, one per defect (params.all_defects)
    inverse_mass: jax.Array  # (n,) [1/kg]
    static_load: jax.Array  # (n,) gravity and spring preload [N]
    mass_eccentricity: jax.Array  # m_r e [kg m]
    start_angle: jax.Array  # shaft angle phi at t = 0 [rad]
    acceleration: jax.Array  # d omega / dt [rad/s^2] (0: constant speed)


def masses(params: SystemParams):
    """Diagonal of the mass matrix [kg], one entry per coordinate."""
    r = params.rotor
    m = [r.disk_mass, r.station_mass_a, r.station_mass_b]
    if params.damper.location != "none":
        m.append(params.damper.journal_mass)
    return jnp.repeat(jnp.stack([jnp.asarray(x, dtype=float) for x in m]), 2)


# called on concrete values, a model function runs as one compiled program per layout, not op by
# op; inside jit, vmap or jacfwd (inline=True) it is traced into the caller's program as before
@functools.partial(jax.jit, inline=True)
def build_model(
    params: SystemParams, speed, start_angle=0.0, acceleration=0.0, law_speed=None
) -> SystemModel:
    """Derive the per-run constants at shaft speed ``speed`` [rad/s].

    The shaft angle is phi(t) = ``start_angle`` + omega t + alpha t^2 / 2 with alpha =
    ``acceleration`` [rad/s^2] (a run-up piece; 0 for a constant speed), so that a run continued
    from another keeps its phase. The contact law (EHL film, centrifugal load) is the one at
    ``law_speed`` (default ``speed``): constant over the piece.
    """
    r, s = params.rotor, params.damper
    m = masses(params)
    load = -r.gravity * m * jnp.tile(jnp.array([0.0, 1.0]), m.shape[0] // 2)
    if s.location != "none":
        load = load.at[JOURNAL_Y].add(s.spring_preload)
    return SystemModel(
        params=params,
        speed=jnp.asarray(speed, dtype=float),
        law=brg.contact_law(params.bearing, speed if law_speed is None else law_speed),
        defects=tuple(brg.defect_geometry(params.bearing, d) for d in all_defects(params)),
        inverse_mass=1.0 / m,
        static_load=load,
        mass_eccentricity=jnp.asarray(r.disk_mass * r.unbalance_eccentricity, dtype=float),
        start_angle=jnp.asarray(start_angle, dtype=float),
        acceleration=jnp.asarray(acceleration, dtype=float),
    )


class Forces(NamedTuple):
    """Nonlinear support forces at one instant [N]."""

    bearing_a: jax.Array  # (2,) on station A (inner race)
    bearing_b: jax.Array  # (2,) on station B
    damper: jax.Array  # (2,) film force on the journal; zeros without a damper


def shaft_angle(model: SystemModel, t):
    """phi(t) = phi_0 + omega t + alpha t^2 / 2 [rad] at time t [s] (omega t at a constant speed
    from angle 0, exactly: the added terms are zeros)."""
    return model.start_angle + model.speed * t + 0.5 * model.acceleration * t * t


def shaft_speed(model: SystemModel, t):
    """omega(t) = omega + alpha t [rad/s]."""
    return model.speed + model.acceleration * t


def kinematics(model: SystemModel, t) -> brg.BearingKinematics:
    """Cage, shaft and defect angles at time t [s], from the shaft angle :func:`shaft_angle`."""
    return brg.kinematics(model.params.bearing, model.defects, shaft_angle(model, t))


class TimeInputs(NamedTuple):
    """What the right-hand side needs of the time alone: the cos and sin of the turning angles
    (:func:`jaxrotor.bearing.turning_angles`: shaft, cage, ball defects). :func:`time_inputs`
    builds it; the integrator evaluates it once per stage time, in one vectorised block, and
    hands it to :func:`vector_field`, which derives the rest (ball directions, defect depths)."""

    cos: jax.Array
    sin: jax.Array


def time_inputs(t, model: SystemModel) -> TimeInputs:
    """:class:`TimeInputs` at time t [s]: the ``inputs`` of :func:`jaxrotor.integrate.integrate`."""
    angles = brg.turning_angles(model.params.bearing, model.defects, shaft_angle(model, t))
    return TimeInputs(jnp.cos(angles), jnp.sin(angles))


def _kinematics_and_balls(model: SystemModel, u: TimeInputs):
    b = model.params.bearing
    kin = brg.kinematics_from_trig(b, model.defects, u.cos, u.sin)
    return kin, brg.ball_geometry(b, model.defects, kin)


def _bearing_displacements(params: SystemParams, q):
    """Inner race relative to outer race [m] at A and B (Eq. 12; minus the journal under an
    SFD)."""
    loc = params.damper.location
    journal = q[JOURNAL] if loc != "none" else 0.0
    rel_a = q[STATION_A] - (journal if loc == "A" else 0.0)
    rel_b = q[STATION_B] - (journal if loc == "B" else 0.0)
    return rel_a, rel_b


def _support_and_loads(model: SystemModel, q, v, balls: brg.BallGeometry, damper=True):
    p = model.params
    rel_a, rel_b = _bearing_displacements(p, q)
    loads = brg.pair_loads(p.bearing, model.law, balls, rel_a, rel_b)
    fa, fb = brg.forces_from_loads(balls, loads)
    if p.damper.location == "none" or not damper:
        fs = jnp.zeros(2, q.dtype)
    else:
        fs = jnp.stack(
            sfd_model.squeeze_film_force(
                p.damper, q[JOURNAL_X], q[JOURNAL_Y], v[JOURNAL_X], v[JOURNAL_Y]
            )
        )
    return Forces(fa, fb, fs), loads


def support_forces(model: SystemModel, t, q, v) -> Forces:
    """Bearing forces (Eqs. 11–17) and the damper film force (Eq. 3) at time t [s]."""
    return support_forces_and_loads(model, t, q, v)[0]


def support_forces_and_loads(model: SystemModel, t, q, v) -> tuple[Forces, jax.Array]:
    """:func:`support_forces` and the ball loads [N], shape (2, N) (bearings A, B), of the same
    contact solve."""
    _, balls = _kinematics_and_balls(model, time_inputs(t, model))
    return _support_and_loads(model, q, v, balls)


def ball_loads(model: SystemModel, t, q):
    """Per-ball loads [N] of bearings A and B at time t: two arrays of shape (N,)."""
    p = model.params
    kin = kinematics(model, t)
    rel_a, rel_b = _bearing_displacements(p, q)
    la = brg.ball_loads(p.bearing, model.defects, model.law, kin, "A", rel_a[0], rel_a[1])[0]
    lb = brg.ball_loads(p.bearing, model.defects, model.law, kin, "B", rel_b[0], rel_b[1])[0]
    return la, lb


def generalized_forces(
    model: SystemModel, t, q, v, *, unbalance=True, damper=True, u: TimeInputs | None = None
):
    """Right-hand side of M a = f(t, q, v) [N] (Eq. 18), one entry per coordinate.

    ``damper=False`` drops the film force (it vanishes at v = 0; the static problem uses this so
    that a trial position beyond the clearance does not give NaN). ``u``: :func:`time_inputs` at
    t, when the caller has it."""
    r, s = model.params.rotor, model.params.damper
    u = time_inputs(t, model) if u is None else u
    kin, balls = _kinematics_and_balls(model, u)
    disk, sta_a, sta_b = q[DISK], q[STATION_A], q[STATION_B]
    f, _ = _support_and_loads(model, q, v, balls, damper)
    k, c_o = r.shaft_stiffness, r.station_damping
    f_disk = -r.disk_damping * v[DISK] - k * (2.0 * disk - sta_a - sta_b)
    if unbalance:  # m_r e (omega^2 (cos phi, sin phi) + alpha (sin phi, -cos phi))
        radial = model.mass_eccentricity * shaft_speed(model, t) ** 2
        tangential = model.mass_eccentricity * model.acceleration
        f_disk = f_disk + jnp.stack(
            [
                radial * kin.shaft_cos + tangential * kin.shaft_sin,
                radial * kin.shaft_sin - tangential * kin.shaft_cos,
            ]
        )
    f_a = -c_o * v[STATION_A] - k * (sta_a - disk) + f.bearing_a
    f_b = -c_o * v[STATION_B] - k * (sta_b - disk) + f.bearing_b
    parts = [f_disk, f_a, f_b]
    if s.location != "none":
        reaction = f.bearing_a if s.location == "A" else f.bearing_b  # outer race: -F_bearing
        parts.append(-s.retainer_stiffness * q[JOURNAL] + f.damper - reaction)
    return jnp.concatenate(parts) + model.static_load


def accelerations(model: SystemModel, t, q, v, u: TimeInputs | None = None):
    """d v / dt [m/s^2]: M^-1 f, with the film's added mass on the journal when the damper has
    fluid inertia ((m_s I + M_film(q, v)) a_s = f_s, docs/model.md §12). ``u``: as
    :func:`generalized_forces`."""
    f = generalized_forces(model, t, q, v, u=u)
    acc = f * model.inverse_mass
    sfd = model.params.damper
    if sfd.location != "none" and sfd.inertia:
        m = sfd_model.added_mass(sfd, q[JOURNAL_X], q[JOURNAL_Y], v[JOURNAL_X], v[JOURNAL_Y])
        m = m + sfd.journal_mass * jnp.eye(2)
        det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
        fx, fy = f[JOURNAL_X], f[JOURNAL_Y]
        ax = (m[1, 1] * fx - m[0, 1] * fy) / det
        ay = (m[0, 0] * fy - m[1, 0] * fx) / det
        acc = acc.at[JOURNAL_X].set(ax).at[JOURNAL_Y].set(ay)
    return acc


def vector_field(t, state, model: SystemModel, u: TimeInputs | None = None):
    """d(state)/dt for state = (q, v); ``u``: :func:`time_inputs` at t (computed when absent)."""
    n = state.shape[0] // 2
    q, v = state[:n], state[n:]
    return jnp.concatenate([v, accelerations(model, t, q, v, u)])


# ----------------------------------------------------------------------------- static equilibrium


def _initial_guess(model: SystemModel):
    """A start for Newton with every bearing just in contact under its share of the weight."""
    params, law = model.params, model.law
    r, b, s, loc = params.rotor, params.bearing, params.damper, params.damper.location
    g = r.gravity
    weight = (r.disk_mass + r.station_mass_a + r.station_mass_b) * g
    k_ball = (law.inner_stiffness ** (-2 / 3) + law.outer_stiffness ** (-2 / 3)) ** -1.5
    sag = b.radial_clearance + (0.5 * weight / (2.0 * k_ball)) ** (2.0 / 3.0)
    y_a = y_b = -sag
    y_s = 0.0
    if loc != "none":
        y_s = (s.spring_preload - 0.5 * weight - s.journal_mass * g) / s.retainer_stiffness
        y_a = y_a + (y_s if loc == "A" else 0.0)
        y_b = y_b + (y_s if loc == "B" else 0.0)
    y_r = 0.5 * (y_a + y_b) - r.disk_mass * g / (2.0 * r.shaft_stiffness)
    q = [0.0, y_r, 0.0, y_a, 0.0, y_b] + ([0.0, y_s] if loc != "none" else [])
    return jnp.stack([jnp.asarray(x, dtype=float) for x in q])


SHORTEST_STEP = 0.5**11  # the shortest Newton step the equilibrium solve tries, in full steps


@functools.partial(jax.jit, static_argnames=("iterations",), inline=True)
def static_equilibrium(model: SystemModel, t=0.0, iterations: int = 60):
    """Positions q [m] where the static forces balance (no unbalance, v = 0), by damped Newton.

    The bearing forces are those at time ``t`` (ball and defect positions at t) with the contact
    law at the model's speed (the film depends on it). Each Newton step is the longest of
    1, 1/2, ..., 1/2^11 times the full step that lowers the residual norm (none: the iterate
    stays). Returns ``(q, residual_norm [N])``.
    """
    zeros_v = jnp.zeros(n_dof(model.params))

    def residual(q):
        return generalized_forces(model, t, q, zeros_v, unbalance=False, damper=False)

    def residual_twice(q):  # (value to differentiate, the same value as aux): one evaluation
        r = residual(q)
        return r, r

    def newton(_, carry):
        q, _ = carry
        jac, r = jax.jacfwd(residual_twice, has_aux=True)(q)
        step = jnp.linalg.solve(jac, -r)
        norm = jnp.linalg.norm(r)

        def shorter(state):  # the full step first, then halved until the residual falls
            a, _ = state
            return a / 2.0, jnp.linalg.norm(residual(q + (a / 2.0) * step))

        def keep_halving(state):
            a, trial = state
            return (trial >= norm) & (a > SHORTEST_STEP)

        start = (jnp.full_like(norm, 2.0), jnp.full_like(norm, jnp.inf))  # -> a = 1 first
        a, trial = jax.lax.while_loop(keep_halving, shorter, start)
        moved = trial < norm
        return q + jnp.where(moved, a, 0.0) * step, jnp.where(moved, trial, norm)

    q0 = _initial_guess(model)
    return jax.lax.fori_loop(0, iterations, newton, (q0, jnp.asarray(jnp.inf, q0.dtype)))


def centre_damper(params: SystemParams, speed, t=0.0) -> SystemParams:
    """``params`` with ``damper.spring_preload`` [N] set so that the static journal sits at the
    centre of the damper clearance (an offset retainer spring, docs/model.md §2).

    With the journal held at the centre the outer race is effectively grounded, so the bearing's
    static reaction F_y comes from the no-damper layout; the journal balance then needs
    P = F_y + m_s g. The paper's Eq. 18 has no offset (P = 0): the journal sags under gravity.
    """
    if params.damper.location == "none":
        return params
    preload = _centring_preload(params, speed, t)
    return dataclasses.replace(
        params, damper=dataclasses.replace(params.damper, spring_preload=preload)
    )


@jax.jit  # one compilation per layout (op by op, each call took ~1.3 s)
def _centring_preload(params: SystemParams, speed, t):
    loc = params.damper.location
    grounded = dataclasses.replace(
        params, damper=dataclasses.replace(params.damper, location="none")
    )
    model = build_model(grounded, speed)
    q, _ = static_equilibrium(model, t)
    f = support_forces(model, t, q, jnp.zeros_like(q))
    reaction = f.bearing_a[1] if loc == "A" else f.bearing_b[1]
    return reaction + params.damper.journal_mass * params.rotor.gravity


# ----------------------------------------------------------------------------- linearisation


def linear_matrices(model: SystemModel, q0, t=0.0):
    """(M, C, K) [kg, N s/m, N/m] of the motion linearised about positions ``q0``.

    K = -d f/d q at v = 0 (shaft springs, bearing contact stiffness at time t and the retainer
    spring); C = -d f / d v at v = 0 with the damper taken as its centred linear limit C_0
    (exact only for a journal at the centre: the pi-film force is not linear in v elsewhere).
    """
    params = model.params
    zeros_v = jnp.zeros(n_dof(params))
    stiffness = -jax.jacfwd(
        lambda q: generalized_forces(model, t, q, zeros_v, unbalance=False, damper=False)
    )(q0)
    r = params.rotor
    c = [r.disk_damping, r.station_damping, r.station_damping]
    if params.damper.location != "none":
        c.append(sfd_model.linear_damping(params.damper))
    damping = jnp.diag(jnp.repeat(jnp.stack([jnp.asarray(x, dtype=float) for x in c]), 2))
    return jnp.diag(masses(params)), damping, stiffness


def state_from_positions(q):
    """State (q, 0): at rest at positions q."""
    return jnp.concatenate([q, jnp.zeros_like(q)])


COORDINATE_NAMES = (
    "disk_x",
    "disk_y",
    "station_a_x",
    "station_a_y",
    "station_b_x",
    "station_b_y",
    "journal_x",
    "journal_y",
)


def coordinate_names(params: SystemParams) -> tuple[str, ...]:
    """Channel names of q, in order (the journal's only with a damper)."""
    return COORDINATE_NAMES[: n_dof(params)]


def journal_eccentricity_ratio(params: SystemParams, q):
    """eps = |q_journal| / c_s [-] of positions q (..., n); zeros without a damper."""
    if params.damper.location == "none":
        return jnp.zeros(jnp.shape(q)[:-1])
    return sfd_model.eccentricity_ratio(params.damper, q[..., JOURNAL_X], q[..., JOURNAL_Y])


__all__ = [
    "DISK",
    "JOURNAL",
    "JOURNAL_X",
    "JOURNAL_Y",
    "STATION_A",
    "STATION_B",
    "Forces",
    "SystemModel",
    "TimeInputs",
    "accelerations",
    "ball_loads",
    "build_model",
    "centre_damper",
    "coordinate_names",
    "generalized_forces",
    "journal_eccentricity_ratio",
    "linear_matrices",
    "masses",
    "n_dof",
    "shaft_angle",
    "shaft_speed",
    "static_equilibrium",
    "support_forces",
    "support_forces_and_loads",
    "time_inputs",
    "vector_field",
]
