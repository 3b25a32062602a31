"""The window through which a defect meets the balls (docs/model.md §9): the per-run constants
of one defect (:class:`DefectGeometry`, which carries its kind) and the extra clearance it gives
under each ball (:func:`defect_depth_under_balls`), rectangular (the paper's Eq. 17) or
following its edges (smooth). The kinds' :meth:`DefectKind.depths` read it; nothing here names
a kind.
"""

from __future__ import annotations

import dataclasses
import functools

import jax
import jax.numpy as jnp
from jax.typing import ArrayLike

from jaxrotor.model.defects.base import DefectKind
from jaxrotor.model.params import BearingParams


@functools.partial(
    jax.tree_util.register_dataclass,
    data_fields=[
        "half_width",
        "window_radius",
        "depth_cap",
        "initial_cos",
        "initial_sin",
        "turn_ratio",
        "drop_inner",
        "drop_outer",
    ],
    meta_fields=["profile", "kind", "bearing", "ball", "model"],
)
@dataclasses.dataclass(frozen=True)
class DefectGeometry:
    """Derived constants of one defect (computed once per run from Bearing/DefectParams)."""

    half_width: ArrayLike  # L/2 [m]
    window_radius: ArrayLike  # radius the chord is measured on [m] (the kind's window_radius)
    depth_cap: ArrayLike  # spall depth [m]
    initial_cos: ArrayLike  # cos, sin of the defect's angle at phi = 0
    initial_sin: ArrayLike
    turn_ratio: ArrayLike  # its angle per radian of shaft: 1 inner, 0 outer, BSF/f ball
    drop_inner: ArrayLike  # rectangular drop [m] at full width: a race defect's, or a ball's pit
    drop_outer: ArrayLike  # meeting the inner race; a ball's pit meeting the outer race [m]
    profile: str
    kind: str
    bearing: str
    ball: int
    model: (
        DefectKind  # the kind's component (:func:`jaxrotor.model.defects.kind`): its window, drop
    )


def _smooth_drop(b: BearingParams, geom: DefectGeometry, edge, contact: str):
    return jnp.minimum(geom.model.drop(b, edge, contact), geom.depth_cap)


def defect_depth_under_balls(b: BearingParams, geom: DefectGeometry, cos_rel, sin_rel):
    """Extra clearance [m] given cos/sin of the angle from the defect's centre to each ball
    (race defects), or of the spot's spin angle from the outward radial direction (a ball's).

    A race defect is under a ball when the ball is on its side (cos > 0) and the chord distance
    s = rho |sin(rel)| from the defect centre is below L/2 — the window of Eq. 15 without
    ``mod``. A ball's pit meets the outer race when it faces out (cos > 0) and the inner race when
    it faces in, each within |s| < L/2, s = r_b sin(psi): twice per spin revolution.

    ``rectangular`` (paper, Eq. 17): the full drop inside the window, 0 outside.
    ``smooth``: the contact follows the defect's edges: the drop of its kind
    (:meth:`DefectKind.drop`) for the nearer edge at L/2 - |s|, continuous, the full drop at the
    centre.
    """
    both = geom.model.meets_both_races  # a ball's pit; else a race defect
    chord = geom.window_radius * jnp.abs(sin_rel)
    inside = chord < geom.half_width
    facing_out = cos_rel > 0.0
    if not both:
        inside = inside & facing_out
    if geom.profile == "rectangular":
        drop_in, drop_out = geom.drop_inner, geom.drop_outer
    else:
        edge = jnp.where(inside, geom.half_width - chord, 0.0)
        drop_in = _smooth_drop(b, geom, edge, "inner")
        drop_out = _smooth_drop(b, geom, edge, "outer") if both else drop_in
    drop = jnp.where(facing_out, drop_out, drop_in) if both else drop_in
    return jnp.where(inside, drop, 0.0)


__all__ = ["DefectGeometry", "defect_depth_under_balls"]
