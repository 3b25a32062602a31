"""The jump rig (jaxrotor.jump): the CCO balance against the damper model's own forces and the
linear limit, the speed profile against quadrature and differentiation, and the multiple-orbit
band from two independent methods (CCO algebra, run-up/run-down time integration)."""

import json
import math

import jax
import jax.numpy as jnp
import numpy as np

import jaxrotor
from jaxrotor import cli, jump
from jaxrotor import damper as sfd_model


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
    prof = jump.SteppedProfile(np.array([100.0, 180.0, 140.0]), 0.05, 0.1)
    at = jump.piecewise_linear_speed(*prof.knots())
    t = np.linspace(0, prof.duration_s, 200_001)
    w, _, phi = (np.array(a) for a in jax.jit(jax.vmap(at))(t))
    quad = np.concatenate([[0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))])
    assert np.max(np.abs(phi - quad)) < 1e-9  # the trapezoid rule is exact on linear pieces
    assert np.isclose(w[-1], 140.0) and np.isclose(at(0.12)[1], 80.0 / 0.05)
    # the force is -m e times the acceleration of the unbalance's position e (cos phi, sin phi)
    me = 0.3e-3

    def position(s):
        return me * jnp.stack([jnp.cos(at(s)[2]), jnp.sin(at(s)[2])])

    acceleration = jax.jit(jax.jacfwd(jax.jacfwd(position)))
    for s in (0.05, 0.125, 0.2, 0.27):  # dwell, ramp up, dwell, ramp down
        acc = acceleration(s)
        speed, accel, angle = at(s)
        assert np.allclose(
            jump.unbalance_force(me, speed, accel, angle), -acc, rtol=1e-9, atol=1e-12
        )


def test_run_up_and_run_down_find_the_cco_band():
    rig = jump.issue_rig()
    levels = np.arange(1350.0, 1621.0, 10.0)
    (band,) = jump.cco_band(rig, levels).bands
    assert 1380 < band[0] < 1420 and 1530 < band[1] < 1580
    up = jump.stepped_sweep(rig, levels, dwell_s=0.15)
    down = jump.stepped_sweep(rig, levels[::-1], dwell_s=0.15)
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
    assert [a["distinct_orbits"] for a in data["paper_rotor_attractors"]] == [1, 1]
    assert (out / "jump.png").stat().st_size > 10_000
    capsys.readouterr()


def test_jump_on_the_rig_as_a_machine_file_is_the_rigs_own_integration(tmp_path, capsys):
    """examples/machines/jump_rig.toml is docs/model.md §7's rig; `jump --machine` integrates it
    through the machine's equations (jaxrotor.machine, run-up chunks), stepped_sweep through the
    rig's own two equations: the orbits at the end of every dwell agree."""
    from pathlib import Path

    machine = Path(__file__).resolve().parent.parent / "examples" / "machines" / "jump_rig.toml"
    out = tmp_path / "jump"
    levels = "1300,1450,1550,1650"
    base = ["jump", "--machine", str(machine), "--speeds", levels, "--dwell", "0.08"]
    assert cli.main([*base, "--mass", "3"]) == 2  # the file gives the rotor
    assert "--mass with --machine" in capsys.readouterr().err
    assert cli.main([*base, "--out", str(out)]) == 0
    found = json.loads((out / "jump.json").read_text())
    rig = jump.issue_rig()
    for key, order in (("run_up", 1), ("run_down", -1)):
        own = jump.stepped_sweep(rig, [1300.0, 1450.0, 1550.0, 1650.0][::order], dwell_s=0.08)
        assert found[key]["speeds_rad_s"] == own.speeds.tolist()
        np.testing.assert_allclose(found[key]["eccentricity"], own.eccentricity, rtol=1e-7)
    # 1450 and 1550 rad/s lie in the band: the run-up stays on the large orbit there
    assert found["time_band_rad_s"][0] < 1450 and found["time_band_rad_s"][1] > 1550
    assert (out / "jump.png").stat().st_size > 1000
    capsys.readouterr()
