"""Machine files: a rotor written by hand in TOML, SI units, read into a
:class:`jaxrotor.model.machine.Machine` (docs/machine.md lists every key with its unit).

    name = "overhung disk"                 # free text
    gravity = [0.0, -9.81]                 # m/s^2, (x, y)
    torsion = false                        # also the torsional modes (modes, campbell)
    reduce_below_hz = 1500.0               # Craig-Bampton: keep the fixed-interface modes below

    [materials.steel]                      # any name
    youngs_modulus = 211e9                 # Pa
    shear_modulus = 81.2e9                 # Pa
    density = 7810.0                       # kg/m^3

    [[shaft]]                              # sections from node 0 along z, in order
    length = 0.25                          # m, each element
    outer_diameter = 0.05                  # m
    inner_diameter = 0.0                   # m
    material = "steel"
    elements = 6                           # equal elements of this section

    [[disk]]                               # at a shaft node
    node = 2
    width = 0.07                           # m  } or mass (kg), diametral_inertia and
    outer_diameter = 0.28                  # m  } polar_inertia (kg m^2)
    inner_diameter = 0.05                  # m  }
    material = "steel"
    unbalance = 1e-4                       # kg m
    unbalance_angle = 0.0                  # rad

    [[point]]                              # a point node: x, y only
    name = "journal"
    mass = 0.5                             # kg (0: massless is refused)

    [[spring]]                             # between translations
    nodes = [2, "ground"]                  # shaft node numbers, point names, "ground"
    stiffness = 1e6                        # N/m
    damping = 0.0                          # N s/m

    [[bearing]]
    type = "linear"                        # linear | ball
    node = 0
    kxx = 1e6                              # N/m (also kyy, kxy, kyx; cxx ... in N s/m)
    speeds = [0.0, 500.0]                  # rad/s: with list-valued coefficients, a table

    [[bearing]]
    type = "ball"
    node = 6
    housing = "ground"                     # or a point node (a damper journal)
    bearing = "6205"                       # a catalogue designation (or catalogue = "6205"), or
                                           # n_balls, ball_diameter, pitch_diameter (m)
    clearance_group = "CN"                 # ISO 5753-1: C2, CN, C3, C4 (or radial_clearance, m)
    [[bearing.defect]]
    kind = "inner"                         # inner | outer | ball
    width = 1e-3                           # m

    [[damper]]
    journal = "journal"                    # a point node
    viscosity = 0.02                       # Pa s  (and radial_clearance, length, radius,
    retainer_stiffness = 2e6               # N/m    spring_preload, film, end_seal, density;
                                           # inertia = true: the film's fluid inertia)

An error names the table, the key, the value and what is allowed (:class:`MachineFileError`).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import sys
import tomllib
import warnings
from pathlib import Path
from typing import Any

from jaxrotor.model import catalogue
from jaxrotor.model.choices import DEFECT_KINDS, FILM_MODELS
from jaxrotor.model.components import (
    GROUND,
    BallBearing,
    Disk,
    LinearBearing,
    PointMass,
    Spring,
    SqueezeFilmDamper,
)
from jaxrotor.model.machine import Machine, reduce
from jaxrotor.model.params import ParameterError, paper_parameters
from jaxrotor.model.shaft import ShaftElement, disk_inertia_from_geometry


class MachineFileError(ParameterError):
    """A machine file that cannot be read: the message names the file, the key, the value and
    what is allowed."""


# key -> (unit, allowed, test) for the numbers of each table
def _positive(v):
    return v > 0


def _non_negative(v):
    return v >= 0


def _finite(v):
    return True


_NUM = {
    "materials": {
        "youngs_modulus": ("Pa", "> 0", _positive),
        "shear_modulus": ("Pa", "> 0", _positive),
        "density": ("kg/m^3", ">= 0", _non_negative),
    },
    "shaft": {
        "length": ("m", "> 0", _positive),
        "outer_diameter": ("m", "> 0", _positive),
        "inner_diameter": ("m", ">= 0 and < outer_diameter", _non_negative),
        "elements": ("-", "an integer >= 1", lambda v: v >= 1),
    },
    "disk": {
        "node": ("-", "a shaft node", _non_negative),
        "mass": ("kg", "> 0", _positive),
        "diametral_inertia": ("kg m^2", ">= 0", _non_negative),
        "polar_inertia": ("kg m^2", ">= 0", _non_negative),
        "width": ("m", "> 0", _positive),
        "outer_diameter": ("m", "> 0", _positive),
        "inner_diameter": ("m", ">= 0 and < outer_diameter", _non_negative),
        "unbalance": ("kg m", ">= 0", _non_negative),
        "unbalance_angle": ("rad", "finite", _finite),
    },
    "point": {
        "mass": ("kg", "> 0", _positive),
        "unbalance": ("kg m", ">= 0", _non_negative),
        "unbalance_angle": ("rad", "finite", _finite),
    },
    "spring": {
        "stiffness": ("N/m", ">= 0", _non_negative),
        "damping": ("N s/m", ">= 0", _non_negative),
    },
    "linear": {
        **{f"k{a}{b}": ("N/m", "finite", _finite) for a in "xy" for b in "xy"},
        **{f"c{a}{b}": ("N s/m", "finite", _finite) for a in "xy" for b in "xy"},
    },
    "ball": {
        "n_balls": ("-", "an integer >= 3", lambda v: v >= 3),
        "ball_diameter": ("m", "> 0", _positive),
        "pitch_diameter": ("m", "> ball_diameter", _positive),
        "radial_clearance": ("m", ">= 0 (per ball: half the diametral clearance)", _non_negative),
        "oil_viscosity": ("Pa s", "> 0", _positive),
        "pressure_viscosity": ("1/Pa", ">= 0", _non_negative),
        "inner_groove_curvature": ("-", "> 0.5", lambda v: v > 0.5),
        "outer_groove_curvature": ("-", "> 0.5", lambda v: v > 0.5),
        "youngs_modulus": ("Pa", "> 0", _positive),
        "poisson_ratio": ("-", "in (0, 0.5)", lambda v: 0 < v < 0.5),
        "ball_density": ("kg/m^3", "> 0", _positive),
        "initial_cage_angle": ("rad", "finite", _finite),
    },
    "defect": {
        "width": ("m", ">= 0", _non_negative),
        "depth": ("m", "> 0 (inf: deeper than the ball can drop)", _positive),
        "initial_angle": ("rad", "finite", _finite),
        "ball": ("-", "an integer from 0 to n_balls - 1", _non_negative),
    },
    "damper": {
        "viscosity": ("Pa s", "> 0", _positive),
        "radial_clearance": ("m", "> 0", _positive),
        "length": ("m", "> 0", _positive),
        "radius": ("m", "> 0", _positive),
        "retainer_stiffness": ("N/m", ">= 0", _non_negative),
        "spring_preload": ("N", "finite", _finite),
        "end_seal": ("-", ">= 0", _non_negative),
        "density": ("kg/m^3", "> 0", _positive),
    },
}
_CHOICES = {
    ("ball", "contact_law"): ("hertz", "ehl"),
    ("ball", "ehl_table"): ("fine", "coarse"),
    ("defect", "kind"): DEFECT_KINDS,
    ("defect", "profile"): ("rectangular", "smooth"),
    ("damper", "film"): FILM_MODELS,
    ("bearing", "type"): ("linear", "ball"),
    ("ball", "clearance_group"): catalogue.CLEARANCE_GROUPS,
}
_TEXT = {
    "shaft": {"material"},
    "disk": {"material"},
    "point": {"name"},
    "spring": {"nodes"},
    "linear": {"type", "node", "housing", "speeds"},
    "ball": {
        "type",
        "node",
        "housing",
        "catalogue",
        "bearing",
        "clearance_group",
        "defect",
        "contact_law",
        "ehl_table",
        "name",
    },
    "defect": {"kind", "profile"},
    "damper": {"journal", "film", "inertia", "name"},
}
_TOP = {
    "name",
    "gravity",
    "torsion",
    "reduce_below_hz",
    "materials",
    "shaft",
    "disk",
    "point",
    "spring",
    "bearing",
    "damper",
}


class _Reader:
    """Reads one file's tables with errors that name the file, the table and the key."""

    def __init__(self, path: str):
        self.path = path

    def fail(self, where: str, message: str):
        raise MachineFileError(f"{self.path}: {where}: {message}")

    def keys(self, where, table: dict, kind: str):
        allowed = set(_NUM.get(kind, {})) | _TEXT.get(kind, set())
        for key in table:
            if key not in allowed:
                self.fail(where, f"unknown key {key!r}; allowed: {', '.join(sorted(allowed))}")

    def number(
        self, where, table: dict, kind: str, key: str, default: Any = None, *, allow_list=False
    ) -> Any:
        if key not in table:
            if default is None:
                unit = _NUM[kind][key][0]
                self.fail(where, f"missing key {key!r} [{unit}]")
            return default
        value = table[key]
        unit, allowed, ok = _NUM[kind][key]
        values = value if (allow_list and isinstance(value, list)) else [value]
        for v in values:
            good = isinstance(v, (int, float)) and not isinstance(v, bool)
            good = good and (math.isfinite(v) or (key == "depth" and v == math.inf)) and ok(v)
            if not good:
                self.fail(where, f"{key} = {value!r} [{unit}]; allowed: {allowed}")
        return [float(v) for v in value] if isinstance(value, list) else float(value)

    def choice(self, where, table, kind, key, default) -> Any:
        value = table.get(key, default)
        allowed = _CHOICES[(kind, key)]
        if value not in allowed:
            self.fail(where, f"{key} = {value!r}; allowed: {', '.join(map(repr, allowed))}")
        return value


def _tables(reader: _Reader, doc: dict, key: str) -> list[dict]:
    value = doc.get(key, [])
    if isinstance(value, dict):
        value = [value]
    if not isinstance(value, list) or not all(isinstance(t, dict) for t in value):
        reader.fail(key, f"expected [[{key}]] tables, got {value!r}")
    return value


def load(path: str | Path) -> Machine:
    """Read the machine file at ``path`` (TOML); :class:`MachineFileError` on any problem."""
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise MachineFileError(f"{path}: no such file") from None
    except OSError as err:
        raise MachineFileError(f"{path}: cannot be read ({err.strerror})") from None
    except tomllib.TOMLDecodeError as err:
        raise MachineFileError(f"{path}: not valid TOML: {err}") from None
    return from_dict(doc, str(path))


def from_dict(doc: dict, source: str = "<machine>") -> Machine:
    """A :class:`~jaxrotor.model.machine.Machine` from a parsed machine file (the module
    docstring)."""
    rd = _Reader(source)
    for key in doc:
        if key not in _TOP:
            rd.fail("top level", f"unknown key {key!r}; allowed: {', '.join(sorted(_TOP))}")
    gravity = doc.get("gravity", [0.0, -9.81])
    if not (
        isinstance(gravity, list)
        and len(gravity) == 2
        and all(isinstance(g, (int, float)) and math.isfinite(g) for g in gravity)
    ):
        rd.fail("top level", f"gravity = {gravity!r} [m/s^2]; allowed: two finite numbers [gx, gy]")
    torsion = doc.get("torsion", False)
    if not isinstance(torsion, bool):
        rd.fail("top level", f"torsion = {torsion!r}; allowed: true or false")
    name = str(doc.get("name", Path(source).stem))

    materials = doc.get("materials", {})
    if not isinstance(materials, dict):
        rd.fail("materials", "expected [materials.NAME] tables")
    mats = {}
    for mname, table in materials.items():
        where = f"[materials.{mname}]"
        rd.keys(where, table, "materials")
        mats[mname] = {k: rd.number(where, table, "materials", k) for k in _NUM["materials"]}

    def material(where, table):
        m = table.get("material")
        if m not in mats:
            known = ", ".join(map(repr, mats)) or "none defined (add [materials.NAME])"
            rd.fail(where, f"material = {m!r}; allowed: {known}")
        return mats[m]

    elements = []
    for i, table in enumerate(_tables(rd, doc, "shaft")):
        where = f"[[shaft]] #{i + 1}"
        rd.keys(where, table, "shaft")
        mat = material(where, table)
        do = rd.number(where, table, "shaft", "outer_diameter")
        di = rd.number(where, table, "shaft", "inner_diameter", 0.0)
        if di >= do:
            rd.fail(where, f"inner_diameter = {di!r} [m]; allowed: < outer_diameter = {do!r}")
        count = table.get("elements", 1)
        if not (isinstance(count, int) and not isinstance(count, bool) and count >= 1):
            rd.fail(where, f"elements = {count!r}; allowed: an integer >= 1")
        length = rd.number(where, table, "shaft", "length")
        for _ in range(count):
            elements.append(
                ShaftElement(
                    length,
                    do,
                    di,
                    mat["youngs_modulus"],
                    mat["shear_modulus"],
                    mat["density"],
                    node=len(elements),
                )
            )
    shaft_nodes = len(elements) + 1 if elements else 0

    points = []
    point_masses = []
    for i, table in enumerate(_tables(rd, doc, "point")):
        where = f"[[point]] #{i + 1}"
        rd.keys(where, table, "point")
        pname = table.get("name")
        if not isinstance(pname, str) or not pname or pname == "ground" or pname in points:
            rd.fail(where, f"name = {pname!r}; allowed: a new name other than 'ground'")
        points.append(pname)
        point_masses.append((table, where))

    def node(where, value, *, shaft_only=False, point_only=False, ground=True):
        if ground and value == "ground":
            return GROUND
        if isinstance(value, int) and not isinstance(value, bool) and not point_only:
            if 0 <= value < shaft_nodes:
                return value
        if isinstance(value, str) and value in points and not shaft_only:
            return shaft_nodes + points.index(value)
        kinds = []
        if not point_only:
            kinds.append(f"a shaft node 0..{shaft_nodes - 1}" if shaft_nodes else "no shaft nodes")
        if not shaft_only:
            kinds.append(f"a point name {points}")
        if ground:
            kinds.append("'ground'")
        rd.fail(where, f"node {value!r}; allowed: {' or '.join(kinds)}")

    masses = []
    for (table, where), pname in zip(point_masses, points, strict=True):
        masses.append(
            PointMass(
                rd.number(where, table, "point", "mass"),
                rd.number(where, table, "point", "unbalance", 0.0),
                rd.number(where, table, "point", "unbalance_angle", 0.0),
                shaft_nodes + points.index(pname),
            )
        )

    disks = []
    for i, table in enumerate(_tables(rd, doc, "disk")):
        where = f"[[disk]] #{i + 1}"
        rd.keys(where, table, "disk")
        at = node(where, table.get("node"), shaft_only=True, ground=False)
        if "mass" in table:
            mass = rd.number(where, table, "disk", "mass")
            i_d = rd.number(where, table, "disk", "diametral_inertia", 0.0)
            i_p = rd.number(where, table, "disk", "polar_inertia", 0.0)
        else:
            mat = material(where, table)
            do = rd.number(where, table, "disk", "outer_diameter")
            di = rd.number(where, table, "disk", "inner_diameter", 0.0)
            if di >= do:
                rd.fail(where, f"inner_diameter = {di!r} [m]; allowed: < outer_diameter = {do!r}")
            mass, i_d, i_p = (
                float(v)
                for v in disk_inertia_from_geometry(
                    rd.number(where, table, "disk", "width"), do, di, mat["density"]
                )
            )
        disks.append(
            Disk(
                mass,
                i_d,
                i_p,
                rd.number(where, table, "disk", "unbalance", 0.0),
                rd.number(where, table, "disk", "unbalance_angle", 0.0),
                at,
            )
        )

    springs = []
    for i, table in enumerate(_tables(rd, doc, "spring")):
        where = f"[[spring]] #{i + 1}"
        rd.keys(where, table, "spring")
        ends = table.get("nodes")
        if not (isinstance(ends, list) and len(ends) == 2):
            rd.fail(where, f"nodes = {ends!r}; allowed: two nodes, e.g. [2, 'ground']")
        a, b = (node(where, e) for e in ends)
        if a == b:
            rd.fail(where, f"nodes = {ends!r}; allowed: two different nodes")
        springs.append(
            Spring(
                rd.number(where, table, "spring", "stiffness", 0.0),
                rd.number(where, table, "spring", "damping", 0.0),
                a,
                b,
            )
        )

    supports: list = []
    for i, table in enumerate(_tables(rd, doc, "bearing")):
        where = f"[[bearing]] #{i + 1}"
        kind = rd.choice(where, table, "bearing", "type", None)
        rd.keys(where, table, kind)
        at = node(where, table.get("node"), ground=False)
        housing = node(where, table.get("housing", "ground"))
        if kind == "linear":
            supports.append(_linear_bearing(rd, where, table, at, housing))
        else:
            supports.append(_ball_bearing(rd, where, table, at, housing))
        _check_support(rd, where, supports)

    for i, table in enumerate(_tables(rd, doc, "damper")):
        where = f"[[damper]] #{i + 1}"
        rd.keys(where, table, "damper")
        journal = node(where, table.get("journal"), point_only=True, ground=False)
        base = paper_parameters(sfd_location="B").damper
        values = {k: rd.number(where, table, "damper", k, getattr(base, k)) for k in _NUM["damper"]}
        film = rd.choice(where, table, "damper", "film", "pi")
        inertia = table.get("inertia", False)
        if not isinstance(inertia, bool):
            rd.fail(where, f"inertia = {inertia!r}; allowed: true or false (fluid inertia)")
        sfd = dataclasses.replace(base, **values, film=film, inertia=inertia, location="B")
        supports.append(SqueezeFilmDamper(sfd, journal, name=_name(rd, where, table)))
        _check_support(rd, where, supports)

    machine = Machine(
        elements=tuple(elements),
        disks=tuple(disks),
        masses=tuple(masses),
        springs=tuple(springs),
        supports=tuple(supports),
        gravity_x=float(gravity[0]),
        gravity_y=float(gravity[1]),
        shaft_nodes=shaft_nodes,
        point_nodes=tuple(points),
        name=name,
        torsion=torsion,
    )
    cutoff = doc.get("reduce_below_hz")
    if cutoff is None:
        return machine
    if not (isinstance(cutoff, (int, float)) and not isinstance(cutoff, bool) and cutoff > 0):
        rd.fail("top level", f"reduce_below_hz = {cutoff!r} [Hz]; allowed: a frequency > 0")
    if not machine.elements:
        rd.fail("top level", "reduce_below_hz needs [[shaft]] elements to reduce")
    return reduce(machine, float(cutoff))


def _linear_bearing(rd: _Reader, where, table, at, housing) -> LinearBearing:
    speeds = table.get("speeds", [])
    coefficients = {}
    for key in _NUM["linear"]:
        coefficients[key] = rd.number(where, table, "linear", key, 0.0, allow_list=True)
    lists = {k: v for k, v in coefficients.items() if isinstance(v, list)}
    if lists or speeds:
        if not (
            isinstance(speeds, list)
            and len(speeds) >= 2
            and all(isinstance(s, (int, float)) and s >= 0 for s in speeds)
            and all(b > a for a, b in itertools.pairwise(speeds))
        ):
            rd.fail(
                where,
                f"speeds = {speeds!r} [rad/s]; allowed: >= 2 increasing speeds >= 0 (a table)",
            )
        for k, v in lists.items():
            if len(v) != len(speeds):
                rd.fail(where, f"{k} has {len(v)} values; allowed: one per speed ({len(speeds)})")
    import numpy as np

    arr: dict[str, Any] = {
        k: (np.asarray(v) if isinstance(v, list) else v) for k, v in coefficients.items()
    }
    arr["speeds"] = np.asarray(speeds, dtype=float)
    return LinearBearing(**arr, node=at, housing=housing)


def _outside_this_module() -> int:
    """The ``stacklevel`` of a warning raised here that names the first caller outside this
    module (the user's ``load``), not the line of the loader that raised it."""
    frame, level = sys._getframe(1), 1
    while frame is not None and frame.f_code.co_filename == __file__:
        frame, level = frame.f_back, level + 1
    return level


def _ball_bearing(rd: _Reader, where, table, at, housing) -> BallBearing:
    base = paper_parameters().bearing
    values: dict[str, Any] = {}
    if "catalogue" in table and "bearing" in table:
        rd.fail(where, "both catalogue and bearing; allowed: one of them (the same key)")
    designation = table.get("catalogue", table.get("bearing"))
    if designation is not None:
        values.update(catalogue.geometry(designation, where=f"{rd.path}: {where}"))
        own = {"n_balls", "ball_diameter", "pitch_diameter"} <= set(table)
        warning = None if own else catalogue.estimated_warning(designation)
        if warning:
            warnings.warn(f"{rd.path}: {where}: {warning}", stacklevel=_outside_this_module())
    for key in _NUM["ball"]:
        if key in table:
            values[key] = rd.number(where, table, "ball", key)
    if "clearance_group" in table:
        if "radial_clearance" in table:
            rd.fail(where, "both radial_clearance and clearance_group; allowed: one of them")
        group = rd.choice(where, table, "ball", "clearance_group", "CN")
        bore = values.get("bore")
        if bore is None:
            rd.fail(where, "clearance_group needs a catalogue bearing (its bore): bearing = '6205'")
        values["radial_clearance"] = catalogue.radial_gap(bore, group)
    values.pop("bore", None)
    for key in ("n_balls",):
        if key in values:
            values[key] = int(values[key])
    if values.get("pitch_diameter", base.pitch_diameter) <= values.get(
        "ball_diameter", base.ball_diameter
    ):
        rd.fail(where, "pitch_diameter must exceed ball_diameter")
    law = rd.choice(where, table, "ball", "contact_law", "ehl")
    ehl = rd.choice(where, table, "ball", "ehl_table", "fine")
    bearing = dataclasses.replace(base, **values, contact_law=law, ehl_table=ehl)
    defects = []
    for j, d in enumerate(table.get("defect", [])):
        dwhere = f"{where} defect #{j + 1}"
        if not isinstance(d, dict):
            rd.fail(dwhere, "expected [[bearing.defect]] tables")
        rd.keys(dwhere, d, "defect")
        kind = rd.choice(dwhere, d, "defect", "kind", "inner")
        ball = d.get("ball", 0)
        if kind == "ball" and not (isinstance(ball, int) and 0 <= ball < bearing.n_balls):
            rd.fail(dwhere, f"ball = {ball!r}; allowed: an integer from 0 to {bearing.n_balls - 1}")
        base_d = paper_parameters(defect_kind=kind).defect
        defects.append(
            dataclasses.replace(
                base_d,
                width=rd.number(dwhere, d, "defect", "width"),
                depth=rd.number(dwhere, d, "defect", "depth", math.inf),
                initial_angle=rd.number(dwhere, d, "defect", "initial_angle", base_d.initial_angle),
                profile=rd.choice(dwhere, d, "defect", "profile", "rectangular"),
                kind=kind,
                ball=int(ball),
                bearing="B",
            )
        )
    return BallBearing(bearing, tuple(defects), at, housing, name=_name(rd, where, table))


def _check_support(rd: _Reader, where, supports: list) -> None:
    """The support just read refuses its impossible values (its ``validate``: a defect wider
    than its ball, say) where it is loaded: one line naming the table and the value's path in
    the machine."""
    try:
        supports[-1].validate(f"supports.{len(supports) - 1}")
    except ParameterError as err:
        rd.fail(where, str(err))


def _name(rd: _Reader, where, table) -> str:
    """A support's ``name`` (its channels' prefix): letters, digits and underscores, or ''."""
    name = table.get("name", "")
    if not (isinstance(name, str) and (name == "" or name.replace("_", "a").isalnum())):
        rd.fail(where, f"name = {name!r}; allowed: letters, digits and underscores")
    return name


__all__ = ["MachineFileError", "from_dict", "load"]
