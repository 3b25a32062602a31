"""Identification from line amplitudes (jaxrotor.gradients.identify): a synthetic truth recovered
within its standard errors, the standard error against finite differences, the targets format, the
CLI."""

import json
import math

import jax.numpy as jnp
import numpy as np
import pytest

import jaxrotor
from jaxrotor import cli
from jaxrotor.gradients import identify as ident

FREE = ("rotor.unbalance_eccentricity", "damper.radial_clearance")
LINES = ("f", "2f_i", "2f_i+f", "f_i")
SPEEDS = (100.0,)  # one run per fit (a second speed is a second simulation in each program)
KW: dict = {"transient_seconds": 0.15, "min_record": 0.25}


def synthetic_targets(truth, relative_sigma=0.02):
    probe = [ident.Target(line, "disk_y", s, 1.0, 1.0) for s in SPEEDS for line in LINES]
    values = jnp.log(jnp.array([float(jaxrotor.get(truth, p)) for p in FREE]))
    amps = np.asarray(ident.predictor(truth, FREE, probe, **KW)(values))
    return [
        t._replace(amplitude=float(a), sigma=relative_sigma * float(a))
        for t, a in zip(probe, amps, strict=True)
    ]


@pytest.fixture(scope="module")
def truth():
    p = jaxrotor.paper_parameters(sfd_location="B")
    p = jaxrotor.replace(p, "rotor.unbalance_eccentricity", 30e-6)
    return jaxrotor.replace(p, "damper.radial_clearance", 100e-6)


@pytest.fixture(scope="module")
def targets(truth):
    return synthetic_targets(truth)


@pytest.fixture(scope="module")
def noisy(targets):
    """The targets with noise of one sigma's order (fixed signs), and the fit to them from the
    paper's values (20 um, 80 um: 33 % and 20 % off the truth)."""
    signs = np.array([1, -1, -1, 1], float)
    noisy = [
        t._replace(amplitude=t.amplitude + s * 0.8 * t.sigma)
        for t, s in zip(targets, signs, strict=True)
    ]
    return noisy, ident.identify(jaxrotor.paper_parameters(sfd_location="B"), noisy, FREE, **KW)


def test_synthetic_unbalance_and_damper_clearance_recovered_within_standard_errors(
    truth, targets, noisy
):
    # the fit must land within a few standard errors of the truth, and the errors must be the
    # size the noise implies
    _, fit = noisy
    for path in FREE:
        want = float(jaxrotor.get(truth, path))
        assert abs(fit.values[path] - want) < 3 * fit.stderr[path], (path, fit.values, fit.stderr)
        assert 1e-3 < fit.stderr[path] / want < 0.05
    assert fit.at_bound == [] and fit.unidentifiable == []
    assert fit.cost < 3 * len(targets)  # chi^2 of noise at 0.8 sigma, less what the fit absorbs
    # noise-free, from where the noisy fit ended (a few stderr off): the truth itself
    exact = ident.identify(fit.params, targets, FREE, **KW)
    for path in FREE:
        assert abs(exact.values[path] / float(jaxrotor.get(truth, path)) - 1) < 1e-6


def test_the_predictor_runs_each_speed_once_and_reads_each_line_of_its_run(truth):
    """Targets at two speeds, in mixed order: each amplitude is the line read from the run at its
    own speed (a simulation per speed with the short protocol, independent of the predictor)."""
    from jaxrotor.gradients.sensitivity import line_amplitude, short_protocols
    from jaxrotor.lines.analysis import line_frequency

    wanted = [("2f_i", 150.0), ("f", 100.0), ("f", 150.0), ("f_i", 100.0)]
    probe = [ident.Target(line, "disk_y", w, 1.0, 1.0) for line, w in wanted]
    z = jnp.log(jnp.array([float(jaxrotor.get(truth, p)) for p in FREE]))
    got = np.asarray(ident.predictor(truth, FREE, probe, **KW)(z))
    speeds = (100.0, 150.0)
    protocols = dict(zip(speeds, short_protocols(speeds, truth.bearing, **KW), strict=True))
    runs = {w: jaxrotor.simulate(truth, w, protocol=proto) for w, proto in protocols.items()}
    for (line, w), amplitude in zip(wanted, got, strict=True):
        res = runs[w]
        t = np.asarray(res.time) + protocols[w].transient_seconds
        want = line_amplitude(res.channels["disk_y"], t, line_frequency(line, truth.bearing, w))
        np.testing.assert_allclose(amplitude, float(want), rtol=1e-9, err_msg=f"{line} at {w}")


def test_standard_errors_are_the_delta_method_with_finite_difference_slopes(truth, noisy):
    """stderr = sqrt(diag((J^T J)^-1)) with J = d r / d ln p, r = (A - measured) / sigma (the
    delta method), J from central finite differences of concrete runs at the fitted values."""
    targets, fit = noisy
    amp = ident.predictor(truth, FREE, targets, **KW)
    sigma = np.array([t.sigma for t in targets])
    z = np.log([fit.values[path] for path in FREE])
    h = 1e-4
    columns = []
    for i in range(len(FREE)):
        dz = np.zeros(len(FREE))
        dz[i] = h
        up, down = (np.asarray(amp(jnp.asarray(z + s * dz))) for s in (1, -1))
        columns.append((up - down) / (2 * h) / sigma)
    jac = np.stack(columns, axis=1)
    stderr = np.exp(z) * np.sqrt(np.diag(np.linalg.inv(jac.T @ jac)))
    for path, want in zip(FREE, stderr, strict=True):
        assert abs(fit.stderr[path] / want - 1) < 1e-4, (path, fit.stderr[path], want)
    # the 1x line (target 0) is linear in the unbalance to first order: d ln A / d ln e ~ 1
    assert abs(jac[0, 0] * sigma[0] / targets[0].amplitude - 1) < 0.05


def test_a_combination_the_targets_cannot_see_is_reported_unidentifiable(truth, targets):
    """One line (1x at one speed) and two unknowns: the fit names the direction of (ln e,
    ln c_s) that it cannot see, and moving along it leaves the line unchanged to first order
    (central finite differences of concrete runs), while the unbalance alone moves it."""
    target = targets[0]
    fit = ident.identify(truth, [target], FREE, **KW)
    assert fit.singular_values[-1] == 0.0  # one target, two unknowns
    # started at the truth (zero residual): the first step is below the tolerance, so the fit
    # stops there instead of raising the damping until it gives up (~19 evaluations)
    assert fit.iterations == 1
    (lost,) = fit.unidentifiable
    direction = np.array([fit.directions[-1][path] for path in FREE])  # unit, singular value 0
    assert "damper.radial_clearance" in lost  # the words name it (its largest coefficient)
    amp = ident.predictor(truth, FREE, [target], **KW)
    z = np.log([float(jaxrotor.get(truth, path)) for path in FREE])

    def slope(d, h=1e-4):
        up, down = (float(amp(jnp.asarray(z + s * h * d))[0]) for s in (1, -1))
        return (up - down) / (2 * h) / target.amplitude  # d ln A along d

    along_e = slope(np.array([1.0, 0.0]))
    assert abs(along_e - 1) < 0.05  # the 1x line is linear in the unbalance to first order
    # along the lost direction (the fit's right singular vector of singular value 0) the line
    # does not move to first order: measured 3.5e-11 of along_e, central differences at h =
    # 1e-4 leave O(h^2) = 1e-8; a direction off by delta rad would give ~delta
    assert abs(slope(direction)) < 1e-6 * abs(along_e), (lost, direction)


def test_targets_format_errors_name_the_entry():
    good = {"line": "f", "channel": "disk_y", "speed": 100.0, "amplitude": 1e-7, "sigma": 1e-8}
    assert ident.parse_targets([good])[0].speed == 100.0
    for bad, words in (
        ({**good, "line": "3g"}, "targets[0].line"),
        ({**good, "channel": "shaft"}, "targets[0].channel"),
        ({**good, "sigma": 0}, "targets[0].sigma"),
        ({**good, "amplitude": -1e-7}, "targets[0].amplitude = -1e-07; allowed: a finite"),
        ({**good, "amplitude": 0.0}, "targets[0].amplitude"),
        ({k: v for k, v in good.items() if k != "speed"}, "missing ['speed']"),
    ):
        with pytest.raises(
            jaxrotor.ParameterError, match=r".*" + words.replace("[", r"\[").replace("]", r"\]")
        ):
            ident.parse_targets([good, bad][1:])
    with pytest.raises(jaxrotor.ParameterError, match="not a float leaf"):
        ident.identify(jaxrotor.paper_parameters(), [ident.Target(**good)], ["bearing.n_balls"])


def test_paper_targets_quote_the_paper():
    from jaxrotor.paper import PAPER

    t = ident.paper_targets("figs7-9")
    assert t[0][:4] == ("f", "disk_y", 100.0, PAPER["fig8.fundamental"].value)
    assert {(x.line, x.speed) for x in t} >= {("2f_i+f", 100.0), ("2f_i-2f", 150.0), ("f_i", 250.0)}
    assert all(math.isclose(x.sigma, 0.1 * x.amplitude) for x in t)


def test_identify_command_writes_the_fit(tmp_path, targets):
    # the fixture's noise-free targets (four lines, two unknowns): N = 8 runs the program that the
    # fits above compiled
    path = tmp_path / "targets.json"
    path.write_text(json.dumps(ident.target_dicts(targets)))
    out = tmp_path / "fit"
    argv = ["identify", "--targets", str(path), "--sfd", "B", "--transient-seconds", "0.15"]
    argv += ["--free", ",".join(FREE)]
    argv += ["--record", "0.25", "--quiet", "--out", str(out), "--n-balls", "7,8"]
    argv += ["--max-iterations", "6"]
    assert cli.main(argv) == 0
    report = json.loads((out / "identify.json").read_text())
    # the number of balls is enumerated: only the truth's 8 fits the four lines (chi2 ~ 0)
    assert set(report["by_n_balls"]) == {"7", "8"} and report["n_balls"] == 8
    assert report["by_n_balls"]["8"]["chi2"] < 1e-6 < report["by_n_balls"]["7"]["chi2"]
    fitted = report["fitted"]["rotor.unbalance_eccentricity"]
    assert abs(fitted["value"] / 30e-6 - 1) < 3 * fitted["stderr"] / 30e-6
    assert set(report) >= {"singular_values", "residuals", "unidentifiable", "targets", "chi2"}
    # each target beside the fitted model's own line from the lattice fit, with its uncertainty
    for row in report["residuals"]:
        est = row["model_lattice"]
        assert est["amplitude_m"] > 0 and est["uncertainty_m"] > 0
        gap = abs(est["amplitude_m"] - row["model"])  # the projection the fit used
        assert gap < 3 * est["uncertainty_m"] + 0.02 * row["model"]
    # the 0.25 s runs cannot place f_i: its own uncertainty exceeds the target's sigma, and says so
    assert any(w.startswith("target f_i ") for w in report["model_line_warnings"])
    # the errors rescaled so that chi2 / nu = 1, beside the plain ones
    nu = report["degrees_of_freedom"]
    factor = math.sqrt(report["chi2"] / nu)
    assert fitted["stderr_scaled"] == pytest.approx(fitted["stderr"] * factor, rel=1e-12)
    assert report["warnings"] == []
    assert cli.main(["identify", "--targets", str(tmp_path / "none.json")]) == 2
    # a start is a free leaf's and > 0 (the fit is in log space): refused before any run
    bad = ["rotor.unbalance_eccentricity=-1", "damper.viscosity=0.03", "rotor.gravity"]
    for start in bad:
        assert cli.main([*argv, "--start", start]) == 2


def test_a_sigma_below_the_short_runs_shift_is_warned(targets):
    tight = [t._replace(sigma=0.002 * t.amplitude) for t in targets[:2]]
    loose = [t._replace(sigma=0.05 * t.amplitude) for t in targets[:2]]
    warned = ident.sigma_warnings(tight + loose, 0.3, 0.5)
    assert len(warned) == 2 and all("0.2 %" in w and "longer runs" in w for w in warned)
    assert ident.sigma_warnings(loose, 0.3, 0.5) == []
