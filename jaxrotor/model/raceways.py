"""The raceways of a deep-groove ball bearing: their radii, the cage's speed ratio and a
ball's spin ratio, pure functions of its geometry (:class:`~jaxrotor.model.params.BearingParams`,
lengths in m; docs/model.md on Eq. 16). The bearing model (:mod:`jaxrotor.model.bearing`) and the
defect kinds (:mod:`jaxrotor.model.defects`) both read them.
"""

from __future__ import annotations

from jaxrotor.model.params import BearingParams


def inner_raceway_radius(b: BearingParams):
    """Inner raceway (groove bottom) radius r = (d_m - D_b)/2 [m] (docs/model.md on Eq. 16)."""
    return 0.5 * (b.pitch_diameter - b.ball_diameter)


def outer_raceway_radius(b: BearingParams):
    """Outer raceway (groove bottom) radius R = (d_m + D_b)/2 [m] (docs/model.md on Eq. 16)."""
    return 0.5 * (b.pitch_diameter + b.ball_diameter)


def cage_speed_ratio(b: BearingParams):
    """omega_cage / omega_shaft = r/(R + r) = (1 - D_b/d_m)/2, outer race not rotating (Eq. 16)."""
    return 0.5 * (1.0 - b.ball_diameter / b.pitch_diameter)


def spin_ratio(b: BearingParams):
    """Ball spin relative to the cage over the shaft speed, BSF/f = d_m/(2 D_b) (1 - gamma^2)
    [-]: the angle a spot on a ball turns per radian of the shaft."""
    gamma = b.ball_diameter / b.pitch_diameter
    return 0.5 * b.pitch_diameter / b.ball_diameter * (1.0 - gamma**2)


__all__ = ["cage_speed_ratio", "inner_raceway_radius", "outer_raceway_radius", "spin_ratio"]
