"""Dask distributed as the multi-machine engine of sweeps (the optional extra ``[distributed]``).

The cases of a sweep are independent tasks. :func:`cluster_sweep` gives them to a Dask scheduler
in batches (:func:`jaxrotor.runs.sweeps.run_batch` on a worker, with that worker's own JAX devices),
and hands each batch back to ``on_batch`` in this process as it finishes, so the ``jaxrotor sweep``
command writes every case file here, atomically, exactly as without a cluster, and resumes the
same way. A worker that dies mid-task loses nothing: the scheduler runs its task again on another
worker (Dask retries tasks lost with a worker), and since files are written only here, from the
one result each task returns, nothing is written twice.

Each worker needs jaxrotor installed (the same version as here) and the process set-up of
:func:`jaxrotor.runtime.setup` before its first JAX computation: :class:`JaxrotorSetup`, a worker
plugin that :func:`connect` registers, does it on every worker, including workers that join or
restart later. Running on a real cluster (``docs/distributed.md``): ``dask-ssh`` for a list of
machines, ``dask-jobqueue`` on SLURM or PBS, the Dask Kubernetes operator; start the scheduler and
workers there and pass the scheduler's address, ``jaxrotor sweep --scheduler tcp://host:8786``.
"""

from __future__ import annotations

import contextlib
import math
import os
import time
from collections.abc import Callable, Sequence
from typing import Any

from jaxrotor.errors import MissingExtra
from jaxrotor.model.choices import PROTOCOL
from jaxrotor.model.params import ParameterError
from jaxrotor.runs.sweeps import SweepProgress, plan

_READY = False  # this process has made the jaxrotor set-up (a worker)


def _require():
    try:
        import distributed
    except ImportError:  # pragma: no cover - the extra is in the test install
        raise MissingExtra(
            "a Dask scheduler needs the optional extra: pip install 'jaxrotor[distributed]'"
        ) from None
    return distributed


def worker_setup(compilation_cache: bool = True) -> None:
    """The worker's process set-up (float64, the XLA:CPU loop option, JAX's persistent
    compilation cache so that a restarted or added worker loads what another compiled); once."""
    global _READY
    if not _READY:
        from jaxrotor import runtime

        runtime.setup(compilation_cache=compilation_cache)
        _READY = True


def _plugin_class():
    distributed = _require()

    class JaxrotorSetup(distributed.WorkerPlugin):
        """Runs :func:`worker_setup` when a worker starts (or restarts)."""

        name = "jaxrotor-setup"

        def __init__(self, compilation_cache: bool = True):
            self.compilation_cache = compilation_cache

        def setup(self, worker):
            worker_setup(self.compilation_cache)

    return JaxrotorSetup


@contextlib.contextmanager
def connect(address: str, *, workers: int | None = None, compilation_cache: bool = True):
    """``with connect(address) as client``: a Dask ``Client``. ``"local"`` starts a
    ``LocalCluster`` on this machine (``workers`` processes, default one per core, one thread
    each) and shuts it down at the end; otherwise the scheduler at ``address`` (e.g.
    ``"tcp://10.0.0.5:8786"``). Registers :class:`JaxrotorSetup` on every worker."""
    distributed = _require()
    cluster = None
    if address == "local":
        n = workers or os.cpu_count() or 1
        cluster = distributed.LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,  # pyright: ignore[reportArgumentType]  (None: no dashboard)
        )
        client = distributed.Client(cluster)
    else:
        try:
            client = distributed.Client(address, timeout="10s")
        except OSError as err:
            raise ParameterError(
                f"--scheduler = {address!r}: no Dask scheduler answers there ({err})"
            ) from None
    try:
        client.register_plugin(_plugin_class()(compilation_cache))
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _task(system, cases, protocol, batch_size):
    """What a worker runs: one batch, on the worker's own devices."""
    worker_setup()
    from jaxrotor.runs.sweeps import run_batch

    return run_batch(system, cases, protocol, batch_size=batch_size)


def cluster_sweep(
    client,
    system,
    speeds: Sequence[float],
    *,
    leaves: dict | None = None,
    batch_size: int = 8,
    protocol=None,
    transient_periods=None,
    transient_seconds=None,
    record_seconds=PROTOCOL.record_seconds,
    sample_rate=PROTOCOL.sample_rate,
    dt=PROTOCOL.dt,
    progress: Callable[[SweepProgress], None] | None = None,
    on_batch: Callable | None = None,
    skip: set | None = None,
    retries: int = 3,
) -> dict[str, Any]:
    """:func:`jaxrotor.sweep` with each batch a Dask task on ``client``'s cluster; the same
    arguments and the same return value (``{case.key: (case, channels, diagnostics, error)}``).

    ``on_batch(entries, protocol)`` and ``progress`` run here, in the order the batches finish
    (``SweepProgress.workers`` and ``.in_flight`` say what the cluster is doing). A task whose
    worker died runs again elsewhere (up to ``retries`` times for other errors)."""
    distributed = _require()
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
    n_batches = math.ceil(len(cases) / batch_size) if cases else 0
    batches = [cases[b * batch_size : (b + 1) * batch_size] for b in range(n_batches)]
    # the system (a few kB) goes inside each task, not scattered: a scattered copy is data on
    # some workers, and a killed worker that held the only finished copy cancels every task that
    # needs it ("lost dependencies"); a task that carries its inputs simply runs again elsewhere
    futures = [
        client.submit(_task, system, chunk, proto, batch_size, pure=False, retries=retries)
        for chunk in batches
    ]
    out: dict[str, Any] = {}
    start, failed, done_cases = time.perf_counter(), 0, 0
    for b, future in enumerate(distributed.as_completed(futures), 1):
        entries = future.result()
        for e in entries:
            out[e[0].key] = e
        if on_batch:
            on_batch(entries, proto)
        failed += sum(e[3] is not None for e in entries)
        done_cases += len(entries)
        if progress is not None:
            progress(
                SweepProgress(
                    b,
                    n_batches,
                    done_cases,
                    len(cases),
                    failed,
                    time.perf_counter() - start,
                    workers=len(client.scheduler_info().get("workers", {})),
                    in_flight=n_batches - b,
                )
            )
    return out


__all__ = ["cluster_sweep", "connect", "worker_setup"]
