"""Defect kinds as components: one module per kind, each a :class:`DefectKind` that carries its
geometry, kinematics and line family. :func:`kind` looks one up by ``defect.kind``; an unknown
name is an error that lists the registered ones.

Adding a kind: a module here with a ``KIND`` instance, its entry in :data:`KINDS`, its name in
``jaxrotor.model.choices.DEFECT_KINDS`` (the command line's table, read without JAX) and its tests.
"""

from __future__ import annotations

import jax.numpy as jnp

from jaxrotor.errors import ParameterError
from jaxrotor.model.choices import DEFECT_INITIAL_ANGLES, DEFECT_KINDS
from jaxrotor.model.defects import ball, inner, outer
from jaxrotor.model.defects.base import DefectKind, cap_drop, line_grid
from jaxrotor.model.defects.window import DefectGeometry, defect_depth_under_balls
from jaxrotor.model.params import BearingParams, DefectParams

KINDS: dict[str, DefectKind] = {k.name: k for k in (inner.KIND, outer.KIND, ball.KIND)}

if tuple(KINDS) != DEFECT_KINDS:  # the command line offers what the model has, in one order
    raise ImportError(f"defect kinds {tuple(KINDS)} != jaxrotor.model.choices.DEFECT_KINDS")
if {k: v.default_initial_angle for k, v in KINDS.items()} != DEFECT_INITIAL_ANGLES:
    raise ImportError("the kinds' default angles != jaxrotor.model.choices.DEFECT_INITIAL_ANGLES")


def kind(name: str) -> DefectKind:
    """The defect kind ``name`` ('inner', 'outer', 'ball')."""
    try:
        return KINDS[name]
    except (KeyError, TypeError):
        raise ParameterError(f"defect.kind = {name!r}; allowed: {tuple(KINDS)}") from None


def defect_drop(b: BearingParams, kind_name: str, half_chord, contact: str = "inner"):
    """Extra radial freedom [m] of a ball over a defect whose edges are ``half_chord`` [m] from
    its centre line (L/2 for the paper's rectangular window), uncapped (docs/model.md §9): the
    kind's (:mod:`jaxrotor.model.defects`).

    - inner race (the paper's Eq. 13 as corrected): the ball sinks between the edges,
      r_b - sqrt(r_b^2 - e^2); the raceway's own curvature is left out, as in the paper;
    - outer race: ball and concave raceway, both circles exactly: the ball sinks
      r_b - sqrt(r_b^2 - e^2) - (R - sqrt(R^2 - e^2)) (the concave race gives some of it back);
    - ball (a pit on the ball, at the ``contact`` 'inner' or 'outer' race): the race enters the
      pit, r_b - sqrt(r_b^2 - e^2) + (r - sqrt(r^2 - e^2)) on the convex inner race, the outer
      race's expression on the concave one.
    All are L^2/(8 R_x) to first order, R_x the contact's rolling radius, except the paper's.
    """
    return kind(kind_name).drop(b, half_chord, contact)


def defect_max_depth(b: BearingParams, d: DefectParams):
    """The largest extra radial freedom c_d [m] a defect of width L gives (rectangular window),
    capped by the spall depth: Eq. 13 as corrected for the inner race, r_b - sqrt(r_b^2 - L^2/4);
    see :func:`defect_drop` (a ball's pit: at its deeper, inner-race contact)."""
    return jnp.minimum(defect_drop(b, d.kind, 0.5 * d.width), d.depth)


def defect_half_angle(b: BearingParams, d: DefectParams):
    """Half the defect's angular width, arcsin(L/(2 rho)) [rad], rho the radius it lies on (the
    inner raceway: Eq. 15 is this half-width, docs/model.md; the outer raceway; the ball)."""
    return jnp.arcsin(0.5 * d.width / kind(d.kind).window_radius(b))


def defect_geometry(b: BearingParams, d: DefectParams) -> DefectGeometry:
    """The per-run constants of defect ``d`` on bearing ``b``."""
    model = kind(d.kind)
    hw = 0.5 * d.width
    return DefectGeometry(
        half_width=hw,
        window_radius=model.window_radius(b),
        depth_cap=d.depth,
        initial_cos=jnp.cos(d.initial_angle),
        initial_sin=jnp.sin(d.initial_angle),
        turn_ratio=model.turn_ratio(b),
        drop_inner=jnp.minimum(defect_drop(b, d.kind, hw, "inner"), d.depth),
        drop_outer=jnp.minimum(defect_drop(b, d.kind, hw, "outer"), d.depth),
        profile=d.profile,
        kind=d.kind,
        bearing=d.bearing,
        ball=d.ball,
        model=model,
    )


__all__ = [
    "KINDS",
    "DefectGeometry",
    "DefectKind",
    "cap_drop",
    "defect_depth_under_balls",
    "defect_drop",
    "defect_geometry",
    "defect_half_angle",
    "defect_max_depth",
    "kind",
    "line_grid",
]
