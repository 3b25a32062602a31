"""The jaxrotor command: the example run, its files (bad input and interruption:
tests/test_cli_errors.py)."""

import json
import subprocess
import sys

import numpy as np

from jaxrotor import cli
from jaxrotor.lines import analysis


def run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "jaxrotor.cli", *args], capture_output=True, text=True, timeout=600
    )


def test_simulate_writes_result_and_summary(tmp_path):
    out = tmp_path / "run"
    proc = run_cli(
        "simulate",
        "--speed",
        "100",
        "--defect-width",
        "1e-3",
        "--sfd",
        "B",
        "--transient-periods",
        "20",
        "--record",
        "0.5",
        "--out",
        str(out),
    )
    assert proc.returncode == 0, proc.stderr
    assert str(out) in proc.stdout and "summary.json" in proc.stdout
    summary = json.loads((out / "summary.json").read_text())
    data = np.load(out / "result.npz")
    # the channels
    for name in (
        "time",
        "disk_x",
        "disk_y",
        "station_a_x",
        "station_b_y",
        "journal_x",
        "journal_vy",
        "bearing_b_fx",
        "damper_fy",
    ):
        assert name in data.files
    assert len(data["time"]) == 5000 and np.all(np.isfinite(data["disk_y"]))
    # every parameter with its unit and source: the paper's, and the machine made of them
    assert summary["machine"] == {
        "name": "paper (SFD B)",
        "file": None,
        "defects": "inner@bearing_b 1 mm",
    }
    assert summary["parameters"]["supports.2.damper.radial_clearance"]["unit"] == "m"
    params = summary["paper_parameters"]
    assert params["damper.location"]["value"] == "B"
    assert params["defect.width"] == {
        "value": 1e-3,
        "unit": "m",
        "doc": params["defect.width"]["doc"],
        "source": "paper",
    }
    assert all("unit" in v and "source" in v for v in params.values())
    # the protocol
    proto = summary["protocol"]
    assert proto["dt_s"] == 1e-5 and proto["sample_rate_hz"] == 10_000.0
    assert np.isclose(proto["transient_s"], 20 * 2 * np.pi / 100, atol=1e-4)
    assert np.isclose(proto["record_s"], 0.5, rtol=1e-12, atol=0)
    # RMS and peak-to-peak of each channel, from the saved data
    for name, stats in summary["channels"].items():
        x = data[name]
        assert np.isclose(stats["rms"], np.sqrt(np.mean(x**2)), rtol=1e-12, atol=0)
        assert np.isclose(stats["peak_to_peak"], np.ptp(x), rtol=1e-12, atol=0)
        assert stats["unit"] in ("m", "m/s", "N", "-")
    transient_steps = int(np.ceil(20 * 2 * np.pi / 100 / 1e-5 / 10)) * 10  # whole samples
    assert summary["run"]["wall_seconds"] > 0
    assert summary["run"]["rk4_steps"] == transient_steps + 50_000
    assert summary["speed"]["unit"] == "rad/s"
    assert json.loads(str(data["summary_json"]))["protocol"] == proto


def test_simulate_writes_plots_by_default_and_honest_fields(tmp_path, capsys):
    out = tmp_path / "plots"
    args = ["simulate", "--transient-seconds", "0.1", "--record", "0.3", "--quiet"]
    assert cli.main([*args, "--out", str(out)]) == 0
    for name in ("spectrum.png", "time_frequency.png", "orbit.png"):
        assert (out / name).stat().st_size > 10_000
    summary = json.loads((out / "summary.json").read_text())
    peaks = summary["peaks"]["disk_y"]
    assert len(peaks) >= 5
    keys = {"frequency_hz", "amplitude_m", "uncertainty", "label", "field_label", "measured"}
    assert all(set(p) == keys for p in peaks)
    assert all((p["uncertainty"] is None) == (p["label"] is None) for p in peaks)
    # the field's names beside the paper's, from the same line (checked on one written out here)
    assert all(
        p["field_label"] == analysis.parse_line(p["label"]).field_label for p in peaks if p["label"]
    )
    assert any(p["label"] and "f_i" in p["label"] for p in peaks)
    # one vocabulary: the line grammar's symbols name the characteristic frequencies
    freqs = summary["characteristic_frequencies_hz"]
    lines = {"f", "f_cage", "f_i", "Nf_cage", "f_b"}
    assert set(freqs) == lines | {"names", "bearing", "by_bearing"}
    assert set(freqs["names"]) == lines and freqs["bearing"] == "bearing_b"
    assert set(freqs["by_bearing"]) == {"bearing_a", "bearing_b"}
    labels = {p["label"] for p in peaks if p["label"]}
    assert all(analysis.parse_line(lab) for lab in labels)  # every label parses in that grammar
    # honest fields: no damper, no eccentricity; booleans are JSON booleans
    assert summary["diagnostics"]["max_eccentricity_ratio"] is None
    assert summary["diagnostics"]["finite"] is True and summary["warnings"] == []
    assert cli.main([*args, "--no-plot", "--out", str(tmp_path / "bare")]) == 0
    assert not list((tmp_path / "bare").glob("*.png"))
    capsys.readouterr()


def test_default_simulate_peaks_are_the_lines_exact_amplitudes(tmp_path):
    """The default run's summary peaks (lattice fits) against an independent projection of
    result.npz: the discrete Fourier sum at each line's exact frequency (numpy, Hann-weighted),
    within 2 % (the default record resolves the lattice: the projection's leakage is small)."""
    out = tmp_path / "default"
    assert cli.main(["simulate", "--no-plot", "--quiet", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    data = np.load(out / "result.npz")
    t, x = data["time"], data["disk_y"] - data["disk_y"].mean()
    n = len(x)
    w = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(n) / n)
    named = [p for p in summary["peaks"]["disk_y"] if p["label"]]
    assert len(named) >= 5
    freqs = summary["characteristic_frequencies_hz"]
    symbols = {"f_i": freqs["f_i"], "f": freqs["f"], "Nf_cage": freqs["Nf_cage"]}
    for p in named:
        line = analysis.parse_line(p["label"])
        f = line.n * symbols["f_i"] + line.m * symbols["f"] + line.k * symbols["Nf_cage"]
        assert abs(p["frequency_hz"] - f) < 1e-9 * f
        exact = 2 * abs(np.sum(w * x * np.exp(-2j * np.pi * f * t))) / w.sum()
        assert abs(p["amplitude_m"] / exact - 1) < 0.02, (p, exact)
        assert p["measured"] == "at the line frequency"


def test_design_command_lowers_the_objective_and_verifies(tmp_path):
    out = tmp_path / "design"
    code = cli.main(
        [
            "design",
            "--speeds",
            "100",
            "--params",
            "clearance,viscosity",
            "--steps",
            "3",
            "--objective",
            "2f_i+f,2f_i",
            "--verify-periods",
            "5",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    report = json.loads((out / "design.json").read_text())
    hist = json.loads((out / "history.json").read_text())["history"]
    assert len(hist) == 3 and hist[-1]["objective"] < hist[0]["objective"]
    assert (
        report["objective_short_protocol"]["after"] < report["objective_short_protocol"]["before"]
    )
    row = report["verification"]["100.0"]
    assert row["transient"]["rule"] == "given" and row["transient"]["periods"] == 5
    assert row["after"]["objective"] < row["before"]["objective"]
    # J's one-sigma error from the lattice estimates of its lines, and the verdict from it
    for tag in ("before", "after"):
        sigma = row[tag]["objective_uncertainty"]
        assert 0 < sigma < row[tag]["objective"]
    lower = row["after"]["objective"] + row["after"]["objective_uncertainty"] < (
        row["before"]["objective"] - row["before"]["objective_uncertainty"]
    )
    assert row["verdict"] == ("lower" if lower else "undecided")
    # the design under the other damper models; its own model's row is the design's objective
    robust = report["robustness"]
    assert len(robust) == 4 and [r["design_model"] for r in robust.values()].count(True) == 1
    own = next(r for r in robust.values() if r["design_model"])
    short = report["objective_short_protocol"]
    assert abs(own["initial"] / short["before"] - 1) < 1e-6
    assert abs(own["final"] / short["after"] - 1) < 1e-6
    for name in ("convergence.png", "before_after.png"):
        assert (out / name).stat().st_size > 10_000
    assert cli.main(["design", "--params", "clearance,mass"]) == 2
    assert cli.main(["design", "--bounds", "clearance=1e-4"]) == 2
