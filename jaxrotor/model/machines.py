"""Named machines, built by functions (as ROSS's ``rotor_example()``): the paper's rig and the
jump rig, each also shipped as a file in ``examples/machines/`` that loads to the same machine
(tests/test_machines.py).

    >>> from jaxrotor.model import machines
    >>> m = machines.paper(sfd_location="B")  # Eq. 18 with the damper under bearing B
    >>> m.point_nodes
    ('disk', 'station_a', 'station_b', 'journal')
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from jaxrotor.errors import CallError, ParameterError
from jaxrotor.model import machine as mc
from jaxrotor.model.components import GROUND, BallBearing, PointMass, Spring, SqueezeFilmDamper
from jaxrotor.model.machine import Machine
from jaxrotor.model.params import DamperParams, SystemParams, all_defects, paper_parameters

PAPER_NODES = ("disk", "station_a", "station_b", "journal")


def as_machine(system) -> Machine:
    """The machine of a system: a :class:`jaxrotor.Machine` itself, or the paper's rig with
    the parameters of a :class:`~jaxrotor.SystemParams` (:func:`paper`)."""
    if isinstance(system, SystemParams):
        return paper(system)
    if isinstance(system, Machine):
        return system
    raise CallError(
        f"system = {type(system).__name__}; allowed: a jaxrotor.Machine "
        "(jaxrotor.model.machine_file.load, jaxrotor.model.machines) or the paper's SystemParams "
        "(jaxrotor.paper_parameters)"
    )


DAMPER_VARIABLES = ("radial_clearance", "retainer_stiffness", "viscosity")


def damper_paths(system, names=DAMPER_VARIABLES) -> tuple[str, ...]:
    """The dotted paths of the first damper's ``names`` in a system: in a machine
    ``supports.<i>.damper.<name>``, in the paper's parameters ``damper.<name>``
    (:class:`~jaxrotor.model.params.DamperParams` fields: radial_clearance, retainer_stiffness,
    viscosity, length, radius, ...). A :class:`ParameterError` without a damper."""
    machine = as_machine(system)
    found = [i for i, s in enumerate(machine.supports) if s.has_film]
    if not found:
        raise ParameterError(f"{machine.name}: no damper, so no damper variables to design")
    prefix = "damper" if isinstance(system, SystemParams) else f"supports.{found[0]}.damper"
    return tuple(f"{prefix}.{n}" for n in names)


def with_n_balls(system, n: int):
    """The system with ``n`` balls in every ball bearing (the paper's parameters: its one
    bearing geometry, ``bearing.n_balls``; a machine: :func:`jaxrotor.model.machine.with_model`)."""
    if isinstance(system, SystemParams):
        return dataclasses.replace(system, bearing=dataclasses.replace(system.bearing, n_balls=n))
    machine, missing = mc.with_model(as_machine(system), {"bearing.n_balls": int(n)})
    if missing:
        raise ParameterError(f"{machine.name}: no ball bearing whose balls could be counted")
    return machine


def paper(params: SystemParams | None = None, **choices) -> Machine:
    """The paper's rig (Eq. 18 as an assembly): point nodes disk, station A, station B (and the
    damper journal), shaft springs k between the disk and each station, the dampers c (disk)
    and c_o (stations) to ground, the ball bearings at A and B with their defects, the damper
    and its retainer spring under the bearing ``params.damper.location`` names, gravity along
    -y.

    ``params``: a :class:`~jaxrotor.SystemParams` (its leaves become the machine's, so that
    ``jax.jacfwd`` of a function of the machine built from them reaches them); without it,
    :func:`~jaxrotor.paper_parameters` of ``choices`` (``sfd_location="B"``, ...). Both
    bearings are the paper's one geometry."""
    if params is None:
        params = paper_parameters(**choices)
    elif choices:
        raise TypeError(f"paper: give params or choices, not both (choices {sorted(choices)})")
    r, b, s = params.rotor, params.bearing, params.damper
    loc = s.location
    disk, sta_a, sta_b, journal = 0, 1, 2, 3
    nodes = PAPER_NODES if loc != "none" else PAPER_NODES[:3]
    masses = [
        PointMass(r.disk_mass, r.disk_mass * r.unbalance_eccentricity, 0.0, disk),
        PointMass(r.station_mass_a, 0.0, 0.0, sta_a),
        PointMass(r.station_mass_b, 0.0, 0.0, sta_b),
    ]
    springs = [
        Spring(0.0, r.disk_damping, disk, GROUND),
        Spring(r.shaft_stiffness, 0.0, disk, sta_a),
        Spring(r.shaft_stiffness, 0.0, disk, sta_b),
        Spring(0.0, r.station_damping, sta_a, GROUND),
        Spring(0.0, r.station_damping, sta_b, GROUND),
    ]
    defects = all_defects(params)
    own = lambda name: tuple(d for d in defects if d.bearing == name)
    housing_a = journal if loc == "A" else GROUND
    housing_b = journal if loc == "B" else GROUND
    supports: list = [
        BallBearing(b, own("A"), sta_a, housing_a, name="bearing_a"),
        BallBearing(b, own("B"), sta_b, housing_b, name="bearing_b"),
    ]
    if loc != "none":
        masses.append(PointMass(s.journal_mass, 0.0, 0.0, journal))
        supports.append(SqueezeFilmDamper(s, journal, name="damper"))
    return Machine(
        masses=tuple(masses),
        springs=tuple(springs),
        supports=tuple(supports),
        gravity_x=0.0,
        gravity_y=-r.gravity,
        shaft_nodes=0,
        point_nodes=nodes,
        name=f"paper (SFD {loc})",
    )


def centre_damper(params: SystemParams, speed, t=0.0) -> SystemParams:
    """``params`` with ``damper.spring_preload`` [N] set so that the static journal of the
    paper's rig at ``speed`` [rad/s] (shaft angle omega t) sits at the centre of the damper
    clearance (an offset retainer spring, docs/model.md §2).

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


@jax.jit  # one compilation per layout
def _centring_preload(params: SystemParams, speed, t):
    loc = params.damper.location
    grounded = dataclasses.replace(
        params, damper=dataclasses.replace(params.damper, location="none")
    )
    model = mc.build_model(paper(grounded), speed)
    q, _ = mc.static_equilibrium(model, model.speed * t)
    seen = mc.observe_supports(model, t, q, jnp.zeros_like(q))
    reaction = seen[f"bearing_{loc.lower()}_fy"]  # on the inner race (Eq. 11)
    return reaction + params.damper.journal_mass * params.rotor.gravity


def jump_rig(
    unbalance_ratio: float = 0.4,
    *,
    mass: float = 10.0,
    stiffness: float = 2.0e6,
    gravity: float = 0.0,
    damper: DamperParams | None = None,
) -> Machine:
    """The jump rig of docs/model.md §7: a rigid rotor of ``mass`` [kg] whose centre is the
    journal of a squeeze-film damper (default the paper's pi-film one: mu = 0.02 Pa s, c_s = 80
    um, l = 11 mm, R = 30 mm), centred by its retainer spring of ``stiffness`` [N/m], an
    unbalance of ``unbalance_ratio`` c_s, ``gravity`` [m/s^2] along -y
    (examples/machines/jump_rig.toml at the defaults; :func:`jaxrotor.runs.jump.rig_machine` of a
    :class:`jaxrotor.runs.jump.JumpRig`)."""
    damper = damper or paper_parameters(sfd_location="B").damper
    damper = dataclasses.replace(damper, retainer_stiffness=stiffness, spring_preload=0.0)
    unbalance = mass * unbalance_ratio * float(damper.radial_clearance)  # kg m
    return Machine(
        masses=(PointMass(mass, unbalance, 0.0, 0),),
        supports=(SqueezeFilmDamper(damper, 0, name="damper"),),
        gravity_x=0.0,
        gravity_y=-gravity,
        point_nodes=("rotor",),
        name=f"jump rig: {mass:g} kg on the {damper.film}-film SFD, k = {stiffness / 1e6:g} "
        f"MN/m, u = {unbalance_ratio:g} c_s",
    )


__all__ = [
    "DAMPER_VARIABLES",
    "PAPER_NODES",
    "as_machine",
    "centre_damper",
    "damper_paths",
    "jump_rig",
    "paper",
    "with_n_balls",
]
