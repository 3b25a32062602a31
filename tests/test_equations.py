"""The paper's rig (Eq. 18) on the one model: static equilibrium, statics, symmetry, the
centred damper and the linear (Jeffcott) limit."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxrotor
from jaxrotor.linear import modal
from jaxrotor.model import machine as mc
from jaxrotor.model import machines


def equilibrium(p, speed=100.0):
    """(the one model of the paper's rig, its static positions q0, the residual norm [N])."""
    model = jaxrotor.build_model(p, speed)
    q, res = jax.jit(mc.static_equilibrium)(model)
    return model, q, res


@pytest.mark.parametrize("law", ["hertz", "ehl"])
@pytest.mark.parametrize("location", ["none", "A", "B"])
def test_static_equilibrium_residual_and_statics(location, law):
    p = jaxrotor.paper_parameters(sfd_location=location, contact_law=law)
    model, q, res = equilibrium(p)
    r = p.rotor
    weight = (r.disk_mass + r.station_mass_a + r.station_mass_b) * r.gravity
    assert float(res) < 1e-9 * weight
    seen = mc.observe_supports(model, 0.0, q, jnp.zeros_like(q))
    f_a, f_b = float(seen["bearing_a_fy"]), float(seen["bearing_b_fy"])  # on the inner races
    # the bearings carry the whole shaft (sum of the vertical equations of Eq. 18)
    np.testing.assert_allclose(f_a + f_b, weight, rtol=1e-9)
    if location != "none":
        s = p.damper
        spring = -s.retainer_stiffness * float(q[7])
        np.testing.assert_allclose(
            spring,
            (f_a if location == "A" else f_b) + s.journal_mass * r.gravity,
            rtol=1e-9,
        )
        assert 0.0 < -float(q[7]) / s.radial_clearance < 0.5  # gravity sag of the journal


def test_layouts_are_mirror_images_for_a_healthy_rotor():
    qs = {}
    for loc in ("A", "B"):
        p = jaxrotor.paper_parameters(sfd_location=loc, defect_width=0.0)
        qs[loc] = equilibrium(p)[1]
    swap = np.array([0, 1, 4, 5, 2, 3, 6, 7])
    np.testing.assert_allclose(np.asarray(qs["A"])[swap], np.asarray(qs["B"]), atol=1e-15)


def test_centred_damper_puts_the_journal_at_the_centre():
    p = jaxrotor.centre_damper(jaxrotor.paper_parameters(sfd_location="B"), 100.0)
    q = equilibrium(p)[1]
    assert abs(float(q[7])) < 1e-12 * p.damper.radial_clearance + 1e-15
    assert p.damper.spring_preload > 0


def first_harmonic(x, t, omega):
    """Complex amplitude of the e^{i omega t} component (Hann window against leakage from the
    varying-compliance lines)."""
    w = np.hanning(len(t))
    return 2.0 * np.sum(w * x * np.exp(-1j * omega * t)) / np.sum(w)


@pytest.mark.parametrize("location", ["none", "B"])
def test_small_unbalance_matches_linear_frequency_response(location):
    """Small unbalance about the static equilibrium: the 1x response equals the linear FRF
    (K - w^2 M + i w C)^-1 F of the linearised matrices (:func:`jaxrotor.linear.modal.linearize`;
    with a centred damper, C includes C_0). 24 balls (on a 0.1 m pitch circle, where they fit) and
    no clearance keep the varying compliance (a parametric effect that does not vanish at small
    amplitude) below 1 %, so that the linear limit is exact; with the paper's 8 balls and 5 um
    gap the x stiffness jumps by 25 % per ball pass."""
    omega = 150.0
    p = jaxrotor.paper_parameters(
        sfd_location=location, defect_width=0.0, contact_law="hertz", n_balls=24
    )
    p = jaxrotor.replace(p, "bearing.radial_clearance", 0.0)
    p = jaxrotor.replace(p, "bearing.pitch_diameter", 0.1)  # 24 balls fit on a 0.1 m circle
    p = jaxrotor.replace(p, "rotor.unbalance_eccentricity", 1e-6)  # ~1 % of the static deflection
    if location != "none":
        p = jaxrotor.centre_damper(p, omega)
    lin = modal.linearize(p, omega)  # K averaged over 16 ball positions, C with C_0
    m, c, k = lin.mass, lin.damping, lin.stiffness
    n = m.shape[0]
    force = np.zeros(n, complex)
    force[0], force[1] = 1.0, -1j  # m e w^2 (cos wt, sin wt) = Re[F e^{iwt}]
    force *= p.rotor.disk_mass * p.rotor.unbalance_eccentricity * omega**2
    x_lin = np.linalg.solve(k - omega**2 * m + 1j * omega * c, force)

    periods = 40
    res = jaxrotor.simulate(
        p,
        omega,
        transient_seconds=0.3,
        record_seconds=periods * 2 * np.pi / omega,
        sample_rate=20_000.0,
    )
    t = np.asarray(res.time) + res.protocol.transient_seconds
    names = mc.coordinate_names(machines.paper(p))
    got = np.array(
        [
            first_harmonic(np.asarray(res.channels[nm]) - np.mean(res.channels[nm]), t, omega)
            for nm in names
        ]
    )
    scale = np.abs(x_lin).max()
    np.testing.assert_allclose(
        got, x_lin, rtol=0, atol=0.01 * scale, err_msg="1x response vs linear FRF"
    )
