"""A machine assembled from components: a finite-element shaft with gyroscopics, disks, lumped
masses, springs and supports (linear bearings, nonlinear ball bearings, squeeze-film dampers).

    M q'' + (C + omega G) q' + K q = f_gravity + f_unbalance(t) + sum_s f_s(q, q', t)       (1)

``M, C, G, K`` are assembled once from the linear components (:mod:`jaxrotor.model.components`,
:mod:`jaxrotor.model.shaft`), one loop over them; each nonlinear support adds its own force. The
paper's Eq. 18 machine is one such assembly (:func:`jaxrotor.model.machines.paper`): four point
nodes, the shaft springs k and the dampers c, c_o as :class:`~jaxrotor.model.components.Spring`,
the ball bearings and the damper as supports.

Conventions (docs/machine.md): x horizontal, y up, the shaft along z spinning at +omega (x
towards y); shaft nodes carry (x, y, theta_x, theta_y), point nodes (x, y); SI units.

What is here: the assembly (:func:`layout`, :func:`linear_matrices`), the equations of motion
(:func:`vector_field`), the static equilibrium (:func:`static_equilibrium`), the linearisation
about it (:func:`linearize`), modes with whirl and logarithmic decrement (:func:`modes`) and the
RK4 step check (:func:`check_step`). The Campbell diagram and the unbalance response of any
system are :func:`jaxrotor.linear.modal.campbell` and
:func:`jaxrotor.linear.modal.unbalance_response`; a run is :func:`jaxrotor.simulate`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxrotor.model import eigen, integrate
from jaxrotor.model.components import GROUND, Layout, place
from jaxrotor.model.params import ParameterError, _leaf, _pytree, _static
from jaxrotor.model.shaft import NODE_DOF_NAMES

LINEAR_PARTS = ("elements", "disks", "masses", "springs")


@_pytree
@dataclasses.dataclass(frozen=True)
class Machine:
    """Nodes and what joins them. ``shaft_nodes`` shaft nodes (0 .. S-1) carry 4 coordinates,
    then the ``point_nodes`` (named) carry 2. Every continuous value is a float leaf."""

    elements: tuple = ()  # jaxrotor.model.shaft.ShaftElement
    disks: tuple = ()  # Disk
    masses: tuple = ()  # PointMass
    springs: tuple = ()  # Spring
    supports: tuple = ()  # LinearBearing, BallBearing, SqueezeFilmDamper
    gravity_x: float = _leaf("m/s^2", "gravitational acceleration along x", "machine", default=0.0)
    gravity_y: float = _leaf(
        "m/s^2", "gravitational acceleration along y (-9.81: y up)", "machine", default=-9.81
    )
    shaft_nodes: int = _static("number of shaft nodes (4 coordinates each)", "machine", default=0)
    point_nodes: tuple = _static(
        "names of the point nodes (2 coordinates each)", "machine", default=()
    )
    name: str = _static("the machine's name", "machine", default="machine")
    torsion: bool = _static(
        "also compute the torsional modes of the shaft and disks (linear, decoupled from "
        "bending; modes and Campbell only)",
        "machine",
        default=False,
    )
    kept_modes: int = _static(
        "Craig-Bampton reduction: the fixed-interface modes kept per bending plane "
        "(:func:`reduce`); -1 = the full model",
        "machine",
        default=-1,
    )


def validate(machine: Machine) -> Machine:
    """Refuse impossible concrete values of the machine's supports (each one's ``validate``: a
    defect wider than its ball, a negative clearance, ...) with a
    :class:`~jaxrotor.ParameterError` naming the value's path (``supports.1.defects.0.width``,
    the path :func:`jaxrotor.replace` takes). Returns ``machine``."""
    for i, s in enumerate(machine.supports):
        s.validate(f"supports.{i}")
    return machine


def layout(machine: Machine) -> Layout:
    """Where each node's coordinates sit in q: shaft nodes first, then point nodes."""
    sizes = (4,) * machine.shaft_nodes + (2,) * len(machine.point_nodes)
    offsets = tuple(int(x) for x in np.concatenate([[0], np.cumsum(sizes)[:-1]])) if sizes else ()
    return Layout(offsets, sizes)


def node_names(machine: Machine) -> tuple[str, ...]:
    """``"node0"``, ... for the shaft nodes, then the point nodes' names."""
    return tuple(f"node{i}" for i in range(machine.shaft_nodes)) + tuple(machine.point_nodes)


def coordinate_names(machine: Machine) -> tuple[str, ...]:
    """The name of every coordinate of q: ``node3_theta_x``, ``disk_y``, ..."""
    names = []
    for i, node in enumerate(node_names(machine)):
        for d in NODE_DOF_NAMES[: layout(machine).sizes[i]]:
            names.append(f"{node}_{d}")
    return tuple(names)


def node_positions(machine: Machine) -> np.ndarray:
    """Axial position z [m] of each shaft node (node 0 at z = 0)."""
    z = np.zeros(machine.shaft_nodes)
    for e in machine.elements:
        z[e.node + 1] = z[e.node] + float(e.length)
    return z


def _linear_components(machine: Machine):
    """Every component with linear contributions (a support without any gives none)."""
    return [*machine.disks, *machine.masses, *machine.springs, *machine.supports]


def nonlinear_supports(machine: Machine) -> tuple:
    """The supports with a force of their own (ball bearings, dampers), in order."""
    return tuple(s for s in machine.supports if s.NONLINEAR)


class LinearMatrices(NamedTuple):
    """M, C, G, K of Eq. (1), (n, n) each [kg.., N s/m.., kg m^2 (G per rad/s of spin), N/m..]."""

    mass: jax.Array
    damping: jax.Array
    gyroscopic: jax.Array
    stiffness: jax.Array


def linear_matrices(machine: Machine, speed: Any = 0.0) -> LinearMatrices:
    """Assemble the linear part of Eq. (1) at ``speed`` [rad/s] (tabulated bearings): one loop
    over the shaft elements and one over the other linear components, their blocks added into
    each matrix by one scatter (a scatter per block made the assembly the costliest program to
    compile of a run)."""
    lay = layout(machine)
    n = lay.n_dof
    where: list[list] = [[] for _ in range(4)]  # per matrix: static flat indices of its blocks
    values: list[list] = [[] for _ in range(4)]  # and their values, flattened alike
    groups: dict = {}  # elements of one static configuration, assembled as one vmapped block
    for e in machine.elements:
        groups.setdefault((e.shear, e.rotary_inertia, e.gyroscopic), []).append(e)
    for group in groups.values():
        same = [dataclasses.replace(e, node=0) for e in group]  # the node is static: drop it
        stacked = jax.tree.map(lambda *xs: jnp.stack([jnp.asarray(x, float) for x in xs]), *same)
        blocks = jax.vmap(lambda e: e.matrices())(stacked)  # (E, 8, 8) each
        dofs = np.stack([np.concatenate([lay.dofs(e.node), lay.dofs(e.node + 1)]) for e in group])
        flat = (dofs[:, :, None] * n + dofs[:, None, :]).ravel()
        for i, block in ((0, blocks[0]), (2, blocks[1]), (3, blocks[2])):
            where[i].append(flat)
            values[i].append(jnp.ravel(block))
    for part in _linear_components(machine):
        for dofs, *blocks in part.linear(lay, speed):
            dofs = np.asarray(dofs)
            flat = (dofs[:, None] * n + dofs[None, :]).ravel()
            for i, block in enumerate(blocks):
                where[i].append(flat)
                values[i].append(jnp.ravel(jnp.asarray(block, dtype=float)))
    mats = []
    for idx, vals in zip(where, values, strict=True):
        total = jnp.zeros(n * n)
        if idx:
            total = total.at[np.concatenate(idx)].add(jnp.concatenate(vals))
        mats.append(total.reshape(n, n))
    return LinearMatrices(*mats)


def torsional_matrices(machine: Machine):
    """(M, K) [kg m^2, N m/rad] (S, S) of the shaft nodes' twist about z: the elements'
    :meth:`~jaxrotor.model.shaft.ShaftElement.torsion_matrices` and the disks' polar inertia."""
    n = machine.shaft_nodes
    m, k = jnp.zeros((n, n)), jnp.zeros((n, n))
    for e in machine.elements:
        me, ke = e.torsion_matrices()
        idx = np.ix_([e.node, e.node + 1], [e.node, e.node + 1])
        m, k = m.at[idx].add(me), k.at[idx].add(ke)
    for d in machine.disks:
        m = m.at[d.node, d.node].add(d.polar_inertia)
    return m, k


def gravity_load(machine: Machine, mass) -> jax.Array:
    """f = M a_g [N]: the consistent load of a uniform acceleration (gravity_x, gravity_y) on
    every translation (exact for the consistent mass matrix: a rigid translation)."""
    lay = layout(machine)
    a = jnp.zeros(lay.n_dof)
    for node in range(len(lay.sizes)):
        a = a.at[lay.translation(node)].set(jnp.stack([machine.gravity_x, machine.gravity_y]))
    return mass @ a


def _unbalanced(machine: Machine):
    return [(d.node, d.unbalance, d.unbalance_angle) for d in (*machine.disks, *machine.masses)]


def unbalance_force(
    machine: Machine, shaft_angle, speed, acceleration=None, shaft_trig=None
) -> jax.Array:
    """u omega^2 (cos(phi + a), sin(phi + a)) [N] on the translations of each unbalanced disk
    or mass (u = m e [kg m], a its angle), at shaft angle phi [rad]; with an ``acceleration``
    alpha [rad/s^2] also the tangential u alpha (sin(phi + a), -cos(phi + a)). ``shaft_trig``:
    (cos phi, sin phi) when the caller has them (then by angle addition, no trig of phi)."""
    lay = layout(machine)
    f = jnp.zeros(lay.n_dof)
    for node, u, a in _unbalanced(machine):
        if shaft_trig is None:
            c, s = jnp.cos(shaft_angle + a), jnp.sin(shaft_angle + a)
        else:
            cp, sp = shaft_trig
            ca, sa = jnp.cos(a), jnp.sin(a)
            c, s = cp * ca - sp * sa, sp * ca + cp * sa
        force = u * speed**2 * jnp.stack([c, s])
        if acceleration is not None:
            force = force + u * acceleration * jnp.stack([s, -c])
        f = f + place(lay, node, force)
    return f


# ----------------------------------------------------------------------------- reduction


def boundary_dofs(machine: Machine) -> np.ndarray:
    """The coordinates a reduction keeps physical: the translations of every node a support
    touches (bearings' inner and outer race, damper journals), of every node that
    carries an unbalance (a force: its static response is then exact) and of every point
    node."""
    lay = layout(machine)
    nodes = set(range(machine.shaft_nodes, machine.shaft_nodes + len(machine.point_nodes)))
    nodes.update(node for node, _, _ in _unbalanced(machine))
    for s in machine.supports:
        nodes.update(n for n in s.nodes() if n != GROUND)
    return np.sort(np.concatenate([lay.translation(n) for n in sorted(nodes)] or [[]])).astype(int)


def _plane_interior(machine: Machine, boundary: np.ndarray):
    """The interior coordinates of the x-z plane (x, theta_y of the shaft nodes) not in
    ``boundary``, and their partners in the y-z plane (y, theta_x) with the sign that maps the
    x-z plane's (w, dw/dz) onto them (+1 for y, -1 for theta_x)."""
    xz, yz, sign = [], [], []
    bset = set(boundary.tolist())
    for k in range(machine.shaft_nodes):
        for a, b, sg in ((4 * k, 4 * k + 1, 1.0), (4 * k + 3, 4 * k + 2, -1.0)):
            if a not in bset:
                xz.append(a)
                yz.append(b)
                sign.append(sg)
    return np.array(xz, int), np.array(yz, int), np.array(sign)


def reduction_basis(machine: Machine, mats: LinearMatrices) -> jax.Array:
    """The Craig-Bampton basis T (n, r), q = T q_r (Craig and Bampton 1968):

    - the boundary coordinates (:func:`boundary_dofs`) stay physical, each with its static
      constraint mode -K_ii^-1 K_ib (the interior's static response to a unit boundary motion);
    - ``machine.kept_modes`` fixed-interface modes of each bending plane: the lowest modes of
      the x-z plane's interior (K and M restricted to x, theta_y with the boundary held), the
      same shapes used in the y-z plane. One plane's modes are distinct where the two planes'
      together are degenerate in pairs, so the basis stays differentiable (``jax.jacfwd``).

    Exact for the static response; the retained modes set the accuracy of the dynamics below
    the cutoff (tests/test_machine.py: modes and unbalance response within 1e-3)."""
    n = layout(machine).n_dof
    b = boundary_dofs(machine)
    i = np.setdiff1d(np.arange(n), b)
    k, m = mats.stiffness, mats.mass
    constraint = -jnp.linalg.solve(k[np.ix_(i, i)], k[np.ix_(i, b)])  # (ni, nb)
    xz, yz, sign = _plane_interior(machine, b)
    kp, mp = k[np.ix_(xz, xz)], m[np.ix_(xz, xz)]
    chol = jnp.linalg.cholesky(mp)
    inv = jax.scipy.linalg.solve_triangular(chol, jnp.eye(len(xz)), lower=True)
    _, vec = jnp.linalg.eigh(inv @ kp @ inv.T)
    shapes = (inv.T @ vec)[:, : machine.kept_modes]  # (nxz, kept), M-orthonormal
    t = jnp.zeros((n, len(b) + 2 * machine.kept_modes))
    t = t.at[b, np.arange(len(b))].set(1.0)
    t = t.at[np.ix_(i, np.arange(len(b)))].set(constraint)
    cols_x = len(b) + np.arange(machine.kept_modes)
    cols_y = cols_x + machine.kept_modes
    t = t.at[np.ix_(xz, cols_x)].set(shapes)
    return t.at[np.ix_(yz, cols_y)].set(sign[:, None] * shapes)


def reduce(machine: Machine, cutoff_hz: float) -> Machine:
    """``machine`` with a Craig-Bampton reduction that keeps, per bending plane, the
    fixed-interface modes below ``cutoff_hz`` [Hz] (at least one)."""
    if not (math.isfinite(cutoff_hz) and cutoff_hz > 0):
        raise ParameterError(f"cutoff_hz = {cutoff_hz!r}; allowed: a frequency > 0 Hz")
    full = dataclasses.replace(machine, kept_modes=-1)
    mats = [np.asarray(a) for a in jax.jit(linear_matrices)(full)]
    b = boundary_dofs(full)
    xz, _, _ = _plane_interior(full, b)
    if not len(xz):
        return full
    w2 = np.linalg.eigvals(np.linalg.solve(mats[0][np.ix_(xz, xz)], mats[3][np.ix_(xz, xz)]))
    hz = np.sqrt(np.maximum(np.sort(w2.real), 0.0)) / (2 * np.pi)
    return dataclasses.replace(machine, kept_modes=max(int(np.sum(hz < cutoff_hz)), 1))


# ----------------------------------------------------------------------------- equations of motion


class StepConstants(NamedTuple):
    """The right-hand side's constants in the form the time loop uses (:func:`accelerations`),
    derived once per run by :func:`build_model`, r the model's coordinates, P the ports (the
    nodes that nonlinear supports touch, :func:`ports`):

        q'' = offset + drift (q, v) + unbalance(t) + port_write F(port_read q, port_read v, t)

    Hoisting M^-1 into the constants leaves one matrix-vector product for the linear part and
    one for the supports' forces, read and written at the ports only."""

    offset: jax.Array  # M^-1 f_gravity (r,) [m/s^2]
    drift: jax.Array  # -M^-1 [K, C + omega G] (r, 2r)
    unbalance_cos: jax.Array  # sum_d u_d M^-1 T^T (cos a_d, sin a_d) at node d (r,) [m]
    unbalance_sin: jax.Array  # the same of (-sin a_d, cos a_d) (r,) [m]
    port_read: Any  # T restricted to the ports' translations (2P, r); None without a reduction
    port_write: jax.Array  # M^-1 T^T at the ports' translations (r, 2P) [1/kg]
    ramp_gyroscopic: Any  # M^-1 G (r, r) on a run-up piece, else None


class MachineModel(NamedTuple):
    """What the right-hand side needs at one speed, derived once per run."""

    machine: Machine
    speed: jax.Array  # [rad/s]
    inverse_mass: jax.Array  # M^-1 (r, r), r = n or the reduced size
    damping: jax.Array  # C + omega G (r, r)
    stiffness: jax.Array  # K (r, r)
    static_load: jax.Array  # gravity [N] (r,)
    caches: tuple  # per nonlinear support: its per-run constants (contact law, defects)
    basis: Any = None  # q = T q_r (n, r) with a reduction (:func:`reduction_basis`), else None
    # with films that have fluid inertia: (U, W, S), U (r, 2k) the k journals' translations in
    # the model's coordinates, W = M^-1 U, S = U^T M^-1 U (:func:`accelerations`)
    film_inertia: Any = None
    # a run-up piece (:func:`build_model`'s ``acceleration``): (alpha [rad/s^2], G (r, r));
    # None at a constant speed
    ramp: Any = None
    step: Any = None  # StepConstants
    start_angle: Any = 0.0  # phi_0, the shaft angle at t = 0 [rad]


def shaft_angle(model: MachineModel, t):
    """phi(t) [rad]: phi_0 + omega t at a constant speed, phi_0 + omega t + alpha t^2 / 2 on a
    run-up piece."""
    if model.ramp is None:
        return model.start_angle + model.speed * t
    alpha, _ = model.ramp
    return model.start_angle + model.speed * t + 0.5 * alpha * t * t


def _expand(model: MachineModel, x):
    """Physical coordinates (n,) of model coordinates x."""
    return x if model.basis is None else model.basis @ x


def _project(model: MachineModel, f):
    """Generalised forces in model coordinates of physical forces f (n,): T^T f."""
    return f if model.basis is None else model.basis.T @ f


def reduced_matrices(machine: Machine, speed: Any = 0.0, mats: LinearMatrices | None = None):
    """(M, C, G, K, T) in the model's coordinates: the assembled matrices (``mats``, when the
    caller has them), projected on the Craig-Bampton basis T when ``machine.kept_modes`` >= 0
    (T = None otherwise)."""
    mats = linear_matrices(machine, speed) if mats is None else mats
    if machine.kept_modes < 0:
        return (*mats, None)
    t = reduction_basis(machine, mats)
    m, c, g, k = (t.T @ a @ t for a in mats)
    return m, c, g, k, t


@functools.partial(jax.jit, inline=True)
def build_model(
    machine: Machine, speed, start_angle=None, acceleration=None, law_speed=None
) -> MachineModel:
    """The per-run constants of ``machine`` at shaft speed ``speed`` [rad/s], the shaft angle
    phi_0 + omega t from ``start_angle`` phi_0 [rad] (default 0).

    A run-up piece (``acceleration`` alpha [rad/s^2] given): the shaft angle is phi_0 + omega t
    + alpha t^2 / 2, the unbalance force has its u alpha term
    and the gyroscopic moment is (omega + alpha t) G, exact at every step; the constants that
    depend on speed otherwise (the ball bearings' contact law, tabulated linear bearings and the
    reduction basis) are those at ``law_speed`` (default ``speed``), constant over the piece."""
    speed = jnp.asarray(speed, dtype=float)
    at = speed if law_speed is None else jnp.asarray(law_speed, dtype=float)
    physical = linear_matrices(machine, at)
    m, c, g, k, t = reduced_matrices(machine, at, physical)
    load = gravity_load(machine, physical.mass)
    inverse = jnp.linalg.inv(m)
    ramp = None
    if acceleration is not None:
        ramp = (jnp.asarray(acceleration, dtype=float), g)
    static_load = load if t is None else t.T @ load
    damping = c + speed * g
    return MachineModel(
        machine=machine,
        speed=speed,
        inverse_mass=inverse,
        damping=damping,
        stiffness=k,
        static_load=static_load,
        caches=_prepare(machine, at),
        basis=t,
        film_inertia=_film_inertia_constants(machine, inverse, t),
        ramp=ramp,
        step=_step_constants(machine, inverse, k, damping, static_load, t, ramp),
        start_angle=jnp.asarray(0.0 if start_angle is None else start_angle, dtype=float),
    )


def _prepare(machine: Machine, speed) -> tuple:
    """Each nonlinear support's per-run constants (its ``prepare``), those that supports share
    computed once: ``shared`` is handed to each, and a ball bearing keeps its contact law there
    under its parameters' identity (two bearings of one :class:`~jaxrotor.BearingParams`, as the
    paper's rig has, build one law and one EHL table)."""
    shared: dict = {}
    return tuple(s.prepare(speed, shared) for s in nonlinear_supports(machine))


def ports(machine: Machine) -> tuple[int, ...]:
    """The nodes whose translations the nonlinear supports read and load (a bearing's inner and
    outer race, a damper's journal), in increasing order: the time loop's ports."""
    nodes = set()
    for s in nonlinear_supports(machine):
        nodes.update(n for n in s.nodes() if n != GROUND)
    return tuple(sorted(nodes))


def port_layout(machine: Machine) -> tuple[np.ndarray, Layout]:
    """(the ports' translation indices in q (2P,), a :class:`~jaxrotor.model.components.Layout` of
    the port vector): port i's (x, y) at 2i, 2i + 1, indexed by its node as in q's layout, so that a
    support reads and loads the port vector as it would q."""
    full = layout(machine)
    offsets, sizes = [0] * len(full.sizes), [0] * len(full.sizes)
    for i, node in enumerate(ports(machine)):
        offsets[node], sizes[node] = 2 * i, 2
    dofs = [full.translation(n) for n in ports(machine)]
    indices = np.concatenate(dofs or [np.zeros(0, int)]).astype(int)
    return indices, Layout(tuple(offsets), tuple(sizes))


def _step_constants(machine, inverse, stiffness, damping, static_load, basis, ramp):
    """:class:`StepConstants` of the model's matrices (model coordinates)."""
    lay = layout(machine)
    n = lay.n_dof
    cos_load, sin_load = jnp.zeros(n), jnp.zeros(n)
    for node, u, a in _unbalanced(machine):
        ca, sa = jnp.cos(a), jnp.sin(a)
        cos_load = cos_load + place(lay, node, u * jnp.stack([ca, sa]))
        sin_load = sin_load + place(lay, node, u * jnp.stack([-sa, ca]))
    dofs, _ = port_layout(machine)
    write = jnp.eye(n)[:, dofs] if basis is None else basis[dofs, :].T
    return StepConstants(
        offset=inverse @ static_load,
        drift=-inverse @ jnp.concatenate([stiffness, damping], axis=1),
        unbalance_cos=inverse @ _project_with(basis, cos_load),
        unbalance_sin=inverse @ _project_with(basis, sin_load),
        port_read=None if basis is None else basis[dofs, :],
        port_write=inverse @ write,
        ramp_gyroscopic=None if ramp is None else inverse @ ramp[1],
    )


def _project_with(basis, f):
    return f if basis is None else basis.T @ f


def _inertial_films(machine: Machine) -> tuple:
    """The squeeze-film dampers whose film has fluid inertia (an added mass)."""
    return tuple(s for s in machine.supports if s.has_film_inertia)


def _film_inertia_constants(machine: Machine, inverse_mass, basis):
    """(U, W, S) of :class:`MachineModel` for the inertial films, or None without any."""
    films = _inertial_films(machine)
    if not films:
        return None
    lay = layout(machine)
    dofs = np.concatenate([np.asarray(lay.translation(s.journal)) for s in films])
    u = jnp.eye(lay.n_dof)[:, dofs] if basis is None else basis[dofs, :].T
    w = inverse_mass @ u
    return u, w, u.T @ w


MachineInputs = integrate.Trig
"""The cos and sin of the angles the right-hand side needs at one time (:func:`time_inputs`):
the shaft angle first, then each nonlinear support's turning angles in support order."""


def input_angles(t, model: MachineModel) -> jax.Array:
    """The angles [rad] of :class:`MachineInputs` at time t [s]: the shaft angle phi, then each
    support's ``turning_angles`` at phi (a ball bearing's cage and defect angles)."""
    phi = shaft_angle(model, t)
    parts = [jnp.reshape(jnp.asarray(phi, dtype=float), (1,))]
    for s, cache in zip(nonlinear_supports(model.machine), model.caches, strict=True):
        parts.append(s.turning_angles(phi, cache))
    return jnp.concatenate(parts)


def time_inputs(t, model: MachineModel) -> MachineInputs:
    """:class:`MachineInputs` at time t [s], one vector cos and sin: the ``inputs`` of
    :func:`jaxrotor.model.integrate.integrate`, so that every stage time's trig is computed once and
    shared by every bearing and the unbalances."""
    angles = input_angles(t, model)
    return MachineInputs(jnp.cos(angles), jnp.sin(angles))


def _input_rates(model: MachineModel) -> jax.Array:
    """d/dt of :func:`input_angles` [rad/s] at a constant speed (every angle is affine in phi =
    omega t: the derivative is exact and constant)."""
    return jax.jvp(lambda t: input_angles(t, model), (0.0,), (1.0,))[1]


ROTATING_INPUTS = integrate.RotatingInputs(input_angles, _input_rates)


def stage_inputs(model: MachineModel):
    """The integrator's ``inputs`` for ``model``: at a constant speed, the trig of
    :func:`input_angles` once per step, turned to the other stage times by angle addition
    (:class:`jaxrotor.model.integrate.RotatingInputs`); on a run-up piece (angles quadratic in
    time) :func:`time_inputs` at each stage time."""
    return time_inputs if model.ramp is not None else ROTATING_INPUTS


def _support_trig(model: MachineModel, u: MachineInputs | None):
    """Each nonlinear support's (cos, sin) of the shaft angle and its own turning angles, from
    ``u`` (None for those without angles, or every one without ``u``)."""
    supports = nonlinear_supports(model.machine)
    if u is None:
        return [None] * len(supports)
    out, start = [], 1
    for s, cache in zip(supports, model.caches, strict=True):
        n = s.turning_angles(0.0, cache).shape[0]
        cos = jnp.concatenate([u.cos[:1], u.cos[start : start + n]])  # phi, then its own
        sin = jnp.concatenate([u.sin[:1], u.sin[start : start + n]])
        out.append((cos, sin) if n else None)
        start += n
    return out


FUSED_MATVEC_SIZE = 256  # entries: up to this size a matrix-vector product is fused


def _matvec(a, x):
    """a @ x. A small one is written as a product and a sum, which XLA fuses into the time
    loop's kernel (a dot is a call of its own: 12 per RK4 step of 6 x 6 cost the paper's
    machine 0.6 us); a larger one is a dot (benchmarks/machine_step.py, BENCHMARKS.md)."""
    if a.size <= FUSED_MATVEC_SIZE:  # column by column: elementwise, no reduction
        return functools.reduce(jnp.add, [a[:, j] * x[j] for j in range(a.shape[1])])
    return a @ x


def _at_ports(dofs: np.ndarray, q):
    """q at the port indices ``dofs``: static slices of each (x, y) pair, not a gather."""
    return jnp.concatenate([q[int(i) : int(i) + 2] for i in dofs[::2]])


def accelerations(model: MachineModel, t, q, v, u: MachineInputs | None = None):
    """q'' [model coordinates] of Eq. (1), in the time loop's form (:class:`StepConstants`):
    a0 = M^-1 f. With films of fluid inertia, (M + U A U^T)^-1 f, A the films' added masses
    M_film(q, v) (2x2 each, block-diagonal), by the Woodbury identity: a = a0 - W A (I + S A)^-1
    U^T a0 with W = M^-1 U, S = U^T W (one 2k x 2k solve per stage, k the films).
    ``u``: :func:`time_inputs` at t, when the caller has them."""
    k = model.step
    angle = shaft_angle(model, t)
    a0 = k.offset + _matvec(k.drift, jnp.concatenate([q, v]))
    cp, sp = (jnp.cos(angle), jnp.sin(angle)) if u is None else (u.cos[0], u.sin[0])
    speed, alpha = model.speed, 0.0
    if model.ramp is not None:  # omega(t) = omega + alpha t, the gyroscopic moment with it
        alpha, _ = model.ramp
        speed = speed + alpha * t
        a0 = a0 - (alpha * t) * _matvec(k.ramp_gyroscopic, v)
    w2 = speed * speed  # m e (omega^2 (cos, sin) + alpha (sin, -cos)) of phi + a, each node
    a0 = a0 + (w2 * cp + alpha * sp) * k.unbalance_cos + (w2 * sp - alpha * cp) * k.unbalance_sin
    dofs, lay = port_layout(model.machine)
    x = xv = jnp.zeros(0)  # the ports' positions and velocities (none without supports)
    if len(dofs):
        if k.port_read is None:
            x, xv = _at_ports(dofs, q), _at_ports(dofs, v)
        else:
            x, xv = _matvec(k.port_read, q), _matvec(k.port_read, v)
        f = _supports_force(model, lay, x, xv, angle, _support_trig(model, u))
        a0 = a0 + _matvec(k.port_write, f)
    if model.film_inertia is None:
        return a0
    journals, w, s = model.film_inertia
    blocks = [f.added_mass(lay, x, xv) for f in _inertial_films(model.machine)]
    a = jax.scipy.linalg.block_diag(*blocks)
    return a0 - w @ (a @ jnp.linalg.solve(jnp.eye(a.shape[0]) + s @ a, journals.T @ a0))


def _supports_force(model: MachineModel, lay: Layout, q, v, angle, trig) -> jax.Array:
    """The nonlinear supports' summed force [N] on the coordinates of ``lay`` (q's layout, or
    the ports'), the supports of one ``batch_key`` together (:meth:`batch_force`: one contact
    solve for every ball bearing of one kind), each other one alone."""
    groups: dict = {}
    for i, s in enumerate(nonlinear_supports(model.machine)):
        key = s.batch_key()
        groups.setdefault(("alone", i) if key is None else key, []).append(i)
    supports = nonlinear_supports(model.machine)
    f = jnp.zeros(lay.n_dof)
    for members in groups.values():
        first = supports[members[0]]
        f = f + first.batch_force(
            [supports[i] for i in members], lay, q, v, angle,
            [model.caches[i] for i in members], [trig[i] for i in members],
        )  # fmt: skip
    return f


def support_names(machine: Machine) -> tuple[str, ...]:
    """Each nonlinear support's name, the prefix of its channels: its own ``name``, or its kind
    and its index among the supports (``bearing0``, ``damper2``)."""
    return tuple(s.name or f"{s.KIND}{i}" for i, s in enumerate(nonlinear_supports(machine)))


def observe_supports(model: MachineModel, t, q, v) -> dict:
    """What a run records of the nonlinear supports at time t [s] and physical positions and
    velocities q, v (n,): ``{name_key: value}`` of each support's ``observe`` (a ball bearing's
    force on its inner race ``_fx``, ``_fy`` [N] and ``_max_ball_load`` [N]; a damper's film
    force ``_fx``, ``_fy`` [N] and ``_eccentricity_ratio`` [-]), ``name`` from
    :func:`support_names`."""
    lay, angle = layout(model.machine), shaft_angle(model, t)
    out = {}
    supports = nonlinear_supports(model.machine)
    for name, s, cache in zip(support_names(model.machine), supports, model.caches, strict=True):
        for key, value in s.observe(lay, q, v, angle, cache).items():
            out[f"{name}_{key}"] = value
    return out


def support_forces(
    model: MachineModel, q, v, shaft_angle, *, static=False, u: MachineInputs | None = None
) -> jax.Array:
    """The sum of the nonlinear supports' forces [N] (n,); ``static``: their forces at rest
    (each support's ``static_force``: no film force); ``u``: :func:`time_inputs` at this time,
    when the caller has them."""
    lay = layout(model.machine)
    if not static:
        return _supports_force(model, lay, q, v, shaft_angle, _support_trig(model, u))
    f = jnp.zeros(lay.n_dof)
    for s, cache in zip(nonlinear_supports(model.machine), model.caches, strict=True):
        f = f + s.static_force(lay, q, shaft_angle, cache)
    return f


def generalized_forces(
    model: MachineModel, t, q, v, *, unbalance=True, static=False, u: MachineInputs | None = None
):
    """The right-hand side of M q'' = f [N] (Eq. 1) at time t [s] (shaft angle omega t), in the
    model's coordinates (reduced ones with a reduction: the nonlinear and unbalance forces act
    on the physical coordinates T q and are projected by T^T); ``static``: the supports' forces
    at rest (:func:`support_forces`)."""
    angle = shaft_angle(model, t)
    f = model.static_load - model.stiffness @ q - model.damping @ v
    speed, alpha = model.speed, None
    if model.ramp is not None:  # the gyroscopic moment at omega(t) = omega + alpha t
        alpha, g = model.ramp
        speed = speed + alpha * t
        f = f - (alpha * t) * (g @ v)
    x, xv = _expand(model, q), _expand(model, v)
    physical = support_forces(model, x, xv, angle, static=static, u=u)
    if unbalance:
        shaft_trig = None if u is None else (u.cos[0], u.sin[0])
        physical = physical + unbalance_force(model.machine, angle, speed, alpha, shaft_trig)
    return f + _project(model, physical)


def vector_field(t, state, model: MachineModel, u=None):
    """d(q, v)/dt of Eq. (1); ``u``: :func:`time_inputs` at t (the integrator's, once per stage
    time), else computed here."""
    n = state.shape[0] // 2
    q, v = state[:n], state[n:]
    return jnp.concatenate([v, accelerations(model, t, q, v, u)])


# ----------------------------------------------------------------------------- static equilibrium


def _guide_stiffness(machine: Machine):
    """The supports' soft guide stiffness [N/m] (each one's ``guide``: a spring across a ball
    bearing) that leads Newton into contact (the iteration matrix only; the residual is exact,
    so the root is unchanged)."""
    lay = layout(machine)
    n = lay.n_dof
    k = jnp.zeros((n, n))
    for s in machine.supports:
        for dofs, kb in s.guide(lay):
            k = k.at[np.ix_(dofs, dofs)].add(kb)
    return k


@functools.partial(jax.jit, static_argnames=("iterations",), inline=True)
def static_equilibrium(model: MachineModel, angle=0.0, iterations: int = 80):
    """Positions q [m] where the static forces balance (no unbalance, v = 0, the balls where
    they are at shaft angle ``angle`` [rad]),
    by Newton's method with a line search; the iteration matrix holds a soft spring across each
    ball bearing (:func:`_guide_stiffness`) so that the first steps find the contact. Returns
    ``(q, residual_norm [N])``."""
    n = model.stiffness.shape[0]
    guide = _guide_stiffness(model.machine)
    if model.basis is not None:
        guide = model.basis.T @ guide @ model.basis

    def residual(q):
        x = _expand(model, q)
        forces = _project(model, support_forces(model, x, jnp.zeros_like(x), angle, static=True))
        return model.static_load - model.stiffness @ q + forces

    def step(_, carry):
        q, norm = carry
        r = residual(q)
        jac = jax.jacfwd(residual)(q)
        dq = jnp.linalg.solve(guide - jac, r)
        norm = jnp.linalg.norm(r)

        def shorter(state):
            a, _ = state
            return a / 2.0, jnp.linalg.norm(residual(q + (a / 2.0) * dq))

        def keep(state):
            a, trial = state
            return (trial >= norm) & (a > 0.5**20)

        a, trial = jax.lax.while_loop(keep, shorter, (jnp.asarray(2.0), jnp.asarray(jnp.inf)))
        moved = trial < norm
        return q + jnp.where(moved, a, 0.0) * dq, jnp.where(moved, trial, norm)

    q0 = jnp.zeros(n)
    return jax.lax.fori_loop(0, iterations, step, (q0, jnp.asarray(jnp.inf)))


# ----------------------------------------------------------------------------- linearisation


LinearSystem = eigen.LinearSystem


def model_coordinate_names(machine: Machine) -> tuple[str, ...]:
    """The names of the model's coordinates: the physical ones, or with a reduction the
    boundary coordinates then ``mode1_xz``, ..., ``mode1_yz``, ..."""
    if machine.kept_modes < 0:
        return coordinate_names(machine)
    names = coordinate_names(machine)
    kept = machine.kept_modes
    planes = [f"mode{j + 1}_xz" for j in range(kept)] + [f"mode{j + 1}_yz" for j in range(kept)]
    return tuple(names[i] for i in boundary_dofs(machine)) + tuple(planes)


BALL_POSITIONS = 16  # cage positions over one ball pitch averaged in the bearing stiffness


def _has_nonlinear(machine: Machine) -> bool:
    return bool(nonlinear_supports(machine))


@jax.jit
def _linearize_nonlinear(machine: Machine, speed, angles):
    model = build_model(machine, speed)

    def at(angle):  # the equilibrium, the supports' tangent stiffness and the films' damping
        q, _ = static_equilibrium(model, angle)

        def f(x):
            y = _expand(model, x)
            return _project(model, support_forces(model, y, jnp.zeros_like(y), angle, static=True))

        return q, -jax.jacfwd(f)(q), _films(model, _expand(model, q), "damping")

    qs, k, c = jax.vmap(at)(angles)
    q0 = jnp.mean(qs, axis=0)
    spread = (jnp.min(k, axis=0), jnp.max(k, axis=0))
    mass = _films(model, _expand(model, q0), "mass")
    return q0, jnp.mean(k, axis=0), jnp.mean(c, axis=0), mass, spread


def _films(model: MachineModel, q, kind: str):
    """The supports' linearised film damping [N s/m] or added mass [kg] (``kind`` 'damping' or
    'mass') at physical positions q, in the model's coordinates (each support's
    ``film_linearization``: a damper's, :func:`jaxrotor.model.damper.film_damping`,
    ``film_mass``)."""
    lay = layout(model.machine)
    out = jnp.zeros((lay.n_dof, lay.n_dof))
    for s in model.machine.supports:
        for dofs, block in s.film_linearization(lay, q, kind):
            out = out.at[np.ix_(dofs, dofs)].add(block)
    return out if model.basis is None else model.basis.T @ out @ model.basis


def linearize(
    machine: Machine, speed: float, *, ball_positions: int = BALL_POSITIONS
) -> LinearSystem:
    """The healthy machine linearised about its static equilibrium at ``speed`` [rad/s].

    Linear parts as assembled; each ball bearing's tangent stiffness -df/dq at the static
    positions, averaged over ``ball_positions`` cage positions one ball pitch apart (the varying
    compliance); each damper's film damping averaged over velocity directions
    (:func:`jaxrotor.model.damper.film_damping`). A purely linear machine needs no
    equilibrium (q0 = 0: its modes do not depend on it)."""
    speed = float(speed)
    if not (math.isfinite(speed) and speed >= 0):
        raise ParameterError(f"speed = {speed!r} rad/s; allowed: a finite speed >= 0 rad/s")
    validate(machine)
    m, c, g, k, t = _reduced_jit(machine, speed)
    m, c, g, k = (np.asarray(a) for a in (m, c, g, k))
    t = None if t is None else np.asarray(t)
    n = m.shape[0]
    q0 = np.zeros(n)
    spread = None
    machine = healthy(machine)
    if _has_nonlinear(machine):
        for s in nonlinear_supports(machine):
            s.check_speed(speed)
        pitches = [p for p in (s.ball_pitch() for s in nonlinear_supports(machine)) if p]
        pitch = pitches[0] if pitches else 1.0
        angles = jnp.asarray(pitch * np.arange(ball_positions) / ball_positions)
        q0_, kn, cn, mn, (low, high) = jax.tree.map(
            np.asarray, _linearize_nonlinear(machine, speed, angles)
        )
        if not (np.all(np.isfinite(kn)) and np.all(np.isfinite(q0_))):
            raise ParameterError(
                f"no static equilibrium found at speed = {speed:g} rad/s (non-finite stiffness)"
            )
        q0, k, c, m, spread = q0_, k + kn, c + cn, m + mn, (k + low, k + high)
    return LinearSystem(
        mass=m,
        damping=c,
        stiffness=k,
        q0=q0,
        speed=speed,
        coordinates=model_coordinate_names(machine),
        gyroscopic=g,
        basis=t,
        stiffness_range=spread,
    )


_reduced_jit = jax.jit(reduced_matrices)


def with_model(machine: Machine, choices: dict) -> tuple[Machine, set]:
    """(the machine with each support's model choices replaced, the paths no support had):
    ``choices`` as :meth:`jaxrotor.model.components.Support.with_model`'s, e.g.
    ``{"bearing.contact_law": "hertz"}`` sets every ball bearing's contact law."""
    supports, used = [], set()
    for s in machine.supports:
        new, took = s.with_model(choices)
        supports.append(new)
        used |= took
    return dataclasses.replace(machine, supports=tuple(supports)), set(choices) - used


def healthy(machine: Machine) -> Machine:
    """``machine`` with every defect's width 0 (each support's ``healthy``)."""
    return dataclasses.replace(machine, supports=tuple(s.healthy() for s in machine.supports))


# ----------------------------------------------------------------------------- modes


class MachineModes(NamedTuple):
    """The damped modes (:class:`jaxrotor.model.eigen.Modes`) with, for each, the logarithmic
    decrement delta = 2 pi zeta / sqrt(1 - zeta^2) [-], the whirl of the translations (summed
    over the nodes, "forward" with the shaft), and the undamped natural frequency [Hz] (the
    same machine with C = 0, the gyroscopic coupling kept; matched mode by mode)."""

    modes: eigen.Modes
    log_decrement: np.ndarray
    whirl: tuple[str, ...]
    undamped_hz: np.ndarray


def _translation_whirl(machine: Machine, shapes) -> tuple[str, ...]:
    lay = layout(machine)
    out = []
    for j in range(shapes.shape[1]):
        num = den = 0.0
        for node in range(len(lay.sizes)):
            ux, uy = shapes[lay.translation(node), j]
            num += -2.0 * float((np.conj(ux) * uy).imag)
            den += float(abs(ux) ** 2 + abs(uy) ** 2)
        e = num / den if den > 0 else 0.0
        if e > eigen.PLANAR_ELLIPTICITY:
            out.append("forward")
        elif e < -eigen.PLANAR_ELLIPTICITY:
            out.append("backward")
        else:
            out.append("planar")
    return tuple(out)


def _torsional_hz(machine: Machine) -> np.ndarray:
    """Torsional natural frequencies [Hz] (undamped; the rigid-body twist left out)."""
    if not (machine.torsion and machine.shaft_nodes):
        return np.zeros(0)
    m, k = (np.asarray(a) for a in jax.jit(torsional_matrices)(machine))
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(m, k)).real)
    scale = max(float(np.max(np.abs(w2))), 1.0)
    return np.sqrt(w2[w2 > 1e-9 * scale]) / (2 * np.pi)


def modes(lin: LinearSystem, machine: Machine) -> MachineModes:
    """Modes of :func:`linearize`'s system at its speed, with the torsional ones merged in by
    frequency when ``machine.torsion`` (whirl "torsional", dominant "torsion", no damping)."""
    found = eigen.modes(lin.mass, lin.total_damping, lin.stiffness, lin.coordinates)
    undamped = eigen.modes(lin.mass, lin.total_damping - lin.damping, lin.stiffness)
    und = undamped.frequency_hz
    matched = [und[np.argmin(np.abs(und - f))] if len(und) else np.nan for f in found.frequency_hz]
    physical = found.shapes if lin.basis is None else lin.basis @ found.shapes
    whirl = list(_translation_whirl(machine, physical))
    tors = _torsional_hz(machine)
    if len(tors):
        n = lin.mass.shape[0]
        freq = np.concatenate([found.frequency_hz, tors])
        order = np.argsort(freq, kind="stable")
        pad = np.zeros((n, len(tors)), complex)
        found = eigen.Modes(
            eigenvalues=np.concatenate([found.eigenvalues, 2j * np.pi * tors])[order],
            frequency_hz=freq[order],
            natural_frequency_hz=np.concatenate([found.natural_frequency_hz, tors])[order],
            damping_ratio=np.concatenate([found.damping_ratio, np.zeros(len(tors))])[order],
            whirl=tuple(np.array([*found.whirl, *["torsional"] * len(tors)])[order]),
            dominant=tuple(np.array([*found.dominant, *["torsion"] * len(tors)])[order]),
            shapes=np.concatenate([found.shapes, pad], axis=1)[:, order],
            overdamped=found.overdamped,
        )
        matched = list(np.concatenate([matched, tors])[order])
        whirl = [str(w) for w in np.array([*whirl, *["torsional"] * len(tors)])[order]]
    z = found.damping_ratio
    log_dec = 2 * np.pi * z / np.sqrt(np.maximum(1 - z**2, 1e-300))
    return MachineModes(found, log_dec, tuple(whirl), np.asarray(matched, dtype=float))


def machine_modes(machine: Machine, speed: float) -> tuple[LinearSystem, MachineModes]:
    """:func:`linearize` then :func:`modes`."""
    lin = linearize(machine, speed)
    return lin, modes(lin, machine)


def modes_table(lin: LinearSystem, found: MachineModes, count: int | None = None) -> dict:
    """JSON-ready modes: each with ``frequency_hz`` (damped), ``frequency_rad_s``,
    ``undamped_frequency_hz`` / ``_rad_s`` (C = 0, gyroscopics kept), ``damping_ratio``,
    ``log_decrement``, ``whirl`` and ``dominant``."""
    m = found.modes
    rows = []
    for j in range(len(m.frequency_hz))[:count]:
        rows.append(
            {
                "frequency_hz": float(m.frequency_hz[j]),
                "frequency_rad_s": float(2 * np.pi * m.frequency_hz[j]),
                "undamped_frequency_hz": float(found.undamped_hz[j]),
                "undamped_frequency_rad_s": float(2 * np.pi * found.undamped_hz[j]),
                "damping_ratio": float(m.damping_ratio[j]),
                "log_decrement": float(found.log_decrement[j]),
                "whirl": found.whirl[j],
                "dominant": m.dominant[j],
            }
        )
    return {
        "speed_rad_s": lin.speed,
        "speed_rpm": lin.speed * 60 / (2 * np.pi),
        "modes": rows,
        "note": "frequency_hz: damped natural frequency Im(lambda)/2 pi; undamped_frequency_hz: "
        "the same machine without its damping C (the gyroscopic coupling kept); whirl of the "
        "translations, 'forward' = with the shaft's spin (x towards y)",
    }


# ----------------------------------------------------------------------------- simulation


def _restrict(model: MachineModel, x):
    """Model coordinates of physical x: x itself, or with a reduction the mass-weighted
    least-squares fit (T^T M T)^-1 T^T M x (exact for x in the basis' span)."""
    if model.basis is None:
        return x
    m = linear_matrices(model.machine, model.speed).mass
    t = model.basis
    return jnp.linalg.solve(t.T @ m @ t, t.T @ (m @ x))


RK4_LIMIT = 2.5  # |lambda| dt allowed: RK4 is stable to 2.83 on the imaginary axis, 2.79 real


@jax.jit
def _start(machine: Machine, speed):
    """The static equilibrium q0 of a run in the model's coordinates (balls at shaft angle 0),
    the same in physical coordinates, and the state matrix of the motion linearised there
    (supports' tangent stiffness, films' damping at rest; the retained modes with a reduction):
    one compiled program for the start and the step check."""
    model = build_model(machine, speed)
    q0, _ = static_equilibrium(model)

    def f(x):
        y = _expand(model, x)
        return _project(model, support_forces(model, y, jnp.zeros_like(y), 0.0, static=True))

    k = model.stiffness - jax.jacfwd(f)(q0)
    c = model.damping + _films(model, _expand(model, q0), "damping")
    r = q0.shape[0]
    a = jnp.block(
        [
            [jnp.zeros((r, r)), jnp.eye(r)],
            [-model.inverse_mass @ k, -model.inverse_mass @ c],
        ]
    )
    return q0, a, _expand(model, q0)


def check_step(machine: Machine, speed: float, dt: float) -> float:
    """Refuse a step ``dt`` [s] that RK4 cannot take on this machine: the fastest eigenvalue of
    the motion linearised about the static equilibrium at ``speed`` (shaft high modes, bearing
    contact stiffness, the damper's film) must have |lambda| dt <= :data:`RK4_LIMIT`. Returns
    |lambda|_max [1/s]."""
    _, a, _ = _start(machine, speed)
    return _checked(a, speed, dt)


def _checked(a, speed: float, dt: float) -> float:
    """:func:`check_step` on the state matrix ``a`` of :func:`_start`."""
    fastest = float(np.max(np.abs(np.linalg.eigvals(np.asarray(a)))))
    if not math.isfinite(fastest):
        raise ParameterError(f"no static equilibrium found at speed = {speed:g} rad/s")
    if fastest * dt > RK4_LIMIT:
        raise ParameterError(
            f"dt = {dt:g} s is beyond RK4's stability for this machine: its fastest mode has "
            f"|lambda| = {fastest:.4g} 1/s; allowed: dt <= {RK4_LIMIT / fastest:.3g} s, or "
            "fewer, longer shaft elements (their high modes set the limit)"
        )
    return fastest


def equilibrium_state(machine: Machine, speed):
    """(q, 0) at the static equilibrium of ``machine`` at ``speed`` [rad/s]."""
    _, _, q = _start(machine, speed)
    return jnp.concatenate([q, jnp.zeros_like(q)])


def reference_bearing(machine: Machine):
    """(the bearing whose lines name a run's peaks, its defect kinds): the first support with
    rolling elements (``defect_kinds`` not None) and a defect, else the first with rolling
    elements (its kinds then ('inner',)); (None, ()) without one."""
    rolling = [s for s in machine.supports if s.defect_kinds() is not None]
    faulty = [s for s in rolling if s.defect_kinds()]
    if not rolling:
        return None, ()
    reference = (faulty or rolling)[0]
    return reference, reference.defect_kinds() or ("inner",)


def reference_channel(machine: Machine) -> str:
    """The coordinate a run's fault lines are read in: the y of the node the reference bearing
    (:func:`reference_bearing`) carries (the paper's ``station_b_y``)."""
    reference, _ = reference_bearing(machine)
    if reference is None:
        raise ParameterError("the machine has no ball bearing whose lines could be read")
    y = int(layout(machine).translation(reference.inner_node())[1])
    return coordinate_names(machine)[y]


__all__ = [
    "BALL_POSITIONS",
    "LinearMatrices",
    "LinearSystem",
    "Machine",
    "MachineModel",
    "MachineModes",
    "build_model",
    "check_step",
    "coordinate_names",
    "equilibrium_state",
    "generalized_forces",
    "gravity_load",
    "healthy",
    "layout",
    "linear_matrices",
    "linearize",
    "machine_modes",
    "modes",
    "modes_table",
    "node_names",
    "node_positions",
    "nonlinear_supports",
    "reference_bearing",
    "reference_channel",
    "static_equilibrium",
    "unbalance_force",
    "vector_field",
]
