"""jaxrotor.measurement.records: each format written here by an independent writer (the standard
library's wave, numpy, scipy.io.savemat, plain text) and read back; errors name the file and the
field."""

from __future__ import annotations

import wave

import numpy as np
import pytest

from jaxrotor.measurement.records import RecordError, read_record

FS = 8_000.0
X = np.sin(2 * np.pi * 50.0 * np.arange(800) / FS)


def test_wav_pcm16_two_channels(tmp_path):
    pcm = np.stack([np.round(X * 16000), np.round(-X * 8000)], axis=1).astype("<i2")
    with wave.open(str(tmp_path / "r.wav"), "wb") as w:
        w.setnchannels(2)
        w.setsampwidth(2)
        w.setframerate(int(FS))
        w.writeframes(pcm.tobytes())
    rec = read_record(tmp_path / "r.wav", channel="1")
    assert rec.sample_rate == FS
    assert np.allclose(rec.signal, -X * 8000 / 32768, atol=1 / 32768)  # full scale
    with pytest.raises(RecordError, match="2 channels"):
        read_record(tmp_path / "r.wav")


def test_wav_float_via_scipy(tmp_path):
    from scipy.io import wavfile

    wavfile.write(tmp_path / "f.wav", int(FS), X.astype(np.float32))
    rec = read_record(tmp_path / "f.wav")
    assert np.allclose(rec.signal, X, atol=1e-7) and rec.sample_rate == FS


def test_csv_one_column_and_time_value(tmp_path):
    (tmp_path / "one.csv").write_text("\n".join(f"{v:.17g}" for v in X))
    rec = read_record(tmp_path / "one.csv", sample_rate=FS)
    assert np.array_equal(rec.signal, X)
    t = np.arange(len(X)) / FS
    rows = ["time,acc"] + [f"{a:.17g},{b:.17g}" for a, b in zip(t, X, strict=True)]
    (tmp_path / "two.csv").write_text("\n".join(rows))
    rec = read_record(tmp_path / "two.csv")
    assert rec.sample_rate == pytest.approx(FS, rel=1e-9) and rec.channel == "acc"
    with pytest.raises(RecordError, match="no sample rate"):
        read_record(tmp_path / "one.csv")
    (tmp_path / "bad.csv").write_text("0,1\n0.1,2\n0.5,3\n" + "1,1\n" * 70)
    with pytest.raises(RecordError, match="not uniform"):
        read_record(tmp_path / "bad.csv")


def test_whitespace_columns_and_ragged_rows(tmp_path):
    t = np.arange(len(X)) / FS
    rows = ["# time value", *(f"{a:.17g}  {b:.17g}" for a, b in zip(t, X, strict=True))]
    (tmp_path / "ws.txt").write_text("\n".join(rows))
    rec = read_record(tmp_path / "ws.txt", sample_rate=FS, channel="1")
    assert np.array_equal(rec.signal, X)
    (tmp_path / "ragged.csv").write_text("1,2\n3\n" * 40)
    with pytest.raises(RecordError, match=r"rows of different lengths \(\[1, 2\] values\)"):
        read_record(tmp_path / "ragged.csv", sample_rate=FS)


def test_npy_and_npz_with_a_rate_field(tmp_path):
    np.save(tmp_path / "x.npy", X)
    assert np.array_equal(read_record(tmp_path / "x.npy", sample_rate=FS).signal, X)
    np.savez(tmp_path / "x.npz", acc=X, fs=np.array(FS), unit=np.array("m/s^2"))
    rec = read_record(tmp_path / "x.npz", channel="acc", sample_rate="fs")
    assert rec.sample_rate == FS and rec.unit == "m/s^2"
    with pytest.raises(RecordError, match="'vel' not found; there: acc"):
        read_record(tmp_path / "x.npz", channel="vel", sample_rate="fs")


def test_matlab_struct_fields(tmp_path):
    from scipy.io import savemat

    savemat(tmp_path / "m.mat", {"bearing": {"gs": X, "sr": FS, "rate": 25.0}})
    rec = read_record(tmp_path / "m.mat", channel="bearing.gs", sample_rate="bearing.sr")
    assert np.allclose(rec.signal, X) and rec.sample_rate == FS
    assert read_record(tmp_path / "m.mat", sample_rate=FS).channel == "bearing.gs"  # the only one
    with pytest.raises(RecordError, match=r"m\.mat: channel 'bearing' is a struct"):
        read_record(tmp_path / "m.mat", channel="bearing", sample_rate=FS)
    with pytest.raises(RecordError, match=r"sample rate field 'bearing\.fs' not found"):
        read_record(tmp_path / "m.mat", channel="bearing.gs", sample_rate="bearing.fs")


def _ones(tmp_path):
    np.save(tmp_path / "ones.npy", np.ones(100))
    return tmp_path / "ones.npy"


def test_bad_files(tmp_path):
    with pytest.raises(RecordError, match="no such file"):
        read_record(tmp_path / "missing.wav")
    (tmp_path / "x.xlsx").write_text("")
    with pytest.raises(RecordError, match="unknown format"):
        read_record(tmp_path / "x.xlsx")
    np.save(tmp_path / "nan.npy", np.full(100, np.nan))
    with pytest.raises(RecordError, match="100 non-finite"):
        read_record(tmp_path / "nan.npy", sample_rate=FS)
    np.save(tmp_path / "short.npy", np.ones(10))
    with pytest.raises(RecordError, match="10 samples"):
        read_record(tmp_path / "short.npy", sample_rate=FS)
    with pytest.raises(RecordError, match="sample rate -3"):
        read_record(_ones(tmp_path), sample_rate=-3.0)


def test_a_rate_given_beside_a_file_that_carries_another_is_refused(tmp_path):
    """A WAV of 48 828 Hz read with sample_rate=20000: an error naming both rates (it used to
    override the header in silence); the same rate given is accepted, and so is none."""
    path = tmp_path / "r.wav"
    with wave.open(str(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(48_828)
        w.writeframes((np.sin(np.arange(4096) / 5) * 2**14).astype("<i2").tobytes())
    with pytest.raises(RecordError, match=r"sample_rate = 20000 Hz .* the file's own 48828 Hz"):
        read_record(path, sample_rate=20_000.0)
    assert read_record(path, sample_rate=48_828).sample_rate == 48_828
    assert read_record(path).sample_rate == 48_828


def test_a_channel_pattern_names_the_one_array_it_matches(tmp_path):
    """``*_DE_time`` picks X097_DE_time beside X097_FE_time; a pattern matching two or none is an
    error naming the arrays."""
    rng = np.random.default_rng(0)
    de, fe = rng.standard_normal(256), rng.standard_normal(256)
    np.savez(tmp_path / "r.npz", X097_DE_time=de, X097_FE_time=fe)
    rec = read_record(tmp_path / "r.npz", channel="*_DE_time", sample_rate=12_000.0)
    assert rec.channel == "X097_DE_time" and np.array_equal(rec.signal, de)
    with pytest.raises(RecordError, match="matches 2 arrays"):
        read_record(tmp_path / "r.npz", channel="X097_*", sample_rate=12_000.0)
    with pytest.raises(RecordError, match=r"matches 0 arrays.*X097_DE_time"):
        read_record(tmp_path / "r.npz", channel="*_BA_time", sample_rate=12_000.0)
