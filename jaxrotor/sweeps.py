"""Batched sweeps: :func:`jaxrotor.simulate` over speeds and any parameter leaves, in one call.

Cases are the Cartesian product of the speeds and the leaf values. They run in batches of a fixed
size (the last one padded by repeating its final case), so one compilation serves every batch and
every later call with the same shapes; memory is bounded by the batch size. With several local
devices the batch axis is sharded over all of them (``jax.shard_map`` over a ``Mesh``), so the
same call uses every GPU of a machine, or both cores of a CPU run with
``XLA_FLAGS=--xla_force_host_platform_device_count=2``. On each device the trajectories of its
share run ``lanes`` at a time under ``vmap`` (``lax.map`` with ``batch_size``): all at once on a
GPU; one after another on a CPU, where XLA:CPU compiles the single-trajectory loop into one kernel
that runs faster per trajectory than the vmapped one (1.9–2.4 against 2.5–4.5 µs per
trajectory-step for batches of 1–128 on one device, two runs of ``benchmarks/run.py``).
For several machines, call ``jax.distributed.initialize()`` on each before jaxrotor and give each
process its share of the cases (``cases[process_index::process_count]``); the results are keyed,
so they merge.

All cases of one sweep share one protocol: the transient in seconds (``transient_periods`` is
converted at the slowest speed, so every case gets at least that many periods) and the record.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
import sys
import time
from typing import Callable, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from .params import SystemParams, replace, validate
from .simulate import Protocol, make_protocol, simulate

TRACES = {"count": 0}  # incremented each time the batched kernel is traced (tests: no recompiles)


@dataclasses.dataclass
class Case:
    """One operating point: speed [rad/s] and the leaf values that differ from the base params."""

    speed: float
    leaves: dict

    @property
    def key(self) -> str:
        parts = [f"speed-{self.speed:.6g}"] + [f"{k}-{v:.6g}" for k, v in sorted(self.leaves.items())]
        return "_".join(parts)


def make_cases(speeds: Sequence[float], leaves: dict[str, Sequence[float]]) -> list[Case]:
    names = list(leaves)
    combos = itertools.product(*(leaves[n] for n in names)) if names else [()]
    return [Case(float(w), {n: float(v) for n, v in zip(names, combo)})
            for combo in combos for w in speeds]


def sweep_protocol(speeds, *, transient_periods=None, transient_seconds=None, record_seconds=0.5,
                   sample_rate=10_000.0, dt=1e-5) -> Protocol:
    if transient_seconds is None:
        periods = 500 if transient_periods is None else transient_periods
        transient_seconds = periods * 2 * math.pi / min(float(s) for s in speeds)
    return make_protocol(min(float(s) for s in speeds), dt=dt, transient_seconds=transient_seconds,
                         record_seconds=record_seconds, sample_rate=sample_rate)


def _mesh(devices):
    from jax.sharding import Mesh

    return Mesh(np.array(devices), ("batch",))


def _batch_sharding(mesh):
    from jax.sharding import NamedSharding, PartitionSpec

    return NamedSharding(mesh, PartitionSpec("batch"))


def default_lanes(devices) -> int | None:
    """Trajectories vectorized together per device: 1 on a CPU (faster, see the module
    docstring), None (the whole share at once) elsewhere."""
    return 1 if all(d.platform == "cpu" for d in devices) else None


def _local_batch(params: SystemParams, speeds, values, names: tuple, protocol: Protocol,
                 lanes: int | None):
    """The cases of one device: ``lanes`` at a time under vmap, the groups one after another."""

    def one(case):
        speed, vals = case
        q = params
        for i, name in enumerate(names):
            q = replace(q, name, vals[i])
        res = simulate(q, speed, protocol=protocol)
        return res.channels, res.diagnostics

    n = speeds.shape[0]
    if lanes is None or lanes >= n:
        return jax.vmap(one)((speeds, values))
    return jax.lax.map(one, (speeds, values), batch_size=lanes if lanes > 1 else None)


def _batched(params: SystemParams, speeds, values, names: tuple, protocol: Protocol,
             lanes: int | None, mesh):
    TRACES["count"] += 1  # Python runs only while tracing
    local = functools.partial(_local_batch, params, names=names, protocol=protocol, lanes=lanes)
    if mesh is None:
        return local(speeds, values)
    from jax.sharding import PartitionSpec

    spec = PartitionSpec("batch")
    # no collectives inside: each device runs its own cases (check_vma off for the inner scans)
    return jax.shard_map(local, mesh=mesh, in_specs=(spec, spec), out_specs=spec,
                         check_vma=False)(speeds, values)


_batched = jax.jit(_batched, static_argnames=("names", "protocol", "lanes", "mesh"))


def sweep(params: SystemParams, speeds: Sequence[float], *, leaves: dict | None = None,
          batch_size: int = 8, devices=None, lanes: int | None | str = "auto",
          protocol: Protocol | None = None,
          transient_periods=None, transient_seconds=None, record_seconds=0.5,
          sample_rate=10_000.0, dt=1e-5, progress=True,
          on_batch: Callable | None = None, skip: set | None = None, **leaf_values):
    """Simulate every case; returns ``{case.key: (case, channels, diagnostics, error)}``.

    ``leaves={"defect.width": [...]}`` or keyword ``defect__width=[...]`` sweep any float leaf.
    ``on_batch(list_of_entries)`` is called as each batch finishes (e.g. to save it);
    ``skip`` holds keys already done. A case whose run left the model's domain (non-finite,
    eps >= 1) comes back with ``error`` set and ``channels=None``; the others are unaffected.
    ``batch_size`` cases run per call, split over ``devices`` (default: all local devices);
    ``lanes``: how many of a device's cases share one vmapped kernel ("auto":
    :func:`default_lanes`; None: all of them).
    """
    leaves = dict(leaves or {})
    leaves.update({k.replace("__", "."): v for k, v in leaf_values.items()})
    validate(params)
    for name in leaves:
        for v in leaves[name]:
            validate(replace(params, name, float(v)))
    cases = [c for c in make_cases(speeds, leaves) if not (skip and c.key in skip)]
    proto = protocol or sweep_protocol(speeds, transient_periods=transient_periods,
                                       transient_seconds=transient_seconds,
                                       record_seconds=record_seconds, sample_rate=sample_rate, dt=dt)
    devices = list(devices) if devices is not None else jax.local_devices()
    batch_size = int(math.ceil(batch_size / len(devices)) * len(devices))
    names = tuple(leaves)
    if lanes == "auto":
        lanes = default_lanes(devices)
    if lanes is not None and (not isinstance(lanes, int) or lanes < 1):
        raise ValueError(f"lanes must be a positive integer, None or 'auto', got {lanes!r}")
    mesh = _mesh(devices) if len(devices) > 1 else None
    sharding = _batch_sharding(mesh) if mesh is not None else None
    out, start = {}, time.perf_counter()
    n_batches = math.ceil(len(cases) / batch_size) if cases else 0
    for b in range(n_batches):
        chunk = cases[b * batch_size:(b + 1) * batch_size]
        padded = chunk + [chunk[-1]] * (batch_size - len(chunk))
        w = np.array([c.speed for c in padded])
        v = np.array([[c.leaves[n] for n in names] for c in padded]).reshape(batch_size, len(names))
        w, v = jnp.asarray(w), jnp.asarray(v)
        if sharding is not None:
            w, v = jax.device_put(w, sharding), jax.device_put(v, sharding)
        channels, diag = jax.block_until_ready(_batched(params, w, v, names, proto, lanes, mesh))
        channels = {k: np.asarray(x) for k, x in channels.items()}
        diag = {k: np.asarray(x) for k, x in diag.items()}
        entries = []
        for i, case in enumerate(chunk):
            ok = bool(diag["finite"][i]) and float(diag["max_eccentricity_ratio"][i]) < 1.0
            error = None if ok else (
                "non-finite state (diverged): try a smaller dt" if not diag["finite"][i]
                else f"journal reached the damper clearance (eps = {diag['max_eccentricity_ratio'][i]:.3f})")
            entries.append((case, {k: x[i] for k, x in channels.items()} if ok else None,
                            {k: float(x[i]) for k, x in diag.items()}, error))
        for e in entries:
            out[e[0].key] = e
        if on_batch:
            on_batch(entries, proto)
        if progress:
            el = time.perf_counter() - start
            print(f"jaxrotor sweep: batch {b + 1}/{n_batches} ({len(chunk)} cases, "
                  f"{sum(e[3] is not None for e in entries)} failed), {el:.1f} s elapsed, "
                  f"~{el / (b + 1) * (n_batches - b - 1):.0f} s left", file=sys.stderr, flush=True)
    return out


def sample_times(protocol: Protocol):
    """Record times [s since the end of the transient] of every sweep result."""
    return protocol.steps_per_sample * protocol.dt * (1 + np.arange(protocol.n_samples))
