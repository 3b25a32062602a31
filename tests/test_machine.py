"""The machine assembly (jaxrotor.model.shaft, components, machine, machine_file) against
independent references: beam closed forms, a gyroscopic disk's whirl, a published example, and the
paper's Eq. 18 model it must reproduce."""

from __future__ import annotations

import json
import math
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.optimize import brentq

import jaxrotor
from jaxrotor.linear import modal
from jaxrotor.model import catalogue, machines
from jaxrotor.model import machine as mc
from jaxrotor.model.components import Disk, LinearBearing
from jaxrotor.model.machine_file import MachineFileError, from_dict, load
from jaxrotor.model.shaft import ShaftElement

ROOT = Path(__file__).parent.parent
EXAMPLES = ROOT / "examples" / "machines"
E, G_SHEAR, RHO = 211e9, 81.2e9, 7810.0  # steel of Friswell et al. 2010, Example 5.9.1
STIFF = 1e13  # N/m: a pinned support


def uniform_shaft(n, length=1.0, d=0.05, rho=RHO, **kw) -> tuple:
    return tuple(ShaftElement(length / n, d, 0.0, E, G_SHEAR, rho, i, **kw) for i in range(n))


def lateral_rad_s(machine, speed=0.0, count=6):
    _, found = mc.machine_modes(machine, speed)
    return 2 * np.pi * found.modes.frequency_hz[:count], found


def distinct(values, tol=1e-6):
    out = []
    for v in values:
        if not out or abs(v - out[-1]) > tol * v:
            out.append(v)
    return np.array(out)


# ----------------------------------------------------------------------------- beams


def test_element_mass_is_the_shafts_and_rigid_motion_costs_no_strain():
    e = ShaftElement(0.3, 0.06, 0.02, E, G_SHEAR, RHO, 0)
    m, g, k = (np.asarray(a) for a in e.matrices())
    area = math.pi * (0.06**2 - 0.02**2) / 4
    x_translation = np.array([1, 0, 0, 0, 1, 0, 0, 0], float)
    assert x_translation @ m @ x_translation == pytest.approx(RHO * area * 0.3, rel=1e-12)
    # a rigid rotation about y: x = theta_y z with theta_y the slope, z = 0 and L
    rigid = np.array([0, 0, 0, 1, 0.3, 0, 0, 1], float)
    np.testing.assert_allclose(k @ rigid, 0.0, atol=1e-6 * np.abs(k).max())
    np.testing.assert_allclose(g, -g.T, atol=0)  # gyroscopic: skew
    np.testing.assert_allclose(m, m.T, atol=0)
    np.testing.assert_allclose(k, k.T, atol=1e-9 * np.abs(k).max())


def pinned_pinned(n_elem, **kw):
    els = uniform_shaft(n_elem, **kw)
    sup = (LinearBearing(STIFF, STIFF, node=0), LinearBearing(STIFF, STIFF, node=n_elem))
    return mc.Machine(elements=els, supports=sup, shaft_nodes=n_elem + 1)


def test_pinned_pinned_euler_bernoulli_closed_form():
    """w_n = (n pi / L)^2 sqrt(E I / rho A) without shear and rotary inertia (Euler-Bernoulli)."""
    m = pinned_pinned(24, shear=False, rotary_inertia=False, gyroscopic=False)
    got = distinct(lateral_rad_s(m, count=8)[0])[:3]
    d, L = 0.05, 1.0
    area, inertia = math.pi * d**2 / 4, math.pi * d**4 / 64
    want = [(k * math.pi / L) ** 2 * math.sqrt(E * inertia / (RHO * area)) for k in (1, 2, 3)]
    np.testing.assert_allclose(got, want, rtol=2e-5)


def test_pinned_pinned_timoshenko_exact_frequency_equation():
    """The exact Timoshenko frequencies of a simply supported beam (Timoshenko 1921): for
    k = n pi / L, E I k^4 - rho A w^2 - (rho I + rho E I / (kappa G)) k^2 w^2
    + rho^2 I w^4 / (kappa G) = 0, lower root; a thick shaft, where shear matters."""
    d, L = 0.2, 1.0  # L/d = 5
    m = pinned_pinned(80, d=d, length=L, gyroscopic=False)
    got = distinct(lateral_rad_s(m, count=8)[0])[:3]
    area, inertia = math.pi * d**2 / 4, math.pi * d**4 / 64
    nu = E / (2 * G_SHEAR) - 1
    kappa = 6 * (1 + nu) / (7 + 6 * nu)
    want, euler = [], []
    for n in (1, 2, 3):
        k = n * math.pi / L
        a = RHO**2 * inertia / (kappa * G_SHEAR)
        b = -(RHO * area + (RHO * inertia + RHO * E * inertia / (kappa * G_SHEAR)) * k**2)
        c = E * inertia * k**4
        want.append(math.sqrt((-b - math.sqrt(b * b - 4 * a * c)) / (2 * a)))
        euler.append(k**2 * math.sqrt(E * inertia / (RHO * area)))
    np.testing.assert_allclose(got, want, rtol=1e-4)  # converges as h^2 (20, 40, 80 elements)
    assert got[2] < 0.8 * euler[2]  # the correction is large here: the test can tell


def test_free_free_euler_bernoulli_closed_form():
    """Free-free: beta_n L = 4.730041, 7.853205, 10.995608 (cos bL cosh bL = 1), the rigid-body
    modes left out."""
    els = uniform_shaft(30, shear=False, rotary_inertia=False, gyroscopic=False)
    m = mc.Machine(elements=els, shaft_nodes=31)
    w = lateral_rad_s(m, count=12)[0]
    got = distinct(w[w > 1.0])[:3]  # the rigid-body modes are zeros to rounding
    bracket = ((4, 5), (7, 8), (10.5, 11.5))
    roots: list = [brentq(lambda x: math.cos(x) * math.cosh(x) - 1, a, b) for a, b in bracket]
    d = 0.05
    area, inertia = math.pi * d**2 / 4, math.pi * d**4 / 64
    want = [r**2 * math.sqrt(E * inertia / (RHO * area)) for r in roots]
    np.testing.assert_allclose(got, want, rtol=2e-5)


def test_gyroscopic_disk_on_a_massless_shaft_splits_forward_and_backward():
    """A disk at mid-span of a (nearly) massless simply supported shaft: translation and tilt
    decouple; the tilt stiffness is 12 E I / L, and the whirl frequencies solve
    I_d w^2 -+ I_p Omega w - k_t = 0: forward w = (I_p Omega + sqrt((I_p Omega)^2 + 4 I_d k_t))
    / (2 I_d), backward with -I_p Omega; the translation sqrt(48 E I / (m L^3))."""
    L, d = 0.8, 0.04
    els = uniform_shaft(2, length=L, d=d, rho=RHO * 1e-9)
    mass, i_d, i_p = 20.0, 0.15, 0.28
    disk = Disk(mass, i_d, i_p, 0.0, 0.0, 1)
    sup = (LinearBearing(STIFF, STIFF, node=0), LinearBearing(STIFF, STIFF, node=2))
    m = mc.Machine(elements=els, disks=(disk,), supports=sup, shaft_nodes=3)
    inertia = math.pi * d**4 / 64
    k_t, k_x = 12 * E * inertia / L, 48 * E * inertia / L**3
    omega = 600.0
    w, found = lateral_rad_s(m, omega, count=4)
    fwd = (i_p * omega + math.sqrt((i_p * omega) ** 2 + 4 * i_d * k_t)) / (2 * i_d)
    bwd = (-i_p * omega + math.sqrt((i_p * omega) ** 2 + 4 * i_d * k_t)) / (2 * i_d)
    translation = math.sqrt(k_x / mass)
    # the shear of the short elements softens the reference slightly: within 0.5 %
    want = sorted([translation, translation, fwd, bwd])
    np.testing.assert_allclose(w, want, rtol=5e-3)
    tilt = {round(float(x), 6): wh for x, wh in zip(w, found.whirl[:4], strict=True)}
    assert tilt[round(float(w[np.argmin(abs(w - fwd))]), 6)] == "forward"
    assert tilt[round(float(w[np.argmin(abs(w - bwd))]), 6)] == "backward"


# ----------------------------------------------------------------------------- published example

FRISWELL = {  # Friswell et al. 2010, Example 5.9.1 [rad/s]
    0.0: [86.66, 86.66, 274.31, 274.31, 650.41, 716.78],
    4000 * 2 * math.pi / 60: [85.39, 87.80, 251.78, 294.71, 600.18, 650.41],
}


@pytest.mark.parametrize("speed", sorted(FRISWELL))
def test_friswell_example_5_9_1(speed):
    m = load(EXAMPLES / "friswell_5_9_1.toml")
    lin, found = mc.machine_modes(m, speed)
    rows = mc.modes_table(lin, found)["modes"][:6]
    got = [r["frequency_rad_s"] for r in rows]
    np.testing.assert_allclose(got, FRISWELL[speed], rtol=1e-3)
    undamped = [r["undamped_frequency_rad_s"] for r in rows]
    np.testing.assert_allclose(undamped, got, rtol=1e-9)  # an undamped machine
    if speed > 0:
        assert [r["whirl"] for r in rows[:4]] == ["backward", "forward", "backward", "forward"]


def test_modes_command_reads_the_example(capsys):
    import json

    from jaxrotor.cli import main

    code = main(
        ["modes", "--machine", str(EXAMPLES / "friswell_5_9_1.toml"), "--speed", "0", "--json"]
    )
    assert code == 0
    rows = json.loads(capsys.readouterr().out)["modes"][:6]
    np.testing.assert_allclose([r["frequency_rad_s"] for r in rows], FRISWELL[0.0], rtol=1e-3)
    assert all("undamped_frequency_hz" in r and "log_decrement" in r for r in rows)


# ----------------------------------------------------------------------------- the paper's machine


def test_paper_machine_is_eq_18():
    """The assembly of point masses, springs, ball bearings and the damper gives Eq. 18 written
    out by hand here (the shaft springs k, the dampers c and c_o, the unbalance m_r e w^2, the
    retainer spring, gravity), with the supports' own forces (tested against Hertz, Reynolds
    and quadrature in test_bearing and test_damper), for the three damper layouts at random
    states."""
    rng = np.random.default_rng(1)
    t, w = 0.0123, 100.0
    for location in ("none", "A", "B"):
        p = jaxrotor.paper_parameters(sfd_location=location)
        r, s = p.rotor, p.damper
        m = machines.paper(p)
        names = mc.coordinate_names(m)
        n = len(names)
        q = -1e-5 + 2e-6 * rng.standard_normal(n)
        v = 1e-3 * rng.standard_normal(n)
        model = mc.build_model(m, w)
        got = np.asarray(jax.jit(mc.vector_field)(t, jnp.concatenate([q, v]), model))[n:]
        seen = mc.observe_supports(model, t, jnp.asarray(q), jnp.asarray(v))
        bearing = {b: np.array([seen[f"bearing_{b}_fx"], seen[f"bearing_{b}_fy"]]) for b in "ab"}
        bodies = ("disk", "station_a", "station_b", "journal")[: 3 if location == "none" else 4]
        at = {b: slice(names.index(f"{b}_x"), names.index(f"{b}_x") + 2) for b in bodies}
        x = {k: q[i] for k, i in at.items()}
        xv = {k: v[i] for k, i in at.items()}
        g = np.array([0.0, -r.gravity])
        phi = w * t
        me = r.disk_mass * r.unbalance_eccentricity
        want = np.zeros(n)
        want[at["disk"]] = (
            -r.disk_damping * xv["disk"]
            - r.shaft_stiffness * (2 * x["disk"] - x["station_a"] - x["station_b"])
            + me * w**2 * np.array([np.cos(phi), np.sin(phi)])
        ) / r.disk_mass + g
        stations = (("a", "station_a", r.station_mass_a), ("b", "station_b", r.station_mass_b))
        for b, name, mass in stations:
            want[at[name]] = (
                -r.station_damping * xv[name]
                - r.shaft_stiffness * (x[name] - x["disk"])
                + bearing[b]
            ) / mass + g
        if location != "none":
            film = np.array([seen["damper_fx"], seen["damper_fy"]])
            outer = -bearing[location.lower()]  # the outer race's reaction on the journal
            want[at["journal"]] = (
                outer + film - s.retainer_stiffness * x["journal"]
            ) / s.journal_mass + g
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-11 * np.max(np.abs(want)))


def test_paper_machine_modes_equal_the_lumped_model():
    p = jaxrotor.paper_parameters(sfd_location="B")
    _, want = modal.system_modes(p, 150.0)
    _, got = mc.machine_modes(machines.paper(p), 150.0)
    np.testing.assert_allclose(got.modes.frequency_hz, want.frequency_hz, rtol=1e-9)
    np.testing.assert_allclose(got.modes.damping_ratio, want.damping_ratio, rtol=1e-7)


def test_simulate_command_on_the_paper_file_gives_the_same_peaks(tmp_path):
    import json

    from jaxrotor.cli import main

    flags = ["--transient-seconds", "0.01", "--record", "0.13", "--quiet"]
    assert main(["simulate", *flags, "--no-plot", "--out", str(tmp_path / "a")]) == 0
    machine = ["--machine", str(EXAMPLES / "paper.toml")]
    assert main(["simulate", *flags, *machine, "--out", str(tmp_path / "b")]) == 0
    a = json.loads((tmp_path / "a" / "summary.json").read_text())["peaks"]
    b = json.loads((tmp_path / "b" / "summary.json").read_text())["peaks"]
    for channel in ("disk_y", "station_b_y"):
        assert [x["label"] for x in a[channel]] == [x["label"] for x in b[channel]]
        for x, y in zip(a[channel], b[channel], strict=True):
            assert y["amplitude_m"] == pytest.approx(x["amplitude_m"], rel=1e-9)
            assert y["frequency_hz"] == pytest.approx(x["frequency_hz"], rel=1e-12)


def test_sweep_of_the_paper_file_is_the_sweep_of_the_paper_rig_and_resumes(tmp_path):
    """``sweep --machine paper.toml`` and ``sweep`` (the paper's rig, no damper) are one path:
    the same records and peaks (relative 1e-9: the file's values are the parameters' to the
    last digit or two, as the unbalance m e); a case holds the peaks ``simulate`` writes at
    that speed (relative 1e-9: the batched traced run against the chunked one); a rerun skips
    the finished cases, and ``--sfd`` is refused beside a machine file."""
    import json

    from jaxrotor.cli import main

    flags = ["--transient-seconds", "0.01", "--record", "0.13", "--speeds", "100,130"]
    machine = ["--machine", str(EXAMPLES / "paper.toml")]
    out, rig = tmp_path / "sweep", tmp_path / "rig"
    assert main(["sweep", *flags, *machine, "--out", str(out)]) == 0
    assert main(["sweep", *flags, "--out", str(rig)]) == 0
    assert (out / "waterfall_machine_L1mm.png").exists()
    assert (rig / "waterfall_none_L1mm.png").exists()
    for speed in (100, 130):
        stem = f"speed-{speed}_defect.width-0.001"
        case = json.loads((out / "cases" / f"machine_{stem}.json").read_text())
        paper = json.loads((rig / "cases" / f"none_{stem}.json").read_text())
        assert case["status"] == paper["status"] == "ok"
        assert set(case["peaks"]) == set(paper["peaks"])
        for channel, rows in paper["peaks"].items():
            if not isinstance(rows, list):
                assert case["peaks"][channel] == rows  # the notes, the bearing map
                continue
            assert [x["label"] for x in case["peaks"][channel]] == [x["label"] for x in rows]
            for x, y in zip(case["peaks"][channel], rows, strict=True):
                assert x["amplitude_m"] == pytest.approx(y["amplitude_m"], rel=1e-9)
        with (
            np.load(out / "cases" / f"machine_{stem}.npz") as a,
            np.load(rig / "cases" / f"none_{stem}.npz") as b,
        ):
            assert sorted(a.files) == sorted(b.files)
            for k in a.files:
                scale = float(np.max(np.abs(b[k]))) or 1.0
                np.testing.assert_allclose(a[k], b[k], rtol=0, atol=1e-9 * scale)
    one = tmp_path / "simulate-130"
    args = ["simulate", *flags[:4], "--speed", "130", "--quiet", "--no-plot"]
    assert main([*args, "--out", str(one)]) == 0
    want = json.loads((one / "summary.json").read_text())["peaks"]["disk_y"]
    got = paper["peaks"]["disk_y"]
    assert [x["label"] for x in got] == [x["label"] for x in want]
    for x, y in zip(want, got, strict=True):
        assert y["amplitude_m"] == pytest.approx(x["amplitude_m"], rel=1e-9)
    first = out / "cases" / "machine_speed-100_defect.width-0.001.json"
    stamp = first.stat().st_mtime_ns
    assert main(["sweep", *flags, *machine, "--out", str(out)]) == 0
    assert first.stat().st_mtime_ns == stamp
    assert main(["sweep", *flags, *machine, "--sfd", "B", "--out", str(out)]) == 2


def test_uncertainty_on_a_machine_gives_each_samples_paper_path_amplitudes():
    """``uncertainty.propagate`` of a machine: each sample of the paper's machine (its unbalance
    varied, each run from its own equilibrium in a batch, the lines placed at its reference
    bearing's frequencies by default) has the 1x and f_i amplitudes of ``simulate`` of the
    paper's parameters at that unbalance (relative 1e-9); the command refuses the paper's
    --vary paths beside a machine file, naming the machine's."""
    from jaxrotor.cli import main
    from jaxrotor.gradients import uncertainty as unc
    from jaxrotor.lines import analysis

    machine = load(EXAMPLES / "paper.toml")
    proto = jaxrotor.make_protocol(100.0, transient_seconds=0.01, record_seconds=0.13)
    bearing = jaxrotor.paper_parameters().bearing
    vary = {"masses.0.unbalance": (5e-7, 2e-6)}  # [kg m]
    got = unc.propagate(
        machine, 100.0, vary, ["f", "f_i"], channel="disk_y", n_samples=2, batch_size=2,
        protocol=proto,
    )  # fmt: skip
    p = jaxrotor.paper_parameters()
    for i, unbalance in enumerate(got.samples["masses.0.unbalance"]):
        e = float(unbalance) / float(p.rotor.disk_mass)
        res = jaxrotor.simulate(
            jaxrotor.replace(p, "rotor.unbalance_eccentricity", e), 100.0, protocol=proto
        )
        x, t = np.asarray(res.channels["disk_y"]), np.asarray(res.absolute_time)
        for line in ("f", "f_i"):
            f = float(analysis.line_frequency(line, bearing, 100.0))
            want = float(analysis.line_amplitude(x, t, f))
            assert got.amplitudes[line][i] == pytest.approx(want, rel=1e-9)
    assert main(["uncertainty", "--machine", str(EXAMPLES / "paper.toml"), "--quiet"]) == 2


def test_identify_command_on_a_machine_recovers_a_synthetic_unbalance(tmp_path):
    """``identify --machine``: targets made by the machine at a known unbalance (2e-4 kg m;
    the file's is 3e-4) are fitted back within the fit's standard error, by jacfwd through the
    machine's runs from their equilibria; --free must name the machine's leaves."""
    import json

    from jaxrotor.cli import main
    from jaxrotor.gradients import identify as ide

    machine = load(EXAMPLES / "paper.toml")
    truth = 2.0e-4
    wanted = [
        ide.Target("f", "disk_y", 100.0, 1.0, 1.0),
        ide.Target("f_i", "station_b_y", 100.0, 1.0, 1.0),
    ]
    predict = ide.predictor(
        machine, ("masses.0.unbalance",), wanted, transient_seconds=0.05, min_record=0.2
    )
    amps = np.asarray(predict(jnp.log(jnp.array([truth]))))
    targets = [
        t._replace(amplitude=float(a), sigma=0.01 * float(a))
        for t, a in zip(wanted, amps, strict=True)
    ]
    path = tmp_path / "targets.json"
    path.write_text(json.dumps(ide.target_dicts(targets)))
    base = ["identify", "--machine", str(EXAMPLES / "paper.toml"), "--targets", str(path)]
    flags = ["--transient-seconds", "0.05", "--record", "0.2", "--quiet"]
    out = tmp_path / "fit"
    assert main([*base, *flags, "--free", "masses.0.unbalance", "--out", str(out)]) == 0
    fit = json.loads((out / "identify.json").read_text())
    assert fit["machine"]["file"].endswith("paper.toml")
    value = fit["fitted"]["masses.0.unbalance"]
    assert abs(value["value"] - truth) < value["stderr"]
    assert main([*base, *flags, "--out", str(tmp_path / "bad")]) == 2  # the paper's --free


# ----------------------------------------------------------------------------- gradients


def test_gradient_reaches_a_shaft_diameter():
    """d(first natural frequency)/d(diameter) through the assembly, against central finite
    differences (the modes themselves are numpy: the gradient of the lowest eigenvalue of
    M^-1 K by jax.grad of a symmetric generalised eigenproblem)."""
    base = load(EXAMPLES / "friswell_5_9_1.toml")

    def lowest(d):
        els = tuple(
            type(e)(
                e.length, d, e.inner_diameter, e.youngs_modulus, e.shear_modulus, e.density, e.node
            )
            for e in base.elements
        )
        mats = mc.linear_matrices(mc.Machine(**{**base.__dict__, "elements": els}))
        chol = jnp.linalg.cholesky(mats.mass)
        inv = jnp.linalg.inv(chol)
        return jnp.linalg.eigvalsh(inv @ mats.stiffness @ inv.T)[0]

    d0, h = 0.05, 1e-6
    grad = jax.jit(jax.grad(lowest))(d0)
    value = jax.jit(lowest)
    fd = (value(d0 + h) - value(d0 - h)) / (2 * h)
    assert float(grad) == pytest.approx(float(fd), rel=1e-6)


# ----------------------------------------------------------------------------- files and catalogue


def test_machine_file_errors_name_the_key_value_and_range():
    good = {
        "point": [{"name": "m", "mass": 1.0}],
        "spring": [{"nodes": ["m", "ground"], "stiffness": 1e6}],
    }
    from_dict(good)
    cases = [
        (
            {**good, "spring": [{"nodes": ["m", "ground"], "stiffnes": 1e6}]},
            "unknown key 'stiffnes'",
        ),
        ({**good, "point": [{"name": "m", "mass": -1.0}]}, "mass = -1.0 [kg]; allowed: > 0"),
        ({**good, "spring": [{"nodes": ["x", "ground"]}]}, "node 'x'; allowed"),
        (
            {"bearing": [{"type": "magnetic", "node": 0}]},
            "type = 'magnetic'; allowed: 'linear', 'ball'",
        ),
        (
            {"shaft": [{"length": 0.1, "outer_diameter": 0.05, "material": "steel"}]},
            "material = 'steel'",
        ),
        ({"colour": "red"}, "unknown key 'colour'"),
        (
            {**good, "damper": [{"journal": "m", "inertia": "yes"}]},
            "inertia = 'yes'; allowed: true or false",
        ),
    ]
    for doc, words in cases:
        with pytest.raises(MachineFileError, match=words.replace("(", r"\(").replace("[", r"\[")):
            from_dict(doc, "m.toml")


def test_catalogue_bearings_give_their_known_fault_frequencies():
    """CWRU's 6205 and 6203: BPFI 5.4152 and 4.9469 x shaft (the bearing data's table)."""
    for name, bpfi in (("6205", 5.4152), ("6203", 4.9469)):
        g = catalogue.entry(name)
        ratio = g["n_balls"] / 2 * (1 + g["ball_diameter"] / g["pitch_diameter"])
        assert ratio == pytest.approx(bpfi, rel=2e-4), name
    for name in catalogue.designations():
        e = catalogue.entry(name)
        assert (
            e["bore"] + e["ball_diameter"]
            < e["pitch_diameter"]
            < e["outside_diameter"] - e["ball_diameter"]
        )
    # ISO 5753-1, bore over 24 incl. 30 mm: CN 5-20 um
    assert catalogue.diametral_clearance(0.025, "CN") == pytest.approx((5e-6, 20e-6), rel=1e-12)
    with pytest.raises(jaxrotor.ParameterError, match="catalogue = '6299'"):
        catalogue.entry("6299")


def test_overhung_example_runs_and_its_defect_lines_are_its_own_bearings():
    m = load(EXAMPLES / "overhung.toml")
    # the gyroscopic split, from the state matrix the step check compiles anyway (the balls at
    # shaft angle 0): the two lowest modes whirl in opposite senses
    _, a, _ = mc._start(m, 300.0)
    lam, vec = np.linalg.eig(np.asarray(a))
    lam = np.asarray(lam, complex)
    up = np.argsort(np.where(np.imag(lam) > 1e-6, np.imag(lam), np.inf))[:2]
    n = mc.layout(m).n_dof
    assert set(mc._translation_whirl(m, vec[:n, up])) == {"forward", "backward"}
    protocol = jaxrotor.Protocol(1e-5, 10_000, 10, 10_000, "equilibrium")
    runs = [
        jaxrotor.simulate(x, 300.0, protocol=protocol)
        for x in (m, mc.healthy(m))  # the same compiled run: a width is a leaf
    ]
    assert all(r.diagnostics["finite"] for r in runs)
    bearing = next(s.bearing for s in m.supports if getattr(s, "defects", ()))
    f_i = jaxrotor.lines.analysis.fault_frequencies(bearing, 300.0)["f_i"]
    paper_f_i = jaxrotor.lines.analysis.fault_frequencies(
        jaxrotor.paper_parameters().bearing, 300.0
    )["f_i"]
    assert abs(f_i - paper_f_i) > 5.0  # the 6206's BPFI is not the paper bearing's
    t = np.asarray(runs[0].absolute_time)
    w = np.hanning(len(t))

    def amp(run, f):  # Hann-weighted projection of the faulty bearing's node at f [Hz]
        y = np.asarray(run.channels["node4_y"])
        return abs(np.sum(w * (y - y.mean()) * np.exp(-2j * np.pi * f * t))) / np.sum(w)

    # the healthy machine has a line there too: f_i = N f - N f_cage is also a combination of
    # the unbalance and the varying compliance; the defect raises it (4.1x, measured), where a
    # defect placed on another bearing or turning at another rate would leave it as it is
    faulty, healthy = (amp(r, f_i) for r in runs)
    assert faulty > 2 * healthy, (faulty, healthy)


def test_a_diverging_machine_run_is_an_error_naming_its_time_not_nans(tmp_path, capsys):
    """The jump rig driven by an unbalance 100 times the clearance: the film force leaves its
    domain. The API raises SimulationDiverged at the first non-finite sample; the command
    says so in one line and leaves nothing."""
    from jaxrotor import cli
    from jaxrotor.errors import SimulationDiverged

    text = (EXAMPLES / "jump_rig.toml").read_text().replace("3.2e-4 ", "3.2e-1 ")
    assert "3.2e-1" in text
    machine = tmp_path / "violent.toml"
    machine.write_text(text)
    with pytest.raises(SimulationDiverged, match=r"diverged at t = .* s \(speed 1500 rad/s"):
        jaxrotor.simulate(load(machine), 1500.0, transient_seconds=0.0, record_seconds=0.02)
    out = tmp_path / "run"
    args = ["simulate", "--machine", str(machine), "--speed", "1500", "--record", "0.02"]
    assert cli.main([*args, "--transient-seconds", "0.01", "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert "diverged at t =" in err[-1] and "nothing written" in err[-1]
    assert not out.exists() or not any(out.iterdir())


def test_campbell_command_on_the_overhung_machine_splits_forward_and_backward(tmp_path, capsys):
    """`campbell --machine` on item 8's machine: the lowest pair of bending modes whirls one
    backward and one forward, and the gyroscopic coupling of the overhung disk spreads them
    apart as the speed rises (the forward one stiffened); off the critical speed (585 rad/s)
    the nonlinear runs' 1x is the linear unbalance response (within 2 %: the ball bearing's
    tangent stiffness holds for this small orbit); the files are written."""
    from jaxrotor import cli

    out = tmp_path / "campbell"
    args = ["campbell", "--machine", str(EXAMPLES / "overhung.toml"), "--speeds", "50,600,1200"]
    assert cli.main([*args, "--units", "rpm", "--out", str(out)]) == 0
    found = json.loads((out / "campbell.json").read_text())
    freqs, whirl = np.array(found["modes_hz"]), found["whirl"]
    bode = found["bode"]
    for i in (0, 2):  # 50 and 1200 rad/s
        linear, nonlinear = bode["linear"]["amplitude_m"][i], bode["nonlinear"]["amplitude_m"][i]
        assert nonlinear == pytest.approx(linear, rel=0.02), (i, linear, nonlinear)
    gaps = []
    for row, kinds in zip(freqs, whirl, strict=True):
        back, fwd = kinds.index("backward"), kinds.index("forward")  # the lowest of each
        assert row[fwd] > row[back]
        gaps.append(row[fwd] - row[back])
    # at 50 rad/s the pair is split by the ball bearings' anisotropy (gravity loads them along
    # y); the gyroscopic split grows with speed and comes to dominate it
    assert gaps[0] < gaps[1] < gaps[2] and gaps[2] - gaps[0] > 3 * gaps[0], gaps
    assert (out / "campbell.png").stat().st_size > 10_000 and (out / "bode.png").exists()
    capsys.readouterr()


# ----------------------------------------------------------------------------- design on a machine


def test_machine_sensitivities_match_central_differences():
    """d J / d p of the fault-line objective measured on a machine's own run (forward mode
    through the equilibrium and the RK4 loop) for a damper leaf and a structural one (a shaft
    spring), against central differences of concrete runs, on the paper's machine with the
    damper on B: the differences converge as h^2 onto the forward-mode value (Richardson's
    extrapolation of h and h/4 agrees closer than either)."""
    from jaxrotor.gradients import sensitivity

    m = machines.paper(jaxrotor.paper_parameters(sfd_location="B"))
    wrt = (*machines.damper_paths(m, ("radial_clearance",)), "springs.1.stiffness")
    assert wrt[0] == "supports.2.damper.radial_clearance"
    obj = sensitivity.make_objective(
        m, ("f_i-f", "f_i", "f_i+f"), transient_seconds=0.01, min_record=0.04
    )
    assert obj.channel == "station_b_y"  # the faulty bearing's node
    s = sensitivity.sensitivities(obj, m, wrt, relative_step=2e-3)
    assert s.finite_difference is not None
    for path in wrt:
        grad = s.gradient[path]
        coarse, fine = s.finite_difference[path]
        extrapolated = (16 * fine - coarse) / 15
        assert abs(fine - grad) < 0.3 * abs(coarse - grad) + 1e-9 * abs(grad), path
        assert extrapolated == pytest.approx(grad, rel=1e-5), path
        assert abs(s.normalized[path]) > 1e-3  # both leaves matter to these lines
    assert not s.warnings


def test_the_objectives_uncertainty_is_the_spread_of_its_sampled_lines():
    """sigma_J of J = sqrt(sum a_i^2) (and of their RMS) to first order against the standard
    deviation of J over lines drawn about their estimates with their sigmas (independent
    normal errors)."""
    from jaxrotor.gradients import design as dl

    estimates = {"a": (3e-7, 6e-9), "b": (1e-7, 4e-9), "c": (5e-8, 5e-9)}
    j, sigma = dl.objective_with_uncertainty(estimates, mean=True)
    rng = np.random.default_rng(1)
    draws = np.stack([a + s * rng.standard_normal(200_000) for a, s in estimates.values()])
    sampled = np.sqrt(np.mean(draws**2, axis=0))
    assert j == pytest.approx(np.sqrt(np.mean([3e-7**2, 1e-7**2, 5e-8**2])), rel=1e-12)
    assert sigma == pytest.approx(float(np.std(sampled)), rel=0.02)
    _, sigma_sum = dl.objective_with_uncertainty(estimates)  # J = sqrt(sum a_i^2)
    assert sigma_sum == pytest.approx(float(np.std(np.sqrt(np.sum(draws**2, 0)))), rel=0.02)
    assert dl.verdict((1.0, 0.1), (0.7, 0.1)) == "lower"
    assert dl.verdict((1.0, 0.1), (0.85, 0.1)) == "undecided"
    assert dl.verdict((1.0, 0.1), (1.3, 0.1)) == "higher"


def test_design_command_on_a_machine_verifies_with_uncertainty(tmp_path, capsys):
    """`design --machine` on the paper's file with the damper under B: the design, then both
    machines re-run longer and their lines fitted with their uncertainty; J's sigma is that of
    its lines; the variables are the machine's paths."""
    from jaxrotor import cli
    from jaxrotor.gradients import design as dl

    text = (EXAMPLES / "paper.toml").read_text()
    head, tail = text.rsplit('housing = "ground"', 1)  # bearing B's outer race on a journal
    text = head + 'housing = "journal"' + tail
    text += """
[[point]]
name = "journal"
mass = 0.5

[[damper]]
journal = "journal"
viscosity = 0.02
radial_clearance = 8.0e-5
length = 0.011
radius = 0.03
retainer_stiffness = 5.0e6
"""
    machine = tmp_path / "paper_b.toml"
    machine.write_text(text)
    out = tmp_path / "design"
    args = ["design", "--machine", str(machine), "--speeds", "300", "--steps", "1"]
    assert cli.main([*args, "--record", "0.04", "--no-robustness", "--out", str(out)]) == 0
    found = json.loads((out / "design.json").read_text())
    assert found["wrt"][0] == "supports.2.damper.radial_clearance"
    check = found["verification"]["300.0"]
    assert check["verdict"] in ("lower", "higher", "undecided")
    assert check["transient"]["rule"] == "settled" and check["protocol"]["record_s"] >= 1.0
    for tag in ("before", "after"):
        amps, fits = check[tag]["line_amplitudes"], check[tag]["line_estimates"]
        assert set(amps) == set(fits) == set(found["objective"]["lines"])
        assert all(0 < v["uncertainty_m"] < v["amplitude_m"] for v in fits.values())
        for label, fit in fits.items():  # the projection and the lattice fit, one line
            assert amps[label] == pytest.approx(fit["amplitude_m"], rel=0.02)
        j, sigma = dl.objective_with_uncertainty(
            {k: (amps[k], v["uncertainty_m"]) for k, v in fits.items()}
        )
        assert check[tag]["objective"] == j and check[tag]["objective_uncertainty"] == sigma
    for figure in ("convergence.png", "before_after.png"):
        assert (out / figure).stat().st_size > 10_000
    capsys.readouterr()


# ----------------------------------------------------------------------------- reduction


def fine_friswell(elements=24, bearing_damping=2000.0):
    """Friswell 5.9.1 in 24 elements, with the unbalance on the first disk and damped bearings."""
    import dataclasses

    base = load(EXAMPLES / "friswell_5_9_1.toml")
    per = elements // 6
    e0 = base.elements[0]
    els = tuple(dataclasses.replace(e0, length=1.5 / elements, node=i) for i in range(elements))
    disks = tuple(
        dataclasses.replace(d, node=d.node * per, unbalance=1e-4 if d.node == 2 else 0.0)
        for d in base.disks
    )
    sups = tuple(
        dataclasses.replace(s, node=s.node * per, cxx=bearing_damping, cyy=bearing_damping)
        for s in base.supports
    )
    return dataclasses.replace(
        base, elements=els, disks=disks, supports=sups, shaft_nodes=elements + 1, torsion=False
    )


def test_craig_bampton_reduction_keeps_the_modes_and_the_unbalance_response():
    """Fixed-interface modes below 1500 Hz (5 per plane) and the 8 physical boundary coordinates
    (bearings and disks): 18 coordinates for 100. The first 8 modes (to 173 Hz) at 0 and 4000 rpm
    and the unbalance response to 300 rad/s equal the full model's within 1e-3 (measured: 6.6e-4
    and 5.6e-4; the error grows towards the cutoff: 1.6e-3 at 450 rad/s, 9e-3 at 900)."""
    full = fine_friswell()
    red = mc.reduce(full, 1500.0)
    assert red.kept_modes == 5
    for speed in (0.0, 4000 * 2 * math.pi / 60):
        lf, ff = mc.machine_modes(full, speed)
        lr, fr = mc.machine_modes(red, speed)
        assert lr.mass.shape == (18, 18) and lf.mass.shape == (100, 100)
        np.testing.assert_allclose(fr.modes.frequency_hz[:8], ff.modes.frequency_hz[:8], rtol=1e-3)
        if speed > 0:
            assert fr.whirl[:4] == ff.whirl[:4]
    for speed in (50.0, 150.0, 300.0):
        uf = modal.unbalance_response(mc.linearize(full, speed), full)
        ur = modal.unbalance_response(mc.linearize(red, speed), red)
        assert np.max(np.abs(ur - uf)) < 1e-3 * np.max(np.abs(uf)), speed
    # complete, the basis is a change of coordinates: exact
    b = mc.boundary_dofs(full)
    whole = mc.reduce(full, 1e9)
    assert whole.kept_modes == len(mc._plane_interior(full, b)[0])
    uw = modal.unbalance_response(mc.linearize(whole, 450.0), whole)
    uf = modal.unbalance_response(mc.linearize(full, 450.0), full)
    np.testing.assert_allclose(uw, uf, rtol=0, atol=1e-10 * np.max(np.abs(uf)))


def test_the_step_check_refuses_a_fine_mesh_and_accepts_its_reduction():
    full = fine_friswell()
    with pytest.raises(jaxrotor.ParameterError, match=r"dt = 1e-05 s is beyond RK4's stability"):
        mc.check_step(full, 100.0, 1e-5)
    fastest = mc.check_step(mc.reduce(full, 1500.0), 100.0, 1e-5)
    assert fastest * 1e-5 < mc.RK4_LIMIT


# ----------------------------------------------------------------------------- API 684


def test_amplification_factor_and_margins_of_a_damped_oscillator():
    """A one-mass unbalance response r^2 / sqrt((1 - r^2)^2 + (2 zeta r)^2), zeta = 0.05: the
    half-power AF from the exact half-power speeds (brentq on the closed form) is ~1/(2 zeta);
    criticals() on a 400-point grid finds it within 0.5 %. API 617's margin for AF = 10: 15.0 %
    below the operating range, 25.0 % above."""
    from jaxrotor.linear import api684

    zeta, wn = 0.05, 300.0
    amp = lambda w: (w / wn) ** 2 / math.sqrt((1 - (w / wn) ** 2) ** 2 + (2 * zeta * w / wn) ** 2)
    peak_w = wn / math.sqrt(1 - 2 * zeta**2)
    level = amp(peak_w) / math.sqrt(2)
    lo = brentq(lambda w: amp(w) - level, 0.5 * wn, peak_w)
    hi = brentq(lambda w: amp(w) - level, peak_w, 1.5 * wn)
    want = peak_w / (hi - lo)  # pyright: ignore[reportOperatorIssue]
    grid = np.linspace(100.0, 600.0, 400)
    (c,) = api684.criticals(grid, [amp(w) for w in grid], operating=(400.0, 500.0))
    assert c.speed == pytest.approx(peak_w, rel=1e-3)
    assert c.amplification_factor == pytest.approx(want, rel=5e-3)
    assert want == pytest.approx(1 / (2 * zeta), rel=0.02)
    assert c.separation_margin == pytest.approx(100 * (400 - peak_w) / 400, rel=1e-3)
    assert api684.required_margin(10.0, below=True) == pytest.approx(15.0, rel=1e-3)
    assert api684.required_margin(10.0, below=False) == pytest.approx(25.0, rel=1e-3)
    assert api684.required_margin(2.0, below=True) == 0.0


def test_critical_speed_map_of_a_jeffcott_rotor():
    """A disk at mid-span of a (nearly) massless shaft on two supports of stiffness k: the
    critical speed sqrt(k_e / m) with 1/k_e = L^3/(48 E I) + 1/(2k) (the disk does not tilt
    at mid-span, so no gyroscopic effect on this mode)."""
    from jaxrotor.linear import api684

    L, d, mass = 0.8, 0.04, 20.0
    els = uniform_shaft(2, length=L, d=d, rho=RHO * 1e-9)
    disk = Disk(mass, 0.15, 0.28, 0.0, 0.0, 1)
    sup = (LinearBearing(1e6, 1e6, node=0), LinearBearing(1e6, 1e6, node=2))
    m = mc.Machine(elements=els, disks=(disk,), supports=sup, shaft_nodes=3)
    ks = [1e5, 1e6, 1e7, 1e8]
    got = api684.critical_speed_map(m, ks, count=1)[:, 0]
    shaft = 48 * E * (math.pi * d**4 / 64) / L**3
    want = [math.sqrt(1 / (1 / shaft + 1 / (2 * k)) / mass) for k in ks]
    np.testing.assert_allclose(got, want, rtol=5e-3)  # the short elements' shear: ~0.3 %


def test_a_catalogue_bearing_by_either_key():
    doc = {
        "shaft": [{"length": 0.1, "outer_diameter": 0.03, "material": "s", "elements": 2}],
        "materials": {"s": {"youngs_modulus": 2e11, "shear_modulus": 8e10, "density": 7800.0}},
        "bearing": [{"type": "ball", "node": 0, "bearing": "6205", "clearance_group": "C3"}],
    }
    b = from_dict(doc).supports[0].bearing
    assert b.n_balls == 9 and b.ball_diameter == pytest.approx(0.3126 * 25.4e-3)
    assert b.radial_clearance == pytest.approx(0.25 * (13e-6 + 28e-6))  # C3, 24-30 mm bore
    doc["bearing"][0]["catalogue"] = "6205"
    with pytest.raises(MachineFileError, match="both catalogue and bearing"):
        from_dict(doc)


def test_machine_command_prints_the_machine_and_draws_it(tmp_path, capsys):
    """`jaxrotor machine FILE`: the total mass printed is the shaft's rho pi d^2 L / 4 plus the
    two hollow disks' rho pi (D^2 - d^2) w / 4 (Friswell 5.9.1: 107.1 kg); machine.png is
    written, for a shaft machine and for the lumped paper machine."""
    import re

    from jaxrotor.cli import main

    assert main(["machine", str(EXAMPLES / "friswell_5_9_1.toml"), "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    shaft = RHO * math.pi * 0.05**2 / 4 * 1.5
    disks = sum(RHO * math.pi * (D**2 - 0.05**2) / 4 * 0.07 for D in (0.28, 0.35))
    total = float(re.search(r"total mass ([0-9.]+) kg", out).group(1))  # pyright: ignore[reportOptionalMemberAccess]
    assert total == pytest.approx(shaft + disks, rel=1e-3)
    assert "degrees of freedom: 28" in out and (tmp_path / "machine.png").stat().st_size > 10_000
    assert main(["machine", str(EXAMPLES / "paper.toml"), "--out", str(tmp_path / "p")]) == 0
    assert (tmp_path / "p" / "machine.png").exists()


def _plain_accelerations(model, t, y):
    """Eq. (1) written plainly, for the test below: M^-1 (f_g - K q - (C + omega G) v - alpha t
    G v + T^T (f_unbalance + the sum of each support's own force at T q, T v)), each support
    alone, the trig of each angle taken directly; with films of fluid inertia a dense solve of
    (M + U A U^T) a = f instead of the Woodbury identity."""
    n = y.shape[0] // 2
    q, v = y[:n], y[n:]
    t_ = model.basis
    x, xv = (q, v) if t_ is None else (t_ @ q, t_ @ v)
    lay = mc.layout(model.machine)
    angle, speed, alpha = mc.shaft_angle(model, t), model.speed, None
    f = model.static_load - model.stiffness @ q - model.damping @ v
    if model.ramp is not None:
        alpha, g = model.ramp
        speed = speed + alpha * t
        f = f - alpha * t * (g @ v)
    physical = mc.unbalance_force(model.machine, angle, speed, alpha)
    for s, cache in zip(mc.nonlinear_supports(model.machine), model.caches, strict=True):
        physical = physical + s.force(lay, x, xv, angle, cache)
    f = f + (physical if t_ is None else t_.T @ physical)
    m = jnp.linalg.inv(model.inverse_mass)
    for s in mc._inertial_films(model.machine):
        dofs = lay.translation(s.journal)
        u = jnp.eye(lay.n_dof)[:, dofs] if t_ is None else t_[dofs, :].T
        m = m + u @ s.added_mass(lay, x, xv) @ u.T
    return jnp.linalg.solve(m, f)


@pytest.mark.parametrize(
    "case", ["overhung", "overhung reduced", "overhung run-up", "paper B inertia"]
)
def test_the_time_loops_form_equals_the_equations_of_motion(case):
    """The time loop's form of the right-hand side (mc.vector_field: M^-1 in the constants, the
    supports read and loaded at their ports, the ball bearings' contacts solved in one stack,
    the angles' trig turned to the stage times) equals Eq. (1) written plainly, on the overhung
    machine (a 6205 and a 6206: two different contact laws in one stack, a defect, a damper),
    reduced and not and on a run-up piece, and on the paper's machine with the film's
    inertia."""
    from jaxrotor.model.integrate import RK4, step_inputs

    if case == "paper B inertia":
        m = machines.paper(jaxrotor.paper_parameters(sfd_location="B", sfd_inertia=True))
        speed = 100.0
    else:
        m = load(EXAMPLES / "overhung.toml")
        m = mc.reduce(m, 2000.0) if case == "overhung reduced" else m
        speed = 300.0
    model = mc.build_model(m, speed, *((0.4, 80.0) if case == "overhung run-up" else ()))
    y0 = mc.equilibrium_state(m, speed)
    r = model.stiffness.shape[0]
    y = jnp.concatenate([mc._restrict(model, y0[: len(y0) // 2]), jnp.zeros(r)])
    scale = jnp.concatenate([jnp.ones(r), 1e3 * jnp.ones(r)])  # 1 um, 1 mm/s
    y = y + 1e-6 * scale * jax.random.normal(jax.random.PRNGKey(3), y.shape)
    t, dt = 0.0123, 1e-5
    inputs = step_inputs(mc.stage_inputs(model), RK4, t, dt, model)
    for i, c in enumerate((0.0, 0.5, 1.0)):  # the three distinct stage times of a step
        u = jax.tree.map(lambda a, i=i: a[i], inputs)
        got = jax.jit(mc.vector_field)(t + c * dt, y, model, u)[r:]
        want = jax.jit(_plain_accelerations)(model, t + c * dt, y)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-11 * float(jnp.max(jnp.abs(want))))


def test_a_new_support_kind_needs_no_change_to_the_assembly():
    """A support kind the package does not ship (a cubic hardening spring to ground, written
    here: its force, its observation and the protocol's defaults of components.Support) runs
    in the assembly as it is: its static equilibrium under gravity solves m g = k3 y^3 (closed
    form; its guide stiffness leads Newton there from rest, where it has none), the
    linearisation gives the tangent stiffness 3 k3 y^2, and a run records its channels under
    its name."""
    import dataclasses

    from jaxrotor.model.components import PointMass, Support, place, translation_of
    from jaxrotor.model.params import _leaf, _pytree, _static

    @_pytree
    @dataclasses.dataclass(frozen=True)
    class CubicSpring(Support):
        k3: float = _leaf("N/m^3", "cubic stiffness", "test")
        node: int = _static("node", "test", default=0)
        housing: int = _static("ground", "test", default=-1)
        name: str = _static("name", "test", default="")
        KIND = "cubic"
        NONLINEAR = True

        def linear(self, layout, speed):
            return []

        def prepare(self, speed, shared=None):
            return None

        def guide(self, layout):  # no stiffness at rest: a soft guide for Newton's first steps
            return [(layout.translation(self.node), 1e6 * jnp.eye(2))]

        def batch_key(self):
            return None

        def turning_angles(self, shaft_angle, cache):
            return jnp.zeros(0)

        def force(self, layout, q, v, shaft_angle, cache, trig=None):
            d = translation_of(layout, q, self.node)
            return place(layout, self.node, -self.k3 * jnp.sum(d * d) * d)

        def batch_force(self, members, layout, q, v, shaft_angle, caches, trigs):
            return self.force(layout, q, v, shaft_angle, caches[0], trigs[0])

        def static_force(self, layout, q, shaft_angle, cache):
            return self.force(layout, q, jnp.zeros_like(q), shaft_angle, cache)

        def observe(self, layout, q, v, shaft_angle, cache, trig=None):
            f = self.force(layout, q, v, shaft_angle, cache)
            return {"fx": f[0], "fy": f[1]}

    m, k3, g = 2.0, 1e15, 9.81
    machine = mc.Machine(
        masses=(PointMass(m, 1e-6, 0.0, 0),),
        supports=(CubicSpring(k3, 0, name="hardening"),),
        point_nodes=("mass",),
        gravity_y=-g,
    )
    y = -((m * g / k3) ** (1.0 / 3.0))  # closed form of the static balance
    lin = mc.linearize(machine, 10.0)
    np.testing.assert_allclose(lin.q0, [0.0, y], atol=1e-12 * abs(y))
    np.testing.assert_allclose(np.diag(lin.stiffness), [k3 * y * y, 3 * k3 * y * y], rtol=1e-9)
    model = mc.build_model(machine, 10.0)
    seen = mc.observe_supports(model, 0.0, jnp.array([0.0, y]), jnp.zeros(2))
    np.testing.assert_allclose(seen["hardening_fy"], m * g, rtol=1e-9)
    run = jaxrotor.simulate(machine, 10.0, transient_seconds=0.0, record_seconds=0.05)
    assert run.diagnostics["finite"] and np.isfinite(run.channels["hardening_fy"]).all()


def test_a_component_refuses_impossible_values_where_it_is_loaded(tmp_path):
    """A defect wider than its ball is refused when the file is read, in one line naming the
    table, the value's path and the ball's diameter (it used to end in a LinAlgError after the
    run had started); a machine edited in Python is refused by simulate and linearize before
    any computation, with the path jaxrotor.replace takes."""
    text = (
        (EXAMPLES / "overhung.toml")
        .read_text()
        .replace("width = 1.0e-3                  # m", "width = 12.0e-3                 # m")
    )
    assert "12.0e-3" in text
    (tmp_path / "wide.toml").write_text(text)
    refused = (
        r"\[\[bearing\]\] #2: supports\.1\.defects\.0\.width = 0\.012 is out of range; "
        r"allowed: 0 <= width < ball_diameter"
    )
    with pytest.raises(MachineFileError, match=refused):
        load(tmp_path / "wide.toml")
    m = machines.paper(sfd_location="B")
    with pytest.raises(jaxrotor.ParameterError, match=r"^supports\.1\.defects\.0\.width = 0\.02 "):
        jaxrotor.simulate(jaxrotor.replace(m, "supports.1.defects.0.width", 0.02), 100.0)
    shut = jaxrotor.replace(m, "supports.2.damper.radial_clearance", -1e-5)
    with pytest.raises(jaxrotor.ParameterError, match=r"^supports\.2\.damper\.radial_clearance"):
        mc.linearize(shut, 100.0)
