"""jaxrotor.lines.lattice: the window's exact transform, joint fits of lines closer than a record
resolves, calibrated uncertainties, the defect's lattice, and the record that resolves it."""

from __future__ import annotations

import math

import numpy as np
import pytest

import jaxrotor
from jaxrotor.errors import ParameterError
from jaxrotor.lines import analysis, lattice

BEARING = jaxrotor.paper_parameters().bearing


@pytest.mark.parametrize("f", [123.4567, 123.0, 123.0 + 1e-12, 0.0, 1.0, 0.3, 499.7, 500.0])
def test_the_kernel_is_the_windowed_transform(f):
    """The closed form against numpy's FFT of w e^{i 2 pi f t}, on and off the bins."""
    n, fs = 1000, 1000.0
    t = 0.37 + np.arange(n) / fs
    direct = np.fft.fft(analysis.hann(n, np) * np.exp(2j * np.pi * f * t))[:501]
    bins = np.arange(501)
    closed = np.exp(2j * np.pi * f * t[0]) * lattice._kernel_grid(np.array([f * n / fs]), bins, n)
    np.testing.assert_allclose(closed[:, 0], direct, atol=1e-11 * n)


def _two_close_lines(seed=0, noise=0.01):
    fs = 10_000.0
    t = 0.1 + np.arange(10_000) / fs  # 1 s: 0.65 Hz is 0.65 of a bin
    rng = np.random.default_rng(seed)
    x = (
        1.0 * np.cos(2 * np.pi * 178.7 * t + 0.3)
        + 0.5 * np.cos(2 * np.pi * 179.35 * t - 1.0)
        + 0.8 * np.cos(2 * np.pi * 23.87 * t)
        + 0.3 * np.cos(2 * np.pi * 3.0 * t + 2.1)  # on a bin, near DC
        + 0.2
        + noise * rng.standard_normal(t.size)
    )
    return x, t


def test_lines_closer_than_the_record_resolves_are_recovered_jointly():
    x, t = _two_close_lines()
    freqs = [178.7, 179.35, 23.87, 3.0]
    fit = lattice.fit_lines(x, t, freqs, ["a", "b", "c", "d"])
    for label, amp, phase in (("a", 1.0, 0.3), ("b", 0.5, -1.0), ("c", 0.8, 0.0), ("d", 0.3, 2.1)):
        e = fit.get(label)
        assert abs(e.amplitude - amp) <= 4 * e.uncertainty, e
        assert abs(e.phase - phase) < 0.01
    assert not fit.get("a").resolved and fit.get("a").nearest == "b"
    assert fit.get("a").nearest_hz == pytest.approx(0.65)
    assert fit.get("c").resolved
    assert ("a", "b", pytest.approx(0.65)) in fit.unresolved()
    # a windowed projection at one frequency reads both lines: 30 % off here
    projected = analysis.line_amplitude(x, t, 178.7)
    assert abs(projected - 1.0) > 0.2


def test_the_uncertainty_is_the_spread_over_noise_realisations():
    """The stated one-sigma error against the standard deviation over 120 noise draws."""
    labels = ["a", "b", "c", "d"]
    est, err = [], []
    for seed in range(120):
        x, t = _two_close_lines(seed)
        fit = lattice.fit_lines(x, t, [178.7, 179.35, 23.87, 3.0], labels)
        est.append([fit.get(lab).amplitude for lab in labels])
        err.append([fit.get(lab).uncertainty for lab in labels])
    spread, stated = np.std(est, axis=0), np.mean(err, axis=0)
    np.testing.assert_allclose(stated, spread, rtol=0.25)


def test_family_lines_name_each_lattice_point_once():
    speed = 150.0
    got = lattice.family_lines(BEARING, speed, ("inner",), 400.0, 3, 2)
    keys = [lattice.line_key(line, BEARING.n_balls) for _, line in got]
    assert len(keys) == len(set(keys))
    assert all(0 < f <= 400.0 for f, _ in got)
    labels = {line.label for _, line in got}
    assert {"f", "f_i", "2f_i-2f", "2Nf_cage+f"} <= labels
    # 17f - 2f_i is 2Nf_cage + f (N f = f_i + N f_cage): one point, named the simpler way
    same = analysis.Line(n=-2, m=17)
    assert lattice.line_key(same, BEARING.n_balls) == lattice.line_key(
        analysis.Line(m=1, k=2), BEARING.n_balls
    )
    for f, line in got:
        assert f == pytest.approx(float(line.frequency(BEARING, speed)))
    with pytest.raises(ParameterError, match="allowed"):
        lattice.family_lines(BEARING, speed, ("cage",), 400.0, 1, 1)


def _family_lines_by_loops(bearing, speed, kinds, f_max, sidebands, compliance, extra=()):
    """family_lines written as the plain loops over every combination (an independent
    reference for the vectorised listing): each lattice point once, named by its lowest order,
    the first listed of equal orders, sorted by frequency."""
    from jaxrotor.lines.analysis import Line

    c = analysis.characteristic_frequencies(bearing, speed)
    base = [float(v) for v in (c.ball_pass_inner, c.shaft, c.ball_pass_outer, c.ball_spin, c.cage)]
    reach = f_max + sidebands * base[1] + compliance * base[2]
    ms, ks = range(-sidebands, sidebands + 1), range(-compliance, compliance + 1)
    grid = [Line(m=m, k=k) for k in ks for m in ms]
    if "inner" in kinds:
        grid += [Line(n, m, k) for n in range(1, int(reach / base[0]) + 2) for k in ks for m in ms]
    if "outer" in kinds or not kinds:
        grid += [Line(m=m, k=k) for k in range(int(reach / base[2]) + 2) for m in ms]
    if "ball" in kinds:
        one = range(-min(sidebands, 1), min(sidebands, 1) + 1)
        grid += [
            Line(m=m, k=k, b=b, c=cc)
            for b in range(1, int(reach / base[3]) + 2)
            for k in ks
            for cc in ms
            for m in one
        ]
    best: dict = {}
    for line in [*grid, *extra]:
        f = sum(coef * fb for coef, fb in zip(line, base, strict=True))
        if f < 0:
            line, f = Line(*(-v for v in line)), -f
        if not (1e-9 * base[1] < f <= f_max):
            continue
        key = lattice.line_key(line, bearing.n_balls)
        if key not in best or line.order < best[key][1].order:
            best[key] = (f, line)
    return sorted(best.values(), key=lambda fl: fl[0])


@pytest.mark.parametrize("kinds", [("inner",), ("outer",), ("ball",), (), ("inner", "ball")])
def test_family_lines_equal_the_plain_loops(kinds):
    extra = [analysis.Line(2, -2), analysis.Line(0, 3, 1), analysis.Line(1, 1, 0, 1, 0)]
    for speed, (m, k) in [(50.0, (0, 0)), (150.0, (2, 1)), (333.0, (6, 4))]:
        want = _family_lines_by_loops(BEARING, speed, kinds, 3000.0, m, k, extra)
        assert lattice.family_lines(BEARING, speed, kinds, 3000.0, m, k, extra) == want


def test_a_synthetic_lattice_is_recovered_with_orders_from_the_data():
    """Lines n f_i + k Nf_cage + m f (|m| <= 2, |k| <= 1) with random amplitudes, 1 % noise."""
    speed, fs = 150.0, 5_000.0
    t = np.arange(int(2.0 * fs)) / fs
    truth = lattice.family_lines(BEARING, speed, ("inner",), 1_500.0, 2, 1)
    rng = np.random.default_rng(3)
    amps = rng.uniform(0.2, 1.0, len(truth))
    phases = rng.uniform(-np.pi, np.pi, len(truth))
    waves = zip(amps, phases, truth, strict=True)
    x = sum(a * np.cos(2 * np.pi * f * t + p) for a, p, (f, _) in waves)
    x = x + 0.01 * rng.standard_normal(t.size)
    fit = lattice.fit_lattice(x, t, BEARING, speed, f_max=1_500.0)
    assert fit.orders["sidebands"] >= 2 and fit.orders["compliance"] >= 1
    found = [fit.estimate(line, BEARING.n_balls) for _, line in truth]
    assert all(e is not None for e in found)
    z = [abs(e.amplitude - a) / e.uncertainty for a, e in zip(amps, found, strict=True) if e]
    assert np.quantile(z, 0.95) < 3.0 and max(z) < 5.0


def test_the_closest_pair_and_the_resolving_record():
    f = 150.0 / (2 * np.pi)
    gamma = BEARING.ball_diameter / BEARING.pitch_diameter
    f_i = 0.5 * BEARING.n_balls * f * (1 + gamma)
    assert lattice.closest_pair_hz(BEARING, 150.0) == pytest.approx(abs(4 * f_i - 19 * f))
    record = lattice.resolving_record(BEARING, 150.0)
    assert record == pytest.approx(lattice.RESOLVING_BINS / abs(4 * f_i - 19 * f))
    assert lattice.resolving_record(BEARING, 1e4) == 1.0  # at least 1 s


def test_summary_peaks_carry_their_uncertainty():
    fs = 10_000.0
    t = np.arange(10_000) / fs
    speed = 150.0
    lines = ["f", "2f_i", "2f_i-2f", "2Nf_cage+f"]
    amps = [1.0, 0.9, 0.4, 0.2]
    x = sum(
        a * np.cos(2 * np.pi * float(analysis.line_frequency(lab, BEARING, speed)) * t)
        for a, lab in zip(amps, lines, strict=True)
    )
    x = x + 1e-3 * np.random.default_rng(1).standard_normal(t.size)
    peaks = lattice.line_peaks(x, t, fs, BEARING, speed, count=6)
    named = {p.label: p for p in peaks if p.label}
    # 2Nf_cage+f is 0.66 bin from 2f_i-2f: no peak of its own
    for lab, a in zip(lines[:3], amps[:3], strict=True):
        u = named[lab].uncertainty
        assert u is not None and u < 0.01 * a
        assert abs(named[lab].amplitude - a) <= 4 * u + 1e-9
    assert math.isclose(named["2f_i-2f"].amplitude, 0.4, rel_tol=1e-2)
    projected = analysis.line_amplitude(x, t, named["2f_i-2f"].frequency)
    assert abs(projected - 0.4) > 0.04  # the projection reads its neighbour too (0.35 here)
