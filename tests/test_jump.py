"""The jump rig (jaxrotor.runs.jump): the CCO balance against the damper model's own forces and the
linear limit, the speed profile against quadrature and differentiation, and the multiple-orbit
band from two independent methods (CCO algebra, run-up/run-down time integration)."""

import json
import math

import jax
import jax.numpy as jnp
import numpy as np

import jaxrotor
from jaxrotor import cli
from jaxrotor.model import damper as sfd_model
from jaxrotor.runs import jump


def test_cco_forces_are_the_damper_models_on_a_circular_orbit():
    rig = jump.issue_rig()
    c = float(rig.damper.radial_clearance)
    m, k, u = rig.mass, rig.stiffness, rig.unbalance
    for film in ("pi", "full"):
        sfd = jaxrotor.replace(rig.damper, "film", film)
        big_k = float(sfd_model.force_coefficient(sfd))
        for eps, w in ((0.2, 300.0), (0.6, 1400.0), (0.9, 800.0)):
            # journal at (eps c, 0) moving +y at eps c w: radial = x, tangential = y
            fx, fy = (
                float(f) for f in sfd_model.squeeze_film_force(sfd, eps * c, 0, 0, eps * c * w)
            )
            if film == "pi":
                assert np.isclose(fx, -big_k * w * 2 * eps**2 / (1 - eps**2) ** 2, rtol=1e-10)
                assert np.isclose(fy, -big_k * w * math.pi * eps / (2 * (1 - eps**2) ** 1.5))
            else:  # the full film: no radial force, twice the tangential one
                assert abs(fx) < 1e-9 * abs(fy)
                assert np.isclose(fy, -big_k * w * math.pi * eps / (1 - eps**2) ** 1.5)
            # the CCO residual is the balance of exactly these forces
            balance = ((k - m * w**2) * c * eps - fx) ** 2 + fy**2
            got = float(jump.cco_residual(rig._replace(damper=sfd), w, eps))
            assert np.isclose(got, balance - (m * u * w**2) ** 2, rtol=1e-9, atol=1e-9 * balance)


def test_cco_small_unbalance_is_the_linear_response():
    rig = jump.issue_rig(unbalance_ratio=0.002)
    c, w = float(rig.damper.radial_clearance), 300.0
    c0 = float(sfd_model.linear_damping(rig.damper))
    (eps,) = jump.cco_solutions(rig, w)
    linear = rig.mass * rig.unbalance * w**2 / math.hypot(rig.stiffness - rig.mass * w**2, c0 * w)
    assert np.isclose(eps * c, linear, rtol=1e-4)


def test_speed_profile_angle_and_unbalance_force():
    """The stepped profile's shaft angle is the integral of its speed, and the machine's
    unbalance force is -m e times the acceleration of the unbalance's position."""
    from jaxrotor.model import machine as mc
    from jaxrotor.runs import runup

    prof = jump.SteppedProfile(np.array([100.0, 180.0, 140.0]), 0.05, 0.1)
    profile = runup.SpeedProfile(*prof.knots())
    t = np.linspace(0, prof.duration_s, 200_001)
    w, phi = profile.speed(t), profile.angle(t)
    quad = np.concatenate([[0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))])
    assert np.max(np.abs(phi - quad)) < 1e-9  # the trapezoid rule is exact on linear pieces
    assert np.isclose(w[-1], 140.0)
    rig = jump.rig_machine(jump.issue_rig())
    me = float(rig.masses[0].unbalance)
    knot_t, knot_w = prof.knots()

    for s, accel in ((0.05, 0.0), (0.125, 80.0 / 0.05), (0.2, 0.0), (0.27, -40.0 / 0.05)):
        j = int(np.searchsorted(knot_t, s, side="right") - 1)  # the linear piece s lies on
        slope = (knot_w[j + 1] - knot_w[j]) / (knot_t[j + 1] - knot_t[j])
        start = float(profile.angle(knot_t[j]))

        def position(x, j=j, slope=slope, start=start):  # the unbalance at e (cos, sin) phi
            tau = x - knot_t[j]
            angle = start + knot_w[j] * tau + 0.5 * slope * tau**2
            return me * jnp.stack([jnp.cos(angle), jnp.sin(angle)])

        acceleration = jax.jacfwd(jax.jacfwd(position))(s)
        force = np.asarray(mc.unbalance_force(rig, profile.angle(s), profile.speed(s), accel))
        assert np.isclose(slope, accel)
        np.testing.assert_allclose(force, -np.asarray(acceleration), rtol=1e-9, atol=1e-12)


def _own_rig_sweep(rig: jump.JumpRig, levels, dwell_s, ramp_s=0.01, dt=1e-5, every=10):
    """The rig's own two equations, written out here as the independent reference:
    M x'' = -k x + F_film(x, x') + M u (w^2 cos phi + w' sin phi, w^2 sin phi - w' cos phi),
    RK4 through the stepped profile from rest at the centre."""
    from jaxrotor.model.integrate import RK4, rk_step

    prof = jump.SteppedProfile(np.asarray(levels, float), ramp_s, dwell_s)
    kt, kw = prof.knots()
    slope = np.diff(kw) / np.diff(kt)
    angle0 = np.concatenate([[0.0], np.cumsum(0.5 * (kw[1:] + kw[:-1]) * np.diff(kt))])
    kt, kw, slope, angle0 = (jnp.asarray(x) for x in (kt, kw, slope, angle0))

    def field(t, y, _):
        j = jnp.clip(jnp.searchsorted(kt, t, side="right") - 1, 0, len(slope) - 1)
        tau = t - kt[j]
        w, wdot, phi = kw[j] + slope[j] * tau, slope[j], angle0[j] + kw[j] * tau
        phi = phi + 0.5 * slope[j] * tau**2
        fx, fy = sfd_model.squeeze_film_force(rig.damper, y[0], y[1], y[2], y[3])
        c, s = jnp.cos(phi), jnp.sin(phi)
        me = rig.mass * rig.unbalance
        force = jnp.stack(
            [
                -rig.stiffness * y[0] + fx + me * (w**2 * c + wdot * s),
                -rig.stiffness * y[1] + fy + me * (w**2 * s - wdot * c) - rig.mass * rig.gravity,
            ]
        )
        return jnp.concatenate([y[2:], force / rig.mass])

    n_out = round(prof.duration_s / dt / every)

    @jax.jit
    def run():
        def inner(y, n):
            return rk_step(field, RK4, n * dt, y, dt, None), None

        def outer(y, i):
            y, _ = jax.lax.scan(inner, y, i * every + jnp.arange(every))
            return y, jnp.hypot(y[0], y[1])

        return jax.lax.scan(outer, jnp.zeros(4), jnp.arange(n_out))[1]

    radius = np.asarray(run()) / float(rig.damper.radial_clearance)
    ends = prof.dwell_s + np.arange(len(prof.levels)) * (prof.ramp_s + prof.dwell_s)
    last = [round(end / (dt * every)) - 1 for end in ends]
    count = round(0.02 / (dt * every))
    return np.array([np.mean(radius[i - count + 1 : i + 1]) for i in last])


def test_run_up_and_run_down_find_the_cco_band():
    rig = jump.issue_rig()
    levels = np.arange(1350.0, 1621.0, 10.0)
    (band,) = jump.cco_band(rig, levels).bands
    assert 1380 < band[0] < 1420 and 1530 < band[1] < 1580
    machine = jump.rig_machine(rig)
    up = jump.stepped_sweep(machine, levels, dwell_s=0.15)
    down = jump.stepped_sweep(machine, levels[::-1], dwell_s=0.15)
    found = jump.time_band(up, down)
    assert found is not None
    assert abs(found[0] / band[0] - 1) < 0.01 and abs(found[1] / band[1] - 1) < 0.01
    # off the band both sweeps sit on the single CCO
    for i in (0, -1):
        (eps,) = jump.cco_solutions(rig, levels[i])
        assert abs(up.eccentricity[i] - eps) < 0.01


def test_jump_command_writes_the_bands(tmp_path, capsys):
    out = tmp_path / "jump"
    args = ["jump", "--speeds", "1370:1590:12", "--dwell", "0.15", "--attractor-speeds", "100"]
    assert cli.main([*args, "--out", str(out)]) == 0
    data = json.loads((out / "jump.json").read_text())
    low, high = data["cco_band_rad_s"]
    t_low, t_high = data["time_band_rad_s"]
    assert abs(t_low / low - 1) < 0.02 and abs(t_high / high - 1) < 0.02
    assert [a["distinct_orbits"] for a in data["attractors"]] == [1, 1]
    assert [a["machine"] for a in data["attractors"]] == [
        "paper rotor, SFD B",
        "paper rotor, SFD A",
    ]
    assert (out / "jump.png").stat().st_size > 10_000
    capsys.readouterr()


def test_jump_on_the_rig_as_a_machine_file_is_the_rigs_own_integration(tmp_path, capsys):
    """examples/machines/jump_rig.toml is docs/model.md §7's rig; `jump --machine` integrates it
    through the machine's equations (jaxrotor.model.machine, run-up chunks), the reference here
    through the rig's own two equations: the orbits at the end of every dwell agree, and the
    file, a rigid rotor on its damper, gets the CCO band too."""
    from pathlib import Path

    machine = Path(__file__).resolve().parent.parent / "examples" / "machines" / "jump_rig.toml"
    out = tmp_path / "jump"
    levels = "1300,1450,1550,1650"
    base = ["jump", "--machine", str(machine), "--speeds", levels, "--dwell", "0.08"]
    assert cli.main([*base, "--mass", "3"]) == 2  # the file gives the rotor
    assert "--mass with --machine" in capsys.readouterr().err
    assert cli.main([*base, "--attractor-speeds", "none", "--out", str(out)]) == 0
    found = json.loads((out / "jump.json").read_text())
    rig = jump.issue_rig()
    for key, order in (("run_up", 1), ("run_down", -1)):
        speeds = [1300.0, 1450.0, 1550.0, 1650.0][::order]
        own = _own_rig_sweep(rig, speeds, dwell_s=0.08)
        assert found[key]["speeds_rad_s"] == speeds
        np.testing.assert_allclose(found[key]["eccentricity"], own, rtol=1e-7)
    assert found["rig"]["mass_kg"] == 10.0 and found["cco_band_rad_s"] is not None
    # 1450 and 1550 rad/s lie in the band: the run-up stays on the large orbit there
    assert found["time_band_rad_s"][0] < 1450 and found["time_band_rad_s"][1] > 1550
    assert (out / "jump.png").stat().st_size > 1000
    capsys.readouterr()
