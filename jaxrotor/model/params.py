"""Parameters of the rotor–bearing–SFD system, as PyTrees in SI units.

Every physical value is a float leaf, so ``jax.grad``, ``jax.jacfwd`` and ``jax.vmap`` reach it;
discrete choices (number of balls, contact law, defect profile, damper location) are static fields.
Each field carries its unit, a one-line meaning and its source ("paper" — the parameter list of
Zhang et al.'s Sec. 2.4 as corrected in docs/model.md — or "assumed" where the paper gives no
value).

Validation (:func:`validate`) runs on concrete values at the API boundary only, never inside traced
code.

Example:

>>> import jaxrotor
>>> p = jaxrotor.paper_parameters(sfd_location="B")
>>> p = jaxrotor.replace(p, "damper.radial_clearance", 1.0e-4)  # a copy; p is frozen
>>> jaxrotor.get(p, "damper.radial_clearance")
0.0001
>>> {k: v for k, v in jaxrotor.describe(p)["damper.radial_clearance"].items() if k != "doc"}
{'value': 0.0001, 'unit': 'm', 'source': 'paper'}
>>> jaxrotor.validate(jaxrotor.replace(p, "damper.viscosity", -1.0))
Traceback (most recent call last):
...
jaxrotor.errors.ParameterError: damper.viscosity = -1.0 is out of range; allowed: > 0 (finite)
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, TypeVar

import jax
import numpy as np
from jax.core import Tracer

from jaxrotor.errors import ParameterError
from jaxrotor.model.choices import (
    BEARINGS,
    CONTACT_LAWS,
    DEFECT_INITIAL_ANGLES,
    DEFECT_KINDS,
    DEFECT_PROFILES,
    EHL_TABLE_NAMES,
    FILM_MODELS,
    SFD_LOCATIONS,
)

T = TypeVar("T")


def _leaf(unit: str, doc: str, source: str = "paper", **kw):
    return dataclasses.field(metadata={"unit": unit, "doc": doc, "source": source}, **kw)


def _static(doc: str, source: str = "paper", **kw):
    return dataclasses.field(
        metadata={"unit": "-", "doc": doc, "source": source, "static": True}, **kw
    )


def _pytree(cls: type[T]) -> type[T]:
    """Register a frozen dataclass as a PyTree: static fields as metadata, the rest as leaves."""
    fields = dataclasses.fields(cls)  # pyright: ignore[reportArgumentType]  (a dataclass)
    meta = [f.name for f in fields if f.metadata.get("static")]
    data = [f.name for f in fields if not f.metadata.get("static")]
    return jax.tree_util.register_dataclass(cls, data_fields=data, meta_fields=meta)


@_pytree
@dataclasses.dataclass(frozen=True)
class RotorParams:
    """Jeffcott rotor of Eq. 18: disk at mid-span, two bearing stations, shaft springs."""

    disk_mass: float = _leaf("kg", "lumped disk mass m_r")
    station_mass_a: float = _leaf("kg", "lumped shaft mass at bearing A, m_A")
    station_mass_b: float = _leaf("kg", "lumped shaft mass at bearing B, m_B")
    disk_damping: float = _leaf("N s/m", "viscous damping of the disk, c")
    station_damping: float = _leaf("N s/m", "viscous damping of each bearing station, c_o")
    shaft_stiffness: float = _leaf("N/m", "shaft stiffness between disk and each station, k")
    unbalance_eccentricity: float = _leaf("m", "mass eccentricity of the disk, e", "assumed")
    gravity: float = _leaf("m/s^2", "gravitational acceleration along -y", "assumed")


@_pytree
@dataclasses.dataclass(frozen=True)
class BearingParams:
    """Deep-groove ball bearing (both stations use the same bearing), Eqs. 5–17."""

    pitch_diameter: float = _leaf("m", "pitch diameter d_m")
    ball_diameter: float = _leaf("m", "ball diameter D_b")
    radial_clearance: float = _leaf(
        "m", "per-ball radial gap mu_b of Eq. 12 (half the diametral internal clearance)", "assumed"
    )
    inner_groove_curvature: float = _leaf(
        "-", "inner groove radius / ball diameter, f_i", "assumed"
    )
    outer_groove_curvature: float = _leaf(
        "-", "outer groove radius / ball diameter, f_o", "assumed"
    )
    youngs_modulus: float = _leaf("Pa", "Young's modulus of balls and races (steel)", "assumed")
    poisson_ratio: float = _leaf("-", "Poisson's ratio of balls and races", "assumed")
    ball_density: float = _leaf("kg/m^3", "ball density (centrifugal load)", "assumed")
    oil_viscosity: float = _leaf("Pa s", "bearing oil dynamic viscosity mu_b of Eq. 6", "assumed")
    pressure_viscosity: float = _leaf(
        "1/Pa", "pressure-viscosity coefficient alpha of Eq. 6", "assumed"
    )
    initial_cage_angle: float = _leaf(
        "rad", "angle of ball 1 at t = 0, theta_0 of Eq. 14", "assumed"
    )
    n_balls: int = _static("number of balls N", "assumed")
    contact_law: str = _static("'hertz' (dry) or 'ehl' (Hertz with the EHL film in series)")
    ehl_table: str = _static(
        "how the EHL law is inverted: 'fine' (16 384-node table, no iteration; fastest on a "
        "CPU, where trajectories run one per kernel) or 'coarse' (1 024-node table + one Halley "
        "step; for wide vmapped batches, whose per-trajectory tables must share a cache); both "
        "within 1e-12 of the exact law",
        "numerics",
        default="fine",
    )


@_pytree
@dataclasses.dataclass(frozen=True)
class DefectParams:
    """A localized defect (docs/model.md §9): on the inner race, turning with the shaft (the
    paper's, Eqs. 13, 15, 17), on the outer race, fixed in the housing, or on one ball, turning
    with the ball's spin and going round with the cage; on bearing A or B."""

    width: float = _leaf("m", "defect width L along the raceway (chord), 0 = healthy")
    depth: float = _leaf("m", "spall depth cap; inf = deeper than the ball can drop", "assumed")
    initial_angle: float = _leaf(
        "rad",
        "where the defect is at t = 0: inner, the centre's angle theta_d0 (then + phi); outer, "
        "its fixed angle in the housing (-pi/2 = the bottom, y up); ball, the spot's spin angle "
        "from the outward radial direction (then + (BSF/f) phi)",
        "assumed",
    )
    profile: str = _static(
        "'rectangular' (paper, Eq. 17) or 'smooth' (ball centre follows the edges)"
    )
    kind: str = _static(
        "'inner' (race, the paper's), 'outer' (race) or 'ball' (rolling element)", default="inner"
    )
    bearing: str = _static("which bearing carries it: 'A' or 'B' (the paper's)", default="B")
    ball: int = _static("which ball carries a 'ball' defect, 0 to N-1", default=0)


@_pytree
@dataclasses.dataclass(frozen=True)
class DamperParams:
    """Short-bearing pi-film squeeze-film damper with a retainer spring (Eqs. 1–4, 18)."""

    viscosity: float = _leaf("Pa s", "damper oil dynamic viscosity mu_s")
    radial_clearance: float = _leaf("m", "damper radial clearance c_s")
    length: float = _leaf("m", "damper land length l_s")
    radius: float = _leaf("m", "damper journal radius R_s")
    retainer_stiffness: float = _leaf("N/m", "retainer (centring) spring stiffness k_a")
    journal_mass: float = _leaf("kg", "outer race + damper journal mass m_s", "assumed")
    spring_preload: float = _leaf(
        "N", "upward (+y) force of an offset retainer spring; 0 = the paper's Eq. 18", "assumed"
    )
    density: float = _leaf(
        "kg/m^3", "damper oil density rho (fluid inertia, with inertia=True)", "assumed"
    )
    end_seal: float = _leaf(
        "-",
        "end-seal coefficient sigma_e = c^3/(3 mu l C_e), C_e the seal's flow conductance per "
        "unit circumference: the seal pressure over the film's centre pressure; 0 = open ends "
        "(the paper's)",
        "assumed",
    )
    location: str = _static("which bearing the SFD carries: 'none', 'A' or 'B'")
    film: str = _static(
        "'pi' (half film, cavitated where the pressure would be negative; the paper) or 'full' "
        "(uncavitated 2 pi film)",
        default="pi",
    )
    inertia: bool = _static(
        "fluid inertia of the film (temporal: an added mass; axial convective); False = the "
        "paper's lubrication theory",
        "numerics",
        default=False,
    )


@_pytree
@dataclasses.dataclass(frozen=True)
class SystemParams:
    """Everything :func:`jaxrotor.simulate` needs besides the speed."""

    rotor: RotorParams
    bearing: BearingParams
    defect: DefectParams
    damper: DamperParams
    # further defects beside ``defect``, any kind on either bearing; their depths add up where two
    # are under one ball (paths "extra_defects.0.width", ...)
    extra_defects: tuple[DefectParams, ...] = ()


def all_defects(params: SystemParams) -> tuple[DefectParams, ...]:
    """``params.defect`` followed by ``params.extra_defects``."""
    return (params.defect, *params.extra_defects)


def healthy(params: SystemParams) -> SystemParams:
    """``params`` with every defect's width 0 (the same machine without its faults)."""
    return dataclasses.replace(
        params,
        defect=dataclasses.replace(params.defect, width=0.0),
        extra_defects=tuple(dataclasses.replace(d, width=0.0) for d in params.extra_defects),
    )


def defect_kinds(params: SystemParams) -> tuple[str, ...]:
    """The kinds of the defects of ``params`` ('inner', 'outer', 'ball'), each once, in order."""
    return tuple(dict.fromkeys(d.kind for d in all_defects(params)))


def _default_initial_angle(kind: str) -> float:
    """A defect's angle at phi = 0 [rad] when none is given: its kind's
    (:data:`jaxrotor.model.choices.DEFECT_INITIAL_ANGLES`: the outer race's at the bottom of the
    load zone; 0 for an unknown kind, which validation names)."""
    return DEFECT_INITIAL_ANGLES.get(kind, 0.0)


def paper_parameters(
    *,
    sfd_location: str = "none",
    defect_width: float = 1.0e-3,
    n_balls: int = 8,
    contact_law: str = "ehl",
    defect_profile: str = "rectangular",
    ehl_table: str = "fine",
    sfd_film: str = "pi",
    defect_kind: str = "inner",
    defect_bearing: str = "B",
    sfd_inertia: bool = False,
    sfd_end_seal: float = 0.0,
) -> SystemParams:
    """The paper's parameter set (Sec. 2.4, read as docs/model.md §1), the missing values chosen.

    Values from the paper: d_m, D_b, m_r, m_A, m_B, c, c_o, k, k_a and the SFD set
    (mu_s = 0.02 Pa s, c_s = 80 um, l_s = 11 mm, R_s = 30 mm). Assumed (docs/model.md §2):

    - N = 8 balls (fits the text's "energy near 10x the fundamental ~ 2 f_i + f");
    - radial gap 5 um per ball (diametral 10 um, mid ISO normal clearance for this size);
    - groove curvatures 0.52, steel E = 208 GPa, nu = 0.3, density 7850 kg/m^3;
    - bearing oil as the SFD oil, 0.02 Pa s; pressure-viscosity 2e-8 1/Pa;
    - unbalance eccentricity 20 um (gives ~1e-7 m at 1x at 100 rad/s, the paper's order);
    - m_s = 0.5 kg; no spring preload (the paper's Eq. 18), see :func:`jaxrotor.centre_damper`;
    - g = 9.81 m/s^2; cage and defect start at angle 0; defect deeper than the ball can drop.

    ``sfd_film``: the damper's film model, 'pi' (the paper's) or 'full' (uncavitated);
    ``sfd_inertia`` its fluid inertia and ``sfd_end_seal`` its end-seal coefficient (off and 0 in
    the paper; oil density 860 kg/m^3 assumed).
    ``defect_kind`` ('inner', the paper's, 'outer' or 'ball') and ``defect_bearing`` ('B', the
    paper's, or 'A') place the defect; an outer-race defect starts at the bottom of the housing
    (-pi/2, the load zone under gravity), the others at angle 0.
    ``ehl_table`` ('fine', the default, or 'coarse') only chooses how the EHL law is inverted
    (speed, not physics: both agree to 1e-12), see :class:`BearingParams`.
    """
    return SystemParams(
        rotor=RotorParams(
            disk_mass=15.0,
            station_mass_a=1.0,
            station_mass_b=1.0,
            disk_damping=1500.0,
            station_damping=2100.0,
            shaft_stiffness=2.5e7,
            unbalance_eccentricity=20.0e-6,
            gravity=9.81,
        ),
        bearing=BearingParams(
            pitch_diameter=47.0e-3,
            ball_diameter=8.731e-3,
            radial_clearance=5.0e-6,
            inner_groove_curvature=0.52,
            outer_groove_curvature=0.52,
            youngs_modulus=208.0e9,
            poisson_ratio=0.3,
            ball_density=7850.0,
            oil_viscosity=0.02,
            pressure_viscosity=2.0e-8,
            initial_cage_angle=0.0,
            n_balls=n_balls,
            contact_law=contact_law,
            ehl_table=ehl_table,
        ),
        defect=DefectParams(
            width=defect_width,
            depth=math.inf,
            initial_angle=_default_initial_angle(defect_kind),
            profile=defect_profile,
            kind=defect_kind,
            bearing=defect_bearing,
        ),
        damper=DamperParams(
            viscosity=0.02,
            radial_clearance=80.0e-6,
            length=11.0e-3,
            radius=0.03,
            retainer_stiffness=2.0e6,
            journal_mass=0.5,
            spring_preload=0.0,
            density=860.0,
            end_seal=sfd_end_seal,
            location=sfd_location,
            film=sfd_film,
            inertia=sfd_inertia,
        ),
    )


# ----------------------------------------------------------------------------- access by path


def _child(node: Any, name: str) -> Any:
    return node[int(name)] if isinstance(node, tuple) else getattr(node, name)


def _has_child(node: Any, name: str) -> bool:
    if isinstance(node, tuple):
        return name.isdigit() and int(name) < len(node)
    return dataclasses.is_dataclass(node) and name in {f.name for f in dataclasses.fields(node)}


def _all_paths(params: Any, prefix: str = "") -> list[str]:
    """Every field's dotted path (leaves and static choices, nested ones included)."""
    out = []
    for path, _, value in _members(params, prefix):
        out += _all_paths(value, path + ".") if dataclasses.is_dataclass(value) else [path]
    return out


def _check_path(params: Any, path: str) -> None:
    """A :class:`ParameterError` naming ``path`` and the valid paths nearest it, if it names no
    field of ``params``."""
    node, walked = params, []
    for name in path.split("."):
        if not _has_child(node, name):
            import difflib

            known = _all_paths(params) if dataclasses.is_dataclass(params) else []
            near = difflib.get_close_matches(path, known, n=5, cutoff=0.5)
            inside = ".".join(walked)
            near = near or [k for k in known if k.startswith(inside)][:8]
            raise ParameterError(
                f"{path!r}: no such parameter ({name!r} is not a field of "
                f"{inside or type(params).__name__}); near it: {', '.join(near) or '-'}"
            )
        node, walked = _child(node, name), [*walked, name]


def get(params: Any, path: str) -> Any:
    """Value at a dotted path, e.g. ``get(p, "damper.viscosity")``, ``"extra_defects.0.width"``;
    a :class:`ParameterError` naming the path and its nearest valid ones if it names no field."""
    _check_path(params, path)
    for name in path.split("."):
        params = _child(params, name)
    return params


def replace(params: Any, path: str, value: Any) -> Any:
    """A copy of ``params`` with the field at dotted ``path`` set to ``value`` (a mistyped path:
    as :func:`get`)."""
    _check_path(params, path)
    return _replace(params, path, value)


def _replace(params: Any, path: str, value: Any) -> Any:
    head, _, rest = path.partition(".")
    new = value if not rest else _replace(_child(params, head), rest, value)
    if isinstance(params, tuple):
        i = int(head)
        return (*params[:i], new, *params[i + 1 :])
    return dataclasses.replace(params, **{head: new})


def _members(params: Any, prefix: str):
    """(path, field, value) of each field, the members of tuples of dataclasses flattened."""
    for f in dataclasses.fields(params):
        value = getattr(params, f.name)
        path = prefix + f.name
        if isinstance(value, tuple):
            for i, item in enumerate(value):
                yield f"{path}.{i}", f, item
        else:
            yield path, f, value


def leaf_paths(params: Any, prefix: str = "") -> list[str]:
    """Dotted paths of every float leaf, in field order."""
    out = []
    for path, f, value in _members(params, prefix):
        if dataclasses.is_dataclass(value):
            out += leaf_paths(value, path + ".")
        elif not f.metadata.get("static"):
            out.append(path)
    return out


def describe(params: Any, prefix: str = "") -> dict[str, dict]:
    """``{path: {"value", "unit", "doc", "source"}}`` for every field (leaves, static choices)."""
    out = {}
    for path, f, value in _members(params, prefix):
        if dataclasses.is_dataclass(value):
            out.update(describe(value, path + "."))
            continue
        if not f.metadata.get("static"):
            value = float(np.asarray(value)) if np.ndim(value) == 0 else np.asarray(value).tolist()
            if isinstance(value, float) and not math.isfinite(value):
                value = str(value)
        out[path] = {
            "value": value,
            "unit": f.metadata["unit"],
            "doc": f.metadata["doc"],
            "source": f.metadata["source"],
        }
    return out


# ----------------------------------------------------------------------------- validation


_POSITIVE = [
    "rotor.disk_mass",
    "rotor.station_mass_a",
    "rotor.station_mass_b",
    "rotor.shaft_stiffness",
    "bearing.pitch_diameter",
    "bearing.ball_diameter",
    "bearing.youngs_modulus",
    "bearing.ball_density",
    "damper.viscosity",
    "damper.radial_clearance",
    "damper.length",
    "damper.radius",
    "damper.retainer_stiffness",
    "damper.journal_mass",
    "damper.density",
]
_NON_NEGATIVE = [
    "rotor.disk_damping",
    "rotor.station_damping",
    "rotor.unbalance_eccentricity",
    "rotor.gravity",
    "bearing.radial_clearance",
    "bearing.oil_viscosity",
    "bearing.pressure_viscosity",
    "defect.width",
    "defect.depth",
    "damper.end_seal",
]


def max_balls(b: BearingParams) -> int:
    """The most balls of diameter D_b that fit on the pitch circle d_m without touching:
    the largest N with N * 2 asin(D_b / d_m) < 2 pi."""
    gap = 2.0 * math.asin(float(b.ball_diameter) / float(b.pitch_diameter))
    return math.ceil(2.0 * math.pi / gap) - 1


def is_traced(tree: Any) -> bool:
    """Whether any leaf of ``tree`` is a JAX tracer (inside ``jit``, ``vmap``, ``jacfwd``...)."""
    return any(isinstance(x, Tracer) for x in jax.tree_util.tree_leaves(tree))


def _rule_path(path: str) -> str:
    """The path whose rule applies: "extra_defects.2.width" -> "defect.width"."""
    parts = path.split(".")
    return "defect." + parts[-1] if parts[0] == "extra_defects" else path


def _check(path: str, value: Any, ok, allowed: str) -> None:
    if is_traced(value):
        return
    arr = np.asarray(value, dtype=float)
    if _rule_path(path) != "defect.depth" and not np.all(np.isfinite(arr)):
        raise ParameterError(f"{path} = {value!r} is not finite; allowed: {allowed}")
    if np.any(np.isnan(arr)) or not np.all(ok(arr)):
        raise ParameterError(f"{path} = {value!r} is out of range; allowed: {allowed}")


def _validate_defect(name: str, d: DefectParams, b: BearingParams) -> None:
    """The checks of one defect that involve more than its own value: the width against the
    ball, the static choices."""
    if not any(is_traced(v) for v in (d.width, b.ball_diameter)):
        _check(
            f"{name}.width",
            d.width,
            lambda a: a < np.asarray(b.ball_diameter),
            f"0 <= width < ball_diameter = {b.ball_diameter} m (a ball cannot fall into a wider "
            "slot)",
        )
    for field, allowed in (("profile", DEFECT_PROFILES), ("kind", DEFECT_KINDS)):
        if getattr(d, field) not in allowed:
            raise ParameterError(f"{name}.{field} = {getattr(d, field)!r}; allowed: {allowed}")
    if d.bearing not in BEARINGS:
        raise ParameterError(f"{name}.bearing = {d.bearing!r}; allowed: {BEARINGS}")
    if not isinstance(d.ball, (int, np.integer)) or not 0 <= d.ball < b.n_balls:
        raise ParameterError(
            f"{name}.ball = {d.ball!r}; allowed: an integer 0 to {b.n_balls - 1} (N - 1)"
        )


def validate(params: SystemParams) -> SystemParams:
    """Check every concrete value; raise :class:`ParameterError` naming the first bad one.

    Traced values (inside ``jit``/``vmap``/``jacfwd``) are skipped. Returns ``params``.
    """
    for path in leaf_paths(params):
        value = get(params, path)
        rule = _rule_path(path)
        if rule in _POSITIVE:
            _check(path, value, lambda a: a > 0, "> 0 (finite)")
        elif rule in _NON_NEGATIVE:
            allowed = ">= 0 (inf allowed)" if rule == "defect.depth" else ">= 0 (finite)"
            _check(path, value, lambda a: a >= 0, allowed)
        else:
            _check(path, value, lambda a: np.ones_like(a, bool), "any finite value")
    b = params.bearing
    _check(
        "bearing.poisson_ratio", b.poisson_ratio, lambda a: (a > -1) & (a < 0.5), "-1 < nu < 0.5"
    )
    for name in ("inner_groove_curvature", "outer_groove_curvature"):
        _check(
            f"bearing.{name}",
            getattr(b, name),
            lambda a: a > 0.5,
            "> 0.5 (groove radius larger than the ball radius)",
        )
    if not any(is_traced(v) for v in (b.ball_diameter, b.pitch_diameter)):
        _check(
            "bearing.ball_diameter",
            b.ball_diameter,
            lambda a: a < np.asarray(b.pitch_diameter),
            f"< pitch_diameter = {b.pitch_diameter} m",
        )
    if not isinstance(b.n_balls, (int, np.integer)) or b.n_balls < 3:
        raise ParameterError(f"bearing.n_balls = {b.n_balls!r}; allowed: an integer >= 3")
    if not is_traced((b.ball_diameter, b.pitch_diameter)):
        most = max_balls(b)
        if b.n_balls > most:
            raise ParameterError(
                f"bearing.n_balls = {b.n_balls} balls of {float(b.ball_diameter):g} m do not fit "
                f"on the {float(b.pitch_diameter):g} m pitch circle; allowed: 3 to {most} "
                "(N * 2 asin(D_b/d_m) < 2 pi)"
            )
    if b.contact_law not in CONTACT_LAWS:
        raise ParameterError(f"bearing.contact_law = {b.contact_law!r}; allowed: {CONTACT_LAWS}")
    if b.ehl_table not in EHL_TABLE_NAMES:
        raise ParameterError(f"bearing.ehl_table = {b.ehl_table!r}; allowed: {EHL_TABLE_NAMES}")
    for i, d in enumerate(all_defects(params)):
        _validate_defect("defect" if i == 0 else f"extra_defects.{i - 1}", d, b)
    if params.damper.film not in FILM_MODELS:
        raise ParameterError(f"damper.film = {params.damper.film!r}; allowed: {FILM_MODELS}")
    if params.damper.location not in SFD_LOCATIONS:
        raise ParameterError(
            f"damper.location = {params.damper.location!r}; allowed: {SFD_LOCATIONS} "
            "(no damper, damper on the healthy bearing A, damper on the faulty bearing B)"
        )
    return params
