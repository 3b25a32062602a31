"""Uncertainty propagation: the distribution of line amplitudes over uncertain parameters.

Samples of the uncertain leaves of a machine or of the paper's parameters (uniform in log space
for ranges of positive values, the usual prior for a scale such as a clearance or a viscosity;
uniform otherwise) are simulated in vmapped batches by the sweep's batch runner
(:func:`jaxrotor.runs.sweeps.run_batch`), and each sample's chosen lines are measured at their
exact frequencies (:func:`jaxrotor.lines.analysis.line_amplitude`). The result: per line, the
5/50/95 % quantiles (Hazen's; each with the interval that resampling gives it, and the count
of failed samples beside them) and every sample's amplitude, beside the cost per sample and the
cost of one simulation run alone with the same protocol, measured in the same call.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence

import numpy as np

from jaxrotor.lines.analysis import line_amplitude, line_frequency, parse_line
from jaxrotor.model import machine as mc
from jaxrotor.model.params import ParameterError, leaf_paths, replace
from jaxrotor.runs.simulate import Protocol, channel_units, check_system, make_protocol, simulate
from jaxrotor.runs.sweeps import Case, run_batch, sample_times

QUANTILES = (0.05, 0.5, 0.95)
QUANTILE_METHOD = "hazen"  # numpy's: the (k - 1/2)/n plotting positions, unbiased for few samples
BOOTSTRAP = 400  # resamples behind each quantile's interval


def sample_leaves(vary: dict, n: int, seed: int = 0) -> dict[str, np.ndarray]:
    """``{path: (n,) values}``: Latin-hypercube samples of each range (low, high), log-uniform
    where low > 0, uniform otherwise (a fixed ``seed``: reproducible)."""
    rng = np.random.default_rng(seed)
    out = {}
    for path, (lo, hi) in vary.items():
        u = (rng.permutation(n) + rng.random(n)) / n  # one sample in each of n strata
        if lo > 0:
            out[path] = np.exp(math.log(lo) + u * (math.log(hi) - math.log(lo)))
        else:
            out[path] = lo + u * (hi - lo)
    return out


@dataclasses.dataclass
class Uncertainty:
    """The result of :func:`propagate`."""

    speed: float  # [rad/s]
    channel: str
    vary: dict  # {path: (low, high)}
    samples: dict  # {path: (n,) values}
    amplitudes: dict  # {line: (n,) amplitudes [m]}, NaN where a sample failed
    failed: list  # [(index, reason)]
    seconds_per_sample: float  # the batched runs, compilation included
    seconds_per_sample_warm: float  # the batches after the first (compiled)
    seconds_single_run: float  # one simulate() alone, same protocol, compiled
    protocol: Protocol

    def quantiles(self, seed: int = 0) -> dict:
        """``{line: {"q05", "q50", "q95", "mean", "samples", "failed", "q05_interval", ...}}``
        [m] over the samples that finished: Hazen quantiles (:data:`QUANTILE_METHOD`), the count
        of samples they rest on and of those that failed, and for each quantile the 5-95 %
        interval of its value over :data:`BOOTSTRAP` resamplings of the finished samples (how
        much another draw of as many samples would move it)."""
        out = {}
        rng = np.random.default_rng(seed)
        for line, a in self.amplitudes.items():
            ok = a[np.isfinite(a)]
            row: dict = {"samples": int(ok.size), "failed": int(a.size - ok.size)}
            if ok.size:
                q = np.quantile(ok, QUANTILES, method=QUANTILE_METHOD)
                draws = rng.choice(ok, size=(BOOTSTRAP, ok.size), replace=True)
                spread = np.quantile(draws, QUANTILES, axis=1, method=QUANTILE_METHOD)
                bands = np.quantile(spread, (0.05, 0.95), axis=1).T
            else:
                q, bands = [math.nan] * 3, [[math.nan, math.nan]] * 3
            for name, value, band in zip(("q05", "q50", "q95"), q, bands, strict=True):
                row[name] = float(value)
                row[f"{name}_interval"] = [float(band[0]), float(band[1])]
            row["mean"] = float(ok.mean()) if ok.size else math.nan
            out[line] = row
        return out


def _check_vary(system, vary: dict) -> None:
    """Each path of ``vary`` must be a float leaf of ``system`` and each range finite with
    low < high, the system valid at both ends (:func:`jaxrotor.runs.simulate.check_system`)."""
    paths = leaf_paths(system)
    for path, span in vary.items():
        if path not in paths:
            raise ParameterError(
                f"vary: {path!r} is not a float leaf; allowed: one of {', '.join(paths)}"
            )
        lo, hi = span
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ParameterError(f"vary: {path} = {lo:g}:{hi:g}; allowed: low < high, finite")
        check_system(replace(system, path, lo))
        check_system(replace(system, path, hi))


def propagate(
    system,
    speed: float,
    vary: dict,
    lines: Sequence[str],
    *,
    n_samples: int = 256,
    channel: str = "disk_y",
    bearing=None,
    seed: int = 0,
    batch_size: int = 32,
    protocol: Protocol | None = None,
    progress: Callable[[int, int, float], None] | None = None,
) -> Uncertainty:
    """Sample the leaves ``vary`` ({path: (low, high)} in their SI units) of ``system`` (a
    :class:`jaxrotor.Machine`, paths such as ``supports.2.damper.radial_clearance``; or the
    paper's :class:`~jaxrotor.SystemParams`, paths such as ``damper.radial_clearance``)
    ``n_samples`` times, simulate every sample at ``speed`` [rad/s] from its own static
    equilibrium, and measure the ``lines`` of ``channel`` (one of
    :func:`jaxrotor.runs.simulate.channel_units`).

    ``bearing``: the :class:`~jaxrotor.BearingParams` whose geometry places the lines (default:
    the machine's reference bearing, :func:`jaxrotor.model.machine.reference_bearing`).
    ``protocol``: default 0.3 s of transient and a 0.5 s record (a sample's lines are steady-state
    ones). ``progress(done, total, seconds)`` after each batch.
    """
    machine = check_system(system)
    for label in lines:
        parse_line(label)
    units = channel_units(machine)
    if channel not in units:
        raise ParameterError(f"channel = {channel!r}; allowed: {', '.join(units)}")
    if bearing is None:
        reference, _ = mc.reference_bearing(machine)
        if reference is None:
            raise ParameterError(
                "bearing = None and the machine has no ball bearing to place the lines; "
                "allowed: a BearingParams, or a machine with a ball bearing"
            )
        bearing = reference.bearing
    _check_vary(system, vary)
    if n_samples < 2:
        raise ParameterError(f"n_samples = {n_samples}; allowed: >= 2")
    proto = protocol or make_protocol(speed, transient_seconds=0.3, record_seconds=0.5)
    samples = sample_leaves(vary, n_samples, seed)
    cases = [
        Case(float(speed), {p: float(v[i]) for p, v in samples.items()}) for i in range(n_samples)
    ]
    times = sample_times(proto) + proto.transient_seconds
    amps = {label: np.full(n_samples, np.nan) for label in lines}
    freqs = {label: float(line_frequency(label, bearing, speed)) for label in lines}
    failed = []
    size = min(batch_size, n_samples)
    start = time.perf_counter()
    first_batch = None
    for b0 in range(0, n_samples, size):
        entries = run_batch(system, cases[b0 : b0 + size], proto, batch_size=size)
        for i, (_, channels, _, error) in enumerate(entries, b0):
            if error is not None:
                failed.append((i, error))
                continue
            for label in lines:
                amps[label][i] = float(line_amplitude(channels[channel], times, freqs[label]))
        if first_batch is None:
            first_batch = time.perf_counter() - start
        if progress is not None:
            progress(min(b0 + size, n_samples), n_samples, time.perf_counter() - start)
    total = time.perf_counter() - start
    rest = n_samples - size
    warm = (total - (first_batch or 0.0)) / rest if rest > 0 else total / n_samples
    simulate(system, speed, protocol=proto)  # compile the single run, then time it
    t0 = time.perf_counter()
    simulate(system, speed, protocol=proto)
    single = time.perf_counter() - t0
    return Uncertainty(
        float(speed),
        channel,
        dict(vary),
        samples,
        amps,
        failed,
        total / n_samples,
        warm,
        single,
        proto,
    )


def plot(result: Uncertainty, ax=None):
    """Each line's amplitude distribution (log-spaced histogram) with its 5/50/95 % marks."""
    from jaxrotor import plots

    lines = list(result.amplitudes)
    if ax is None:
        _, ax = plots.new_figure(figsize=(9, 1.0 + 1.1 * len(lines)))
    q = result.quantiles()
    finite = np.concatenate([a[np.isfinite(a)] for a in result.amplitudes.values()])
    finite = finite[finite > 0]
    edges = np.geomspace(finite.min() / 1.2, finite.max() * 1.2, 40) if finite.size else None
    for k, line in enumerate(lines):
        a = result.amplitudes[line]
        a = a[np.isfinite(a) & (a > 0)]
        counts, _ = np.histogram(a, bins=edges) if edges is not None else ([], None)
        if len(counts):
            height = 0.8 * np.asarray(counts) / max(np.max(counts), 1)
            assert edges is not None
            ax.bar(edges[:-1], height, width=np.diff(edges), bottom=k, align="edge", alpha=0.6)
        for key, style in (("q05", ":"), ("q50", "-"), ("q95", ":")):
            ax.plot([q[line][key]] * 2, [k, k + 0.85], "k" + style, lw=1)
    ax.set_xscale("log")
    ax.set_yticks(np.arange(len(lines)) + 0.4, lines)
    ax.set_xlabel(f"line amplitude in {result.channel} [m] (dotted: 5 and 95 %, solid: median)")
    ranges = [f"{p} {lo:g}:{hi:g}" for p, (lo, hi) in result.vary.items()]
    names = "\n".join(", ".join(ranges[i : i + 2]) for i in range(0, len(ranges), 2))
    n = len(next(iter(result.amplitudes.values())))
    ax.set_title(f"{n} samples at {result.speed:g} rad/s, log-uniform over\n{names}", fontsize=8)
    return ax


__all__ = ["QUANTILES", "Uncertainty", "plot", "propagate", "sample_leaves"]
