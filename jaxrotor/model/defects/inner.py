"""The paper's defect: a spall on the inner race, turning with the shaft (Eqs. 13, 15, 17 as
corrected in docs/model.md)."""

from __future__ import annotations

import jax.numpy as jnp

from jaxrotor.model.defects.base import DefectKind, cap_drop, line_grid, rotate
from jaxrotor.model.defects.window import defect_depth_under_balls
from jaxrotor.model.raceways import inner_raceway_radius


class InnerRace(DefectKind):
    """On the inner raceway; its centre at theta_d0 + phi; struck at f_i (BPFI), modulated by
    the shaft (n f_i + m f)."""

    name = "inner"
    strike_line = (1, 0, 0, 0, 0)

    def window_radius(self, b):
        return inner_raceway_radius(b)

    def drop(self, b, half_chord, contact):
        """The ball sinks between the edges, r_b - sqrt(r_b^2 - e^2) (Eq. 13 as corrected; the
        raceway's own curvature left out, as in the paper)."""
        return cap_drop(0.5 * b.ball_diameter, half_chord)

    def turn_ratio(self, b):
        return jnp.asarray(1.0)

    def angle(self, c0, s0, shaft_cos, shaft_sin, own_cos=None, own_sin=None):
        return rotate(shaft_cos, shaft_sin, c0, s0)  # theta_d0 + phi

    def depths(self, b, geom, cd, sd, cos_j, sin_j):
        return race_depths(b, geom, cd, sd, cos_j, sin_j)

    def lattice_rows(self, reach, base, sidebands, compliance):
        ms, ks = range(-sidebands, sidebands + 1), range(-compliance, compliance + 1)
        return line_grid(n=range(1, int(reach / base[0]) + 2), k=ks, m=ms)

    def label_candidates(self, max_n, max_m):
        """n f_i + m f, n = 1..max_n, |m| <= max_m."""
        return [(n, m, 0, 0, 0) for n in range(1, max_n + 1) for m in range(-max_m, max_m + 1)]

    def cursor(self, order, sideband):
        return (order, sideband, 0, 0, 0)


def race_depths(b, geom, cd, sd, cos_j, sin_j):
    """A race defect's depth under each ball: the window at the angle from the defect's centre
    to the ball, (cos, sin) of theta_j - theta_d by angle subtraction."""
    cos_rel = cos_j * cd + sin_j * sd
    sin_rel = sin_j * cd - cos_j * sd
    return defect_depth_under_balls(b, geom, cos_rel, sin_rel)


KIND = InnerRace()
