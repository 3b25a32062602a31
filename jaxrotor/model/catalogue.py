"""Deep-groove ball bearings by designation (6200–6212, 6300–6310) and the ISO 5753-1 radial
internal clearance groups.

Each entry gives the boundary dimensions (bore, outside diameter, width [m]) and the internal
geometry (number of balls, ball and pitch diameters [m]), with where each value comes from:

- boundary dimensions: ISO 15 (radial bearings, boundary dimensions), diameter series 2 (62xx)
  and 3 (63xx), width series 0; the same in every maker's catalogue;
- internal geometry of 6203 and 6205: the SKF 6203-2RS JEM and 6205-2RS JEM of the Case Western
  Reserve University bearing data (8 balls of 0.2656 in on a 1.122 in pitch; 9 balls of
  0.3126 in on 1.537 in), whose fault frequencies (BPFI 4.9469 and 5.4152 x shaft) these
  reproduce;
- every other internal geometry is **estimated** (makers do not publish it): pitch diameter
  (bore + OD)/2; ball diameter 0.294 (OD - bore) for the 62 series (the ratio of 6203 and 6205)
  and 0.31 (OD - bore) for the 63 series (heavier balls); number of balls round(0.6 pi d_m /
  D_b) (a Conrad fill: gives the 8 and 9 of 6203 and 6205). Replace them with the maker's
  values when you have them (the machine file's ``n_balls``, ``ball_diameter``,
  ``pitch_diameter`` override the catalogue).

The radial internal clearance (diametral, unmounted) of each group, ISO 5753-1:2009 Table 1 for
deep-groove ball bearings, by bore; the per-ball gap of the contact model (Eq. 12's mu_b) is half
the mean of the group's range.
"""

from __future__ import annotations

import math
from typing import Any

from jaxrotor.model.params import ParameterError

# designation: (bore, outside diameter, width) [mm], ISO 15
_BOUNDARY = {
    "6200": (10, 30, 9),
    "6201": (12, 32, 10),
    "6202": (15, 35, 11),
    "6203": (17, 40, 12),
    "6204": (20, 47, 14),
    "6205": (25, 52, 15),
    "6206": (30, 62, 16),
    "6207": (35, 72, 17),
    "6208": (40, 80, 18),
    "6209": (45, 85, 19),
    "6210": (50, 90, 20),
    "6211": (55, 100, 21),
    "6212": (60, 110, 22),
    "6300": (10, 35, 11),
    "6301": (12, 37, 12),
    "6302": (15, 42, 13),
    "6303": (17, 47, 14),
    "6304": (20, 52, 15),
    "6305": (25, 62, 17),
    "6306": (30, 72, 19),
    "6307": (35, 80, 21),
    "6308": (40, 90, 23),
    "6309": (45, 100, 25),
    "6310": (50, 110, 27),
}
_INCH = 25.4e-3
# designation: (n_balls, ball diameter [m], pitch diameter [m]) where sourced (module docstring)
_SOURCED = {
    "6203": (8, 0.2656 * _INCH, 1.122 * _INCH),
    "6205": (9, 0.3126 * _INCH, 1.537 * _INCH),
}
BOUNDARY_SOURCE = "ISO 15, diameter series 2 / 3"
SOURCED = "CWRU bearing data (SKF 62x3/62x5-2RS JEM)"
ESTIMATED = (
    "estimated: d_m = (bore + OD)/2, D_b = 0.294 (62xx) or 0.31 (63xx) x (OD - bore), "
    "N = round(0.6 pi d_m / D_b)"
)

CLEARANCE_GROUPS = ("C2", "CN", "C3", "C4")
# bore over, incl. [mm] -> diametral clearance (min, max) [um] of C2, CN, C3, C4 (ISO 5753-1)
_CLEARANCE = (
    (6, 10, ((0, 7), (2, 13), (8, 23), (14, 29))),
    (10, 18, ((0, 9), (3, 18), (11, 25), (18, 33))),
    (18, 24, ((0, 10), (5, 20), (13, 28), (20, 36))),
    (24, 30, ((1, 11), (5, 20), (13, 28), (23, 41))),
    (30, 40, ((1, 11), (6, 20), (15, 33), (28, 46))),
    (40, 50, ((1, 11), (6, 23), (18, 36), (30, 51))),
    (50, 65, ((1, 15), (8, 28), (23, 43), (38, 61))),
)
CLEARANCE_SOURCE = "ISO 5753-1:2009, Table 1 (deep-groove ball bearings)"


def designations() -> tuple[str, ...]:
    """Every designation in the table."""
    return tuple(_BOUNDARY)


def entry(designation: str, where: str = "catalogue") -> dict[str, Any]:
    """Everything known of a bearing: the dimensions [m], ``n_balls`` and the source of each."""
    key = str(designation).strip()
    if key not in _BOUNDARY:
        raise ParameterError(
            f"{where}: catalogue = {designation!r}; allowed: {', '.join(_BOUNDARY)}"
        )
    bore, od, width = (v * 1e-3 for v in _BOUNDARY[key])
    if key in _SOURCED:
        n, db, dm = _SOURCED[key]
        source = SOURCED
    else:
        dm = 0.5 * (bore + od)
        db = (0.294 if key.startswith("62") else 0.31) * (od - bore)
        n = round(0.6 * math.pi * dm / db)
        source = ESTIMATED
    return {
        "designation": key,
        "bore": bore,
        "outside_diameter": od,
        "width": width,
        "n_balls": int(n),
        "ball_diameter": db,
        "pitch_diameter": dm,
        "sources": {"bore, outside_diameter, width": BOUNDARY_SOURCE, "internal geometry": source},
    }


def estimated_warning(designation: str) -> str | None:
    """A line saying that a designation's internal geometry is estimated (its fault frequencies
    may be off by more than a line's search window), or None where it is sourced."""
    e = entry(designation)
    if e["sources"]["internal geometry"] != ESTIMATED:
        return None
    return (
        f"bearing {e['designation']}: its internal geometry (N = {e['n_balls']}, D_b = "
        f"{e['ball_diameter'] * 1e3:.3g} mm, d_m = {e['pitch_diameter'] * 1e3:.3g} mm) is "
        "estimated, not a maker's: its fault frequencies may be off by more than the lines' "
        "search window; give the maker's values (--geometry, or n_balls, ball_diameter, "
        "pitch_diameter in a machine file)"
    )


def geometry(designation: str, where: str = "catalogue") -> dict[str, Any]:
    """The keys of :class:`jaxrotor.BearingParams` a catalogue bearing sets, and its ``bore``
    [m] (for :func:`radial_gap`)."""
    e = entry(designation, where)
    return {k: e[k] for k in ("n_balls", "ball_diameter", "pitch_diameter", "bore")}


def diametral_clearance(bore: float, group: str) -> tuple[float, float]:
    """(min, max) [m] of the radial internal clearance of ``group`` for a bore [m]."""
    if group not in CLEARANCE_GROUPS:
        raise ParameterError(f"clearance_group = {group!r}; allowed: {', '.join(CLEARANCE_GROUPS)}")
    mm = bore * 1e3
    for low, high, groups in _CLEARANCE:
        if low < mm <= high + 1e-9:
            lo, hi = groups[CLEARANCE_GROUPS.index(group)]
            return lo * 1e-6, hi * 1e-6
    raise ParameterError(
        f"bore = {bore!r} m; allowed: over 6 mm and up to 65 mm (the table held here)"
    )


def radial_gap(bore: float, group: str) -> float:
    """The per-ball radial gap mu_b [m] of the contact model: half the mean diametral clearance
    of the group."""
    lo, hi = diametral_clearance(bore, group)
    return 0.25 * (lo + hi)


__all__ = [
    "CLEARANCE_GROUPS",
    "designations",
    "diametral_clearance",
    "entry",
    "estimated_warning",
    "geometry",
    "radial_gap",
]
