"""Linear rotordynamics: the system linearised about its static equilibrium at a speed.

What a rotordynamics engineer asks for first: natural frequencies and damping ratios, whirl
directions and mode shapes (:func:`modes`), a Campbell diagram with the excitation orders of a
bearing fault overlaid and their crossings with the modes (:func:`campbell`), critical speeds, and
the linear unbalance response (:func:`unbalance_response`, a Bode plot).

The linearisation (:func:`linearize`), docs/model.md §6:

- the healthy machine (defect width 0: the defect is the excitation, not part of the structure);
- positions: the static equilibrium under gravity (no unbalance) with the contact law at the speed
  (EHL film and centrifugal ball load, Eqs. 5–10);
- stiffness K = -df/dq by ``jax.jacfwd``: shaft springs, the bearings' tangent stiffness at their
  static ball loads, the retainer spring. The bearing stiffness varies as the balls pass (the
  varying compliance); K is its mean over :data:`jaxrotor.model.machine.BALL_POSITIONS` cage
  positions one ball pitch apart, and :attr:`LinearSystem.stiffness_range` gives the spread;
- damping C = -df/dv: disk and station dampers, and the pi-film damper. At v = 0 the pi-film is
  not differentiable: the half of the film that carries pressure depends on the direction of the
  velocity, so the force is positively homogeneous in v but not linear. We use its mean over all
  velocity directions, which is exactly half the full (2 pi) short-bearing film:
  C_rr = (K_s/c) pi (1 + 2 eps^2) / (2 (1 - eps^2)^{5/2}),
  C_tt = (K_s/c) pi / (2 (1 - eps^2)^{3/2}), no cross term (exact at the centre, where it is C_0
  for every direction). At v = 0 the film gives no stiffness (the force is proportional to v).

Everything here runs on concrete values (numpy for the eigenvalue problems); the linearisation
itself is jit-compiled once per layout.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from jaxrotor.lines import analysis
from jaxrotor.model import machine as mc
from jaxrotor.model import params as params_module
from jaxrotor.model.eigen import (
    LinearSystem,
    Modes,
    leading_coordinates,
    log_decrement,
    modes,
    undamped_frequencies,
)
from jaxrotor.model.machines import as_machine
from jaxrotor.model.params import ParameterError, SystemParams, validate


def healthy(params: SystemParams) -> SystemParams:
    """``params`` without the defects (the structure whose modes are computed)."""
    return params_module.healthy(params)


def _machine(system):
    """The machine of a system (:func:`jaxrotor.model.machines.as_machine`), validated."""
    if isinstance(system, SystemParams):
        validate(system)
    machine = as_machine(system)
    mc.validate(machine)
    return machine


def linearize(system, speed: float, *, ball_positions: int = mc.BALL_POSITIONS) -> LinearSystem:
    """The healthy system (a :class:`jaxrotor.Machine`, or the paper's parameters as its rig,
    :func:`jaxrotor.model.machines.paper`) linearised about its static equilibrium at ``speed``
    [rad/s] >= 0 (:func:`jaxrotor.model.machine.linearize`).

    Speed 0 needs the dry contact law (``contact_law = "hertz"``): the EHL film has no
    entrainment at standstill. See the module docstring for what is linearised and how.
    """
    machine = _machine(system)
    speed = float(speed)
    if not (isinstance(ball_positions, int) and ball_positions >= 1):
        raise ParameterError(f"ball_positions = {ball_positions!r}; allowed: an integer >= 1")
    try:
        return mc.linearize(machine, speed, ball_positions=ball_positions)
    except ParameterError as err:
        if "equilibrium" not in str(err):
            raise
        raise ParameterError(f"{err}; check the damper clearance and retainer stiffness") from None


# ----------------------------------------------------------------------------- modes


def system_modes(system, speed: float, **kw) -> tuple[LinearSystem, Modes]:
    """:func:`linearize` of a system (a machine or the paper's parameters) then :func:`modes`
    at ``speed`` [rad/s]."""
    lin = linearize(system, speed, **kw)
    return lin, modes(lin.mass, lin.total_damping, lin.stiffness, lin.coordinates)


MODE_DEFINITIONS = {
    "frequency_hz": "damped natural frequency Im(lambda) / 2 pi [Hz]: what a ring-down shows",
    "natural_frequency_hz": "|lambda| / 2 pi [Hz]: the undamped frequency of the mode's own "
    "oscillator (damping kept in the mode shape)",
    "undamped_frequencies_hz": "eigenfrequencies of M q'' + K q = 0 (C = 0) [Hz]: they differ "
    "from natural_frequency_hz where damping couples the coordinates",
    "damping_ratio": "-Re(lambda) / |lambda| [-]",
    "log_decrement": "2 pi zeta / sqrt(1 - zeta^2) [-]",
    "whirl": "'forward' with the shaft, 'backward' against it, 'planar' without a direction: "
    "the paper's machine has translations only and no gyroscopics, so its modes are planar or "
    "nearly so; machines with tilts (--machine) split forward from backward",
    "dominant": "the coordinate with the largest kinetic energy; 'leading' names every "
    "coordinate within 90 % of it and their relative phase",
}


def modes_table(lin: LinearSystem, found: Modes) -> dict:
    """JSON-ready: ``{"speed_rad_s", "modes": [...], "overdamped", "undamped_hz", ...}``, the modes
    sorted by frequency, each with ``frequency_hz``, ``damping_ratio``, ``log_decrement``,
    ``whirl``, ``dominant`` and ``leading`` (:data:`MODE_DEFINITIONS` says what each is)."""
    rows = []
    for j in range(len(found.frequency_hz)):
        shape = found.shapes[:, j]
        rows.append(
            {
                "frequency_hz": float(found.frequency_hz[j]),
                "natural_frequency_hz": float(found.natural_frequency_hz[j]),
                "damping_ratio": float(found.damping_ratio[j]),
                "log_decrement": float(log_decrement(found.damping_ratio[j])),
                "whirl": found.whirl[j],
                "dominant": found.dominant[j],
                "leading": leading_coordinates(lin.mass, shape, lin.coordinates),
                "shape": {
                    name: {"magnitude": float(abs(u)), "phase_deg": float(np.degrees(np.angle(u)))}
                    for name, u in zip(lin.coordinates, shape, strict=True)
                },
            }
        )
    return {
        "speed_rad_s": lin.speed,
        "modes": rows,
        "overdamped_eigenvalues_per_s": [float(x) for x in found.overdamped],
        "undamped_frequencies_hz": [
            float(x) for x in undamped_frequencies(lin.mass, lin.stiffness)
        ],
        "static_positions_m": dict(zip(lin.coordinates, map(float, lin.q0), strict=True)),
        "note": "healthy machine linearised about its static equilibrium (docs/model.md §6): "
        "bearing tangent stiffness averaged over the ball positions, the pi-film's damping "
        "averaged over velocity directions",
        "definitions": MODE_DEFINITIONS,
    }


# ----------------------------------------------------------------------------- Campbell


def excitation_lines(max_n: int = 3, max_m: int = 2) -> list[analysis.Line]:
    """The orders a Campbell diagram overlays: 1x, N f_cage, and n f_i + m f (n <= max_n,
    |m| <= max_m)."""
    lines = [analysis.Line(m=1), analysis.Line(k=1)]
    lines += [analysis.Line(n, m) for n in range(1, max_n + 1) for m in range(-max_m, max_m + 1)]
    return lines


class Crossing(NamedTuple):
    """An excitation line meeting a mode: at ``speed`` [rad/s] the line's frequency equals the
    mode's (``frequency_hz``); ``mode`` indexes the modes in frequency order."""

    line: str
    mode: int
    speed: float
    frequency_hz: float


class Campbell(NamedTuple):
    """Damped mode frequencies [Hz] (S, m), damping ratios and log decrements over ``speeds``
    [rad/s], each mode's whirl and dominant coordinate at each speed, the excitation lines [Hz]
    {label: (S,)}, their crossings with the modes, and the critical speeds [rad/s] (1x meeting
    a mode that whirls neither backward nor in torsion)."""

    speeds: np.ndarray
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    log_decrement: np.ndarray
    whirl: list[tuple[str, ...]]
    dominant: list[tuple[str, ...]]
    excitations: dict
    crossings: list[Crossing]
    critical_speeds: list[float]


def crossings(speeds, line_hz, mode_hz) -> list[tuple[float, float]]:
    """Where ``line_hz`` (S,) meets ``mode_hz`` (S,) on the speed grid: [(speed, frequency)] by
    linear interpolation between grid points of opposite sign of the difference."""
    s, d = np.asarray(speeds, float), np.asarray(line_hz, float) - np.asarray(mode_hz, float)
    out = []
    for i in range(len(s) - 1):
        if d[i] == 0:
            out.append((float(s[i]), float(line_hz[i])))
        elif d[i] * d[i + 1] < 0:
            a = d[i] / (d[i] - d[i + 1])
            out.append(
                (
                    float(s[i] + a * (s[i + 1] - s[i])),
                    float(mode_hz[i] + a * (mode_hz[i + 1] - mode_hz[i])),
                )
            )
    if len(s) and d[-1] == 0:
        out.append((float(s[-1]), float(line_hz[-1])))
    return out


def campbell(
    system,
    speeds: Sequence[float] | np.ndarray,
    lines: Sequence[analysis.Line] | None = None,
    count: int = 8,
) -> Campbell:
    """The first ``count`` modes of a system (a :class:`jaxrotor.Machine` or the paper's
    parameters) at each speed [rad/s] in frequency order
    (:func:`jaxrotor.model.machine.machine_modes`: the whirl of the translations, forward with the
    spin), the excitation ``lines`` (default :func:`excitation_lines` at the machine's reference
    bearing; 1x alone without a ball bearing) and where they cross (linear interpolation on the
    grid). A 1x crossing is a critical speed unless that mode whirls backward or is torsional (1x
    drives neither)."""
    machine = _machine(system)
    grid = np.asarray(speeds, dtype=float)
    if grid.ndim != 1 or len(grid) < 2 or np.any(np.diff(grid) <= 0):
        raise ParameterError(f"speeds = {grid!r}; allowed: at least 2 increasing speeds [rad/s]")
    found = [mc.machine_modes(machine, w)[1] for w in grid]
    count = min(count, *(len(f.modes.frequency_hz) for f in found))
    freq = np.stack([f.modes.frequency_hz[:count] for f in found])
    zeta = np.stack([f.modes.damping_ratio[:count] for f in found])
    logd = np.stack([f.log_decrement[:count] for f in found])
    whirl = [tuple(f.whirl[:count]) for f in found]
    dominant = [tuple(f.modes.dominant[:count]) for f in found]
    reference, _ = mc.reference_bearing(machine)
    if reference is None:
        if lines is not None and any(ln.label != "f" for ln in lines):
            raise ParameterError("lines: the machine has no ball bearing; allowed: 1x alone")
        excitations = {"f": grid / (2 * np.pi)}
    else:
        chosen = list(lines) if lines is not None else excitation_lines()
        b = reference.bearing
        excitations = {ln.label: np.array([ln.frequency(b, w) for w in grid]) for ln in chosen}
    cross = [
        Crossing(label, j, s, f)
        for label, hz in excitations.items()
        for j in range(count)
        for s, f in crossings(grid, hz, freq[:, j])
    ]

    def drives(c: Crossing) -> bool:
        i = min(int(np.searchsorted(grid, c.speed)), len(grid) - 1)
        return whirl[i][c.mode] not in ("backward", "torsional")

    critical = sorted(c.speed for c in cross if c.line == "f" and drives(c))
    return Campbell(
        grid, freq, zeta, logd, whirl, dominant, excitations,
        sorted(cross, key=lambda c: c.speed), critical,
    )  # fmt: skip


# ----------------------------------------------------------------------------- unbalance response


def receptance(lin: LinearSystem, frequency_hz: float) -> np.ndarray:
    """H(w) = (K - w^2 M + i w C)^-1 [m/N] at ``frequency_hz``."""
    w = 2 * np.pi * float(frequency_hz)
    return np.linalg.inv(lin.stiffness - w**2 * lin.mass + 1j * w * lin.total_damping)


def unbalance_response(lin: LinearSystem, system, speed: float | None = None) -> np.ndarray:
    """Complex amplitudes [m or rad] (n,) of the steady 1x response to the unbalances of a
    system (a machine's disks and masses; the paper's disk) at ``speed`` (default the
    linearisation speed; the matrices are those of ``lin``): q(t) = Re(u e^{i w t}) for the
    force u_d w^2 e^{i a} (1, -i) on each unbalanced node, i.e. m e w^2 (cos wt, sin wt). |u|
    is the amplitude, angle(u) the phase against the force's x component."""
    machine = _machine(system)
    w = lin.speed if speed is None else float(speed)
    lay = mc.layout(machine)
    f = np.zeros(lay.n_dof, complex)
    for body in (*machine.disks, *machine.masses):
        u, a = float(body.unbalance), float(body.unbalance_angle)
        f[lay.translation(body.node)] += u * w**2 * np.exp(1j * a) * np.array([1.0, -1.0j])
    spin = np.zeros_like(lin.damping) if lin.gyroscopic is None else w * lin.gyroscopic
    dyn = lin.stiffness - w**2 * lin.mass + 1j * w * (lin.damping + spin)
    if lin.basis is None:
        return np.linalg.solve(dyn, f)
    return lin.basis @ np.linalg.solve(dyn, lin.basis.T @ f)


def bode(system, speeds: Sequence[float], channel: str = "disk_y") -> dict:
    """Linear unbalance response of ``channel`` (a coordinate of the system's machine) over
    ``speeds`` [rad/s]: ``{"speeds_rad_s", "amplitude_m", "phase_deg"}`` (phase against the
    unbalance force's x component, cos wt)."""
    machine = _machine(system)
    names = mc.coordinate_names(machine)
    if channel not in names:
        raise ParameterError(f"channel = {channel!r}; allowed: {', '.join(names)}")
    i = names.index(channel)
    u = np.array([unbalance_response(linearize(machine, w), machine)[i] for w in speeds])
    return {
        "speeds_rad_s": [float(w) for w in speeds],
        "amplitude_m": np.abs(u).tolist(),
        "phase_deg": np.degrees(np.angle(u)).tolist(),
    }


def synchronous_component(x, time, speed) -> complex:
    """Complex 1x amplitude [unit of x] of a record: x ~ Re(u e^{i w t}), by a Hann-weighted
    projection at the exact shaft frequency (the same convention as :func:`unbalance_response`)."""
    x = np.asarray(x, float) - np.mean(x)
    t = np.asarray(time, float)
    w = analysis.hann(len(x), np)
    return complex(2.0 * np.sum(w * x * np.exp(-1j * speed * t)) / np.sum(w))


def closest_mode(found: Modes, frequency_hz: float) -> int:
    """Index of the mode whose damped frequency is nearest ``frequency_hz``."""
    return int(np.argmin(np.abs(found.frequency_hz - frequency_hz)))


__all__ = [
    "Campbell",
    "Crossing",
    "bode",
    "campbell",
    "closest_mode",
    "crossings",
    "excitation_lines",
    "healthy",
    "linearize",
    "modes_table",
    "receptance",
    "synchronous_component",
    "system_modes",
    "unbalance_response",
]
