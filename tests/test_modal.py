"""Linear rotordynamics (jaxrotor.linear.modal) against independent references: hand-built
spring-mass systems with analytic frequencies, a central finite-difference Jacobian of the
nonlinear forces, quadrature of the pi-film integrals, and linear frequency responses (closed form
and a time integration of the linear equations)."""

import json
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxrotor
from jaxrotor import cli
from jaxrotor.linear import modal
from jaxrotor.model import damper as sfd_model
from jaxrotor.model import eigen, machines
from jaxrotor.model import machine as mc
from jaxrotor.model.params import ParameterError


def test_two_mass_chain_frequencies_are_analytic():
    # ground -k- m -k- m: w^2 = (3 -+ sqrt 5)/2 k/m
    m, k = 2.0, 8.0e4
    found = eigen.modes(np.eye(2) * m, np.zeros((2, 2)), [[2 * k, -k], [-k, k]])
    expected = np.sqrt(np.array([(3 - math.sqrt(5)) / 2, (3 + math.sqrt(5)) / 2]) * k / m)
    assert np.allclose(found.frequency_hz * 2 * np.pi, expected, rtol=1e-10)
    assert np.allclose(found.damping_ratio, 0.0, atol=1e-12)
    assert np.allclose(
        eigen.undamped_frequencies(np.eye(2) * m, [[2 * k, -k], [-k, k]]) * 2 * np.pi, expected
    )
    # the lower mode moves both masses in phase, the outer one more (golden ratio)
    shape = found.shapes[:, 0]
    assert np.isclose(abs(shape[0] / shape[1]), (math.sqrt(5) - 1) / 2, rtol=1e-9)


def test_damped_oscillator_damping_ratio_and_frequency():
    m, k, c = 3.0, 1.2e5, 90.0
    found = eigen.modes(np.eye(2) * m, np.eye(2) * c, np.diag([k, 4 * k]), ("x", "y"))
    wn = np.sqrt(np.array([k, 4 * k]) / m)
    zeta = c / (2 * np.sqrt(np.array([k, 4 * k]) * m))
    assert np.allclose(found.damping_ratio, zeta, rtol=1e-10)
    assert np.allclose(found.frequency_hz * 2 * np.pi, wn * np.sqrt(1 - zeta**2), rtol=1e-10)
    assert found.dominant == ("x", "y") and found.whirl == ("planar", "planar")
    # overdamped: real eigenvalues -w_n (zeta -+ sqrt(zeta^2 - 1))
    over = eigen.modes([[1.0]], [[10.0]], [[1.0]])
    assert len(over.frequency_hz) == 0
    assert np.allclose(over.overdamped, sorted(-5 + np.array([1, -1]) * math.sqrt(24)))


def test_whirl_directions_of_a_gyroscopic_point_mass():
    # m x'' + g y' + k x = 0, m y'' - g x' + k y = 0: z = x + i y obeys m z'' - i g z' + k z = 0,
    # w = (g +- sqrt(g^2 + 4 m k)) / 2m; the positive root whirls forward (counter-clockwise)
    m, k, g = 1.5, 2.0e4, 120.0
    found = eigen.modes(np.eye(2) * m, [[0, g], [-g, 0]], np.eye(2) * k)
    root = math.sqrt(g**2 + 4 * m * k)
    backward, forward = (root - g) / (2 * m), (root + g) / (2 * m)
    assert np.allclose(found.frequency_hz * 2 * np.pi, [backward, forward], rtol=1e-10)
    assert found.whirl == ("backward", "forward")
    assert eigen.whirl_direction(1.0, -1j) == "forward"  # x = cos wt, y = sin wt


def test_tangent_stiffness_is_the_finite_difference_jacobian():
    p = modal.healthy(jaxrotor.paper_parameters(sfd_location="B"))
    lin = modal.linearize(p, 150.0, ball_positions=1)  # the stiffness at shaft angle 0
    model = mc.build_model(machines.paper(p), 150.0)  # at t = 0 the shaft angle is 0
    q0 = jnp.asarray(lin.q0)
    zero = jnp.zeros_like(q0)

    @jax.jit
    def forces(q):  # the static forces: the film carries no load at rest
        return mc.generalized_forces(model, 0.0, q, zero, unbalance=False, static=True)

    assert float(jnp.max(jnp.abs(forces(q0)))) < 1e-6  # the static equilibrium [N]
    h = 1e-10  # [m], against deflections of ~1e-6 m
    fd = np.stack(
        [-(forces(q0 + h * e) - forces(q0 - h * e)) / (2 * h) for e in jnp.eye(len(q0))], axis=1
    )
    assert np.allclose(lin.stiffness, fd, rtol=1e-5, atol=1e-4 * np.abs(fd).max())
    # the shaft springs enter as printed: K[disk_x, disk_x] = 2 k
    assert np.isclose(lin.stiffness[0, 0], 2 * float(p.rotor.shaft_stiffness), rtol=1e-12)


def test_ball_positions_average_the_varying_stiffness():
    p = jaxrotor.paper_parameters()
    lin = modal.linearize(p, 100.0)
    assert lin.stiffness_range is not None
    lo, hi = lin.stiffness_range
    b = slice(4, 6)  # station B's (x, y)
    assert lin.coordinates[b] == ("station_b_x", "station_b_y")
    kb = lin.stiffness[b, b]
    assert np.all(np.diag(lo) <= np.diag(lin.stiffness) + 1e-6)
    assert np.all(np.diag(lin.stiffness) <= np.diag(hi) + 1e-6)
    assert np.diag(hi - lo)[4] > 0.05 * kb[0, 0]  # the bearing stiffness does vary as balls pass
    # gravity-loaded balls: the vertical bearing stiffness exceeds the horizontal
    assert kb[1, 1] > kb[0, 0]


def test_pi_film_damping_is_the_direction_mean_of_the_half_film():
    sfd = jaxrotor.paper_parameters(sfd_location="B").damper
    c = float(sfd.radial_clearance)
    for eps in (0.0, 0.3, 0.7):
        theta1 = np.linspace(0, 2 * np.pi, 4096, endpoint=False)
        ints = sfd_model.sommerfeld_integrals(eps, jnp.sin(theta1), jnp.cos(theta1))
        scale = float(sfd_model.force_coefficient(sfd)) / c
        mean = scale * np.array(
            [[np.mean(ints.i1), np.mean(ints.i2)], [np.mean(ints.i2), np.mean(ints.i3)]]
        )
        # the journal below the centre: radial = -y, tangential = +x
        film = np.asarray(sfd_model.film_damping(sfd, 0.0, -eps * c))
        assert np.allclose(film[1, 1], mean[0, 0], rtol=1e-9)
        assert np.allclose(film[0, 0], mean[1, 1], rtol=1e-9)
        assert abs(film[0, 1]) < 1e-9 * film[0, 0] and abs(mean[0, 1]) < 1e-9 * mean[0, 0]
    # the full film is linear in v: twice the pi-film's direction mean
    full = jaxrotor.replace(sfd, "film", "full")
    np.testing.assert_allclose(
        sfd_model.film_damping(full, 0.0, -0.5 * c),
        2 * np.asarray(sfd_model.film_damping(sfd, 0.0, -0.5 * c)),
    )
    # at the centre, C_0 in every direction
    assert np.allclose(
        sfd_model.film_damping(sfd, 0.0, 0.0), np.eye(2) * float(sfd_model.linear_damping(sfd))
    )


def test_receptance_of_an_oscillator_is_the_closed_form():
    m, c, k = 2.0, 40.0, 5.0e4
    lin = eigen.LinearSystem(np.eye(1) * m, np.eye(1) * c, np.eye(1) * k, np.zeros(1), 0.0, ("x",))
    for f in (5.0, 25.2, 80.0):
        w = 2 * np.pi * f
        h = modal.receptance(lin, f)[0, 0]
        assert np.isclose(h, 1 / (k - m * w**2 + 1j * c * w), rtol=1e-12)


def test_unbalance_response_matches_time_integration_of_the_linear_system():
    """The linear model driven by the unbalance force, integrated by RK4 to steady state: its
    1x component equals the complex amplitude of :func:`modal.unbalance_response`."""
    p = jaxrotor.paper_parameters(sfd_location="B")
    speed = 300.0
    lin = modal.linearize(p, speed)
    u = modal.unbalance_response(lin, p)
    m_inv = np.linalg.inv(lin.mass)
    f0 = float(p.rotor.disk_mass * p.rotor.unbalance_eccentricity) * speed**2
    n = lin.mass.shape[0]
    a_mat = jnp.asarray(
        np.block([[np.zeros((n, n)), np.eye(n)], [-m_inv @ lin.stiffness, -m_inv @ lin.damping]])
    )
    m_disk = float(lin.mass[0, 0])

    def field(t, y):
        force = f0 / m_disk * jnp.array([jnp.cos(speed * t), jnp.sin(speed * t)])
        return (a_mat @ y).at[n : n + 2].add(force)

    dt = 2e-5
    periods = 60
    steps = round(periods * 2 * np.pi / speed / dt)

    def step(y, i):
        t = i * dt
        k1 = field(t, y)
        k2 = field(t + dt / 2, y + dt / 2 * k1)
        k3 = field(t + dt / 2, y + dt / 2 * k2)
        k4 = field(t + dt, y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return y, y[:n]

    _, qs = jax.lax.scan(step, jnp.zeros(2 * n), jnp.arange(steps))
    t = dt * (1 + np.arange(steps))
    last = t > t[-1] - 10 * 2 * np.pi / speed  # the last 10 periods
    for i in (0, 1, 4, 5, 6, 7):
        got = modal.synchronous_component(np.asarray(qs)[last, i], t[last], speed)
        assert abs(got - u[i]) < 2e-3 * abs(u[i]), (i, got, u[i])


def test_crossings_and_critical_speeds():
    speeds = np.linspace(10.0, 200.0, 20)
    assert modal.crossings(speeds, speeds / (2 * np.pi), np.full(20, 10.0)) == [
        pytest.approx((20 * np.pi, 10.0))
    ]
    p = jaxrotor.paper_parameters()
    camp = modal.campbell(p, np.linspace(800.0, 1600.0, 9))
    assert len(camp.critical_speeds) == 2
    for w in camp.critical_speeds:  # 1x meets a mode: its frequency there is the shaft's
        _, found = modal.system_modes(p, w)
        nearest = found.frequency_hz[modal.closest_mode(found, w / (2 * np.pi))]
        assert abs(nearest / (w / (2 * np.pi)) - 1) < 5e-3


def test_standstill_needs_the_dry_law():
    p = jaxrotor.paper_parameters(contact_law="hertz")
    _, found = modal.system_modes(p, 0.0)
    assert np.all(found.frequency_hz > 0) and len(found.frequency_hz) == 6
    with pytest.raises(ParameterError, match="contact_law"):
        modal.linearize(jaxrotor.paper_parameters(), 0.0)


def test_modes_command_prints_sorted_json(capsys):
    assert cli.main(["modes", "--json", "--sfd", "B", "--speed", "120"]) == 0
    table = json.loads(capsys.readouterr().out)
    freqs = [m["frequency_hz"] for m in table["modes"]]
    assert freqs == sorted(freqs) and len(freqs) == 8
    for m in table["modes"]:
        assert {"frequency_hz", "damping_ratio", "whirl", "dominant"} <= set(m)
        assert m["whirl"] in ("forward", "backward", "planar") and m[
            "dominant"
        ] in mc.coordinate_names(machines.paper(sfd_location="B"))


def test_campbell_command_writes_its_files(tmp_path, capsys):
    out = tmp_path / "camp"
    assert (
        cli.main(["campbell", "--speeds", "900:1500:4", "--no-nonlinear", "--out", str(out)]) == 0
    )
    data = json.loads((out / "campbell.json").read_text())
    assert len(data["critical_speeds_rad_s"]) == 2
    assert all(900 < w < 1500 for w in data["critical_speeds_rad_s"])
    assert (out / "campbell.png").stat().st_size > 10_000 and (
        out / "bode.png"
    ).stat().st_size > 10_000
    capsys.readouterr()


def test_leading_coordinates_name_a_tie_and_its_phase():
    names = ("a_x", "b_x", "c_x")
    m = np.eye(3)
    assert eigen.leading_coordinates(m, np.array([1.0, 0.1, 0.0]), names) == "a_x"
    assert (
        eigen.leading_coordinates(m, np.array([1.0, -1.0, 0.0]), names) == "a_x = b_x, anti-phase"
    )
    assert eigen.leading_coordinates(m, np.array([1.0, 0.99, 0.0]), names) == "a_x = b_x, in phase"
    # kinetic energy, not displacement: a heavier mass leads at a smaller amplitude
    assert (
        eigen.leading_coordinates(np.diag([1.0, 4.0, 1.0]), np.array([1.0, 0.7, 0]), names) == "b_x"
    )
    z = 0.1
    assert eigen.log_decrement(z) == pytest.approx(2 * np.pi * z / np.sqrt(1 - z * z), rel=1e-15)


def test_bode_phase_is_ross_lag_of_a_damped_oscillator():
    """u = F / (k - m w^2 + i c w): the lag behind the force is atan2(c w, k - m w^2), 0 to 180
    degrees through +90 at resonance (ROSS draws it so: positive, 0-360)."""
    from jaxrotor import plots

    w = np.linspace(0.1, 3.0, 60)
    u = 1.0 / (1.0 - w**2 + 1j * 0.2 * w)
    lag = plots.phase_lag_deg(np.degrees(np.angle(u)))
    np.testing.assert_allclose(lag, np.degrees(np.arctan2(0.2 * w, 1.0 - w**2)), atol=1e-12)
