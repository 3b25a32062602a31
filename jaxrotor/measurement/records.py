"""Reading a recorded vibration signal: WAV, CSV, NPY/NPZ and MATLAB ``.mat`` files.

A record is one channel of samples at a uniform sample rate. :func:`read_record` reads it from

- WAV (``.wav``): PCM integers scaled to full scale [-1, 1), or IEEE floats; ``channel`` is the
  channel's index (0 first); the sample rate is the header's;
- CSV/text (``.csv``, ``.txt``, ``.dat``): one column of values, or two (time [s], value), with an
  optional header row; ``channel`` is a column's header name or index; with a time column the
  sample rate is read from it (it must be uniform);
- NPY (``.npy``): one array; NPZ (``.npz``): ``channel`` names the array, and ``sample_rate`` may
  name an array holding it;
- MATLAB (``.mat``, version 5 to 7.2, read with SciPy: the ``data`` extra): ``channel`` names a
  variable or a field inside a struct, ``"bearing.gs"``; ``sample_rate`` may name one likewise,
  ``"bearing.sr"``. In NPZ and MATLAB files ``channel`` may be a pattern (``"*_DE_time"``) that
  matches exactly one array, for a folder of records whose variables are named per file.

The unit is the one given, else a text field named ``unit`` or ``units`` beside the channel (NPZ,
MAT), else unknown (None). Every error is a :class:`RecordError` that names the file, the field
and what was found there.
"""

from __future__ import annotations

import csv
import dataclasses
import fnmatch
import math
import wave
from pathlib import Path
from typing import Any

import numpy as np

from jaxrotor.errors import MissingExtra, RecordError

SUFFIXES = (".wav", ".csv", ".txt", ".dat", ".npy", ".npz", ".mat")


@dataclasses.dataclass(frozen=True)
class Record:
    """One recorded channel: ``signal`` (n,) in ``unit``, sampled at ``sample_rate`` [Hz]."""

    signal: np.ndarray
    sample_rate: float
    unit: str | None
    source: str
    channel: str | None = None

    @property
    def duration(self) -> float:
        """Length of the record [s]."""
        return len(self.signal) / self.sample_rate

    @property
    def time(self) -> np.ndarray:
        """Sample times [s] from 0."""
        return np.arange(len(self.signal)) / self.sample_rate


def read_record(
    path: Path | str,
    *,
    channel: str | None = None,
    sample_rate: float | str | None = None,
    unit: str | None = None,
) -> Record:
    """Read one channel of a recorded signal (see the module's docstring for the formats).

    Args:
      path: the file; its suffix says the format.
      channel: which channel (a WAV or CSV column index, a CSV header name, an NPZ array name, a
        MAT variable or ``struct.field``); None takes the only one there is.
      sample_rate: [Hz], or the name of the field that holds it (NPZ, MAT); None reads it from
        the file where the format carries one (WAV header, CSV time column).
      unit: the signal's unit (e.g. ``"g"``, ``"m/s^2"``); None reads a ``unit`` field if any.
    """
    path = Path(path)
    if not path.is_file():
        raise RecordError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise RecordError(f"{path}: unknown format {suffix!r}; allowed: {', '.join(SUFFIXES)}")
    reader = {
        ".wav": _read_wav,
        ".csv": _read_text,
        ".txt": _read_text,
        ".dat": _read_text,
        ".npy": _read_npy,
        ".npz": _read_fields,
        ".mat": _read_fields,
    }[suffix]
    signal, rate, found_unit, name = reader(path, channel, sample_rate)
    signal = np.asarray(signal, dtype=float).squeeze()
    name = name if name is not None else "(the only array)"
    if signal.ndim != 1:
        raise RecordError(
            f"{path}: channel {name!r} holds an array of shape {signal.shape}; allowed: one "
            "channel of samples (name a single column or field with channel=/--channel)"
        )
    if len(signal) < 64:
        raise RecordError(f"{path}: channel {name!r} has {len(signal)} samples; allowed: >= 64")
    if not np.all(np.isfinite(signal)):
        bad = int(np.sum(~np.isfinite(signal)))
        raise RecordError(f"{path}: channel {name!r} has {bad} non-finite samples (NaN or inf)")
    rate = _sample_rate(path, rate, sample_rate)
    # the channel as given, or the array a pattern matched
    given = channel if channel and not any(c in str(channel) for c in "*?[") else None
    return Record(signal, rate, unit or found_unit, str(path), given or name)


def _sample_rate(path: Path, found, given) -> float:
    """The record's rate [Hz]: the one given, else the file's (header, time column, field). A
    rate given beside a file that carries a different one is an error naming both: one of the
    two is wrong, and the spectra of the wrong one are off by their ratio."""
    numeric = isinstance(given, (int, float)) and not isinstance(given, bool)
    if numeric and found is not None:
        own = float(np.asarray(found, dtype=float).squeeze())
        if not math.isclose(float(given), own, rel_tol=1e-9):
            raise RecordError(
                f"{path}: sample_rate = {float(given):g} Hz (--sample-rate) contradicts the "
                f"file's own {own:g} Hz; allowed: leave it out (the file's is used) or give "
                "the same rate"
            )
    value = given if numeric else found
    if value is None:
        raise RecordError(
            f"{path}: no sample rate in this file; give it (sample_rate=/--sample-rate, in Hz, "
            "or the name of the field that holds it)"
        )
    try:
        rate = float(np.asarray(value, dtype=float).squeeze())
    except (TypeError, ValueError):
        raise RecordError(f"{path}: sample rate {value!r} is not a number") from None
    if not (np.isfinite(rate) and rate > 0):
        raise RecordError(f"{path}: sample rate {rate!r} Hz; allowed: a finite rate > 0 Hz")
    return rate


# ----------------------------------------------------------------------------- WAV


def _read_wav(path: Path, channel, sample_rate):
    try:
        with wave.open(str(path), "rb") as w:
            rate, width, n_ch = w.getframerate(), w.getsampwidth(), w.getnchannels()
            frames = w.readframes(w.getnframes())
        data = _pcm(frames, width, n_ch, path)
    except wave.Error as err:  # IEEE float WAV: the standard library reads PCM only
        if "unknown format: 3" not in str(err):
            raise RecordError(f"{path}: not a readable WAV file ({err})") from None
        wavfile = _scipy_io(path, "a floating-point WAV file").wavfile
        rate, data = wavfile.read(str(path))
        data = np.asarray(data, dtype=float).reshape(len(data), -1)
    index = _column_index(path, channel, data.shape[1], "WAV channel")
    return data[:, index], rate, None, str(index)


def _pcm(frames: bytes, width: int, n_ch: int, path: Path) -> np.ndarray:
    """PCM frames as floats in full scale [-1, 1)."""
    if width == 1:  # 8 bit is unsigned
        x = (np.frombuffer(frames, dtype=np.uint8).astype(float) - 128.0) / 128.0
    elif width in (2, 4):
        x = np.frombuffer(frames, dtype=f"<i{width}").astype(float) / 2.0 ** (8 * width - 1)
    elif width == 3:
        b = np.frombuffer(frames, dtype=np.uint8).reshape(-1, 3).astype(np.int32)
        v = b[:, 0] | (b[:, 1] << 8) | (b[:, 2] << 16)
        x = np.where(v >= 1 << 23, v - (1 << 24), v).astype(float) / 2.0**23
    else:
        raise RecordError(f"{path}: {8 * width}-bit WAV samples; allowed: 8, 16, 24 or 32 bit")
    return x.reshape(-1, n_ch)


# ----------------------------------------------------------------------------- CSV / text


def _read_text(path: Path, channel, sample_rate):
    lines = _uncommented(path.read_text(errors="replace").splitlines())
    if not lines:
        raise RecordError(f"{path}: no rows")
    if any("," in line for line in lines):  # comma-separated, else whitespace-separated
        rows = [[v.strip() for v in r] for r in csv.reader(lines) if r]
    else:
        rows = [line.split() for line in lines]
    header = None if _numeric(rows[0]) else rows[0]
    body = rows[1:] if header else rows
    lengths = {len(r) for r in body}
    if len(lengths) != 1:
        raise RecordError(f"{path}: rows of different lengths ({sorted(lengths)} values)")
    bad = next((r for r in body if not _numeric(r)), None)
    if bad is not None:
        raise RecordError(f"{path}: a row that is not numbers: {','.join(bad)!r}")
    data = np.array([[float(v) for v in r] for r in body], dtype=float)
    n_cols = data.shape[1]
    if n_cols == 1:
        return data[:, 0], None, None, header[0] if header else "0"
    rate = None
    if n_cols == 2 and channel is None:  # time and value
        rate = _rate_from_time(path, data[:, 0])
        return data[:, 1], rate, None, header[1] if header else "1"
    if header and channel in header:
        index = header.index(channel)
    else:
        index = _column_index(path, channel, n_cols, "CSV column", header)
    if header and header[0].lower() in ("t", "time", "time_s", "time [s]", "s"):
        rate = _rate_from_time(path, data[:, 0])
    return data[:, index], rate, None, header[index] if header else str(index)


def _uncommented(lines):
    return [line for line in lines if line.strip() and not line.lstrip().startswith("#")]


def _numeric(row) -> bool:
    try:
        [float(v) for v in row]
    except ValueError:
        return False
    return True


def _rate_from_time(path: Path, t: np.ndarray) -> float:
    steps = np.diff(t)
    step = float(np.median(steps)) if len(steps) else 0.0
    if not step > 0 or np.max(np.abs(steps - step)) > 1e-3 * step:
        raise RecordError(
            f"{path}: the time column is not uniform (steps {np.min(steps):.6g} to "
            f"{np.max(steps):.6g} s); allowed: samples at one rate"
        )
    return 1.0 / step


def _column_index(path: Path, channel, n: int, what: str, names=None) -> int:
    if channel is None:
        if n == 1:
            return 0
        raise RecordError(
            f"{path}: {n} channels; name one (channel=/--channel: an index 0..{n - 1}"
            + (f" or one of {', '.join(names)}" if names else "")
            + ")"
        )
    try:
        index = int(channel)
    except (TypeError, ValueError):
        index = -1
    if not 0 <= index < n:
        raise RecordError(
            f"{path}: {what} {channel!r} not found; allowed: 0..{n - 1}"
            + (f" or one of {', '.join(names)}" if names else "")
        )
    return index


# ----------------------------------------------------------------------------- NPY / NPZ / MAT


def _read_npy(path: Path, channel, sample_rate):
    try:
        data = np.load(path, allow_pickle=False)
    except ValueError as err:
        raise RecordError(f"{path}: not a readable NPY file ({err})") from None
    if data.ndim == 2:
        index = _column_index(path, channel, data.shape[1], "NPY column")
        return data[:, index], None, None, str(index)
    return data, None, None, None


def _read_fields(path: Path, channel, sample_rate):
    fields = _load_fields(path)
    numeric = [k for k, v in _leaves(fields) if _is_signal(v)]
    if channel is None:
        if len(numeric) != 1:
            raise RecordError(
                f"{path}: {len(numeric)} arrays that could be the signal"
                + (f" ({', '.join(numeric)})" if numeric else "")
                + "; name one with channel=/--channel"
            )
        channel = numeric[0]
    elif any(c in channel for c in "*?["):  # a pattern: the one array it matches
        matched = fnmatch.filter(numeric, channel)
        if len(matched) != 1:
            raise RecordError(
                f"{path}: channel pattern {channel!r} matches {len(matched)} arrays"
                + (f" ({', '.join(matched)})" if matched else "")
                + f"; allowed: a pattern that matches one of {', '.join(numeric) or 'nothing'}"
            )
        channel = matched[0]
    signal = _field(path, fields, channel, "channel", numeric)
    rate = None
    if isinstance(sample_rate, str):
        scalars = [k for k, v in _leaves(fields) if np.size(v) == 1]
        rate = _field(path, fields, sample_rate, "sample rate field", scalars)
    parent = channel.rpartition(".")[0]
    unit = None
    for name in ("unit", "units"):
        key = f"{parent}.{name}" if parent else name
        value = _lookup(fields, key)
        if isinstance(value, str) or (isinstance(value, np.ndarray) and value.dtype.kind == "U"):
            unit = str(value)
    return signal, rate, unit, channel


def _load_fields(path: Path) -> dict:
    if path.suffix.lower() == ".npz":
        try:
            with np.load(path, allow_pickle=False) as z:
                return {k: z[k] for k in z.files}
        except ValueError as err:
            raise RecordError(f"{path}: not a readable NPZ file ({err})") from None
    sio = _scipy_io(path, "a MATLAB .mat file")
    try:
        data = sio.loadmat(str(path), squeeze_me=True, struct_as_record=False)
    except NotImplementedError:
        raise RecordError(
            f"{path}: a MATLAB v7.3 (HDF5) file; allowed: v5 to v7.2 (save it with "
            "save(..., '-v7'))"
        ) from None
    except (ValueError, TypeError, OSError) as err:
        raise RecordError(f"{path}: not a readable MATLAB file ({err})") from None
    return {k: v for k, v in data.items() if not k.startswith("__")}


def _scipy_io(path: Path, what: str):
    try:
        import scipy.io
        import scipy.io.wavfile  # the submodule used for float WAV
    except ImportError:
        raise MissingExtra(
            f"{path}: reading {what} needs SciPy (pip install 'jaxrotor[data]')"
        ) from None
    return scipy.io


def _children(value) -> dict[str, Any] | None:
    names = getattr(value, "_fieldnames", None)  # scipy's mat_struct
    if names is not None:
        return {n: getattr(value, n) for n in names}
    if isinstance(value, dict):
        return value
    return None


def _leaves(fields: dict, prefix: str = ""):
    for key, value in fields.items():
        name = f"{prefix}{key}"
        children = _children(value)
        if children is None:
            yield name, value
        else:
            yield from _leaves(children, name + ".")


def _is_signal(value) -> bool:
    return isinstance(value, np.ndarray) and value.dtype.kind in "iuf" and value.size >= 64


def _lookup(fields: dict, dotted: str):
    node: Any = fields
    for part in dotted.split("."):
        children = _children(node)
        if children is None or part not in children:
            return None
        node = children[part]
    return node


def _field(path: Path, fields: dict, dotted: str, what: str, candidates: list[str]):
    value = _lookup(fields, dotted)
    if value is None:
        raise RecordError(
            f"{path}: {what} {dotted!r} not found; there: {', '.join(candidates) or 'nothing'}"
        )
    if _children(value) is not None:
        inside = [k for k in candidates if k.startswith(dotted + ".")]
        raise RecordError(
            f"{path}: {what} {dotted!r} is a struct; name a field in it: {', '.join(inside)}"
        )
    array = np.asarray(value)
    if array.dtype.kind not in "iuf":
        raise RecordError(
            f"{path}: {what} {dotted!r} holds {array.dtype.name} data, not numbers ({value!r:.60})"
        )
    return array
