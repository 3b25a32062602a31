"""Signal analysis of simulated responses: pure functions on arrays (SI units; Hz for frequency).

- :func:`amplitude_spectrum` — one-sided amplitude spectrum in the signal's unit: a sinusoid of
  amplitude A on a bin shows a peak of A (Hann window, amplitude-corrected by 2/sum(w)).
- :func:`fault_frequencies` and :func:`label_peaks` — the characteristic lines f, f_cage,
  f_i (BPFI), Nf_cage (BPFO), f_b (BSF) (:data:`FREQUENCY_NAMES`) and a labeller naming peaks
  n f_i ± m f, k N f_cage.
- :func:`bin_aligned_record` — a record of whole shaft periods on which f_i also (nearly) falls on
  a bin.
- :func:`waterfall` — spectra over a set of speeds or defect widths on a common grid.
- :func:`stft` — short-time amplitude spectra (time–frequency map); resolution 1/window [Hz].
- :func:`envelope_spectrum` — band-pass (ideal FFT mask), Hilbert envelope, spectrum.
- :func:`poincare_section` — the state sampled once per shaft revolution.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np

from jaxrotor.errors import ParameterError
from jaxrotor.model.bearing import characteristic_frequencies
from jaxrotor.model.params import BearingParams, is_traced

# ----------------------------------------------------------------------------- spectra


def _array_module(*xs):
    """jax.numpy inside a trace (so that the spectra stay differentiable and jit-able), numpy for
    concrete values (post-processing: no compilation per record length)."""
    return jnp if is_traced(xs) else np


def hann(n: int, xp=jnp):
    """Periodic Hann window (exact for whole-period records)."""
    return 0.5 - 0.5 * xp.cos(2.0 * np.pi * xp.arange(n) / n)


def amplitude_spectrum(x, sample_rate: float, *, window: str = "hann", detrend: bool = True):
    """One-sided amplitude spectrum of ``x`` [unit of x] at frequencies [Hz].

    ``window="hann"`` (default) or ``"rect"``. The amplitude correction 2/sum(w) makes a sinusoid
    of amplitude A at a bin frequency read A (the DC bin reads the mean). The Hann main lobe is
    4 bins wide: two lines closer than 2 bins are not resolved. Differentiable (jnp).
    Returns ``(freqs, amplitude)``.
    """
    xp = _array_module(x)
    x = xp.asarray(x)
    n = x.shape[-1]
    if detrend:
        x = x - xp.mean(x, axis=-1, keepdims=True)
    w = hann(n, xp) if window == "hann" else xp.ones(n)
    spec = xp.abs(xp.fft.rfft(x * w, axis=-1)) * (2.0 / xp.sum(w))
    half_dc = np.r_[0.5, np.ones(spec.shape[-1] - 1)]  # the DC bin reads the mean
    return xp.fft.rfftfreq(n, 1.0 / sample_rate), spec * half_dc


def bin_aligned_record(
    speed,
    bearing: BearingParams,
    min_seconds: float,
    tolerance: float = 0.05,
    max_periods: int = 2000,
):
    """Record length [s]: the fewest whole shaft periods, at least ``min_seconds``, on which f_i
    falls within ``tolerance`` bins of a bin (f always falls on one). f_i/f = N(1 + D_b/d_m)/2 is
    irrational in general, so exact alignment of both is impossible. Returns
    ``(seconds, f_i offset in bins)``."""
    f = float(speed) / (2 * np.pi)
    ratio = float(characteristic_frequencies(bearing, speed).ball_pass_inner) / f
    k0 = max(math.ceil(min_seconds * f - 1e-9), 1)
    offset = lambda k: abs(k * ratio - round(k * ratio))
    for k in range(k0, k0 + max_periods):
        if offset(k) <= tolerance:
            return k / f, offset(k)
    best = min(range(k0, k0 + max_periods), key=offset)
    return best / f, offset(best)


# ----------------------------------------------------------------------------- fault lines


# The names of the characteristic frequencies everywhere the package reports them (summary.json,
# the peak labels, fault_frequencies): the symbols of the line grammar, and what each one is.
FREQUENCY_NAMES = {
    "f": "shaft frequency (1x)",
    "f_cage": "cage frequency (FTF)",
    "f_i": "ball pass frequency of the inner race (BPFI), Eq. 19",
    "Nf_cage": "ball pass frequency of the outer race (BPFO) = N f_cage, the varying compliance",
    "f_b": "ball spin frequency (BSF)",
}


def fault_frequencies(bearing: BearingParams, speed) -> dict:
    """Characteristic frequencies [Hz] at ``speed`` [rad/s], named as in :data:`FREQUENCY_NAMES`:
    f, f_cage, f_i, Nf_cage (= BPFO), f_b (BSF)."""
    c = characteristic_frequencies(bearing, speed)
    return {
        "f": float(c.shaft),
        "f_cage": float(c.cage),
        "f_i": float(c.ball_pass_inner),
        "Nf_cage": float(c.ball_pass_outer),
        "f_b": float(c.ball_spin),
    }


class Peak(NamedTuple):
    frequency: float  # Hz
    amplitude: float  # unit of the signal
    label: str | None  # e.g. "2f_i+f"; None if no line of the grid is within tolerance
    exact: bool = False  # True: measured at the line's exact frequency (lattice.line_peaks)
    uncertainty: float | None = None  # one-sigma error of the amplitude (lattice.line_peaks)


# ----------------------------------------------------------------------------- the line grammar
# One grammar names every line the package reports or optimises:
# n f_i + m f + k N f_cage + b f_b + c f_cage, with f the shaft frequency, f_i the inner-race
# (BPFI) frequency, N f_cage the outer-race ball pass frequency (BPFO; also the varying-compliance
# frequency), f_b the ball spin frequency (BSF) and f_cage the cage frequency (FTF). Labels: "f",
# "3f", "f_i", "2f_i+f", "f_i-2f", "Nf_cage", "2Nf_cage+f", "2f_b", "2f_b-f_cage".


class Line(NamedTuple):
    """The spectral line n f_i + m f + k N f_cage + b f_b + c f_cage (integers)."""

    n: int = 0  # multiple of f_i (BPFI)
    m: int = 0  # multiple of the shaft frequency f
    k: int = 0  # multiple of N f_cage (BPFO, the varying compliance)
    b: int = 0  # multiple of the ball spin frequency f_b (BSF)
    c: int = 0  # multiple of the cage frequency f_cage (FTF)

    @property
    def label(self) -> str:
        return line_label(*self)

    @property
    def field_label(self) -> str:
        """The same line in the condition-monitoring names: BPFI, BPFO, BSF, FTF, and shaft
        orders as k×: '2f_i+f' -> '2·BPFI+1×', '3Nf_cage' -> '3·BPFO', 'f' -> '1×'."""
        return field_label(*self)

    @property
    def order(self) -> int:
        """|n| + |m| + |k| + |b| + |c|: the simplest line of several close ones wins a label."""
        return sum(abs(x) for x in self)

    def frequency(self, bearing: BearingParams, speed) -> float:
        """[Hz] at shaft speed ``speed`` [rad/s] (jnp-safe: traced speeds too)."""
        c = characteristic_frequencies(bearing, speed)
        return (
            self.n * c.ball_pass_inner
            + self.m * c.shaft
            + self.k * c.ball_pass_outer
            + self.b * c.ball_spin
            + self.c * c.cage
        )


_SYMBOLS = {"f_i": 0, "f": 1, "Nf_cage": 2, "f_b": 3, "f_cage": 4}  # term symbol -> Line index
_TERM = re.compile(r"([+-]?)(\d*)(Nf_cage|f_cage|f_i|f_b|f)")


def _term(k: int, sym: str) -> str:
    if k == 0:
        return ""
    mag = "" if abs(k) == 1 else str(abs(k))
    return ("-" if k < 0 else "+") + mag + sym


def line_label(n: int, m: int = 0, k: int = 0, b: int = 0, c: int = 0) -> str:
    """Label of n f_i + m f + k N f_cage + b f_b + c f_cage: (2, 1) -> '2f_i+f', (0, 3) -> '3f',
    (1, -2) -> 'f_i-2f', (0, 0, 2) -> '2Nf_cage'; the outer-race and ball families are written
    with the BPFO and BSF term first: (0, 1, 1) -> 'Nf_cage+f', (0, 0, 0, 2, -1) ->
    '2f_b-f_cage'.

    >>> line_label(2, 1), line_label(1, -2), line_label(0, 0, 2), line_label(0, -1, 1)
    ('2f_i+f', 'f_i-2f', '2Nf_cage', 'Nf_cage-f')
    >>> line_label(0, 0, 0, 2, -1)
    '2f_b-f_cage'
    """
    if n == 0 and (k != 0 or b != 0):  # BPFO / BSF family: the fault term leads
        s = _term(k, "Nf_cage") + _term(b, "f_b") + _term(c, "f_cage") + _term(m, "f")
    else:
        s = _term(n, "f_i") + _term(m, "f") + _term(k, "Nf_cage") + _term(b, "f_b")
        s += _term(c, "f_cage")
    return s[1:] if s.startswith("+") else (s or "0")


def _field_term(k: int, name: str, shaft: bool = False) -> str:
    if k == 0:
        return ""
    sign = "-" if k < 0 else "+"
    return f"{sign}{abs(k)}×" if shaft else f"{sign}{'' if abs(k) == 1 else f'{abs(k)}·'}{name}"


def field_label(n: int, m: int = 0, k: int = 0, b: int = 0, c: int = 0) -> str:
    """:func:`line_label`'s line in the field's names (BPFI = f_i, BPFO = N f_cage, BSF = f_b,
    FTF = f_cage, k× = k f), in the same order of terms.

    >>> field_label(2, 1), field_label(0, 0, 3), field_label(0, 1), field_label(0, 0, 0, 2, -1)
    ('2·BPFI+1×', '3·BPFO', '1×', '2·BSF-FTF')
    """
    if n == 0 and (k != 0 or b != 0):
        s = _field_term(k, "BPFO") + _field_term(b, "BSF") + _field_term(c, "FTF")
        s += _field_term(m, "", shaft=True)
    else:
        s = _field_term(n, "BPFI") + _field_term(m, "", shaft=True) + _field_term(k, "BPFO")
        s += _field_term(b, "BSF") + _field_term(c, "FTF")
    return s[1:] if s.startswith("+") else (s or "0")


def both_labels(label: str) -> str:
    """'2f_i+f (2·BPFI+1×)': the paper's grammar and the field's names, for a person to read."""
    return f"{label} ({parse_line(label).field_label})"


def parse_line(label: str) -> Line:
    """The :class:`Line` of a label (the inverse of :func:`line_label`; spaces ignored).

    >>> parse_line("2f_i+f"), parse_line("3Nf_cage-f")
    (Line(n=2, m=1, k=0, b=0, c=0), Line(n=0, m=-1, k=3, b=0, c=0))
    >>> parse_line("2f_b+f_cage")
    Line(n=0, m=0, k=0, b=2, c=1)
    """
    coeffs = [0, 0, 0, 0, 0]
    text = label.replace(" ", "") if isinstance(label, str) else ""
    pos = 0
    for match in _TERM.finditer(text):
        if match.start() != pos or (pos > 0 and not match.group(1)):  # later terms need a sign
            break
        sign = -1 if match.group(1) == "-" else 1
        coeffs[_SYMBOLS[match.group(3)]] += sign * int(match.group(2) or 1)
        pos = match.end()
    if not text or pos != len(text) or not any(coeffs):
        raise ParameterError(
            f"spectral line {label!r} is not a line label; allowed: sums of integer multiples "
            "of f_i, f, Nf_cage, f_b and f_cage, e.g. '2f_i+f', 'f_i-2f', '3f', '2Nf_cage+f' or "
            "'2f_b-f_cage'"
        )
    return Line(*coeffs)


def line_frequency(label: str | Line, bearing: BearingParams, speed) -> float:
    """Frequency [Hz] of a line (label or :class:`Line`) at shaft speed ``speed`` [rad/s]."""
    line = label if isinstance(label, Line) else parse_line(label)
    return line.frequency(bearing, speed)


def candidate_lines(
    bearing: BearingParams,
    speed,
    f_max: float,
    max_n: int = 12,
    max_m: int = 6,
    vc_harmonics: int = 6,
    kinds: Sequence[str] = ("inner",),
):
    """Frequencies [Hz] and labels of the grid the defect ``kinds`` excite, with the shaft's
    harmonics m f and the varying compliance k N f_cage always:

    - 'inner': n f_i + m f (n >= 0, |m| <= max_m);
    - 'outer': k N f_cage + m f (BPFO, its harmonics, the unbalance's sidebands, |m| <= 2);
    - 'ball': b f_b + c f_cage (BSF and its harmonics, the cage's sidebands, |c| <= 2).
    """
    from jaxrotor.model import defects

    grid = [Line(m=m) for m in range(1, max_m + 1)]
    grid += [Line(k=k) for k in range(1, vc_harmonics + 1)]
    for kind in dict.fromkeys(kinds):  # each kind's own grid (jaxrotor.model.defects)
        grid += [Line(*row) for row in defects.kind(kind).label_candidates(max_n, max_m)]
    lines = []
    for line in grid:
        freq = float(line.frequency(bearing, speed))
        if 0 < freq <= f_max:
            lines.append((freq, line.label, line.order))
    return lines


def label_frequency(freq: float, lines, tolerance_hz: float) -> str | None:
    """The simplest line of ``lines`` within ``tolerance_hz`` of ``freq`` (closest on ties)."""
    near = [
        (order, abs(f - freq), label) for f, label, order in lines if abs(f - freq) <= tolerance_hz
    ]
    if not near:
        return None
    return min(near, key=lambda t: (t[1] > 0.5 * tolerance_hz, t[0], t[1]))[2]


def find_peaks(freqs, amps, *, count: int = 12, min_ratio: float = 1e-3):
    """Indices of the ``count`` largest local maxima with amplitude >= min_ratio * max."""
    a = np.asarray(amps)
    if a.size < 3:
        return np.array([], int)
    interior = (a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:])
    idx = np.nonzero(interior)[0] + 1
    idx = idx[a[idx] >= min_ratio * a.max()]
    return idx[np.argsort(a[idx])[::-1][:count]]


def label_peaks(
    freqs,
    amps,
    bearing: BearingParams,
    speed,
    *,
    count: int = 12,
    tolerance_bins: float = 1.5,
    f_max: float | None = None,
    kinds: Sequence[str] = ("inner",),
) -> list[Peak]:
    """Table of the largest peaks: (frequency [Hz], amplitude, label n f_i ± m f / k N f_cage).

    A peak is named after the simplest line of :func:`candidate_lines` (of the defect ``kinds``)
    within ``tolerance_bins`` bins; a peak off the grid gets ``label=None``. Sorted by decreasing
    amplitude.
    """
    freqs, amps = np.asarray(freqs), np.asarray(amps)
    df = float(freqs[1] - freqs[0])
    lines = candidate_lines(bearing, speed, f_max=f_max or float(freqs[-1]), kinds=kinds)
    out = []
    for i in find_peaks(freqs, amps, count=count):
        out.append(
            Peak(
                float(freqs[i]),
                float(amps[i]),
                label_frequency(float(freqs[i]), lines, tolerance_bins * df),
            )
        )
    return out


def line_amplitude(x, time, frequency):
    """Amplitude [unit of x] of the component of ``x`` at ``frequency`` [Hz]: the Hann-weighted
    projection on cos and sin at that exact frequency (``time`` [s], the samples' times).

    Exact for a sinusoid over whole periods, within the Hann sidelobes (< 1e-3 relative for
    records of a few periods) otherwise, wherever the line falls between bins; smooth in ``x``
    and ``frequency`` (jnp inside a trace, numpy otherwise)."""
    xp = _array_module(x, time, frequency)
    x = xp.asarray(x)
    x = x - xp.mean(x)
    w = hann(x.shape[-1], xp)
    phase = 2.0 * np.pi * frequency * xp.asarray(time)
    re, im = xp.sum(w * x * xp.cos(phase)), xp.sum(w * x * xp.sin(phase))
    return 2.0 * xp.sqrt(re**2 + im**2 + 1e-60) / xp.sum(w)


def amplitude_at(freqs, amps, frequency: float, search_bins: int = 2) -> float:
    """Largest amplitude within ``search_bins`` bins of ``frequency`` (a line between bins)."""
    freqs, amps = np.asarray(freqs), np.asarray(amps)
    i = round(frequency / float(freqs[1] - freqs[0]))
    lo, hi = max(i - search_bins, 0), min(i + search_bins + 1, len(amps))
    return float(np.max(amps[lo:hi])) if lo < hi else 0.0


# ----------------------------------------------------------------------------- waterfall, STFT


class Waterfall(NamedTuple):
    parameter: np.ndarray  # (k,) speeds [rad/s] or widths [m]
    freqs: np.ndarray  # (n,) Hz, common grid
    amplitude: np.ndarray  # (k, n)
    shaft_hz: np.ndarray  # (k,) for the frequency axis in multiples of f


def waterfall(
    parameter: Sequence[float],
    signals: Sequence,
    sample_rate: float,
    shaft_speeds,
    f_max: float | None = None,
) -> Waterfall:
    """Amplitude spectra of each signal, interpolated on the grid of the longest record."""
    spectra = [amplitude_spectrum(np.asarray(s), sample_rate) for s in signals]
    ref = max(spectra, key=lambda fs: len(fs[0]))[0]
    ref = np.asarray(ref)
    if f_max is not None:
        ref = ref[ref <= f_max]
    amps = np.stack([np.interp(ref, np.asarray(f), np.asarray(a)) for f, a in spectra])
    shaft = np.broadcast_to(np.asarray(shaft_speeds, float) / (2 * np.pi), (len(spectra),))
    return Waterfall(np.asarray(parameter, float), ref, amps, np.array(shaft))


class TimeFrequency(NamedTuple):
    times: np.ndarray  # (k,) s, centres of the windows
    freqs: np.ndarray  # (n,) Hz
    amplitude: np.ndarray  # (k, n), amplitude-corrected like amplitude_spectrum
    frequency_resolution: float  # Hz = 1/window
    time_step: float  # s


def stft(x, sample_rate: float, window_seconds: float, overlap: float = 0.75) -> TimeFrequency:
    """Short-time amplitude spectra with a Hann window of ``window_seconds``.

    Frequency resolution 1/window_seconds [Hz]; time step window*(1-overlap) [s].
    """
    x = np.asarray(x, float)
    n = round(window_seconds * sample_rate)
    if n < 4 or n > len(x):
        raise ParameterError(
            f"window_seconds = {window_seconds} s gives {n} samples; allowed 4..{len(x)}"
        )
    hop = max(round(n * (1 - overlap)), 1)
    starts = np.arange(0, len(x) - n + 1, hop)
    frames = np.stack([x[s : s + n] for s in starts])
    freqs, amps = amplitude_spectrum(frames, sample_rate)
    return TimeFrequency(
        (starts + n / 2) / sample_rate,
        np.asarray(freqs),
        np.asarray(amps),
        sample_rate / n,
        hop / sample_rate,
    )


def analytic_signal(x):
    """x + i H[x] by the FFT (Hilbert transform)."""
    xp = _array_module(x)
    x = xp.asarray(x)
    n = x.shape[-1]
    h = np.zeros(n)
    h[0] = 1.0
    if n % 2 == 0:
        h[n // 2] = 1.0
        h[1 : n // 2] = 2.0
    else:
        h[1 : (n + 1) // 2] = 2.0
    return xp.fft.ifft(xp.fft.fft(x, axis=-1) * h, axis=-1)


def envelope_spectrum(x, sample_rate: float, band: tuple[float, float]):
    """Envelope spectrum: ideal band-pass ``band`` [Hz] by FFT masking, Hilbert envelope, then the
    amplitude spectrum of the envelope (mean removed). Returns ``(freqs, amplitude)``."""
    xp = _array_module(x)
    x = xp.asarray(x) - xp.mean(xp.asarray(x))
    n = x.shape[-1]
    f = xp.fft.rfftfreq(n, 1.0 / sample_rate)
    mask = (f >= band[0]) & (f <= band[1])
    filtered = xp.fft.irfft(xp.fft.rfft(x) * mask, n=n)
    env = xp.abs(analytic_signal(filtered))
    return amplitude_spectrum(env, sample_rate)


def poincare_section(time, channels: Sequence, speed, phase: float = 0.0):
    """Each channel sampled (linear interpolation) at the shaft angles 2 pi k + phase."""
    time = np.asarray(time)
    period = 2 * np.pi / float(speed)
    k0 = math.ceil((time[0] - phase / float(speed)) / period)
    k1 = math.floor((time[-1] - phase / float(speed)) / period)
    ts = phase / float(speed) + period * np.arange(k0, k1 + 1)
    return ts, [np.interp(ts, time, np.asarray(c)) for c in channels]
