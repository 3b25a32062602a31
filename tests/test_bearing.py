"""Ball bearing: kinematics, Hertz constants, load distribution, defect, bearing force (the contact
law itself: tests/test_contact.py)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _helpers import bearing_pair_forces, brentq, with_
from scipy import special

import jaxrotor
from jaxrotor.model import bearing as brg
from jaxrotor.model import defects, raceways

P = jaxrotor.paper_parameters()
B = P.bearing


# ----------------------------------------------------------------------------- kinematics


def test_characteristic_frequencies_closed_forms():
    omega = 100.0
    f = omega / (2 * np.pi)
    d, dm, n = B.ball_diameter, B.pitch_diameter, B.n_balls
    freqs = brg.characteristic_frequencies(B, omega)
    r, R = (dm - d) / 2, (dm + d) / 2
    cage = f * r / (R + r)  # Eq. 16 with raceway radii
    assert np.isclose(freqs.cage, cage, rtol=1e-14, atol=0)
    assert np.isclose(freqs.ball_pass_inner, n / 2 * (1 + d / dm) * f, rtol=1e-14, atol=0)  # Eq. 19
    assert np.isclose(freqs.ball_pass_inner, n * (f - cage), rtol=1e-14, atol=0)  # relative passes
    assert np.isclose(freqs.ball_pass_outer, n * cage, rtol=1e-14, atol=0)
    # ball spin about its own centre, relative to the cage, from rolling without slip on the
    # outer race: omega_b (D/2) = omega_c R  ->  BSF = f_c R / (D/2) ... = f dm/(2D)(1-(D/dm)^2)
    assert np.isclose(freqs.ball_spin, cage * R / (d / 2), rtol=1e-13, atol=0)
    # the paper's f_i ≈ 0.5929 N f for this bearing (docs/model.md)
    assert np.isclose(freqs.ball_pass_inner / (n * f), 0.5929, atol=1e-4)


def test_entrainment_speed_is_pure_rolling():
    omega = 123.0
    wc = raceways.cage_speed_ratio(B) * omega
    r, R = raceways.inner_raceway_radius(B), raceways.outer_raceway_radius(B)
    u = brg.entrainment_speed(B, omega)
    assert np.isclose(u, (omega - wc) * r, rtol=1e-13, atol=0) and np.isclose(
        u, wc * R, rtol=1e-13, atol=0
    )


# ----------------------------------------------------------------------------- Hertz


def test_elliptic_integrals_against_scipy():
    m = np.concatenate([[0.0], np.linspace(1e-6, 0.999, 50), [0.9999, 1 - 1e-8]])
    k, e = brg.complete_elliptic_integrals(jnp.asarray(m))
    np.testing.assert_allclose(k, special.ellipk(m), rtol=1e-13)
    np.testing.assert_allclose(e, special.ellipe(m), rtol=1e-13)


def test_hertz_sphere_on_flat_limit():
    """R_x = R_y = R (sphere on a flat): Q = (4/3) E* sqrt(R) delta^1.5 (Johnson, Contact
    Mechanics, Eq. 4.22), E* = E/(2(1-nu^2)) for two identical bodies."""
    e_prime = 208e9 / (1 - 0.3**2)
    for radius in (1e-3, 4.3655e-3, 0.05):
        c = brg.hertz_point_contact(radius, radius, e_prime)
        want = 4 / 3 * (e_prime / 2) * np.sqrt(radius)
        assert np.isclose(c.stiffness, want, rtol=1e-14, atol=0)
        assert float(c.ellipticity) == 1.0
        # the limit is approached continuously from elliptical contacts
        c2 = brg.hertz_point_contact(radius, radius * (1 + 1e-5), e_prime)
        assert np.isclose(
            c2.stiffness, 4 / 3 * (e_prime / 2) * np.sqrt(radius * (1 + 0.5e-5)), rtol=1e-5, atol=0
        )


def scipy_hertz(rx, ry, e_prime):
    """Independent: solve the Hertz ellipticity equation with scipy's elliptic integrals."""
    ratio = ry / rx

    def f(k):
        m = 1 - 1 / k**2
        kk, ee = special.ellipk(m), special.ellipe(m)
        return (k**2 * ee - kk) / (kk - ee) - ratio

    k = brentq(f, 1 + 1e-9, 100.0, xtol=1e-15, rtol=1e-15)
    m = 1 - 1 / k**2
    kk, ee = special.ellipk(m), special.ellipe(m)
    r = rx * ry / (rx + ry)
    # delta = F [9/(2 E R) (Q/(pi k E'))^2]^(1/3)  (Hamrock & Dowson) -> Q = K delta^1.5
    return k, (np.pi * k * e_prime) * np.sqrt(2 * ee * r / 9) / kk**1.5


def test_max_contact_pressure_against_hertz_closed_forms():
    """p_max = 3Q/(2 pi a b): the sphere on a flat, p_0 = (6 Q E*^2 / (pi^3 R^2))^(1/3) (Hertz),
    and the bearing's elliptical contacts with semi-axes from an independent scipy solution of
    the ellipticity (Hamrock & Dowson's a, b); the static capacity reaches 4.2 GPa exactly."""
    e_prime = B.youngs_modulus / (1 - B.poisson_ratio**2)
    radius, load = 4e-3, 250.0
    sphere = brg.hertz_point_contact(radius, radius, e_prime)
    p0 = (6 * load * (e_prime / 2) ** 2 / (np.pi**3 * radius**2)) ** (1 / 3)
    np.testing.assert_allclose(brg.max_contact_pressure(sphere, load, e_prime), p0, rtol=1e-12)
    for c in brg.race_contacts(B):
        rx, ry = float(c.rolling_radius), float(c.transverse_radius)
        k, _ = scipy_hertz(rx, ry, e_prime)
        ee, r = special.ellipe(1 - 1 / k**2), rx * ry / (rx + ry)
        a = (6 * k**2 * ee * load * r / (np.pi * e_prime)) ** (1 / 3)
        b = (6 * ee * load * r / (np.pi * k * e_prime)) ** (1 / 3)
        want = 3 * load / (2 * np.pi * a * b)
        np.testing.assert_allclose(brg.max_contact_pressure(c, load, e_prime), want, rtol=1e-9)
    capacity = float(brg.static_load_capacity(B))
    worst = max(float(brg.max_contact_pressure(c, capacity, e_prime)) for c in brg.race_contacts(B))
    np.testing.assert_allclose(worst, brg.STATIC_CONTACT_PRESSURE, rtol=1e-12)
    assert (
        1e3 < capacity < 2e4
    )  # kN per ball for an 8.7 mm ball: the order a bearing catalogue gives


def test_race_contacts_against_independent_hertz_solution():
    inner, outer = brg.race_contacts(B)
    e_prime = B.youngs_modulus / (1 - B.poisson_ratio**2)
    for c in (inner, outer):
        k, stiffness = scipy_hertz(float(c.rolling_radius), float(c.transverse_radius), e_prime)
        assert np.isclose(c.ellipticity, k, rtol=1e-10, atol=0)
        assert np.isclose(c.stiffness, stiffness, rtol=1e-10, atol=0)
        # Hamrock–Brewe approximation k ≈ 1.0339 (Ry/Rx)^0.636 within its stated ~3 %
        assert np.isclose(
            c.ellipticity,
            1.0339 * (c.transverse_radius / c.rolling_radius) ** 0.636,
            rtol=0.03,
            atol=0,
        )
    # curvature sums of Harris for the inner contact
    rb = B.ball_diameter / 2
    r = (B.pitch_diameter - B.ball_diameter) / 2
    assert np.isclose(1 / inner.rolling_radius, 1 / rb + 1 / r, rtol=1e-12, atol=0)
    assert np.isclose(
        1 / inner.transverse_radius,
        1 / rb - 1 / (B.inner_groove_curvature * B.ball_diameter),
        rtol=1e-12,
        atol=0,
    )
    # order of magnitude expected for this bearing size (docs/model.md)
    assert 5e9 < inner.stiffness < 5e10 and 5e9 < outer.stiffness < 5e10


def test_ehl_film_thickness_formula():
    """h from Hamrock–Dowson written out independently (paper Eq. 6)."""
    omega, load = 150.0, 40.0
    law = brg.contact_law(B, omega)
    inner, _ = brg.race_contacts(B)
    e_p = B.youngs_modulus / (1 - B.poisson_ratio**2)
    rx = float(inner.rolling_radius)
    u = omega * B.pitch_diameter / 4 * (1 - (B.ball_diameter / B.pitch_diameter) ** 2)
    U, G, W = B.oil_viscosity * u / (e_p * rx), B.pressure_viscosity * e_p, load / (e_p * rx**2)
    h = (
        rx
        * 2.69
        * U**0.67
        * G**0.53
        * W**-0.067
        * (1 - 0.61 * np.exp(-0.73 * float(inner.ellipticity)))
    )
    assert np.isclose(float(law.inner_film) * load**-0.067, h, rtol=1e-12, atol=0)
    assert 0.05e-6 < h < 1e-6, "EHL central films in ball bearings are 0.1–1 um"


def test_centrifugal_load():
    omega = 250.0
    m_b = B.ball_density * np.pi * B.ball_diameter**3 / 6
    wc = omega * (1 - B.ball_diameter / B.pitch_diameter) / 2
    assert np.isclose(
        brg.centrifugal_load(B, omega), m_b * wc**2 * B.pitch_diameter / 2, rtol=1e-14, atol=0
    )
    assert brg.centrifugal_load(B, omega) < 1.0  # "below 1 N here" (docs/model.md, Eq. 5)


def test_pair_forces_equal_two_single_bearing_forces():
    law = brg.contact_law(B, 150.0)
    geom = (defects.defect_geometry(B, P.defect),)

    @jax.jit  # one program per shaft angle's forces, not one per operation
    def forces(angle, ra, rb):
        kin = brg.kinematics(B, geom, angle)
        fa, fb = bearing_pair_forces(B, geom, law, kin, ra, rb)
        healthy = brg.kinematics(B, (), angle)
        single_a = jnp.stack(brg.bearing_force(B, (), law, healthy, "A", *ra))
        return fa, fb, single_a, jnp.stack(brg.bearing_force(B, geom, law, kin, "B", *rb))

    for t in (0.0, 0.0123, 0.31):
        ra, rb = jnp.array([1e-6, -2.3e-5]), jnp.array([-4e-6, -2.6e-5])
        fa, fb, single_a, single_b = forces(150.0 * t, ra, rb)
        np.testing.assert_allclose(fa, single_a, rtol=1e-14)
        np.testing.assert_allclose(fb, single_b, rtol=1e-14)


# ----------------------------------------------------------------------------- load distribution


def radial_load_distribution(b, clearance, load):
    """Dry, no centrifugal force, ball 1 at the bottom: solve the displacement for a radial load
    with scipy brentq on the bearing force, return Q_max and the loads."""
    b = with_(b, contact_law="hertz", radial_clearance=clearance, initial_cage_angle=-np.pi / 2)
    law = brg.contact_law(b, 0.0)
    kin = brg.kinematics(b, (), 0.0)

    def fy(dy):
        return float(brg.bearing_force(b, (), law, kin, "B", 0.0, -dy)[1]) - load

    dy = brentq(fy, clearance, clearance + 1e-3, xtol=1e-16)
    loads = np.asarray(brg.ball_loads(b, (), law, kin, "B", 0.0, -dy)[0])
    return loads


def test_stribeck_load_distribution():
    """Zero clearance: Q_j = Q_max cos^1.5 psi_j on the loaded half, so for N balls
    F_r = Q_max sum cos^2.5 psi_j (Stribeck): N Q_max/F_r = 4.346 for N = 8 (≈ 4.37, the
    Stribeck constant); with clearance the load concentrates: nearer 5 (Harris)."""
    load = 500.0
    loads = radial_load_distribution(B, 0.0, load)
    n = B.n_balls
    psi = 2 * np.pi * np.arange(n) / n
    c = np.cos(psi)
    want = load / np.sum(np.where(c > 0, c, 0) ** 2.5)
    np.testing.assert_allclose(loads.max(), want, rtol=1e-9)
    np.testing.assert_allclose(loads, want * np.where(c > 0, c, 0) ** 1.5, rtol=1e-7, atol=1e-9)
    assert abs(n * loads.max() / load - 4.37) < 0.05
    with_gap = radial_load_distribution(B, 5e-6, load)
    assert 4.6 < n * with_gap.max() / load < 6.5


# ----------------------------------------------------------------------------- defect


def test_defect_depth_and_width():
    d = with_(P.defect, width=1e-3)
    rb = B.ball_diameter / 2
    assert np.isclose(
        defects.defect_max_depth(B, d), rb - np.sqrt(rb**2 - 0.25e-6), rtol=1e-12, atol=0
    )
    assert np.isclose(defects.defect_max_depth(B, with_(d, depth=1e-6)), 1e-6, rtol=1e-12, atol=0)
    r = (B.pitch_diameter - B.ball_diameter) / 2
    assert np.isclose(defects.defect_half_angle(B, d), np.arcsin(0.5e-3 / r), rtol=1e-12, atol=0)


@pytest.mark.parametrize("profile", ["rectangular", "smooth"])
def test_defect_turns_with_the_shaft(profile):
    """Ball j is over the defect iff mod(theta_j - theta_d0 - omega t, 2 pi) is within the
    half-width of Eq. 15 of 0 (numpy mod here; the library uses a dot product)."""
    omega = 100.0
    d = with_(P.defect, width=2e-3, initial_angle=0.3, profile=profile)
    geom = defects.defect_geometry(B, d)
    half = float(defects.defect_half_angle(B, d))
    wc = float(raceways.cage_speed_ratio(B)) * omega
    ts = np.linspace(0, 0.2, 601)
    hits = 0
    for t in ts:
        kin = brg.kinematics(B, (geom,), omega * t)
        cj, sj = brg.ball_directions(B, kin.cage_cos, kin.cage_sin)
        ((dc, ds),) = kin.defects
        depth = np.asarray(
            defects.defect_depth_under_balls(B, geom, cj * dc + sj * ds, sj * dc - cj * ds)
        )
        theta = B.initial_cage_angle + wc * t + 2 * np.pi * np.arange(B.n_balls) / B.n_balls
        rel = np.mod(theta - (0.3 + omega * t) + np.pi, 2 * np.pi) - np.pi
        inside = np.abs(rel) < half
        assert np.array_equal(depth > 0, inside), f"t={t}"
        hits += inside.sum()
    assert hits > 0


def test_smooth_profile_is_continuous_and_matches_at_the_centre():
    d = with_(P.defect, width=1.5e-3, profile="smooth")
    geom = defects.defect_geometry(B, d)
    r = float(raceways.inner_raceway_radius(B))
    ang = np.linspace(-0.05, 0.05, 20001)
    depth = np.asarray(defects.defect_depth_under_balls(B, geom, np.cos(ang), np.sin(ang)))
    assert np.isclose(depth.max(), defects.defect_max_depth(B, d), rtol=1e-6, atol=0)
    assert np.max(np.abs(np.diff(depth))) < 1e-3 * depth.max()  # no jump
    s = r * np.abs(np.sin(ang))
    rb = B.ball_diameter / 2
    edge = np.clip(0.75e-3 - s, 0, None)
    np.testing.assert_allclose(depth, rb - np.sqrt(rb**2 - edge**2), atol=1e-15)


# ----------------------------------------------------------------------------- bearing force


def force_history(b, defect, omega, dx, dy, ts):
    law = brg.contact_law(b, omega)
    geom = () if defect is None else (defects.defect_geometry(b, defect),)

    def f(t):
        kin = brg.kinematics(b, geom, omega * t)
        return jnp.stack(brg.bearing_force(b, geom, law, kin, "B", dx, dy))

    return np.asarray(jax.jit(jax.vmap(f))(jnp.asarray(ts)))  # one compilation, not op by op


def test_force_opposes_displacement_and_equals_sum_of_ball_loads():
    law = brg.contact_law(B, 100.0)
    kin = brg.kinematics(B, (), 100.0 * 0.0123)
    loads, c, s = brg.ball_loads(B, (), law, kin, "B", 3e-6, -9e-6)
    fx, fy = brg.bearing_force(B, (), law, kin, "B", 3e-6, -9e-6)
    assert np.isclose(fx, -np.sum(loads * c), rtol=1e-12, atol=0) and np.isclose(
        fy, -np.sum(loads * s), rtol=1e-12, atol=0
    )
    assert fx < 0 < fy


def test_healthy_bearing_varies_at_ball_pass_frequency():
    """A healthy bearing under a fixed displacement repeats with period 1/(N f_cage)."""
    omega = 100.0
    fr = brg.characteristic_frequencies(B, omega)
    period = 1.0 / fr.ball_pass_outer
    ts = np.linspace(0, 8 * period, 4096, endpoint=False)
    f = force_history(B, None, omega, 0.0, -9e-6, ts)
    f_shift = force_history(B, None, omega, 0.0, -9e-6, ts + period)
    np.testing.assert_allclose(f_shift, f, rtol=1e-9, atol=1e-9 * np.abs(f).max())
    spec = np.abs(np.fft.rfft(f[:, 1] - f[:, 1].mean()))
    freqs = np.fft.rfftfreq(len(ts), ts[1] - ts[0])
    assert np.isclose(freqs[np.argmax(spec)], fr.ball_pass_outer, rtol=1e-9, atol=0)


def test_defect_force_has_lines_at_bpfi_combinations_not_bpfo():
    omega = 100.0
    fr = brg.characteristic_frequencies(B, omega)
    d = with_(P.defect, width=1e-3, profile="smooth")
    t_rec = 2.0  # s: resolution 0.5 Hz
    ts = np.arange(0, t_rec, 2e-5)
    f = force_history(B, d, omega, 0.0, -9e-6, ts)[:, 1]
    healthy = force_history(B, None, omega, 0.0, -9e-6, ts)[:, 1]
    spec = np.abs(np.fft.rfft((f - healthy) * np.hanning(len(ts))))
    freqs = np.fft.rfftfreq(len(ts), ts[1] - ts[0])
    top = freqs[np.argsort(spec)[-10:]]
    fi, fs = fr.ball_pass_inner, fr.shaft
    for ft in top:
        dist = min(abs(ft - (n * fi + m * fs)) for n in range(0, 30) for m in range(-10, 11))
        assert dist < 2 * (freqs[1] - freqs[0]), f"peak at {ft} Hz not at n f_i ± m f"
    # BPFO = N f - f_i lies on the lattice only with |m| = N: a weak intermodulation line of the
    # defect with the varying compliance, far below the defect's own lines.
    i_o = round(fr.ball_pass_outer / freqs[1])
    assert spec[i_o - 2 : i_o + 3].max() < 0.03 * spec.max(), "BPFO must not be a defect line"
