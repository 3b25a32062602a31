"""Batched sweeps: :func:`jaxrotor.simulate` over speeds and any parameter leaves, in one call.

A sweep takes what :func:`jaxrotor.simulate` takes: a :class:`jaxrotor.Machine` (the leaves are
its dotted paths, ``supports.1.defects.0.width``) or the paper's parameters (``defect.width``).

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
For several machines, :mod:`jaxrotor.runs.distributed` runs each batch (:func:`run_batch`) as a Dask
task on a worker's own devices (docs/distributed.md).

All cases of one sweep share one protocol: the transient in seconds (``transient_periods`` is
converted at the slowest speed, so every case gets at least that many periods) and the record.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
import queue
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxrotor import runtime
from jaxrotor.errors import CallError
from jaxrotor.model import machine as mc
from jaxrotor.model.bearing import MAX_PHYSICAL_BALL_LOAD
from jaxrotor.model.choices import PROTOCOL
from jaxrotor.model.params import ParameterError, SystemParams, replace
from jaxrotor.runs.simulate import Protocol, _run_platform, check_system, make_protocol, simulate


@dataclasses.dataclass
class Case:
    """One operating point: speed [rad/s] and the leaf values that differ from the base system."""

    speed: float
    leaves: dict

    @property
    def key(self) -> str:
        """``speed-100_defect.width-0.001``: the speed and each leaf (sorted by path), 6 digits."""
        parts = [f"speed-{self.speed:.6g}"] + [
            f"{k}-{v:.6g}" for k, v in sorted(self.leaves.items())
        ]
        return "_".join(parts)


def make_cases(speeds: Sequence[float], leaves: dict[str, Sequence[float]]) -> list[Case]:
    names = list(leaves)
    combos = itertools.product(*(leaves[n] for n in names)) if names else [()]
    return [
        Case(float(w), {n: float(v) for n, v in zip(names, combo, strict=True)})
        for combo in combos
        for w in speeds
    ]


def sweep_protocol(
    speeds,
    *,
    transient_periods=None,
    transient_seconds=None,
    record_seconds=PROTOCOL.record_seconds,
    sample_rate=PROTOCOL.sample_rate,
    dt=PROTOCOL.dt,
) -> Protocol:
    if transient_seconds is None:
        periods = PROTOCOL.transient_periods if transient_periods is None else transient_periods
        transient_seconds = periods * 2 * math.pi / min(float(s) for s in speeds)
    return make_protocol(
        min(float(s) for s in speeds),
        dt=dt,
        transient_seconds=transient_seconds,
        record_seconds=record_seconds,
        sample_rate=sample_rate,
    )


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


def _local_batch(system, speeds, values, names: tuple, protocol: Protocol, lanes: int | None):
    """The cases of one device: ``lanes`` at a time under vmap, the groups one after another."""

    def one(case):
        speed, vals = case
        q = system
        for i, name in enumerate(names):
            q = replace(q, name, vals[i])
        res = simulate(q, speed, protocol=protocol)
        return res.channels, res.diagnostics

    n = speeds.shape[0]
    if lanes is None or lanes >= n:
        return jax.vmap(one)((speeds, values))
    return jax.lax.map(one, (speeds, values), batch_size=lanes if lanes > 1 else None)


def _batched(system, speeds, values, names: tuple, protocol: Protocol, lanes: int | None, mesh):
    local = functools.partial(_local_batch, system, names=names, protocol=protocol, lanes=lanes)
    if mesh is None:
        return local(speeds, values)
    from jax.sharding import PartitionSpec

    spec = PartitionSpec("batch")
    # no collectives inside: each device runs its own cases (check_vma off for the inner scans)
    return jax.shard_map(local, mesh=mesh, in_specs=(spec, spec), out_specs=spec, check_vma=False)(
        speeds, values
    )


_batched = jax.jit(_batched, static_argnames=("names", "protocol", "lanes", "mesh"))


class SweepProgress(NamedTuple):
    """What a ``progress`` callback of :func:`sweep` receives after each batch."""

    batch: int  # batches done
    n_batches: int
    cases_done: int  # cases of this call done so far
    cases_total: int  # cases this call runs (skipped ones excluded)
    failed: int  # cases done so far whose run left the model's domain
    elapsed_s: float  # wall time since the call [s]
    workers: int | None = None  # on a cluster (jaxrotor.runs.distributed): the workers connected
    in_flight: int | None = None  # on a cluster: batches submitted and not yet back


def plan(
    system,
    speeds: Sequence[float],
    leaves: dict | None,
    skip: set | None,
    progress,
    *,
    protocol: Protocol | None = None,
    **protocol_kw,
) -> tuple[list[Case], Protocol]:
    """Check a sweep's inputs and derive its cases (the ones in ``skip`` left out) and protocol:
    what :func:`sweep` and :func:`jaxrotor.runs.distributed.cluster_sweep` share.

    Every leaf value is validated where it is set (:func:`jaxrotor.runs.simulate.check_system`), and
    on a machine the step is checked against RK4's stability at the fastest speed for the base
    system and each leaf value (:func:`jaxrotor.model.machine.check_step`; the run itself is traced
    and cannot check it)."""
    leaves = dict(leaves or {})
    if progress is not None and not callable(progress):
        raise CallError(f"progress = {progress!r}; allowed: None or a callable")
    proto = protocol or sweep_protocol(speeds, **protocol_kw)
    fastest = max(float(s) for s in speeds)
    variants = [system] + [replace(system, n, float(v)) for n in leaves for v in leaves[n]]
    for variant in variants:
        machine = check_system(variant)
        if not isinstance(system, SystemParams):
            mc.check_step(machine, fastest, proto.dt)
    cases = [c for c in make_cases(speeds, leaves) if not (skip and c.key in skip)]
    return cases, proto


def sweep(
    system,
    speeds: Sequence[float],
    *,
    leaves: dict | None = None,
    batch_size: int = 8,
    devices=None,
    lanes: int | str | None = "auto",
    protocol: Protocol | None = None,
    transient_periods=None,
    transient_seconds=None,
    record_seconds=PROTOCOL.record_seconds,
    sample_rate=PROTOCOL.sample_rate,
    dt=PROTOCOL.dt,
    progress: Callable[[SweepProgress], None] | None = None,
    on_batch: Callable | None = None,
    skip: set | None = None,
):
    """Simulate every case of ``system`` (a :class:`jaxrotor.Machine` or the paper's
    :class:`~jaxrotor.SystemParams`); returns ``{case.key: (case, channels, diagnostics, error)}``.

    ``leaves={"supports.1.defects.0.width": [...]}`` (a machine) or ``{"defect.width": [...]}``
    (the paper's parameters) sweeps any float leaf (dotted paths of :func:`jaxrotor.leaf_paths`).
    ``on_batch(entries, protocol)`` is called as each batch finishes
    (e.g. to save it); ``skip`` holds keys already done; ``progress`` (None: silent) receives a
    :class:`SweepProgress` after each batch. A case whose run left the model's domain (a
    non-finite state, a journal at its clearance, a ball load past the raceway's capacity:
    :func:`case_error`) comes back with ``error`` set and ``channels=None``; the others are
    unaffected.
    ``batch_size`` cases run per call, split over ``devices`` (default: all local devices);
    ``lanes``: how many of a device's cases share one vmapped kernel ("auto":
    :func:`default_lanes`; None: all of them).
    """
    cases, proto = plan(
        system,
        speeds,
        leaves,
        skip,
        progress,
        protocol=protocol,
        transient_periods=transient_periods,
        transient_seconds=transient_seconds,
        record_seconds=record_seconds,
        sample_rate=sample_rate,
        dt=dt,
    )
    names = tuple(dict(leaves or {}))
    devices = list(devices) if devices is not None else jax.local_devices()
    batch_size = int(math.ceil(batch_size / len(devices)) * len(devices))
    if lanes == "auto":
        lanes = default_lanes(devices)
    if lanes is not None and (not isinstance(lanes, int) or lanes < 1):
        raise ParameterError(f"lanes must be a positive integer, None or 'auto', got {lanes!r}")
    mesh = _mesh(devices) if len(devices) > 1 else None
    sharding = _batch_sharding(mesh) if mesh is not None else None
    out, start, failed = {}, time.perf_counter(), 0
    n_batches = math.ceil(len(cases) / batch_size) if cases else 0
    steps = proto.transient_steps + proto.n_samples * proto.steps_per_sample
    runtime.warn_if_slow_loops(steps * len(cases), _run_platform())
    for b in range(n_batches):
        chunk = cases[b * batch_size : (b + 1) * batch_size]
        entries = _run_batch(system, chunk, names, proto, batch_size, lanes, mesh, sharding)
        for e in entries:
            out[e[0].key] = e
        if on_batch:
            on_batch(entries, proto)
        failed += sum(e[3] is not None for e in entries)
        if progress is not None:
            progress(
                SweepProgress(
                    b + 1,
                    n_batches,
                    min((b + 1) * batch_size, len(cases)),
                    len(cases),
                    failed,
                    time.perf_counter() - start,
                )
            )
    return out


def wait_ready(tree, poll_seconds: float = 0.05):
    """``tree`` once every array in it is computed, polled every ``poll_seconds`` from Python.

    Not ``jax.block_until_ready``: that waits inside XLA, where Python's signal handlers cannot
    run, so Ctrl-C or SIGTERM took effect only when the batch had finished (minutes), and then
    threw it away. Here the interrupt is raised within ``poll_seconds``."""
    leaves = [x for x in jax.tree_util.tree_leaves(tree) if hasattr(x, "is_ready")]
    while not all(x.is_ready() for x in leaves):
        time.sleep(poll_seconds)
    return tree


def case_error(diagnostics: dict, i: int) -> str | None:
    """Why case ``i`` of a batch left the model's domain (its ``diagnostics`` of
    :func:`jaxrotor.simulate`, batched), or None: a non-finite state, a journal at its
    clearance, or a ball load past the raceway's static capacity."""
    if not diagnostics["finite"][i]:
        return "non-finite state (diverged): try a smaller dt"
    eps = float(diagnostics["max_eccentricity_ratio"][i])
    if eps >= 1.0:
        return f"a journal reached its damper's clearance (eps = {eps:.3f})"
    load = float(diagnostics["max_ball_load"][i])
    if not load < MAX_PHYSICAL_BALL_LOAD:
        return (
            f"a ball load of {load:.3g} N, past the raceway's static capacity "
            f"({MAX_PHYSICAL_BALL_LOAD:.3g} N): the run left the contact law's domain"
        )
    return None


def _run_batch(system, chunk, names, proto, batch_size, lanes, mesh, sharding) -> list:
    """Run ``chunk`` (at most ``batch_size`` cases, padded by repeating the last one, so that one
    compilation serves every batch); returns ``[(case, channels, diagnostics, error)]``."""
    padded = chunk + [chunk[-1]] * (batch_size - len(chunk))
    w = np.array([c.speed for c in padded])
    v = np.array([[c.leaves[n] for n in names] for c in padded]).reshape(batch_size, len(names))
    w, v = jnp.asarray(w), jnp.asarray(v)
    if sharding is not None:
        w, v = jax.device_put(w, sharding), jax.device_put(v, sharding)
    channels, diag = wait_ready(_batched(system, w, v, names, proto, lanes, mesh))
    channels = {k: np.asarray(x) for k, x in channels.items()}
    diag = {k: np.asarray(x) for k, x in diag.items()}
    entries = []
    for i, case in enumerate(chunk):
        error = case_error(diag, i)
        entries.append(
            (
                case,
                {k: x[i] for k, x in channels.items()} if error is None else None,
                {k: float(x[i]) for k, x in diag.items()},
                error,
            )
        )
    return entries


def run_batch(
    system,
    cases: Sequence[Case],
    protocol: Protocol,
    *,
    batch_size: int | None = None,
    devices=None,
    lanes: int | str | None = "auto",
) -> list:
    """One batch of :func:`sweep` on this process's ``devices``: the ``cases`` (their leaves
    must all name the same paths), padded to ``batch_size`` (default: their number) so that
    batches of one size share one compilation. Returns ``[(case, channels, diagnostics,
    error)]`` as :func:`sweep`'s values. The task a cluster worker runs
    (:mod:`jaxrotor.runs.distributed`)."""
    cases = list(cases)
    if not cases:
        return []
    names = tuple(cases[0].leaves)
    devices = list(devices) if devices is not None else jax.local_devices()
    size = len(cases) if batch_size is None else batch_size
    size = int(math.ceil(size / len(devices)) * len(devices))
    chosen = default_lanes(devices) if lanes == "auto" else lanes
    if chosen is not None and (not isinstance(chosen, int) or chosen < 1):
        raise ParameterError(f"lanes must be a positive integer, None or 'auto', got {lanes!r}")
    mesh = _mesh(devices) if len(devices) > 1 else None
    sharding = _batch_sharding(mesh) if mesh is not None else None
    return _run_batch(system, cases, names, protocol, size, chosen, mesh, sharding)


def sample_times(protocol: Protocol):
    """Record times [s since the end of the transient] of every sweep result."""
    return protocol.steps_per_sample * protocol.dt * (1 + np.arange(protocol.n_samples))


# ----------------------------------------------------------------------------- one case per device


class DevicePool:
    """Threads that run calls each under ``jax.default_device`` of a free device, as many at once
    as there are devices (XLA releases the GIL while it computes, so Python work in the caller's
    thread, such as drawing a figure, goes on meanwhile)."""

    def __init__(self, devices):
        self.devices = list(devices)
        self._free: queue.SimpleQueue = queue.SimpleQueue()
        for d in self.devices:
            self._free.put(d)
        self._pool = ThreadPoolExecutor(max_workers=max(len(self.devices), 1))

    def _on_free_device(self, fn):
        device = self._free.get()
        try:
            with jax.default_device(device):
                return fn()
        finally:
            self._free.put(device)

    def submit(self, fn: Callable[[], Any]) -> Future:
        return self._pool.submit(self._on_free_device, fn)

    def shutdown(self, cancel: bool = False) -> None:
        """Stop the threads after the running calls (``cancel``: drop those not yet begun)."""
        self._pool.shutdown(wait=True, cancel_futures=cancel)


def parallel_map(fn, items, devices):
    """[fn(item) for item in items], each call run under ``jax.default_device`` of a free device,
    as many at once as there are devices (XLA releases the GIL while it computes)."""
    items = list(items)
    if len(devices) <= 1 or len(items) <= 1:
        return [fn(item) for item in items]
    pool = DevicePool(devices)
    try:
        futures = [pool.submit(functools.partial(fn, item)) for item in items]
        return [f.result() for f in futures]
    finally:
        pool.shutdown()
