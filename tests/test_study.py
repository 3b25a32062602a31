"""`jaxrotor reproduce --quick`: every figure of the paper's study and a report row per number."""

import json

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
    rows = json.loads((out / "report.json").read_text())
    assert len(rows) >= 30 and all(isinstance(r["holds"], bool) for r in rows)
    assert {r["figure"] for r in rows} >= {"5", "6", "7", "8", "9", "10", "11", "12", "14", "15",
                                           "16", "concl. 3"}
