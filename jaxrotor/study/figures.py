"""The study's figures: one function per figure of the paper, registered with the cases it reads.

Each entry of :data:`FIGURES` names its file, lists the cases it reads (from which the study's
plan is derived) and draws: ``draw(runner) -> (figure or None, claims)``, a
:class:`matplotlib.figure.Figure` (no pyplot) and one :class:`Claim` per quantitative statement of
the paper that the figure tests, each with the test it applies. The paper's words and values come
from :data:`jaxrotor.paper.PAPER`; nothing is tuned to them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from jaxrotor import plots
from jaxrotor.lines import analysis as A
from jaxrotor.model.params import paper_parameters
from jaxrotor.paper import PAPER
from jaxrotor.study.runner import CHANNEL, Case, Run, Runner, Task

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
    # what a cause is computed from (jaxrotor.study.causes): "cases" [(location, speed)],
    # "lines" [labels], "frequencies_hz" [Hz]
    context: dict = {}  # noqa: RUF012  (a NamedTuple default, never mutated)
    # False: the verdict flips within SIGMAS standard errors of the line amplitudes it reads
    decided: bool = True

    @property
    def verdict(self) -> str:
        return "undecided" if not self.decided else ("holds" if self.holds else "fails")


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


TOLERANCE = 0.30  # an amplitude or ratio "holds" within +-30 % of the paper's value
SIGMAS = 2.0  # a verdict that flips within this many standard errors is undecided


class Measured(NamedTuple):
    """A line amplitude [m] and its one-sigma uncertainty [m] (jaxrotor.lines.lattice)."""

    value: float
    error: float


def measured(run: Run, label: str) -> Measured:
    """A line's amplitude and uncertainty from the case's lattice fit (every label the figures
    read is fitted: runner.STUDY_LINES)."""
    e = run.fit.estimate(A.parse_line(label), BEARING.n_balls)
    if e is None:
        raise KeyError(f"line {label!r} is not in the case's lattice fit (add it to STUDY_LINES)")
    return Measured(e.amplitude, e.uncertainty)


def amplitude(run: Run, label: str, speed: float) -> float:
    """Amplitude [m] of a line at its exact frequency, from the case's lattice fit."""
    return measured(run, label).value


def fault_lines(run: Run, speed: float, count: int = 30) -> list[A.Peak]:
    """The labelled fault lines (f_i in the label) among the ``count`` largest peaks, each
    measured at its exact frequency (with its uncertainty), largest first."""
    return [p for p in run.peaks[:count] if p.label and "f_i" in p.label]


def top_fault_line(run: Run, speed: float) -> tuple[str | None, float]:
    """(label, amplitude [m]) of the largest labelled fault line (f_i in its label)."""
    lines = fault_lines(run, speed)
    return (lines[0].label, lines[0].amplitude) if lines else (None, 0.0)


def apart(a: Measured, b: Measured) -> bool:
    """a and b differ by more than SIGMAS combined standard errors (a > b or a < b decided)."""
    return abs(a.value - b.value) > SIGMAS * float(np.hypot(a.error, b.error))


def largest_decided(run: Run, speed: float, label: str | None) -> bool:
    """Whether '``label`` is the largest fault line' is decided: it is apart from the runner-up
    (it is the largest), or the largest is apart from it (it is not)."""
    lines = fault_lines(run, speed)
    if len(lines) < 2:
        return True
    top = Measured(lines[0].amplitude, lines[0].uncertainty or 0.0)
    if label == lines[0].label:
        return apart(top, Measured(lines[1].amplitude, lines[1].uncertainty or 0.0))
    if label is None:
        return True
    return apart(top, measured(run, label))


def ratio(a: Measured, b: Measured) -> Measured:
    r = a.value / b.value
    return Measured(r, abs(r) * float(np.hypot(a.error / a.value, b.error / b.value)))


def within_decided(value: Measured, target: float, tolerance: float = TOLERANCE) -> bool:
    """'within tolerance of target' is the same at value -+ SIGMAS errors."""
    lo, hi = value.value - SIGMAS * value.error, value.value + SIGMAS * value.error
    return (
        within(lo, target, tolerance)
        == within(hi, target, tolerance)
        == within(value.value, target, tolerance)
    )


def within(value: float, target: float, tolerance: float = TOLERANCE) -> bool:
    """|value / target - 1| <= tolerance."""
    return bool(abs(value / target - 1.0) <= tolerance)


def pct(tolerance: float = TOLERANCE) -> str:
    return f"+-{tolerance * 100:.0f} %"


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


def _spectrum(run: Run, speed: float, title: str, healthy: Run | None = None):
    fig, ax = plots.new_figure(figsize=(10, 4.8))
    fr = A.fault_frequencies(BEARING, speed)
    peaks = [p for p in run.peaks if p.frequency <= 14 * fr["f_i"]][:10]
    plots.plot_spectrum(
        run.freqs,
        run.amps,
        peaks,
        ax=ax,
        f_max=14 * fr["f_i"],
        shaft_hz=fr["f"],
        title=title,
        log=True,
        cursors=plots.fault_cursors(BEARING, speed),
        reference=(healthy.freqs, healthy.amps, "healthy bearing (L = 0)") if healthy else None,
        channel=CHANNEL,
    )
    fig.tight_layout()
    return fig


def _one(location: str, speed: float, width: float = 1e-3):
    return lambda quick: [Case(location, speed, width)]


def _context(cases, lines=(), frequencies=()) -> dict:
    return {
        "cases": [(loc, float(w)) for loc, w in cases],
        "lines": [lab for lab in lines if lab],
        "frequencies_hz": [float(f) for f in frequencies],
    }


def _pm(m: Measured) -> str:
    return f"{m.value:.4g} +- {m.error:.2g} m"


def _label_claim(figure, claim, key, run, location, speed) -> Claim:
    """'the largest fault line is <paper's label>'."""
    paper_label = PAPER[key].value if isinstance(PAPER[key].value, str) else PAPER[key].value[0]
    run_label, _ = top_fault_line(run, speed)
    top = measured(run, run_label) if run_label else Measured(0.0, 0.0)
    return Claim(
        figure,
        claim,
        _quote(key),
        f"{run_label}, {_pm(top)}",
        run_label == paper_label,
        "the same label is the largest fault line",
        _context([(location, speed)], [paper_label, run_label]),
        largest_decided(run, speed, paper_label),
    )


def _amplitude_claim(figure, claim, key, run, location, speed, label=None) -> Claim:
    """'<amplitude of label (default: the largest fault line)> within +-30 % of the paper's'."""
    target = PAPER[key].value
    target = target[1] if isinstance(target, tuple) else target
    label = label or top_fault_line(run, speed)[0]
    value = measured(run, label) if label else Measured(0.0, 0.0)
    return Claim(
        figure,
        claim,
        _quote(key),
        _pm(value),
        within(value.value, target),
        f"amplitude within {pct()} of the paper's {target:g} m",
        {**_context([(location, speed)], [label] if label else []), "target_m": target},
        within_decided(value, target),
    )


# ----------------------------------------------------------------------------- Fig. 5


@register("fig05_healthy_spectrum", _one("none", 100.0, 0.0))
def fig05(runner: Runner):
    run = runner.run("none", 100.0, 0.0)
    fig = _spectrum(
        run, 100.0, "Fig. 5 - healthy bearing, 100 rad/s: varying compliance N f_cage and harmonics"
    )
    vc = [p for p in run.peaks[:10] if p.label and "Nf_cage" in p.label]
    return fig, [
        Claim(
            "5",
            "healthy bearing shows the VC frequency and its harmonics",
            _quote("fig5.vc_lines"),
            ", ".join(str(p.label) for p in vc[:3]) or "none",
            len(vc) >= 2,
            "at least 2 of the 10 largest peaks are k Nf_cage lines",
            _context([("none", 100.0)], [p.label for p in vc[:3]]),
        )
    ]


# ----------------------------------------------------------------------------- Fig. 6

FIG6_ATTRACTOR_SPEEDS = (100.0, 150.0)  # [rad/s] the paper rotor, SFD on B, searched for orbits


def fig6_levels(quick: bool) -> np.ndarray:
    """Speed levels [rad/s] of the rig's run-up and run-down."""
    return np.arange(1300.0, 1701.0, 20.0 if quick else 5.0)


def _fig6_rig(quick: bool, log):
    from jaxrotor.runs import jump

    rig = jump.issue_rig()
    levels = fig6_levels(quick)
    log("        Fig. 6 rig: CCO balance and run-up/run-down")
    cco = jump.cco_band(rig, levels)
    machine = jump.rig_machine(rig)  # the same rig, integrated by the one model's equations
    up = jump.stepped_sweep(machine, levels)
    down = jump.stepped_sweep(machine, levels[::-1])
    return cco, up, down, jump.time_band(up, down)


def _fig6_attractors(quick: bool, log):
    from jaxrotor.runs import jump

    p = paper_parameters(sfd_location="B")
    counts = []
    n_initial = 8 if quick else 16
    for w in FIG6_ATTRACTOR_SPEEDS:
        log(f"        Fig. 6 paper rotor, SFD B, {w:g} rad/s: {n_initial} initial states")
        counts.append(jump.count_attractors(p, w, n_initial=n_initial)[0])
    return counts


def _fig6_tasks(quick: bool, log) -> list[Task]:
    rig_steps = 2 * len(fig6_levels(quick)) * 0.16 / 1e-5 / 20  # a 4-DOF rig: ~20x cheaper
    return [
        Task("fig6-rig", rig_steps, lambda: _fig6_rig(quick, log)),
        Task(  # each speed: 16 starts, jump.count_attractors' 0.3 s transient and 0.05 s record
            "fig6-attractors",
            len(FIG6_ATTRACTOR_SPEEDS) * 16 * 0.35 / 1e-5,
            lambda: _fig6_attractors(quick, log),
        ),
    ]


@register("fig06_multiple_solutions", lambda quick: [], tasks=_fig6_tasks)
def fig06(runner: Runner):
    cco, up, down, band = runner.task("fig6-rig")
    counts = runner.task("fig6-attractors")
    fig, ax = plots.new_figure()
    for w, sols in zip(cco.speeds, cco.solutions, strict=True):
        ax.plot([w] * len(sols), sols, ".", color="0.6", ms=3)
    ax.plot([], [], ".", color="0.6", label="CCO solutions")
    ax.plot(up.speeds, up.eccentricity, "-", color="C3", label="run-up (time integration)")
    ax.plot(down.speeds, down.eccentricity, "--", color="C0", label="run-down")
    lo, hi = PAPER["fig6.band"].value
    ax.axvspan(lo, hi, color="C2", alpha=0.12, label="the paper's band (1480, 1550) rad/s")
    ax.set_xlabel("speed [rad/s]")
    ax.set_ylabel("orbit eccentricity ratio [-]")
    ax.set_ylim(0, 1)
    ax.set_title(
        "Fig. 6 - rigid rotor on the paper's SFD (M = 10 kg, k = 2e6 N/m, u = 0.4 c_s)", fontsize=9
    )
    ax.legend(fontsize=8)
    fig.tight_layout()
    main = cco.bands[0] if cco.bands else None
    band_text = f"({main[0]:.5g}, {main[1]:.5g})" if main else "none"
    time_text = f"({band[0]:.5g}, {band[1]:.5g})" if band else "none"
    rig_holds = bool(main and band and within(main[0], lo, 0.1) and within(main[1], hi, 0.1))
    return fig, [
        Claim(
            "6",
            "co-existing orbits in a speed band (an SFD rotor of the kind the paper cites)",
            _quote("fig6.band") + " (their SFD rotor, parameters not given)",
            f"rig: CCO band {band_text}, run-up/run-down band {time_text} rad/s",
            rig_holds,
            "the rig's CCO band exists and both its edges are within +-10 % of (1480, 1550) "
            "rad/s; the run-up/run-down band confirms it",
            {"rig_band": main, "time_band": band},
        ),
        Claim(
            "6",
            "co-existing orbits of the paper's own rotor (SFD on B)",
            _quote("fig6.band"),
            ", ".join(
                f"{w:g} rad/s: {n} orbit(s)"
                for w, n in zip(FIG6_ATTRACTOR_SPEEDS, counts, strict=True)
            ),
            any(n > 1 for n in counts),
            "more than one distinct orbit from random initial states at some speed",
            _context([("B", w) for w in FIG6_ATTRACTOR_SPEEDS]),
        ),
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
    fig, ax = plots.new_figure(figsize=(10, 5.5))
    plots.plot_waterfall_map(
        wf,
        ax=ax,
        parameter_label=parameter_label,
        max_order=30,
        order_lines=plots.bearing_orders(BEARING),
        title=title + f" ({CHANNEL}; 2-D map, log colour)",
    )
    fig.tight_layout()
    return fig


@register(
    "fig07_waterfall_speed", lambda quick: [Case("none", w, 1e-3) for w in waterfall_speeds(quick)]
)
def fig07(runner: Runner):
    speeds = waterfall_speeds(runner.quick)
    runs = [runner.run("none", w) for w in speeds]
    fig = _waterfall(runs, speeds, speeds, "Fig. 7 - waterfall over speed, L = 1 mm")
    (lab50, _), (lab250, _) = top_fault_line(runs[0], 50.0), top_fault_line(runs[-1], 250.0)
    m50, m250 = measured(runs[0], str(lab50)), measured(runs[-1], str(lab250))
    o50, o250 = label_order(lab50, 50.0), label_order(lab250, 250.0)
    both = _context([("none", 50.0), ("none", 250.0)], [lab50, lab250, "4f_i+f", "f_i"])
    labels_decided = largest_decided(runs[0], 50.0, lab50) and largest_decided(
        runs[-1], 250.0, lab250
    )
    return fig, [
        _label_claim("7", "50 rad/s: largest line 4f_i+f", "fig7.top_50", runs[0], "none", 50.0),
        _amplitude_claim(
            "7", "50 rad/s: the largest line's amplitude", "fig7.top_50", runs[0], "none", 50.0
        ),
        _label_claim("7", "250 rad/s: largest line f_i", "fig7.top_250", runs[-1], "none", 250.0),
        _amplitude_claim(
            "7",
            "250 rad/s: the largest line's amplitude",
            "fig7.top_250",
            runs[-1],
            "none",
            250.0,
        ),
        Claim(
            "7",
            "with speed the largest line moves to lower orders",
            _quote("fig7.order_down"),
            f"{o50:.3g}x f -> {o250:.3g}x f",
            o250 < o50,
            "order of the largest line at 250 rad/s < at 50 rad/s",
            both,
            labels_decided,
        ),
        Claim(
            "7",
            "with speed the largest line grows",
            _quote("fig7.amplitude_up"),
            f"{_pm(m50)} -> {_pm(m250)}",
            m250.value > m50.value,
            "largest line at 250 rad/s > at 50 rad/s",
            both,
            apart(m250, m50),
        ),
    ]


# ----------------------------------------------------------------------------- Figs. 8, 9


@register("fig08_spectrum_100", lambda quick: [Case("none", 100.0, 1e-3), Case("none", 100.0, 0.0)])
def fig08(runner: Runner):
    run = runner.run("none", 100.0)
    fig = _spectrum(
        run, 100.0, "Fig. 8 - L = 1 mm, 100 rad/s, no SFD", healthy=runner.run("none", 100.0, 0.0)
    )
    top, _ = top_fault_line(run, 100.0)
    m_top, fund = measured(run, str(top)), measured(run, "f")
    top_ratio = ratio(m_top, fund)
    claims = [
        _label_claim("8", "100 rad/s: largest line 2f_i+f", "fig8.top", run, "none", 100.0),
        _amplitude_claim(
            "8", "100 rad/s: the largest line's amplitude", "fig8.top", run, "none", 100.0
        ),
        _amplitude_claim(
            "8", "fundamental at 100 rad/s", "fig8.fundamental", run, "none", 100.0, "f"
        ),
        Claim(
            "8",
            "largest fault line ~4x the fundamental",
            _quote("fig8.top_to_fundamental"),
            f"{top_ratio.value:.3g} +- {top_ratio.error:.2g}x",
            within(top_ratio.value, 4.0),
            f"ratio within {pct()} of 4",
            _context([("none", 100.0)], [top, "f"]),
            within_decided(top_ratio, 4.0),
        ),
    ]
    for i, lab in enumerate(PAPER["fig8.above_fundamental"].value):
        a = measured(run, lab)
        factor = 2.0 if i < 2 else 1.0  # "much higher" (2f_i, 2f_i+2f); "also greater"
        claims.append(
            Claim(
                "8",
                f"{lab} above the fundamental",
                _quote("fig8.above_fundamental"),
                _pm(a),
                a.value > factor * fund.value,
                f"A({lab}) > {factor:g} A(f) = {factor * fund.value:.4g} m",
                _context([("none", 100.0)], [lab, "f"]),
                apart(a, Measured(factor * fund.value, factor * fund.error)),
            )
        )
    return fig, claims


@register("fig09_spectrum_150", _one("none", 150.0))
def fig09(runner: Runner):
    run = runner.run("none", 150.0)
    fig = _spectrum(run, 150.0, "Fig. 9 - L = 1 mm, 150 rad/s, no SFD")
    lines = fault_lines(run, 150.0)
    three = [p.label for p in lines[:3]]
    claims = [
        _label_claim("9", "150 rad/s: largest line 2f_i-2f", "fig9.top", run, "none", 150.0),
        _amplitude_claim(
            "9", "150 rad/s: the largest line's amplitude", "fig9.top", run, "none", 150.0
        ),
    ]
    for lab in ("f_i+2f", "2f_i-f"):
        a = measured(run, lab)
        # decided when the line is apart from the third largest (or, being third, the fourth)
        edge = lines[3] if lab in three and len(lines) > 3 else lines[min(2, len(lines) - 1)]
        claims.append(
            Claim(
                "9",
                f"{lab} among the dominant lines",
                _quote("fig9.dominant"),
                f"{_pm(a)}; the 3 largest: {', '.join(map(str, three))}",
                lab in three,
                f"{lab} is one of the 3 largest fault lines",
                _context([("none", 150.0)], [lab, *three]),
                edge.label == lab or apart(a, Measured(edge.amplitude, edge.uncertainty or 0.0)),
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
    amps = [measured(r, label) for r in runs]
    tops_decided = all(largest_decided(r, speed, label) for r in runs)
    key = f"fig{number}"
    lo, hi = PAPER[f"{key}.growth"].value
    ctx = _context([("none", speed)], [label, *dict.fromkeys(t for t in tops if t)])
    return fig, [
        Claim(
            number,
            f"largest line {label} for every width",
            _quote(f"{key}.top"),
            f"{same}/5: " + ", ".join(str(t) for t in tops),
            same == 5,
            "the same label is the largest fault line at each of the 5 widths",
            ctx,
            tops_decided,
        ),
        Claim(
            number,
            f"{label} grows with width (0.5 -> {WIDTHS[end] * 1e3:g} mm)",
            _quote(f"{key}.growth"),
            f"{_pm(amps[0])} -> {_pm(amps[end])}",
            amps[end].value > amps[0].value,
            f"A({label}) at {WIDTHS[end] * 1e3:g} mm > at 0.5 mm",
            ctx,
            apart(amps[end], amps[0]),
        ),
        Claim(
            number,
            f"{label} amplitudes at 0.5 and {WIDTHS[end] * 1e3:g} mm",
            _quote(f"{key}.growth"),
            f"{_pm(amps[0])} and {_pm(amps[end])}",
            within(amps[0].value, lo) and within(amps[end].value, hi),
            f"both within {pct()} of the paper's {lo:g} and {hi:g} m",
            ctx,
            within_decided(amps[0], lo) and within_decided(amps[end], hi),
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
    """'<line> falls from a to b with the damper': it falls, by the paper's ratio +-30 %."""
    a, a0 = measured(run, label), measured(reference, label)
    before, after = PAPER[f"fig{number}.{label}"].value
    r = ratio(a, a0)
    return Claim(
        number,
        f"SFD on {side}, {speed:g} rad/s: {label} falls by the paper's ratio",
        _quote(f"fig{number}.{label}"),
        f"{_pm(a0)} -> {_pm(a)} (ratio {r.value:.3g} +- {r.error:.2g}; paper {after / before:.3g})",
        a.value < a0.value and within(r.value, after / before),
        f"A({label}) with the damper < without, and the ratio within {pct()} of the paper's",
        _context([(side, speed), ("none", speed)], [label]),
        apart(a, a0) and within_decided(r, after / before),
    )


def _pair(location, speed):
    return lambda quick: [Case(location, speed, 1e-3), Case("none", speed, 1e-3)]


@register("fig12_sfd_A_100", _pair("A", 100.0))
def fig12(runner: Runner):
    run, ref = runner.run("A", 100.0), runner.run("none", 100.0)
    fig = _spectrum(run, 100.0, "Fig. 12 - SFD on healthy bearing A, 100 rad/s")
    f_a, f_0 = measured(run, "f"), measured(ref, "f")
    return fig, [
        *(_line_falls("12", "A", 100.0, lab, run, ref) for lab in ("2f_i+f", "2f_i", "2f_i+2f")),
        Claim(
            "12",
            "SFD on A: fundamental unchanged",
            _quote("fig12.fundamental"),
            f"{_pm(f_a)} (none: {_pm(f_0)})",
            within(f_a.value, f_0.value, 0.1),
            "A(f) within +-10 % of the no-damper value",
            _context([("A", 100.0), ("none", 100.0)], ["f"]),
            within_decided(ratio(f_a, f_0), 1.0, 0.1),
        ),
        _label_claim("12", "SFD on A: largest line still 2f_i+f", "fig12.top", run, "A", 100.0),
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
    f_b, f_0 = measured(run, "f"), measured(ref, "f")
    before, after = PAPER["fig14.fundamental"].value
    r = ratio(f_b, f_0)
    return fig, [
        *(_line_falls("14", "B", 100.0, lab, run, ref) for lab in ("2f_i+f", "2f_i", "2f_i+2f")),
        Claim(
            "14",
            "SFD on B: fundamental falls by the paper's ratio",
            _quote("fig14.fundamental"),
            f"{_pm(f_0)} -> {_pm(f_b)} (ratio {r.value:.3g}; paper {after / before:.3g})",
            f_b.value < f_0.value and within(r.value, after / before),
            f"A(f) with the damper < without, and the ratio within {pct()} of the paper's",
            _context([("B", 100.0), ("none", 100.0)], ["f"]),
            apart(f_b, f_0) and within_decided(r, after / before),
        ),
        _label_claim("14", "SFD on B: dominant line shifts to 2f_i", "fig14.top", run, "B", 100.0),
    ]


@register("fig15_sfd_B_150", _pair("B", 150.0))
def fig15(runner: Runner):
    run, ref = runner.run("B", 150.0), runner.run("none", 150.0)
    fig = _spectrum(run, 150.0, "Fig. 15 - SFD on faulty bearing B, 150 rad/s")
    top, _ = top_fault_line(run, 150.0)
    m_top, fund = measured(run, str(top)), measured(run, "f")
    return fig, [
        *(_line_falls("15", "B", 150.0, lab, run, ref) for lab in ("f_i+f", "f_i")),
        Claim(
            "15",
            "SFD on B, 150 rad/s: fault lines below the fundamental",
            _quote("fig15.below_fundamental"),
            f"{top} {_pm(m_top)} vs f {_pm(fund)}",
            m_top.value < fund.value,
            "largest fault line < A(f)",
            _context([("B", 150.0)], [top, "f"]),
            apart(m_top, fund),
        ),
    ]


# ----------------------------------------------------------------------------- Figs. 16-19


def _time_frequency(runner: Runner, panels, title, figsize):
    """Panels [(location, speed, width, panel title)]; returns the figure and, per panel, the
    frequency (in multiples of f) where the mean energy above 1.5 f is largest."""
    fig, axes = plots.new_figure(1, len(panels), figsize=figsize, squeeze=False)
    peak_orders, maps = [], []
    for loc, w, width, _ in panels:
        res = runner.run(loc, w, width).result
        maps.append(
            A.stft(
                np.asarray(res.channels[CHANNEL]),
                res.sample_rate,
                window_seconds=min(0.1, 0.5 * res.protocol.record_seconds),
            )
        )
    top = max(float(np.max(tf.amplitude)) for tf in maps)  # one colour scale for every panel
    for ax, (_, w, _, panel), tf in zip(axes[0], panels, maps, strict=True):
        fr = A.fault_frequencies(BEARING, w)
        plots.plot_time_frequency(
            tf, ax=ax, f_max=20 * fr["f"], shaft_hz=fr["f"], title=panel, vmax=top, log=True
        )
        sel = tf.freqs > 1.5 * fr["f"]
        energy = (tf.amplitude[:, sel] ** 2).mean(axis=0)
        peak_orders.append(tf.freqs[sel][int(np.argmax(energy))] / fr["f"])
    fig.suptitle(title + f" ({CHANNEL}; one colour scale)", fontsize=10)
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
                _context([("none", w)], frequencies=[o * w / (2 * np.pi)]),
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
            _context([(loc, 100.0) for loc in ("none", "A", "B")]),
        )
    ]
