"""The study's report: one row per claim, as Markdown (``report.md``) and JSON (``report.json``)."""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

from jaxrotor.files import write_json, write_text
from jaxrotor.study.figures import SIGMAS, Claim
from jaxrotor.study.runner import CHANNEL, SENSITIVITY_PROTOCOL, Runner

PROTOCOLS = {
    "quick": "QUICK, structure only (the settled transient, records >= 0.25 s)",
    "settled": "dt = 1e-5 s from the static equilibrium; the settled transient (the slowest "
    "linear mode decayed by 1e-6: 0.09-0.2 s here); records of 90 shaft periods, which resolve "
    "the defect's lattice of lines",
    "paper": "the paper's: dt = 1e-5 s, 500 transient periods, records >= 1 s",
}


def _protocol(quick: bool, runner: Runner) -> str:
    return PROTOCOLS["quick" if quick else runner.transient]


CAUSES = [
    "Values the paper does not give are assumed, not fitted: the number of balls (8), the bearing "
    "clearance (5 µm), the unbalance (20 µm), the damper journal mass (0.5 kg), the groove "
    "curvatures (0.52) and the measured channel (the disk's vertical displacement). None was "
    "tuned to the paper's numbers; the sensitivity section shows what each would change.",
    "The paper's rectangular defect window is used; its load jumps make fixed-step RK4 "
    "first-order accurate at the edges, so small lines carry errors of order 1e-5 relative "
    "(docs/model.md).",
    "Eq. 18 shares the static load between the bearings by path stiffness, so the damper side "
    "carries less weight than a half-and-half split would give.",
]


class Sections(NamedTuple):
    """The report's computed sections beside the paper's cases (timed apart)."""

    modal_table: str
    mirror: str
    sensitivity: str
    seconds: float  # wall time of these sections [s]


def _verdict(c: Claim) -> str:
    said = "yes" if c.holds else "no"
    return said if c.decided else f"undecided ({said} at the estimate)"


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def report_markdown(
    claims: list[Claim], quick: bool, runner: Runner, sections: Sections, causes: dict
) -> str:
    transient, record = SENSITIVITY_PROTOCOL[quick]
    lines = [
        "# jaxrotor: the paper's Section 3, reproduced",
        "",
        f"Protocol: {_protocol(quick, runner)}; signal `{CHANNEL}` (disk, vertical); each line's "
        "amplitude and one-sigma uncertainty from the least-squares fit of the defect's lattice "
        "of lines (`jaxrotor.lines.lattice`); default parameters of `jaxrotor.paper_parameters()` "
        "(values the paper does not give are assumed, see README). The paper's words are quoted "
        "as printed. A verdict that flips within "
        f"{SIGMAS:g} standard errors of the amplitudes it reads is **undecided**.",
        "",
        "| # | Fig. | claim | paper | simulated | test | holds |",
        "|---|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {i} | {c.figure} | {_cell(c.claim)} | {_cell(c.paper)} | {_cell(c.simulated)} | "
        f"{_cell(c.test)} | {_verdict(c)} |"
        for i, c in enumerate(claims, 1)
    ]
    held = sum(c.holds and c.decided for c in claims)
    undecided = [i for i, c in enumerate(claims, 1) if not c.decided]
    lines += [
        "",
        f"{held} of {len(claims)} statements hold, {len(claims) - held - len(undecided)} do not"
        + (
            f", and {len(undecided)} are undecided within the uncertainty (rows "
            f"{', '.join(map(str, undecided))}): the estimate says "
            f"{sum(claims[i - 1].holds for i in undecided)} of them hold."
            if undecided
            else "; none is undecided within the uncertainty."
        ),
        "",
        "## Why each row that does not hold does not (computed)",
        "",
        "From the linear model of each case (docs/model.md §6): the mode nearest each line and "
        "the receptance |H_B->disk_y| from a vertical force at bearing B (where the defect acts) "
        "to the measured channel. A fault line's amplitude is about the defect's force times "
        "that receptance, so the line nearest a lightly damped disk mode wins.",
        "",
    ]
    lines += [f"- row {i}: {causes[i]}" for i, c in enumerate(claims, 1) if not c.holds]
    lines += [
        "",
        "## Modal analysis of the study's machine",
        "",
        "Healthy machine linearised about its static equilibrium at each speed (`jaxrotor "
        "modes`); Campbell diagrams with the fault lines in `campbell.png`.",
        "",
        sections.modal_table,
        "",
        "## The paper against its own equations",
        "",
        sections.mirror,
        "",
        "## Sensitivity to the values the paper does not give",
        "",
        f"One change at a time from the defaults, each case a {transient:g} s transient from the "
        f"static equilibrium and a {record:g} s record (structure, not the paper's protocol); the "
        "disk_y mode from the linear model.",
        "",
        sections.sensitivity,
        "",
        f"These sections took {sections.seconds:.0f} s beside the paper's cases.",
        "",
        "## Other differences",
        "",
    ]
    lines += [f"- {cause}" for cause in CAUSES]
    lines += [
        "",
        f"Cases run {len(runner.lanes)} at a time; run outside that plan: "
        f"{len(runner.outside_plan)}. Wall time {runner.elapsed:.0f} s.",
        "",
        "Runs (transient and record [s]): "
        + ", ".join(
            f"{c.location}/{c.speed:g} rad/s/L={c.width * 1e3:g} mm "
            f"({r.result.protocol.transient_seconds:.3g}, {r.result.protocol.record_seconds:.3g})"
            for c, r in runner.runs.items()
        ),
        "",
    ]
    return "\n".join(lines)


def write_report(
    out: Path, claims: list[Claim], quick: bool, runner: Runner, sections: Sections, causes: dict
) -> Path:
    """Write ``report.md`` and ``report.json`` into ``out``; returns the path of ``report.md``."""
    path = write_text(
        Path(out) / "report.md", report_markdown(claims, quick, runner, sections, causes)
    )
    write_json(
        Path(out) / "report.json",
        [
            {
                "figure": c.figure,
                "claim": c.claim,
                "paper": c.paper,
                "simulated": c.simulated,
                "test": c.test,
                "holds": bool(c.holds),
                "decided": bool(c.decided),
                "verdict": c.verdict,
                "cause": causes.get(i),
            }
            for i, c in enumerate(claims, 1)
        ],
    )
    return path
