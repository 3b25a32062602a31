"""A pit on one rolling element: it spins with the ball (BSF relative to the cage) and meets
the outer race facing out and the inner race facing in, twice per spin revolution."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from jaxrotor.model.defects.base import DefectKind, cap_drop, line_grid, rotate
from jaxrotor.model.defects.window import defect_depth_under_balls
from jaxrotor.model.raceways import inner_raceway_radius, outer_raceway_radius, spin_ratio


class BallPit(DefectKind):
    """On ball ``defect.ball``; its spin angle psi_0 + (BSF/f) phi; struck at 2 f_b, modulated
    by the cage (2b f_b + c f_cage)."""

    name = "ball"
    strike_line = (0, 0, 0, 2, 0)
    own_angle = True
    meets_both_races = True

    def window_radius(self, b):
        return 0.5 * b.ball_diameter

    def drop(self, b, half_chord, contact):
        """The race enters the pit: r_b - sqrt(r_b^2 - e^2) + (r - sqrt(r^2 - e^2)) on the convex
        inner race, the outer race's expression (minus the concave race's sagitta) on it."""
        drop = cap_drop(0.5 * b.ball_diameter, half_chord)
        if contact == "outer":
            return drop - cap_drop(outer_raceway_radius(b), half_chord)
        return drop + cap_drop(inner_raceway_radius(b), half_chord)

    def turn_ratio(self, b):
        return spin_ratio(b)

    def angle(self, c0, s0, shaft_cos, shaft_sin, own_cos=None, own_sin=None):
        return rotate(own_cos, own_sin, c0, s0)  # psi_0 + (BSF/f) phi

    def depths(self, b, geom, cd, sd, cos_j, sin_j):
        depth = defect_depth_under_balls(b, geom, cd, sd)  # (cd, sd): the spot's spin angle
        return jnp.where(jnp.arange(b.n_balls) == geom.ball, depth, 0.0)

    def lattice_rows(self, reach, base, sidebands, compliance):
        ms, ks = range(-sidebands, sidebands + 1), range(-compliance, compliance + 1)
        one = range(-min(sidebands, 1), min(sidebands, 1) + 1)
        return line_grid(b=range(1, int(reach / base[3]) + 2), k=ks, c=ms, m=one)

    def label_candidates(self, max_n, max_m):
        """b f_b + c f_cage (BSF and its harmonics, the cage's sidebands), |c| <= 2."""
        return [(0, 0, 0, b, c) for b in range(1, 2 * max_n + 1) for c in range(-2, 3)]

    def cursor(self, order, sideband):
        return (0, 0, 0, 2 * order, sideband)

    def closest_extra(self, base, lattice_freqs):
        spin = base[3] * np.arange(-4, 5)[:, None] + base[4] * np.arange(-4, 5)
        near = np.abs(spin.ravel()[:, None] + lattice_freqs[None, :]).ravel()
        return float(np.min(near[near > 1e-9 * base[1]]))


KIND = BallPit()
