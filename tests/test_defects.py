"""Outer-race and ball defects, several defects at once, on either bearing (docs/model.md §9):
their geometry against brute-force circle geometry, their kinematics against the closed-form
frequencies, and the line families of simulated spectra."""

import dataclasses
import json
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _helpers import bearing_pair_forces, brentq

import jaxrotor
from jaxrotor import cli
from jaxrotor.lines import analysis, lattice
from jaxrotor.model import bearing as brg
from jaxrotor.model import defects, raceways

P = jaxrotor.paper_parameters()
B = P.bearing
RB = B.ball_diameter / 2
R_IN, R_OUT = float(raceways.inner_raceway_radius(B)), float(raceways.outer_raceway_radius(B))


def defect(kind, width=1e-3, **kw):
    angle = -math.pi / 2 if kind == "outer" else 0.0
    angle = kw.pop("initial_angle", angle)
    return jaxrotor.DefectParams(width, math.inf, angle, "rectangular", kind=kind, **kw)


# ----------------------------------------------------------------------------- geometry


def circle_on_edges(radius, gap_half, concave_radius=None, convex_radius=None):
    """Independent: how far a circle of ``radius`` moves towards a surface with a slot of chord
    2 ``gap_half`` (brute force: the largest move with no surface point outside the slot closer
    than ``radius``, by brentq on the minimum distance over sampled surface points). The surface
    is a concave circle (the outer raceway, the circle inside it) or a convex one (the inner
    raceway), or flat."""
    if concave_radius is not None:
        beta = np.arcsin(gap_half / concave_radius)
        th = np.linspace(beta, beta + 0.3, 200001)
        pts = concave_radius * np.stack([np.cos(th), np.sin(th)])  # the rim beyond the edge
        centre0 = concave_radius - radius

        def clearance(move):
            d = np.hypot(pts[0] - (centre0 + move), pts[1])
            return d.min() - radius
    else:
        beta = np.arcsin(gap_half / convex_radius)
        th = np.linspace(beta, beta + 0.3, 200001)
        pts = convex_radius * np.stack([np.cos(th), np.sin(th)])
        centre0 = convex_radius + radius

        def clearance(move):
            d = np.hypot(pts[0] - (centre0 - move), pts[1])
            return d.min() - radius

    return brentq(clearance, 0.0, radius, xtol=1e-15)


def test_outer_race_drop_is_a_ball_in_a_slotted_concave_race():
    for width in (0.3e-3, 1e-3, 2e-3):
        want = circle_on_edges(RB, width / 2, concave_radius=R_OUT)
        got = float(defects.defect_max_depth(B, defect("outer", width)))
        assert abs(got / want - 1) < 1e-6, (width, got, want)
        # smaller than the same slot on the inner race (the concave race gives some back)
        assert got < float(defects.defect_max_depth(B, defect("inner", width)))


def test_ball_pit_drops_are_the_races_entering_the_pit():
    """A pit of chord L on the ball: the convex inner raceway (radius r) enters by the sagitta of
    both circles, the concave outer raceway by the ball's minus the race's; checked by the same
    brute force with the ball as the slotted body (its surface convex, radius r_b)."""
    width = 1.2e-3
    geom = defects.defect_geometry(B, defect("ball", width))
    # the race circle moving onto a slotted convex ball: the inner race is a convex circle
    inner = circle_on_edges(R_IN, width / 2, convex_radius=RB)
    np.testing.assert_allclose(float(np.asarray(geom.drop_inner)), inner, rtol=1e-6)
    # the outer race (concave, radius R) around the slotted ball: R - sqrt(R^2 - e^2) is the rim's
    # sagitta, r_b - sqrt(r_b^2 - e^2) the pit's: check against both circles' chords directly
    e = width / 2
    want_outer = (RB - math.sqrt(RB**2 - e**2)) - (R_OUT - math.sqrt(R_OUT**2 - e**2))
    np.testing.assert_allclose(float(np.asarray(geom.drop_outer)), want_outer, rtol=1e-12)
    # first order: L^2 / (8 R_x) with the contacts' rolling radii (Harris)
    inner_c, outer_c = brg.race_contacts(B)
    np.testing.assert_allclose(
        float(np.asarray(geom.drop_inner)),
        width**2 / (8 * float(inner_c.rolling_radius)),
        rtol=0.02,
    )
    np.testing.assert_allclose(
        float(np.asarray(geom.drop_outer)),
        width**2 / (8 * float(outer_c.rolling_radius)),
        rtol=0.02,
    )


# ----------------------------------------------------------------------------- kinematics


def depth_history(d, omega, ts):
    geom = defects.defect_geometry(B, d)

    def depth(t):
        kin = brg.kinematics(B, (geom,), omega * t)
        cj, sj = brg.ball_directions(B, kin.cage_cos, kin.cage_sin)
        approach = brg.ball_approaches(B, (geom,), kin, d.bearing, 0.0, 0.0, cj, sj)
        return -(approach + B.radial_clearance)

    return np.asarray(jax.vmap(depth)(jnp.asarray(ts)))


def entries(inside):
    """Count of windows entered (False -> True) over a (t,) boolean history."""
    return int(np.sum(~inside[:-1] & inside[1:]))


def test_outer_race_defect_is_passed_at_bpfo_and_stays_in_the_housing():
    omega, seconds = 100.0, 2.0
    ts = np.linspace(0.0, seconds, 400001)
    depth = depth_history(defect("outer", 2e-3), omega, ts)  # (t, N)
    fr = brg.characteristic_frequencies(B, omega)
    passes = entries(depth.max(axis=1) > 0)
    assert abs(passes - fr.ball_pass_outer * seconds) <= 1  # BPFO = N f_cage passes per second
    # each ball passes at the cage frequency, always at the same place (-pi/2 in the housing)
    for j in range(B.n_balls):
        assert abs(entries(depth[:, j] > 0) - fr.cage * seconds) <= 1
    cage = B.initial_cage_angle + float(raceways.cage_speed_ratio(B)) * omega * ts
    theta = cage[:, None] + 2 * np.pi * np.arange(B.n_balls) / B.n_balls
    where = np.angle(np.exp(1j * theta[depth > 0]))
    half = float(defects.defect_half_angle(B, defect("outer", 2e-3)))
    assert np.all(np.abs(where + np.pi / 2) < half + 1e-9)


def test_ball_defect_strikes_both_races_twice_per_spin_and_turns_with_the_cage():
    omega, seconds = 100.0, 2.0
    ts = np.linspace(0.0, seconds, 800001)
    d = defect("ball", 1e-3, ball=3)
    depth = depth_history(d, omega, ts)
    assert np.all(depth[:, [j for j in range(B.n_balls) if j != 3]] == 0)  # only ball 3
    hit = depth[:, 3]
    geom = defects.defect_geometry(B, d)
    fr = brg.characteristic_frequencies(B, omega)
    strikes_out = entries(np.isclose(hit, float(np.asarray(geom.drop_outer))))
    strikes_in = entries(np.isclose(hit, float(np.asarray(geom.drop_inner))))
    assert abs(strikes_out - fr.ball_spin * seconds) <= 1  # BSF against the outer race
    assert abs(strikes_in - fr.ball_spin * seconds) <= 1  # and against the inner race
    # the pit's spin angle advances at BSF/f per shaft radian: the closed form d_m/(2D)(1-g^2)
    g = B.ball_diameter / B.pitch_diameter
    assert np.isclose(
        raceways.spin_ratio(B), B.pitch_diameter / (2 * B.ball_diameter) * (1 - g**2), rtol=1e-14
    )


def test_several_defects_add_and_stay_on_their_own_bearing():
    omega = 120.0
    several = (defect("inner"), defect("outer", bearing="A"), defect("ball", 8e-4, ball=2))
    geoms = tuple(defects.defect_geometry(B, d) for d in several)
    law = brg.contact_law(B, omega)
    rel_a, rel_b = jnp.array([2e-6, -1.5e-5]), jnp.array([-1e-6, -1.7e-5])
    for t in np.linspace(0, 0.05, 41):
        kin = brg.kinematics(B, geoms, omega * t)
        fa, fb = bearing_pair_forces(B, geoms, law, kin, rel_a, rel_b)
        # A sees only its outer-race defect; B the sum of its two
        only_a = brg.kinematics(B, geoms[1:2], omega * t)
        np.testing.assert_allclose(
            fa, jnp.stack(brg.bearing_force(B, geoms[1:2], law, only_a, "A", *rel_a)), rtol=1e-13
        )
        cj, sj = brg.ball_directions(B, kin.cage_cos, kin.cage_sin)
        both = brg.ball_approaches(B, geoms, kin, "B", rel_b[0], rel_b[1], cj, sj)
        singles = [
            brg.ball_approaches(
                B, (g,), brg.kinematics(B, (g,), omega * t), "B", rel_b[0], rel_b[1], cj, sj
            )
            for g in (geoms[0], geoms[2])
        ]
        base = rel_b[0] * cj + rel_b[1] * sj - B.radial_clearance
        np.testing.assert_allclose(both - base, sum(s - base for s in singles), atol=1e-18)
        assert np.isfinite(np.asarray(fb)).all()


# ----------------------------------------------------------------------------- parameters


def test_extra_defects_are_paths_described_and_validated():
    p = dataclasses.replace(P, extra_defects=(defect("ball", 5e-4, bearing="A"),))
    assert "extra_defects.0.width" in jaxrotor.leaf_paths(p)
    assert jaxrotor.get(p, "extra_defects.0.width") == 5e-4
    q = jaxrotor.replace(p, "extra_defects.0.width", 7e-4)
    assert jaxrotor.get(q, "extra_defects.0.width") == 7e-4 and q.extra_defects[0].kind == "ball"
    d = jaxrotor.describe(p)
    assert d["extra_defects.0.kind"]["value"] == "ball"
    assert d["extra_defects.0.bearing"]["value"] == "A"
    assert jaxrotor.healthy(p).extra_defects[0].width == 0.0
    with pytest.raises(jaxrotor.ParameterError, match=r"extra_defects\.0\.width"):
        jaxrotor.validate(jaxrotor.replace(p, "extra_defects.0.width", -1e-3))
    with pytest.raises(jaxrotor.ParameterError, match=r"extra_defects\.0\.ball"):
        jaxrotor.validate(jaxrotor.replace(p, "extra_defects.0.ball", 8))
    with pytest.raises(jaxrotor.ParameterError, match=r"defect\.kind"):
        jaxrotor.validate(jaxrotor.replace(P, "defect.kind", "cage"))
    with pytest.raises(jaxrotor.ParameterError, match=r"defect\.bearing"):
        jaxrotor.validate(jaxrotor.replace(P, "defect.bearing", "C"))


def test_labels_of_the_new_families_parse_back():
    for line in (
        analysis.Line(k=3, m=-1),
        analysis.Line(b=2),
        analysis.Line(b=4, c=-1),
        analysis.Line(n=1, m=2),
    ):
        assert analysis.parse_line(line.label) == line
    f = analysis.fault_frequencies(B, 100.0)
    assert np.isclose(analysis.line_frequency("2f_b-f_cage", B, 100.0), 2 * f["f_b"] - f["f_cage"])


# ----------------------------------------------------------------------------- spectra

SHORT: dict = {"transient_seconds": 0.3, "record_seconds": 0.5}


def fault_lines(params, speed=100.0, channel="disk_y"):
    res = jaxrotor.simulate(params, speed, protocol=jaxrotor.make_protocol(speed, **SHORT))
    x, t = np.asarray(res.channels[channel]), np.asarray(res.absolute_time)
    kinds = jaxrotor.model.params.defect_kinds(params)
    return res, lattice.line_peaks(x, t, res.sample_rate, params.bearing, speed, kinds=kinds)


def family_amplitude(x, t, params, labels, speed=100.0):
    """RMS over ``labels`` of the line amplitudes of the record x(t)."""
    return math.sqrt(
        sum(
            analysis.line_amplitude(x, t, analysis.line_frequency(lab, params.bearing, speed)) ** 2
            for lab in labels
        )
    )


def disk_y(res):
    return np.asarray(res.channels["disk_y"]), np.asarray(res.absolute_time)


def test_outer_race_defect_in_the_load_zone_excites_bpfo_far_more_than_at_the_top():
    """BPFO is also the healthy bearing's varying-compliance frequency, so the defect is shown
    against the healthy bearing at the same lines: the lines of the difference of the records."""
    bpfo = [f"{k}Nf_cage" for k in range(1, 7)]
    bottom = jaxrotor.paper_parameters(defect_kind="outer")  # at -pi/2: under the load
    top = jaxrotor.replace(bottom, "defect.initial_angle", math.pi / 2)
    healthy = jaxrotor.healthy(bottom)
    runs = {}
    for name, p in (("bottom", bottom), ("top", top), ("healthy", healthy)):
        runs[name], peaks = fault_lines(p)
        if name == "bottom":  # its largest line is a BPFO harmonic
            assert analysis.parse_line(peaks[0].label or "f").k > 0, peaks[:3]
    (xh, t) = disk_y(runs["healthy"])
    total = {k: family_amplitude(disk_y(r)[0], t, bottom, bpfo) for k, r in runs.items()}
    excess = {k: family_amplitude(disk_y(runs[k])[0] - xh, t, bottom, bpfo) for k in runs}
    assert total["bottom"] > 5 * total["top"], total  # with the varying compliance in both
    # the defect's own lines: in the load zone they are 4x the healthy bearing's whole BPFO
    # family; at the top (the unbalance's 3 N never lifts the shaft off its 170 N weight) the
    # balls pass the defect unloaded and the record is the healthy one
    assert excess["bottom"] > 4 * total["healthy"], (excess, total)
    assert excess["top"] < 1e-6 * excess["bottom"], excess


def test_ball_defect_spectrum_is_the_bsf_family_with_cage_sidebands():
    p = jaxrotor.paper_parameters(defect_kind="ball")
    res, peaks = fault_lines(p)
    fault = [pk for pk in peaks if pk.label and analysis.parse_line(pk.label).b != 0]
    healthy = [pk for pk in peaks if pk.label and analysis.parse_line(pk.label).b == 0]
    assert fault and fault[0].amplitude > healthy[0].amplitude  # the largest lines are BSF's
    assert any(analysis.parse_line(str(pk.label)).c != 0 for pk in fault[:5])  # cage sidebands
    assert all(analysis.parse_line(str(pk.label)).b % 2 == 0 for pk in fault[:5])  # 2 strikes/spin
    h = jaxrotor.healthy(p)
    res_h, _ = fault_lines(h)
    family = [f"{2 * b}f_b" for b in range(1, 5)] + [f"{2 * b}f_b-f_cage" for b in range(1, 5)]
    x, t = disk_y(res)
    assert family_amplitude(x, t, p, family) > 5 * family_amplitude(disk_y(res_h)[0], t, h, family)


def test_cli_defect_flags(tmp_path, capsys):
    out = tmp_path / "outer"
    argv = ["simulate", "--defect", "outer", "--transient-seconds", "0.3", "--record", "0.5"]
    assert cli.main([*argv, "--no-plot", "--quiet", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    named = [pk for pk in summary["peaks"]["disk_y"] if pk["label"]]
    assert analysis.parse_line(named[0]["label"]).k > 0  # a BPFO line
    assert summary["paper_parameters"]["defect.kind"]["value"] == "outer"
    assert "station_a_y" not in summary["peaks"]
    code = cli.main([*argv[:1], "--defect", "rim@B", "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert code == 2 and "--defect" in err and "allowed" in err
    code = cli.main([*argv[:1], "--defect", "ball,ball=12", "--out", str(tmp_path / "y")])
    err = capsys.readouterr().err
    assert code == 2 and "defect.ball" in err


# ----------------------------------------------------------------------------- the components


def test_each_kind_is_a_registered_component_and_an_unknown_one_is_an_error():
    from jaxrotor.lines import lattice
    from jaxrotor.model import choices, defects, params

    assert tuple(defects.KINDS) == choices.DEFECT_KINDS
    for name in ("cage", "Inner", None):
        with pytest.raises(jaxrotor.ParameterError, match="allowed"):
            defects.kind(name)  # pyright: ignore[reportArgumentType]
    bad = dataclasses.replace(P, defect=dataclasses.replace(P.defect, kind="cage"))
    with pytest.raises(jaxrotor.ParameterError, match="kind"):
        params.validate(bad)
    with pytest.raises(jaxrotor.ParameterError, match="allowed"):
        lattice.family_lines(B, 100.0, ("cage",), 500.0, 1, 1)
    with pytest.raises(jaxrotor.ParameterError, match="allowed"):
        analysis.candidate_lines(B, 100.0, 500.0, kinds=("cage",))


def test_each_kinds_strike_line_and_turn_rate_are_the_textbook_ones():
    """BPFI = N f/2 (1 + g), BPFO = N f/2 (1 - g), BSF = d_m/(2 D) (1 - g^2) f, g = D/d_m
    (radial contact), written out here; a ball's pit strikes twice per spin."""
    from jaxrotor.model import defects

    speed = 137.0
    f = speed / (2 * math.pi)
    g = B.ball_diameter / B.pitch_diameter
    bsf = B.pitch_diameter / (2 * B.ball_diameter) * (1 - g * g) * f
    want = {"inner": B.n_balls * f / 2 * (1 + g), "outer": B.n_balls * f / 2 * (1 - g)}
    want["ball"] = 2 * bsf
    for name, kind in defects.KINDS.items():
        line = analysis.Line(*kind.strike_line)
        assert float(line.frequency(B, speed)) == pytest.approx(want[name], rel=1e-12)
    turn = {name: float(k.turn_ratio(B)) for name, k in defects.KINDS.items()}
    assert turn == pytest.approx({"inner": 1.0, "outer": 0.0, "ball": bsf / f}, rel=1e-12)
    assert defects.kind("outer").default_initial_angle == pytest.approx(-math.pi / 2)


def test_a_kinds_window_radius_is_the_surface_it_lies_on():
    from jaxrotor.model import defects

    radius = {name: float(k.window_radius(B)) for name, k in defects.KINDS.items()}
    assert radius == pytest.approx({"inner": R_IN, "outer": R_OUT, "ball": RB}, rel=1e-12)
