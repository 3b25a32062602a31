"""Line amplitudes by least squares on the lattice of a defect's lines, with their uncertainty.

A rotor on a bearing with a defect responds on a torus: once the transient has died, every line
of its spectrum is an integer combination of a few base frequencies, the shaft's f and the cage's
f_cage (so f_i = N (f - f_cage) and N f_cage too), and the ball spin f_b for a ball defect. These
lines form a lattice, and some of its points fall closer together than a record of T seconds
resolves (1/T): at 150 rad/s, 2f_i - 2f lies 0.65 Hz from 2 Nf_cage + f. A projection on one
frequency (:func:`jaxrotor.lines.analysis.line_amplitude`) then reads the sum of both with whatever
phase the record caught. Here all the lines are fitted at once at their exact frequencies.

The method (docs/model.md §13):

1. The record x(t_n), n = 0..N-1, is Hann-windowed and Fourier transformed: X_k.
2. A line a cos(2 pi f t + phi) = Re(z e^{i 2 pi f t}), z = a e^{i phi}, contributes
   z/2 e^{i 2 pi f t_0} W(fT - k) + conj(z)/2 e^{-i 2 pi f t_0} W(-fT - k) to X_k, with W the
   window's exact transform (three Dirichlet kernels). A constant contributes to bins 0 and 1.
3. The complex amplitudes minimise sum |X_k - model_k|^2 over the band. This is the Hann^2-weighted
   least-squares fit in time (Parseval), solved in overlapping frequency segments: a line 12 bins
   away from a segment's bins leaks less than 2e-4 of itself into them.
4. The uncertainty of each amplitude comes from the residual spectrum near the line (the noise
   level a white noise would need to leave that residual, corrected for the degrees of freedom
   the fit took) and the fit's conditioning, through the exact covariance of windowed white noise
   between bins. It is a one-sigma standard error; it assumes the residual near the line behaves
   as a locally white noise (docs/model.md §13 says where that fails).

Which lines: the families of the defect kinds (:func:`family_lines`), up to orders chosen by the
data (:func:`fit_lattice`: the Bayesian information criterion over the shaft-sideband order M and
the compliance order K).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from jaxrotor.errors import CallError, ParameterError
from jaxrotor.lines import analysis
from jaxrotor.lines.analysis import Line, characteristic_frequencies
from jaxrotor.model import defects as defect_kinds
from jaxrotor.model.defects import line_grid

GUARD_BINS = 12  # a segment's bins reach this far past its lines; lines this far past them count
SEGMENT_BINS = 96  # the width of the band whose lines one solve estimates
NOISE_BINS = 8  # the residual's bins within this distance of a line give its noise level
# E|X_k|^2 of windowed white noise per sigma^2 N: the cosine coefficients of Hann^2
_HANN2 = {0: 0.375, 1: -0.25, 2: 0.0625}
# the share of independent values among the windowed bins (c_0^2 / sum c_j^2): BIC's sample size
_INDEPENDENT = 0.375**2 / (0.375**2 + 2 * 0.25**2 + 2 * 0.0625**2)


class LineEstimate(NamedTuple):
    """One fitted line: x contains amplitude cos(2 pi frequency t + phase)."""

    label: str  # the line's name, e.g. '2f_i+f' (analysis.line_label)
    line: Line | None  # its integer coefficients (None for a bare frequency)
    frequency: float  # [Hz]
    amplitude: float  # [unit of the record]
    phase: float  # [rad], at t = 0 of the record's time
    uncertainty: float  # one-sigma error of the amplitude, both parts below [unit of the record]
    nearest_hz: float  # distance to the nearest other fitted line [Hz]
    nearest: str  # that line's label
    resolved: bool  # nearest_hz >= 1/T: the record resolves it from its neighbours
    statistical: float = 0.0  # the part from the residual and the conditioning
    truncation: float = 0.0  # the part from the orders: the change when both rise by one
    placement: float = 0.0  # the part from where the record lies: half the two halves' difference

    @property
    def relative_uncertainty(self) -> float:
        return self.uncertainty / self.amplitude if self.amplitude > 0 else math.inf


class LineFit(NamedTuple):
    """The fitted lines (by decreasing amplitude) and what the fit says about itself."""

    lines: tuple[LineEstimate, ...]
    resolution_hz: float  # 1/T
    band_hz: tuple[float, float]
    residual_rms: float  # of the windowed residual over the band, as a share of the record's
    orders: dict  # the family orders fitted (sidebands M, compliance K), where chosen

    def get(self, label: str) -> LineEstimate:
        for e in self.lines:
            if e.label == label:
                return e
        raise ParameterError(
            f"line {label!r} was not fitted; fitted: {', '.join(e.label for e in self.lines[:12])}"
        )

    def estimate(self, line: Line, n_balls: int) -> LineEstimate | None:
        """The fitted line at the lattice point of ``line`` (any of its names), or None."""
        key = line_key(line, n_balls)
        for e in self.lines:
            if e.line is not None and line_key(e.line, n_balls) == key:
                return e
        return None

    def unresolved(self) -> list[tuple[str, str, float]]:
        """(line, its nearest, separation [Hz]) for each line closer than 1/T to another."""
        return [(e.label, e.nearest, e.nearest_hz) for e in self.lines if not e.resolved]


# ----------------------------------------------------------------------------- the window


def _kernel_grid(f_bins, bins, n: int):
    """sum_j w_j exp(i 2 pi nu j / n) at nu = f_bins[None, :] - bins[:, None] for the periodic
    Hann window w of length ``n`` (:func:`jaxrotor.lines.analysis.hann`): the transform of
    w e^{i 2 pi f t} at each bin, f_bins = f T. For consecutive ``bins``, by outer products:
    with nu = r + nu0 (r the nearest integer), the kernel is
    e^{i pi nu0} sin(pi nu0) [cot(a)/2 - (cot(a + pi/n) + cot(a - pi/n))/4], a = pi nu / n.
    The three cotangents are one column of cot(pi (nu0 + j)/n) over the bins and their two
    neighbours, so each is accurate where its argument is small."""
    bins = np.asarray(bins, float)
    r = np.round(f_bins)
    nu0 = f_bins - r
    on_bin = nu0 == 0.0
    wide = np.concatenate([[bins[0] - 1.0], bins, [bins[-1] + 1.0]])
    j = r[None, :] - wide[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        cot = 1.0 / np.tan(np.pi * (np.where(on_bin, 0.5, nu0)[None, :] + j) / n)
    scale = np.exp(1j * np.pi * nu0) * np.sin(np.pi * nu0)
    out = scale[None, :] * (0.5 * cot[1:-1] - 0.25 * (cot[:-2] + cot[2:]))
    if on_bin.any():  # a line on a bin: n/2 there, -n/4 beside, 0 elsewhere
        jj = j[1:-1, on_bin]
        out[:, on_bin] = np.where(jj == 0, 0.5 * n, np.where(np.abs(jj) == 1, -0.25 * n, 0.0))
    return out


def _columns(freqs, bins, n: int, duration: float, t0: float, dc: bool):
    """The real design matrix: rows (Re X_k, Im X_k) of ``bins``, columns (Re z, Im z) per line
    (and the constant)."""
    f = np.asarray(freqs, float)
    turn = np.exp(2j * np.pi * f * t0)[None, :]
    p = turn * _kernel_grid(f * duration, bins, n)
    q = np.conj(turn) * _kernel_grid(-f * duration, bins, n)
    a = np.empty((len(bins), 2 * f.size + dc), complex)
    a[:, 0 : 2 * f.size : 2] = 0.5 * (p + q)
    a[:, 1 : 2 * f.size : 2] = 0.5j * (p - q)
    if dc:
        a[:, -1] = _kernel_grid(np.zeros(1), bins, n)[:, 0]
    return np.concatenate([np.real(a), np.imag(a)], axis=0)


def _noise_covariance(bins, n: int):
    """Covariance of the rows (Re X_k, Im X_k) for unit white noise: N/2 (c_{k-l} +- c_{k+l})."""

    def c(j):
        j = np.mod(j + n // 2, n) - n // 2  # indices modulo n, centred
        out = np.zeros(j.shape)
        for d, v in _HANN2.items():
            out[np.abs(j) == d] = v
        return out

    rows, cols = np.meshgrid(bins, bins, indexing="ij")
    diff, total = c(rows - cols), c(rows + cols)
    z = np.zeros_like(diff)
    return 0.5 * n * np.block([[diff + total, z], [z, diff - total]])


# ----------------------------------------------------------------------------- the fit


def _segments(freqs: np.ndarray, duration: float, k_max: int):
    """(lines estimated, lines included, bins used, the segment's own bins) per segment of
    SEGMENT_BINS bins: its lines are estimated with every line within GUARD_BINS of the bins."""
    fb = freqs * duration  # in bins
    for lo in range(0, k_max + 1, SEGMENT_BINS):
        hi = min(lo + SEGMENT_BINS, k_max + 1)
        own = np.nonzero((fb >= lo) & (fb < hi))[0]
        b0, b1 = max(lo - GUARD_BINS, 0), hi + GUARD_BINS
        near = np.nonzero((fb >= b0 - GUARD_BINS) & (fb < b1 + GUARD_BINS))[0]
        yield own, near, np.arange(b0, b1), (lo, hi)


def _record(x, time):
    x, t = np.asarray(x, float), np.asarray(time, float)
    if x.ndim != 1 or t.shape != x.shape or x.size < 16:
        raise ParameterError(
            f"record of shape {x.shape} with times of shape {t.shape}; allowed: one channel of "
            "at least 16 samples and its times"
        )
    if not np.all(np.isfinite(x)):
        raise ParameterError("record holds non-finite values; allowed: finite samples")
    dt = np.diff(t)
    if np.any(dt <= 0) or np.ptp(dt) > 1e-6 * dt.mean():
        raise ParameterError("record times are not uniformly spaced; allowed: uniform sampling")
    return x, t, float(dt.mean())


RCOND = 1e-7  # singular values of a segment's design matrix below this share are left out


def _solve_normal(gram, rhs, a, y):
    """The least-squares coefficients from the normal equations (Cholesky) where they are well
    conditioned, else the minimum-norm solution without the directions the record cannot tell
    apart (singular values below RCOND of the largest: lines far closer than 1/T; their
    uncertainty, from the pseudo-inverse, then says they are undetermined)."""
    if gram.shape[0] == 0:  # a segment with nothing to fit
        return np.zeros(0)
    try:
        low = np.linalg.cholesky(gram)
        d = np.diag(low)
        if d.min() > RCOND * d.max():
            return np.linalg.solve(low.T, np.linalg.solve(low, rhs))
    except np.linalg.LinAlgError:
        pass
    return np.linalg.lstsq(a, y, rcond=RCOND)[0]


class _Solution(NamedTuple):
    z: np.ndarray  # complex amplitudes
    covariance: np.ndarray  # (lines, 2, 2): of (Re z, Im z) per unit noise variance
    noise: np.ndarray  # the noise variance near each line
    rss: float  # the band's windowed residual energy
    energy: float  # the band's windowed energy
    rows: int  # real values in the band


def _solve(x, t, step, freqs, f_max, uncertainty=True) -> _Solution:
    """Segment-wise fit of the lines at ``freqs`` [Hz] (all <= f_max) and a constant."""
    n = x.size
    duration = n * step
    spectrum = np.fft.rfft(x * (0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(n) / n)))
    k_max = min(math.ceil(f_max * duration), n // 2)
    z = np.zeros(len(freqs), complex)
    cov = np.zeros((len(freqs), 2, 2))
    noise = np.zeros(len(freqs))
    rss = energy = 0.0
    rows = 0
    for own, near, bins, (lo, hi) in _segments(freqs, duration, k_max):
        bins = bins[bins <= n // 2]
        a = _columns(freqs[near], bins, n, duration, t[0], dc=bool(bins[0] <= 1))
        y = np.concatenate([spectrum[bins].real, spectrum[bins].imag])
        gram = a.T @ a
        theta = _solve_normal(gram, a.T @ y, a, y)
        resid = y - a @ theta
        mine = np.tile((bins >= lo) & (bins < hi), 2)  # the band's energy, each bin once
        rss += float(resid[mine] @ resid[mine])
        energy += float(y[mine] @ y[mine])
        rows += int(mine.sum())
        at = {j: 2 * i for i, j in enumerate(near)}
        for j in own:
            z[j] = theta[at[j]] + 1j * theta[at[j] + 1]
        if not uncertainty or not own.size:
            continue
        c1 = _noise_covariance(bins, n)
        b = a @ np.linalg.pinv(gram, hermitian=True)  # rows x p: theta = b^T y
        ca = c1 @ a
        sandwich = b.T @ c1 @ b
        # E r_i^2 per unit noise: diag((I - H) C (I - H)), H = A G^-1 A^T = b A^T
        expected = np.diag(c1) - 2.0 * np.sum(b * ca, axis=1) + np.sum((b @ (a.T @ ca)) * b, axis=1)
        row_bins = np.tile(bins, 2)
        for j in own:
            i = at[j]
            cov[j] = sandwich[i : i + 2, i : i + 2]
            sel = np.abs(row_bins - freqs[j] * duration) <= NOISE_BINS
            # the residual's expected energy per unit noise: at least 1e-3 of the data's (a
            # segment fitted nearly to saturation leaves almost none)
            room = max(float(expected[sel].sum()), 1e-3 * float(np.diag(c1)[sel].sum()))
            noise[j] = float(resid[sel] @ resid[sel]) / room
    return _Solution(z, cov, noise, rss, energy, rows)


def _amplitude_errors(z, cov, noise):
    """One-sigma errors of |z| (the delta method; for a line below its noise, the noise's)."""
    a = np.abs(z)
    g = np.stack([z.real, z.imag], axis=1) / np.where(a > 0, a, 1.0)[:, None]
    along = np.einsum("li,lij,lj->l", g, cov, g)
    mean = 0.5 * np.trace(cov, axis1=1, axis2=2)
    return np.sqrt(noise * np.where(a > 0, along, mean))


def _neighbours(freqs: np.ndarray):
    """Index of, and distance [Hz] to, each frequency's nearest other one."""
    if freqs.size < 2:
        return np.zeros(freqs.size, int), np.full(freqs.size, math.inf)
    order = np.argsort(freqs)
    f = freqs[order]
    gaps = np.diff(f)
    left = np.r_[math.inf, gaps]
    right = np.r_[gaps, math.inf]
    pick = np.where(left <= right, np.arange(f.size) - 1, np.arange(f.size) + 1)
    idx = np.empty(f.size, int)
    dist = np.empty(f.size)
    idx[order] = order[pick]
    dist[order] = np.minimum(left, right)
    return idx, dist


def fit_lines(
    x,
    time,
    frequencies: Sequence[float],
    labels: Sequence[str] | None = None,
    *,
    f_max: float | None = None,
    lines: Sequence[Line] | None = None,
) -> LineFit:
    """Least-squares amplitudes, phases and one-sigma uncertainties of the lines at
    ``frequencies`` [Hz] in the record ``x`` (any unit) sampled at ``time`` [s] (uniform).

    The lines are fitted jointly, with a constant, in the Hann-windowed spectrum up to
    ``f_max`` [Hz] (default: the highest line, within Nyquist); lines above ``f_max`` are
    fitted where they leak into the band, and not reported. Frequencies not in (0, Nyquist] are
    refused. Lines closer than 1/T are still fitted (their uncertainty says how well) and
    flagged ``resolved=False``."""
    x, t, step = _record(x, time)
    freqs = np.asarray(frequencies, float)
    nyquist = 0.5 / step
    duration = x.size * step
    if f_max is None:
        f_max = min(float(freqs.max(initial=0.0)), nyquist)
    labels = [f"{f:.6g} Hz" for f in freqs] if labels is None else list(labels)
    if len(labels) != freqs.size:
        raise CallError(f"{len(labels)} labels for {freqs.size} frequencies")
    bad = [lab for lab, f in zip(labels, freqs, strict=True) if not (0.0 < f <= nyquist)]
    if bad:
        raise ParameterError(
            f"line frequencies of {', '.join(bad[:5])}; allowed: 0 < f <= {nyquist:g} Hz (the "
            "record's Nyquist frequency)"
        )
    sol = _solve(x, t, step, freqs, f_max)
    amp = np.abs(sol.z)
    err = _amplitude_errors(sol.z, sol.covariance, sol.noise)
    near, dist = _neighbours(freqs)
    got = [
        LineEstimate(
            labels[j],
            None if lines is None else lines[j],
            float(freqs[j]),
            float(amp[j]),
            float(np.angle(sol.z[j])),
            float(err[j]),
            float(dist[j]),
            labels[near[j]] if freqs.size > 1 else "",
            bool(dist[j] * duration >= 1.0),
            float(err[j]),
        )
        for j in range(freqs.size)
        if freqs[j] <= f_max
    ]
    got.sort(key=lambda e: -e.amplitude)
    share = math.sqrt(sol.rss / sol.energy) if sol.energy > 0 else 0.0
    return LineFit(tuple(got), 1.0 / duration, (0.0, float(f_max)), share, {})


# ----------------------------------------------------------------------------- the lattice


def line_key(line: Line, n_balls: int) -> tuple[int, int, int]:
    """The line's coordinates on the base (f, f_cage, f_b): equal keys, equal frequencies (of a
    positive-frequency line)."""
    n_balls = int(n_balls)
    return (line.n * n_balls + line.m, n_balls * (line.k - line.n) + line.c, line.b)


def band_for(freqs, duration: float, sample_rate: float) -> float:
    """A fit's band [Hz] for lines at ``freqs`` [Hz]: GUARD_BINS past the highest, at most 0.45
    x the sample rate, for a record of ``duration`` [s]."""
    return min(max(freqs, default=0.0) + GUARD_BINS / duration, 0.45 * sample_rate)


def family_lines(
    bearing,
    speed: float,
    kinds: Sequence[str],
    f_max: float,
    sidebands: int,
    compliance: int,
    extra: Sequence[Line] = (),
) -> list[tuple[float, Line]]:
    """(frequency [Hz], line) of the defect ``kinds``' families in (0, f_max], each lattice point
    once (named by its simplest combination), at shaft speed ``speed`` [rad/s]:

    - always the varying compliance and the shaft: k Nf_cage + m f, |k| <= ``compliance``,
      |m| <= ``sidebands``;
    - 'inner': n f_i + k Nf_cage + m f, every n in the band (k < 0: the defect's lines less the
      compliance's, as 5f_i - 14f = 3f_i - 2Nf_cage + 2f);
    - 'outer': k Nf_cage + m f, every k in the band;
    - 'ball': b f_b + c f_cage + k Nf_cage + m f, every b in the band, |c| <= ``sidebands``,
      |m| <= 1;
    - no kind (a healthy bearing): as 'outer';
    - and the ``extra`` lines.
    """
    lattice = _lattice(bearing, speed, _checked(kinds), f_max, sidebands, compliance, extra)
    return _named(lattice)


def _checked(kinds: Sequence[str]) -> tuple[str, ...]:
    """The defect kinds whose families to list ('outer' for none: a healthy bearing's varying
    compliance over the band); an unknown kind is an error."""
    unknown = [k for k in kinds if k not in defect_kinds.KINDS]
    if unknown:
        raise ParameterError(f"defect kinds {unknown}; allowed: {tuple(defect_kinds.KINDS)}")
    return tuple(kinds) or ("outer",)


def _named(lattice) -> list[tuple[float, Line]]:
    freqs, rows, _ = lattice
    return [(fv, Line(*row)) for fv, row in zip(freqs.tolist(), rows.tolist(), strict=True)]


def _lattice(bearing, speed, kinds, f_max, sidebands, compliance, extra=()):
    """:func:`family_lines` as arrays: frequencies [Hz], rows (n, m, k, b, c) and each row's
    :func:`line_key` as one integer (:func:`_codes`)."""
    c = characteristic_frequencies(bearing, speed)
    base = [float(v) for v in (c.ball_pass_inner, c.shaft, c.ball_pass_outer, c.ball_spin, c.cage)]
    reach = f_max + sidebands * base[1] + compliance * base[2]
    ms = range(-sidebands, sidebands + 1)
    ks = range(-compliance, compliance + 1)
    parts = [line_grid(k=ks, m=ms)]  # the shaft and the varying compliance, for every kind
    parts += [
        kind.lattice_rows(reach, base, sidebands, compliance)
        for name, kind in defect_kinds.KINDS.items()
        if name in kinds
    ]
    parts.append(np.array(list(extra), dtype=np.int64).reshape(-1, 5))
    grid = np.concatenate(parts)
    f = np.zeros(len(grid))
    for j, fb in enumerate(base):  # the same sum, term by term, as Line.frequency
        f = f + grid[:, j] * fb
    grid = np.where((f < 0)[:, None], -grid, grid)
    f = np.abs(f)
    inside = np.flatnonzero((1e-9 * base[1] < f) & (f <= f_max))
    grid, f = grid[inside], f[inside]
    n_balls = int(bearing.n_balls)
    keys = np.stack(  # line_key of each row
        [grid[:, 0] * n_balls + grid[:, 1], n_balls * (grid[:, 2] - grid[:, 0]) + grid[:, 4],
         grid[:, 3]], axis=1
    )  # fmt: skip
    order = np.abs(grid).sum(axis=1)
    rows = np.arange(len(grid))
    ranked = np.lexsort((rows, order, keys[:, 2], keys[:, 1], keys[:, 0]))
    _, first = np.unique(keys[ranked], axis=0, return_index=True)
    simplest = ranked[first]  # per lattice point: its lowest order, the first listed of ties
    _, seen = np.unique(keys, axis=0, return_index=True)  # where each first appears (same keys)
    simplest = simplest[np.lexsort((seen, f[simplest]))]  # by frequency, then as listed
    return f[simplest], grid[simplest], _codes(keys[simplest])


def _codes(keys: np.ndarray) -> np.ndarray:
    """Line keys (rows of three integers, each within +-2**20) as one int64 each."""
    shifted = keys.astype(np.int64) + (1 << 20)
    return (shifted[:, 0] << 42) | (shifted[:, 1] << 21) | shifted[:, 2]


class _OrderSearch:
    """The BIC of any subset of a largest line set, from each segment's Gram matrix of that set
    built once (the order search's fits are nested: the lines of (M, K) are among those of any
    higher orders). A segment's residual energy is y.y - theta.(A^T y) over all its bins (the
    guards too: the same for every subset, so the criterion ranks them alike)."""

    def __init__(self, x, t, step, freqs, f_max):
        n = x.size
        self.n_lines = len(freqs)
        self.duration = n * step
        spectrum = np.fft.rfft(x * (0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(n) / n)))
        k_max = min(math.ceil(f_max * self.duration), n // 2)
        self.segments = []
        self.rows = 0  # the band's real values, each bin once
        for _own, near, bins, (lo, hi) in _segments(freqs, self.duration, k_max):
            bins = bins[bins <= n // 2]
            dc = bool(bins[0] <= 1)
            a = _columns(freqs[near], bins, n, self.duration, t[0], dc=dc)
            y = np.concatenate([spectrum[bins].real, spectrum[bins].imag])
            self.segments.append((near, dc, a.T @ a, a.T @ y, float(y @ y), y.size))
            self.rows += 2 * int(np.sum((bins >= lo) & (bins < hi)))

    def bic(self, chosen: np.ndarray) -> float:
        """The criterion of the lines ``chosen`` (indices into the largest set); infinite where
        their unknowns exceed half the band's independent values (a fit that saturates the
        record says nothing)."""
        keep = np.zeros(self.n_lines, bool)
        keep[chosen] = True
        rss = used = 0.0
        for near, dc, gram, rhs, yy, size in self.segments:
            cols = np.flatnonzero(np.repeat(keep[near], 2))
            if dc:
                cols = np.append(cols, gram.shape[0] - 1)
            g, r = gram[np.ix_(cols, cols)], rhs[cols]
            theta = np.linalg.lstsq(g, r, rcond=RCOND**2)[0] if cols.size else np.zeros(0)
            rss += max(yy - float(theta @ r), 0.0)
            used += size
        n_eff = self.rows * _INDEPENDENT
        unknowns = 2 * int(chosen.size) + 1
        if unknowns > 0.5 * n_eff:
            return math.inf
        scale = used / self.rows  # the guards' share: counted in rss, not in the band
        return n_eff * math.log(max(rss / scale, 1e-300) / n_eff) + unknowns * math.log(n_eff)


def fit_lattice(
    x,
    time,
    bearing,
    speed: float,
    kinds: Sequence[str] = ("inner",),
    *,
    f_max: float | None = None,
    sidebands: int | None = None,
    compliance: int | None = None,
    max_sidebands: int = 6,
    max_compliance: int = 4,
    extra: Sequence[Line] = (),
) -> LineFit:
    """Fit the lattice of the defect ``kinds``' lines (:func:`family_lines`) to the record ``x``
    at ``time`` [s], at shaft speed ``speed`` [rad/s] with the bearing's geometry.

    The orders not given, the sideband order M (``sidebands``) and the compliance order K
    (``compliance``), are chosen by the Bayesian information criterion of the windowed
    residual: from (1, 0) to the best of the orders one or two steps up, while it falls (at most
    ``max_sidebands`` and ``max_compliance``). ``f_max`` [Hz]: the band (default 0.4 x the
    sample rate). ``extra``: lines fitted whatever the orders (those in the band).

    Each line's uncertainty combines three parts in quadrature: its statistical error
    (:func:`fit_lines`); a truncation error, how much its amplitude moves when both orders rise
    by one; and a placement error, half the difference of the amplitudes fitted on the record's
    two halves. The last two stand for the lattice lines left out, which a record cannot tell
    from a fitted line within 1/T: the nearer ones move with the orders, the farther ones (high
    orders, closer than any record resolves) beat slowly and move with the record's place.
    Returns :class:`LineFit` with ``orders = {"sidebands": M, "compliance": K}``."""
    x, t, step = _record(x, time)
    if f_max is None:
        f_max = 0.4 / step
    f_max = min(float(f_max), 0.5 / step)

    duration = x.size * step
    reach = min(f_max + 2 * GUARD_BINS / duration, 0.5 / step)  # lines past the band leak in

    kinds = _checked(kinds)
    lattices: dict = {}

    def lattice_at(mm, kk):  # (frequencies, rows, key codes) of the orders (mm, kk)
        if (mm, kk) not in lattices:
            lattices[mm, kk] = _lattice(bearing, speed, kinds, reach, mm, kk, extra)
        return lattices[mm, kk]

    def lines_at(mm, kk):
        return _named(lattice_at(mm, kk))

    m = 1 if sidebands is None else sidebands
    k = 0 if compliance is None else compliance
    n_balls = int(bearing.n_balls)
    largest_f, _, largest_codes = lattice_at(
        max_sidebands if sidebands is None else sidebands,
        max_compliance if compliance is None else compliance,
    )
    by_code = np.argsort(largest_codes)
    search = None
    if sidebands is None or compliance is None:
        search = _OrderSearch(x, t, step, largest_f, f_max)

    def score(mm, kk):  # the BIC of the orders (mm, kk), whose lines are among the largest set's
        assert search is not None
        codes = lattice_at(mm, kk)[2]
        chosen = by_code[np.searchsorted(largest_codes[by_code], codes)]
        assert np.array_equal(largest_codes[chosen], codes)
        return search.bic(chosen)

    scores = {(m, k): score(m, k)} if search is not None else {(m, k): 0.0}
    moves = [(dm, dk) for dm, dk in ((1, 0), (2, 0), (0, 1), (0, 2), (1, 1))]
    moves = [(dm * (sidebands is None), dk * (compliance is None)) for dm, dk in moves]
    while True:  # to the best of the neighbours one or two orders up, while the BIC falls
        trials = {
            (m + dm, k + dk)
            for dm, dk in moves
            if (dm or dk) and m + dm <= max_sidebands and k + dk <= max_compliance
        }
        for key in trials - scores.keys():
            scores[key] = score(*key)
        best = min(trials, key=scores.__getitem__, default=None)
        if best is None or scores[best] >= scores[(m, k)]:
            break
        m, k = best
    got = lines_at(m, k)
    fit = fit_lines(
        x,
        t,
        [f for f, _ in got],
        [line.label for _, line in got],
        f_max=f_max,
        lines=[line for _, line in got],
    )
    freqs = np.array([f for f, _ in got])
    more = lines_at(m + 1, k + 1)
    z_more = _solve(x, t, step, np.array([f for f, _ in more]), f_max, False).z
    wider = {line_key(line, n_balls): abs(zz) for (_, line), zz in zip(more, z_more, strict=True)}
    half = x.size // 2
    halves = [
        np.abs(_solve(x[sl], t[sl], step, freqs, f_max, False).z)
        for sl in (slice(0, half), slice(half, 2 * half))
    ]
    placed = {
        line_key(line, n_balls): 0.5 * abs(a - b)
        for (_, line), a, b in zip(got, *halves, strict=True)
    }
    lines = []
    for e in fit.lines:
        assert e.line is not None
        key = line_key(e.line, n_balls)
        change, drift = abs(wider[key] - e.amplitude), placed[key]
        total = math.sqrt(e.statistical**2 + change**2 + drift**2)
        lines.append(e._replace(uncertainty=total, truncation=change, placement=drift))
    return fit._replace(lines=tuple(lines), orders={"sidebands": m, "compliance": k})


# ----------------------------------------------------------------------------- the record

RESOLVING_BINS = 2.5  # the closest low-order lattice pair, in bins of the resolving record


def closest_pair_hz(bearing, speed: float, kinds: Sequence[str] = ("inner",)) -> float:
    """The smallest nonzero distance [Hz] between two lines of low order of the defect's lattice
    at ``speed`` [rad/s]: min |dn f_i + dk Nf_cage + dm f (+ db f_b + dc f_cage)| over
    |dn|, |dk|, |db|, |dc| <= 4 and |dm| <= 6, lattice points that differ. It scales with the
    speed: for the paper's bearing 4f_i - 19f = -0.0277 f (0.66 Hz at 150 rad/s)."""
    c = characteristic_frequencies(bearing, speed)
    base = np.array([float(v) for v in (c.ball_pass_inner, c.shaft, c.ball_pass_outer)])
    grid = np.stack(
        np.meshgrid(np.arange(-4, 5), np.arange(-6, 7), np.arange(-4, 5), indexing="ij"), -1
    ).reshape(-1, 3)
    freqs = grid @ base
    n_balls = int(bearing.n_balls)
    keys = np.stack([grid[:, 0] * n_balls + grid[:, 1], n_balls * (grid[:, 2] - grid[:, 0])], -1)
    distinct = np.any(keys != 0, axis=1)
    best = float(np.min(np.abs(freqs[distinct])))
    every = [float(v) for v in (c.ball_pass_inner, c.shaft, c.ball_pass_outer, c.ball_spin, c.cage)]
    for name in _checked(kinds):
        best = min(best, defect_kinds.kind(name).closest_extra(every, freqs))
    return best


def resolving_record(
    bearing,
    speed: float,
    kinds: Sequence[str] = ("inner",),
    least: float = 1.0,
    most_periods: float = 500.0,
) -> float:
    """The record [s] that resolves the lattice: RESOLVING_BINS / :func:`closest_pair_hz`, at
    most ``most_periods`` shaft periods and at least ``least`` s. For the paper's bearing it is
    90 shaft periods (6 s at 100 rad/s): a 1 s record leaves 4f_i - 19f within half a bin of
    its neighbours below 200 rad/s, and their amplitudes then depend on the fitted orders by
    1-3 % (docs/model.md §13)."""
    period = 2 * math.pi / float(speed)
    seconds = RESOLVING_BINS / closest_pair_hz(bearing, speed, kinds)
    return float(max(min(seconds, most_periods * period), least))


def line_peaks(
    x,
    time,
    sample_rate: float,
    bearing,
    speed,
    *,
    count: int = 12,
    f_max=None,
    kinds: Sequence[str] = ("inner",),
) -> list[analysis.Peak]:
    """:func:`jaxrotor.lines.analysis.label_peaks` of ``x``'s spectrum, with every labelled peak
    measured at its line's exact frequency: amplitude and one-sigma uncertainty from the
    least-squares fit of the defect's whole lattice of lines (:func:`fit_lattice`, the labelled
    lines included), so that lines closer than the record resolves do not read each other. The fit's
    band ends 12 bins past the highest labelled line (0.45 x the sample rate at most); a line
    beyond it and unlabelled peaks keep the bin values (``exact=False``, no uncertainty). One
    entry per label."""
    return fitted_peaks(
        x, time, sample_rate, bearing, speed, count=count, f_max=f_max, kinds=kinds
    )[0]


def fitted_peaks(
    x,
    time,
    sample_rate: float,
    bearing,
    speed,
    *,
    count: int = 12,
    f_max=None,
    kinds: Sequence[str] = ("inner",),
    extra: Sequence[str] = (),
):
    """:func:`line_peaks` and the lattice fit it read (:class:`LineFit`), with
    the lines ``extra`` (labels) fitted too: ``(peaks, fit)``."""
    freqs, amps = analysis.amplitude_spectrum(x, sample_rate)
    x, time = np.asarray(x), np.asarray(time)
    found = analysis.label_peaks(freqs, amps, bearing, speed, count=count, f_max=f_max, kinds=kinds)
    named = {pk.label: analysis.parse_line(pk.label) for pk in found if pk.label is not None}
    wanted = {**named, **{label: analysis.parse_line(label) for label in extra}}
    at = {label: float(line.frequency(bearing, speed)) for label, line in wanted.items()}
    band = band_for(at.values(), time.size / sample_rate, sample_rate)
    inside = [wanted[label] for label, f in at.items() if 0 < f <= band]
    fit = fit_lattice(x, time, bearing, speed, kinds, f_max=band, extra=inside)
    by_key = {line_key(e.line, bearing.n_balls): e for e in fit.lines if e.line is not None}
    out, seen = [], set()
    for peak in found:
        if peak.label is None:
            out.append(peak)
            continue
        if peak.label in seen:
            continue
        seen.add(peak.label)
        e = by_key.get(line_key(named[peak.label], bearing.n_balls))
        if e is None:
            out.append(peak)
            continue
        out.append(analysis.Peak(e.frequency, e.amplitude, peak.label, True, e.uncertainty))
    return sorted(out, key=lambda pk: -pk.amplitude), fit
