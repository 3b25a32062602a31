"""Diagnosis of a recorded vibration signal: the condition-monitoring engineer's tools, as pure
NumPy functions (docs/diagnosis.md).

The chain, in order:

1. the shaft speed: given, from a tacho channel (:func:`shaft_speed_from_tacho`), or refined from
   the spectrum near an estimate (:func:`refine_shaft_speed`);
2. the fault frequencies BPFO, BPFI, BSF and FTF from the geometry (:func:`fault_frequencies`)
   or as orders of the shaft speed (:func:`fault_frequencies_from_orders`);
3. cepstral pre-whitening (:func:`cepstral_prewhitening`), or not, or both analyses and the
   clearer reported (:func:`clearer`, the default);
4. the demodulation band with the largest spectral kurtosis (:func:`fast_kurtogram`;
   :func:`spectral_kurtosis` is the STFT estimate over frequency);
5. the squared-envelope spectrum in that band (:func:`squared_envelope_spectrum`);
6. each fault family searched within a slip window and refined to the measured peaks
   (:func:`match_family`), and a verdict from the families' scores (:func:`verdict`).

:func:`diagnose` runs the chain. The field's names and the paper's: BPFO = N f_cage (``Nf_cage``),
BPFI = f_i, BSF = f_b (a ball's spin relative to the cage), FTF = f_cage; f_r = f is the shaft
frequency. Frequencies are in Hz throughout.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from jaxrotor.errors import ParameterError
from jaxrotor.lines import analysis

FAULT_OF_FAMILY = {"BPFO": "outer", "BPFI": "inner", "BSF": "ball", "FTF": "cage"}
VERDICTS = ("inner", "outer", "ball", "cage", "none", "ambiguous")


# ----------------------------------------------------------------------------- fault frequencies


class FaultFrequencies(NamedTuple):
    """The shaft frequency and the four bearing fault frequencies [Hz]."""

    shaft: float
    bpfo: float  # ball pass, outer race: N f_cage
    bpfi: float  # ball pass, inner race: N (f_r - f_cage)
    bsf: float  # ball spin (relative to the cage)
    ftf: float  # fundamental train (cage)

    def orders(self) -> dict[str, float]:
        """Each fault frequency over the shaft frequency."""
        return {k.upper(): getattr(self, k) / self.shaft for k in ("bpfo", "bpfi", "bsf", "ftf")}

    def of(self, family: str) -> float:
        """The frequency of ``family`` ('BPFO', 'BPFI', 'BSF', 'FTF') [Hz]."""
        return float(getattr(self, family.lower()))


def fault_frequencies(
    shaft_hz: float,
    n_balls: int,
    ball_diameter: float,
    pitch_diameter: float,
    contact_angle: float = 0.0,
) -> FaultFrequencies:
    """The kinematic fault frequencies of a rolling bearing, inner race turning, outer fixed, no
    slip: with r = D_b cos(alpha) / d_m,

        FTF = f_r (1 - r) / 2,  BPFO = N FTF,  BPFI = N f_r (1 + r) / 2,
        BSF = f_r d_m (1 - r^2) / (2 D_b).

    ``ball_diameter`` D_b and ``pitch_diameter`` d_m in any one length unit; ``contact_angle``
    alpha [rad]."""
    for name, value in (
        ("shaft_hz", shaft_hz),
        ("ball_diameter", ball_diameter),
        ("pitch_diameter", pitch_diameter),
    ):
        if not (math.isfinite(value) and value > 0):
            raise ParameterError(f"{name} = {value!r}; allowed: a finite value > 0")
    if not (int(n_balls) == n_balls and n_balls >= 3):
        raise ParameterError(f"n_balls = {n_balls!r}; allowed: an integer >= 3")
    widest = pitch_diameter * math.sin(math.pi / n_balls)  # N balls touching on the circle
    if not ball_diameter <= widest:
        raise ParameterError(
            f"ball_diameter = {ball_diameter!r}: {n_balls} balls that large do not fit on a pitch "
            f"diameter of {pitch_diameter!r} (at most d_m sin(pi/N) = {widest:.4g}); allowed: "
            "the two in one unit (a ball in mm beside a pitch diameter in m is the likely slip)"
        )
    if not (math.isfinite(contact_angle) and 0 <= contact_angle < math.pi / 2):
        raise ParameterError(f"contact_angle = {contact_angle!r} rad; allowed: 0 <= alpha < pi/2")
    r = ball_diameter * math.cos(contact_angle) / pitch_diameter
    ftf = 0.5 * shaft_hz * (1 - r)
    return FaultFrequencies(
        shaft=shaft_hz,
        bpfo=n_balls * ftf,
        bpfi=0.5 * n_balls * shaft_hz * (1 + r),
        bsf=0.5 * shaft_hz * pitch_diameter / ball_diameter * (1 - r * r),
        ftf=ftf,
    )


def fault_frequencies_from_orders(shaft_hz: float, orders: dict[str, float]) -> FaultFrequencies:
    """Fault frequencies from their orders (multiples of the shaft frequency): ``orders`` holds
    BPFO, BPFI, BSF and FTF (any case)."""
    given = {k.upper(): v for k, v in orders.items()}
    missing = [k for k in ("BPFO", "BPFI", "BSF", "FTF") if k not in given]
    unknown = [k for k in given if k not in FAULT_OF_FAMILY]
    if missing or unknown:
        raise ParameterError(
            f"orders: missing {', '.join(missing) or '-'}, unknown {', '.join(unknown) or '-'}; "
            "allowed: BPFO, BPFI, BSF and FTF, each once"
        )
    for k, v in given.items():
        if not (math.isfinite(v) and v > 0):
            raise ParameterError(f"orders: {k} = {v!r}; allowed: a finite order > 0")
    if not (math.isfinite(shaft_hz) and shaft_hz > 0):
        raise ParameterError(f"shaft_hz = {shaft_hz!r}; allowed: a finite frequency > 0 Hz")
    return FaultFrequencies(
        shaft_hz, *(shaft_hz * given[k] for k in ("BPFO", "BPFI", "BSF", "FTF"))
    )


# ----------------------------------------------------------------------------- shaft speed


def shaft_speed_from_tacho(tacho, sample_rate: float, pulses_per_rev: int = 1) -> float:
    """Shaft frequency [Hz] from a tacho channel: the rising crossings of the level midway between
    its 5th and 95th percentiles, interpolated between samples, over the time they span."""
    x = np.asarray(tacho, dtype=float)
    lo, hi = np.percentile(x, [5, 95])
    if not hi > lo:
        raise ParameterError("tacho channel is constant: no pulses")
    level = 0.5 * (lo + hi)
    i = np.flatnonzero((x[:-1] < level) & (x[1:] >= level))
    if len(i) < 3:
        raise ParameterError(f"tacho channel has {len(i)} pulses; allowed: >= 3")
    t = (i + (level - x[i]) / (x[i + 1] - x[i])) / sample_rate
    return (len(t) - 1) / (t[-1] - t[0]) / pulses_per_rev


def refine_shaft_speed(
    x, sample_rate: float, estimate_hz: float, *, search: float = 0.02, harmonics: int = 5
) -> float:
    """Shaft frequency [Hz] refined near ``estimate_hz`` (within ±``search``, relative): the
    frequency whose first ``harmonics`` multiples collect the most amplitude in the Hann-windowed
    spectrum of ``x``, then fitted (least squares through 0) to the interpolated peaks of those
    multiples that stand 10 dB over the local floor."""
    freqs, amps = (np.asarray(a) for a in analysis.amplitude_spectrum(np.asarray(x), sample_rate))
    df = freqs[1] - freqs[0]
    trial = estimate_hz * (1 + np.arange(-search, search, df / (2 * harmonics * estimate_hz)))
    k = np.arange(1, harmonics + 1)
    total = np.interp(np.outer(trial, k), freqs, amps).sum(axis=1)
    best = trial[int(np.argmax(total))]
    lines = [_line(freqs, amps, kk * best, df, max(0.25 * best, 10 * df), int(kk), 0) for kk in k]
    lines = [ln for ln in lines if ln.prominence_db >= 10.0] or lines[:1]
    orders = np.array([ln.order for ln in lines], dtype=float)
    found = np.array([ln.frequency_hz for ln in lines])
    return float(orders @ found / (orders @ orders))  # least squares over the clear harmonics


# ----------------------------------------------------------------------------- the signal


def cepstral_prewhitening(x):
    """The signal with a flat amplitude spectrum and its phase kept: ifft(X / |X|) (cepstral
    pre-whitening: the real cepstrum set to zero except at quefrency 0; Borghesani et al. 2013).
    It removes discrete lines and resonances alike, so that impulsiveness, not energy, sets the
    band."""
    x = np.asarray(x, dtype=float)
    spectrum = np.fft.rfft(x - x.mean())
    mag = np.abs(spectrum)
    spectrum = np.where(mag > 1e-300, spectrum / np.maximum(mag, 1e-300), 0.0)
    return np.fft.irfft(spectrum, n=len(x))


def _band_envelope(spectrum, freqs, lo: float, hi: float):
    """The complex envelope of the band [lo, hi) Hz, decimated: the inverse FFT of its bins."""
    keep = (freqs >= lo) & ((freqs < hi) | (hi >= freqs[-1]))
    return np.fft.ifft(spectrum[keep])


def _kurtosis(c) -> float:
    """Kurtosis of a complex envelope, 0 for circular Gaussian noise: E|c|^4 / (E|c|^2)^2 - 2."""
    p = np.abs(c) ** 2
    mean = p.mean()
    return float(np.mean(p * p) / (mean * mean) - 2.0) if mean > 0 else 0.0


def spectral_kurtosis(x, sample_rate: float, nperseg: int = 256):
    """Spectral kurtosis over frequency from the STFT (Antoni 2006): SK(f) = <|X|^4> / <|X|^2>^2
    - 2 over frames (Hann, 75 % overlap). 0 for stationary Gaussian noise, -1 for a pure tone,
    large where transients dominate. Returns ``(freqs, sk)``."""
    x = np.asarray(x, dtype=float)
    if not 8 <= nperseg <= len(x) // 4:
        raise ParameterError(f"nperseg = {nperseg}; allowed: 8..{len(x) // 4} for this record")
    hop = nperseg // 4
    starts = np.arange(0, len(x) - nperseg + 1, hop)
    frames = np.stack([x[s : s + nperseg] for s in starts]) * np.hanning(nperseg)
    p = np.abs(np.fft.rfft(frames - frames.mean(axis=1, keepdims=True), axis=1)) ** 2
    mean = p.mean(axis=0)
    sk = np.where(mean > 0, np.mean(p * p, axis=0) / np.maximum(mean, 1e-300) ** 2 - 2.0, 0.0)
    return np.fft.rfftfreq(nperseg, 1.0 / sample_rate), sk


class Kurtogram(NamedTuple):
    """The fast kurtogram: the kurtosis of each band of a 1/3-binary tree (Antoni 2007).

    ``levels`` (the tree's levels, 0, 1, 1.6, 2, 2.6, ...: log2 of the number of bands),
    ``kurtosis`` (one array per level, one value per band, from 0 Hz up; NaN for a band left
    out), ``sample_rate`` [Hz], the best band: ``band_hz`` (lo, hi) [Hz], its ``level`` and
    ``max_kurtosis``, and ``top_hz``, the top of the tree (the usable range's)."""

    levels: tuple[float, ...]
    kurtosis: tuple[np.ndarray, ...]
    sample_rate: float
    band_hz: tuple[float, float]
    level: float
    max_kurtosis: float
    top_hz: float

    def image(self, columns: int | None = None) -> np.ndarray:
        """(levels, columns) array: each band's kurtosis over the columns it covers, for a
        picture from 0 to :attr:`top_hz`."""
        columns = columns or 3 * max(len(k) for k in self.kurtosis)
        cols = (np.arange(columns) + 0.5) / columns
        return np.stack([k[(cols * len(k)).astype(int)] for k in self.kurtosis])


def band_counts(max_level: int) -> list[int]:
    """Bands per level of the 1/3-binary tree: 1, 2, 3, 4, 6, 8, 12, ..., 2**max_level."""
    counts = [1]
    for j in range(1, max_level + 1):
        counts.append(2**j)
        if j < max_level:
            counts.append(3 * 2 ** (j - 1))
    return counts


ANTI_ALIAS_FRACTION = 0.9  # the top of the band a record's anti-alias filter passes, of Nyquist
EMPTY_BAND_DB = 20.0  # a band this far below the record's median power per bin holds no signal


def fast_kurtogram(
    x,
    sample_rate: float,
    *,
    max_level: int | None = None,
    min_bandwidth_hz: float = 0.0,
    min_samples: int = 128,
    usable_fraction: float = ANTI_ALIAS_FRACTION,
    empty_band_db: float = EMPTY_BAND_DB,
) -> Kurtogram:
    """The fast kurtogram of ``x`` (Antoni 2007): the kurtosis of the complex envelope of each band
    of the 1/3-binary tree over [0, ``usable_fraction`` x Nyquist], and the band where it is
    largest among those with a signal in them.

    Simplified from Antoni's quasi-analytic FIR filter bank: each band is an ideal band-pass of the
    record's FFT (its bins, inverse-transformed), which has the same tree, the same kurtosis of
    Gaussian noise (0) and no filter-edge leakage. A level is kept while its bands are at least
    ``min_bandwidth_hz`` wide (an envelope band must hold the fault's harmonics) and hold at least
    ``min_samples`` envelope samples. ``max_level`` defaults to the deepest such level.

    Two kinds of band are left out (their kurtosis is NaN): above ``usable_fraction`` of Nyquist
    (the anti-alias filter's roll-off, where a recorder keeps almost nothing), and a band whose
    mean power per bin lies ``empty_band_db`` or more below the median over the usable range: an
    almost empty band's envelope is a few rare spikes, whose kurtosis runs into the thousands
    without a fault."""
    if not 0 < usable_fraction <= 1:
        raise ParameterError(f"usable_fraction = {usable_fraction!r}; allowed: 0 < f <= 1")
    x = np.asarray(x, dtype=float)
    n = len(x)
    nyquist = 0.5 * sample_rate * usable_fraction
    deepest = max(int(math.log2(max(n // (2 * min_samples), 1))), 0)
    if min_bandwidth_hz > 0:
        deepest = min(deepest, max(int(math.log2(nyquist / min_bandwidth_hz)), 0))
    max_level = deepest if max_level is None else min(max_level, deepest)
    spectrum = np.fft.fft(x - x.mean())[: n // 2 + 1]
    freqs = np.arange(n // 2 + 1) * sample_rate / n
    keep = freqs <= nyquist
    spectrum, freqs = spectrum[keep], freqs[keep]
    power = np.abs(spectrum) ** 2
    least = float(np.median(power[1:])) * 10 ** (-empty_band_db / 10)
    levels, values = [], []
    best = (-np.inf, 0.0, (0.0, nyquist))
    for count in band_counts(max_level):
        width = nyquist / count
        if count > 1 and width < min_bandwidth_hz:
            continue
        ks = np.full(count, np.nan)
        for i in range(count):
            inside = (freqs >= i * width) & ((freqs < (i + 1) * width) | (i == count - 1))
            if np.any(inside) and power[inside].mean() > least:
                ks[i] = _kurtosis(_band_envelope(spectrum, freqs, i * width, (i + 1) * width))
        level = round(math.log2(count), 1)
        levels.append(level)
        values.append(ks)
        if np.all(np.isnan(ks)):
            continue
        i = int(np.nanargmax(ks))
        if ks[i] > best[0]:
            best = (float(ks[i]), level, (i * width, (i + 1) * width))
    return Kurtogram(tuple(levels), tuple(values), sample_rate, best[2], best[1], best[0], nyquist)


def squared_envelope_spectrum(x, sample_rate: float, band: tuple[float, float]):
    """The squared-envelope spectrum: ideal band-pass to ``band`` [Hz] by the FFT, the analytic
    signal's squared magnitude (mean removed), then its Hann-windowed amplitude spectrum, in the
    signal's unit squared. Returns ``(freqs, ses)``."""
    x = np.asarray(x, dtype=float)
    n = len(x)
    lo, hi = band
    if not 0 <= lo < hi:
        raise ParameterError(f"band = {band!r} Hz; allowed: 0 <= lo < hi")
    f = np.fft.fftfreq(n, 1.0 / sample_rate)
    keep = (f >= lo) & (f <= hi) & (f > 0)
    analytic = np.fft.ifft(np.where(keep, 2.0 * np.fft.fft(x - x.mean()), 0.0))
    squared = np.abs(analytic) ** 2
    freqs, amps = analysis.amplitude_spectrum(squared, sample_rate)
    return np.asarray(freqs), np.asarray(amps)


# ----------------------------------------------------------------------------- families


class FamilySpec(NamedTuple):
    """What a fault family looks like in the envelope spectrum: harmonics of ``fundamental_hz``,
    each with sidebands at ±``sideband_hz`` (0: none) named ``sideband``."""

    name: str
    fundamental_hz: float
    harmonics: int
    sideband_hz: float = 0.0
    sideband: str = ""

    @property
    def fault(self) -> str:
        return FAULT_OF_FAMILY[self.name]


def families(ff: FaultFrequencies, harmonics: int = 5) -> tuple[FamilySpec, ...]:
    """The four families: BPFO harmonics; BPFI harmonics with ±f_r sidebands (the defect turns
    through the load zone once a revolution); 2 BSF harmonics (a ball's spot strikes both races
    each spin) with ±FTF sidebands (it goes round the load zone with the cage); FTF harmonics
    (three: N FTF is BPFO)."""
    return (
        FamilySpec("BPFO", ff.bpfo, harmonics),
        FamilySpec("BPFI", ff.bpfi, harmonics, ff.shaft, "f_r"),
        FamilySpec("BSF", 2 * ff.bsf, harmonics, ff.ftf, "FTF"),
        FamilySpec("FTF", ff.ftf, min(harmonics, 3)),
    )


class SpectralLine(NamedTuple):
    """A line found in a spectrum: ``order`` (harmonic k; ``side`` -1/+1 for a sideband, 0 for the
    harmonic), ``frequency_hz`` (the interpolated peak), ``amplitude`` (the spectrum's unit) and
    ``prominence_db`` (over the local median floor)."""

    order: int
    side: int
    frequency_hz: float
    amplitude: float
    prominence_db: float


class FamilyMatch(NamedTuple):
    """A family searched in a spectrum: ``measured_hz`` (the fundamental fitted to the harmonics
    found, None if none) and its ``slip`` (measured / nominal - 1), the ``harmonics`` and
    ``sidebands`` found (each past the significance threshold over its local floor).

    After :func:`assign_lines`: ``shared`` names, per harmonic order, the other families whose
    line is the same spectral line (within the resolution); such a line counts for none of them.
    ``on_shaft_harmonics``: every harmonic found lies on a shaft harmonic n f_r within the
    resolution, so that the family cannot be told from the shaft's own lines."""

    spec: FamilySpec
    measured_hz: float | None
    slip: float | None
    harmonics: tuple[SpectralLine, ...]
    sidebands: tuple[SpectralLine, ...]
    shared: tuple[tuple[int, str], ...] = ()
    on_shaft_harmonics: bool = False

    @property
    def own(self) -> tuple[SpectralLine, ...]:
        """The harmonics that are this family's alone (not :attr:`shared`)."""
        taken = {order for order, _ in self.shared}
        return tuple(h for h in self.harmonics if h.order not in taken)

    @property
    def detected(self) -> bool:
        """The fundamental and at least one more harmonic stand above the floor as this family's
        own lines, and not all of its lines sit on shaft harmonics."""
        orders = {h.order for h in self.own}
        return 1 in orders and len(orders) >= 2 and not self.on_shaft_harmonics

    @property
    def strength(self) -> float:
        """The sum of the amplitudes of the family's own harmonics (the spectrum's unit): what the
        families are compared on."""
        return float(sum(h.amplitude for h in self.own))

    @property
    def strength_uncertainty(self) -> float:
        """One standard uncertainty of :attr:`strength`: each line's amplitude carries the noise
        of its bin, whose scale is sigma = floor / sqrt(2 ln 2) (the median of a Rayleigh
        magnitude is sigma sqrt(2 ln 2)), added in quadrature over the lines."""
        return float(math.sqrt(sum(line_floor(h) ** 2 for h in self.own)) / RAYLEIGH_MEDIAN)

    @property
    def score(self) -> float:
        """The sum of the own harmonics' prominences [dB] (a summary for tables; the decision
        compares :attr:`strength`)."""
        return float(sum(h.prominence_db for h in self.own))


# a line is found when it stands this far over its local median floor: noise alone does so with a
# chance of 1.7e-5 a bin (false_alarm_per_bin), and on 1000 synthetic healthy records with
# gear-like tones the default analysis raises no alarm (1 at 11 dB, 7 at 10 dB), with the same
# faults found (benchmarks/diagnosis_false_alarms.py, docs/diagnosis.md)
DETECTION_THRESHOLD_DB = 12.0
RAYLEIGH_MEDIAN = math.sqrt(2 * math.log(2))  # the median of a Rayleigh magnitude over its scale


def line_floor(line: SpectralLine) -> float:
    """The local floor a line's prominence was measured over (the spectrum's unit)."""
    return line.amplitude / 10 ** (line.prominence_db / 20)


def false_alarm_per_bin(threshold_db: float) -> float:
    """The chance that a bin of noise alone stands ``threshold_db`` over the local median floor:
    a squared-envelope spectrum of Gaussian noise has Rayleigh magnitudes (exponential powers) at
    each bin, so P(|X| > r median) = 2^(-r^2), with r = 10^(threshold_db / 20): 1e-3 at 10 dB,
    1.7e-5 at 12 dB, 1e-6 at 13 dB."""
    return float(2.0 ** (-(10 ** (threshold_db / 10))))


def _parabola(y0, y1, y2) -> float:
    """The vertex's offset [bins] of the parabola through log y0, log y1, log y2 (Gaussian
    interpolation: a Hann-windowed line's peak to a few hundredths of a bin)."""
    if min(y0, y1, y2) <= 0:
        return 0.0
    a, b, c = math.log(y0), math.log(y1), math.log(y2)
    den = a - 2 * b + c
    return max(min(0.5 * (a - c) / den, 0.5), -0.5) if den < 0 else 0.0


def _peak_index(freqs, amps, centre: float, half_width: float) -> int:
    lo = max(int(np.searchsorted(freqs, centre - half_width)), 1)
    hi = min(int(np.searchsorted(freqs, centre + half_width, side="right")), len(freqs) - 1)
    if hi <= lo:
        return min(max(round(centre / (freqs[1] - freqs[0])), 1), len(freqs) - 2)
    return lo + int(np.argmax(amps[lo:hi]))


def noise_floor(freqs, amps, centre: float, half_width: float, gap_bins: int = 3) -> float:
    """The spectrum's median within ±``half_width`` [Hz] of ``centre``, leaving out ±``gap_bins``
    around it: the local floor a line's prominence is measured over."""
    df = freqs[1] - freqs[0]
    near = np.abs(freqs - centre)
    keep = (near <= half_width) & (near > gap_bins * df) & (freqs > 0)
    return float(np.median(amps[keep])) if np.any(keep) else float(np.median(amps))


def _line(freqs, amps, centre, half_width, floor_width, order, side) -> SpectralLine:
    i = _peak_index(freqs, amps, centre, half_width)
    df = freqs[1] - freqs[0]
    floor = noise_floor(freqs, amps, centre, floor_width)
    shift = _parabola(amps[i - 1], amps[i], amps[i + 1])
    prom = 20 * math.log10(max(amps[i], 1e-300) / max(floor, 1e-300))
    return SpectralLine(order, side, float(freqs[i] + shift * df), float(amps[i]), prom)


def match_family(
    freqs,
    spectrum,
    spec: FamilySpec,
    *,
    slip: float = 0.02,
    threshold_db: float = DETECTION_THRESHOLD_DB,
    sideband_hz: float | None = None,
) -> FamilyMatch:
    """Search ``spec``'s family in an envelope spectrum ``(freqs, spectrum)``.

    The fundamental is searched within ±``slip`` (relative) of the nominal: the trial whose
    harmonics collect the most prominence (dB over the local floor, clipped at 0) wins, so that
    the harmonics share one slip. Each harmonic is then refined to its peak within one bin (and
    0.2 % of its frequency, for speed jitter), and found when it stands ``threshold_db`` over the
    local median floor (noise alone does so with the chance :func:`false_alarm_per_bin` a bin).
    Its sidebands at ±``sideband_hz`` (default the spec's) are read likewise."""
    freqs = np.asarray(freqs, dtype=float)
    amps = np.asarray(spectrum, dtype=float)
    df = freqs[1] - freqs[0]
    f0, n_h = spec.fundamental_hz, spec.harmonics
    k = np.arange(1, n_h + 1)
    top = freqs[-2]
    k = k[k * f0 * (1 + slip) < top]
    if len(k) == 0:
        return FamilyMatch(spec, None, None, (), ())
    floor_width = max(0.25 * f0, 10 * df)
    floors = np.array([noise_floor(freqs, amps, kk * f0, floor_width) for kk in k])
    trial = f0 * (1 + np.arange(-slip, slip + 1e-12, df / (2 * k[-1] * f0)))
    near = np.array([[amps[_peak_index(freqs, amps, kk * f, df)] for kk in k] for f in trial])
    gain = np.clip(20 * np.log10(np.maximum(near, 1e-300) / floors), 0.0, None).sum(axis=1)
    f_best = float(trial[int(np.argmax(gain))])
    harmonics = []
    for kk in k:
        half = df + 0.002 * kk * f_best
        line = _line(freqs, amps, kk * f_best, half, floor_width, int(kk), 0)
        if line.prominence_db >= threshold_db:
            harmonics.append(line)
    sb = spec.sideband_hz if sideband_hz is None else sideband_hz
    sidebands = []
    if sb > 0:
        for h in harmonics:
            for side in (-1, 1):
                centre = h.frequency_hz + side * sb
                if df < centre < top:
                    line = _line(freqs, amps, centre, 1.5 * df, floor_width, h.order, side)
                    if line.prominence_db >= threshold_db:
                        sidebands.append(line)
    measured = None
    if harmonics:
        orders = np.array([h.order for h in harmonics], dtype=float)
        found = np.array([h.frequency_hz for h in harmonics])
        measured = float(orders @ found / (orders @ orders))
    return FamilyMatch(
        spec,
        measured,
        None if measured is None else measured / f0 - 1.0,
        tuple(harmonics),
        tuple(sidebands),
    )


RESOLUTION_BINS = 2.0  # two lines closer than this [bins] are one line (Hann's main lobe)
AMBIGUITY_SIGMAS = 2.0  # two families this close in strength [combined sigma] are not told apart


def assign_lines(matches, df: float, shaft_hz: float) -> tuple[FamilyMatch, ...]:
    """Give each spectral line to one family: a harmonic of one family within
    :data:`RESOLUTION_BINS` bins (``df`` [Hz] each) of a harmonic of another family that claims
    lines (its fundamental is found: a family without one has no lines to claim) is one line that
    both claim, named in each one's ``shared``; and mark the families whose every harmonic lies
    on a shaft harmonic n ``shaft_hz`` within the same resolution (``on_shaft_harmonics``)."""
    tol = RESOLUTION_BINS * df
    claimants = [m for m in matches if any(h.order == 1 for h in m.harmonics)]
    out = []
    for m in matches:
        shared = tuple(
            (h.order, other.spec.name)
            for h in m.harmonics
            for other in claimants
            if other is not m
            and any(abs(h.frequency_hz - g.frequency_hz) <= tol for g in other.harmonics)
        )
        on_shaft = bool(m.harmonics) and all(
            round(h.frequency_hz / shaft_hz) >= 1
            and abs(h.frequency_hz - round(h.frequency_hz / shaft_hz) * shaft_hz) <= tol
            for h in m.harmonics
        )
        out.append(m._replace(shared=shared, on_shaft_harmonics=on_shaft))
    return tuple(out)


def _describe(m: FamilyMatch) -> str:
    orders = ", ".join(f"{h.order}x" for h in m.own)
    text = (
        f"{m.spec.name} family at {m.measured_hz:.2f} Hz (slip {100 * (m.slip or 0):+.2f} %): "
        f"harmonics {orders} of {m.spec.harmonics} its own, strength {m.strength:.3g} "
        f"+- {m.strength_uncertainty:.2g}"
    )
    if m.spec.sideband:
        text += f", {len(m.sidebands)} {m.spec.sideband} sideband(s)"
    return text


def verdict(matches) -> tuple[str, str]:
    """``(verdict, evidence)`` from families after :func:`assign_lines`: the fault of the
    detected family (:attr:`FamilyMatch.detected`) with the largest :attr:`~FamilyMatch.strength`;
    "ambiguous" when the second detected family lies within :data:`AMBIGUITY_SIGMAS` combined
    standard uncertainties of it (the evidence names both); "none" when no family is detected."""
    detected = sorted((m for m in matches if m.detected), key=lambda m: -m.strength)
    notes = []
    for m in matches:
        if m.on_shaft_harmonics and m.harmonics:
            notes.append(f"{m.spec.name} flagged: its lines lie on shaft harmonics")
        if m.shared:
            claims = any(h.order == 1 for h in m.harmonics)
            names = ", ".join(f"{order}x with {other}" for order, other in m.shared)
            notes.append(
                f"{m.spec.name} shares {names}"
                if claims
                else f"{m.spec.name}'s " + ", ".join(f"{o}x is {other}'s" for o, other in m.shared)
            )
    tail = ("; " + "; ".join(notes)) if notes else ""
    if not detected:
        best = max(matches, key=lambda m: len(m.own), default=None)
        why = (
            f"; the strongest, {best.spec.name}, has {len(best.own)} harmonic(s) of its own"
            if best is not None and best.own
            else ""
        )
        return "none", (
            "no family has its fundamental and a second harmonic of its own above the floor"
            + why
            + tail
        )
    best = detected[0]
    text = _describe(best)
    if len(detected) > 1:
        second = detected[1]
        sigma = math.hypot(best.strength_uncertainty, second.strength_uncertainty)
        if best.strength - second.strength <= AMBIGUITY_SIGMAS * sigma:
            return "ambiguous", (
                f"{best.spec.name} ({best.spec.fault}) or {second.spec.name} "
                f"({second.spec.fault}): strengths {best.strength:.3g} and {second.strength:.3g} "
                f"differ by less than {AMBIGUITY_SIGMAS:g} sigma ({sigma:.2g}); "
                + text
                + "; "
                + _describe(second)
                + tail
            )
        text += "; also detected: " + ", ".join(
            f"{m.spec.name} (strength {m.strength:.3g})" for m in detected[1:]
        )
    return best.spec.fault, text + tail


class Diagnosis(NamedTuple):
    """The result of :func:`diagnose`: the ``verdict`` and its ``evidence``, the demodulation
    ``band_hz``, the ``kurtogram`` (None when the band was given), the envelope spectrum
    (``envelope_freqs``, ``envelope``) and the raw one (``freqs``, ``spectrum``), the fault
    frequencies ``fault``, one :class:`FamilyMatch` per family, whether the analysis was
    ``prewhitened`` and, in ``analysis``, which analysis this is and why (:func:`clearer`)."""

    verdict: str
    evidence: str
    band_hz: tuple[float, float]
    kurtogram: Kurtogram | None
    envelope_freqs: np.ndarray
    envelope: np.ndarray
    freqs: np.ndarray
    spectrum: np.ndarray
    fault: FaultFrequencies
    families: tuple[FamilyMatch, ...]
    prewhitened: bool = False
    analysis: str = ""

    def family(self, name: str) -> FamilyMatch:
        return next(m for m in self.families if m.spec.name == name)


MAX_SHAFT_FRACTION = 0.1  # a shaft above this fraction of the sample rate is a unit slip


def check_shaft_speed(shaft_hz: float, sample_rate: float) -> None:
    """Refuse a shaft frequency above a tenth of the sample rate: its fault lines (up to 5-7
    times the shaft's, with harmonics) could not be read, and such a value is almost always rpm
    given as Hz, which the message names."""
    if shaft_hz > MAX_SHAFT_FRACTION * sample_rate:
        raise ParameterError(
            f"shaft frequency = {shaft_hz:g} Hz is above a tenth of the sample rate "
            f"({sample_rate:g} Hz): its fault lines cannot be read; the likely slip is rpm "
            f"given as Hz ({shaft_hz:g} rpm is {shaft_hz / 60:.4g} Hz); allowed: <= "
            f"{MAX_SHAFT_FRACTION * sample_rate:g} Hz"
        )


def diagnose(
    x,
    sample_rate: float,
    fault: FaultFrequencies,
    *,
    band: tuple[float, float] | None = None,
    prewhiten: bool | str = "auto",
    harmonics: int = 5,
    slip: float = 0.02,
    threshold_db: float = DETECTION_THRESHOLD_DB,
    max_level: int | None = None,
) -> Diagnosis:
    """Diagnose one record: the band from the fast kurtogram (or ``band``), the squared-envelope
    spectrum, the four families matched within ±``slip``, and the verdict.

    The kurtogram keeps bands at least 3 times the largest family fundamental wide, so that the
    envelope holds the harmonics it is read for. ``prewhiten``: True applies cepstral
    pre-whitening first (to the kurtogram and the envelope; the raw spectrum stays the
    signal's), False does not, and "auto" (the default) runs both analyses and reports the clearer
    (:func:`clearer`), saying why in ``analysis``."""
    x = np.asarray(x, dtype=float)
    if not (math.isfinite(sample_rate) and sample_rate > 0):
        raise ParameterError(f"sample_rate = {sample_rate!r} Hz; allowed: a finite rate > 0")
    if not 0 < slip < 0.2:
        raise ParameterError(f"slip = {slip!r}; allowed: 0 < slip < 0.2 (relative)")
    if prewhiten not in (True, False, "auto"):
        raise ParameterError(f"prewhiten = {prewhiten!r}; allowed: True, False or 'auto'")
    check_shaft_speed(fault.shaft, sample_rate)
    specs = families(fault, harmonics)
    top = max(s.fundamental_hz for s in specs)
    if top * 2 >= 0.5 * sample_rate:
        raise ParameterError(
            f"sample rate {sample_rate:g} Hz cannot hold the fault families (up to "
            f"{top:.4g} Hz and its harmonics); allowed: a rate > {4 * top:.4g} Hz"
        )

    def once(whiten: bool) -> Diagnosis:
        worked = cepstral_prewhitening(x) if whiten else x
        kurtogram, chosen = None, band
        if chosen is None:
            kurtogram = fast_kurtogram(
                worked, sample_rate, max_level=max_level, min_bandwidth_hz=3 * top
            )
            chosen = kurtogram.band_hz
        env_f, env = squared_envelope_spectrum(worked, sample_rate, chosen)
        freqs, spectrum = (np.asarray(a) for a in analysis.amplitude_spectrum(x, sample_rate))
        matches = assign_lines(
            tuple(match_family(env_f, env, s, slip=slip, threshold_db=threshold_db) for s in specs),
            env_f[1] - env_f[0],
            fault.shaft,
        )
        found, evidence = verdict(matches)
        how = "pre-whitened (asked)" if whiten else "raw (asked)"
        return Diagnosis(
            found, evidence, chosen, kurtogram, env_f, env, freqs, spectrum, fault, matches,
            whiten, how,
        )  # fmt: skip

    if prewhiten != "auto":
        return once(bool(prewhiten))
    return clearer(once(False), once(True))


def clarity(d: Diagnosis) -> float:
    """How clearly a diagnosis stands: its strongest detected family's strength over its standard
    uncertainty (0 when none is detected)."""
    detected = [m for m in d.families if m.detected]
    if not detected:
        return 0.0
    best = max(detected, key=lambda m: m.strength)
    return best.strength / max(best.strength_uncertainty, 1e-300)


def clearer(raw: Diagnosis, whitened: Diagnosis) -> Diagnosis:
    """The rule of ``prewhiten="auto"``: of the analyses without and with cepstral
    pre-whitening, the one that detects a family where the other detects none; where both or
    neither do, the one whose strongest family stands more standard uncertainties over its
    noise (:func:`clarity`; the raw one on a tie). Pre-whitening removes the deterministic lines
    (shafts, gears) that can hide the impacts, and takes some of a fault's own lines with them,
    so neither analysis is always the clearer. The choice and its reason go in ``analysis``."""
    c_raw, c_white = clarity(raw), clarity(whitened)
    use_white = c_white > c_raw
    chosen, other = (whitened, raw) if use_white else (raw, whitened)
    names = ("pre-whitened", "raw") if use_white else ("raw", "pre-whitened")
    why = (
        f"{names[0]}: its verdict {chosen.verdict!r} stands {max(c_raw, c_white):.1f} sigma, the "
        f"{names[1]} analysis's {other.verdict!r} {min(c_raw, c_white):.1f} (auto: the clearer)"
    )
    return chosen._replace(analysis=why)


def as_json(d: Diagnosis) -> dict:
    """The diagnosis as the plain dict of ``diagnosis.json``: ``verdict``, ``evidence``,
    ``band_hz``, ``kurtogram`` (level and kurtosis of the band), ``shaft_hz`` and ``families``
    (for each: ``nominal_hz``, ``measured_hz``, ``slip``, ``harmonics``, ``sidebands``,
    ``score``, ``detected``)."""

    def lines(found):
        return [
            {
                "order": h.order,
                **({"side": h.side} if h.side else {}),
                "frequency_hz": h.frequency_hz,
                "amplitude": h.amplitude,
                "prominence_db": h.prominence_db,
            }
            for h in found
        ]

    return {
        "verdict": d.verdict,
        "evidence": d.evidence,
        "band_hz": [float(d.band_hz[0]), float(d.band_hz[1])],
        "kurtogram": None
        if d.kurtogram is None
        else {"level": d.kurtogram.level, "max_kurtosis": d.kurtogram.max_kurtosis},
        "shaft_hz": d.fault.shaft,
        "prewhitened": d.prewhitened,
        "analysis": d.analysis,
        "families": {
            m.spec.name: {
                "fault": m.spec.fault,
                "nominal_hz": d.fault.of(m.spec.name),
                "line_spacing_hz": m.spec.fundamental_hz,
                "measured_hz": None
                if m.measured_hz is None
                else m.measured_hz * d.fault.of(m.spec.name) / m.spec.fundamental_hz,
                "slip": m.slip,
                "harmonics_searched": m.spec.harmonics,
                "harmonics": lines(m.harmonics),
                "sidebands": lines(m.sidebands),
                "sideband": m.spec.sideband or None,
                "sideband_hz": m.spec.sideband_hz or None,
                "shared": [{"order": order, "with": other} for order, other in m.shared],
                "on_shaft_harmonics": m.on_shaft_harmonics,
                "strength": m.strength,
                "strength_uncertainty": m.strength_uncertainty,
                "score": m.score,
                "detected": m.detected,
            }
            for m in d.families
        },
    }


# ----------------------------------------------------------------------------- synthetic records


def synthetic_record(
    kind: str,
    fault: FaultFrequencies,
    *,
    sample_rate: float = 20_000.0,
    seconds: float = 2.0,
    snr_db: float = -10.0,
    resonance_hz: float = 3_000.0,
    damping_ratio: float = 0.03,
    slip: float = -0.01,
    jitter: float = 0.002,
    gear_teeth: int = 0,
    seed: int = 0,
) -> np.ndarray:
    """A record whose answer is known: impacts of a ``kind`` fault ('inner', 'outer', 'ball' or
    'none') ringing a resonance, beside shaft harmonics, in white noise.

    - inner: impacts at BPFI (1 + ``slip``), amplitude-modulated at f_r (the defect turns through
      the load zone): 1 + 0.8 cos(2 pi f_r t);
    - outer: impacts at BPFO (1 + ``slip``), constant;
    - ball: impacts at 2 BSF (1 + ``slip``), modulated at FTF;
    - none: shaft harmonics and noise only.

    Each impact rings a single-mode resonance (``resonance_hz``, ``damping_ratio``); impact times
    jitter by ``jitter`` of a period (random, normal). The shaft harmonics (1x unit amplitude, 2x
    half) are in every record. ``gear_teeth`` > 0 adds a gear-like tone at that many times the
    shaft frequency (unit amplitude), amplitude-modulated at f_r and 2 f_r (depths 0.3 and 0.1,
    a meshing gear's eccentricity and its harmonic), whose envelope holds shaft harmonics. The
    noise is white, at ``snr_db`` below the impacts' power (the shaft harmonics' power for
    'none')."""
    kinds = ("inner", "outer", "ball", "none")
    if kind not in kinds:
        raise ParameterError(f"kind = {kind!r}; allowed: {', '.join(kinds)}")
    rng = np.random.default_rng(seed)
    n = round(seconds * sample_rate)
    t = np.arange(n) / sample_rate
    fr = fault.shaft
    shaft = np.cos(2 * np.pi * fr * t + 0.3) + 0.5 * np.cos(4 * np.pi * fr * t + 1.1)
    if gear_teeth:
        mod = 1 + 0.3 * np.cos(2 * np.pi * fr * t + 0.7) + 0.1 * np.cos(4 * np.pi * fr * t + 2.0)
        shaft = shaft + mod * np.cos(2 * np.pi * gear_teeth * fr * t + 0.2)
    impacts = np.zeros(n)
    if kind != "none":
        rate = {"inner": fault.bpfi, "outer": fault.bpfo, "ball": 2 * fault.bsf}[kind]
        rate *= 1 + slip
        times = np.arange(0.0, seconds, 1.0 / rate)
        times = times + jitter / rate * rng.standard_normal(len(times))
        modulation = {
            "inner": 1 + 0.8 * np.cos(2 * np.pi * fr * times),
            "outer": np.ones_like(times),
            "ball": 1 + 0.8 * np.cos(2 * np.pi * fault.ftf * times),
        }[kind]
        index = np.clip(np.round(times * sample_rate).astype(int), 0, n - 1)
        np.add.at(impacts, index, modulation)
        w = 2 * np.pi * resonance_hz
        wd = w * math.sqrt(1 - damping_ratio**2)
        ring = np.exp(-damping_ratio * w * t) * np.sin(wd * t)
        impacts = np.fft.irfft(np.fft.rfft(impacts) * np.fft.rfft(ring), n=n)
        impacts /= math.sqrt(float(np.mean(impacts**2)))  # unit power: the noise is against it
        signal_power = 1.0
    else:
        signal_power = float(np.mean(shaft**2))
    noise = math.sqrt(signal_power * 10 ** (-snr_db / 10)) * rng.standard_normal(n)
    return impacts + shaft + noise
