"""`jaxrotor reproduce --quick`: every figure of the paper's study and a report row per number."""

import json
import os
import subprocess
import sys

from jaxrotor import cli

FIGURES = ["fig05_healthy_spectrum.png", "fig06_multiple_solutions.png", "fig07_waterfall_speed.png",
           "fig08_spectrum_100.png", "fig09_spectrum_150.png", "fig10_waterfall_width_100.png",
           "fig11_waterfall_width_150.png", "fig12_sfd_A_100.png", "fig13_sfd_A_150.png",
           "fig14_sfd_B_100.png", "fig15_sfd_B_150.png", "fig16_time_frequency_none.png",
           "fig17_time_frequency_width.png", "fig18_time_frequency_A.png",
           "fig19_time_frequency_B.png"]

# every number of the paper's Section 3 (as the report prints it)
PAPER_NUMBERS = ["4.5e-7", "1.01e-6", "8.1e-7", "2.2e-7", "7.9e-7", "3.87e-07", "1.38e-06",
                 "3.67e-07", "1.57e-06", "6.7e-07", "4.8e-07", "5.3e-07", "6.6e-07", "1.52e-07",
                 "1.9e-07", "6.5e-08", "1.5e-7", "1.04e-06", "1.02e-07", "2.01e-07",
                 "1480-1550 rad/s", "10x f", "5x f"]


def test_reproduce_quick_writes_every_figure_and_the_report(tmp_path, capsys):
    out = tmp_path / "study"
    assert cli.main(["reproduce", "--quick", "--out", str(out)]) == 0
    assert "report.md" in capsys.readouterr().out
    for name in FIGURES:
        assert (out / name).stat().st_size > 10_000, name
    report = (out / "report.md").read_text()
    for number in PAPER_NUMBERS:
        assert number in report, number
    assert "run outside that plan: 0." in report, "study_cases() must list every case a figure reads"
    rows = json.loads((out / "report.json").read_text())
    assert len(rows) >= 30 and all(isinstance(r["holds"], bool) for r in rows)
    assert {r["figure"] for r in rows} >= {"5", "6", "7", "8", "9", "10", "11", "12", "14", "15",
                                           "16", "concl. 3"}


PARALLEL = r"""
import jax, numpy as np
jax.config.update("jax_enable_x64", True)
import jaxrotor
from jaxrotor.study import parallel_map
assert len(jax.devices()) == 2, jax.devices()
p = jaxrotor.paper_parameters(sfd_location="B")
def run(speed):
    res = jaxrotor.simulate(p, speed, transient_seconds=0.002, record_seconds=0.003, progress=False)
    placed = jax.numpy.zeros(1)  # lands on the default device of this thread
    return np.asarray(res.channels["disk_y"]), list(placed.devices())[0].id
speeds = [90.0, 100.0, 110.0, 120.0]
both = parallel_map(run, speeds, jax.devices())
one = [run(w) for w in speeds]
print(sorted({d for _, d in both}), max(float(np.max(np.abs(a - b))) for (a, _), (b, _) in zip(both, one)))
"""


def test_parallel_map_uses_every_device_and_changes_nothing():
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=2")
    proc = subprocess.run([sys.executable, "-c", PARALLEL], capture_output=True, text=True, env=env,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    devices, diff = proc.stdout.strip().splitlines()[-1].rsplit(" ", 1)
    assert devices == "[0, 1]"
    assert float(diff) < 1e-18  # the same program on the same CPU: equal to rounding at most
