"""The jaxrotor command: the issue's example run, its files, and bad flags."""

import json
import subprocess
import sys

import numpy as np
import pytest

from jaxrotor import cli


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
    assert str(out / "summary.json") in proc.stdout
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
    # every parameter with its unit and source
    params = summary["parameters"]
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


def test_simulate_plot_writes_pngs_and_peaks(tmp_path):
    out = tmp_path / "plots"
    assert (
        cli.main(
            [
                "simulate",
                "--transient-seconds",
                "0.1",
                "--record",
                "0.3",
                "--plot",
                "--quiet",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    for name in ("spectrum.png", "time_frequency.png", "orbit.png"):
        assert (out / name).stat().st_size > 10_000
    peaks = json.loads((out / "summary.json").read_text())["peaks"]["disk_y"]
    assert len(peaks) >= 5
    assert all(set(p) == {"frequency_hz", "amplitude_m", "label"} for p in peaks)
    assert any(p["label"] and "f_i" in p["label"] for p in peaks)


@pytest.mark.parametrize(
    "flags,message",
    [
        (["--sfd", "C"], "invalid choice"),
        (["--speed", "-3"], "must be a finite number > 0"),
        (["--speed", "fast"], "not a number"),
        (["--transient-periods", "5", "--transient-seconds", "1"], "not allowed with"),
        (["--defect-width", "0.02"], "defect.width"),
        (["--sample-rate", "30000"], "sample_rate"),
        (["--bogus"], "unrecognized arguments"),
    ],
)
def test_bad_flags_exit_2_with_a_message(flags, message, tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        code = cli.main(["simulate", *flags, "--out", str(tmp_path)])
        raise SystemExit(code)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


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
    row = report["verification_full_protocol"]["100.0"]
    assert row["after"]["objective"] < row["before"]["objective"]
    for name in ("convergence.png", "before_after.png"):
        assert (out / name).stat().st_size > 10_000
    assert cli.main(["design", "--params", "clearance,mass"]) == 2
    assert cli.main(["design", "--bounds", "clearance=1e-4"]) == 2
