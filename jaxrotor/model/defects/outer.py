"""A spall on the outer race: fixed in space (the outer race does not turn), by default at the
bottom of the load zone."""

from __future__ import annotations

import math

import jax.numpy as jnp

from jaxrotor.model.defects.base import DefectKind, cap_drop, line_grid
from jaxrotor.model.defects.inner import race_depths
from jaxrotor.model.raceways import outer_raceway_radius


class OuterRace(DefectKind):
    """On the outer raceway at a fixed angle; struck at N f_cage (BPFO)."""

    name = "outer"
    strike_line = (0, 0, 1, 0, 0)
    default_initial_angle = -0.5 * math.pi  # straight down: under gravity's load

    def window_radius(self, b):
        return outer_raceway_radius(b)

    def drop(self, b, half_chord, contact):
        """Ball and concave raceway, both circles exactly: r_b - sqrt(r_b^2 - e^2) - (R -
        sqrt(R^2 - e^2)) (the concave race gives some of it back)."""
        rb = 0.5 * b.ball_diameter
        return cap_drop(rb, half_chord) - cap_drop(outer_raceway_radius(b), half_chord)

    def turn_ratio(self, b):
        return jnp.asarray(0.0)

    def angle(self, c0, s0, shaft_cos, shaft_sin, own_cos=None, own_sin=None):
        return jnp.asarray(c0), jnp.asarray(s0)

    def depths(self, b, geom, cd, sd, cos_j, sin_j):
        return race_depths(b, geom, cd, sd, cos_j, sin_j)

    def lattice_rows(self, reach, base, sidebands, compliance):
        ms = range(-sidebands, sidebands + 1)
        return line_grid(k=range(int(reach / base[2]) + 2), m=ms)

    def label_candidates(self, max_n, max_m):
        """k N f_cage + m f (BPFO, its harmonics, the unbalance's sidebands), |m| <= 2."""
        return [(0, m, k, 0, 0) for k in range(1, max_n + 1) for m in range(-2, 3)]

    def cursor(self, order, sideband):
        return (0, sideband, order, 0, 0)


KIND = OuterRace()
