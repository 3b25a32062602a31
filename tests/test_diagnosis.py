"""jaxrotor.measurement.diagnosis against signals whose answer is known, closed forms, and the MFPT
records.

The synthetic records are built here from their definition (impacts at a fault rate ringing a
resonance in noise, :func:`jaxrotor.measurement.diagnosis.synthetic_record`); the MFPT tests read
``../shared/data/mfpt`` and skip when it is absent (CC BY-NC-SA data, never copied here).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from jaxrotor.measurement import diagnosis as dg

MFPT = Path(__file__).resolve().parents[2] / "shared" / "data" / "mfpt"
MFPT_ORDERS = "BPFO=3.245,BPFI=4.755,BSF=2.5564,FTF=0.5935"
# the NICE bearing of the MFPT set (its README): 8 balls of 0.235 in on a 1.245 in pitch, 0 deg
NICE = (8, 0.235 * 0.0254, 1.245 * 0.0254)
FAULT = dg.fault_frequencies(25.0, *NICE)


# ----------------------------------------------------------------------------- fault frequencies


def test_fault_frequencies_match_the_published_values_of_the_mfpt_bearing():
    # published with the data set: BPFO 81.125, BPFI 118.875, BSF 63.91 Hz at 25 Hz
    assert FAULT.bpfo == pytest.approx(81.125, rel=2e-4)
    assert FAULT.bpfi == pytest.approx(118.875, rel=2e-4)
    assert FAULT.bsf == pytest.approx(63.91, rel=1e-3)
    # the identities of rolling kinematics: BPFO + BPFI = N f_r, BPFO = N FTF
    assert FAULT.bpfo + FAULT.bpfi == pytest.approx(8 * 25.0, rel=1e-14)
    assert FAULT.bpfo == pytest.approx(8 * FAULT.ftf, rel=1e-14)


def test_fault_frequencies_agree_with_the_bearing_model():
    from jaxrotor import paper_parameters
    from jaxrotor.model.bearing import characteristic_frequencies

    b = paper_parameters().bearing
    speed = 2 * math.pi * 30.0
    model = characteristic_frequencies(b, speed)
    ff = dg.fault_frequencies(30.0, b.n_balls, b.ball_diameter, b.pitch_diameter)
    assert float(model.cage) == pytest.approx(ff.ftf, rel=1e-12)
    assert float(model.ball_pass_inner) == pytest.approx(ff.bpfi, rel=1e-12)
    assert float(model.ball_spin) == pytest.approx(ff.bsf, rel=1e-12)
    assert float(model.ball_pass_outer) == pytest.approx(ff.bpfo, rel=1e-12)


def test_inputs_that_contradict_each_other_are_refused_naming_the_slip(tmp_path, capsys):
    """A ball too large for its pitch circle (N D_b-sized balls do not fit: D_b <= d_m
    sin(pi/N)) names the unit slip; a shaft above a tenth of the sample rate names rpm typed
    as Hz (1500 rpm is 25 Hz); a --geometry in mm names the metres it meant."""
    from jaxrotor import cli

    n, db, dm = NICE
    with pytest.raises(dg.ParameterError, match=r"do not fit .* in mm"):
        dg.fault_frequencies(25.0, n, db * 1e3, dm)  # the ball in mm, the pitch in m
    assert dg.fault_frequencies(25.0, n, dm * math.sin(math.pi / n), dm).bpfo > 0  # touching
    x = dg.synthetic_record("inner", FAULT, sample_rate=12_000.0, seconds=0.2)
    with pytest.raises(dg.ParameterError, match=r"1500 rpm is 25 Hz"):
        dg.diagnose(x, 12_000.0, dg.fault_frequencies(1500.0, *NICE))
    record = tmp_path / "x.npy"
    np.save(record, x)
    base = ["diagnose", str(record), "--sample-rate", "12000", "--out", str(tmp_path / "d")]
    geometry = ["--geometry", f"8,{db * 1e3:g},{dm * 1e3:g},0"]  # millimetres
    assert cli.main([*base, "--shaft-hz", "25", *geometry]) == 2
    err = capsys.readouterr().err
    assert "likely slip is millimetres" in err and f"8,{db:g},{dm:g},0" in err
    assert cli.main([*base, "--shaft-hz", "1500", "--geometry", f"8,{db},{dm},0"]) == 2
    assert "rpm given as Hz" in capsys.readouterr().err


def test_contact_angle_lowers_the_geometric_ratio():
    a = dg.fault_frequencies(25.0, *NICE, contact_angle=math.radians(40))
    r = NICE[1] * math.cos(math.radians(40)) / NICE[2]
    assert a.bpfi == pytest.approx(4 * 25 * (1 + r), rel=1e-14)


def test_orders_roundtrip_and_errors():
    ff = dg.fault_frequencies_from_orders(25.0, FAULT.orders())
    assert ff == pytest.approx(FAULT)
    with pytest.raises(ValueError, match="missing FTF"):
        dg.fault_frequencies_from_orders(25.0, {"BPFO": 3, "BPFI": 5, "BSF": 2.5})
    with pytest.raises(ValueError, match="BPFI = -1"):
        dg.fault_frequencies_from_orders(25.0, {"BPFO": 3, "BPFI": -1, "BSF": 2.5, "FTF": 0.4})


def test_geometry_from_orders_inverts_the_kinematics():
    from jaxrotor.measurement.diagnosis_model import geometry_from_orders

    g = geometry_from_orders(FAULT.orders(), NICE[2])
    assert g.n_balls == 8
    assert g.ball_diameter == pytest.approx(NICE[1], rel=1e-12)
    with pytest.raises(ValueError, match="whole number of balls"):
        geometry_from_orders({"BPFO": 3.3, "BPFI": 4.2, "BSF": 2.0, "FTF": 0.4}, 0.03)


# ----------------------------------------------------------------------------- shaft speed


def test_shaft_speed_from_a_tacho_pulse_train():
    fs, f = 10_000.0, 24.713
    t = np.arange(int(3 * fs)) / fs
    tacho = 5.0 * ((t * f * 2) % 1.0 < 0.1)  # two pulses a revolution, 0/5 V
    assert dg.shaft_speed_from_tacho(tacho, fs, pulses_per_rev=2) == pytest.approx(f, rel=2e-5)
    with pytest.raises(ValueError, match="constant"):
        dg.shaft_speed_from_tacho(np.ones(100), fs)


def test_shaft_speed_refined_from_its_harmonics():
    fs, f = 20_000.0, 24.81
    rng = np.random.default_rng(1)
    t = np.arange(int(4 * fs)) / fs
    x = sum(np.cos(2 * np.pi * k * f * t + k) / k for k in range(1, 5))
    x = x + 0.5 * rng.standard_normal(len(t))
    # 0.25 Hz resolution; the interpolated peak lands within a twentieth of it
    assert dg.refine_shaft_speed(x, fs, 25.0) == pytest.approx(f, abs=0.0125)


# ----------------------------------------------------------------------------- the signal


def test_spectral_kurtosis_of_noise_and_of_a_tone():
    rng = np.random.default_rng(2)
    fs = 10_000.0
    f, sk = dg.spectral_kurtosis(rng.standard_normal(200_000), fs, 128)
    inner = (f > 200) & (f < 4800)
    assert abs(np.mean(sk[inner])) < 0.02  # Gaussian: 0
    t = np.arange(200_000) / fs
    f, sk = dg.spectral_kurtosis(np.cos(2 * np.pi * 1250.0 * t), fs, 128)
    assert sk[np.argmin(abs(f - 1250.0))] == pytest.approx(-1.0, abs=1e-6)  # a tone: -1


def test_kurtosis_of_a_band_envelope_closed_forms():
    rng = np.random.default_rng(3)
    c = rng.standard_normal(400_000) + 1j * rng.standard_normal(400_000)
    assert dg._kurtosis(c) == pytest.approx(0.0, abs=0.02)  # circular Gaussian
    assert dg._kurtosis(np.exp(1j * np.linspace(0, 50, 1000))) == pytest.approx(-1.0)
    # one impulse in M samples: E|c|^4 / (E|c|^2)^2 = M
    spike = np.zeros(500, complex)
    spike[7] = 3.0
    assert dg._kurtosis(spike) == pytest.approx(500 - 2.0)


def test_kurtogram_tree_and_bands():
    assert dg.band_counts(3) == [1, 2, 3, 4, 6, 8]
    rng = np.random.default_rng(4)
    k = dg.fast_kurtogram(rng.standard_normal(2**14), 1000.0, max_level=4)
    assert k.levels == (0.0, 1.0, 1.6, 2.0, 2.6, 3.0, 3.6, 4.0)
    assert [len(v) for v in k.kurtosis] == [1, 2, 3, 4, 6, 8, 12, 16]
    assert k.image().shape == (8, 48)
    narrow = dg.fast_kurtogram(rng.standard_normal(2**14), 1000.0, min_bandwidth_hz=100.0)
    assert min(500.0 / len(v) for v in narrow.kurtosis) >= 100.0


def test_squared_envelope_of_an_am_tone_closed_form():
    # x = (1 + m cos w_m t) cos w_c t: squared envelope
    # 1 + m^2/2 + 2 m cos w_m t + m^2/2 cos 2 w_m t
    fs, fc, fm, m = 10_000.0, 2_000.0, 40.0, 0.5
    t = np.arange(int(2 * fs)) / fs
    x = (1 + m * np.cos(2 * np.pi * fm * t)) * np.cos(2 * np.pi * fc * t)
    f, ses = dg.squared_envelope_spectrum(x, fs, (1_500.0, 2_500.0))
    at = lambda freq: ses[np.argmin(abs(f - freq))]
    assert at(fm) == pytest.approx(2 * m, rel=1e-3)
    assert at(2 * fm) == pytest.approx(m * m / 2, rel=1e-3)


def test_cepstral_prewhitening_flattens_the_spectrum_and_keeps_the_phase():
    rng = np.random.default_rng(5)
    x = np.convolve(rng.standard_normal(4096), [1.0, 0.9, 0.5], mode="same")
    x = x + 3 * np.cos(2 * np.pi * 0.1 * np.arange(4096))
    w = dg.cepstral_prewhitening(x)
    X, W = np.fft.rfft(x - x.mean())[1:-1], np.fft.rfft(w)[1:-1]
    assert np.allclose(abs(W), 1.0, atol=1e-9)
    assert np.allclose(np.angle(W / X), 0.0, atol=1e-9)


# ----------------------------------------------------------------------------- diagnosis


@pytest.mark.parametrize(
    ("kind", "verdict", "family"),
    [("inner", "inner", "BPFI"), ("outer", "outer", "BPFO"), ("ball", "ball", "BSF")],
)
def test_synthetic_fault_at_minus_10_db(kind, verdict, family):
    """Impacts at a fault rate 1 % below nominal, ringing 3 kHz, at -10 dB SNR in noise."""
    for seed in (0, 1):
        x = dg.synthetic_record(kind, FAULT, snr_db=-10.0, slip=-0.01, seed=seed)
        d = dg.diagnose(x, 20_000.0, FAULT)
        lo, hi = d.band_hz
        assert lo <= 3_000.0 <= hi, d.band_hz  # the kurtogram finds the resonance
        assert d.verdict == verdict, d.evidence
        match = d.family(family)
        assert match.slip == pytest.approx(-0.01, abs=1.5e-3)
        assert len(match.harmonics) >= 4
    if kind == "inner":
        assert len(match.sidebands) >= 4  # the +-f_r sidebands of the load-zone modulation


def test_healthy_signal_gets_none():
    for seed in range(4):
        x = dg.synthetic_record("none", FAULT, snr_db=-10.0, seed=seed)
        d = dg.diagnose(x, 20_000.0, FAULT)
        assert d.verdict == "none", d.evidence


def _line(order, f, amp, floor=0.01):
    return dg.SpectralLine(order, 0, f, amp, 20 * math.log10(amp / floor))


def _match(name, f0, amps, floor=0.01):
    spec = dg.FamilySpec(name, f0, 5)
    lines = tuple(_line(k, k * f0, a, floor) for k, a in enumerate(amps, start=1) if a)
    return dg.FamilyMatch(spec, f0, 0.0, lines, ())


def test_a_line_two_families_claim_counts_for_neither():
    """3 x 80 Hz and 2 x 120 Hz are one line: both families name it shared and it counts for
    neither; a family without its fundamental claims no line (its 2x is the other's)."""
    outer = _match("BPFO", 80.0, [1.0, 0.5, 0.9, 0.2, 0.0])
    inner = _match("BPFI", 120.0, [0.3, 0.9, 0.0, 0.0, 0.0])
    a, b = dg.assign_lines((outer, inner), 0.5, 25.0)
    assert a.shared == ((3, "BPFI"),) and b.shared == ((2, "BPFO"),)
    assert [h.order for h in a.own] == [1, 2, 4] and a.strength == pytest.approx(1.7)
    assert [h.order for h in b.own] == [1] and not b.detected  # its 2x was the shared line
    assert dg.verdict((a, b))[0] == "outer"
    orphan = _match("BPFI", 120.0, [0.0, 0.9, 0.0, 0.0, 0.0])  # no fundamental: claims nothing
    a, b = dg.assign_lines((outer, orphan), 0.5, 25.0)
    assert a.shared == () and a.strength == pytest.approx(2.6)
    assert b.shared == ((2, "BPFO"),)
    assert "BPFI's 2x is BPFO's" in dg.verdict((a, b))[1]


def test_families_within_their_uncertainty_are_ambiguous():
    """Strengths 2.0 and 1.9, sigma = floor / sqrt(2 ln 2) per line, two lines a family: 0.1
    apart is past 2 x 0.0170 combined at a floor of 0.01 (the stronger family's fault) and within
    2 x 0.085 at 0.05 (ambiguous, naming both)."""
    sigma = math.hypot(*(math.sqrt(2) * 0.01 / math.sqrt(2 * math.log(2)),) * 2)
    assert sigma == pytest.approx(0.0170, abs=1e-4)
    close = (_match("BPFO", 80.0, [1.0, 1.0]), _match("BPFI", 130.0, [1.0, 0.9]))
    found, evidence = dg.verdict(dg.assign_lines(close, 0.5, 25.0))
    assert found == "outer"  # 0.1 > 2 sigma = 0.034
    near = (_match("BPFO", 80.0, [1.0, 1.0], 0.05), _match("BPFI", 130.0, [1.0, 0.9], 0.05))
    found, evidence = dg.verdict(dg.assign_lines(near, 0.5, 25.0))
    assert found == "ambiguous" and "BPFO (outer) or BPFI (inner)" in evidence  # 2 sigma = 0.17
    apart = (_match("BPFO", 80.0, [1.0, 1.0]), _match("BPFI", 130.0, [0.5, 0.5]))
    assert dg.verdict(dg.assign_lines(apart, 0.5, 25.0))[0] == "outer"


def test_a_family_on_shaft_harmonics_is_flagged_not_detected():
    """A family whose every line sits on n f_r (6 x 25 Hz and its multiples) cannot be told
    from the shaft's own lines; 6.2 x 25 Hz can."""
    on = dg.assign_lines((_match("BPFI", 150.0, [1.0, 0.8, 0.5]),), 0.5, 25.0)[0]
    assert on.on_shaft_harmonics and not on.detected
    assert "flagged: its lines lie on shaft harmonics" in dg.verdict((on,))[1]
    off = dg.assign_lines((_match("BPFI", 155.0, [1.0, 0.8, 0.5]),), 0.5, 25.0)[0]
    assert not off.on_shaft_harmonics and off.detected


def test_noise_bins_pass_the_threshold_at_the_documented_rate():
    """The squared-envelope spectrum of band-limited Gaussian noise: the fraction of bins
    standing 10 dB over their local median floor is 2^-10 (Rayleigh magnitudes), within the
    counting error of some 4000 expected."""
    rng = np.random.default_rng(4)
    over = total = 0
    for _ in range(10):
        f, ses = dg.squared_envelope_spectrum(rng.standard_normal(80_000), 20_000.0, (2e3, 6e3))
        inside = np.flatnonzero((f > 50.0) & (f < 1_500.0))[::3]  # every third: less correlated
        floors = np.array([dg.noise_floor(f, ses, float(f[i]), 25.0) for i in inside])
        over += int(np.sum(ses[inside] >= 10**0.5 * floors))
        total += len(inside)
    expected = dg.false_alarm_per_bin(10.0) * total
    assert abs(over - expected) < 4 * math.sqrt(expected) + 0.1 * expected, (over, expected)


def test_healthy_records_with_gear_tones_raise_no_alarm():
    """Shaft harmonics, a gear-like tone modulated at the shaft rate and noise: no family
    detected on 60 records (benchmarks/diagnosis_false_alarms.py runs 1000)."""
    rng = np.random.default_rng(11)
    for i in range(60):
        x = dg.synthetic_record(
            "none", FAULT, gear_teeth=(19, 27, 41)[i % 3], seed=int(rng.integers(2**31))
        )
        d = dg.diagnose(x, 20_000.0, FAULT)
        assert d.verdict == "none", d.evidence


def _low_passed(x, rate, cutoff):
    f = np.fft.rfftfreq(len(x), 1 / rate)
    return np.fft.irfft(np.where(f <= cutoff, np.fft.rfft(x), 0.0), n=len(x))


def _spikes(n, rate, band, rng, level=1e-4):
    """A few impulses band-passed to ``band`` [Hz]: almost no energy, kurtosis in the hundreds."""
    x = np.zeros(n)
    x[rng.integers(0, n, 6)] = level
    f = np.fft.rfftfreq(n, 1 / rate)
    return np.fft.irfft(np.where((f > band[0]) & (f < band[1]), np.fft.rfft(x), 0.0), n=n)


def test_the_kurtogram_leaves_out_empty_bands_and_the_anti_alias_region():
    """A 48 kHz outer-race record recorded up to 12 kHz, with rare spikes of almost no energy
    at 14-18 kHz (inside the usable range) and at 22-23.5 kHz (the anti-alias region above 0.9
    Nyquist): without the two rules the kurtogram picks a spike band; with them, the
    resonance's band (3 kHz), and the verdict is outer."""
    rate, rng = 48_000.0, np.random.default_rng(3)
    x = _low_passed(dg.synthetic_record("outer", FAULT, sample_rate=rate, seed=2), rate, 12e3)
    empty = x + _spikes(len(x), rate, (14e3, 18e3), rng)
    alias = x + _spikes(len(x), rate, (22e3, 23.5e3), rng)
    for y in (empty, alias):  # neither rule
        old = dg.fast_kurtogram(
            y, rate, min_bandwidth_hz=500.0, usable_fraction=1.0, empty_band_db=1e9
        )
        assert old.band_hz[0] >= 14e3 and old.max_kurtosis > 20  # a spike band wins
    # each rule alone leaves its band out: the energy rule the empty one, the region the alias
    energy = dg.fast_kurtogram(empty, rate, min_bandwidth_hz=500.0, usable_fraction=1.0)
    region = dg.fast_kurtogram(alias, rate, min_bandwidth_hz=500.0, empty_band_db=1e9)
    for k in (energy, region):
        assert k.band_hz[0] <= 3e3 <= k.band_hz[1], k.band_hz
    assert region.top_hz == pytest.approx(21.6e3) and energy.top_hz == pytest.approx(24e3)
    assert np.isnan(np.concatenate(energy.kurtosis)).any()  # the bands left out, NaN
    for y in (empty, alias):
        assert dg.diagnose(y, rate, FAULT).verdict == "outer"


def test_auto_prewhitening_reports_the_clearer_analysis_and_why():
    """Of two analyses, the one that detects a family where the other does not, whichever it
    is; where both detect one, the one standing more sigma over its noise."""
    found = dg.diagnose(
        dg.synthetic_record("outer", FAULT, seed=5), 20_000.0, FAULT, prewhiten=False
    )
    empty = dg.diagnose(
        dg.synthetic_record("none", FAULT, seed=5), 20_000.0, FAULT, prewhiten=False
    )
    assert dg.clarity(empty) == 0.0 and dg.clarity(found) > 5
    chosen = dg.clearer(empty, found._replace(prewhitened=True))
    assert chosen.verdict == "outer" and chosen.prewhitened
    assert chosen.analysis.startswith("pre-whitened: its verdict 'outer'")
    chosen = dg.clearer(found, empty._replace(prewhitened=True))
    assert chosen.verdict == "outer" and not chosen.prewhitened and "raw" in chosen.analysis
    weaker = dg.diagnose(
        dg.synthetic_record("outer", FAULT, seed=5, snr_db=-14.0), 20_000.0, FAULT, prewhiten=False
    )
    assert 0 < dg.clarity(weaker) < dg.clarity(found)
    assert dg.clearer(weaker, found._replace(prewhitened=True)).prewhitened
    auto = dg.diagnose(dg.synthetic_record("inner", FAULT, seed=1), 20_000.0, FAULT)
    assert auto.verdict == "inner" and "(auto: the clearer)" in auto.analysis
    assert dg.as_json(auto)["analysis"] == auto.analysis


def test_a_given_band_and_the_json_report():
    x = dg.synthetic_record("outer", FAULT, seed=3)
    d = dg.diagnose(x, 20_000.0, FAULT, band=(2_000.0, 4_000.0))
    assert d.kurtogram is None and d.verdict == "outer"
    report = json.loads(json.dumps(dg.as_json(d)))
    assert report["band_hz"] == [2000.0, 4000.0]
    assert set(report["families"]) == {"BPFO", "BPFI", "BSF", "FTF"}
    bsf = report["families"]["BSF"]
    assert bsf["nominal_hz"] == pytest.approx(FAULT.bsf)
    assert bsf["line_spacing_hz"] == pytest.approx(2 * FAULT.bsf)
    bpfo = report["families"]["BPFO"]
    for key in ("nominal_hz", "measured_hz", "slip", "harmonics", "sidebands", "score"):
        assert key in bpfo
    assert bpfo["harmonics"][0]["order"] == 1


def test_diagnose_refuses_a_rate_that_cannot_hold_the_families():
    with pytest.raises(ValueError, match="sample rate"):
        dg.diagnose(np.zeros(4096), 500.0, FAULT)


# ----------------------------------------------------------------------------- the command


def _write_mat(path: Path, x, fs):
    from scipy.io import savemat

    savemat(path, {"bearing": {"gs": x, "sr": fs, "rate": 25}})


def test_diagnose_command_on_a_matlab_struct(tmp_path, capsys):
    from jaxrotor.cli import main

    x = dg.synthetic_record("inner", FAULT, seed=6)
    _write_mat(tmp_path / "rec.mat", x, 20_000.0)
    geometry = f"8,{NICE[1]},{NICE[2]},0"
    argv = ["diagnose", str(tmp_path / "rec.mat"), "--channel", "bearing.gs"]
    argv += ["--sample-rate", "bearing.sr", "--shaft-hz", "25", "--geometry", geometry]
    assert main([*argv, "--out", str(tmp_path / "out")]) == 0
    report = json.loads((tmp_path / "out" / "diagnosis.json").read_text())
    assert report["verdict"] == "inner"
    assert report["record"]["sample_rate_hz"] == 20_000.0
    assert (tmp_path / "out" / "diagnosis.png").stat().st_size > 10_000
    assert "verdict 'inner'" in capsys.readouterr().out
    # a missing field: exit 2, one line naming the file, the field and what is there
    bad = ["diagnose", str(tmp_path / "rec.mat"), "--channel", "bearing.acc", "--shaft-hz", "25"]
    assert main([*bad, "--orders", MFPT_ORDERS, "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err
    assert "bearing.acc" in err and "bearing.gs" in err and "rec.mat" in err


def test_diagnose_command_needs_the_bearing_once(tmp_path, capsys):
    from jaxrotor.cli import main

    np.save(tmp_path / "x.npy", dg.synthetic_record("outer", FAULT))
    argv = ["diagnose", str(tmp_path / "x.npy"), "--sample-rate", "20000", "--shaft-hz", "25"]
    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    assert "one of --geometry, --orders, --bearing" in capsys.readouterr().err
    assert main([*argv, "--orders", "BPFO=3", "--out", str(tmp_path / "o")]) == 2
    assert "missing" in capsys.readouterr().err


# ----------------------------------------------------------------------------- MFPT records

needs_mfpt = pytest.mark.skipif(not MFPT.is_dir(), reason="../shared/data/mfpt is absent")


def _mfpt(name: str, tmp_path: Path) -> dict:
    from jaxrotor.cli import main

    argv = ["diagnose", str(MFPT / name), "--channel", "bearing.gs", "--sample-rate"]
    argv += ["bearing.sr", "--shaft-hz", "25", "--orders", MFPT_ORDERS, "--out", str(tmp_path)]
    assert main(argv) == 0
    return json.loads((tmp_path / "diagnosis.json").read_text())


@needs_mfpt
def test_mfpt_inner_race_fault(tmp_path):
    from jaxrotor.measurement.records import read_record

    report = _mfpt("InnerRaceFault_vload_1.mat", tmp_path)
    assert report["verdict"] == "inner"
    bpfi = report["families"]["BPFI"]
    # the envelope spectrum's own peak within the slip window, found here independently
    rec = read_record(
        MFPT / "InnerRaceFault_vload_1.mat", channel="bearing.gs", sample_rate="bearing.sr"
    )
    f, ses = dg.squared_envelope_spectrum(rec.signal, rec.sample_rate, tuple(report["band_hz"]))
    window = (f > 118.875 * 0.98) & (f < 118.875 * 1.02)
    peak = f[window][np.argmax(ses[window])]
    assert abs(bpfi["measured_hz"] - peak) < 0.5
    assert -0.02 < bpfi["slip"] < 0  # measured below nominal (the data's README: about 1 %)


@needs_mfpt
def test_mfpt_outer_race_fault(tmp_path):
    report = _mfpt("OuterRaceFault_vload_1.mat", tmp_path)
    assert report["verdict"] == "outer"
    assert len(report["families"]["BPFO"]["harmonics"]) >= 4


# ----------------------------------------------------------------------------- the model beside


def test_simulated_acceleration_is_newtons_law_at_station_b():
    """m_B a_y = F_bearing,y + k (y_disk - y_B) - c_o v_B - m_B g (Eq. 18's station B row),
    written out here from the recorded channels."""
    import jaxrotor
    from jaxrotor.measurement import diagnosis_model as dm

    p = dm.model_parameters(dm.BearingGeometry(*NICE), "outer")
    assert p.bearing.n_balls == 8 and p.bearing.ball_diameter == NICE[1]
    res = jaxrotor.simulate(
        p, 2 * math.pi * 25.0, transient_periods=20, record_seconds=0.05, sample_rate=50_000.0
    )
    a = dm.station_acceleration(res)
    r, c = p.rotor, res.channels
    force = (
        c["bearing_b_fy"]
        + r.shaft_stiffness * (c["disk_y"] - c["station_b_y"])
        - r.station_damping * c["station_b_vy"]
        - r.station_mass_b * r.gravity
    )
    assert np.max(abs(force / r.station_mass_b - a)) < 1e-12 * np.max(abs(a))


def test_model_beside_a_synthetic_outer_race_record(tmp_path):
    from jaxrotor.cli import main

    np.save(tmp_path / "x.npy", dg.synthetic_record("outer", FAULT, seed=7))
    argv = ["diagnose", str(tmp_path / "x.npy"), "--sample-rate", "20000", "--shaft-hz", "25"]
    argv += ["--geometry", f"8,{NICE[1]},{NICE[2]},0", "--simulate", "inner,outer"]
    # a 1 s record: on 0.5 s the model's inner-race fundamental stands 11.8 dB, under the threshold
    argv += ["--sim-transient", "20", "--sim-record", "1.0", "--out", str(tmp_path / "o")]
    assert main(argv) == 0
    report = json.loads((tmp_path / "o" / "diagnosis.json").read_text())
    model = report["model"]
    assert model["closest"] == "outer", model["structure_distance_db"]
    assert model["simulated"]["outer"]["verdict"] == "outer"
    assert model["simulated"]["inner"]["verdict"] == "inner"
    assert (tmp_path / "o" / "model_beside.png").is_file()


def test_diagnose_command_with_a_tacho_and_a_catalogue_bearing(tmp_path):
    from jaxrotor.cli import main
    from jaxrotor.model import catalogue

    g = catalogue.geometry("6205")
    shaft = 29.3
    ff = dg.fault_frequencies(shaft, g["n_balls"], g["ball_diameter"], g["pitch_diameter"])
    x = dg.synthetic_record("outer", ff, seed=8)
    t = np.arange(len(x)) / 20_000.0
    tacho = np.where((t * shaft) % 1.0 < 0.05, 5.0, 0.0)  # one pulse a revolution
    np.savez(tmp_path / "r.npz", acc=x, tacho=tacho, fs=np.array(20_000.0))
    argv = ["diagnose", str(tmp_path / "r.npz"), "--channel", "acc", "--sample-rate", "fs"]
    argv += ["--tacho", "tacho", "--bearing", "6205", "--out", str(tmp_path / "o")]
    assert main(argv) == 0
    report = json.loads((tmp_path / "o" / "diagnosis.json").read_text())
    assert report["shaft_hz"] == pytest.approx(shaft, rel=1e-4)
    assert report["shaft_source"] == "tacho channel tacho"
    assert report["verdict"] == "outer"
    assert report["families"]["BPFO"]["nominal_hz"] == pytest.approx(ff.bpfo, rel=1e-4)


# ----------------------------------------------------------------------------- many records


def test_diagnose_over_a_folder_writes_one_table_with_each_records_category(tmp_path, capsys):
    """A folder of four records (inner, outer, healthy, one unreadable): a folder per record,
    and table.csv / table.json with each verdict, its category and each family's line; the
    unreadable record is a row with its error, and the others still run. A glob picks two."""
    import csv

    from jaxrotor.cli import main

    data = tmp_path / "records"
    data.mkdir()
    for kind in ("inner", "outer", "none"):
        np.save(data / f"{kind}.npy", dg.synthetic_record(kind, FAULT, seed=4))
    (data / "broken.csv").write_text("not a number\n")
    argv = ["--sample-rate", "20000", "--shaft-hz", "25", "--geometry", f"8,{NICE[1]},{NICE[2]},0"]
    assert main(["diagnose", str(data), *argv, "--out", str(tmp_path / "o")]) == 0
    rows = {Path(r["file"]).stem: r for r in csv.DictReader(open(tmp_path / "o" / "table.csv"))}
    assert set(rows) == {"inner", "outer", "none", "broken"}
    assert (rows["inner"]["verdict"], rows["inner"]["category"]) == ("inner", "clear")
    assert (rows["outer"]["verdict"], rows["outer"]["category"]) == ("outer", "clear")
    assert (rows["none"]["verdict"], rows["none"]["category"]) == ("none", "not")
    assert rows["broken"]["verdict"] == "error" and rows["broken"]["evidence"]
    assert float(rows["inner"]["BPFI_measured_hz"]) == pytest.approx(FAULT.bpfi * 0.99, rel=2e-3)
    table = json.loads((tmp_path / "o" / "table.json").read_text())
    assert [r["file"] for r in table["records"]] == sorted(r["file"] for r in table["records"])
    for kind in ("inner", "outer", "none"):
        assert (tmp_path / "o" / kind / "diagnosis.json").is_file()
        assert (tmp_path / "o" / kind / "diagnosis.png").is_file()
    assert "4 records: 2 clear, 0 partial, 2 not" in capsys.readouterr().out
    assert main(["diagnose", str(data / "[io]*.npy"), *argv, "--out", str(tmp_path / "g")]) == 0
    rows = list(csv.DictReader(open(tmp_path / "g" / "table.csv")))
    assert sorted(Path(r["file"]).stem for r in rows) == ["inner", "outer"]


def test_a_records_category_follows_its_evidence():
    """clear: a fault family with three or more harmonics of its own, standing 10 sigma;
    partial: less, or ambiguous; not: none."""
    from jaxrotor.measurement import survey

    clear = dg.diagnose(dg.synthetic_record("outer", FAULT, seed=5), 20_000.0, FAULT)
    assert clear.verdict == "outer" and survey.category(clear) == "clear"
    fewer = clear._replace(
        families=tuple(
            m._replace(harmonics=m.harmonics[:2]) if m.spec.name == "BPFO" else m
            for m in clear.families
        )
    )
    assert survey.category(fewer) == "partial"
    assert survey.category(clear._replace(verdict="ambiguous")) == "partial"
    assert survey.category(clear._replace(verdict="none")) == "not"
