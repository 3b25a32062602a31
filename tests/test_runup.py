"""Speed as a function of time: phase-continuous continuation, the run-up integrator against a
constant-speed simulation, the unbalance force with its m e omega_dot term against autodiff, and
order tracking on a synthetic chirp."""

import jax
import jax.numpy as jnp
import numpy as np

import jaxrotor
from jaxrotor import cli, rotor
from jaxrotor import runup as R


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
    model = rotor.build_model(p, 200.0, start_angle=0.3, acceleration=400.0)
    q, v = jnp.zeros(6), jnp.zeros(6)

    def unbalance(t):
        on = rotor.generalized_forces(model, t, q, v)
        off = rotor.generalized_forces(model, t, q, v, unbalance=False)
        return (on - off)[rotor.DISK]

    def position(t):  # the unbalance's position e (cos phi, sin phi) at phi(t)
        phi = rotor.shaft_angle(model, t)
        return me * jnp.stack([jnp.cos(phi), jnp.sin(phi)])

    for t in (0.0, 0.013, 0.2):
        expected = -jax.jacfwd(jax.jacfwd(position))(t)  # -m e d^2/dt^2 of its position
        assert np.allclose(unbalance(t), expected, rtol=1e-10, atol=1e-9)
    assert np.isclose(rotor.shaft_angle(model, 0.2), 0.3 + 200 * 0.2 + 200 * 0.04)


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
