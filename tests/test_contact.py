"""The ball contact law (jaxrotor.model.contact): its inverse against an independent brentq solve,
its tangent stiffness against Eqs. 5-9 written out, and its gradients against finite differences."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _helpers import brentq, with_

import jaxrotor
from jaxrotor.model import bearing as brg
from jaxrotor.model import contact

P = jaxrotor.paper_parameters()
B = P.bearing

# the library's functions, each compiled as one program (run eagerly they would compile every
# operation on its own, per array shape)
ball_load = jax.jit(contact.ball_load, static_argnames=("ehl", "iterations"))
approach_of_load = jax.jit(contact.approach_of_load)
contact_law = jax.jit(brg.contact_law)


APPROACHES = jnp.concatenate(
    [-jnp.logspace(-4, -12, 200), jnp.array([0.0]), jnp.logspace(-12, -4.3, 400)]
)


@pytest.mark.parametrize("law_name", ["hertz", "ehl"])
@pytest.mark.parametrize("omega", [0.0, 100.0, 900.0])
def test_contact_law_solves_its_equation_and_is_monotonic(law_name, omega):
    if law_name == "ehl" and omega == 0.0:
        pytest.skip("no entrainment, no film")
    b = with_(B, contact_law=law_name)
    law = contact_law(b, omega)
    q = np.asarray(ball_load(APPROACHES, law, ehl=law_name == "ehl"))
    assert np.all(np.isfinite(q)) and np.all(q >= 0)
    loaded = q > 1e-6
    back = np.asarray(approach_of_load(q[loaded], law))
    np.testing.assert_allclose(back, np.asarray(APPROACHES)[loaded], rtol=1e-9, atol=1e-17)
    assert np.all(np.diff(q) >= 0), "load must not decrease with approach"
    assert np.all(np.diff(q)[np.asarray(APPROACHES)[1:] > 0] > 0), "strictly increasing in contact"
    if law_name == "hertz":
        assert np.all(q[np.asarray(APPROACHES) <= 0] == 0.0)
    else:
        assert np.all(q > 0)


def test_dry_law_without_centrifugal_is_series_hertz():
    law = contact_law(with_(B, contact_law="hertz"), 0.0)
    k_eff = (law.inner_stiffness ** (-2 / 3) + law.outer_stiffness ** (-2 / 3)) ** -1.5
    d = jnp.linspace(1e-7, 3e-5, 50)
    np.testing.assert_allclose(ball_load(d, law, ehl=False), k_eff * d**1.5, rtol=1e-13)


def eq5_hertz_stiffness(q, law):
    """Eq. 5 (with the i/3 -> 1/3 reading):
    k = 1.5 Q^(1/3) [K_i^(-2/3) + K_o^(-2/3) (1 + F_c/Q)^(-1/3)]^-1."""
    ki, ko, fc = float(law.inner_stiffness), float(law.outer_stiffness), float(law.centrifugal)
    return 1.5 * q ** (1 / 3) / (ki ** (-2 / 3) + ko ** (-2 / 3) * (1 + fc / q) ** (-1 / 3))


@pytest.mark.parametrize("omega", [50.0, 250.0])
def test_tangent_stiffness_is_eq9_series_stiffness(omega):
    law = contact_law(B, omega)
    d = jnp.array([-2e-7, 0.0, 1e-7, 1e-6, 5e-6, 2e-5])
    q = np.asarray(ball_load(d, law, ehl=True))
    k_ad = np.asarray(jax.vmap(jax.grad(lambda a: ball_load(a, law, ehl=True)))(d))
    p = 0.067
    h_i, h_o = (
        float(law.inner_film) * q**-p,
        float(law.outer_film) * (q + float(law.centrifugal)) ** -p,
    )
    k_ei, k_eo = q / (p * h_i), (q + float(law.centrifugal)) / (p * h_o)  # Eq. 7 magnitude
    k_e = 1 / (1 / k_ei + 1 / k_eo)  # Eq. 8
    k_series = 1 / (1 / eq5_hertz_stiffness(q, law) + 1 / k_e)  # Eq. 9
    np.testing.assert_allclose(k_ad, k_series, rtol=1e-8)
    # the film changes the stiffness by about 1 % at tens of newtons (docs/model.md)
    i = int(np.argmin(abs(q - 50)))
    assert 0.95 < k_series[i] / eq5_hertz_stiffness(q[i], law) < 1.0


def reference_ehl_load(approach, law):
    """Q [N] from the EHL law written out in numpy, solved by scipy brentq in ln Q (independent
    of the library's table and Halley step)."""
    a_i, a_o, fc = float(law.inner_compliance), float(law.outer_compliance), float(law.centrifugal)
    c_i, c_o, p = float(law.inner_film), float(law.outer_film), 0.067

    def delta(w):
        q = np.exp(w)
        return (
            a_i * q ** (2 / 3)
            + a_o * (q + fc) ** (2 / 3)
            - a_o * fc ** (2 / 3)
            - c_i * q**-p
            - c_o * (q + fc) ** -p
        )

    return np.array(
        [
            np.exp(
                brentq(
                    lambda w, d=d: delta(w) - d, -400.0, 40.0, xtol=1e-15, rtol=1e-15, maxiter=500
                )
            )
            for d in approach
        ]
    )


@pytest.mark.parametrize("table", ["coarse", "fine"])
@pytest.mark.parametrize("omega", [5.0, 100.0, 1650.0])
def test_ehl_load_table_matches_an_independent_solve(omega, table):
    """The tabulated inverse law (quintic Hermite in asinh(delta/s); 'coarse' with its Halley
    step) is within 1e-12 of a brentq solve from deep out of contact (< 1e-15 N) to 5 kN; one
    more Halley step agrees as well."""
    law = contact_law(with_(B, ehl_table=table), omega)
    reach = max(3e-6, 15 * float(law.inner_film + law.outer_film))  # well out of contact
    d = np.concatenate(
        [-np.logspace(np.log10(reach), -10, 150), [0.0], np.logspace(-10, np.log10(6e-5), 250)]
    )
    ref = reference_ehl_load(d, law)
    assert ref.min() < 1e-15 and ref.max() > 3e3
    table = np.asarray(ball_load(jnp.asarray(d), law, ehl=True))
    np.testing.assert_allclose(table, ref, rtol=1e-12)
    polished = np.asarray(ball_load(jnp.asarray(d), law, ehl=True, iterations=2))
    np.testing.assert_allclose(polished, ref, rtol=1e-12)
    # between the nodes the interpolant is smooth: no steps at the 1e-12 level over a fine grid
    fine = np.linspace(1e-6, 1.001e-6, 2001)
    q = np.asarray(ball_load(jnp.asarray(fine), law, ehl=True))
    second = np.diff(q, 2)
    assert np.all(np.abs(second - second.mean()) < 1e-9 * q.mean())


def test_ehl_table_covers_the_physical_range():
    """Loads beyond the table's ends are either negligible (< 1e-30 N) or beyond 1e4 N."""
    for omega in (5.0, 250.0, 1650.0):
        law = contact_law(B, omega)
        s = float(law.inner_film + law.outer_film)
        ends = s * np.sinh(np.array(contact.GUESS_XI))  # the same ends for both tables
        q = reference_ehl_load(ends, law)
        assert q[0] < 1e-30 and q[1] > 1e4


def test_gradients_finite_at_contact_onset_and_match_finite_differences():
    for name in ("hertz", "ehl"):
        law = contact_law(with_(B, contact_law=name), 100.0)
        f = lambda a, law=law, name=name: ball_load(a, law, ehl=name == "ehl")
        for a0 in (0.0, -1e-9, 1e-9, 1e-6):
            g = float(jax.grad(f)(a0))
            assert np.isfinite(g) and g >= 0
        h = 1e-10
        fd = (f(1e-6 + h) - f(1e-6 - h)) / (2 * h)
        assert np.isclose(float(jax.grad(f)(1e-6)), float(fd), rtol=1e-6, atol=0)

    # and with respect to bearing parameters through the law's constants
    def load_of(clearance_free_param):
        b = with_(B, oil_viscosity=clearance_free_param)
        return ball_load(jnp.asarray(2e-6), contact_law(b, 100.0), ehl=True)

    g = float(jax.grad(load_of)(0.02))
    fd = float((load_of(0.02 * (1 + 1e-6)) - load_of(0.02 * (1 - 1e-6))) / (0.04e-6))
    assert np.isclose(g, fd, rtol=1e-5, atol=0)


def test_written_out_law_tangent_equals_autodiff():
    """The JVP rule's d delta/d(law constants) at fixed Q equals jax.jvp of approach_of_load."""
    law = contact_law(B, 150.0)
    rng = np.random.default_rng(3)
    d_law = jax.tree.map(lambda x: jnp.asarray(rng.normal(size=np.shape(x))) * x, law)
    q = jnp.array([1e-12, 1e-3, 0.2, 5.0, 300.0, 2000.0])
    _, ref = jax.jvp(lambda lw: contact.approach_of_load(q, lw), (law,), (d_law,))
    got = contact._approach_law_tangent(law, d_law, contact._law_powers(q, law))
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-24)


@pytest.mark.parametrize("law_name", ["hertz", "ehl"])
def test_a_stack_of_laws_solves_each_row_with_its_own_law(law_name):
    """stack_laws: one solve of approaches (2, N) with two bearings' laws (a 6206-like and a
    different bearing at another speed) equals each law's own solve, and so does its derivative
    with respect to each law's constants (forward mode, through the implicit function theorem)."""
    other = dataclasses.replace(
        B, ball_diameter=1.2e-2, pitch_diameter=6.5e-2, contact_law=law_name
    )
    laws = [contact_law(dataclasses.replace(B, contact_law=law_name), 120.0),
            contact_law(other, 300.0)]  # fmt: skip
    ehl = law_name == "ehl"
    delta = jnp.stack([APPROACHES[::7], APPROACHES[3::7][: len(APPROACHES[::7])]])
    stacked = ball_load(delta, contact.stack_laws(laws), ehl=ehl)
    for i, law in enumerate(laws):
        # rtol 1e-10: the dry solve's 4 Newton steps end within 1e-11 of the root for the
        # smallest loads, and a stacked program rounds them along another path
        np.testing.assert_allclose(stacked[i], ball_load(delta[i], law, ehl=ehl), rtol=1e-10)

    def load_of_scale(scale, i):  # the first law's compliances scaled: a tangent in the law
        scaled = [laws[0]._replace(inner_compliance=laws[0].inner_compliance * scale), laws[1]]
        return contact.ball_load(delta, contact.stack_laws(scaled), ehl=ehl)[i]

    d_stack = jax.jvp(lambda s: load_of_scale(s, 0), (1.0,), (1.0,))[1]
    d_own = jax.jvp(
        lambda s: contact.ball_load(
            delta[0], laws[0]._replace(inner_compliance=laws[0].inner_compliance * s), ehl=ehl
        ),
        (1.0,),
        (1.0,),
    )[1]
    np.testing.assert_allclose(d_stack, d_own, rtol=1e-12, atol=1e-12 * float(jnp.max(abs(d_own))))
    np.testing.assert_array_equal(jax.jvp(lambda s: load_of_scale(s, 1), (1.0,), (1.0,))[1], 0.0)
