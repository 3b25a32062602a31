"""The study's cases: their protocol, running them concurrently, and a cache."""

from __future__ import annotations

import functools
import time
from collections.abc import Callable, Iterable
from concurrent.futures import Future
from typing import Any, NamedTuple

import jax
import numpy as np

from jaxrotor.lines import analysis, lattice
from jaxrotor.model.params import paper_parameters
from jaxrotor.runs.simulate import SimulationResult, simulate
from jaxrotor.runs.sweeps import DevicePool, parallel_map  # noqa: F401  (the study's, re-exported)

CHANNEL = "disk_y"  # the paper's "rotor response": the disk's vertical displacement [m]


class Case(NamedTuple):
    """One run of the study: damper layout, shaft speed [rad/s], defect width [m]."""

    location: str
    speed: float
    width: float


class Run(NamedTuple):
    """A finished case: the result, the amplitude spectrum of :data:`CHANNEL` [Hz, m], its 30
    largest labelled peaks and the lattice fit that measured them (with the study's lines)."""

    result: SimulationResult
    freqs: np.ndarray
    amps: np.ndarray
    peaks: list = []  # noqa: RUF012  (analysis.Peak, largest first; a NamedTuple default)
    fit: Any = None  # jaxrotor.lines.lattice.LineFit


class Task(NamedTuple):
    """A computation other than a case (e.g. Fig. 6's run-up), scheduled with the cases."""

    name: str
    rk4_steps: float  # its cost, to start the longest first
    run: Callable[[], Any]


# the sensitivity section's runs, (transient, shortest record) [s], by ``quick``
SENSITIVITY_PROTOCOL = {False: (0.2, 0.5), True: (0.1, 0.25)}
# lines the figures read by name, fitted in every case whatever the orders the data chose
STUDY_LINES = (
    "f", "f_i", "2f_i", "3f_i", "4f_i", "f_i+f", "f_i+2f", "2f_i+f", "2f_i-f", "2f_i+2f",
    "2f_i-2f", "3f_i+f", "4f_i+f", "Nf_cage", "2Nf_cage", "3Nf_cage",
)  # fmt: skip


@functools.cache
def layout_system(location: str, speed: float):
    """(LinearSystem, Modes) of the study's machine (default parameters, ``location`` damper)
    linearised at ``speed`` [rad/s]: the healthy system, so one per layout and speed."""
    from jaxrotor.linear import modal

    return modal.system_modes(paper_parameters(sfd_location=location), float(speed))


@functools.cache
def case_transient(case: Case, rule: str = "settled") -> float:
    """The transient [s] of a case: settled (jaxrotor.linear.settling, from the healthy layout's
    modes, which the defect width does not change) or the paper's 500 periods."""
    from jaxrotor.linear import settling

    speed = float(case.speed)
    if rule != "settled":
        return settling.transient(paper_parameters(), speed, rule).seconds
    _, found = layout_system(case.location, speed)
    return settling.settled_after(settling.decay_rate_of(found, speed), speed).seconds


def case_protocol(quick: bool, case: Case, rule: str = "settled") -> dict:
    """The study's protocol of a case (see :class:`Runner`)."""
    return {
        "transient_seconds": case_transient(case, rule),
        "record_seconds": case_record(quick, case, rule),
    }


def case_record(quick: bool, case: Case, rule: str = "settled") -> float:
    """The record [s] of a case: at least the lattice-resolving record with the settled
    transient (1 s with the paper's, 0.25 s in the quick study), in whole shaft periods with f_i
    within 0.05 bin of a bin."""
    from jaxrotor.lines.lattice import resolving_record

    bearing = paper_parameters().bearing
    least = 0.25 if quick else 1.0
    if rule == "settled" and not quick:
        least = resolving_record(bearing, case.speed)
    return analysis.bin_aligned_record(case.speed, bearing, least)[0]


def simulate_case(case: Case, quick: bool, rule: str = "settled") -> Run:
    """Run one case of the study (here or as a task on a Dask worker), and measure its lines."""
    params = paper_parameters(sfd_location=case.location, defect_width=case.width)
    res = simulate(params, case.speed, **case_protocol(quick, case, rule))
    x = np.asarray(res.channels[CHANNEL])
    freqs, amps = analysis.amplitude_spectrum(x, res.sample_rate)
    peaks, fit = lattice.fitted_peaks(
        x,
        np.asarray(res.absolute_time),
        res.sample_rate,
        params.bearing,
        case.speed,
        count=30,
        extra=STUDY_LINES,
    )
    return Run(res, np.asarray(freqs), np.asarray(amps), peaks, fit)


def _cluster_case(case: Case, quick: bool, rule: str = "settled") -> Run:
    from jaxrotor.runs.distributed import worker_setup

    worker_setup()
    return simulate_case(case, quick, rule)


def run_lanes(devices) -> list:
    """The device of each of the runner's threads, one thread per device: on a CPU every thread
    uses the first device. XLA:CPU runs two threads' programs on one device at once all the
    same (two runs of 420 000 steps in 1.01 s against 0.91 s for one, measured), and one device
    traces and compiles each program once, not once per device (46 compilations in the study
    against 74). Accelerators keep a thread each."""
    devices = list(devices)
    if devices and all(d.platform == "cpu" for d in devices):
        return [devices[0]] * len(devices)
    return devices


class Runner:
    """Runs and caches the study's cases; :meth:`start` begins a plan of them and of other tasks
    on threads, one per device (``jaxrotor reproduce`` gives the CPU one device per core; on a
    CPU the threads share the first device, :func:`run_lanes`), in the order given, and returns
    at once; :meth:`run` and :meth:`task` wait for what they read. :meth:`prefetch` starts a
    plan, longest first, and waits for all of it.

    Each case starts from the static equilibrium; its transient is ``transient`` ('settled',
    :mod:`jaxrotor.linear.settling`, or 'paper': 500 shaft periods); its record resolves the
    defect's lattice with the settled transient (:func:`jaxrotor.lines.lattice.resolving_record`,
    90 shaft periods) and is 1 s with the paper's (``quick``: 0.25 s, structure, not physics), in
    whole shaft periods with f_i within 0.05 bin of a bin. Each case runs alone on its thread:
    batching same-speed cases with ``vmap`` lowered the cost per trajectory on an idle core (3.5
    against 4.4 us per step for 3) but made the whole study slower with both cores busy (4 min
    49 s against 4 min 18 s, measured).
    """

    def __init__(
        self,
        quick: bool,
        log: Callable[[str], None],
        devices=None,
        client=None,
        transient: str = "settled",
    ):
        self.quick, self.log, self.start_time = quick, log, time.perf_counter()
        self.transient = transient
        self.client = client  # a Dask client: the cases run as tasks on its workers
        self.runs: dict[Case, Run] = {}
        self.tasks: dict[str, Any] = {}
        self._pending: dict[Any, Future] = {}  # started, not yet read: Case or task name
        # the device of each thread
        self.lanes = run_lanes(jax.local_devices() if devices is None else devices)
        self._pool: DevicePool | None = None
        self.outside_plan: list[Case] = []  # cases a figure read that the plan did not list

    def protocol(self, case: Case) -> dict:
        return case_protocol(self.quick, case, self.transient)

    def rk4_steps(self, case: Case) -> float:
        """The case's cost for the order of the plan: its record's steps and, with the paper's
        rule, its 500-period transient. A settled transient (0.09-0.2 s against records of
        2.5-13 s here) is left out: it needs a linearisation, and the plan starts without one."""
        transient = 0.0 if self.transient == "settled" else case_transient(case, self.transient)
        return (transient + case_record(self.quick, case, self.transient)) / 1e-5

    def _simulate(self, case: Case) -> Run:
        t0 = time.perf_counter()
        run = simulate_case(case, self.quick, self.transient)
        self._logged(case, f"{time.perf_counter() - t0:.1f} s")
        return run

    def _logged(self, case: Case, note: str) -> None:
        self.log(
            f"[{self.elapsed:7.1f} s] SFD {case.location:4s} "
            f"{case.speed:6.1f} rad/s  L = {case.width * 1e3:.2f} mm  ({note})"
        )

    def start(self, cases: Iterable[Case], tasks: Iterable[Task] = ()) -> None:
        """Begin the ``cases`` not yet cached or started, then the ``tasks``, in that order, on
        the devices' threads; returns at once (with a Dask client: runs the cases there and
        returns when they are done)."""
        tasks = list(tasks)
        todo = [
            c
            for c in dict.fromkeys(Case(*c) for c in cases)
            if c not in self.runs and c not in self._pending
        ]
        if self.client is not None and todo:
            self._prefetch_on_cluster(todo, tasks)
            return
        if self._pool is None:
            self._pool = DevicePool(self.lanes)
        for c in todo:
            self._pending[c] = self._pool.submit(functools.partial(self._simulate, c))
        for t in tasks:
            if t.name not in self.tasks and t.name not in self._pending:
                self._pending[t.name] = self._pool.submit(t.run)

    def prefetch(self, cases: Iterable[Case], tasks: Iterable[Task] = ()) -> None:
        """Run the ``cases`` not yet cached and the ``tasks``, spread over the threads, longest
        first, and wait for them."""
        cases = sorted(dict.fromkeys(Case(*c) for c in cases), key=lambda c: -self.rk4_steps(c))
        self.start(cases, sorted(tasks, key=lambda t: -t.rk4_steps))
        self.wait()

    def wait(self) -> None:
        """Wait for everything started."""
        for key in list(self._pending):
            self._collect(key)

    def _collect(self, key):
        value = self._pending.pop(key).result()
        if isinstance(key, Case):
            self.runs[key] = value
        else:
            self.tasks[key] = value
        return value

    def task(self, name: str):
        """The result of the task ``name`` (waiting for it if it runs)."""
        return self._collect(name) if name in self._pending else self.tasks[name]

    def close(self, cancel: bool = False) -> None:
        """Stop the threads: after everything started, or (``cancel``, on an error or an
        interrupt) after the calls already running."""
        if self._pool is not None:
            self._pool.shutdown(cancel)
            self._pool = None
        if cancel:
            self._pending.clear()
        self.wait()

    def _prefetch_on_cluster(self, todo: list[Case], tasks: Iterable[Task]) -> None:
        """The cases as Dask tasks (longest first), the other computations here meanwhile."""
        import distributed

        order = sorted(todo, key=lambda c: -self.rk4_steps(c))
        client: Any = self.client
        futures = {
            client.submit(_cluster_case, c, self.quick, self.transient, pure=False, retries=3): c
            for c in order
        }
        for t in tasks:
            if t.name not in self.tasks:
                self.tasks[t.name] = t.run()
        for future in distributed.as_completed(list(futures)):
            case = futures[future]
            self.runs[case] = future.result()
            self._logged(case, "on the cluster")

    def run(self, location: str = "none", speed: float = 100.0, width: float = 1e-3) -> Run:
        """The run of a case: cached, waited for if started, or simulated now (and counted
        outside the plan)."""
        case = Case(location, float(speed), float(width))
        if case in self._pending:
            return self._collect(case)
        if case not in self.runs:
            self.outside_plan.append(case)
            self.runs[case] = self._simulate(case)
        return self.runs[case]

    @property
    def elapsed(self) -> float:
        return time.perf_counter() - self.start_time
