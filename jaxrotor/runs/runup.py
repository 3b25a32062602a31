"""Run-ups and coast-downs: the speed as a function of time, and order tracking.

The speed follows a piecewise-linear profile omega(t) through knots (a linear ramp is two knots).
The shaft angle is its integral, phi(t) = int omega (exact on each piece: phi_k + omega_k tau +
alpha_k tau^2 / 2), and the cage and the defect follow phi; the unbalance force is
m_r e (omega^2 (cos phi, sin phi) + alpha (sin phi, -cos phi)), with the m_r e omega_dot term.

The run is integrated in chunks (RK4, fixed dt, one compilation for every chunk); each chunk is a
:class:`jaxrotor.model.machine.MachineModel` whose clock starts at the chunk's start with the angle
and speed reached there. Simplification (docs/model.md §8): the speed-dependent contact constants
(EHL film and centrifugal ball load, Eqs. 5–10) are those at each chunk's mid speed, so they
change in steps of (chunk duration x alpha); the angles, the speed and the unbalance force are
exact at every step.

:func:`order_map` resamples a channel to the shaft angle (computed order tracking) and gives
spectra over orders in windows of whole revolutions; :func:`synchronous` is its 1x amplitude and
phase against speed.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from typing import Any, NamedTuple

import jax.numpy as jnp
import numpy as np

from jaxrotor.errors import CallError
from jaxrotor.model import machine as mc
from jaxrotor.model.params import ParameterError, SystemParams
from jaxrotor.runs.simulate import (
    SimulationProgress,
    _build_model_jit,
    _check_chunk,
    _first,
    _observe_jit,
    _physical_jit,
    _restrict_jit,
    _run_chunk,
    check_resolution,
    check_system,
    make_protocol,
    start_state,
)


class SpeedProfile(NamedTuple):
    """Piecewise-linear speed through ``times`` [s] (increasing, from 0) and ``speeds`` [rad/s]."""

    times: np.ndarray
    speeds: np.ndarray

    @classmethod
    def ramp(cls, start: float, stop: float, seconds: float) -> SpeedProfile:
        """A linear run-up (start < stop) or coast-down (start > stop) over ``seconds``."""
        return cls(np.array([0.0, float(seconds)]), np.array([float(start), float(stop)]))

    def check(self, law: str) -> SpeedProfile:
        t, w = np.asarray(self.times, float), np.asarray(self.speeds, float)
        if t.ndim != 1 or t.shape != w.shape or len(t) < 2:
            raise ParameterError("profile: times and speeds must be 1-D of the same length >= 2")
        if t[0] != 0 or np.any(np.diff(t) <= 0) or not np.all(np.isfinite(t)):
            raise ParameterError(f"profile.times = {t.tolist()}; allowed: increasing from 0 s")
        lowest = 0.0 if law == "hertz" else 1e-9
        if not np.all(np.isfinite(w)) or np.any(w < lowest):
            raise ParameterError(
                f"profile.speeds = {w.tolist()} rad/s; allowed: finite, > 0 (>= 0 with the dry "
                "contact law 'hertz': the EHL film needs entrainment)"
            )
        return SpeedProfile(t, w)

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def speed(self, t):
        """omega(t) [rad/s]."""
        return np.interp(t, self.times, self.speeds)

    def angle(self, t):
        """phi(t) = int_0^t omega [rad] (exact for the linear pieces)."""
        t = np.asarray(t, float)
        knots = np.concatenate(
            [[0.0], np.cumsum(0.5 * (self.speeds[1:] + self.speeds[:-1]) * np.diff(self.times))]
        )
        j = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2)
        tau = t - self.times[j]
        slope = np.diff(self.speeds)[j] / np.diff(self.times)[j]
        return knots[j] + self.speeds[j] * tau + 0.5 * slope * tau**2


class RunupResult(NamedTuple):
    """A run-up: ``time`` [s] (n,), ``speed`` [rad/s] (n,), ``shaft_angle`` [rad] (n,),
    ``channels`` {name: (n,)} (:class:`jaxrotor.SimulationResult`'s: coordinates, velocities,
    support forces), the ``profile``, the
    ``params`` (the SystemParams or the Machine that ran), ``sample_rate`` [Hz], ``dt`` [s],
    ``chunk_seconds`` and ``final_state``."""

    time: np.ndarray
    speed: np.ndarray
    shaft_angle: np.ndarray
    channels: dict
    profile: SpeedProfile
    params: Any
    sample_rate: float
    dt: float
    chunk_seconds: float
    final_state: np.ndarray


class _Chunk(NamedTuple):
    """One chunk of a run-up: its start time [s], the shaft angle [rad] and the speed [rad/s]
    there, the piece's angular acceleration [rad/s^2], the chunk's mid speed [rad/s] and the
    samples it keeps."""

    start: float
    angle: float
    speed: float
    acceleration: float
    mid_speed: float
    samples: int


def _chunks(profile: SpeedProfile, knots, period: float, chunk: int):
    """The chunks of every piece between the ``knots`` (in samples of ``period`` [s]), each at
    most ``chunk`` samples."""
    for k in range(len(knots) - 1):
        n_piece = int(knots[k + 1] - knots[k])
        t_k = float(knots[k] * period)
        w_k, w_next = float(profile.speeds[k]), float(profile.speeds[k + 1])
        alpha = (w_next - w_k) / (n_piece * period)
        taken = 0
        while taken < n_piece:
            take = min(chunk, n_piece - taken)
            t_c = t_k + taken * period
            w_c = w_k + alpha * (t_c - t_k)
            mid = max(w_c + alpha * 0.5 * take * period, 0.0)
            yield _Chunk(t_c, float(profile.angle(t_c)), w_c, alpha, mid, take)
            taken += take


def runup(
    params: Any,
    profile: SpeedProfile,
    *,
    dt: float = 1e-5,
    sample_rate: float = 10_000.0,
    chunk_seconds: float = 0.05,
    initial_state: Any = "equilibrium",
    progress: Callable[[SimulationProgress], None] | None = None,
) -> RunupResult:
    """Integrate the system (a :class:`jaxrotor.Machine`, or the paper's SystemParams: its rig
    as a machine) through the speed ``profile`` and record every channel
    (:class:`jaxrotor.SimulationResult`'s: coordinates, velocities, support forces).

    Starts at rest at the static equilibrium at the first speed (or ``initial_state``, a
    physical state array). The knots are moved to the nearest output sample; each piece is run
    in chunks of ``chunk_seconds`` (the contact law at each chunk's mid speed, see the module
    docstring). Raises :class:`jaxrotor.SimulationDiverged` as :func:`jaxrotor.simulate` does."""
    from jaxrotor.model import machine as mc

    machine = check_system(params)
    profile = profile.check(_contact_law(machine))
    check_resolution(machine, float(np.max(profile.speeds)), dt)
    if not isinstance(params, SystemParams):  # the paper's rig allows 100 times its step
        mc.check_step(machine, float(np.max(profile.speeds)), dt)
    if progress is not None and not callable(progress):
        raise CallError(f"progress = {progress!r}; allowed: None or a callable")
    if not (math.isfinite(chunk_seconds) and chunk_seconds > 0):
        raise ParameterError(f"chunk_seconds = {chunk_seconds!r}; allowed: > 0 s")
    proto = make_protocol(
        max(float(np.max(profile.speeds)), 1.0),
        dt=dt,
        transient_seconds=0.0,
        record_seconds=profile.duration,
        sample_rate=sample_rate,
    )
    sps, period = proto.steps_per_sample, proto.steps_per_sample * dt
    knots = np.unique(np.round(profile.times / period).astype(int))  # in samples
    profile = SpeedProfile(knots * period, profile.speed(knots * period))
    chunk = max(round(chunk_seconds / period), 1)
    total = int(knots[-1]) * sps
    start = _time.perf_counter()

    def report(phase, done):
        if progress is not None:
            progress(SimulationProgress(phase, done, total, _time.perf_counter() - start))

    report("setup", 0)
    w0 = float(profile.speeds[0])
    begin, advance = _steps(params, proto, chunk)
    y = begin(initial_state, w0)
    times, pieces = [], []
    done = 0
    local = period * (1 + np.arange(chunk))  # the sample times of a chunk from its start [s]
    for c in _chunks(profile, knots, period, chunk):
        y, channels = advance(y, c, local)
        times.append(c.start + local[: c.samples])
        pieces.append(channels)
        done += c.samples * sps
        report("record", done)
    t = np.concatenate(times)
    return RunupResult(
        time=t,
        speed=profile.speed(t),
        shaft_angle=profile.angle(t),
        channels={key: np.concatenate([p[key] for p in pieces]) for key in pieces[0]},
        profile=profile,
        params=params,
        sample_rate=proto.sample_rate,
        dt=dt,
        chunk_seconds=chunk * period,
        final_state=np.asarray(y),
    )


def _contact_law(machine) -> str:
    """'hertz' when every ball bearing of the machine has the dry contact law (a speed of 0 is
    then allowed), else 'ehl'."""
    laws = {s.contact_law() for s in machine.supports} - {None}
    return "hertz" if laws <= {"hertz"} else "ehl"


def _steps(system, proto, chunk: int):
    """(begin, advance) of a run-up: each chunk one :func:`jaxrotor.model.machine.build_model` ramp
    (the shaft angle, the unbalance force with its m e alpha term and the gyroscopic moment
    exact at every step), checked as :func:`jaxrotor.simulate`'s chunks; the state carried
    physical between chunks (a reduction's basis may change with the speed)."""
    sps, dt = proto.steps_per_sample, proto.dt

    def begin(initial_state, w0):
        model = _build_model_jit(system, w0)
        n = 2 * len(mc.coordinate_names(model.machine))
        if isinstance(initial_state, str):
            if initial_state != "equilibrium":
                raise ParameterError(
                    f"initial_state = {initial_state!r}; allowed: 'equilibrium' or a state array"
                )
            y, _ = start_state(model, "equilibrium")
        else:
            given = jnp.asarray(initial_state, dtype=float)
            if given.shape != (n,):
                raise ParameterError(f"initial_state: shape {given.shape}; allowed: ({n},)")
            y, _ = start_state(model, "given", given)
        return _physical_jit(model, jnp.asarray(y)[None])[0]

    def advance(y, c: _Chunk, local):
        model = _build_model_jit(system, c.speed, c.angle, c.acceleration, law_speed=c.mid_speed)
        y_model = y if model.basis is None else _restrict_jit(model, y)
        y_end, states = _run_chunk(model, y_model, 0, dt, chunk, sps)
        channels, diag = _observe_jit(model, local, states)
        take = c.samples
        diag = _first(diag, take)
        _check_chunk(model, c.speed, proto, y_model, c.start + local[:take], states, diag)
        last = np.asarray(states)[take - 1] if take < chunk else y_end
        y = last if model.basis is None else _physical_jit(model, jnp.asarray(last)[None])[0]
        return y, {key: np.asarray(v)[:take] for key, v in channels.items()}

    return begin, advance


# ----------------------------------------------------------------------------- order tracking


class OrderMap(NamedTuple):
    """Spectra over shaft orders [-] in windows of whole revolutions: ``amplitude`` (windows,
    orders) [unit of the signal], ``complex_1x`` (windows,) the 1x component
    (x ~ Re(u e^{i phi}), phase against the unbalance force's x component), the windows' mean
    ``speeds`` [rad/s] and ``times`` [s]."""

    orders: np.ndarray
    speeds: np.ndarray
    times: np.ndarray
    amplitude: np.ndarray
    complex_1x: np.ndarray


def order_map(
    result: RunupResult,
    channel: str = "disk_y",
    *,
    revolutions: int = 16,
    samples_per_revolution: int = 128,
    hop: float = 0.5,
) -> OrderMap:
    """Computed order tracking of ``channel``: the record resampled (linear interpolation) to
    ``samples_per_revolution`` points per shaft revolution, then Hann-windowed spectra over
    ``revolutions`` revolutions (order resolution 1/revolutions), windows overlapping by
    1 - ``hop``. Orders up to samples_per_revolution / 2."""
    if channel not in result.channels:
        raise ParameterError(f"channel = {channel!r}; allowed: {sorted(result.channels)}")
    phi = result.shaft_angle
    if np.any(np.diff(phi) <= 0):
        raise ParameterError("order_map: the shaft must turn forward throughout (speed > 0)")
    step = 2 * np.pi / samples_per_revolution
    grid = np.arange(phi[0], phi[-1], step)
    n = revolutions * samples_per_revolution
    if len(grid) < n:
        raise ParameterError(
            f"order_map: the run turns {len(grid) / samples_per_revolution:.1f} revolutions, "
            f"fewer than one window of revolutions = {revolutions}"
        )
    x = np.interp(grid, phi, np.asarray(result.channels[channel]))
    t = np.interp(grid, phi, result.time)
    hop_n = max(int(n * hop), 1)
    w = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(n) / n)
    rows, speeds, times, sync = [], [], [], []
    for i0 in range(0, len(grid) - n + 1, hop_n):
        seg = x[i0 : i0 + n] - np.mean(x[i0 : i0 + n])
        spec = np.fft.rfft(seg * w) * (2.0 / w.sum())
        rows.append(np.abs(spec))
        sync.append(_one_x(seg, grid[i0 : i0 + n], w))
        tt = t[i0 : i0 + n]
        speeds.append((grid[i0 + n - 1] - grid[i0]) / (tt[-1] - tt[0]))
        times.append(float(np.mean(tt)))
    orders = np.fft.rfftfreq(n, 1.0 / samples_per_revolution)
    return OrderMap(orders, np.array(speeds), np.array(times), np.array(rows), np.array(sync))


def _one_x(seg, phi, w):
    """Complex 1x amplitude u of x ~ Re(u e^{i phi}) over a window (Hann-weighted projection)."""
    return complex(2.0 * np.sum(w * seg * np.exp(-1j * phi)) / np.sum(w))


def synchronous(omap: OrderMap) -> dict:
    """1x amplitude [m] and phase [deg] against speed [rad/s] (phase against the unbalance
    force's x component, as :func:`jaxrotor.linear.modal.unbalance_response`)."""
    return {
        "speeds_rad_s": omap.speeds.tolist(),
        "amplitude_m": np.abs(omap.complex_1x).tolist(),
        "phase_deg": np.degrees(np.angle(omap.complex_1x)).tolist(),
    }


__all__ = ["OrderMap", "RunupResult", "SpeedProfile", "order_map", "runup", "synchronous"]
