"""The study's report: one row per claim, as Markdown (``report.md``) and JSON (``report.json``)."""

from __future__ import annotations

from pathlib import Path

from ..files import write_json, write_text
from .figures import Claim
from .runner import CHANNEL, Runner

PROTOCOLS = {
    True: "QUICK (transient 0.2 s from the static equilibrium, records >= 0.25 s)",
    False: "paper (dt = 1e-5 s, 500 transient periods, records >= 1 s)",
}

CAUSES = [
    "Absolute amplitudes and which n f_i ± m f line is largest depend on values the paper does "
    "not give: the number of balls (8 assumed), the bearing clearance (5 um), the unbalance "
    "(20 um), the damper journal mass (0.5 kg) and the measured channel. None was tuned to the "
    "paper's numbers; a 'no' in the table is reported as computed.",
    "The paper's rectangular defect window is used (as in the paper); its load jumps make "
    "fixed-step RK4 first-order accurate at the edges, so small lines carry errors of order "
    "1e-5 relative (docs/model.md).",
    "Fig. 6 of the paper is Zhu et al.'s SFD rotor, whose parameters are not given; here the "
    "damper-on-B rotor with a centred spring and a 100 um unbalance is run up and down.",
    "Eq. 18 shares the static load between the bearings by path stiffness, so the damper side "
    "carries less weight than a half-and-half split would give.",
]


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def report_markdown(claims: list[Claim], quick: bool, runner: Runner) -> str:
    lines = [
        "# jaxrotor: the paper's Section 3, reproduced",
        "",
        f"Protocol: {PROTOCOLS[quick]}; signal `{CHANNEL}` (disk, vertical), Hann-windowed "
        "amplitude spectra; default parameters of `jaxrotor.paper_parameters()` (values the paper "
        "does not give are assumed, see README). The paper's words are quoted as printed.",
        "",
        "| Fig. | claim | paper | simulated | test | holds |",
        "|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {c.figure} | {_cell(c.claim)} | {_cell(c.paper)} | {_cell(c.simulated)} | "
        f"{_cell(c.test)} | {'yes' if c.holds else 'no'} |"
        for c in claims
    ]
    held = sum(c.holds for c in claims)
    lines += [
        "",
        f"{held} of {len(claims)} statements hold.",
        "",
        "## Where the simulation and the paper differ, and why",
        "",
    ]
    lines += [f"- {cause}" for cause in CAUSES]
    lines += [
        "",
        f"Cases run concurrently on {len(runner.devices)} device(s); run outside that plan: "
        f"{len(runner.outside_plan)}. Wall time {runner.elapsed:.0f} s.",
        "",
        "Runs: "
        + ", ".join(f"{c.location}/{c.speed:g} rad/s/L={c.width * 1e3:g} mm" for c in runner.runs),
        "",
    ]
    return "\n".join(lines)


def write_report(out: Path, claims: list[Claim], quick: bool, runner: Runner) -> Path:
    """Write ``report.md`` and ``report.json`` into ``out``; returns the path of ``report.md``."""
    path = write_text(Path(out) / "report.md", report_markdown(claims, quick, runner))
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
            }
            for c in claims
        ],
    )
    return path
