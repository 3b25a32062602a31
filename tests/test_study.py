"""`jaxrotor.study.reproduce(quick=True)`: every figure of the paper's study, a report row per
statement with its test, selected rows recomputed independently, the case plan derived from the
figures."""

import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import jaxrotor
from jaxrotor import study
from jaxrotor.gradients.sensitivity import line_amplitude
from jaxrotor.lines import analysis

FIGURES = [
    "fig05_healthy_spectrum.png",
    "fig06_multiple_solutions.png",
    "fig07_waterfall_speed.png",
    "fig08_spectrum_100.png",
    "fig09_spectrum_150.png",
    "fig10_waterfall_width_100.png",
    "fig11_waterfall_width_150.png",
    "fig12_sfd_A_100.png",
    "fig13_sfd_A_150.png",
    "fig14_sfd_B_100.png",
    "fig15_sfd_B_150.png",
    "fig16_time_frequency_none.png",
    "fig17_time_frequency_width.png",
    "fig18_time_frequency_A.png",
    "fig19_time_frequency_B.png",
]

# the paper's numbers, quoted as printed (its Sec. 3)
PAPER_QUOTES = [
    "4.5e - 7 m",
    "1.01e - 6 m",
    "8.1 × 10^-7 m",
    "2.2 × 10^-7 m",
    "7.9e - 7 m",
    "3.87e - 7 m to 1.381e - 6 m",
    "3.67e - 7 m",
    "1.569e - 6 m",
    "6.7 × 10^-7 m",
    "4.8 × 10^-7 m",
    "5.3 × 10^-7 m",
    "6.6 × 10^-7 m",
    "1.52 × 10^-7 m",
    "1.9 × 10^-7 m",
    "6.5 × 10^-8 m",
    "1.5 × 10^-7 m",
    "1.04 × 10^-6 m",
    "1.02 × 10^-7 m",
    "2.01 × 10^-7 m",
    "(1480, 1550) rad/s",
    "10x fundamental",
    "5x fundamental",
]


@pytest.fixture(scope="module")
def quick_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    study.reproduce(out, quick=True)
    rows = json.loads((out / "report.json").read_text())
    return out, rows


def _row(rows, figure, claim):
    (row,) = [r for r in rows if r["figure"] == figure and r["claim"] == claim]
    return row


def _numbers(text):
    return [float(x) for x in re.findall(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?", text)]


def test_reproduce_quick_writes_every_figure_and_the_report(quick_study, capsys):
    out, rows = quick_study
    for name in FIGURES:
        assert (out / name).stat().st_size > 10_000, name
    assert {f.name + ".png" for f in study.FIGURES if f.name.startswith("fig")} == set(FIGURES)
    report = (out / "report.md").read_text()
    for quote in PAPER_QUOTES:
        assert quote in report, quote
    assert "run outside that plan: 0." in report, "the figures must list every case they read"
    assert len(rows) == 44 and all(isinstance(r["holds"], bool) and r["test"] for r in rows)
    # every row that does not hold has a computed cause; the computed sections are there
    for r in rows:
        assert (r["cause"] is None) == r["holds"], r
        if not r["holds"]:
            assert "Hz" in r["cause"] or "rad/s" in r["cause"], r
    for heading in (
        "## Why each row that does not hold does not (computed)",
        "## Modal analysis of the study's machine",
        "## The paper against its own equations",
        "## Sensitivity to the values the paper does not give",
    ):
        assert heading in report
    assert (out / "campbell.png").stat().st_size > 10_000
    # amplitude tests state their tolerance
    assert all("+-30 %" in r["test"] for r in rows if r["test"].startswith("amplitude within"))
    assert {r["figure"] for r in rows} >= {
        "5",
        "6",
        "7",
        "8",
        "9",
        "10",
        "11",
        "12",
        "14",
        "15",
        "16",
        "concl. 3",
    }
    held = sum(r["holds"] and r["decided"] for r in rows)
    assert f"{held} of {len(rows)} statements hold, " in report
    assert all(r["verdict"] in ("holds", "fails", "undecided") for r in rows)
    # an amplitude row states its uncertainty
    assert all(" +- " in r["simulated"] for r in rows if r["test"].startswith("amplitude within"))


def _long_run(location, speed):
    """The study's case simulated here on its own, with the settled transient and a 4 s record
    (25 bins of 1/T between the 1x line and its nearest lattice neighbour at 100 rad/s)."""
    p = jaxrotor.paper_parameters(sfd_location=location)
    transient = jaxrotor.linear.settling.settled_transient(p, speed).seconds
    return jaxrotor.simulate(p, speed, transient_seconds=transient, record_seconds=4.0)


def _fundamental(res, speed):
    """1x amplitude [m] by projection at the exact shaft frequency (not the study's fit)."""
    t = np.asarray(res.absolute_time)
    return float(line_amplitude(np.asarray(res.channels["disk_y"]), t, speed / (2 * np.pi)))


def test_selected_rows_match_an_independent_computation(quick_study):
    """The study's 1x amplitudes (lattice fits of 0.25 s records) against a projection on a 16x
    longer record, within 3 of the stated standard errors (and 1e-3 for the projection)."""
    _, rows = quick_study
    f_none = _fundamental(_long_run("none", 100.0), 100.0)
    f_a = _fundamental(_long_run("A", 100.0), 100.0)
    row = _row(rows, "8", "fundamental at 100 rad/s")
    value, error = _numbers(row["simulated"])[:2]
    assert abs(value - f_none) <= 3 * error + 1e-3 * f_none, (value, error, f_none)
    assert row["holds"] == (abs(value / 2.2e-7 - 1) <= 0.3)
    assert "2.2 × 10^-7 m" in row["paper"]
    row = _row(rows, "12", "SFD on A: fundamental unchanged")
    a_value, a_error, none_value, none_error = _numbers(row["simulated"])[:4]
    assert abs(a_value - f_a) <= 3 * a_error + 1e-3 * f_a
    assert abs(none_value - f_none) <= 3 * none_error + 1e-3 * f_none
    assert row["holds"] == (abs(a_value / none_value - 1) <= 0.1)
    # a healthy bearing excites its varying-compliance frequency N f_cage and harmonics
    row = _row(rows, "5", "healthy bearing shows the VC frequency and its harmonics")
    assert row["holds"] and "Nf_cage" in row["simulated"]
    # the largest-line rows name a label of the line grammar, or None
    for r in rows:
        if r["test"] == "the same label is the largest fault line":
            label = r["simulated"].split(",")[0]
            assert label == "None" or analysis.parse_line(label).n > 0, r


def test_the_case_plan_is_derived_from_the_figures():
    for quick in (True, False):
        cases = study.study_cases(quick)
        assert len(cases) == len(set(cases))
        assert set(cases) == {c for f in study.FIGURES for c in f.cases(quick)}
    assert len(study.study_cases(True)) == 20 and len(study.study_cases(False)) == 24
    assert [t.name for t in study.study_tasks(True)] == ["fig6-rig", "fig6-attractors"]
    # every paper value a claim quotes is in the table, quoted in full
    assert all(v.quote and v.section for v in study.PAPER.values())


PARALLEL = r"""
import jax, numpy as np
import jaxrotor
jaxrotor.runtime.setup()
from jaxrotor.study import parallel_map
assert len(jax.devices()) == 2, jax.devices()
p = jaxrotor.paper_parameters(sfd_location="B")
def run(speed):
    res = jaxrotor.simulate(p, speed, transient_seconds=0.002, record_seconds=0.003)
    placed = jax.numpy.zeros(1)  # lands on the default device of this thread
    return np.asarray(res.channels["disk_y"]), list(placed.devices())[0].id
speeds = [90.0, 100.0, 110.0, 120.0]
both = parallel_map(run, speeds, jax.devices())
one = [run(w) for w in speeds]
diff = max(float(np.max(np.abs(a - b))) for (a, _), (b, _) in zip(both, one, strict=True))
print(sorted({d for _, d in both}), diff)
"""


def test_parallel_map_uses_every_device_and_changes_nothing():
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=2")
    proc = subprocess.run(
        [sys.executable, "-c", PARALLEL], capture_output=True, text=True, env=env, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    devices, diff = proc.stdout.strip().splitlines()[-1].rsplit(" ", 1)
    assert devices == "[0, 1]"
    assert float(diff) < 1e-18  # the same program on the same CPU: equal to rounding at most


def test_on_a_cpu_the_runners_threads_share_the_first_device():
    from types import SimpleNamespace

    from jaxrotor.study.runner import run_lanes

    cpu = [SimpleNamespace(platform="cpu", id=i) for i in range(3)]
    assert [d.id for d in run_lanes(cpu)] == [0, 0, 0]  # one trace and compilation per program
    gpu = [SimpleNamespace(platform="gpu", id=i) for i in range(2)]
    assert [d.id for d in run_lanes(gpu)] == [0, 1]  # an accelerator keeps its own thread
    runner = study.Runner(True, lambda s: None, devices=cpu[:2])
    assert len(runner.lanes) == 2 and {d.id for d in runner.lanes} == {0}


def test_the_sensitivity_table_quotes_each_amplitude_with_its_uncertainty():
    from jaxrotor.study import causes
    from jaxrotor.study.figures import Measured

    def result(top, decided, line=(2e-8, 1e-9)):
        return {
            "top": top,
            "top_amplitude": Measured(3e-7, 5e-9),
            "top_decided": decided,
            "f": Measured(1e-7, 1e-9),
            "2f_i+f": Measured(*line),
            "disk_y_mode_hz": 227.6,
        }

    jobs = [(None, "none", 100.0, False), (None, "none", 150.0, False), (None, "B", 100.0, False)]
    results = [result("2f_i+f", False), result("2f_i", True), result("3f_i", True, (5e-9, 5e-10))]
    text, _ = causes.sensitivity_table(jobs, results)
    default = next(row for row in text.splitlines() if row.startswith("| default"))
    assert "| 2f_i+f (undecided), 3e-07 ± 5e-09 | 1e-07 ± 1e-09 | 2f_i |" in default
    # B / none at 2f_i+f: 5e-9 / 2e-8 = 0.25, relative errors 0.1 and 0.05 in quadrature
    assert default.endswith("| 0.25 ± 0.028 |"), default
    assert "the paper's largest line: default (none, 100 rad/s), undecided." in text
