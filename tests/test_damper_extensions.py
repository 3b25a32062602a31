"""End seals and fluid inertia of the damper (docs/model.md §12): the fixed-frame quadrature
against Eq. 3's closed forms, the seal term against quadrature of its pressure field, the added
mass and the convective force at the centre against closed forms, the squeeze Reynolds number."""

import dataclasses
import math

import jax.numpy as jnp
import numpy as np
import pytest
from _helpers import film_force_by_quadrature

import jaxrotor
from jaxrotor.model import damper as sfd_model

SFD = jaxrotor.paper_parameters(sfd_location="B").damper
C = SFD.radial_clearance
RNG = np.random.default_rng(7)


def states(n=12, eps_max=0.6):
    for _ in range(n):
        r, a = eps_max * C * RNG.random(), 2 * np.pi * RNG.random()
        v, b = 0.05 * RNG.random() + 1e-3, 2 * np.pi * RNG.random()
        yield r * math.cos(a), r * math.sin(a), v * math.cos(b), v * math.sin(b)


@pytest.mark.parametrize("film", ["pi", "full"])
def test_fixed_frame_quadrature_is_the_closed_form_film(film):
    sfd = dataclasses.replace(SFD, film=film)
    for x, y, vx, vy in states():
        want = np.array(sfd_model.squeeze_film_force(sfd, x, y, vx, vy))
        got = np.array(film_force_by_quadrature(sfd, x, y, vx, vy))
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-12 * np.abs(want).max())


def seal_force_by_pressure(sfd, x, y, vx, vy, sigma, nodes=4000):
    """Independent: integrate p = p_end + (z^2 - l^2/4)/2 12 mu h_t / h^3 over the squeezed part
    of the film (h_t < 0) and the length (midpoint rule in theta, exact in z), with the seal's
    conductance C_e = c^3 / (3 mu l sigma), p_end = -(l/2) h_t / C_e."""
    theta = (np.arange(nodes) + 0.5) * 2 * np.pi / nodes
    n = np.stack([np.cos(theta), np.sin(theta)])
    h = C - x * n[0] - y * n[1]
    ht = -(vx * n[0] + vy * n[1])
    mu, r, length = sfd.viscosity, sfd.radius, sfd.length
    squeezed = ht < 0 if sfd.film == "pi" else np.ones_like(ht, bool)
    conductance = C**3 / (3 * mu * length * sigma)
    p_end = -(length / 2) * ht / conductance
    # ∫ p dz over [-l/2, l/2] = l p_end - (l^3/12) 12 mu h_t / h^3
    line = length * p_end - length**3 * mu * ht / h**3
    return -r * np.sum(np.where(squeezed, line, 0.0) * n, axis=1) * (2 * np.pi / nodes)


@pytest.mark.parametrize("film", ["pi", "full"])
def test_end_seal_force_against_quadrature_of_its_pressure(film):
    sigma = 0.7
    sfd = dataclasses.replace(SFD, film=film, end_seal=sigma)
    for x, y, vx, vy in states(6, 0.5):
        want = seal_force_by_pressure(sfd, x, y, vx, vy, sigma)
        got = np.array(sfd_model.squeeze_film_force(sfd, x, y, vx, vy))
        np.testing.assert_allclose(got, want, rtol=2e-4)
    # the linear limit: C = (1 + 3 sigma / 2) C_film
    c0 = float(sfd_model.linear_damping(sfd))
    f = np.array(sfd_model.squeeze_film_force(sfd, 0.0, 0.0, 1e-3, 0.0))
    np.testing.assert_allclose(-f[0] / 1e-3, (1 + 1.5 * sigma) * c0, rtol=1e-12)


def test_added_mass_against_closed_forms():
    sfd = dataclasses.replace(SFD, film="full", inertia=True)
    k = sfd_model.TEMPORAL_INERTIA * sfd.density * sfd.radius * sfd.length**3 / 12
    m0 = np.asarray(sfd_model.added_mass(sfd, 0.0, 0.0, 0.0, 0.0))
    np.testing.assert_allclose(m0, k * np.pi / C * np.eye(2), rtol=1e-13, atol=1e-15)
    # off centre along x: ∫ cos^2 / (1 - e cos) = 2 pi (1/sqrt(1 - e^2) - 1) / e^2 (Gradshteyn)
    e = 0.4
    m = np.asarray(sfd_model.added_mass(sfd, e * C, 0.0, 0.0, 0.0))
    want_xx = k / C * 2 * np.pi * (1 / math.sqrt(1 - e**2) - 1) / e**2
    want_yy = k / C * 2 * np.pi * (1 - math.sqrt(1 - e**2)) / e**2  # ∫ sin^2 / (1 - e cos)
    np.testing.assert_allclose(
        [m[0, 0], m[1, 1], m[0, 1]], [want_xx, want_yy, 0.0], rtol=1e-9, atol=1e-15
    )
    # the pi-film at the centre: half the film, half the added mass (any direction of motion)
    pi = dataclasses.replace(sfd, film="pi")
    m_pi = np.asarray(sfd_model.added_mass(pi, 0.0, 0.0, 0.3, -0.2))
    np.testing.assert_allclose(m_pi, 0.5 * k * np.pi / C * np.eye(2), rtol=1e-12, atol=1e-15)


def test_convective_force_at_the_centre():
    """pi-film at the centre: ∫ over the squeezed half of (v.n)^2 n = (4/3) |v| v, so
    F = -(102/35)(4/3)/12 rho R l^3 |v| v / c^2 = -(34/105) rho R l^3 |v| v / c^2 (0.695 N at
    0.02 m/s for the paper's damper; the -12/5 of the averaged momentum balance gave 0.572 N);
    the full film's cancels by symmetry."""
    sfd = dataclasses.replace(SFD, inertia=True)
    v = np.array([0.03, -0.04])
    f = np.array(sfd_model.convective_force(sfd, 0.0, 0.0, *v))
    want = -34 / 105 * sfd.density * sfd.radius * sfd.length**3 * np.linalg.norm(v) * v / C**2
    np.testing.assert_allclose(f, want, rtol=1e-12)
    at_2cm = np.linalg.norm(sfd_model.convective_force(sfd, 0.0, 0.0, 0.02, 0.0))
    assert abs(at_2cm - 0.695) < 0.001
    full = np.array(sfd_model.convective_force(dataclasses.replace(sfd, film="full"), 0, 0, *v))
    assert np.abs(full).max() < 1e-12 * np.abs(want).max()
    # quadratic in the velocity everywhere
    f1 = np.array(sfd_model.convective_force(sfd, 0.3 * C, -0.2 * C, *v))
    f2 = np.array(sfd_model.convective_force(sfd, 0.3 * C, -0.2 * C, *(2 * v)))
    np.testing.assert_allclose(f2, 4 * f1, rtol=1e-12)


def test_squeeze_reynolds_number_of_the_paper_damper():
    assert abs(float(sfd_model.squeeze_reynolds_number(SFD, 1500.0)) - 0.413) < 0.002


def test_a_run_with_fluid_inertia_and_seals():
    """At 100 rad/s Re_s = 0.03: inertia moves the response by little; sealed ends damp the
    journal more. The added mass enters the journal's equation ((m_s + M) a = f)."""
    p = jaxrotor.paper_parameters(sfd_location="B")
    proto = jaxrotor.make_protocol(100.0, transient_seconds=0.2, record_seconds=0.2)
    base = jaxrotor.simulate(p, 100.0, protocol=proto)
    wet = jaxrotor.simulate(jaxrotor.replace(p, "damper.inertia", True), 100.0, protocol=proto)
    sealed = jaxrotor.simulate(jaxrotor.replace(p, "damper.end_seal", 2.0), 100.0, protocol=proto)
    rms = {
        k: float(np.std(np.asarray(r.channels["journal_x"])))
        for k, r in (("base", base), ("wet", wet), ("sealed", sealed))
    }
    assert abs(rms["wet"] / rms["base"] - 1) < 0.05, rms
    assert rms["sealed"] < rms["base"], rms
    inertial = jaxrotor.replace(p, "damper.inertia", True)
    model = jaxrotor.build_model(inertial, 100.0)
    q = jnp.asarray(wet.final_state[:8])
    v = jnp.asarray(wet.final_state[8:])
    acc = np.asarray(jaxrotor.model.machine.accelerations(model, 0.0, q, v))
    f = np.asarray(jaxrotor.model.machine.generalized_forces(model, 0.0, q, v))
    m = np.asarray(sfd_model.added_mass(inertial.damper, q[6], q[7], v[6], v[7]))
    np.testing.assert_allclose(
        (p.damper.journal_mass * np.eye(2) + m) @ acc[6:8], f[6:8], rtol=1e-10
    )


def _perturbation_by_finite_differences(flow: float, cells: int = 400) -> tuple[float, float]:
    """The first-order squeeze-film problem solved numerically, independently of the Green's
    function in first_order_inertia: mu u1'' = h^2 (p1_x + rho I(s)) on [0, 1] with
    u1(0) = u1(1) = 0 and no net flow, by second-order finite differences, for phi_t = 1,
    phi = 0 and for phi_t = 0, phi = 1 (rho = mu = h = x = 1). Returns (a, b) of
    p1_x = a (h_tt/h - phi^2) + (a - b) phi^2."""
    s = np.linspace(0.0, 1.0, cells + 1)
    d = s[1] - s[0]
    g, dg = s * (1 - s), 1 - 2 * s
    inner = cells - 1
    lap = (np.diag(-2 * np.ones(inner)) + np.diag(np.ones(inner - 1), 1)
           + np.diag(np.ones(inner - 1), -1)) / d**2  # fmt: skip
    weights = np.full(inner, d)  # the trapezoid rule's weights (u1 = 0 at both walls)

    def gradient(i_term):
        # unknowns (u1 at the inner nodes, p1_x): lap u1 - p1_x = I, sum(w u1) = 0
        a = np.zeros((inner + 1, inner + 1))
        a[:inner, :inner], a[:inner, inner], a[inner, :inner] = lap, -1.0, weights
        return np.linalg.solve(a, np.r_[i_term[1:-1], 0.0])[-1]

    unsteady = -flow * g
    steady = flow * s * dg + flow**2 * g**2 - flow * dg * (3 * s**2 - 2 * s**3)
    a = gradient(unsteady)
    return a, a - gradient(steady)


def test_the_first_order_inertia_derivation():
    """The coefficients of the pressure gradient's first-order inertia term: the closed forms
    (planar 6/5 and 102/35, the damper's; axisymmetric 3/5 and 15/14), the same problem solved
    by finite differences, and the parallel-disk squeeze film's published first-order force
    -3 pi rho R^4 h_tt/(20 h) + 15 pi rho R^4 h_t^2/(56 h^2)."""
    planar = sfd_model.first_order_inertia("planar")
    np.testing.assert_allclose(planar, (6 / 5, 102 / 35), rtol=1e-13)
    assert (sfd_model.TEMPORAL_INERTIA, sfd_model.CONVECTIVE_INERTIA) == pytest.approx(planar)
    disk = sfd_model.first_order_inertia("axisymmetric")
    np.testing.assert_allclose(disk, (3 / 5, 15 / 14), rtol=1e-13)
    np.testing.assert_allclose(_perturbation_by_finite_differences(6.0), planar, rtol=1e-4)
    np.testing.assert_allclose(_perturbation_by_finite_differences(3.0), disk, rtol=1e-4)
    # the disk: p_r = rho r (a h_tt/h - b h_t^2/h^2), p(R) = 0, F = ∫ p 2 pi r dr
    rho, radius, h, h_t, h_tt = 860.0, 0.05, 1e-4, -2e-3, 3.0
    r = np.linspace(0.0, radius, 20_001)
    grad = rho * r * (disk[0] * h_tt / h - disk[1] * h_t**2 / h**2)
    p = -(np.trapezoid(grad, r) - np.concatenate([[0.0], np.cumsum(0.5 * (grad[1:] + grad[:-1])
          * np.diff(r))]))  # fmt: skip
    force = np.trapezoid(p * 2 * np.pi * r, r)
    published = (-3 * np.pi * rho * radius**4 * h_tt / (20 * h)
                 + 15 * np.pi * rho * radius**4 * h_t**2 / (56 * h**2))  # fmt: skip
    np.testing.assert_allclose(force, published, rtol=1e-6)
    with pytest.raises(jaxrotor.ParameterError, match="allowed"):
        sfd_model.first_order_inertia("conical")
