"""The parts a machine is assembled from (docs/machine.md), each a frozen PyTree dataclass.

A component knows its own physics and nothing of the machine around it: the machine hands it a
:class:`Layout` (where each node's coordinates sit in q) and asks it for

- ``linear(layout, speed)``: its linear contributions, a list of ``(dofs, M, C, G, K)`` blocks
  (``G`` multiplied by the spin speed, as in :mod:`jaxrotor.model.shaft`), empty for a purely
  nonlinear part;
- ``force(layout, q, v, shaft_angle, cache, trig=None)`` (nonlinear supports only): the
  generalised force [N] it puts on the coordinates, an array of the machine's size (``cache``
  its ``prepare(speed)``; ``trig`` the cos and sin of its ``turning_angles``, when it has any,
  computed once per stage time by the machine's integrator).

Nodes are integers: the shaft nodes 0 .. S-1 (4 coordinates each: x, y, theta_x, theta_y),
then the point nodes S .. S+P-1 (2 coordinates: x, y), which carry what Eq. 18 is made of
(lumped masses, a damper journal, a housing). :data:`GROUND` (-1) is the fixed frame.

Machine-level continuous values are float leaves, so ``jax.grad`` and ``jax.jacfwd`` reach a
support stiffness, a disk inertia or a damper clearance alike; the node indices are static.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import ClassVar, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxrotor.model import bearing as brg
from jaxrotor.model import damper as sfd_model
from jaxrotor.model import defects, raceways
from jaxrotor.model.contact import ball_load, stack_laws
from jaxrotor.model.params import (
    BearingParams,
    DamperParams,
    ParameterError,
    _leaf,
    _pytree,
    _static,
)
from jaxrotor.model.shaft import disk_matrices

GROUND = -1  # the fixed frame
# a damper journal resting this close to its wall (eccentricity ratio) is implausible
NEAR_WALL_ECCENTRICITY = 0.9
_static_load_capacity = jax.jit(brg.static_load_capacity)  # op by op, the Hertz solve takes 0.2 s


class Layout(NamedTuple):
    """Where the nodes' coordinates sit in q: ``offsets[i]`` the first index of node i,
    ``sizes[i]`` its count (4 for a shaft node, 2 for a point node)."""

    offsets: tuple[int, ...]
    sizes: tuple[int, ...]

    @property
    def n_dof(self) -> int:
        return sum(self.sizes)

    def translation(self, node: int) -> np.ndarray:
        """The (x, y) indices of node ``node`` (empty for :data:`GROUND`)."""
        if node == GROUND:
            return np.array([], dtype=int)
        return np.array([self.offsets[node], self.offsets[node] + 1])

    def dofs(self, node: int) -> np.ndarray:
        """Every coordinate index of node ``node``."""
        return np.arange(self.offsets[node], self.offsets[node] + self.sizes[node])


def _pair_dofs(layout: Layout, a: int, b: int) -> np.ndarray:
    return np.concatenate([layout.translation(a), layout.translation(b)])


def _two_point(block2, a: int, b: int):
    """The 4x4 (or 2x2 with ground) matrix of a 2x2 ``block2`` joining translations a and b:
    [[B, -B], [-B, B]]."""
    if GROUND in (a, b):
        return block2
    return jnp.block([[block2, -block2], [-block2, block2]])


def _pair_nodes(a: int, b: int) -> tuple[int, int]:
    """(a, b) with a ground at the second place."""
    return (b, a) if a == GROUND else (a, b)


def _zeros(n):
    return jnp.zeros((n, n))


def _renamed(check, prefixes: dict) -> None:
    """Run ``check``; a :class:`~jaxrotor.ParameterError` it raises is raised again with the
    path that starts its message renamed by ``prefixes`` (``defect.`` -> ``supports.1.defects.0.``;
    ``{name}.defects.+1.<i>`` counts the extra defects after the first)."""
    try:
        check()
    except ParameterError as err:
        message = str(err)
        for old, new in prefixes.items():
            if message.startswith(old):
                rest = message[len(old) :]
                if new.endswith(".+1."):  # extra_defects.<i>.field -> defects.<i + 1>.field
                    index, _, rest = rest.partition(".")
                    new = new[: -len("+1.")] + f"{int(index) + 1}."
                raise ParameterError(new + rest) from None
        raise


class Support:
    """What every support (between a node and the ground or another node) answers, with the
    defaults of a linear one; each kind overrides what is its own. The assembly, the
    linearisation and the plots ask these, never a support's type:

    - ``NONLINEAR``: whether it has a force of its own in the equations of motion (``force``,
      ``static_force``, ``batch_key``, ``batch_force``, ``turning_angles``, ``prepare``,
      ``observe``);
    - :meth:`nodes`: the nodes it touches; :meth:`inner_node`: the node it carries (a bearing's
      shaft node, a damper's journal);
    - :meth:`guide`: blocks of a soft stiffness that guide the static equilibrium solve into its
      contact; :meth:`film_linearization`: its film's linearised damping or added mass;
      ``has_film_inertia``: whether its film adds a mass in the equations of motion;
    - :meth:`check_speed`: refuses a speed its model cannot take; :meth:`ball_pitch`: the shaft
      angle between two ball positions, for averaging a varying compliance;
    - :meth:`healthy`: itself without defects; :meth:`defect_kinds`: None for a support without
      rolling elements, else its defects' kinds (a ball bearing's lines name a run's peaks);
      :meth:`contact_law`: its rolling contact's law, or None; ``has_film``: whether it is a
      squeeze film (a damper's journal orbit, its design variables);
    - :meth:`with_direct_stiffness`: itself as an undamped isotropic spring of stiffness k, where
      it is a linear bearing (API 684's undamped critical speed map);
    - :meth:`label` and :meth:`description`: its drawing's label and its line in a printed
      machine, with units;
    - :meth:`with_model`: itself with other model choices (a contact law, a defect width, a
      film model);
    - :meth:`start_problem`, :meth:`run_warnings` and :meth:`divergence_causes`: what a run's
      checks say of it, in words, from what it ``observe``-s (a journal at its clearance, a ball
      load past the raceway's static capacity, a step too long for its film).
    """

    KIND: ClassVar[str] = "support"
    NONLINEAR: ClassVar[bool] = False

    def nodes(self) -> tuple[int, ...]:
        return (self.node, self.housing)  # pyright: ignore[reportAttributeAccessIssue]

    def inner_node(self) -> int:
        return self.node  # pyright: ignore[reportAttributeAccessIssue]

    @property
    def has_film_inertia(self) -> bool:
        return False

    def guide(self, layout: Layout) -> list:
        return []

    def film_linearization(self, layout: Layout, q, kind: str) -> list:
        return []

    def check_speed(self, speed: float) -> None:
        return None

    def ball_pitch(self) -> float | None:
        return None

    def healthy(self):
        return self

    def defect_kinds(self) -> tuple[str, ...] | None:
        return None

    def validate(self, name: str) -> None:
        """Refuse impossible concrete values with a :class:`~jaxrotor.ParameterError` naming the
        value under ``name`` (the support's path, ``supports.2``); traced values pass."""
        return None

    def contact_law(self) -> str | None:
        return None

    @property
    def has_film(self) -> bool:
        return False

    def with_direct_stiffness(self, stiffness: float):
        return self

    def label(self) -> str:
        return self.KIND

    def description(self, name_of) -> str:
        """One line, ``name_of(node)`` naming a node (or the ground)."""
        return f"{self.label()} at {', '.join(name_of(n) for n in self.nodes())}"

    def with_model(self, choices: dict) -> tuple[Support, set]:
        """(itself with the model choices it has replaced, the paths it replaced): ``choices``
        maps a field path to a value, ``{"bearing.contact_law": "hertz", "defects.width": 1e-3,
        "damper.film": "full"}``; a path whose first part this support lacks is left alone, and
        a tuple part (its defects) has the field of each of its items replaced."""
        out, used = self, set()
        for path, value in choices.items():
            head, field = path.split(".")
            part = getattr(out, head, None)
            if part is None or (isinstance(part, tuple) and not part):
                continue
            if isinstance(part, tuple):
                new = tuple(dataclasses.replace(item, **{field: value}) for item in part)
            else:
                new = dataclasses.replace(part, **{field: value})
            out = dataclasses.replace(out, **{head: new})  # pyright: ignore[reportArgumentType]
            used.add(path)
        return out, used

    def start_problem(self, name: str, seen: dict, given: bool) -> str | None:
        """Why a run cannot start where this support, named ``name``, observes ``seen`` (its
        :meth:`observe` at the start; ``given``: the user gave the start); None when it can."""
        return None

    def run_warnings(self, name: str, start: dict, largest: dict) -> list[str]:
        """Computable but implausible states of a finished run, in words: ``start`` its
        observation at the start, ``largest`` the largest value of each over the record."""
        return []

    def divergence_causes(self, name: str, before: dict, at: dict, dt: float, mass) -> list[str]:
        """The likely causes, in words, of a run that failed where this support observed
        ``at`` (``before``: at the last good sample), at step ``dt`` [s]; ``mass(node)``: the
        machine's mass [kg] on a node."""
        return []


# ----------------------------------------------------------------------------- masses


@_pytree
@dataclasses.dataclass(frozen=True)
class Disk:
    """A rigid disk at a shaft node, with an unbalance m e at angle ``unbalance_angle``."""

    mass: float = _leaf("kg", "disk mass m", "machine")
    diametral_inertia: float = _leaf("kg m^2", "diametral moment of inertia I_d", "machine")
    polar_inertia: float = _leaf("kg m^2", "polar moment of inertia I_p", "machine")
    unbalance: float = _leaf("kg m", "unbalance m e (mass times eccentricity)", "machine")
    unbalance_angle: float = _leaf("rad", "unbalance angle at shaft angle 0, from +x", "machine")
    node: int = _static("shaft node", "machine")

    def linear(self, layout: Layout, speed):
        m, g = disk_matrices(self.mass, self.diametral_inertia, self.polar_inertia)
        return [(layout.dofs(self.node), m, _zeros(4), g, _zeros(4))]


@_pytree
@dataclasses.dataclass(frozen=True)
class PointMass:
    """A lumped mass on a node's translations (Eq. 18's m_r, m_A, m_B, m_s), with an optional
    unbalance m e at angle ``unbalance_angle`` (Eq. 18's disk: m_r e omega^2 (cos, sin))."""

    mass: float = _leaf("kg", "lumped mass", "machine")
    unbalance: float = _leaf("kg m", "unbalance m e", "machine", default=0.0)
    unbalance_angle: float = _leaf(
        "rad", "unbalance angle at shaft angle 0", "machine", default=0.0
    )
    node: int = _static("node", "machine", default=0)

    def linear(self, layout: Layout, speed):
        m = self.mass * jnp.eye(2)
        return [(layout.translation(self.node), m, _zeros(2), _zeros(2), _zeros(2))]


# ----------------------------------------------------------------------------- linear joins


@_pytree
@dataclasses.dataclass(frozen=True)
class Spring:
    """An isotropic spring and dashpot between the translations of two nodes (or a node and
    :data:`GROUND`): Eq. 18's shaft springs k, the disk damping c and the station damping c_o
    (a dashpot to ground), a retainer spring."""

    stiffness: float = _leaf("N/m", "spring stiffness", "machine")
    damping: float = _leaf("N s/m", "viscous damping", "machine", default=0.0)
    node: int = _static("first node", "machine", default=0)
    other: int = _static("second node, or GROUND (-1)", "machine", default=GROUND)

    def linear(self, layout: Layout, speed):
        a, b = _pair_nodes(self.node, self.other)
        eye = jnp.eye(2)
        k, c = _two_point(self.stiffness * eye, a, b), _two_point(self.damping * eye, a, b)
        n = k.shape[0]
        return [(_pair_dofs(layout, a, b), _zeros(n), c, _zeros(n), k)]


def _interpolated(value, speeds, speed):
    """A coefficient [any unit] constant (a scalar) or tabulated over ``speeds`` [rad/s]
    (linear interpolation, held constant beyond the table)."""
    value = jnp.asarray(value, dtype=float)
    if value.ndim == 0:
        return value
    return jnp.interp(speed, speeds, value)


@_pytree
@dataclasses.dataclass(frozen=True)
class LinearBearing(Support):
    """A linear bearing between a shaft node's translations and the ground (or a housing node):
    f = -K d - C d', d the shaft's displacement relative to the housing, with cross terms.

    Each coefficient is a scalar or an array over ``speeds`` [rad/s] (tabulated, interpolated
    linearly in speed, held at the ends): a fluid-film bearing's coefficients, say (the fields
    are typed float; an array of one value per speed is accepted)."""

    kxx: float = _leaf("N/m", "direct stiffness x", "machine")
    kyy: float = _leaf("N/m", "direct stiffness y", "machine")
    kxy: float = _leaf("N/m", "cross stiffness: force x per displacement y", "machine", default=0.0)
    kyx: float = _leaf("N/m", "cross stiffness: force y per displacement x", "machine", default=0.0)
    cxx: float = _leaf("N s/m", "direct damping x", "machine", default=0.0)
    cyy: float = _leaf("N s/m", "direct damping y", "machine", default=0.0)
    cxy: float = _leaf("N s/m", "cross damping", "machine", default=0.0)
    cyx: float = _leaf("N s/m", "cross damping", "machine", default=0.0)
    speeds: float = _leaf(
        "rad/s", "the speeds of a tabulated bearing (empty: constant)", "machine", default=()
    )
    node: int = _static("shaft node", "machine", default=0)
    housing: int = _static("housing node, or GROUND (-1)", "machine", default=GROUND)

    KIND: ClassVar[str] = "linear bearing"

    def with_direct_stiffness(self, stiffness: float):
        """This bearing as an undamped isotropic spring of ``stiffness`` k [N/m]."""
        zero = dict.fromkeys(("kxy", "kyx", "cxx", "cyy", "cxy", "cyx"), 0.0)
        return dataclasses.replace(self, kxx=float(stiffness), kyy=float(stiffness), **zero)

    def description(self, name_of) -> str:
        k, c = (np.asarray(a) for a in self.coefficients(0.0))
        table = " (tabulated over speed)" if np.size(self.speeds) else ""
        return (
            f"linear bearing {name_of(self.node)}-{name_of(self.housing)}: K {k.tolist()} N/m, "
            f"C {c.tolist()} N s/m{table}"
        )

    def coefficients(self, speed):
        """(K, C), 2x2 each [N/m, N s/m], at ``speed`` [rad/s]."""
        s = jnp.asarray(self.speeds, dtype=float)
        at = lambda v: _interpolated(v, s, speed)
        k = jnp.array([[at(self.kxx), at(self.kxy)], [at(self.kyx), at(self.kyy)]])
        c = jnp.array([[at(self.cxx), at(self.cxy)], [at(self.cyx), at(self.cyy)]])
        return k, c

    def linear(self, layout: Layout, speed):
        k, c = self.coefficients(speed)
        a, b = self.node, self.housing
        k4, c4 = _two_point(k, a, b), _two_point(c, a, b)
        n = k4.shape[0]
        return [(_pair_dofs(layout, a, b), _zeros(n), c4, _zeros(n), k4)]


# ----------------------------------------------------------------------------- nonlinear supports


def place(layout: Layout, node: int, f) -> jax.Array:
    """An n-vector with the 2-vector ``f`` at node ``node``'s translations (zeros for
    :data:`GROUND`): a pad, which XLA fuses (a scatter in the time loop costs ~1 us each)."""
    if node == GROUND:
        return jnp.zeros(layout.n_dof, dtype=f.dtype)
    o = layout.offsets[node]
    return jnp.pad(f, (o, layout.n_dof - o - 2))


def translation_of(layout: Layout, q, node):
    """(x, y) of node ``node`` in q [m] (zeros for :data:`GROUND`): a static slice."""
    if node == GROUND:
        return jnp.zeros(2, dtype=q.dtype)
    o = layout.offsets[node]
    return q[o : o + 2]


@_pytree
@dataclasses.dataclass(frozen=True)
class BallBearing(Support):
    """The nonlinear ball bearing of Eqs. 5–17 (:mod:`jaxrotor.model.bearing`): Hertz contact with
    clearance, cage kinematics, centrifugal load, the EHL film in series, and its own defects.

    Inner race on shaft node ``node``, outer race on ``housing`` (ground, or a damper journal's
    point node). The defects' ``bearing`` field is ignored: every defect here is this bearing's.
    """

    KIND: ClassVar[str] = "bearing"  # an unnamed one's channels: bearing<support index>_...
    NONLINEAR: ClassVar[bool] = True

    def guide(self, layout: Layout) -> list:
        """A soft isotropic spring (1e6 N/m) across the bearing: it guides Newton into contact
        (the iteration matrix only; the residual is exact, so the root is unchanged)."""
        a, b = _pair_nodes(self.node, self.housing)
        return [(d, k) for d, _, _, _, k in Spring(1e6, 0.0, a, b).linear(layout, 0.0)]

    def check_speed(self, speed: float) -> None:
        """A linearisation at rest needs the dry law: no entrainment, no EHL film."""
        if speed == 0 and self.bearing.contact_law == "ehl":
            raise ParameterError(
                "speed = 0 rad/s with a ball bearing whose contact_law is 'ehl': no "
                "entrainment, no EHL film; allowed: speed > 0, or contact_law 'hertz'"
            )

    def ball_pitch(self) -> float:
        """The shaft angle [rad] over which the cage moves one ball pitch: 2 pi / (N
        omega_cage / omega)."""
        b = self.bearing
        return 2 * np.pi / b.n_balls / float(raceways.cage_speed_ratio(b))

    def healthy(self):
        """This bearing with every defect's width 0."""
        gone = tuple(dataclasses.replace(d, width=0.0) for d in self.defects)
        return dataclasses.replace(self, defects=gone)

    def defect_kinds(self) -> tuple[str, ...]:
        """Its defects' kinds, each once, in order (() when healthy)."""
        return tuple(dict.fromkeys(d.kind for d in self.defects))

    def contact_law(self) -> str:
        return self.bearing.contact_law

    def run_warnings(self, name: str, start: dict, largest: dict) -> list[str]:
        """A ball load above the bearing's static capacity estimate
        (:func:`jaxrotor.model.bearing.static_load_capacity`): the raceways would dent."""
        capacity = float(_static_load_capacity(self.bearing))
        load = float(largest["max_ball_load"])
        if not load > capacity:
            return []
        return [
            f"the largest ball load of {name}, {load:.4g} N, exceeds the bearing's static "
            f"capacity estimate of {capacity:.4g} N per ball (maximum Hertz pressure "
            f"{brg.STATIC_CONTACT_PRESSURE / 1e9:g} GPa, the basis of ISO 76): the raceways would "
            "be permanently dented, beyond the model's elastic contact"
        ]

    def divergence_causes(self, name: str, before: dict, at: dict, dt: float, mass) -> list[str]:
        """A ball load past :data:`jaxrotor.model.bearing.MAX_PHYSICAL_BALL_LOAD`."""
        load = float(at["max_ball_load"])
        if load < brg.MAX_PHYSICAL_BALL_LOAD:
            return []
        return [
            f"a ball load of {name}, {load:.3g} N, exceeds any physical value "
            f"({brg.MAX_PHYSICAL_BALL_LOAD:.0e} N): the contact is unstable at dt = {dt:g} s or "
            "the parameters are extreme"
        ]

    def validate(self, name: str) -> None:
        """The bearing's values and each defect's by the rules of :func:`jaxrotor.validate`
        (a defect wider than the ball, say), named ``{name}.bearing.<field>`` and
        ``{name}.defects.<i>.<field>``."""
        from jaxrotor.model.params import paper_parameters, validate

        base = paper_parameters()
        defects = self.defects or (dataclasses.replace(base.defect, width=0.0),)
        params = dataclasses.replace(
            base, bearing=self.bearing, defect=defects[0], extra_defects=tuple(defects[1:])
        )
        _renamed(lambda: validate(params), {
            "bearing.": f"{name}.bearing.",
            "defect.": f"{name}.defects.0.",
            "extra_defects.": f"{name}.defects.+1.",
        })  # fmt: skip

    def label(self) -> str:
        """'ball bearing (N x D_b mm)', and its defects on a second line."""
        b = self.bearing
        text = f"ball bearing ({b.n_balls} x {float(b.ball_diameter) * 1e3:.3g} mm)"
        faults = ", ".join(f"{d.kind} defect {float(d.width) * 1e3:g} mm" for d in self.defects)
        return text + (f"\n{faults}" if faults else "")

    def description(self, name_of) -> str:
        b = self.bearing
        faults = ", ".join(f"{d.kind} {float(d.width) * 1e3:g} mm" for d in self.defects)
        return (
            f"ball bearing {name_of(self.node)}-{name_of(self.housing)}: {b.n_balls} balls of "
            f"{float(b.ball_diameter) * 1e3:.4g} mm on {float(b.pitch_diameter) * 1e3:.4g} mm, "
            f"gap {float(b.radial_clearance) * 1e6:.3g} µm, {b.contact_law}"
            + (f"; defects: {faults}" if faults else "")
        )

    bearing: BearingParams
    defects: tuple = ()  # of jaxrotor.DefectParams
    node: int = _static("node of the inner race (the shaft)", "machine", default=0)
    housing: int = _static("node of the outer race, or GROUND (-1)", "machine", default=GROUND)
    name: str = _static(
        "the bearing's name, its channels' prefix ('' = bearing<support index>)",
        "machine",
        default="",
    )

    def linear(self, layout: Layout, speed):
        return []

    def geometry(self):
        """The per-run defect constants (:func:`jaxrotor.model.defects.defect_geometry`), each
        marked as this bearing's."""
        own = tuple(dataclasses.replace(d, bearing="B") for d in self.defects)
        return tuple(defects.defect_geometry(self.bearing, d) for d in own)

    def relative(self, layout: Layout, q):
        """Inner race minus outer race [m], (2,) (Eq. 12)."""
        return translation_of(layout, q, self.node) - translation_of(layout, q, self.housing)

    def ball_loads(self, layout: Layout, q, shaft_angle, law, geometry, trig=None):
        """Per-ball loads Q_j [N] (N,) and the ball directions at shaft angle phi [rad];
        ``trig``: the (cos, sin) of phi and this bearing's :meth:`turning_angles` at phi, when
        the caller has them (:func:`jaxrotor.model.bearing.turning_angles`)."""
        approach, cos_j, sin_j = self.approaches(layout, q, shaft_angle, geometry, trig)
        return ball_load(approach, law, ehl=self.bearing.contact_law == "ehl"), cos_j, sin_j

    def approaches(self, layout: Layout, q, shaft_angle, geometry, trig=None):
        """(delta_j [m] (N,), cos theta_j, sin theta_j): each ball's geometric approach (Eq. 12,
        the defects' depths under it included) and direction, as :meth:`ball_loads`."""
        b = self.bearing
        if trig is None:
            kin = brg.kinematics(b, geometry, shaft_angle)
        else:
            kin = brg.kinematics_from_trig(b, geometry, *trig)
        cos_j, sin_j = brg.ball_directions(b, kin.cage_cos, kin.cage_sin)
        dx, dy = self.relative(layout, q)
        return brg.ball_approaches(b, geometry, kin, "B", dx, dy, cos_j, sin_j), cos_j, sin_j

    def force_of_loads(self, layout: Layout, loads, cos_j, sin_j):
        """Generalised force [N] of the ball loads ``loads`` (N,) at their directions: F on the
        inner race's node, -F on the outer race's (Eq. 11)."""
        f = jnp.stack([-jnp.sum(loads * cos_j), -jnp.sum(loads * sin_j)])
        return place(layout, self.node, f) - place(layout, self.housing, f)

    def turning_angles(self, shaft_angle, cache):
        """The angles [rad] whose cos and sin :meth:`ball_loads` needs at shaft angle phi, but
        phi itself (the machine's, shared): the cage angle, then each ball defect's
        (:func:`jaxrotor.model.bearing.turning_angles` without its first)."""
        return brg.turning_angles(self.bearing, cache[1], shaft_angle)[1:]

    def force(self, layout: Layout, q, v, shaft_angle, cache, trig=None):
        """Generalised force [N]: F on the inner race's node, -F on the outer race's (Eq. 11);
        ``trig`` as :meth:`ball_loads`'s."""
        law, geometry = cache
        loads, cos_j, sin_j = self.ball_loads(layout, q, shaft_angle, law, geometry, trig)
        return self.force_of_loads(layout, loads, cos_j, sin_j)

    def static_force(self, layout: Layout, q, shaft_angle, cache):
        """:meth:`force` at rest (the same: a ball bearing has no velocity term)."""
        return self.force(layout, q, jnp.zeros_like(q), shaft_angle, cache)

    def observe(self, layout: Layout, q, v, shaft_angle, cache, trig=None) -> dict:
        """What a run records of this bearing at one instant: ``fx``, ``fy`` [N] the force on
        its inner race (Eq. 11) and ``max_ball_load`` [N] its most loaded ball."""
        law, geometry = cache
        loads, cos_j, sin_j = self.ball_loads(layout, q, shaft_angle, law, geometry, trig)
        fx, fy = -jnp.sum(loads * cos_j), -jnp.sum(loads * sin_j)
        return {"fx": fx, "fy": fy, "max_ball_load": jnp.max(loads)}

    def prepare(self, speed, shared: dict | None = None):
        """What the force needs once per run: the contact law at ``speed`` and the defects.
        ``shared``: a dict of the run's other supports, where the law is kept under the
        identity of this bearing's parameters and of ``speed`` (the same objects, or the same
        tracers inside a trace), so that bearings of one parameter set build it once."""
        leaves = jax.tree.leaves((self.bearing, speed))
        key = ("contact law", jax.tree.structure(self.bearing), tuple(map(id, leaves)))
        if shared is None or key not in shared:
            law = brg.contact_law(self.bearing, speed)
            if shared is None:
                return law, self.geometry()
            shared[key] = (law, leaves)  # the leaves held: their ids stay theirs
        return shared[key][0], self.geometry()

    def batch_key(self):
        """Ball bearings of one key solve their contacts together (:meth:`batch_force`): the
        same ball count, contact law and EHL table."""
        b = self.bearing
        return ("ball bearing", b.n_balls, b.contact_law, b.ehl_table)

    def batch_force(self, members, layout: Layout, q, v, shaft_angle, caches, trigs):
        """The summed force [N] of the ball bearings ``members`` (of this one's
        :meth:`batch_key`), with their ``caches`` and ``trigs``: each one's approaches, then one
        contact solve for all of them (k, N) (:func:`jaxrotor.model.contact.stack_laws`), then each
        one's force (Eq. 11). One member: :meth:`force`."""
        if len(members) == 1:
            return self.force(layout, q, v, shaft_angle, caches[0], trigs[0])
        found = [
            m.approaches(layout, q, shaft_angle, c[1], tr)
            for m, c, tr in zip(members, caches, trigs, strict=True)
        ]
        approach = jnp.stack([a for a, _, _ in found])
        law = stack_laws([c[0] for c in caches])
        loads = ball_load(approach, law, ehl=self.bearing.contact_law == "ehl")
        forces = [
            m.force_of_loads(layout, loads[i], cj, sj)
            for i, (m, (_, cj, sj)) in enumerate(zip(members, found, strict=True))
        ]
        return functools.reduce(jnp.add, forces)


@_pytree
@dataclasses.dataclass(frozen=True)
class SqueezeFilmDamper(Support):
    """The squeeze-film damper of Eqs. 1–4 (:mod:`jaxrotor.model.damper`: pi or full film, fluid
    inertia, end seals) between a journal point node and the ground, with its retainer spring
    k_a and the spring's preload (``damper.retainer_stiffness``, ``damper.spring_preload``,
    +y); the journal's mass is a :class:`PointMass` of the machine (``damper.journal_mass`` is
    not used here). With ``damper.inertia`` the film's added mass M_film(q, v) joins the
    journal's in the machine's equations (:meth:`added_mass`,
    :func:`jaxrotor.model.machine.vector_field`) and its convective inertia the film force."""

    KIND: ClassVar[str] = "damper"  # an unnamed one's channels: damper<support index>_...
    NONLINEAR: ClassVar[bool] = True

    def nodes(self) -> tuple[int, ...]:
        return (self.journal,)

    def inner_node(self) -> int:
        return self.journal

    @property
    def has_film(self) -> bool:
        return True

    def label(self) -> str:
        return f"squeeze-film damper ({self.damper.film} film)"

    def description(self, name_of) -> str:
        d = self.damper
        return (
            f"squeeze-film damper at {name_of(self.journal)}: {d.film} film, c_s "
            f"{float(d.radial_clearance) * 1e6:.4g} µm, L {float(d.length) * 1e3:.4g} mm, "
            f"R {float(d.radius) * 1e3:.4g} mm, mu {float(d.viscosity):g} Pa s, k_a "
            f"{float(d.retainer_stiffness):.4g} N/m"
        )

    def validate(self, name: str) -> None:
        """The damper's values by the rules of :func:`jaxrotor.validate`, named
        ``{name}.damper.<field>``."""
        from jaxrotor.model.params import paper_parameters, validate

        params = dataclasses.replace(paper_parameters(sfd_location="B"), damper=self.damper)
        _renamed(lambda: validate(params), {"damper.": f"{name}.damper."})

    def start_problem(self, name: str, seen: dict, given: bool) -> str | None:
        """A journal at or beyond its clearance (eps >= 1, where the film model fails)."""
        eps = float(seen["eccentricity_ratio"])
        if eps < 1.0:
            return None
        d = self.damper
        if given:
            return (
                f"the given initial state puts the journal of {name} at eps = {eps:.3f} >= 1, at "
                f"or beyond the clearance c_s = {float(d.radial_clearance):.3e} m"
            )
        return (
            f"no static equilibrium inside the damper clearance: the journal of {name} would sag "
            f"to eps >= 1 (radial clearance c_s = {float(d.radial_clearance):.3e} m, retainer "
            f"stiffness k_a = {float(d.retainer_stiffness):.3e} N/m). Increase "
            f"{name}.radial_clearance or {name}.retainer_stiffness, or centre the spring "
            "(jaxrotor.centre_damper)"
        )

    def run_warnings(self, name: str, start: dict, largest: dict) -> list[str]:
        """A journal starting near the wall (eps > :data:`NEAR_WALL_ECCENTRICITY`)."""
        eps = float(start["eccentricity_ratio"])
        if not eps > NEAR_WALL_ECCENTRICITY:
            return []
        return [
            f"the journal of {name} starts at eccentricity ratio {eps:.3f}, near the wall: raise "
            f"{name}.retainer_stiffness or {name}.radial_clearance, or centre it "
            "(jaxrotor.centre_damper)"
        ]

    def divergence_causes(self, name: str, before: dict, at: dict, dt: float, mass) -> list[str]:
        """The journal at its clearance, or a step too long for the film's radial squeeze
        damping (:func:`jaxrotor.model.damper.squeeze_step_ratio` with the machine's journal
        mass)."""
        eps_good, eps_bad = float(before["eccentricity_ratio"]), float(at["eccentricity_ratio"])
        causes = []
        if not eps_bad < 1.0 or eps_good > NEAR_WALL_ECCENTRICITY:
            causes.append(
                f"the damper journal ({name}) reached the clearance (eps = {eps_good:.3f} before, "
                f"{eps_bad:.3f} at failure): the film model needs eps < 1"
            )
        journal = dataclasses.replace(self.damper, journal_mass=mass(self.journal))
        ratio = float(sfd_model.squeeze_step_ratio(journal, eps_good, dt))
        if ratio > 1.0:
            causes.append(
                f"the RK4 step is too large for the damper's radial squeeze damping ({name}): "
                f"dt*c_rr/m_s = {ratio:.2f} at eps = {eps_good:.3f} (explicit RK4 is stable "
                f"below {sfd_model.RK4_STABILITY_LIMIT} and accurate well below 1); reduce dt or "
                "keep the journal off the wall"
            )
        return causes

    @property
    def has_film_inertia(self) -> bool:
        """Whether the film's fluid inertia adds a mass M_film(q, v) to the journal's."""
        return bool(self.damper.inertia)

    def film_linearization(self, layout: Layout, q, kind: str) -> list:
        """[(the journal's dofs, 2x2)]: the film's damping [N s/m] (``kind`` 'damping') or added
        mass [kg] ('mass') linearised at physical positions q
        (:func:`jaxrotor.model.damper.film_damping`, :func:`jaxrotor.model.damper.film_mass`)."""
        law = {"damping": sfd_model.film_damping, "mass": sfd_model.film_mass}[kind]
        dofs = layout.translation(self.journal)
        return [(dofs, law(self.damper, q[dofs[0]], q[dofs[1]]))]

    damper: DamperParams
    journal: int = _static("the journal's point node", "machine", default=0)
    name: str = _static(
        "the damper's name, its channels' prefix ('' = damper<support index>)",
        "machine",
        default="",
    )

    def linear(self, layout: Layout, speed):
        k = self.damper.retainer_stiffness * jnp.eye(2)
        return [(layout.translation(self.journal), _zeros(2), _zeros(2), _zeros(2), k)]

    def prepare(self, speed, shared: dict | None = None):
        return None

    def batch_key(self):
        """None: a damper's force is its own (no batch)."""
        return None

    def turning_angles(self, shaft_angle, cache):
        """None: no angle enters a damper's force."""
        return jnp.zeros(0)

    def batch_force(self, members, layout: Layout, q, v, shaft_angle, caches, trigs):
        """:meth:`force` of its one member (a damper is never batched)."""
        return self.force(layout, q, v, shaft_angle, caches[0], trigs[0])

    def force(self, layout: Layout, q, v, shaft_angle, cache, trig=None):
        """The film force and the spring preload on the journal [N] (the retainer spring itself
        is in :meth:`linear`); the angles do not enter."""
        x, y = translation_of(layout, q, self.journal)
        vx, vy = translation_of(layout, v, self.journal)
        fx, fy = sfd_model.squeeze_film_force(self.damper, x, y, vx, vy)
        return place(layout, self.journal, jnp.stack([fx, fy + self.damper.spring_preload]))

    def observe(self, layout: Layout, q, v, shaft_angle, cache, trig=None) -> dict:
        """What a run records of this damper at one instant: ``fx``, ``fy`` [N] the film force
        on the journal (Eq. 3; the spring's preload apart) and ``eccentricity_ratio`` [-] the
        journal's eps = e / c_s."""
        x, y = translation_of(layout, q, self.journal)
        vx, vy = translation_of(layout, v, self.journal)
        fx, fy = sfd_model.squeeze_film_force(self.damper, x, y, vx, vy)
        eps = sfd_model.eccentricity_ratio(self.damper, x, y)
        return {"fx": fx, "fy": fy, "eccentricity_ratio": eps}

    def added_mass(self, layout: Layout, q, v):
        """The film's 2x2 added mass [kg] at the journal's position and velocity
        (:func:`jaxrotor.model.damper.added_mass`; zeros without ``damper.inertia``)."""
        if not self.damper.inertia:
            return jnp.zeros((2, 2))
        x, y = translation_of(layout, q, self.journal)
        vx, vy = translation_of(layout, v, self.journal)
        return sfd_model.added_mass(self.damper, x, y, vx, vy)

    def static_force(self, layout: Layout, q, shaft_angle, cache):
        """The preload alone [N] (the film force vanishes at rest; leaving it out keeps a trial
        position beyond the clearance finite)."""
        preload = jnp.stack(
            [jnp.zeros_like(self.damper.spring_preload), self.damper.spring_preload]
        )
        return place(layout, self.journal, jnp.asarray(preload, dtype=q.dtype))


LINEAR_KINDS = (Disk, PointMass, Spring, LinearBearing)
SUPPORT_KINDS = (LinearBearing, BallBearing, SqueezeFilmDamper)

__all__ = [
    "GROUND",
    "BallBearing",
    "Disk",
    "Layout",
    "LinearBearing",
    "PointMass",
    "Spring",
    "SqueezeFilmDamper",
]
