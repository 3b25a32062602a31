"""RK4: the tableau, convergence order on the linearised system (exact solution by expm), chunking,
and the convergence of the nonlinear model with and without the defect."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.linalg import expm

import jaxrotor
from jaxrotor.linear import modal
from jaxrotor.model import machine as mc
from jaxrotor.model.integrate import RK4, ButcherTableau, integrate, rk_step


def test_tableau_checks_itself():
    assert RK4.order == 4
    bad = ButcherTableau(
        c=np.array([0.0, 0.5]),
        a=np.array([[0.0, 0.0], [0.4, 0.0]]),
        b=np.array([0.5, 0.5]),
        order=2,
    )
    with pytest.raises(AssertionError, match="row sums"):
        bad.check()


def at_rest(model):
    """The state (q0, 0) at the model's static equilibrium."""
    q0, _ = jax.jit(mc.static_equilibrium)(model)
    return jnp.concatenate([q0, jnp.zeros_like(q0)])


def linearised_system(location="none"):
    p = jaxrotor.paper_parameters(sfd_location=location, defect_width=0.0)
    if location != "none":
        p = jaxrotor.centre_damper(p, 100.0)
    lin = modal.linearize(p, 100.0, ball_positions=1)  # about the equilibrium at shaft angle 0
    m, c, k = lin.mass, lin.total_damping, lin.stiffness
    n = m.shape[0]
    minv = np.linalg.inv(m)
    return np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ k, -minv @ c]])


@pytest.mark.parametrize("location", ["none", "B"])
def test_rk4_order_four_against_matrix_exponential(location):
    a = linearised_system(location)
    y0 = np.zeros(a.shape[0])
    y0[: a.shape[0] // 2] = 1e-6 * np.linspace(1, -1, a.shape[0] // 2)
    t_end = 2e-3
    exact = expm(a * t_end) @ y0
    f = lambda t, y, args: args @ y
    dts = [2.5e-5, 1.25e-5, 6.25e-6, 3.125e-6]  # asymptotic range for the stiff contact modes
    errs = []
    for dt in dts:
        y, _ = integrate(f, jnp.asarray(y0), 0, dt, 1, round(t_end / dt), jnp.asarray(a))
        errs.append(np.linalg.norm(np.asarray(y) - exact) / np.linalg.norm(exact))
    local = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))  # order between halvings
    assert np.all(np.diff(np.abs(local - 4.0)) < 0), f"local orders {local} must approach 4"
    assert 3.8 < local[-1] < 4.2, f"asymptotic order {local[-1]:.3f} (errors {errs})"


def test_chunks_continue_exactly_and_time_comes_from_the_step_index():
    f = lambda t, y, args: jnp.stack([y[1], -y[0] + jnp.cos(3.0 * t)])
    y0 = jnp.array([1.0, 0.0])
    y_all, s_all = integrate(f, y0, 0, 1e-3, 20, 5, None)
    y_a, s_a = integrate(f, y0, 0, 1e-3, 8, 5, None)
    y_b, s_b = integrate(f, y_a, 40, 1e-3, 12, 5, None)
    np.testing.assert_array_equal(np.asarray(y_all), np.asarray(y_b))
    np.testing.assert_array_equal(np.asarray(s_all), np.concatenate([s_a, s_b]))
    # a transient in the same loop: the first 8 samples run and are not returned
    y_skip, s_skip = integrate(f, y0, 0, 1e-3, 12, 5, None, skip_samples=8)
    np.testing.assert_array_equal(np.asarray(y_skip), np.asarray(y_b))
    np.testing.assert_array_equal(np.asarray(s_skip), np.asarray(s_b))


def test_time_inputs_are_carried_once_per_stage_time():
    """With ``inputs``, each stage sees the inputs at its own time t + c dt (the carried values
    equal the field computing them itself), chunks still continue exactly, and the machine's field
    gives the same trajectory either way (a ball defect and an inner-race one: both kinds of
    turning angle)."""
    f = lambda t, y, args: jnp.stack([y[1], -y[0] + jnp.cos(3.0 * t)])
    g = lambda t, y, args, u: jnp.stack([y[1], -y[0] + u])
    forcing = lambda t, args: jnp.cos(3.0 * t)
    y0 = jnp.array([1.0, 0.0])
    _, s_f = integrate(f, y0, 7, 1e-3, 20, 5, None, t0=0.25)
    y_g, s_g = integrate(g, y0, 7, 1e-3, 20, 5, None, t0=0.25, inputs=forcing)
    np.testing.assert_allclose(np.asarray(s_g), np.asarray(s_f), rtol=1e-14, atol=1e-15)
    y_a, _ = integrate(g, y0, 7, 1e-3, 8, 5, None, t0=0.25, inputs=forcing)
    y_b, _ = integrate(g, y_a, 47, 1e-3, 12, 5, None, t0=0.25, inputs=forcing)
    np.testing.assert_array_equal(np.asarray(y_b), np.asarray(y_g))

    p = jaxrotor.paper_parameters(sfd_location="B", defect_kind="ball")
    p = dataclasses.replace(p, extra_defects=(jaxrotor.paper_parameters().defect,))
    model = jaxrotor.build_model(p, 150.0)
    y = at_rest(model)
    plain = integrate(mc.vector_field, y, 3, 1e-5, 30, 10, model)[1]
    carried = integrate(mc.vector_field, y, 3, 1e-5, 30, 10, model, inputs=mc.time_inputs)[1]
    scale = float(jnp.max(jnp.abs(plain)))
    np.testing.assert_allclose(np.asarray(carried), np.asarray(plain), rtol=0, atol=1e-12 * scale)


@jax.jit
def nonlinear_end_state(model, y0, dt, n_steps):
    """The state after ``n_steps`` RK4 steps of size ``dt`` [s] (both traced: one compilation
    serves every step size; ``integrate`` is this loop of ``rk_step`` with static counts)."""
    step = lambda n, y: rk_step(mc.vector_field, RK4, n * dt, y, dt, model)
    return jax.lax.fori_loop(0, n_steps, step, y0)[:6]


def observed_order(params, t_end=0.08):
    model = jaxrotor.build_model(params, 100.0)
    y0 = at_rest(model)

    def end(dt):
        return np.asarray(nonlinear_end_state(model, y0, dt, round(t_end / dt)))

    ref = end(1e-5 / 16)
    dts = [4e-5, 2e-5, 1e-5]
    errs = [np.max(np.abs(end(dt) - ref)) / np.max(np.abs(ref)) for dt in dts]
    return np.polyfit(np.log(dts), np.log(errs), 1)[0], errs


def test_nonlinear_model_convergence_with_and_without_defect():
    """0.08 s at 100 rad/s, long enough for the defect to pass through the load zone.

    Healthy bearing, EHL law (smooth): fourth order. Smooth defect profile: the profile has a
    kink at the slot centre, the error still falls fast. Paper's rectangular window: the load jumps
    as a ball crosses an edge, and RK4 errors stall near 1e-5 (docs/model.md §3)."""
    healthy, _ = observed_order(jaxrotor.paper_parameters(defect_width=0.0))
    assert healthy > 3.8, healthy
    smooth, smooth_errs = observed_order(jaxrotor.paper_parameters(defect_profile="smooth"))
    assert smooth > 2.5, smooth
    rect, rect_errs = observed_order(jaxrotor.paper_parameters(defect_profile="rectangular"))
    assert rect < 1.5, rect
    assert smooth_errs[-1] < 1e-2 * rect_errs[-1]


def test_rotating_inputs_equal_the_trig_at_every_stage_time():
    """RotatingInputs (the trig once per step, turned to the stage times by angle addition)
    give each stage the cos and sin of its own time to rounding, and the same trajectory as the
    inputs evaluated at every stage time."""
    from jaxrotor.model.integrate import RotatingInputs, Trig, step_inputs

    rates = jnp.array([3.0, -7.5, 0.0])
    angles = lambda t, args: jnp.array([0.2, 1.0, -0.4]) + rates * t
    rotating = RotatingInputs(angles, lambda args: rates)
    direct = lambda t, args: Trig(jnp.cos(angles(t, args)), jnp.sin(angles(t, args)))
    for t in (0.0, 0.37, 123.4):
        got = step_inputs(rotating, RK4, t, 1e-3, None)
        want = step_inputs(direct, RK4, t, 1e-3, None)
        tol = 4e-16 * max(1.0, float(jnp.max(jnp.abs(angles(t, None)))))  # the angle's rounding
        np.testing.assert_allclose(got.cos, want.cos, rtol=0, atol=tol)
        np.testing.assert_allclose(got.sin, want.sin, rtol=0, atol=tol)
    g = lambda t, y, args, u: jnp.stack([y[1], -y[0] + u.cos[0] * u.sin[1] + u.cos[2]])
    y0 = jnp.array([1.0, 0.0])
    _, a = integrate(g, y0, 7, 1e-3, 20, 5, None, inputs=rotating)
    _, b = integrate(g, y0, 7, 1e-3, 20, 5, None, inputs=direct)
    np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=0, atol=1e-14)
