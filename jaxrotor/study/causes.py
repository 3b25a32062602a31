"""Computed causes for the report: the linear model behind every row that does not hold, the modal
tables, the paper against its own equations, and the sensitivity of the quoted numbers to the
values the paper does not give.

A fault line's amplitude in the measured channel is, to first order, the defect's force at
bearing B times the receptance from B to the channel at the line's frequency. So the row's cause
is computed from :mod:`jaxrotor.linear.modal`: the modes of the layout at that speed, the mode
nearest each line, and |H(disk_y <- F_y at station B)|. Nothing here changes a parameter to make a
row hold; the sensitivity section only shows what each unknown would do.
"""

from __future__ import annotations

import time
from functools import partial
from typing import Any, NamedTuple

import numpy as np

from jaxrotor.linear import modal
from jaxrotor.lines import analysis as A
from jaxrotor.lines import lattice
from jaxrotor.model import eigen
from jaxrotor.model.params import paper_parameters, replace
from jaxrotor.runs.simulate import simulate
from jaxrotor.study.figures import BEARING, SIGMAS, Claim, Measured, apart, ratio
from jaxrotor.study.runner import CHANNEL, SENSITIVITY_PROTOCOL, Task, layout_system, parallel_map

STUDY_SPEEDS = (50.0, 100.0, 150.0, 200.0, 250.0)  # [rad/s] the speeds the paper's figures use
SOURCE = "station_b_y"  # the defect's force enters at bearing B's station, mostly vertically


def system(location: str, speed: float) -> tuple[eigen.LinearSystem, eigen.Modes]:
    """The study's machine (default parameters, ``location`` damper) linearised at ``speed``."""
    return layout_system(location, speed)


def receptance_from_b(location: str, speed: float, frequency_hz: float) -> float:
    """|H(disk_y <- F_y at station B)| [m/N] at ``frequency_hz``."""
    lin, _ = system(location, speed)
    names = lin.coordinates
    h = modal.receptance(lin, frequency_hz)
    return float(abs(h[names.index(CHANNEL), names.index(SOURCE)]))


def linear_fundamental(location: str, speed: float) -> float:
    """The linear model's 1x amplitude [m] of the disk's vertical displacement."""
    lin, _ = system(location, speed)
    u = modal.unbalance_response(lin, paper_parameters(sfd_location=location))
    return float(abs(u[lin.coordinates.index(CHANNEL)]))


def nearest_mode_text(location: str, speed: float, frequency_hz: float) -> str:
    _, found = system(location, speed)
    j = modal.closest_mode(found, frequency_hz)
    return (
        f"{frequency_hz - found.frequency_hz[j]:+.1f} Hz from the {found.dominant[j]} mode at "
        f"{found.frequency_hz[j]:.1f} Hz (zeta {found.damping_ratio[j]:.3f})"
    )


def line_text(location: str, speed: float, label: str) -> str:
    f = float(A.line_frequency(label, BEARING, speed))
    if label == "f":
        return (
            f"f = {f:.2f} Hz: the linear unbalance response is "
            f"{linear_fundamental(location, speed):.3g} m (it scales with the assumed unbalance "
            "e = 20 µm)"
        )
    return (
        f"{label} = {f:.2f} Hz, {nearest_mode_text(location, speed, f)}, |H_B->disk_y| = "
        f"{receptance_from_b(location, speed, f):.3g} m/N"
    )


def cause(claim: Claim) -> str:
    """Why ``claim`` does not hold, computed from its context (the linear model of each case)."""
    ctx: dict[str, Any] = claim.context
    if "rig_band" in ctx:
        band, t_band = ctx["rig_band"], ctx["time_band"]
        if not band:
            return "the rig has no band of three CCO solutions on the speed grid"
        return (
            f"the rig's CCO band is ({band[0]:.5g}, {band[1]:.5g}) rad/s and the time "
            f"integration's {t_band}; the paper's rotor is not given, so the edges are compared "
            "with a textbook rig, not with it"
        )
    parts = []
    lines = list(dict.fromkeys(ctx.get("lines", [])))
    for location, speed in dict.fromkeys(tuple(c) for c in ctx.get("cases", [])):
        texts = [line_text(location, speed, lab) for lab in lines]
        texts += [
            f"{f:.1f} Hz is {nearest_mode_text(location, speed, f)}"
            for f in ctx.get("frequencies_hz", [])
        ]
        if not texts:
            _, found = system(location, speed)
            texts = [
                "modes below 400 Hz: "
                + ", ".join(
                    f"{f:.1f} Hz ({d})"
                    for f, d in zip(found.frequency_hz, found.dominant, strict=True)
                    if f < 400
                )
            ]
        parts.append(f"SFD {location}, {speed:g} rad/s: " + "; ".join(texts))
    defect_lines = [lab for lab in lines if "f_i" in lab]
    if len(defect_lines) >= 2 and ctx.get("cases"):
        location, speed = ctx["cases"][0]
        h = {
            lab: receptance_from_b(location, speed, float(A.line_frequency(lab, BEARING, speed)))
            for lab in defect_lines
        }
        best = max(h, key=lambda lab: h[lab])
        parts.append(
            f"the receptance favours {best} ({h[best] / min(h.values()):.2g}x the least of "
            + ", ".join(defect_lines)
            + ")"
        )
    if "target_m" in ctx and lines == ["f"] and ctx.get("cases"):
        location, speed = ctx["cases"][0]
        e = float(paper_parameters().rotor.unbalance_eccentricity)
        need = e * ctx["target_m"] / linear_fundamental(location, speed)
        parts.append(
            f"the 1x is linear in the unbalance: the paper's {ctx['target_m']:g} m needs "
            f"e = {need * 1e6:.3g} µm in the linear model (20 µm assumed)"
        )
    return ". ".join(parts) if parts else "no context recorded"


# ----------------------------------------------------------------------------- modal tables


def modal_table_markdown(max_hz: float = 1500.0) -> str:
    """The modes of each layout at each study speed: frequency [Hz], dominant coordinate, zeta."""
    rows = [
        "| SFD | speed [rad/s] | modes below "
        f"{max_hz:g} Hz: frequency [Hz] (dominant coordinate, damping ratio) |",
        "|---|---|---|",
    ]
    for location in ("none", "A", "B"):
        for speed in STUDY_SPEEDS:
            _, found = system(location, speed)
            cells = [
                f"{f:.1f} ({d}, {z:.3f})"
                for f, d, z in zip(
                    found.frequency_hz, found.dominant, found.damping_ratio, strict=True
                )
                if f < max_hz
            ]
            rows.append(f"| {location} | {speed:g} | {'; '.join(cells)} |")
    return "\n".join(rows)


LAYOUTS = ("none", "A", "B")
CAMPBELL_SPEEDS = np.linspace(20.0, 300.0, 15)  # [rad/s]


def campbell_diagrams(speeds: Any = None) -> dict:
    """``{layout: modal.Campbell}`` of the three layouts at ``speeds`` [rad/s] (default
    :data:`CAMPBELL_SPEEDS`)."""
    speeds = CAMPBELL_SPEEDS if speeds is None else speeds
    return {loc: modal.campbell(paper_parameters(sfd_location=loc), speeds) for loc in LAYOUTS}


# a task for Runner.start: 45 linearisations, 1.3 s (4.4 s tracing them first) measured, about
# a million RK4 steps of one case
CAMPBELL_TASK = Task("campbell", 1e6, campbell_diagrams)


def campbell_figure(diagrams: dict | None = None):
    """Campbell diagrams of the three layouts (one panel each) with the fault lines, from
    ``diagrams`` (:func:`campbell_diagrams`, computed here if not given)."""
    from jaxrotor import plots

    diagrams = campbell_diagrams() if diagrams is None else diagrams
    fig, axes = plots.new_figure(1, 3, figsize=(18, 5.5))
    for ax, location in zip(axes, LAYOUTS, strict=True):
        title = f"Campbell diagram, SFD {location}"
        plots.plot_campbell(diagrams[location], ax=ax, title=title, f_max=500.0)
    fig.tight_layout()
    return fig, diagrams


def mirror_markdown(fundamentals: dict) -> str:
    """The paper's 1x claims for the damper on A and on B against the linear model, for which the
    two layouts are mirror images (m_A = m_B, one bearing type, the disk at mid-span)."""
    lin_a, lin_b = linear_fundamental("A", 100.0), linear_fundamental("B", 100.0)
    lin_0 = linear_fundamental("none", 100.0)
    _, modes_a = system("A", 100.0)
    _, modes_b = system("B", 100.0)
    same = np.allclose(modes_a.frequency_hz, modes_b.frequency_hz, rtol=1e-9)
    return "\n".join(
        [
            "The paper says the damper on the healthy bearing A leaves the fundamental unchanged "
            "(Fig. 12) while the damper on the faulty bearing B lowers it from 2.2e-7 to 1.5e-7 m "
            "(Fig. 14). Under its own Eq. 18 the two layouts are mirror images: the stations have "
            "the same mass (m_A = m_B = 1 kg), the same bearing and shaft spring, and the "
            "unbalance sits on the disk at mid-span. The 1x response to the unbalance does not "
            "involve the defect, so to first order it cannot tell A from B:",
            "",
            f"- linear model, disk_y at 100 rad/s: no damper {lin_0:.4g} m, damper on A "
            f"{lin_a:.4g} m, damper on B {lin_b:.4g} m (A/B = {lin_a / lin_b:.12f}); the modes of "
            f"the two layouts are {'identical' if same else 'different'};",
            "- nonlinear simulation (the study's runs): "
            + ", ".join(f"{k} {v:.4g} m" for k, v in fundamentals.items())
            + " (A and B differ only through the defect's interaction with the damper side).",
            "",
            "So the paper's pair of 1x statements contradict each other under its equations: a "
            "damper that changes the 1x on one side changes it equally on the other.",
        ]
    )


# ----------------------------------------------------------------------------- sensitivity


class Variant(NamedTuple):
    """One-at-a-time change of an unknown: its name, the parameter path and value."""

    name: str
    path: str
    value: Any


VARIANTS = [
    Variant("N = 7 balls", "bearing.n_balls", 7),
    Variant("N = 9 balls", "bearing.n_balls", 9),
    Variant("bearing clearance 2.5 µm", "bearing.radial_clearance", 2.5e-6),
    Variant("bearing clearance 10 µm", "bearing.radial_clearance", 10.0e-6),
    Variant("unbalance 10 µm", "rotor.unbalance_eccentricity", 10.0e-6),
    Variant("unbalance 40 µm", "rotor.unbalance_eccentricity", 40.0e-6),
    Variant("journal mass 0.25 kg", "damper.journal_mass", 0.25),
    Variant("journal mass 1 kg", "damper.journal_mass", 1.0),
    Variant("groove curvature 0.51", "bearing.inner_groove_curvature", 0.51),
    Variant("groove curvature 0.54", "bearing.inner_groove_curvature", 0.54),
]


def _vary(params, v: Variant | None):
    if v is None:
        return params
    if v.path == "bearing.n_balls":
        import dataclasses

        return dataclasses.replace(
            params, bearing=dataclasses.replace(params.bearing, n_balls=v.value)
        )
    if v.path == "bearing.inner_groove_curvature":  # both grooves
        params = replace(params, "bearing.outer_groove_curvature", v.value)
    return replace(params, v.path, v.value)


def sensitivity_run(job) -> tuple:
    """(params, speed [rad/s], transient [s], record [s]) of one sensitivity job: the record
    whole shaft periods with f_i within 0.05 bin of a bin, at least the protocol's."""
    variant, location, speed, quick = job
    transient, at_least = SENSITIVITY_PROTOCOL[quick]
    p = _vary(paper_parameters(sfd_location=location), variant)
    record, _ = A.bin_aligned_record(speed, p.bearing, at_least)
    return p, speed, transient, record


def _measure(job):
    """(variant, location, speed, quick) -> the quoted quantities of one short run, each line
    amplitude [m] with its one-sigma uncertainty [m] from the run's lattice fit."""
    p, speed, transient, record = sensitivity_run(job)
    res = simulate(p, speed, transient_seconds=transient, record_seconds=record)
    x, t = np.asarray(res.channels[CHANNEL]), np.asarray(res.absolute_time)
    peaks, fit = lattice.fitted_peaks(
        x, t, res.sample_rate, p.bearing, speed, count=30, extra=QUOTED_LINES
    )
    fault = [Measured(pk.amplitude, pk.uncertainty or 0.0) for pk in peaks if _is_fault(pk)]
    labels = [pk.label for pk in peaks if _is_fault(pk)]

    def line(label):  # a quoted line is always fitted (extra=): a missing one is a defect
        e = fit.estimate(A.parse_line(label), p.bearing.n_balls)
        if e is None:
            raise KeyError(f"line {label!r} is not in the run's lattice fit")
        return Measured(e.amplitude, e.uncertainty)

    _, found = modal.system_modes(p, speed)
    disk_y = [f for f, d in zip(found.frequency_hz, found.dominant, strict=True) if d == "disk_y"]
    return {
        "top": labels[0] if labels else None,
        "top_amplitude": fault[0] if fault else Measured(0.0, 0.0),
        # the largest is told from the runner-up by more than SIGMAS combined errors
        "top_decided": len(fault) < 2 or apart(fault[0], fault[1]),
        **{label: line(label) for label in QUOTED_LINES},
        "disk_y_mode_hz": disk_y[0] if disk_y else float("nan"),
    }


def _is_fault(peak) -> bool:
    return bool(peak.label and "f_i" in peak.label)


QUOTED_LINES = ("f", "2f_i+f")  # the lines the table quotes whatever their rank

SENSITIVITY_CASES = (("none", 100.0), ("none", 150.0), ("B", 100.0))


def sensitivity_jobs(quick: bool = False) -> list[tuple]:
    """The sensitivity section's short runs: (variant or None, layout, speed [rad/s], quick)."""
    variants: list[Variant | None] = [None, *VARIANTS]
    return [
        (v, loc, w, quick)
        for v in variants
        for loc, w in SENSITIVITY_CASES
        # N is a static choice (a compilation per layout): its damper case is left out, and the
        # quick study leaves N alone (two compilations for a structure check)
        if not (v is not None and v.path == "bearing.n_balls" and (loc != "none" or quick))
    ]


def sensitivity_tasks(quick: bool = False) -> list[Task]:
    """:func:`sensitivity_jobs` as tasks for :meth:`Runner.start`, named ``sensitivity-<i>``."""
    tasks = []
    for i, job in enumerate(sensitivity_jobs(quick)):
        _, _, transient, record = sensitivity_run(job)
        tasks.append(Task(f"sensitivity-{i}", (transient + record) / 1e-5, partial(_measure, job)))
    return tasks


def sensitivity(devices=None, log=lambda s: None, quick=False) -> tuple[str, dict, float]:
    """Run every variant at the sensitivity cases (a 0.2 s transient, 0.5 s records; ``quick``:
    0.1 s and 0.25 s, as the quick study's cases); returns (Markdown table, raw numbers, wall
    time [s])."""
    start = time.perf_counter()
    jobs = sensitivity_jobs(quick)
    log(f"        sensitivity: {len(jobs)} short runs")
    import jax

    results = parallel_map(_measure, jobs, list(devices or jax.local_devices()))
    table, raw = sensitivity_table(jobs, results)
    return table, raw, time.perf_counter() - start


def _pm(m: Measured) -> str:
    return f"{m.value:.3g} ± {m.error:.2g}"


def _top(r: dict) -> str:
    return f"{r['top']}{'' if r['top_decided'] else ' (undecided)'}"


def sensitivity_table(jobs: list[tuple], results: list[dict]) -> tuple[str, dict]:
    """The section's Markdown table and its raw numbers from the runs of ``jobs``."""
    variants: list[Variant | None] = [None, *VARIANTS]
    table = {
        (j[0].name if j[0] else "default", j[1], j[2]): r
        for j, r in zip(jobs, results, strict=True)
    }
    rows = [
        "| change (one at a time) | disk_y mode, none / B [Hz] | 100 rad/s: largest line, A "
        "[m] | A(f) at 100 [m] | 150 rad/s: largest line | SFD B / none at 2f_i+f, 100 rad/s |",
        "|---|---|---|---|---|---|",
    ]
    for v in variants:
        name = v.name if v else "default"
        n100, n150, b100 = (table.get((name, loc, w)) for loc, w in SENSITIVITY_CASES)
        if n100 is None or n150 is None:  # the quick study's N variants
            rows.append(f"| {name} | not run in the quick study | | | | |")
            continue
        mode_b = f"{b100['disk_y_mode_hz']:.1f}" if b100 else "-"
        b_over = _pm(ratio(b100["2f_i+f"], n100["2f_i+f"])) if b100 else "- (not run)"
        rows.append(
            f"| {name} | {n100['disk_y_mode_hz']:.1f} / {mode_b} | {_top(n100)}, "
            f"{_pm(n100['top_amplitude'])} | {_pm(n100['f'])} | {_top(n150)} | {b_over} |"
        )
    paper_top = {("none", 100.0): "2f_i+f", ("none", 150.0): "2f_i-2f"}
    flips = [
        f"{key[0]} ({key[1]}, {key[2]:g} rad/s){'' if r['top_decided'] else ', undecided'}"
        for case, label in paper_top.items()
        for key, r in table.items()
        if (key[1], key[2]) == case and r["top"] == label
    ]
    rows += [
        "",
        "Each amplitude with its one-sigma uncertainty (the run's lattice fit); a largest line "
        f"marked undecided is within {SIGMAS:g} combined standard errors of the runner-up.",
        "",
        "Paper: largest line 2f_i+f at 100 rad/s and 2f_i-2f at 150 rad/s (no damper); B/none "
        "at 2f_i+f 1.52/8.1 = 0.188. Changes that give the paper's largest line: "
        + (", ".join(flips) if flips else "none")
        + ".",
    ]
    return "\n".join(rows), table


__all__ = [
    "CAMPBELL_TASK",
    "VARIANTS",
    "campbell_diagrams",
    "campbell_figure",
    "cause",
    "linear_fundamental",
    "mirror_markdown",
    "modal_table_markdown",
    "receptance_from_b",
    "sensitivity",
    "sensitivity_jobs",
    "sensitivity_run",
    "sensitivity_table",
    "sensitivity_tasks",
    "system",
]
