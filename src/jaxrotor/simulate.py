"""``simulate(params, speed)``: the rotor–bearing–SFD response at one shaft speed.

The run is the one model's (:mod:`jaxrotor.machine`): the paper's rig as a machine
(:func:`jaxrotor.machines.paper`), its time loop, its static equilibrium and its supports'
observations.

Protocol (paper Sec. 2.4): fixed-step RK4 (dt = 1e-5 s), a transient discarded (500 shaft periods
in the paper, or given in seconds), then a record decimated to ``sample_rate``. The run starts at
rest at the static equilibrium (default) or at rest at the bearing centres.

Two paths, one arithmetic:

- concrete inputs: the run is split into chunks (bounded memory, progress reports, one compilation
  reused by every chunk) and checked after each chunk; a non-finite state, a journal at the damper
  clearance or an unphysical ball load stops it with :class:`SimulationDiverged` naming the time,
  the state and the likely cause;
- traced inputs (inside ``jax.jit``, ``jax.vmap``, ``jax.jacfwd``): one scan, no host checks; the
  result's ``diagnostics`` say whether it stayed finite and within the clearance.
"""

from __future__ import annotations

import dataclasses
import math
import time as _time
import warnings
from functools import partial
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from . import damper as sfd_model
from . import machine as mc
from . import machines, rotor, runtime
from .bearing import STATIC_CONTACT_PRESSURE, static_load_capacity
from .choices import INITIAL_STATES, PROTOCOL
from .errors import CallError, InvalidStart, SimulationDiverged
from .integrate import integrate
from .params import ParameterError, SystemParams, defect_kinds, is_traced, validate

# Above this a ball load means the run has diverged: at 5e4 N the Hertz peak pressure of these
# contacts exceeds 10 GPa, beyond any steel raceway (static limit about 4 GPa).
MAX_PHYSICAL_BALL_LOAD = 5.0e4  # N

CHANNEL_UNITS = {
    **dict.fromkeys(rotor.COORDINATE_NAMES, "m"),
    **{n.replace("_x", "_vx").replace("_y", "_vy"): "m/s" for n in rotor.COORDINATE_NAMES},
    "bearing_a_fx": "N",
    "bearing_a_fy": "N",
    "bearing_b_fx": "N",
    "bearing_b_fy": "N",
    "damper_fx": "N",
    "damper_fy": "N",
    "journal_eccentricity_ratio": "-",
}


@dataclasses.dataclass(frozen=True)
class Protocol:
    """The numerical protocol of a run (all times in s, rates in Hz)."""

    dt: float
    transient_steps: int
    steps_per_sample: int
    n_samples: int
    initial_state: str

    def __post_init__(self):
        if self.transient_steps % self.steps_per_sample:  # make_protocol rounds it so
            raise ParameterError(
                f"transient_steps = {self.transient_steps}; allowed: a multiple of "
                f"steps_per_sample = {self.steps_per_sample} (a whole number of samples)"
            )

    @property
    def sample_rate(self) -> float:
        return 1.0 / (self.dt * self.steps_per_sample)

    @property
    def transient_seconds(self) -> float:
        return self.transient_steps * self.dt

    @property
    def record_seconds(self) -> float:
        return self.n_samples * self.steps_per_sample * self.dt

    def as_dict(self) -> dict:
        return {
            "dt_s": self.dt,
            "transient_steps": self.transient_steps,
            "transient_s": self.transient_seconds,
            "record_s": self.record_seconds,
            "sample_rate_hz": self.sample_rate,
            "steps_per_sample": self.steps_per_sample,
            "n_samples": self.n_samples,
            "initial_state": self.initial_state,
            "integrator": "RK4 (fixed step)",
        }


def make_protocol(
    speed,
    *,
    dt=PROTOCOL.dt,
    transient_periods=None,
    transient_seconds=None,
    record_seconds=PROTOCOL.record_seconds,
    sample_rate=PROTOCOL.sample_rate,
    initial_state=PROTOCOL.initial_state,
):
    """Validate the protocol and turn it into whole step counts.

    The transient is ``transient_periods`` shaft periods (default 500, the paper's) or
    ``transient_seconds``, rounded up to a whole number of output samples. ``speed`` [rad/s]
    must be concrete here (it sets the period).
    """
    if not (np.isfinite(dt) and dt > 0):
        raise ParameterError(f"dt = {dt!r}; allowed: a finite time step > 0 s")
    if not (np.isfinite(sample_rate) and 0 < sample_rate <= (1.0 + 1e-12) / dt):
        raise ParameterError(
            f"sample_rate = {sample_rate!r} Hz; allowed: 0 < rate <= 1/dt = {1 / dt:g} Hz"
        )
    ratio = 1.0 / (sample_rate * dt)
    sps = round(ratio)
    if abs(ratio - sps) > 1e-6 * ratio:
        raise ParameterError(
            f"sample_rate = {sample_rate!r} Hz; allowed: 1/(dt*n) for an integer n (dt = {dt} s), "
            f"e.g. {1.0 / (dt * max(sps, 1)):g} Hz"
        )
    if not (np.isfinite(record_seconds) and record_seconds > 0):
        raise ParameterError(
            f"record_seconds = {record_seconds!r}; allowed: a finite duration > 0 s"
        )
    if transient_periods is not None and transient_seconds is not None:
        raise CallError("give transient_periods or transient_seconds, not both")
    if transient_seconds is None:
        periods = PROTOCOL.transient_periods if transient_periods is None else transient_periods
        if not (np.isfinite(periods) and periods >= 0):
            raise ParameterError(f"transient_periods = {periods!r}; allowed: a finite number >= 0")
        transient_seconds = periods * 2.0 * np.pi / float(speed)
    if not (np.isfinite(transient_seconds) and transient_seconds >= 0):
        raise ParameterError(
            f"transient_seconds = {transient_seconds!r}; allowed: a finite duration >= 0 s"
        )
    if not isinstance(initial_state, str):
        raise CallError(
            "make_protocol: initial_state is 'equilibrium', 'rest' or 'given' here; pass a state "
            "array to simulate(initial_state=...), which then uses it"
        )
    if initial_state not in (*INITIAL_STATES, "given"):
        raise ParameterError(
            f"initial_state = {initial_state!r}; allowed: 'equilibrium', 'rest' or a state array"
        )
    n_trans = math.ceil(transient_seconds / dt / sps - 1e-9) * sps
    n_samples = max(round(record_seconds * sample_rate), 1)
    return Protocol(float(dt), n_trans, sps, n_samples, initial_state)


@partial(
    jax.tree_util.register_dataclass,
    data_fields=[
        "time",
        "channels",
        "speed",
        "params",
        "diagnostics",
        "final_state",
        "start_angle",
    ],
    meta_fields=["protocol", "warnings"],
)
@dataclasses.dataclass(frozen=True)
class SimulationResult:
    """Output of :func:`simulate`.

    ``time`` [s] (n,), ``channels`` {name: (n,)} in the units of :data:`CHANNEL_UNITS`
    (displacements and velocities of disk, stations A and B and the damper journal, bearing and
    damper forces), ``speed`` [rad/s], the ``params`` used, the ``protocol``, ``diagnostics``
    (``max_eccentricity_ratio``: None without a damper on the concrete path, ``max_ball_load``
    [N], ``finite``), ``final_state`` (the state (q, v) at the last sample, to continue a run,
    e.g. in a run-up), ``warnings``: computable but implausible states (concrete path only,
    see :func:`plausibility_warnings`), and ``start_angle``: the shaft angle at the start of the
    run [rad]. To continue a run with its phase, pass ``initial_state=res.final_state`` and
    ``start_angle=res.final_shaft_angle``.
    """

    time: Any
    channels: dict
    speed: Any
    params: SystemParams
    diagnostics: dict
    final_state: Any
    protocol: Protocol
    warnings: tuple[str, ...] = ()
    start_angle: Any = 0.0

    @property
    def final_shaft_angle(self):
        """The shaft angle at the last sample [rad]: where a continued run starts."""
        return self.start_angle + self.speed * (self.time[-1] + self.protocol.transient_seconds)

    @property
    def absolute_time(self):
        """Time since the start of the run [s] (the shaft angle is speed * absolute_time)."""
        return self.time + self.protocol.transient_seconds

    @property
    def sample_rate(self) -> float:
        return self.protocol.sample_rate

    def summary(self) -> dict:
        """RMS and peak-to-peak of each channel, with units (:func:`channel_summary`)."""
        return channel_summary(self.channels)


def channel_summary(channels: dict) -> dict:
    """``{name: {"unit", "rms", "mean", "peak_to_peak"}}`` of recorded channels (SI units)."""
    out = {}
    for name, x in channels.items():
        x = np.asarray(x)
        out[name] = {
            "unit": CHANNEL_UNITS.get(name, "?"),
            "rms": float(np.sqrt(np.mean(x**2))),
            "mean": float(np.mean(x)),
            "peak_to_peak": float(np.ptp(x)),
        }
    return out


class PlausibilityWarning(RuntimeWarning):
    """A run that the model can compute but whose state no real machine would reach."""


# The integration must resolve each defect's third harmonic: at least this many RK4 steps per
# period of 3 f_i (inner race; 3 Nf_cage outer race; 3 x 2 f_b, a ball's pit strikes twice per
# spin) (docs/model.md §3). At the paper's dt = 1e-5 s this allows up to 2 200 rad/s (inner).
RESOLVED_LINE_ORDER = 3  # n of n f_i
MIN_STEPS_PER_PERIOD = 20
# the journal resting this close to the damper wall (eccentricity ratio) is implausible
NEAR_WALL_ECCENTRICITY = 0.9


def resolved_line(params: SystemParams, speed) -> tuple[str, float]:
    """The highest line :func:`check_resolution` guarantees, (label, frequency [Hz]): 3 f_i for
    the paper's inner-race defect, the largest of 3 f_i, 3 Nf_cage, 6 f_b over the defect kinds."""
    from . import defects
    from .analysis import Line

    best = ("", -1.0)
    for kind in defect_kinds(params):  # RESOLVED_LINE_ORDER strikes of each kind's defect
        line = Line(*(RESOLVED_LINE_ORDER * v for v in defects.kind(kind).strike_line))
        f = float(line.frequency(params.bearing, float(speed)))
        if f > best[1]:
            best = (line.label, f)
    return best


def check_resolution(params: SystemParams, speed, dt) -> None:
    """Raise :class:`~jaxrotor.ParameterError` unless an RK4 step of ``dt`` [s] resolves the
    lines up to :func:`resolved_line` (3 f_i for an inner-race defect) at ``speed`` [rad/s]: at
    least :data:`MIN_STEPS_PER_PERIOD` steps per period."""
    label, line = resolved_line(params, speed)
    name = "3 f_i" if label == "3f_i" else label
    steps = 1.0 / (line * dt)
    if steps < MIN_STEPS_PER_PERIOD:
        raise ParameterError(
            f"dt = {dt:g} s at speed = {float(speed):g} rad/s gives {steps:.2g} RK4 steps per "
            f"period of {name} ({line:.4g} Hz); allowed: at least {MIN_STEPS_PER_PERIOD}, i.e. "
            f"dt <= {1.0 / (MIN_STEPS_PER_PERIOD * line):.3g} s, or speed <= "
            f"{float(speed) * steps / MIN_STEPS_PER_PERIOD:.4g} rad/s at this dt"
        )


def plausibility_warnings(params: SystemParams, diagnostics: dict, initial_state) -> list[str]:
    """Computable but implausible states of a finished concrete run, in words: a ball load above
    the bearing's static capacity estimate, or a journal resting near the damper wall."""
    out = []
    capacity = float(_static_load_capacity_jit(params.bearing))
    if diagnostics["max_ball_load"] > capacity:
        out.append(
            f"the largest ball load, {diagnostics['max_ball_load']:.4g} N, exceeds the bearing's "
            f"static capacity estimate of {capacity:.4g} N per ball (maximum Hertz pressure "
            f"{STATIC_CONTACT_PRESSURE / 1e9:g} GPa, the basis of ISO 76): the raceways would be "
            "permanently dented, beyond the model's elastic contact"
        )
    if params.damper.location != "none":
        n = rotor.n_dof(params)
        eps = float(rotor.journal_eccentricity_ratio(params, np.asarray(initial_state)[:n]))
        if eps > NEAR_WALL_ECCENTRICITY:
            out.append(
                f"the damper journal starts at eccentricity ratio {eps:.3f}, near the wall: raise "
                "damper.retainer_stiffness or damper.radial_clearance, or centre it "
                "(jaxrotor.centre_damper)"
            )
    return out


# ----------------------------------------------------------------------------- building blocks


@partial(jax.jit, static_argnames=("dt", "n_samples", "steps_per_sample"))
def _run_chunk(model: mc.MachineModel, y0, first_step, dt, n_samples, steps_per_sample):
    return integrate(
        mc.vector_field,
        y0,
        first_step,
        dt,
        n_samples,
        steps_per_sample,
        model,
        inputs=mc.stage_inputs(model),
    )


def _observe(model: mc.MachineModel, times, states):
    """Channels and diagnostics from sampled states (vmapped over samples): the coordinates, the
    velocities (``_vx``, ``_vy``), each support's force and the journal's eccentricity ratio."""
    names = mc.coordinate_names(model.machine)
    n = len(names)
    q, v = states[:, :n], states[:, n:]
    channels = {name: q[:, i] for i, name in enumerate(names)}
    channels.update(
        {name.replace("_x", "_vx").replace("_y", "_vy"): v[:, i] for i, name in enumerate(names)}
    )
    seen = jax.vmap(lambda t, qq, vv: mc.observe_supports(model, t, qq, vv))(times, q, v)
    for name in mc.support_names(model.machine):
        for axis in ("fx", "fy"):
            channels[f"{name}_{axis}"] = seen[f"{name}_{axis}"]
    loads = [x for k, x in seen.items() if k.endswith("_max_ball_load")]
    ratios = [x for k, x in seen.items() if k.endswith("_eccentricity_ratio")]
    eps = jnp.max(jnp.stack(ratios), axis=0) if ratios else jnp.zeros(len(times))
    if ratios:
        channels["journal_eccentricity_ratio"] = eps
    finite = jnp.all(jnp.isfinite(states), axis=1)
    max_load = jnp.max(jnp.stack(loads), axis=0) if loads else jnp.zeros(len(times))
    return channels, {"eccentricity": eps, "max_ball_load": max_load, "finite": finite}


_observe_jit = jax.jit(_observe)


def build_model(params: SystemParams, speed, start_angle=0.0, acceleration=None, law_speed=None):
    """The one model of the paper's rig with ``params`` at ``speed`` [rad/s]
    (:func:`jaxrotor.machine.build_model` of :func:`jaxrotor.machines.paper`)."""
    machine = machines.paper(params)
    return mc.build_model(machine, speed, start_angle, acceleration, law_speed)


def _initial(model: mc.MachineModel, initial_state: str):
    """The state at rest at the bearing centres ("rest") or at the static equilibrium."""
    if initial_state == "rest":
        return jnp.zeros(2 * model.stiffness.shape[0])
    q, _ = mc.static_equilibrium(model)
    return jnp.concatenate([q, jnp.zeros_like(q)])


# static in the start only, not the protocol: a new record length reuses the compiled solve
_initial_jit = jax.jit(_initial, static_argnames=("initial_state",))
_build_model_jit = jax.jit(build_model)
_static_load_capacity_jit = jax.jit(static_load_capacity)  # op by op, the Hertz solve takes 0.2 s


# ----------------------------------------------------------------------------- public API


def simulate(
    params: SystemParams,
    speed,
    *,
    dt=PROTOCOL.dt,
    transient_periods=None,
    transient_seconds=None,
    record_seconds=PROTOCOL.record_seconds,
    sample_rate=PROTOCOL.sample_rate,
    initial_state: Any = None,
    chunk_seconds=0.2,
    progress=None,
    protocol: Protocol | None = None,
    start_angle=0.0,
) -> SimulationResult:
    """Simulate the system at shaft speed ``speed`` [rad/s] and return the recorded response.

    Args:
      params: :class:`~jaxrotor.SystemParams` (e.g. :func:`~jaxrotor.paper_parameters`).
      speed: shaft speed omega [rad/s], > 0.
      dt: RK4 step [s] (paper: 1e-5).
      transient_periods / transient_seconds: discarded transient (default 500 periods, paper).
      record_seconds: recorded duration [s]; sample_rate: output rate [Hz], 1/(dt n).
      initial_state: ``"equilibrium"`` (at rest at the static equilibrium; the default),
        ``"rest"`` (at rest at the bearing centres) or a state array (q, v) such as a previous
        ``result.final_state``. With ``protocol``: None (the default) takes the protocol's; a
        state array is used (the protocol's start is then "given"); a name that differs from
        the protocol's is refused.
      chunk_seconds: simulated time per chunk on the concrete path (memory and progress).
      progress: None (silent, the default) or a callable receiving a
        :class:`SimulationProgress` before the run and after every chunk (the ``jaxrotor``
        command prints them).
      protocol: a ready :class:`Protocol` (required when ``speed`` is traced, e.g. under vmap).
      start_angle: the shaft angle at t = 0 [rad] (the cage and the defect follow it): a previous
        run's ``final_shaft_angle`` continues it without a phase jump.

    Usable inside ``jax.jit``, ``jax.vmap`` and ``jax.jacfwd`` with respect to ``speed`` and any
    parameter leaf; pass ``protocol=make_protocol(...)`` there, since step counts must be static.

    Example (float64 and the loop option first: ``jaxrotor.runtime.setup()``):

    >>> import jaxrotor
    >>> p = jaxrotor.paper_parameters(sfd_location="B")
    >>> res = jaxrotor.simulate(p, 100.0, transient_seconds=0.01, record_seconds=0.02)
    >>> res.sample_rate, res.channels["disk_y"].shape  # Hz, samples [m]
    (10000.0, (200,))
    >>> bool(res.diagnostics["finite"]), res.diagnostics["max_eccentricity_ratio"] < 1
    (True, True)
    """
    given_state = None
    if initial_state is not None and not isinstance(initial_state, str):
        given_state, initial_state = jnp.asarray(initial_state, dtype=float), "given"
    if protocol is not None and initial_state is not None:
        if initial_state == "given" and given_state is not None:
            protocol = dataclasses.replace(protocol, initial_state="given")
        elif initial_state != protocol.initial_state:
            raise CallError(
                f"initial_state = {initial_state!r} but protocol.initial_state = "
                f"{protocol.initial_state!r}; allowed: one of them (or a state array, which "
                "the run then starts from)"
            )
    initial_state = "equilibrium" if initial_state is None else initial_state
    if protocol is None:
        if is_traced(speed):
            raise CallError(
                "speed is traced (jit/vmap/jacfwd): pass "
                "protocol=jaxrotor.make_protocol(speed, ...) "
                "with a concrete speed, since the step counts must be static"
            )
        if not (np.isfinite(float(speed)) and float(speed) > 0):
            raise ParameterError(
                f"speed = {speed!r} rad/s; allowed: a finite shaft speed > 0 rad/s"
            )
        protocol = make_protocol(
            speed,
            dt=dt,
            transient_periods=transient_periods,
            transient_seconds=transient_seconds,
            record_seconds=record_seconds,
            sample_rate=sample_rate,
            initial_state=initial_state,
        )
    validate(params)
    if not is_traced((speed, params.bearing)):
        check_resolution(params, speed, protocol.dt)
    _check_progress(progress)
    if not jax.config.read("jax_enable_x64"):
        warnings.warn(
            "jaxrotor.simulate in float32: the contact law (µm deflections of 1e10 N/m^1.5 "
            "contacts) and the phases of long runs need float64; call "
            "jaxrotor.runtime.enable_x64() first",
            stacklevel=2,
        )
    speed = jnp.asarray(speed, dtype=float)
    if protocol.initial_state == "given":
        n = 2 * rotor.n_dof(params)
        if given_state is None or given_state.shape != (n,):
            raise ParameterError(
                f"initial_state: a state array of shape ({n},) is needed for this "
                f"layout, got {None if given_state is None else given_state.shape}"
            )
    if not is_traced(start_angle) and not np.isfinite(float(start_angle)):
        raise ParameterError(f"start_angle = {start_angle!r}; allowed: a finite angle [rad]")
    start_angle = jnp.asarray(start_angle, dtype=float)
    if is_traced((params, speed, given_state, start_angle)):
        return _simulate_traced(params, speed, protocol, given_state, start_angle)
    return _simulate_chunked(
        params, speed, protocol, chunk_seconds, progress, given_state, start_angle
    )


def _simulate_traced(
    params, speed, protocol: Protocol, given_state=None, start_angle: Any = 0.0
) -> SimulationResult:
    times, channels, diagnostics, final = _traced_run(
        params, speed, protocol, given_state, start_angle
    )
    return SimulationResult(
        times - protocol.transient_seconds,
        channels,
        speed,
        params,
        diagnostics,
        final,
        protocol,
        start_angle=start_angle,
    )


@partial(jax.jit, static_argnames=("protocol",), inline=True)
def _traced_run(params, speed, protocol: Protocol, given_state, start_angle):
    """(sample times [s] from the start, channels, diagnostics, final state) of one run as one
    program: inlined under an enclosing ``jit``, and compiled whole (never op by op) when
    ``simulate`` is called under a bare ``vmap`` or ``jacfwd``."""
    model = build_model(params, speed, start_angle)
    y = (
        given_state
        if protocol.initial_state == "given"
        else _initial(model, protocol.initial_state)
    )
    _, states = integrate(  # the transient and the record in one loop: one compiled step
        mc.vector_field,
        y,
        0,
        protocol.dt,
        protocol.n_samples,
        protocol.steps_per_sample,
        model,
        inputs=mc.stage_inputs(model),
        skip_samples=protocol.transient_steps // protocol.steps_per_sample,
    )
    times = _sample_times(protocol, protocol.transient_steps, protocol.n_samples)
    channels, diag = _observe(model, times, states)
    diagnostics = {
        "max_eccentricity_ratio": jnp.max(diag["eccentricity"]),
        "max_ball_load": jnp.max(diag["max_ball_load"]),
        "finite": jnp.all(diag["finite"]),
    }
    return times, channels, diagnostics, states[-1]


def _sample_times(protocol: Protocol, first_step, n, xp=jnp):
    """Times [s] of ``n`` samples after step ``first_step`` (``xp``: numpy on the host, so that
    a new length compiles nothing)."""
    return (first_step + protocol.steps_per_sample * (1 + xp.arange(n))) * protocol.dt


class SimulationProgress(NamedTuple):
    """What a ``progress`` callback of :func:`simulate` receives: once with ``phase="setup"``
    before the per-run constants are built and the model is compiled, then after every chunk."""

    phase: str  # "setup", "transient" or "record"
    steps_done: int  # RK4 steps done so far
    steps_total: int  # RK4 steps of the whole run
    elapsed_s: float  # wall time since the call [s]


def _check_progress(progress) -> None:
    if progress is not None and not callable(progress):
        raise CallError(
            f"progress = {progress!r}; allowed: None or a callable that takes a SimulationProgress"
        )


def _run_platform() -> str:
    """The platform ('cpu', 'gpu', ...) the next computation runs on."""
    device = jax.config.jax_default_device  # pyright: ignore[reportAttributeAccessIssue]
    return getattr(device, "platform", device) or jax.default_backend()


def _simulate_chunked(
    params,
    speed,
    protocol: Protocol,
    chunk_seconds,
    progress,
    given_state=None,
    start_angle: Any = 0.0,
):
    p = protocol
    total = p.transient_steps + p.n_samples * p.steps_per_sample
    start = _time.perf_counter()

    def report(phase, done):
        if progress is not None:
            progress(SimulationProgress(phase, done, total, _time.perf_counter() - start))

    runtime.warn_if_slow_loops(total, _run_platform())
    report("setup", 0)
    model = _build_model_jit(params, speed, start_angle)
    y = given_state if p.initial_state == "given" else _initial_jit(model, p.initial_state)
    _check_initial(params, y, p.initial_state)
    y0 = np.asarray(y)
    chunk = max(round(chunk_seconds / (p.dt * p.steps_per_sample)), 1)
    steps_done = 0
    n_trans_samples = p.transient_steps // p.steps_per_sample
    pieces, diags = [], []
    for phase, n_total, first in (
        ("transient", n_trans_samples, 0),
        ("record", p.n_samples, p.transient_steps),
    ):
        done = 0
        while done < n_total:
            take = min(chunk, n_total - done)
            step0 = first + done * p.steps_per_sample
            y_end, states = _run_chunk(model, y, step0, p.dt, chunk, p.steps_per_sample)
            # observe the whole chunk (one compilation), keep the samples asked for; sliced on
            # the host, since slicing a device array to a new length compiles a program
            channels, diag = _observe_jit(model, _sample_times(p, step0, chunk, np), states)
            diag = {k: np.asarray(d)[:take] for k, d in diag.items()}
            states, times = np.asarray(states)[:take], _sample_times(p, step0, take, np)
            _check_chunk(params, speed, p, y, times, states, diag)
            y = states[-1] if take < chunk else y_end
            if phase == "record":
                pieces.append((times, {k: np.asarray(c)[:take] for k, c in channels.items()}))
                diags.append(diag)
            done += take
            steps_done += take * p.steps_per_sample
            report(phase, steps_done)
    times = np.concatenate([np.asarray(t) for t, _ in pieces])
    channels = {k: np.concatenate([np.asarray(c[k]) for _, c in pieces]) for k in pieces[0][1]}
    has_damper = params.damper.location != "none"
    diagnostics = {
        "max_eccentricity_ratio": float(max(np.max(d["eccentricity"]) for d in diags))
        if has_damper
        else None,
        "max_ball_load": float(max(np.max(d["max_ball_load"]) for d in diags)),
        "finite": True,
    }
    notes = plausibility_warnings(params, diagnostics, y0)
    for note in notes:
        warnings.warn(note, PlausibilityWarning, stacklevel=3)
    return SimulationResult(
        times - p.transient_seconds,
        channels,
        float(speed),
        params,
        diagnostics,
        np.asarray(y),
        p,
        tuple(notes),
        float(start_angle),
    )


def _check_initial(params, y, mode):
    """The start must be finite and inside the damper clearance."""
    y = np.asarray(y)
    loc = params.damper.location
    if loc != "none":
        c = float(params.damper.radial_clearance)
        journal = y[rotor.JOURNAL]
        eps = (
            float(rotor.journal_eccentricity_ratio(params, y[: rotor.n_dof(params)]))
            if np.all(np.isfinite(journal))
            else float("inf")
        )
        if not eps < 1.0 and mode == "given":
            raise InvalidStart(
                f"the given initial state puts the damper journal at eps = {eps:.3f} >= 1, at or "
                f"beyond the clearance c_s = {c:.3e} m",
                y,
            )
        if not eps < 1.0:
            raise InvalidStart(
                f"no static equilibrium inside the damper clearance: the journal would sag to "
                f"eps >= 1 (radial clearance c_s = {c:.3e} m, retainer stiffness k_a = "
                f"{float(params.damper.retainer_stiffness):.3e} N/m). Increase "
                "damper.radial_clearance "
                f"or damper.retainer_stiffness, or centre the spring (jaxrotor.centre_damper)",
                y,
            )
    if not np.all(np.isfinite(y)):
        raise InvalidStart(
            "the static equilibrium solve did not converge (non-finite state)",
            y,
        )


def _check_chunk(params, speed, protocol, y_before, times, states, diag):
    """Raise :class:`SimulationDiverged` at the first bad sample of a chunk."""
    eps = np.asarray(diag["eccentricity"])
    loads = np.asarray(diag["max_ball_load"])
    finite = np.asarray(diag["finite"])
    bad = (~finite) | (eps >= 1.0) | ~(loads < MAX_PHYSICAL_BALL_LOAD)
    if not bad.any():
        return
    i = int(np.argmax(bad))
    t_bad = float(times[i])
    last_good = np.asarray(states[i - 1] if i > 0 else y_before)
    n = rotor.n_dof(params)
    names = rotor.coordinate_names(params)
    state_txt = ", ".join(f"{nm}={last_good[k]:.3e} m" for k, nm in enumerate(names))
    causes = []
    if params.damper.location != "none":
        eps_good = float(rotor.journal_eccentricity_ratio(params, last_good[:n]))
        ratio = float(sfd_model.squeeze_step_ratio(params.damper, eps_good, protocol.dt))
        if eps[i] >= 1.0 or eps_good > 0.9:
            causes.append(
                f"the damper journal reached the clearance (eps = {eps_good:.3f} before, "
                f"{eps[i]:.3f} at failure): the film model needs eps < 1"
            )
        if ratio > 1.0:
            causes.append(
                f"the RK4 step is too large for the damper's radial squeeze damping: "
                f"dt*c_rr/m_s = {ratio:.2f} at eps = {eps_good:.3f} (explicit RK4 is stable below "
                f"{sfd_model.RK4_STABILITY_LIMIT} and accurate well below 1); reduce dt or keep "
                "the journal off the wall"
            )
    if not (loads[i] < MAX_PHYSICAL_BALL_LOAD):
        causes.append(
            f"a ball load of {loads[i]:.3g} N exceeds any physical value "
            f"({MAX_PHYSICAL_BALL_LOAD:.0e} N): the contact is unstable at dt = "
            f"{protocol.dt:g} s or the parameters are extreme"
        )
    if not finite[i] and not causes:
        causes.append("the state became non-finite (NaN/inf); try a smaller dt")
    cause = "; ".join(causes) if causes else "unknown"
    raise SimulationDiverged(
        f"simulation diverged at t = {t_bad:.6f} s (speed {float(speed):g} rad/s, "
        f"transient included): {cause}. Last good state: {state_txt} "
        f"(velocities {np.array2string(last_good[n:], precision=3)} m/s)",
        t_bad,
        last_good,
        cause,
    )
