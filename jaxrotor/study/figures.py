"""The study's figures: one function per figure of the paper, registered with the cases it reads.

Each entry of :data:`FIGURES` names its file, lists the cases it reads (from which the study's
plan is derived) and draws: ``draw(runner) -> (figure or None, claims)``, a
:class:`matplotlib.figure.Figure` (no pyplot) and one :class:`Claim` per quantitative statement of
the paper that the figure tests, each with the test it applies. The paper's words and values come
from :data:`jaxrotor.study.paper.PAPER`; nothing is tuned to them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from .. import analysis as A
from .. import plots
from ..params import paper_parameters, replace
from ..rotor import centre_damper
from ..simulate import simulate
from .paper import PAPER
from .runner import CHANNEL, Case, Run, Runner, Task

BEARING = paper_parameters().bearing  # the study's bearing (all cases share its geometry)
WIDTHS = (0.5e-3, 1.0e-3, 1.5e-3, 2.0e-3, 2.5e-3)  # Figs. 10, 11, 17 [m]
TF_SPEEDS = (100.0, 150.0, 200.0)  # Figs. 16, 18, 19 [rad/s]


class Claim(NamedTuple):
    """One row of the report: a statement of the paper, the simulated value and the verdict."""

    figure: str  # "8", or "concl. 3"
    claim: str  # what is tested, in words
    paper: str  # the paper's statement, quoted as printed
    simulated: str  # the simulated value(s)
    holds: bool
    test: str  # the test applied, e.g. "the same label is the largest"


@dataclasses.dataclass(frozen=True)
class StudyFigure:
    """A registered figure: its file stem, the cases it reads, and how it is drawn."""

    name: str  # file stem, e.g. "fig08_spectrum_100"
    cases: Callable[[bool], list[Case]]  # quick -> the cases draw() reads
    draw: Callable[[Runner], tuple[Any, list[Claim]]]
    tasks: Callable[[bool, Callable[[str], None]], list[Task]] = lambda quick, log: []
    dpi: int = 110


FIGURES: list[StudyFigure] = []


def register(name: str, cases, *, tasks=None, dpi: int = 110):
    """Decorator: add ``draw`` to :data:`FIGURES` (in the order of the paper)."""

    def add(draw):
        FIGURES.append(StudyFigure(name, cases, draw, tasks or (lambda quick, log: []), dpi))
        return draw

    return add


def waterfall_speeds(quick: bool) -> list[float]:
    """Fig. 7's speeds [rad/s]."""
    return [50.0, 100.0, 150.0, 200.0, 250.0] if quick else list(np.arange(50.0, 251.0, 25.0))


# ----------------------------------------------------------------------------- measurements


def amplitude(run: Run, label: str, speed: float) -> float:
    """Amplitude [m] of a line in the spectrum: the largest bin within 1 bin of its frequency."""
    return A.amplitude_at(
        run.freqs, run.amps, float(A.line_frequency(label, BEARING, speed)), search_bins=1
    )


def top_fault_line(run: Run, speed: float) -> tuple[str | None, float]:
    """(label, amplitude [m]) of the largest labelled fault line (f_i in its label)."""
    for peak in A.label_peaks(run.freqs, run.amps, BEARING, speed, count=30):
        if peak.label and "f_i" in peak.label:
            return peak.label, peak.amplitude
    return None, 0.0


def label_order(label: str | None, speed: float) -> float:
    """A fault line's frequency in multiples of the shaft frequency (NaN for no line or a
    varying-compliance line)."""
    if label is None:
        return float("nan")
    line = A.parse_line(label)
    if line.k:
        return float("nan")
    return float(line.frequency(BEARING, speed)) / (speed / (2 * np.pi))


def fault_band_rms(run: Run, speed: float) -> float:
    """RMS [m] of the spectrum above 2.5 f (the fault band), from the amplitude spectrum."""
    f = speed / (2 * np.pi)
    sel = run.freqs > 2.5 * f
    return float(np.sqrt(0.5 * np.sum(run.amps[sel] ** 2) / 1.5))  # Hann: ENBW 1.5 bins


def _quote(key: str) -> str:
    return PAPER[key].quote


def _spectrum(run: Run, speed: float, title: str):
    fig, ax = plots.new_figure()
    fr = A.fault_frequencies(BEARING, speed)
    peaks = A.label_peaks(run.freqs, run.amps, BEARING, speed, count=10, f_max=14 * fr["f_i"])
    plots.plot_spectrum(
        run.freqs, run.amps, peaks, ax=ax, f_max=14 * fr["f_i"], shaft_hz=fr["f"], title=title
    )
    fig.tight_layout()
    return fig


def _one(location: str, speed: float, width: float = 1e-3):
    return lambda quick: [Case(location, speed, width)]


# ----------------------------------------------------------------------------- Fig. 5


@register("fig05_healthy_spectrum", _one("none", 100.0, 0.0))
def fig05(runner: Runner):
    run = runner.run("none", 100.0, 0.0)
    fig = _spectrum(
        run, 100.0, "Fig. 5 - healthy bearing, 100 rad/s: varying compliance N f_cage and harmonics"
    )
    vc = [
        p
        for p in A.label_peaks(run.freqs, run.amps, BEARING, 100.0, count=10)
        if p.label and "Nf_cage" in p.label
    ]
    return fig, [
        Claim(
            "5",
            "healthy bearing shows the VC frequency and its harmonics",
            _quote("fig5.vc_lines"),
            ", ".join(str(p.label) for p in vc[:3]) or "none",
            len(vc) >= 2,
            "at least 2 of the 10 largest peaks are k Nf_cage lines",
        )
    ]


# ----------------------------------------------------------------------------- Fig. 6


def fig6_speeds(quick: bool) -> np.ndarray:
    return np.linspace(1400.0, 1650.0, 3 if quick else 6)


def continued_runs(speeds, quick: bool, log, direction: str) -> list[float]:
    """Fig. 6: the journal's orbit radius [m] at each speed, each run continued from the previous
    speed's final state, going ``up`` or ``down`` (SFD on B, centred spring, 100 um unbalance);
    returned in the order of ``speeds``."""
    p = paper_parameters(sfd_location="B", defect_width=0.0)
    p = replace(p, "rotor.unbalance_eccentricity", 100e-6)
    order = list(speeds) if direction == "up" else list(speeds)[::-1]
    state, radii = None, []
    for w in order:
        pc = centre_damper(p, w)
        log(f"        Fig. 6 run-{direction} {w:7.1f} rad/s")
        res = simulate(
            pc,
            w,
            transient_seconds=0.1 if quick else 0.5,
            record_seconds=0.05 if quick else 0.2,
            initial_state="equilibrium" if state is None else state,
        )
        x, y = np.asarray(res.channels["journal_x"]), np.asarray(res.channels["journal_y"])
        radii.append(float(np.max(np.hypot(x - x.mean(), y - y.mean()))))
        state = res.final_state
    return radii if direction == "up" else radii[::-1]


def _fig6_tasks(quick: bool, log) -> list[Task]:
    speeds = fig6_speeds(quick)
    steps = len(speeds) * (0.15 if quick else 0.7) / 1e-5
    return [
        Task(f"fig6-{d}", steps, lambda d=d: continued_runs(speeds, quick, log, d))
        for d in ("up", "down")
    ]


@register("fig06_multiple_solutions", lambda quick: [], tasks=_fig6_tasks)
def fig06(runner: Runner):
    speeds = fig6_speeds(runner.quick)
    up, down = np.array(runner.tasks["fig6-up"]), np.array(runner.tasks["fig6-down"])
    fig, ax = plots.new_figure()
    ax.plot(speeds, up * 1e6, "o-", label="run-up")
    ax.plot(speeds, down * 1e6, "s--", label="run-down")
    ax.set_xlabel("speed [rad/s]")
    ax.set_ylabel("journal orbit radius [um]")
    ax.set_title("Fig. 6 - SFD on B, centred, e = 100 um: run-up vs run-down", fontsize=9)
    ax.legend()
    fig.tight_layout()
    jump = float(np.max(np.abs(up - down)))
    return fig, [
        Claim(
            "6",
            "co-existing orbits (jump) in a speed band",
            _quote("fig6.band") + " (their SFD rotor, parameters not given)",
            f"max run-up/run-down difference {jump * 1e6:.3g} um",
            jump > 1e-6,
            "run-up and run-down orbit radii differ by > 1 um at some speed",
        )
    ]


# ----------------------------------------------------------------------------- Fig. 7


def _waterfall(runs, parameter, speeds, title, parameter_label="speed [rad/s]"):
    wf = A.waterfall(
        parameter,
        [np.asarray(r.result.channels[CHANNEL]) for r in runs],
        runs[0].result.sample_rate,
        speeds,
        f_max=1500.0,
    )
    fig, ax = plots.new_figure(figsize=(9, 6), projection="3d")
    plots.plot_waterfall(
        wf, ax=ax, orders=True, f_max=30, parameter_label=parameter_label, title=title
    )
    return fig


@register(
    "fig07_waterfall_speed", lambda quick: [Case("none", w, 1e-3) for w in waterfall_speeds(quick)]
)
def fig07(runner: Runner):
    speeds = waterfall_speeds(runner.quick)
    runs = [runner.run("none", w) for w in speeds]
    fig = _waterfall(runs, speeds, speeds, "Fig. 7 - waterfall over speed, L = 1 mm")
    (lab50, a50), (lab250, a250) = top_fault_line(runs[0], 50.0), top_fault_line(runs[-1], 250.0)
    o50, o250 = label_order(lab50, 50.0), label_order(lab250, 250.0)
    same = "the same label is the largest fault line"
    return fig, [
        Claim(
            "7",
            "50 rad/s: largest line 4f_i+f",
            _quote("fig7.top_50"),
            f"{lab50}, {a50:.3g} m",
            lab50 == "4f_i+f",
            same,
        ),
        Claim(
            "7",
            "250 rad/s: largest line f_i",
            _quote("fig7.top_250"),
            f"{lab250}, {a250:.3g} m",
            lab250 == "f_i",
            same,
        ),
        Claim(
            "7",
            "with speed the largest line moves to lower orders",
            _quote("fig7.order_down"),
            f"{o50:.1f}x f -> {o250:.1f}x f",
            o250 < o50,
            "order of the largest line at 250 rad/s < at 50 rad/s",
        ),
        Claim(
            "7",
            "with speed the largest line grows",
            _quote("fig7.amplitude_up"),
            f"{a50:.3g} -> {a250:.3g} m",
            a250 > a50,
            "largest line at 250 rad/s > at 50 rad/s",
        ),
    ]


# ----------------------------------------------------------------------------- Figs. 8, 9


@register("fig08_spectrum_100", _one("none", 100.0))
def fig08(runner: Runner):
    run = runner.run("none", 100.0)
    fig = _spectrum(run, 100.0, "Fig. 8 - L = 1 mm, 100 rad/s, no SFD")
    top, a_top = top_fault_line(run, 100.0)
    fund = amplitude(run, "f", 100.0)
    claims = [
        Claim(
            "8",
            "100 rad/s: largest line 2f_i+f",
            _quote("fig8.top"),
            f"{top}, {a_top:.3g} m",
            top == "2f_i+f",
            "the same label is the largest fault line",
        ),
        Claim(
            "8",
            "fundamental at 100 rad/s",
            _quote("fig8.fundamental"),
            f"{fund:.3g} m",
            0.5 < fund / PAPER["fig8.fundamental"].value < 2.0,
            "within a factor 2 of the paper's value",
        ),
        Claim(
            "8",
            "largest fault line ~4x the fundamental",
            _quote("fig8.top_to_fundamental"),
            f"{a_top / fund:.2g}x",
            a_top / fund > 2.0,
            "ratio > 2",
        ),
    ]
    for lab in PAPER["fig8.above_fundamental"].value:
        a = amplitude(run, lab, 100.0)
        claims.append(
            Claim(
                "8",
                f"{lab} above the fundamental",
                _quote("fig8.above_fundamental"),
                f"{a:.3g} m",
                a > fund,
                f"A({lab}) > A(f) = {fund:.3g} m",
            )
        )
    return fig, claims


@register("fig09_spectrum_150", _one("none", 150.0))
def fig09(runner: Runner):
    run = runner.run("none", 150.0)
    fig = _spectrum(run, 150.0, "Fig. 9 - L = 1 mm, 150 rad/s, no SFD")
    top, a_top = top_fault_line(run, 150.0)
    fund = amplitude(run, "f", 150.0)
    claims = [
        Claim(
            "9",
            "150 rad/s: largest line 2f_i-2f",
            _quote("fig9.top"),
            f"{top}, {a_top:.3g} m",
            top == "2f_i-2f",
            "the same label is the largest fault line",
        )
    ]
    for lab in ("f_i+2f", "2f_i-f"):
        a = amplitude(run, lab, 150.0)
        claims.append(
            Claim(
                "9",
                f"{lab} among the dominant lines",
                _quote("fig9.dominant"),
                f"{a:.3g} m",
                a > fund,
                f"A({lab}) > A(f) = {fund:.3g} m",
            )
        )
    return fig, claims


# ----------------------------------------------------------------------------- Figs. 10, 11


def _width_figure(runner: Runner, number: str, speed: float, label: str, end: int):
    runs = [runner.run("none", speed, w) for w in WIDTHS]
    fig = _waterfall(
        runs,
        np.array(WIDTHS) * 1e3,
        speed,
        f"Fig. {number} - waterfall over defect width, {speed:g} rad/s",
        parameter_label="defect width [mm]",
    )
    tops = [top_fault_line(r, speed)[0] for r in runs]
    same = sum(t == label for t in tops)
    amps = [amplitude(r, label, speed) for r in runs]
    key = f"fig{number}"
    return fig, [
        Claim(
            number,
            f"largest line {label} for every width",
            _quote(f"{key}.top"),
            f"{same}/5: " + ", ".join(str(t) for t in tops),
            same == 5,
            "the same label is the largest fault line at each of the 5 widths",
        ),
        Claim(
            number,
            f"{label} grows with width (0.5 -> {WIDTHS[end] * 1e3:g} mm)",
            _quote(f"{key}.growth"),
            f"{amps[0]:.3g} -> {amps[end]:.3g} m",
            amps[end] > amps[0],
            f"A({label}) at {WIDTHS[end] * 1e3:g} mm > at 0.5 mm",
        ),
    ]


def _widths_at(speed):
    return lambda quick: [Case("none", speed, w) for w in WIDTHS]


@register("fig10_waterfall_width_100", _widths_at(100.0))
def fig10(runner: Runner):
    return _width_figure(runner, "10", 100.0, "2f_i+f", 3)


@register("fig11_waterfall_width_150", _widths_at(150.0))
def fig11(runner: Runner):
    return _width_figure(runner, "11", 150.0, "2f_i-2f", 4)


# ----------------------------------------------------------------------------- Figs. 12-15


def _line_falls(number, side, speed, label, run, reference):
    a, a0 = amplitude(run, label, speed), amplitude(reference, label, speed)
    return Claim(
        number,
        f"SFD on {side}, {speed:g} rad/s: {label} {'decreases' if speed == 100.0 else 'falls'}",
        _quote(f"fig{number}.{label}"),
        f"{a:.3g} m (from {a0:.3g})" if speed == 100.0 else f"{a0:.3g} -> {a:.3g} m",
        a < a0,
        f"A({label}) with the damper < without",
    )


def _pair(location, speed):
    return lambda quick: [Case(location, speed, 1e-3), Case("none", speed, 1e-3)]


@register("fig12_sfd_A_100", _pair("A", 100.0))
def fig12(runner: Runner):
    run, ref = runner.run("A", 100.0), runner.run("none", 100.0)
    fig = _spectrum(run, 100.0, "Fig. 12 - SFD on healthy bearing A, 100 rad/s")
    f_a, f_0 = amplitude(run, "f", 100.0), amplitude(ref, "f", 100.0)
    top = top_fault_line(run, 100.0)[0]
    return fig, [
        *(_line_falls("12", "A", 100.0, lab, run, ref) for lab in ("2f_i+f", "2f_i", "2f_i+2f")),
        Claim(
            "12",
            "SFD on A: fundamental unchanged",
            _quote("fig12.fundamental"),
            f"{f_a:.3g} m (none: {f_0:.3g})",
            abs(f_a / f_0 - 1) < 0.2,
            "A(f) within 20 % of the no-damper value",
        ),
        Claim(
            "12",
            "SFD on A: largest line still 2f_i+f",
            _quote("fig12.top"),
            str(top),
            top == "2f_i+f",
            "the same label is the largest fault line",
        ),
    ]


@register("fig13_sfd_A_150", _one("A", 150.0))
def fig13(runner: Runner):
    return _spectrum(
        runner.run("A", 150.0), 150.0, "Fig. 13 - SFD on healthy bearing A, 150 rad/s"
    ), []


@register("fig14_sfd_B_100", _pair("B", 100.0))
def fig14(runner: Runner):
    run, ref = runner.run("B", 100.0), runner.run("none", 100.0)
    fig = _spectrum(run, 100.0, "Fig. 14 - SFD on faulty bearing B, 100 rad/s")
    f_b, f_0 = amplitude(run, "f", 100.0), amplitude(ref, "f", 100.0)
    top = top_fault_line(run, 100.0)[0]
    return fig, [
        *(_line_falls("14", "B", 100.0, lab, run, ref) for lab in ("2f_i+f", "2f_i", "2f_i+2f")),
        Claim(
            "14",
            "SFD on B: fundamental falls",
            _quote("fig14.fundamental"),
            f"{f_0:.3g} -> {f_b:.3g} m",
            f_b < f_0,
            "A(f) with the damper < without",
        ),
        Claim(
            "14",
            "SFD on B: dominant line shifts to 2f_i",
            _quote("fig14.top"),
            str(top),
            top == "2f_i",
            "the same label is the largest fault line",
        ),
    ]


@register("fig15_sfd_B_150", _pair("B", 150.0))
def fig15(runner: Runner):
    run, ref = runner.run("B", 150.0), runner.run("none", 150.0)
    fig = _spectrum(run, 150.0, "Fig. 15 - SFD on faulty bearing B, 150 rad/s")
    a_top, fund = top_fault_line(run, 150.0)[1], amplitude(run, "f", 150.0)
    return fig, [
        *(_line_falls("15", "B", 150.0, lab, run, ref) for lab in ("f_i+f", "f_i")),
        Claim(
            "15",
            "SFD on B, 150 rad/s: fault lines below the fundamental",
            _quote("fig15.below_fundamental"),
            f"{a_top:.3g} vs {fund:.3g} m",
            a_top < fund,
            "largest fault line < A(f)",
        ),
    ]


# ----------------------------------------------------------------------------- Figs. 16-19


def _time_frequency(runner: Runner, panels, title, figsize):
    """Panels [(location, speed, width, panel title)]; returns the figure and, per panel, the
    frequency (in multiples of f) where the mean energy above 1.5 f is largest."""
    fig, axes = plots.new_figure(1, len(panels), figsize=figsize, squeeze=False)
    peak_orders = []
    for ax, (loc, w, width, panel) in zip(axes[0], panels, strict=True):
        res = runner.run(loc, w, width).result
        fr = A.fault_frequencies(BEARING, w)
        tf = A.stft(
            np.asarray(res.channels[CHANNEL]),
            res.sample_rate,
            window_seconds=min(0.1, 0.5 * res.protocol.record_seconds),
        )
        plots.plot_time_frequency(tf, ax=ax, f_max=20 * fr["f"], shaft_hz=fr["f"], title=panel)
        sel = tf.freqs > 1.5 * fr["f"]
        energy = (tf.amplitude[:, sel] ** 2).mean(axis=0)
        peak_orders.append(tf.freqs[sel][int(np.argmax(energy))] / fr["f"])
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig, peak_orders


def _tf_cases(location):
    return lambda quick: [Case(location, w, 1e-3) for w in TF_SPEEDS]


def _speed_maps(runner: Runner, number: str, location: str):
    """Figs. 16, 18, 19: the time-frequency maps of one layout at :data:`TF_SPEEDS`."""
    panels = [(location, w, 1e-3, f"SFD {location}, {w:g} rad/s") for w in TF_SPEEDS]
    return _time_frequency(
        runner, panels, f"Fig. {number} - time-frequency maps, L = 1 mm", (15, 4)
    )


@register("fig16_time_frequency_none", _tf_cases("none"), dpi=100)
def fig16(runner: Runner):
    fig, orders = _speed_maps(runner, "16", "none")
    tests = ((8.0, 12.0), (5.0, 10.0), (4.0, 6.0))
    claims = []
    for w, o, (lo, hi) in zip(TF_SPEEDS, orders, tests, strict=True):
        claims.append(
            Claim(
                "16",
                f"{w:g} rad/s: energy (above 1.5 f) concentrates",
                _quote(f"fig16.energy_{w:g}"),
                f"{o:.1f}x f",
                lo <= o <= hi,
                f"frequency of the largest mean STFT energy above 1.5 f within {lo:g}-{hi:g} x f",
            )
        )
    return fig, claims


@register(
    "fig17_time_frequency_width", lambda quick: [Case("none", 100.0, w) for w in WIDTHS], dpi=90
)
def fig17(runner: Runner):
    fig, _ = _time_frequency(
        runner,
        [("none", 100.0, w, f"L = {w * 1e3:g} mm, 100 rad/s") for w in WIDTHS],
        "Fig. 17 - time-frequency maps over defect width",
        (22, 4),
    )
    return fig, []


@register("fig18_time_frequency_A", _tf_cases("A"), dpi=100)
def fig18(runner: Runner):
    return _speed_maps(runner, "18", "A")[0], []


@register("fig19_time_frequency_B", _tf_cases("B"), dpi=100)
def fig19(runner: Runner):
    return _speed_maps(runner, "19", "B")[0], []


# ----------------------------------------------------------------------------- Conclusion 3


@register("conclusion3", lambda quick: [Case(loc, 100.0, 1e-3) for loc in ("none", "A", "B")])
def conclusion3(runner: Runner):
    rms = {loc: fault_band_rms(runner.run(loc, 100.0), 100.0) for loc in ("none", "A", "B")}
    holds = rms["B"] < 0.5 * rms["none"] and rms["A"] < rms["none"] and rms["B"] < rms["A"]
    return None, [
        Claim(
            "concl. 3",
            "fault-band vibration: slight decrease with SFD on A, large on B",
            _quote("conclusion3"),
            f"none {rms['none']:.3g}, A {rms['A']:.3g}, B {rms['B']:.3g} m",
            holds,
            "fault-band RMS (above 2.5 f) at 100 rad/s: B < 0.5 none, A < none, B < A",
        )
    ]
