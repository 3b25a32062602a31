"""Signal analysis against synthetic signals with known content, and simulated fault signatures."""

import numpy as np
import pytest

import jaxrotor
from jaxrotor.lines import analysis as A

B = jaxrotor.paper_parameters().bearing


def test_spectrum_of_sinusoids_returns_their_amplitudes_and_frequencies():
    fs, n = 10_000.0, 20_000  # 0.5 Hz bins
    t = np.arange(n) / fs
    lines = {15.5: 2.2e-7, 75.0: 8.1e-7, 151.0: 5.3e-7, 1000.5: 1e-8}
    x = 3e-6 + sum(a * np.sin(2 * np.pi * f * t + f) for f, a in lines.items())
    freqs, amps = A.amplitude_spectrum(x, fs)
    freqs, amps = np.asarray(freqs), np.asarray(amps)
    for f, a in lines.items():
        i = int(np.argmin(abs(freqs - f)))
        assert freqs[i] == f
        assert abs(amps[i] / a - 1) < 1e-3, (f, amps[i], a)
    _, rect = A.amplitude_spectrum(x, fs, window="rect")
    assert abs(np.asarray(rect)[int(75 / 0.5)] / 8.1e-7 - 1) < 1e-9


def test_labeller_names_grid_lines_and_rejects_off_grid_lines():
    speed = 100.0
    fr = A.fault_frequencies(B, speed)
    f, fi = fr["f"], fr["f_i"]
    fs = 10_000.0
    t_rec, _ = A.bin_aligned_record(speed, B, 4.0)
    t = np.arange(round(t_rec * fs)) / fs
    truth = {
        "f": (f, 2e-7),
        "2f_i+f": (2 * fi + f, 8e-7),
        "2f_i": (2 * fi, 5e-7),
        "3f_i-f": (3 * fi - f, 3e-7),
        "Nf_cage": (fr["Nf_cage"], 1e-7),
    }
    off_grid = 0.5 * (fi + (fi + f)) + 0.37 * f  # between lines of the grid
    x = sum(a * np.cos(2 * np.pi * fr_ * t) for fr_, a in truth.values())
    x = x + 4e-7 * np.cos(2 * np.pi * off_grid * t)
    freqs, amps = A.amplitude_spectrum(x, fs)
    peaks = A.label_peaks(freqs, amps, B, speed, count=6)
    by_label = {p.label: p for p in peaks}
    for label, (freq, amp) in truth.items():
        assert label in by_label, (label, peaks)
        assert abs(by_label[label].frequency - freq) <= float(freqs[1])
        assert abs(by_label[label].amplitude / amp - 1) < 0.05
    unlabelled = [p for p in peaks if p.label is None]
    assert len(unlabelled) == 1 and abs(unlabelled[0].frequency - off_grid) < float(freqs[1])


def test_line_labels():
    assert A.line_label(2, 1) == "2f_i+f" and A.line_label(1, -2) == "f_i-2f"
    assert A.line_label(0, 3) == "3f" and A.line_label(4, 0) == "4f_i"


def test_stft_of_a_linear_chirp_follows_the_chirp():
    fs = 4000.0
    t = np.arange(0, 4.0, 1 / fs)
    f0, rate = 50.0, 100.0  # Hz, Hz/s
    x = 1e-6 * np.sin(2 * np.pi * (f0 * t + 0.5 * rate * t**2))
    tf = A.stft(x, fs, window_seconds=0.25)
    assert tf.frequency_resolution == 4.0
    ridge = tf.freqs[np.argmax(tf.amplitude, axis=1)]
    expected = f0 + rate * tf.times
    assert np.max(np.abs(ridge - expected)) <= tf.frequency_resolution
    # a steady sinusoid on a bin reads its amplitude in every frame
    steady = A.stft(1e-6 * np.sin(2 * np.pi * 100.0 * t), fs, window_seconds=0.25)
    np.testing.assert_allclose(steady.amplitude.max(axis=1), 1e-6, rtol=1e-3)


def test_envelope_spectrum_of_modulated_impulses_peaks_at_the_rate():
    fs = 20_000.0
    t = np.arange(0, 2.0, 1 / fs)
    rate, carrier = 37.0, 3000.0
    impacts = np.zeros_like(t)
    for t0 in np.arange(0.0, 2.0, 1 / rate):
        m = t >= t0
        impacts[m] += np.exp(-(t[m] - t0) * 800.0) * np.sin(2 * np.pi * carrier * (t[m] - t0))
    x = impacts * (1 + 0.5 * np.cos(2 * np.pi * 3.0 * t)) + 0.1 * np.sin(2 * np.pi * 50 * t)
    freqs, env = A.envelope_spectrum(x, fs, band=(2000.0, 4000.0))
    freqs, env = np.asarray(freqs), np.asarray(env)
    sel = freqs > 5
    assert abs(freqs[sel][np.argmax(env[sel])] - rate) <= freqs[1]


def test_poincare_section_samples_once_per_revolution():
    speed = 100.0
    t = np.linspace(0, 1, 100_001)
    x = np.cos(speed * t)
    ts, (xs,) = A.poincare_section(t, [x], speed)
    assert np.allclose(np.diff(ts), 2 * np.pi / speed, rtol=1e-12, atol=0)
    assert np.allclose(xs, 1.0, atol=1e-6)


@pytest.fixture(scope="module")
def simulated_spectra():
    speed = 100.0
    out = {}
    for width in (0.0, 1e-3):
        p = jaxrotor.paper_parameters(defect_width=width)
        t_rec, _ = A.bin_aligned_record(speed, p.bearing, 0.5)
        res = jaxrotor.simulate(p, speed, transient_seconds=0.3, record_seconds=t_rec)
        out[width] = A.amplitude_spectrum(res.channels["station_b_y"], res.sample_rate)
    return speed, out


def test_healthy_bearing_lines_are_at_the_varying_compliance_frequency(simulated_spectra):
    speed, spectra = simulated_spectra
    freqs, amps = (np.asarray(a) for a in spectra[0.0])
    fr = A.fault_frequencies(B, speed)
    peaks = A.label_peaks(freqs, amps, B, speed, count=10)
    bearing_lines = [p for p in peaks if abs(p.frequency - fr["f"]) > 2 * freqs[1]]  # not 1x
    assert bearing_lines[0].label == "Nf_cage"
    assert all(
        p.label and ("Nf_cage" in p.label or p.label.endswith("f")) for p in bearing_lines[:4]
    )


def test_inner_race_defect_lines_at_bpfi_combinations_and_not_bpfo(simulated_spectra):
    speed, spectra = simulated_spectra
    freqs, amps = (np.asarray(a) for a in spectra[1e-3])
    fr = A.fault_frequencies(B, speed)
    peaks = A.label_peaks(freqs, amps, B, speed, count=8)
    fault = [p for p in peaks if p.label and "f_i" in p.label]
    assert len(fault) >= 5, peaks
    df = freqs[1]
    for p in fault:  # within one bin of its line
        n_m = next((n, m) for n in range(13) for m in range(-6, 7) if A.line_label(n, m) == p.label)
        assert abs(p.frequency - (n_m[0] * fr["f_i"] + n_m[1] * fr["f"])) <= df
    assert peaks[0].label and "f_i" in peaks[0].label, "the strongest line is a fault line"
    # BPFO = N f_cage is not a defect line: no stronger than in the healthy bearing
    healthy = np.asarray(spectra[0.0][1])
    assert A.amplitude_at(freqs, amps, fr["Nf_cage"]) < 2.0 * A.amplitude_at(
        freqs, healthy, fr["Nf_cage"]
    )


def test_spectrum_is_the_same_traced_and_concrete_and_differentiable():
    """Concrete input runs in numpy (no compilation per record length); inside jit/grad the same
    formula runs in jax.numpy."""
    import jax
    import jax.numpy as jnp

    t = np.arange(1000) / 1e4
    x = 0.3 + 2.0 * np.sin(2 * np.pi * 120.0 * t) + 0.5 * np.cos(2 * np.pi * 370.0 * t)
    _f_np, a_np = A.amplitude_spectrum(x, 1e4)
    assert isinstance(a_np, np.ndarray)
    a_jit = jax.jit(lambda s: A.amplitude_spectrum(s, 1e4)[1])(jnp.asarray(x))
    np.testing.assert_allclose(np.asarray(a_jit), a_np, rtol=1e-12, atol=1e-14)
    assert np.isclose(a_np[12], 2.0, rtol=1e-12, atol=0) and np.isclose(
        a_np[37], 0.5, rtol=1e-12, atol=0
    )
    g = jax.jit(jax.grad(lambda s: A.amplitude_spectrum(s * x, 1e4)[1][12]))(1.0)
    assert np.isclose(float(g), 2.0, rtol=1e-10, atol=0)  # the line scales with the signal
