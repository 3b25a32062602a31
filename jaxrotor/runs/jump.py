"""The jump: multiple steady orbits of a rotor on a pi-film squeeze-film damper (paper Fig. 6).

The paper's Fig. 6 is a cited SFD rotor whose parameters it does not give. This module builds the
textbook rig instead, a rigid rotor of mass M on the damper with a centring spring k and an
unbalance eccentricity u (gravity optional), and finds its band of coexisting orbits two
independent ways (docs/model.md §7):

- :func:`cco_band`: circular centred orbit (CCO) analysis, the algebraic balance of the closed-form
  pi-film forces on a circular orbit of eccentricity ratio eps whirling at the shaft speed w,
  F_r = -K w 2 eps^2 / (1 - eps^2)^2 and F_t = -K w pi eps / (2 (1 - eps^2)^{3/2}) with
  K = mu R l^3 / c^2 (Eq. 3 with eps_dot = 0):

      (M u w^2)^2 = ((k - M w^2) c eps - F_r)^2 + F_t^2;

  the band is the speed range with three roots eps in (0, 1);
- :func:`stepped_sweep`: the time integration of the rig as a machine (:func:`rig_machine`, the
  one model's equations through :func:`jaxrotor.runs.runup.runup`), the speed stepped up (or down)
  level by level, each step a short linear ramp, phase-continuous (the shaft angle is the
  integral of the speed, the unbalance force includes the m u w_dot term), then a dwell long
  enough to settle; the orbit of the damper's journal is measured at the end of each dwell.
  :func:`time_band` is where the run-up and the run-down orbits differ. Any machine with a
  damper runs the same way; the CCO balance applies to one that is a rigid rotor on its damper
  (:func:`cco_rig`).

:func:`count_attractors` looks for coexisting orbits of any machine at fixed speeds from many
initial states at once (``jax.vmap``).
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxrotor.model import damper as sfd_model
from jaxrotor.model import machine as mc
from jaxrotor.model.machines import as_machine, jump_rig
from jaxrotor.model.params import DamperParams, ParameterError, paper_parameters


class JumpRig(NamedTuple):
    """Rigid rotor on a pi-film SFD: ``mass`` M [kg], centring ``stiffness`` k [N/m],
    ``unbalance`` eccentricity u [m] (force M u w^2), ``gravity`` [m/s^2] along -y, ``damper``
    (its geometry and oil; location ignored)."""

    mass: float
    stiffness: float
    unbalance: float
    gravity: float
    damper: DamperParams


def issue_rig(unbalance_ratio: float = 0.4) -> JumpRig:
    """The case of docs/model.md §7: M = 10 kg, k = 2e6 N/m, u = 0.4 c, g = 0, the paper's
    damper (mu = 0.02 Pa s, c = 80 um, l = 11 mm, R = 30 mm)."""
    sfd = paper_parameters(sfd_location="B").damper
    return JumpRig(10.0, 2.0e6, unbalance_ratio * float(sfd.radial_clearance), 0.0, sfd)


def rig_machine(rig: JumpRig) -> mc.Machine:
    """The rig as a machine (:func:`jaxrotor.model.machines.jump_rig`): a point node of mass M with
    the unbalance M u, which is the journal of the damper, whose retainer spring is the
    centring spring k; gravity along -y (examples/machines/jump_rig.toml is
    :func:`issue_rig`'s)."""
    check_rig(rig)
    ratio = rig.unbalance / float(rig.damper.radial_clearance)
    return jump_rig(
        ratio, mass=rig.mass, stiffness=rig.stiffness, gravity=rig.gravity, damper=rig.damper
    )


def cco_rig(machine: mc.Machine) -> JumpRig:
    """The rig whose CCO balance describes ``machine``: a rigid rotor (one node, no shaft) that
    is the journal of its one damper, with no other support, spring or preload and no gravity
    along x. A :class:`ParameterError` says which of these the machine breaks."""
    films = [s for s in machine.supports if s.has_film]
    why = []
    if len(mc.node_names(machine)) != 1:
        why.append(f"{len(mc.node_names(machine))} nodes (a rigid rotor has one)")
    if len(films) != 1 or len(machine.supports) != 1:
        why.append("supports other than one damper")
    if machine.springs:
        why.append("springs")
    if float(machine.gravity_x) != 0:
        why.append("gravity along x")
    if not why:
        d = films[0].damper
        if float(d.spring_preload) != 0:
            why.append("a retainer preload")
        if d.inertia or float(d.end_seal) != 0:
            why.append("fluid inertia or end seals (the balance is the open film's, inertialess)")
    if why:
        raise ParameterError(
            f"{machine.name}: the CCO balance is that of a rigid rotor on its damper; this "
            f"machine has {', '.join(why)}"
        )
    damper = films[0].damper
    mass = sum(float(m.mass) for m in (*machine.masses, *machine.disks))
    unbalance = sum(float(m.unbalance) for m in (*machine.masses, *machine.disks))
    return JumpRig(
        mass, float(damper.retainer_stiffness), unbalance / mass, -float(machine.gravity_y), damper
    )


def check_rig(rig: JumpRig) -> JumpRig:
    for name in ("mass", "stiffness"):
        value = float(getattr(rig, name))
        if not (math.isfinite(value) and value > 0):
            raise ParameterError(f"rig.{name} = {value!r}; allowed: a finite number > 0")
    for name in ("unbalance", "gravity"):
        value = float(getattr(rig, name))
        if not (math.isfinite(value) and value >= 0):
            raise ParameterError(f"rig.{name} = {value!r}; allowed: a finite number >= 0")
    return rig


# ----------------------------------------------------------------------------- CCO analysis


def cco_residual(rig: JumpRig, speed, eps):
    """G(eps) = ((k - M w^2) c eps - F_r)^2 + F_t^2 - (M u w^2)^2 [N^2]: zero on a CCO (the
    pi-film's forces, or the full film's, F_r = 0 and F_t = -K w pi eps / (1 - eps^2)^{3/2})."""
    sfd = rig.damper
    c, big_k, w = sfd.radial_clearance, sfd_model.force_coefficient(sfd), speed
    f_r, f_t = sfd_model.film_model(sfd).circular_orbit_forces(big_k, w, eps)
    return (
        ((rig.stiffness - rig.mass * w**2) * c * eps - f_r) ** 2
        + f_t**2
        - (rig.mass * rig.unbalance * w**2) ** 2
    )


def cco_solutions(rig: JumpRig, speed: float, grid: int = 20001) -> np.ndarray:
    """Every CCO eccentricity ratio eps in (0, 1) at ``speed`` [rad/s]: the sign changes of
    :func:`cco_residual` on a grid, each refined by bisection to 1e-12."""
    e = np.linspace(1e-6, 1.0 - 1e-9, grid)
    g = np.asarray(cco_residual(rig, speed, e))
    roots = []
    for i in np.nonzero(np.sign(g[1:]) != np.sign(g[:-1]))[0]:
        lo, hi = e[i], e[i + 1]
        g_lo = g[i]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            g_mid = float(cco_residual(rig, speed, mid))
            if np.sign(g_mid) == np.sign(g_lo):
                lo, g_lo = mid, g_mid
            else:
                hi = mid
            if hi - lo < 1e-12:
                break
        roots.append(0.5 * (lo + hi))
    return np.array(roots)


def _band_edge(rig, inside: float, outside: float, tol: float) -> float:
    """Bisect the speed between one with 3 CCO roots (``inside``) and one with 1."""
    while abs(outside - inside) > tol:
        mid = 0.5 * (inside + outside)
        if len(cco_solutions(rig, mid)) >= 3:
            inside = mid
        else:
            outside = mid
    return 0.5 * (inside + outside)


class CcoBand(NamedTuple):
    """The CCO picture over ``speeds`` [rad/s]: ``solutions`` (one array of eps per speed),
    ``bands`` [(low, high)] rad/s where three orbits coexist, each edge refined by bisection
    (an open end at the grid's edge is the grid's value)."""

    speeds: np.ndarray
    solutions: list[np.ndarray]
    bands: list[tuple[float, float]]


def cco_band(rig: JumpRig, speeds, tol: float = 0.01) -> CcoBand:
    """CCO solutions on the speed grid and the bands of three solutions, edges to ``tol``
    [rad/s]."""
    check_rig(rig)
    speeds = np.asarray(speeds, float)
    sols = [cco_solutions(rig, w) for w in speeds]
    multi = np.array([len(s) >= 3 for s in sols])
    bands = []
    i = 0
    while i < len(speeds):
        if not multi[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(speeds) and multi[j + 1]:
            j += 1
        low = speeds[i] if i == 0 else _band_edge(rig, speeds[i], speeds[i - 1], tol)
        high = speeds[j] if j == len(speeds) - 1 else _band_edge(rig, speeds[j], speeds[j + 1], tol)
        bands.append((float(low), float(high)))
        i = j + 1
    return CcoBand(speeds, sols, bands)


# ----------------------------------------------------------------------------- time integration


class SteppedProfile(NamedTuple):
    """Speed levels w_k [rad/s], each reached by a linear ramp of ``ramp_s`` then held for
    ``dwell_s`` (the first level is held from t = 0)."""

    levels: np.ndarray
    ramp_s: float
    dwell_s: float

    def knots(self):
        """(t_j, w_j) of the piecewise-linear speed w(t)."""
        t, w = [0.0, self.dwell_s], [self.levels[0], self.levels[0]]
        for level in self.levels[1:]:
            t += [t[-1] + self.ramp_s, t[-1] + self.ramp_s + self.dwell_s]
            w += [level, level]
        return np.array(t), np.array(w, float)

    @property
    def duration_s(self) -> float:
        return self.dwell_s + (len(self.levels) - 1) * (self.ramp_s + self.dwell_s)


class SweepResult(NamedTuple):
    """Orbit at the end of each dwell of a stepped sweep: ``speeds`` [rad/s] (in the order run),
    ``eccentricity`` the mean |x| / c over the last ``measure_s`` of the dwell, ``spread`` its
    max - min there (0 for a circular orbit)."""

    speeds: np.ndarray
    eccentricity: np.ndarray
    spread: np.ndarray


def _dwell_orbits(t, radius, prof: SteppedProfile, measure_s: float) -> SweepResult:
    """The orbit's mean eccentricity ratio and its spread over the last ``measure_s`` [s] of each
    dwell of ``prof``, from ``radius`` |x| / c at the sample times ``t`` [s]."""
    ends = prof.dwell_s + np.arange(len(prof.levels)) * (prof.ramp_s + prof.dwell_s)
    period = float(t[1] - t[0])  # the samples are at (k + 1) period
    count = max(round(measure_s / period), 1)
    ecc, spread = [], []
    for end in ends:
        last = round(end / period) - 1  # by index: a time compared near a boundary rounds
        sel = slice(max(last - count + 1, 0), last + 1)
        ecc.append(float(np.mean(radius[sel])))
        spread.append(float(np.ptp(radius[sel])))
    return SweepResult(prof.levels, np.array(ecc), np.array(spread))


def stepped_sweep(
    system,
    levels,
    *,
    dwell_s: float = 0.15,
    ramp_s: float = 0.01,
    dt: float = 1e-5,
    measure_s: float = 0.02,
    sample_rate: float = 10_000.0,
    progress=None,
) -> SweepResult:
    """Integrate a machine (a :class:`jaxrotor.Machine`, :func:`rig_machine`, or the paper's
    parameters) through the speed ``levels`` [rad/s] in order (up or down), each reached by a
    ``ramp_s`` linear ramp and held ``dwell_s`` (:func:`jaxrotor.runs.runup.runup`:
    phase-continuous, the m e w_dot term, from the static equilibrium at the first level), and
    measure the orbit of its first damper's journal at the end of each dwell as |x| / c."""
    from jaxrotor.runs import runup

    machine = as_machine(system)
    dampers = [s for s in machine.supports if s.has_film]
    if not dampers:
        raise ParameterError("the machine has no [[damper]]: there is no journal orbit to follow")
    levels = np.asarray(levels, float)
    prof = SteppedProfile(levels, ramp_s, dwell_s)
    run = runup.runup(
        machine,
        runup.SpeedProfile(*prof.knots()),
        dt=dt,
        sample_rate=sample_rate,
        progress=progress,
    )
    names = mc.coordinate_names(machine)
    jx, jy = (names[int(i)] for i in mc.layout(machine).translation(dampers[0].inner_node()))
    radius = np.hypot(run.channels[jx], run.channels[jy]) / float(
        dampers[0].damper.radial_clearance
    )
    return _dwell_orbits(run.time, radius, prof, measure_s)


def time_band(up: SweepResult, down: SweepResult, threshold: float = 0.02):
    """[low, high] rad/s where the run-up and run-down orbits differ by more than ``threshold``
    in eps (edges: half-way to the next level), or None where they agree everywhere."""
    speeds = up.speeds
    order = np.argsort(down.speeds)
    if not np.allclose(down.speeds[order], speeds):
        raise ParameterError("time_band: the run-up and run-down must visit the same levels")
    differ = np.abs(up.eccentricity - down.eccentricity[order]) > threshold
    if not differ.any():
        return None
    i, j = np.nonzero(differ)[0][[0, -1]]
    low = speeds[i] if i == 0 else 0.5 * (speeds[i] + speeds[i - 1])
    high = speeds[j] if j == len(speeds) - 1 else 0.5 * (speeds[j] + speeds[j + 1])
    return [float(low), float(high)]


# ----------------------------------------------------------------------------- full rotor


@functools.partial(jax.jit, static_argnames=("proto", "channels"))
def _orbit_features(system, y0, speed, proto, channels: tuple[str, ...]):
    """The 1x amplitude and the RMS [m] of each of ``channels`` over the record of one run from
    the state ``y0`` (NaN where the run diverged or a journal reached its clearance): one
    compilation per machine layout, protocol and number of starts, whatever the speed."""
    from jaxrotor.runs.simulate import simulate

    res = simulate(system, speed, protocol=proto, initial_state=y0)
    t = res.time + proto.transient_seconds
    w = 0.5 - 0.5 * jnp.cos(2 * jnp.pi * jnp.arange(t.shape[0]) / t.shape[0])
    out = []
    for ch in channels:
        x = res.channels[ch] - jnp.mean(res.channels[ch])
        u = 2 * jnp.sum(w * x * jnp.exp(-1j * speed * t)) / jnp.sum(w)
        out += [jnp.abs(u), jnp.sqrt(jnp.mean(x**2))]
    ok = res.diagnostics["finite"] & (res.diagnostics["max_eccentricity_ratio"] < 1)
    return jnp.where(ok, jnp.stack(out), jnp.nan)


def _watched_nodes(machine: mc.Machine) -> tuple[list[int], list[int]]:
    """(the nodes whose orbits tell the attractors apart: the first unbalanced body's and each
    damper's journal; the journals)."""
    journals = [s.inner_node() for s in machine.supports if s.has_film]
    bodies = [b.node for b in (*machine.disks, *machine.masses) if float(b.unbalance) > 0]
    body = bodies[:1] or [b.node for b in (*machine.disks, *machine.masses)][:1]
    return list(dict.fromkeys(body + journals)), journals


def count_attractors(
    system,
    speed: float,
    *,
    n_initial: int = 16,
    seed: int = 0,
    transient_seconds: float = 0.3,
    record_seconds: float = 0.05,
    tolerance: float = 0.02,
):
    """Distinct steady orbits of a system (a machine or the paper's parameters) at ``speed``
    [rad/s] from ``n_initial`` random initial states at once (vmapped): each damper journal
    anywhere within 0.8 of its clearance (or, without a damper, the first unbalanced body
    within 5 um of the bearing centres) with velocities up to 10 mm/s, the rest at the static
    equilibrium. Two orbits are the same when the (x, y) 1x amplitudes and RMS of the first
    unbalanced body and the journals agree within ``tolerance`` (relative).

    Returns ``(count, features)``: features (n_initial, k) per start, NaN for a diverged one."""
    from jaxrotor.runs.simulate import _build_model_jit, _initial_jit, make_protocol

    machine = as_machine(system)
    proto = make_protocol(
        speed,
        transient_seconds=transient_seconds,
        record_seconds=record_seconds,
        initial_state="given",
    )
    q_eq = np.asarray(_initial_jit(_build_model_jit(system, speed), "equilibrium"))
    names = mc.coordinate_names(machine)
    lay = mc.layout(machine)
    n = len(names)
    rng = np.random.default_rng(seed)
    starts = np.tile(q_eq, (n_initial, 1))
    r = rng.uniform(0, 1, n_initial)
    a = rng.uniform(0, 2 * np.pi, n_initial)
    watched, journals = _watched_nodes(machine)
    films = {s.inner_node(): s for s in machine.supports if s.has_film}
    for node in journals or watched[:1]:
        c = float(films[node].damper.radial_clearance) if node in films else None
        radius = 0.8 * c * np.sqrt(r) if c is not None else 5e-6 * np.sqrt(r)
        ix, iy = (int(i) for i in lay.translation(node))
        starts[:, ix] = radius * np.cos(a)  # about the bearing centres, as the clearance is
        starts[:, iy] = radius * np.sin(a)
    starts[:, n:] = rng.uniform(-1e-2, 1e-2, (n_initial, n))
    starts[0] = q_eq  # one start at the static equilibrium itself
    channels = tuple(names[int(i)] for node in watched for i in lay.translation(node))

    run = jax.vmap(_orbit_features, in_axes=(None, 0, None, None, None))  # every start at once
    w = jnp.asarray(speed, dtype=float)
    feats = np.asarray(run(system, jnp.asarray(starts), w, proto, channels))
    groups: list[np.ndarray] = []
    for f in feats:
        if not np.all(np.isfinite(f)):
            continue
        if not any(
            np.all(np.abs(f - g) <= tolerance * np.maximum(np.abs(g), 1e-12)) for g in groups
        ):
            groups.append(f)
    return len(groups), feats


__all__ = [
    "CcoBand",
    "JumpRig",
    "SteppedProfile",
    "SweepResult",
    "cco_band",
    "cco_residual",
    "cco_rig",
    "cco_solutions",
    "count_attractors",
    "issue_rig",
    "rig_machine",
    "stepped_sweep",
    "time_band",
]
