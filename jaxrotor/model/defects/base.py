"""What every defect kind provides (:class:`DefectKind`), and the helpers the kinds share.

A defect kind owns three things: where the defect is at each instant (its angle, fixed or
turning), how far a ball or race drops into it (the window and its depth, docs/model.md §9) and
the spectral lines it strikes (its family in the lattice of lines, docs/model.md §13). The
bearing model (:mod:`jaxrotor.model.bearing`), the lattice estimator
(:mod:`jaxrotor.lines.lattice`), the plots and the step checks ask the kind; none of them names one.

Lines are tuples (n, m, k, b, c) of the line n f_i + m f + k N f_cage + b f_b + c f_cage (the
fields of :class:`jaxrotor.lines.analysis.Line`).
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

LineTuple = tuple[int, int, int, int, int]  # (n, m, k, b, c)


def cap_drop(radius, half_chord):
    """r - sqrt(r^2 - e^2) [m]: how far a circle of radius r sinks between two edges e apart
    from its centre line (the sagitta)."""
    return radius - jnp.sqrt(radius**2 - half_chord**2)


def line_grid(**ranges: range) -> np.ndarray:
    """Rows (n, m, k, b, c) of every combination of the ``ranges`` (by name; absent: 0), the
    first named slowest: the order in which a lattice lists (and, among lines of equal order,
    names) its points."""
    axes = np.meshgrid(*ranges.values(), indexing="ij")
    grid = np.zeros((axes[0].size, 5), dtype=np.int64)
    for name, axis in zip(ranges, axes, strict=True):
        grid[:, "nmkbc".index(name)] = axis.ravel()
    return grid


class DefectKind:
    """One kind of localized defect. Subclasses set the attributes and define the methods.

    Attributes:
      name: the ``defect.kind`` that selects it.
      strike_line: the line of its strikes, (n, m, k, b, c): f_i for the inner race, N f_cage
        for the outer race, 2 f_b for a ball's pit (it meets a race twice per spin).
      default_initial_angle: its angle at phi = 0 [rad] when none is given.
      own_angle: True when it turns at a rate of its own (a ball's spin), so that the kinematics
        carries one more cos/sin pair for it.
      meets_both_races: True for a pit on a ball (it meets the inner race facing in and the
        outer race facing out); a race defect meets the balls on its side only.
    """

    name: str
    strike_line: LineTuple
    default_initial_angle: float = 0.0
    own_angle: bool = False
    meets_both_races: bool = False

    # --- geometry (traced: jnp)

    def window_radius(self, b):
        """The radius [m] on which the defect's chord is measured."""
        raise NotImplementedError

    def drop(self, b, half_chord, contact: str):
        """Extra radial freedom [m] over the defect with edges ``half_chord`` [m] from the
        contact's centre line, at the ``contact`` race ('inner' or 'outer'), uncapped."""
        raise NotImplementedError

    def turn_ratio(self, b):
        """The defect's angle per radian of shaft [-]."""
        raise NotImplementedError

    def angle(self, c0, s0, shaft_cos, shaft_sin, own_cos=None, own_sin=None):
        """cos, sin of the defect's angle, from its start (c0, s0), the shaft angle's and (if
        :attr:`own_angle`) its own turned angle's cos and sin."""
        raise NotImplementedError

    def depths(self, b, geom, cd, sd, cos_j, sin_j):
        """Its depth [m] under each of the N balls, shape (N,), at defect angle (cd, sd) and ball
        directions (cos_j, sin_j), through the window of
        :func:`jaxrotor.model.defects.defect_depth_under_balls`."""
        raise NotImplementedError

    # --- lines (numpy)

    def lattice_rows(self, reach: float, base, sidebands: int, compliance: int) -> np.ndarray:
        """Rows (n, m, k, b, c) of its family up to ``reach`` [Hz], ``base`` the frequencies [Hz]
        of (f_i, f, N f_cage, f_b, f_cage); the shaft's and the compliance's lines k N f_cage +
        m f (|k| <= compliance, |m| <= sidebands) are listed by the lattice for every kind."""
        raise NotImplementedError

    def label_candidates(self, max_n: int, max_m: int) -> list[LineTuple]:
        """The lines a spectrum's peaks may be named after (a coarse grid, for labels, not the
        lattice), up to ``max_n`` strikes and ``max_m`` shaft sidebands."""
        raise NotImplementedError

    def cursor(self, order: int, sideband: int) -> LineTuple:
        """The line of ``order`` strikes and ``sideband`` (a plot's cursors)."""
        raise NotImplementedError

    def closest_extra(self, base, lattice_freqs: np.ndarray) -> float:
        """The smallest distance [Hz] its own lines add to the lattice's closest pair (beyond
        the n f_i + k N f_cage + m f points; inf: none)."""
        return float("inf")


def rotate(cos_a, sin_a, c0, s0):
    """cos, sin of a + a0 by angle addition, from those of a and of a0."""
    return cos_a * c0 - sin_a * s0, sin_a * c0 + cos_a * s0
