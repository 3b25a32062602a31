"""``simulate(system, speed)``: a machine's response at one shaft speed.

The system is a :class:`jaxrotor.Machine` (a machine file, :mod:`jaxrotor.model.machines`, or one
built from components) or the paper's :class:`~jaxrotor.SystemParams`, which is the paper's rig as a
machine (:func:`jaxrotor.model.machines.paper`). Either runs the one model
(:mod:`jaxrotor.model.machine`): its time loop, its static equilibrium and its supports'
observations and checks.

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

from jaxrotor import runtime
from jaxrotor.errors import CallError, InvalidStart, SimulationDiverged
from jaxrotor.model import machine as mc
from jaxrotor.model import machines
from jaxrotor.model.bearing import MAX_PHYSICAL_BALL_LOAD
from jaxrotor.model.choices import INITIAL_STATES, PROTOCOL
from jaxrotor.model.integrate import integrate
from jaxrotor.model.machines import as_machine
from jaxrotor.model.params import ParameterError, SystemParams, is_traced, validate


def channel_units(machine: mc.Machine) -> dict[str, str]:
    """The SI unit of each channel a run of ``machine`` records: its coordinates (``disk_y`` m,
    ``n3_theta_x`` rad), their velocities (``disk_vy`` m/s, ``n3_vtheta_x`` rad/s), each
    nonlinear support's force (``bearing_b_fx`` N) and, with a film (a damper), the journals'
    eccentricity ratio (-)."""
    units = {}
    for name in mc.coordinate_names(machine):
        angular = "theta" in name
        units[name] = "rad" if angular else "m"
        units[velocity_name(name)] = "rad/s" if angular else "m/s"
    for name in mc.support_names(machine):
        units[f"{name}_fx"] = units[f"{name}_fy"] = "N"
    if any(s.has_film for s in machine.supports):
        units["journal_eccentricity_ratio"] = "-"
    return units


def velocity_name(coordinate: str) -> str:
    """The channel of a coordinate's velocity: ``disk_y`` -> ``disk_vy``, ``n3_theta_x`` ->
    ``n3_vtheta_x``."""
    head, axis = coordinate.rsplit("_", 1)
    if head.endswith("_theta"):
        return f"{head[: -len('_theta')]}_vtheta_{axis}"
    return f"{head}_v{axis}"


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


# the channels of the paper's machine with a damper (a machine's own: :func:`channel_units`)
CHANNEL_UNITS = {
    **{f"{node}_{axis}": "m" for node in machines.PAPER_NODES for axis in "xy"},
    **{f"{node}_v{axis}": "m/s" for node in machines.PAPER_NODES for axis in "xy"},
    **{f"{name}_f{axis}": "N" for name in ("bearing_a", "bearing_b", "damper") for axis in "xy"},
    "journal_eccentricity_ratio": "-",
}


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
        "machine",
    ],
    meta_fields=["protocol", "warnings"],
)
@dataclasses.dataclass(frozen=True)
class SimulationResult:
    """Output of :func:`simulate`.

    ``time`` [s] (n,), ``channels`` {name: (n,)} in the units of :meth:`units` (each
    coordinate of the machine and its velocity, each nonlinear support's force, the journals'
    eccentricity ratio), ``speed`` [rad/s], the ``params`` given (None for a machine), the
    ``machine`` run, the ``protocol``, ``diagnostics`` (``max_eccentricity_ratio``: None without
    a damper on the concrete path, ``max_ball_load`` [N], ``finite``), ``final_state`` (the
    physical state (q, v) at the last sample, to continue a run, e.g. in a run-up),
    ``warnings``: computable but implausible states (concrete path only, see
    :func:`plausibility_warnings`), and ``start_angle``: the shaft angle at the start of the
    run [rad]. To continue a run with its phase, pass ``initial_state=res.final_state`` and
    ``start_angle=res.final_shaft_angle``.
    """

    time: Any
    channels: dict
    speed: Any
    params: SystemParams | None
    diagnostics: dict
    final_state: Any
    protocol: Protocol
    warnings: tuple[str, ...] = ()
    start_angle: Any = 0.0
    machine: Any = None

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

    def units(self) -> dict[str, str]:
        """The SI unit of each channel (:func:`channel_units` of the machine)."""
        return channel_units(self.machine)

    def summary(self) -> dict:
        """RMS and peak-to-peak of each channel, with units (:func:`channel_summary`)."""
        return channel_summary(self.channels, self.units())


def channel_summary(channels: dict, units: dict | None = None) -> dict:
    """``{name: {"unit", "rms", "mean", "peak_to_peak"}}`` of recorded channels (SI units;
    ``units``: each channel's, default :data:`CHANNEL_UNITS`, the paper machine's)."""
    units = CHANNEL_UNITS if units is None else units
    out = {}
    for name, x in channels.items():
        x = np.asarray(x)
        out[name] = {
            "unit": units.get(name, "?"),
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


def check_system(system) -> mc.Machine:
    """Validate a system (:func:`jaxrotor.validate` of parameters, with the paper's names;
    :func:`jaxrotor.model.machine.validate` of a machine, with its supports' names) and return its
    machine."""
    if isinstance(system, SystemParams):
        validate(system)
    machine = as_machine(system)
    if not isinstance(system, SystemParams):
        mc.validate(machine)
    return machine


def resolved_line(system, speed) -> tuple[str, float]:
    """The highest line :func:`check_resolution` guarantees, (label, frequency [Hz]): the
    largest of 3 f_i (inner race), 3 Nf_cage (outer race) and 6 f_b (ball) over the defects of
    every defective bearing of the system; ("", -1) without one."""
    from jaxrotor.lines.analysis import Line
    from jaxrotor.model import defects

    best = ("", -1.0)
    for support in as_machine(system).supports:
        for kind in support.defect_kinds() or ():  # RESOLVED_LINE_ORDER strikes of its defect
            line = Line(*(RESOLVED_LINE_ORDER * v for v in defects.kind(kind).strike_line))
            f = float(line.frequency(support.bearing, float(speed)))
            if f > best[1]:
                best = (line.label, f)
    return best


def check_resolution(system, speed, dt) -> None:
    """Raise :class:`~jaxrotor.ParameterError` unless an RK4 step of ``dt`` [s] resolves the
    lines up to :func:`resolved_line` (3 f_i for an inner-race defect) at ``speed`` [rad/s]: at
    least :data:`MIN_STEPS_PER_PERIOD` steps per period. A system without a defect passes."""
    label, line = resolved_line(system, speed)
    if line <= 0:
        return
    name = "3 f_i" if label == "3f_i" else label
    steps = 1.0 / (line * dt)
    if steps < MIN_STEPS_PER_PERIOD:
        raise ParameterError(
            f"dt = {dt:g} s at speed = {float(speed):g} rad/s gives {steps:.2g} RK4 steps per "
            f"period of {name} ({line:.4g} Hz); allowed: at least {MIN_STEPS_PER_PERIOD}, i.e. "
            f"dt <= {1.0 / (MIN_STEPS_PER_PERIOD * line):.3g} s, or speed <= "
            f"{float(speed) * steps / MIN_STEPS_PER_PERIOD:.4g} rad/s at this dt"
        )


def _named_supports(machine: mc.Machine):
    """(name, support) of each nonlinear support, as its observations are keyed."""
    return tuple(zip(mc.support_names(machine), mc.nonlinear_supports(machine), strict=True))


def _own(seen: dict, name: str) -> dict:
    """The observations of the support ``name`` in ``seen`` ({name_key: value}), by key."""
    prefix = f"{name}_"
    return {k[len(prefix) :]: v for k, v in seen.items() if k.startswith(prefix)}


def plausibility_warnings(machine: mc.Machine, start: dict, largest: dict) -> list[str]:
    """Computable but implausible states of a finished concrete run, in words, from each
    support (:meth:`jaxrotor.model.components.Support.run_warnings`): a ball load above the
    bearing's static capacity estimate, a journal resting near the damper wall. ``start``: the
    supports' observations at the start; ``largest``: the largest of each over the record."""
    out = []
    for name, support in _named_supports(machine):
        out += support.run_warnings(name, _own(start, name), _own(largest, name))
    return out


def node_mass(machine: mc.Machine, node: int) -> float:
    """The mass [kg] the machine carries on ``node`` (its point masses and disks there)."""
    return float(sum(float(m.mass) for m in (*machine.masses, *machine.disks) if m.node == node))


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


def _physical(model: mc.MachineModel, states):
    """Physical states (k, 2n) of model states (the reduction's basis applied, if any)."""
    if model.basis is None:
        return states
    r = model.basis.shape[1]
    return jnp.concatenate([states[:, :r] @ model.basis.T, states[:, r:] @ model.basis.T], axis=1)


def _observe(model: mc.MachineModel, times, states):
    """Channels and diagnostics from sampled model states (vmapped over samples): the
    coordinates, the velocities (``_vx``, ``_vy``), each support's force and the journals'
    eccentricity ratio; the diagnostics also keep each support's own observations."""
    names = mc.coordinate_names(model.machine)
    n = len(names)
    physical = _physical(model, states)
    q, v = physical[:, :n], physical[:, n:]
    channels = {name: q[:, i] for i, name in enumerate(names)}
    channels.update({velocity_name(name): v[:, i] for i, name in enumerate(names)})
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
    diag = {"eccentricity": eps, "max_ball_load": max_load, "finite": finite, "seen": seen}
    return channels, diag


_observe_jit = jax.jit(_observe)


def build_model(system, speed, start_angle=0.0, acceleration=None, law_speed=None):
    """The one model of a system (:func:`jaxrotor.model.machines.as_machine`) at ``speed`` [rad/s]
    (:func:`jaxrotor.model.machine.build_model`)."""
    return mc.build_model(as_machine(system), speed, start_angle, acceleration, law_speed)


def _initial(model: mc.MachineModel, initial_state: str):
    """The model state at rest at the bearing centres ("rest") or at the static equilibrium."""
    if initial_state == "rest":
        return jnp.zeros(2 * model.stiffness.shape[0])
    q, _ = mc.static_equilibrium(model)
    return jnp.concatenate([q, jnp.zeros_like(q)])


def _restrict(model: mc.MachineModel, state):
    """The model state of a physical state (q, v) (:func:`jaxrotor.model.machine._restrict`)."""
    n = state.shape[0] // 2
    return jnp.concatenate([mc._restrict(model, state[:n]), mc._restrict(model, state[n:])])


def _observe_start(model: mc.MachineModel, y):
    """The supports' observations at the model state ``y`` at t = 0."""
    physical = _physical(model, y[None])[0]
    n = physical.shape[0] // 2
    return mc.observe_supports(model, 0.0, physical[:n], physical[n:])


# static in the start only, not the protocol: a new record length reuses the compiled solve
_initial_jit = jax.jit(_initial, static_argnames=("initial_state",))
_restrict_jit = jax.jit(_restrict)
_observe_start_jit = jax.jit(_observe_start)
_build_model_jit = jax.jit(build_model)
_physical_jit = jax.jit(_physical)


# ----------------------------------------------------------------------------- public API


def simulate(
    system,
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
      system: a :class:`jaxrotor.Machine` (:func:`jaxrotor.model.machine_file.load`,
        :mod:`jaxrotor.model.machines`) or the paper's :class:`~jaxrotor.SystemParams`
        (:func:`~jaxrotor.paper_parameters`, the paper's rig as a machine).
      speed: shaft speed omega [rad/s], > 0.
      dt: RK4 step [s] (paper: 1e-5).
      transient_periods / transient_seconds: discarded transient (default 500 periods, paper).
      record_seconds: recorded duration [s]; sample_rate: output rate [Hz], 1/(dt n).
      initial_state: ``"equilibrium"`` (at rest at the static equilibrium; the default),
        ``"rest"`` (at rest at the bearing centres) or a physical state array (q, v) such as a
        previous ``result.final_state``. With ``protocol``: None (the default) takes the
        protocol's; a state array is used (the protocol's start is then "given"); a name that
        differs from the protocol's is refused.
      chunk_seconds: simulated time per chunk on the concrete path (memory and progress).
      progress: None (silent, the default) or a callable receiving a
        :class:`SimulationProgress` before the run and after every chunk (the ``jaxrotor``
        command prints them).
      protocol: a ready :class:`Protocol` (required when ``speed`` is traced, e.g. under vmap).
      start_angle: the shaft angle at t = 0 [rad] (the cage and the defect follow it): a previous
        run's ``final_shaft_angle`` continues it without a phase jump.

    On a concrete machine the step is checked twice: it must resolve the defects' lines
    (:func:`check_resolution`) and lie within RK4's stability for the machine's fastest mode
    (:func:`jaxrotor.model.machine.check_step`; parameters of the paper's rig skip this one, whose
    fastest mode allows 100 times its step).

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
    machine = check_system(system)
    if not is_traced((speed, [s.bearing for s in machine.supports if s.defect_kinds()])):
        check_resolution(machine, speed, protocol.dt)
    if not (isinstance(system, SystemParams) or is_traced((speed, machine))):
        mc.check_step(machine, float(speed), protocol.dt)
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
        n = 2 * len(mc.coordinate_names(machine))
        if given_state is None or given_state.shape != (n,):
            raise ParameterError(
                f"initial_state: a state array of shape ({n},) is needed for this "
                f"machine, got {None if given_state is None else given_state.shape}"
            )
    if not is_traced(start_angle) and not np.isfinite(float(start_angle)):
        raise ParameterError(f"start_angle = {start_angle!r}; allowed: a finite angle [rad]")
    start_angle = jnp.asarray(start_angle, dtype=float)
    params = system if isinstance(system, SystemParams) else None
    if is_traced((system, speed, given_state, start_angle)):
        times, channels, diagnostics, final = _traced_run(
            system, speed, protocol, given_state, start_angle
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
            machine=as_machine(system),
        )
    return _simulate_chunked(
        system, speed, protocol, chunk_seconds, progress, given_state, start_angle
    )


@partial(jax.jit, static_argnames=("protocol",), inline=True)
def _traced_run(system, speed, protocol: Protocol, given_state, start_angle):
    """(sample times [s] from the start, channels, diagnostics, final physical state) of one run
    as one program: inlined under an enclosing ``jit``, and compiled whole (never op by op) when
    ``simulate`` is called under a bare ``vmap`` or ``jacfwd``."""
    model = build_model(system, speed, start_angle)
    y = (
        _restrict(model, given_state)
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
    return times, channels, diagnostics, _physical(model, states[-1:])[0]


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


def start_state(model: mc.MachineModel, initial_state, given_state=None):
    """(the checked model state a run of ``model`` starts from, the supports' observations
    there) (:func:`check_start`): ``initial_state`` "equilibrium", "rest" or "given" (then the
    physical ``given_state``)."""
    if initial_state == "given":
        y = _restrict_jit(model, given_state)
    else:
        y = _initial_jit(model, initial_state)
    return y, check_start(model, y, initial_state)


def check_start(model: mc.MachineModel, y, mode: str) -> dict:
    """Raise :class:`InvalidStart` unless the model state ``y`` is finite and every support can
    start there (:meth:`jaxrotor.model.components.Support.start_problem`: a journal inside its
    clearance); returns the supports' observations there."""
    y = np.asarray(y)
    seen = {k: np.asarray(v) for k, v in _observe_start_jit(model, y).items()}
    for name, support in _named_supports(model.machine):
        problem = support.start_problem(name, _own(seen, name), mode == "given")
        if problem is not None:
            raise InvalidStart(problem, y)
    if not np.all(np.isfinite(y)):
        raise InvalidStart("the static equilibrium solve did not converge (non-finite state)", y)
    return seen


def _simulate_chunked(
    system,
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
    model = _build_model_jit(system, speed, start_angle)
    machine = model.machine
    y, seen_start = start_state(model, p.initial_state, given_state)
    chunk = max(round(chunk_seconds / (p.dt * p.steps_per_sample)), 1)
    steps_done = 0
    n_trans_samples = p.transient_steps // p.steps_per_sample
    pieces, largest = [], {}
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
            diag = _first(diag, take)
            times = _sample_times(p, step0, take, np)
            _check_chunk(model, speed, p, y, times, states, diag)
            y = np.asarray(states)[take - 1] if take < chunk else y_end
            if phase == "record":
                pieces.append((times, {k: np.asarray(c)[:take] for k, c in channels.items()}))
                for k, x in diag["seen"].items():
                    largest[k] = max(largest.get(k, -np.inf), float(np.max(x)))
            done += take
            steps_done += take * p.steps_per_sample
            report(phase, steps_done)
    times = np.concatenate([np.asarray(t) for t, _ in pieces])
    channels = {k: np.concatenate([np.asarray(c[k]) for _, c in pieces]) for k in pieces[0][1]}
    eps = [v for k, v in largest.items() if k.endswith("_eccentricity_ratio")]
    loads = [v for k, v in largest.items() if k.endswith("_max_ball_load")]
    diagnostics = {
        "max_eccentricity_ratio": float(max(eps)) if eps else None,
        "max_ball_load": float(max(loads)) if loads else 0.0,
        "finite": True,
    }
    notes = plausibility_warnings(machine, seen_start, largest)
    for note in notes:
        warnings.warn(note, PlausibilityWarning, stacklevel=3)
    return SimulationResult(
        times - p.transient_seconds,
        channels,
        float(speed),
        system if isinstance(system, SystemParams) else None,
        diagnostics,
        np.asarray(_physical_jit(model, jnp.asarray(y)[None]))[0],
        p,
        tuple(notes),
        float(start_angle),
        machine,
    )


def _first(tree, take: int):
    """The first ``take`` samples of every array of ``tree``, on the host."""
    return jax.tree.map(lambda d: np.asarray(d)[:take], tree)


def _check_chunk(model: mc.MachineModel, speed, protocol, y_before, times, states, diag):
    """Raise :class:`SimulationDiverged` at the first bad sample of a chunk (model states;
    ``diag`` of :func:`_observe`, cut to the samples kept), naming the likely cause from each
    support (:meth:`jaxrotor.model.components.Support.divergence_causes`)."""
    eps = np.asarray(diag["eccentricity"])
    loads = np.asarray(diag["max_ball_load"])
    finite = np.asarray(diag["finite"])
    bad = (~finite) | (eps >= 1.0) | ~(loads < MAX_PHYSICAL_BALL_LOAD)
    if not bad.any():
        return
    i = int(np.argmax(bad))
    t_bad = float(times[i])
    machine = model.machine
    model_good = np.asarray(states[i - 1] if i > 0 else y_before)
    last_good = np.asarray(_physical_jit(model, jnp.asarray(model_good)[None]))[0]
    names = mc.coordinate_names(machine)
    n = len(names)
    units = channel_units(machine)
    state_txt = ", ".join(f"{nm}={last_good[k]:.3e} {units[nm]}" for k, nm in enumerate(names))
    seen = diag["seen"]
    before = _observe_start_jit(model, jnp.asarray(model_good))
    causes = []
    for name, support in _named_supports(machine):
        at_bad = {k: float(v[i]) for k, v in _own(seen, name).items()}
        good = {k: float(v) for k, v in _own(before, name).items()}
        causes += support.divergence_causes(
            name, good, at_bad, protocol.dt, lambda node: node_mass(machine, node)
        )
    if not finite[i] and not causes:
        causes.append("the state became non-finite (NaN/inf); try a smaller dt")
    cause = "; ".join(causes) if causes else "unknown"
    raise SimulationDiverged(
        f"simulation diverged at t = {t_bad:.6f} s (speed {float(speed):g} rad/s, "
        f"transient included): {cause}. Last good state: {state_txt} "
        f"(velocities {np.array2string(last_good[n:], precision=3)})",
        t_bad,
        last_good,
        cause,
    )
