"""Speed as a function of time: phase-continuous continuation, the run-up integrator against a
constant-speed simulation, the unbalance force with its m e omega_dot term against autodiff, and
order tracking on a synthetic chirp."""

import json
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

import jaxrotor
from jaxrotor import cli
from jaxrotor.model import machine as mc
from jaxrotor.model.machine_file import load
from jaxrotor.model.params import replace
from jaxrotor.runs import runup as R

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "machines"


def test_a_continued_run_keeps_its_phase():
    p = jaxrotor.paper_parameters(sfd_location="B")
    whole = jaxrotor.simulate(p, 120.0, transient_seconds=0.0, record_seconds=0.1)
    first = jaxrotor.simulate(p, 120.0, transient_seconds=0.0, record_seconds=0.05)
    cont = jaxrotor.simulate(
        p,
        120.0,
        transient_seconds=0.0,
        record_seconds=0.05,
        initial_state=first.final_state,
        start_angle=first.final_shaft_angle,
    )
    reset = jaxrotor.simulate(
        p, 120.0, transient_seconds=0.0, record_seconds=0.05, initial_state=first.final_state
    )
    x = np.asarray(whole.channels["disk_y"][500:])
    scale = np.ptp(x)
    assert np.max(np.abs(np.asarray(cont.channels["disk_y"]) - x)) < 1e-9 * scale
    # restarting the clock at 0 (the phase reset) is a different motion
    assert np.max(np.abs(np.asarray(reset.channels["disk_y"]) - x)) > 0.1 * scale


def test_a_constant_speed_profile_is_the_constant_speed_simulation():
    p = jaxrotor.paper_parameters()
    res = R.runup(p, R.SpeedProfile(np.array([0.0, 0.1]), np.array([150.0, 150.0])))
    ref = jaxrotor.simulate(p, 150.0, transient_seconds=0.0, record_seconds=0.1)
    assert np.allclose(res.time, np.asarray(ref.time), atol=1e-12)
    for ch in ("disk_y", "station_b_x", "bearing_b_fy"):
        x = np.asarray(ref.channels[ch])
        assert np.max(np.abs(res.channels[ch] - x)) < 1e-9 * np.ptp(x)


def test_unbalance_force_includes_the_angular_acceleration():
    p = jaxrotor.paper_parameters()
    me = float(p.rotor.disk_mass * p.rotor.unbalance_eccentricity)
    model = jaxrotor.build_model(p, 200.0, start_angle=0.3, acceleration=400.0)
    q, v = jnp.zeros(6), jnp.zeros(6)

    def unbalance(t):
        on = mc.generalized_forces(model, t, q, v)
        off = mc.generalized_forces(model, t, q, v, unbalance=False)
        return (on - off)[0:2]  # the disk's (x, y)

    def position(t):  # the unbalance's position e (cos phi, sin phi) at phi(t)
        phi = mc.shaft_angle(model, t)
        return me * jnp.stack([jnp.cos(phi), jnp.sin(phi)])

    for t in (0.0, 0.013, 0.2):
        expected = -jax.jacfwd(jax.jacfwd(position))(t)  # -m e d^2/dt^2 of its position
        assert np.allclose(unbalance(t), expected, rtol=1e-10, atol=1e-9)
    assert np.isclose(mc.shaft_angle(model, 0.2), 0.3 + 200 * 0.2 + 200 * 0.04)


def test_a_machine_ramp_has_the_unbalance_and_gyroscopic_terms_of_its_speed():
    m = replace(load(EXAMPLES / "friswell_5_9_1.toml"), "disks.0.unbalance", 1e-3)
    lay = mc.layout(m)
    node = m.disks[0].node
    w, alpha, phi0 = 200.0, 400.0, 0.3
    ramp = mc.build_model(m, w, phi0, alpha)
    q = jnp.asarray(np.random.default_rng(0).normal(size=lay.n_dof)) * 1e-5
    v = jnp.asarray(np.random.default_rng(1).normal(size=lay.n_dof)) * 1e-3

    def unbalance(t):
        on = mc.generalized_forces(ramp, t, q, v)
        return (on - mc.generalized_forces(ramp, t, q, v, unbalance=False))[lay.translation(node)]

    def position(t):  # the unbalance's position (cos phi, sin phi) at phi(t), times m e
        phi = mc.shaft_angle(ramp, t)
        return 1e-3 * jnp.stack([jnp.cos(phi), jnp.sin(phi)])

    for t in (0.0, 0.013, 0.2):
        assert np.allclose(unbalance(t), -jax.jacfwd(jax.jacfwd(position))(t), rtol=1e-10)
        # linear supports only: without the unbalance nothing depends on the angle, and the
        # gyroscopic moment is that of the constant speed omega + alpha t
        steady = mc.build_model(m, w + alpha * t)
        got = mc.generalized_forces(ramp, t, q, v, unbalance=False)
        ref = mc.generalized_forces(steady, t, q, v, unbalance=False)
        assert np.allclose(got, ref, rtol=1e-12, atol=1e-12 * float(jnp.max(jnp.abs(ref))))
    assert np.isclose(mc.shaft_angle(ramp, 0.2), phi0 + w * 0.2 + 0.5 * alpha * 0.04)


def test_order_tracking_of_a_chirp():
    prof = R.SpeedProfile.ramp(100.0, 400.0, 2.0)
    t = np.arange(1, 20_001) / 10_000.0
    phi = prof.angle(t)
    amp, phase = 3e-6, 0.7
    x = amp * np.cos(phi + phase) + 1e-6 * np.cos(4.5 * phi)  # 1x and an order 4.5 line
    res = R.RunupResult(t, prof.speed(t), phi, {"disk_y": x}, prof, None, 1e4, 1e-5, 0.05, None)  # type: ignore[arg-type]
    omap = R.order_map(res, "disk_y", revolutions=16)
    assert np.allclose(np.abs(omap.complex_1x), amp, rtol=1e-3)
    assert np.allclose(np.angle(omap.complex_1x), phase, atol=1e-3)
    i45 = int(np.argmin(np.abs(omap.orders - 4.5)))
    assert np.allclose(omap.amplitude[:, i45], 1e-6, rtol=1e-3)
    assert np.all(np.diff(omap.speeds) > 0) and 100 < omap.speeds[0] < omap.speeds[-1] < 400
    mid = np.interp(omap.times, t, prof.speed(t))
    span = 150.0 * 16 * 2 * np.pi / mid  # the speed change over a window of 16 revolutions
    assert np.all(np.abs(omap.speeds - mid) < 0.5 * span)  # its mean speed lies inside it


def test_runup_command_writes_its_files(tmp_path, capsys):
    out = tmp_path / "ru"
    args = ["runup", "--speeds", "300:100", "--seconds", "0.6", "--quiet", "--out", str(out)]
    assert cli.main(args) == 0
    for name in ("order_map.png", "synchronous.png", "runup.npz", "runup.json"):
        assert (out / name).stat().st_size > 1000
    data = np.load(out / "runup.npz")
    assert data["speed"][0] > 299 and data["speed"][-1] < 101  # a coast-down
    assert np.all(np.diff(data["shaft_angle"]) > 0)
    capsys.readouterr()


def test_runup_command_on_a_machine(tmp_path, capsys):
    out = tmp_path / "ru"
    machine = str(EXAMPLES / "overhung.toml")
    base = ["runup", "--machine", machine, "--speeds", "300:360", "--seconds", "0.25"]
    base += ["--revolutions", "4", "--quiet", "--out", str(out)]
    assert cli.main([*base, "--sfd", "A"]) == 2  # the file gives the layout
    assert "--sfd with --machine" in capsys.readouterr().err
    assert cli.main(base) == 0
    summary = json.loads((out / "runup.json").read_text())
    assert summary["machine"].startswith("overhung") and summary["channel"] == "node5_y"
    sync = summary["synchronous"]
    assert len(sync["speeds_rad_s"]) >= 3 and min(sync["amplitude_m"]) > 0
    data = np.load(out / "runup.npz")
    assert {"node5_y", "node0_x"} <= set(data.files)
    assert (out / "order_map.png").stat().st_size > 1000
    capsys.readouterr()
