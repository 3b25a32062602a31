"""Fault-line objectives and their gradients against central finite differences (float64)."""

import jax.numpy as jnp
import numpy as np
import pytest

import jaxrotor
from jaxrotor.gradients import sensitivity as S
from jaxrotor.lines import analysis


def test_line_grammar_round_trips_and_rejects_bad_labels():
    assert S.parse_line is analysis.parse_line  # one grammar for the labeller and the objectives
    assert analysis.parse_line("2f_i+f") == (2, 1, 0, 0, 0)
    assert analysis.parse_line("f_i-2f") == (1, -2, 0, 0, 0)
    assert analysis.parse_line("3f") == (0, 3, 0, 0, 0)
    assert analysis.parse_line("10f_i-f") == (10, -1, 0, 0, 0)
    assert analysis.parse_line("2Nf_cage") == (0, 0, 2, 0, 0)
    for n in range(0, 5):
        for m in range(-3, 4):
            for k in (0, 1, 3):
                if (n, m, k) != (0, 0, 0):
                    assert analysis.parse_line(analysis.line_label(n, m, k))[:3] == (n, m, k)
    for bad in ("2g+f", "", "f_if", "2f_i f", "0", "+"):
        with pytest.raises(ValueError, match="allowed: sums of integer multiples"):
            analysis.parse_line(bad)
    # frequencies from the closed forms of Eq. 19 and the cage speed
    fr = jaxrotor.characteristic_frequencies(jaxrotor.paper_parameters().bearing, 100.0)
    got = analysis.line_frequency("2f_i-f", jaxrotor.paper_parameters().bearing, 100.0)
    np.testing.assert_allclose(got, 2 * fr.ball_pass_inner - fr.shaft, rtol=1e-14)


def test_line_amplitude_between_bins():
    fs = 10_000.0
    t = np.arange(5000) / fs  # 0.5 s: 2 Hz bins
    for f0 in (75.3, 151.77, 400.9):
        x = 3e-7 * np.cos(2 * np.pi * f0 * t + 0.4) + 1e-7 * np.cos(2 * np.pi * 15.9 * t)
        assert abs(float(S.line_amplitude(jnp.asarray(x), jnp.asarray(t), f0)) / 3e-7 - 1) < 2e-3


@pytest.fixture(scope="module")
def paper_case():
    # the paper's case (rectangular defect window): the window's jumps happen at times set by the
    # kinematics alone, so the response is smooth in the damper parameters
    p = jaxrotor.paper_parameters(sfd_location="B")
    # notebooks/04_damper_design.ipynb's objective: the same compiled programs (persistent cache)
    obj = S.make_objective(p, k_largest=3, transient_seconds=0.05, min_record=0.2)
    return p, obj


def test_gradient_of_each_design_parameter_matches_central_differences(
    paper_case, count_compilations
):
    p, obj = paper_case
    assert len(obj.lines) == 3 and all("f_i" in line for line in obj.lines)
    sens = S.sensitivities(obj, p, check=True)
    assert not sens.warnings
    for path, g in sens.gradient.items():
        assert sens.finite_difference is not None
        _fd_h, fd_h4 = sens.finite_difference[path]
        np.testing.assert_allclose(g, fd_h4, rtol=1e-3, err_msg=f"dJ/d{path}: jacfwd vs central FD")
        x = float(jaxrotor.get(p, path))
        assert np.isclose(sens.normalized[path], g * x / sens.value, rtol=1e-12, atol=0)
    # another design point of the same objective and layout: the compiled gradient is reused
    # (its value is the same function's primal, which the finite differences above checked)
    q = jaxrotor.replace(p, "damper.radial_clearance", 90e-6)
    with count_compilations() as compiled:  # any program
        other = S.sensitivities(obj, q, check=False)
    assert compiled.count == 0 and other.value != sens.value


def test_speed_set_objective_gradient(paper_case):
    p, _ = paper_case
    obj = S.make_objective(
        p,
        lines=("2f_i+f", "2f_i"),
        speeds=(100.0, 150.0),
        combine="max",
        transient_seconds=0.05,
        min_record=0.2,
    )
    sens = S.sensitivities(obj, p, wrt=("damper.viscosity",), check=True)
    assert sens.finite_difference is not None
    fd = sens.finite_difference["damper.viscosity"][1]
    np.testing.assert_allclose(sens.gradient["damper.viscosity"], fd, rtol=1e-3)
    # the smooth maximum lies between the mean and the max of the per-speed values
    value, per_speed, _ = S.evaluate(obj, p, return_details=True)
    assert float(jnp.mean(per_speed)) <= float(value) <= float(jnp.max(per_speed)) * 1.0001


def test_acceleration_objective_scales_each_line(paper_case):
    p, obj = paper_case
    res = jaxrotor.simulate(p, 100.0, protocol=obj.protocols[0])
    disp = np.asarray(S.line_amplitudes(res, obj, 100.0))
    acc_obj = S.FaultLineObjective(
        obj.lines, obj.channel, "acceleration", obj.speeds, protocols=obj.protocols
    )
    acc = np.asarray(S.line_amplitudes(res, acc_obj, 100.0))
    fr = jaxrotor.characteristic_frequencies(p.bearing, 100.0)
    fi, f = fr.ball_pass_inner, fr.shaft
    freqs = np.array([n * fi + m * f for n, m, *_ in map(analysis.parse_line, obj.lines)])
    np.testing.assert_allclose(acc, disp * (2 * np.pi * freqs) ** 2, rtol=1e-12)
