"""Squeeze-film damper: closed forms against quadrature, textbook limits, dissipation."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import quad

import jaxrotor
from jaxrotor.model import damper

SFD = jaxrotor.paper_parameters(sfd_location="B").damper


def quad_integrals(eps, theta1):
    d3 = lambda t: (1 + eps * np.cos(t)) ** 3
    kw = {"limit": 200, "epsabs": 0, "epsrel": 1e-12}
    return (
        quad(lambda t: np.cos(t) ** 2 / d3(t), theta1, theta1 + np.pi, **kw)[0],
        quad(lambda t: np.sin(t) * np.cos(t) / d3(t), theta1, theta1 + np.pi, **kw)[0],
        quad(lambda t: np.sin(t) ** 2 / d3(t), theta1, theta1 + np.pi, **kw)[0],
    )


@pytest.mark.parametrize("eps", [0.0, 1e-9, 1e-4, 0.05, 0.3, 0.6, 0.9, 0.95])
def test_sommerfeld_integrals_match_quadrature(eps):
    rng = np.random.default_rng(int(eps * 1e4))
    for theta1 in rng.uniform(-np.pi, np.pi, 8):
        got = damper.sommerfeld_integrals(eps, np.sin(theta1), np.cos(theta1))
        want = quad_integrals(eps, theta1)
        np.testing.assert_allclose(
            np.array(got),
            want,
            rtol=1e-10,
            atol=1e-12,
            err_msg=f"Eq. 4 closed forms vs scipy quad, eps={eps}",
        )


def pressure_force(sfd, x, y, vx, vy, cavitated=True):
    """First-principles reference: short-bearing pressure of a non-spinning journal in the fixed
    frame, h(a) = c - x cos a - y sin a, p(a, z) = 6 mu dh/dt (z^2 - l^2/4)/h^3 (Eq. 2 with
    p = 0 at the ends), cavitated where negative (pi-film) or not (full film), integrated over the
    journal surface."""
    c, mu, r, land = (
        float(sfd.radial_clearance),
        float(sfd.viscosity),
        float(sfd.radius),
        float(sfd.length),
    )
    h = lambda a: c - x * np.cos(a) - y * np.sin(a)
    hdot = lambda a: -vx * np.cos(a) - vy * np.sin(a)
    floor = 0.0 if cavitated else -np.inf
    p_axial = lambda a: max(-mu * land**3 * hdot(a) / h(a) ** 3, floor)  # ∫ p dz over the land
    # dh/dt changes sign where vx cos a + vy sin a = 0: split quad there
    a0 = np.arctan2(-vx, vy) % np.pi
    pts = sorted({a0, a0 + np.pi})
    kw = {"limit": 400, "epsabs": 0, "epsrel": 1e-12, "points": pts}
    fx = -r * quad(lambda a: p_axial(a) * np.cos(a), 0, 2 * np.pi, **kw)[0]
    fy = -r * quad(lambda a: p_axial(a) * np.sin(a), 0, 2 * np.pi, **kw)[0]
    return fx, fy


def test_force_matches_pressure_quadrature():
    rng = np.random.default_rng(1)
    c = float(SFD.radial_clearance)
    for eps in [*list(rng.uniform(0, 0.9, 12)), 1e-06, 0.01, 0.9]:
        ang = rng.uniform(0, 2 * np.pi)
        x, y = eps * c * np.cos(ang), eps * c * np.sin(ang)
        vx, vy = rng.normal(size=2) * 0.02
        got = damper.squeeze_film_force(SFD, x, y, vx, vy)
        want = pressure_force(SFD, x, y, vx, vy)
        np.testing.assert_allclose(
            np.array(got),
            want,
            rtol=1e-8,
            atol=1e-10,
            err_msg=f"Eq. 3 force vs pressure quadrature at eps={eps:.3g}",
        )


@pytest.mark.parametrize("eps", [0.1, 0.5, 0.8])
@pytest.mark.parametrize("whirl", [50.0, -120.0])
def test_circular_centred_orbit_closed_forms(eps, whirl):
    """Textbook short pi-film CCO: F_r = -2 mu R L^3 eps^2 Omega/(c^2 (1-eps^2)^2),
    F_t = -pi mu R L^3 eps Omega/(2 c^2 (1-eps^2)^1.5) (Omega > 0; signs follow |Omega| and the
    whirl sense for Omega < 0: the cavitated film sits on the other side)."""
    mu, r, land, c = SFD.viscosity, SFD.radius, SFD.length, SFD.radial_clearance
    ang = 0.7
    e = eps * c
    x, y = e * np.cos(ang), e * np.sin(ang)
    vx, vy = -whirl * y, whirl * x  # v = Omega z × r
    fx, fy = damper.squeeze_film_force(SFD, x, y, vx, vy)
    n = np.array([np.cos(ang), np.sin(ang)])
    t = np.array([-np.sin(ang), np.cos(ang)])
    f_r, f_t = np.dot([fx, fy], n), np.dot([fx, fy], t)
    w = abs(whirl)
    want_r = -2 * mu * r * land**3 * eps**2 * w / (c**2 * (1 - eps**2) ** 2)
    want_t = -np.pi * mu * r * land**3 * eps * whirl / (2 * c**2 * (1 - eps**2) ** 1.5)
    np.testing.assert_allclose([f_r, f_t], [want_r, want_t], rtol=1e-11)


def test_linear_damper_limit():
    """As e -> 0 the pi-film is a linear isotropic damper C0 = pi mu R L^3/(2 c^3)."""
    c0 = np.pi * SFD.viscosity * SFD.radius * SFD.length**3 / (2 * SFD.radial_clearance**3)
    np.testing.assert_allclose(damper.linear_damping(SFD), c0, rtol=1e-14)
    for v in ([0.01, 0.0], [0.003, -0.02], [-0.1, 0.05]):
        for pos in ([0.0, 0.0], [1e-13, -2e-13]):
            f = damper.squeeze_film_force(SFD, pos[0], pos[1], v[0], v[1])
            # O(eps) corrections: eps <= 3e-9 here
            np.testing.assert_allclose(
                np.array(f), -c0 * np.array(v), rtol=1e-7, atol=float(1e-7 * c0 * np.linalg.norm(v))
            )


def test_finite_and_differentiable_at_zero_eccentricity_and_zero_velocity():
    force = jax.jit(lambda z: jnp.stack(damper.squeeze_film_force(SFD, *z)))
    grad = jax.jit(jax.jacfwd(force))
    for z in (
        [0.0, 0.0, 0.01, 0.02],
        [1e-5, 2e-5, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0],
        [1e-12, 0.0, 1e-9, 0.0],
    ):
        f = np.array(force(jnp.array(z)))
        j = np.array(grad(jnp.array(z)))
        assert np.all(np.isfinite(f)) and np.all(np.isfinite(j)), f"non-finite at {z}: {f} {j}"
    # the velocity Jacobian at e = 0 is -C0 I, whatever the direction of v
    j = np.array(grad(jnp.array([0.0, 0.0, 0.01, -0.004])))
    np.testing.assert_allclose(j[:, 2:], -damper.linear_damping(SFD) * np.eye(2), rtol=1e-6)
    # parameter gradients (clearance, viscosity) finite at the centre too
    g = jax.grad(
        lambda c: damper.squeeze_film_force(
            jaxrotor.replace(SFD, "radial_clearance", c), 0.0, 0.0, 0.01, 0.0
        )[0]
    )(80e-6)
    assert np.isfinite(g)


def test_film_never_does_positive_work():
    rng = np.random.default_rng(7)
    c = float(SFD.radial_clearance)
    n = 20000
    eps = rng.uniform(0, 0.97, n)
    ang = rng.uniform(0, 2 * np.pi, n)
    x, y = eps * c * np.cos(ang), eps * c * np.sin(ang)
    vx, vy = rng.normal(size=(2, n)) * 10.0 ** rng.uniform(-6, 0, (2, n))
    fx, fy = jax.vmap(lambda *a: damper.squeeze_film_force(SFD, *a))(x, y, vx, vy)
    power = np.asarray(fx * vx + fy * vy)
    scale = np.asarray(np.hypot(fx, fy) * np.hypot(vx, vy))
    assert np.all(power <= 1e-12 * scale), f"max positive power {power.max()} W"
    assert np.mean(power < 0) > 0.99


def test_eccentricity_at_clearance_is_an_error():
    c = float(SFD.radial_clearance)
    with pytest.raises(damper.JournalAtClearance, match="clearance"):
        damper.checked_squeeze_film_force(SFD, c, 0.0, 0.0, 0.01)
    assert np.all(np.isnan(np.array(damper.squeeze_film_force(SFD, 1.01 * c, 0.0, 0.0, 0.01))))
    # just inside is finite
    assert np.all(
        np.isfinite(np.array(damper.checked_squeeze_film_force(SFD, 0.999 * c, 0.0, 0.0, 0.01)))
    )


FULL = jaxrotor.replace(SFD, "film", "full")


def test_full_film_force_matches_uncavitated_pressure_quadrature():
    rng = np.random.default_rng(3)
    c = float(FULL.radial_clearance)
    for eps in [*list(rng.uniform(0, 0.9, 8)), 1e-6, 0.9]:
        ang = rng.uniform(0, 2 * np.pi)
        x, y = eps * c * np.cos(ang), eps * c * np.sin(ang)
        vx, vy = rng.normal(size=2) * 0.02
        got = damper.squeeze_film_force(FULL, x, y, vx, vy)
        want = pressure_force(FULL, x, y, vx, vy, cavitated=False)
        np.testing.assert_allclose(np.array(got), want, rtol=1e-8, atol=1e-10)


def test_full_film_linear_limit_is_twice_c0_and_twice_the_pi_mean():
    c0 = float(damper.linear_damping(SFD))
    assert np.isclose(float(damper.linear_damping(FULL)), 2 * c0, rtol=1e-15)
    for direction in (0.0, 1.0, 2.5):
        v = 0.01 * np.array([np.cos(direction), np.sin(direction)])
        f = np.array(damper.squeeze_film_force(FULL, 0.0, 0.0, *v))
        np.testing.assert_allclose(f, -2 * c0 * v, rtol=1e-12)
    # the full film's integrals are twice the pi-film's averaged over theta_1 (quadrature grid)
    theta1 = np.linspace(0, 2 * np.pi, 4096, endpoint=False)
    for eps in (0.0, 0.4, 0.8):
        half = damper.sommerfeld_integrals(eps, np.sin(theta1), np.cos(theta1))
        full = damper.full_film_integrals(eps)
        np.testing.assert_allclose(
            [float(f) for f in full], [2 * float(np.mean(h)) for h in half], atol=1e-9, rtol=1e-9
        )


def test_film_model_is_validated():
    p = jaxrotor.paper_parameters(sfd_location="B")
    with pytest.raises(jaxrotor.ParameterError, match=r"damper\.film"):
        jaxrotor.validate(jaxrotor.replace(p, "damper.film", "quarter"))


@pytest.mark.parametrize("film", ["pi", "full"])
@pytest.mark.parametrize("eps", [0.2, 0.7])
def test_each_film_models_orbit_forces_are_its_own_force_on_the_orbit(film, eps):
    """The closed forms a CCO analysis uses (jump) are the film model's force at that state,
    with K = mu R l^3 / c^2 (the full film: no radial force)."""
    sfd = jaxrotor.replace(SFD, "film", film)
    model = damper.film_model(sfd)
    whirl, c = 80.0, sfd.radial_clearance
    fx, fy = damper.squeeze_film_force(sfd, eps * c, 0.0, 0.0, whirl * eps * c)
    f_r, f_t = model.circular_orbit_forces(damper.force_coefficient(sfd), whirl, eps)
    np.testing.assert_allclose([fx, fy], [f_r, f_t], rtol=1e-11, atol=1e-300)
    if film == "full":
        assert f_r == 0.0


def test_the_film_models_are_components_and_an_unknown_one_is_an_error():
    from jaxrotor.model import choices

    assert tuple(damper.FILMS) == choices.FILM_MODELS
    assert {name: f.share for name, f in damper.FILMS.items()} == {"pi": 0.5, "full": 1.0}
    with pytest.raises(jaxrotor.ParameterError, match=r"damper\.film.*allowed"):
        damper.film_model(jaxrotor.replace(SFD, "film", "quarter"))
