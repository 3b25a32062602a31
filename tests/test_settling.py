"""jaxrotor.linear.settling: the slowest decay rate against the state matrix's eigenvalues, the
settled transient and its cap, the line amplitudes after it against those after the paper's 500
periods, and the commands' default protocol."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import jaxrotor
from jaxrotor import cli
from jaxrotor.linear import modal, settling
from jaxrotor.lines import lattice


@pytest.mark.parametrize("location", ["none", "B"])
def test_the_slowest_decay_rate_is_the_state_matrix_s(location):
    params = jaxrotor.paper_parameters(sfd_location=location)
    lin = modal.linearize(params, 150.0)
    m, c, k = (np.asarray(a) for a in (lin.mass, lin.damping, lin.stiffness))
    n = m.shape[0]
    state = np.block(
        [[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(m, k), -np.linalg.solve(m, c)]]
    )
    want = float(np.min(-np.linalg.eigvals(state).real))
    assert settling.slowest_decay_rate(params, 150.0) == pytest.approx(want, rel=1e-9)


def test_the_settled_transient_and_its_cap():
    params = jaxrotor.paper_parameters()
    sigma = settling.slowest_decay_rate(params, 150.0)
    t = settling.settled_transient(params, 150.0)
    assert t.seconds == pytest.approx(math.log(1e6) / sigma)
    assert t.periods == pytest.approx(t.seconds * 150.0 / (2 * math.pi))
    assert t.rule == "settled" and not t.capped and 0.1 < t.seconds < 0.3
    paper = settling.paper_transient(150.0)
    assert paper.seconds == pytest.approx(500 * 2 * math.pi / 150.0) and paper.rule == "paper"
    light = jaxrotor.replace(params, "rotor.disk_damping", 1.0)  # 1/1500 of the paper's
    light = jaxrotor.replace(light, "rotor.station_damping", 1.0)
    capped = settling.settled_transient(light, 150.0)  # ln(1e6)/sigma > 500 periods
    assert capped.capped and capped.seconds == paper.seconds
    assert capped.decay_rate is not None and capped.decay_rate < 1.0
    assert settling.transient(params, 150.0, "paper") == paper
    with pytest.raises(jaxrotor.ParameterError, match="allowed"):
        settling.transient(params, 150.0, "long")


def test_lines_after_the_settled_transient_equal_those_after_500_periods():
    """A subset of benchmarks/settled.py (the study's 24 cases, in BENCHMARKS.md): no damper,
    250 rad/s, the record that resolves the lattice; every line above a tenth of the largest."""
    jaxrotor.runtime.enable_x64()
    params = jaxrotor.paper_parameters()
    speed = 250.0
    record = lattice.resolving_record(params.bearing, speed)
    fits = []
    for transient in (settling.paper_transient(speed), settling.settled_transient(params, speed)):
        run = jaxrotor.simulate(
            params, speed, transient_seconds=transient.seconds, record_seconds=record
        )
        x, t = np.asarray(run.channels["station_b_y"]), np.asarray(run.absolute_time)
        orders = fits[0].orders if fits else {}
        fits.append(lattice.fit_lattice(x, t, params.bearing, speed, f_max=1500.0, **orders))
    paper, settled = fits
    largest = paper.lines[0].amplitude
    z, relative = [], []
    for e in paper.lines:
        if e.amplitude < 0.1 * largest:
            break
        o = settled.get(e.label)
        z.append(abs(e.amplitude - o.amplitude) / math.hypot(e.uncertainty, o.uncertainty))
        relative.append(abs(o.amplitude / e.amplitude - 1))
    assert len(z) >= 10
    assert np.mean(np.array(z) <= 2) >= 0.9 and max(z) < 4
    assert max(relative) < 0.01


def test_the_commands_default_to_the_settled_protocol(tmp_path):
    out = tmp_path / "s"
    assert cli.main(["simulate", "--speed", "250", "--no-plot", "--quiet", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    proto = summary["protocol"]
    assert proto["transient"]["rule"] == "settled" and not proto["transient"]["capped_at_paper"]
    assert proto["transient_s"] == pytest.approx(proto["transient"]["seconds"], abs=1e-3)  # samples
    bearing = jaxrotor.paper_parameters().bearing
    assert proto["record_s"] == pytest.approx(lattice.resolving_record(bearing, 250.0), abs=1e-4)
    named = [p for p in summary["peaks"]["disk_y"] if p["label"]]
    assert named and all(p["uncertainty"] > 0 for p in named)
    assert all(p["uncertainty"] < 0.01 * p["amplitude_m"] for p in named[:3])
