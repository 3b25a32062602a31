"""Uncertainty propagation (jaxrotor.gradients.uncertainty): the sampling, each batched sample
against its own run alone, the quantiles, the command's files."""

import json
import math

import numpy as np

import jaxrotor
from jaxrotor import cli
from jaxrotor.gradients import uncertainty as unc
from jaxrotor.lines import analysis

VARY = {"rotor.unbalance_eccentricity": (1e-5, 4e-5), "bearing.radial_clearance": (2.5e-6, 1e-5)}


def test_latin_hypercube_fills_every_stratum_in_log_space():
    s = unc.sample_leaves({**VARY, "rotor.gravity": (-1.0, 1.0)}, 50, seed=3)
    for path, (lo, hi) in VARY.items():
        u = (np.log(s[path]) - math.log(lo)) / (math.log(hi) - math.log(lo))
        assert sorted(np.floor(u * 50).astype(int)) == list(range(50))
    g = (s["rotor.gravity"] + 1.0) / 2.0  # a range through 0: uniform, not log
    assert sorted(np.floor(g * 50).astype(int)) == list(range(50))
    np.testing.assert_array_equal(
        s["rotor.gravity"],
        unc.sample_leaves({**VARY, "rotor.gravity": (-1.0, 1.0)}, 50, seed=3)["rotor.gravity"],
    )


def test_each_batched_sample_is_its_own_run_and_quantiles_are_numpys():
    p = jaxrotor.paper_parameters()
    proto = jaxrotor.make_protocol(100.0, transient_seconds=0.1, record_seconds=0.2)
    res = unc.propagate(p, 100.0, VARY, ["f", "2f_i+f"], n_samples=4, batch_size=2, protocol=proto)
    assert not res.failed
    for i in (0, 3):  # independent: the sample's parameters run alone through simulate()
        q = p
        for path, values in res.samples.items():
            q = jaxrotor.replace(q, path, float(values[i]))
        run = jaxrotor.simulate(q, 100.0, protocol=proto)
        x, t = np.asarray(run.channels["disk_y"]), np.asarray(run.absolute_time)
        for line in ("f", "2f_i+f"):
            want = analysis.line_amplitude(x, t, analysis.line_frequency(line, q.bearing, 100.0))
            assert abs(res.amplitudes[line][i] / want - 1) < 1e-9
    q = res.quantiles()["f"]
    # Hazen's quantiles: the sorted samples at the plotting positions (k - 1/2)/n, interpolated
    ordered = np.sort(res.amplitudes["f"])
    positions = (np.arange(1, ordered.size + 1) - 0.5) / ordered.size
    hazen = np.interp([0.05, 0.5, 0.95], positions, ordered)
    np.testing.assert_allclose([q["q05"], q["q50"], q["q95"]], hazen, rtol=1e-12)
    assert q["samples"] == 4 and q["failed"] == 0
    for name in ("q05", "q50", "q95"):
        low, high = q[f"{name}_interval"]
        assert ordered[0] <= low <= high <= ordered[-1]
    # the 1x line grows with the unbalance: the sample of largest e has the largest 1x
    e = res.samples["rotor.unbalance_eccentricity"]
    assert np.argmax(res.amplitudes["f"]) == np.argmax(e)
    assert res.seconds_single_run > 0 and res.seconds_per_sample > 0


def test_uncertainty_command(tmp_path):
    out = tmp_path / "u"
    argv = ["uncertainty", "--samples", "4", "--batch-size", "2", "--transient-seconds", "0.1"]
    argv += ["--record", "0.2", "--lines", "f,2f_i", "--quiet", "--out", str(out)]
    argv += ["--vary", "rotor.unbalance_eccentricity=1e-5:4e-5"]
    assert cli.main(argv) == 0
    report = json.loads((out / "uncertainty.json").read_text())
    assert set(report["lines"]) == {"f", "2f_i"}
    assert report["lines"]["f"]["q05"] <= report["lines"]["f"]["q50"] <= report["lines"]["f"]["q95"]
    assert (out / "uncertainty.png").stat().st_size > 1000
    assert "ratio_per_sample_to_one_run" in report["cost"]
    assert cli.main([*argv[:-1], "rotor.unbalance=1:2"]) == 2
    assert cli.main([*argv[:-1], "rotor.unbalance_eccentricity=1e-5"]) == 2
