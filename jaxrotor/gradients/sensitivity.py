"""Differentiable fault-line objectives and their sensitivities to design parameters.

An objective is the amplitude of named fault lines n f_i ± m f of one channel, measured as the
Hann-windowed projection of the record on exp(-2 pi i f_line t) at the *exact* line frequency
(not the nearest bin): a smooth function of the signal and of every parameter, with no bin
picking, so a line between bins is handled by evaluating it where it is. Records are whole shaft
periods, so leakage from the 1x line vanishes (periodic Hann window); other lines leak by less
than the Hann side-lobes. ``quantity="acceleration"`` scales each line by (2 pi f)^2, as an
accelerometer would read a steady line.

Several speeds combine by their mean or a smooth maximum (log-sum-exp, ``temperature`` relative).
Gradients use forward mode (``jax.jacfwd``): memory does not grow with the number of steps.

A system is a :class:`jaxrotor.Machine` (the lines placed at its reference bearing's
frequencies, :func:`jaxrotor.model.machine.reference_bearing`; leaves by their machine paths,
``supports.2.damper.viscosity``) or the paper's parameters (``damper.viscosity``).
"""

from __future__ import annotations

import dataclasses
import functools
import warnings
from collections.abc import Sequence

import jax
import jax.numpy as jnp
import numpy as np

from jaxrotor.errors import ParameterError
from jaxrotor.lines.analysis import (
    amplitude_spectrum,
    label_peaks,
    line_amplitude,
    line_frequency,
    parse_line,
)
from jaxrotor.model import machine as mc
from jaxrotor.model.choices import OBJECTIVE_QUANTITIES, SPEED_COMBINATIONS
from jaxrotor.model.machines import as_machine, damper_paths
from jaxrotor.model.params import get, replace
from jaxrotor.runs.simulate import Protocol, check_system, make_protocol, simulate


@dataclasses.dataclass(frozen=True)
class FaultLineObjective:
    """J = combine over speeds of sqrt(sum over lines of A_line^2) [m or m/s^2].

    lines: labels such as ("2f_i+f", "2f_i"); channel: a coordinate of the machine (the
    paper's ``station_b_y``; :func:`make_objective` defaults to the reference bearing's node's
    y); speeds [rad/s]; combine: "mean" or "max" (smooth); protocols: one :class:`Protocol` per
    speed (record of whole shaft periods).
    """

    lines: tuple[str, ...]
    channel: str = "station_b_y"
    quantity: str = "displacement"
    speeds: tuple[float, ...] = (100.0,)
    combine: str = "mean"
    temperature: float = 0.05
    protocols: tuple[Protocol, ...] = ()

    def __post_init__(self):
        for label in self.lines:
            parse_line(label)
        if self.quantity not in OBJECTIVE_QUANTITIES:
            raise ParameterError(f"quantity = {self.quantity!r}; allowed: {OBJECTIVE_QUANTITIES}")
        if self.combine not in SPEED_COMBINATIONS:
            raise ParameterError(f"combine = {self.combine!r}; allowed: {SPEED_COMBINATIONS}")
        if self.protocols and len(self.protocols) != len(self.speeds):
            raise ParameterError("one protocol per speed")


def short_protocols(speeds: Sequence[float], bearing, *, transient_seconds=0.1, min_record=0.25):
    """Protocols with records of whole shaft periods on which f_i falls near a bin."""
    from jaxrotor.lines.analysis import bin_aligned_record

    return tuple(
        make_protocol(
            w,
            transient_seconds=transient_seconds,
            record_seconds=bin_aligned_record(w, bearing, min_record)[0],
        )
        for w in speeds
    )


def _bearing(machine: mc.Machine):
    """The geometry (:class:`~jaxrotor.BearingParams`) that places a machine's lines."""
    reference, _ = mc.reference_bearing(machine)
    if reference is None:
        raise ParameterError(f"{machine.name}: no ball bearing, so no fault lines to measure")
    return reference.bearing


def make_objective(
    system,
    lines=None,
    *,
    k_largest: int = 3,
    channel: str | None = None,
    quantity="displacement",
    speeds=(100.0,),
    combine="mean",
    transient_seconds=0.1,
    min_record=0.25,
) -> FaultLineObjective:
    """An objective on named ``lines``, or on the ``k_largest`` fault lines (labels containing
    f_i) of ``channel`` at the first speed for ``system`` (a machine or the paper's parameters;
    chosen once, then fixed). ``channel``: a coordinate (default: the y of the node the
    reference bearing carries, :func:`jaxrotor.model.machine.reference_channel`). On a machine the
    step is checked at each speed (:func:`jaxrotor.model.machine.check_step`)."""
    machine = check_system(system)
    bearing = _bearing(machine)
    channel = mc.reference_channel(machine) if channel is None else channel
    names = mc.coordinate_names(machine)
    if channel not in names:
        raise ParameterError(f"channel = {channel!r}; allowed: {', '.join(names)}")
    protocols = short_protocols(
        speeds, bearing, transient_seconds=transient_seconds, min_record=min_record
    )
    for speed, proto in zip(speeds, protocols, strict=True):
        mc.check_step(machine, float(speed), proto.dt)
    if lines is None:
        res = simulate(system, speeds[0], protocol=protocols[0])
        freqs, amps = amplitude_spectrum(res.channels[channel], res.sample_rate)
        peaks = [
            p
            for p in label_peaks(freqs, amps, bearing, speeds[0], count=40)
            if p.label and "f_i" in p.label and "Nf_cage" not in p.label
        ]
        lines = tuple(str(p.label) for p in peaks[:k_largest])
    return FaultLineObjective(
        tuple(lines),
        channel,
        quantity,
        tuple(float(s) for s in speeds),
        combine,
        protocols=protocols,
    )


def line_amplitudes(result, objective: FaultLineObjective, speed):
    """Amplitudes of the objective's lines in ``result`` (traced or concrete), each at its
    frequency for the run's reference bearing."""
    x = result.channels[objective.channel]
    t = result.time + result.protocol.transient_seconds
    bearing = _bearing(result.machine)
    out = []
    for label in objective.lines:
        freq = line_frequency(label, bearing, speed)  # jnp-safe: traced speeds too
        a = line_amplitude(x, t, freq)
        if objective.quantity == "acceleration":
            a = a * (2.0 * np.pi * freq) ** 2
        out.append(a)
    return jnp.stack(out)


def evaluate(objective: FaultLineObjective, system, *, return_details=False):
    """J(system) [m or m/s^2] (a machine or the paper's parameters); differentiable with
    respect to every leaf."""
    protocols = objective.protocols
    if not protocols:
        protocols = short_protocols(objective.speeds, _bearing(as_machine(system)))
    per_speed, details = [], []
    for speed, proto in zip(objective.speeds, protocols, strict=True):
        res = simulate(system, speed, protocol=proto)
        amps = line_amplitudes(res, objective, speed)
        per_speed.append(jnp.sqrt(jnp.sum(amps**2)))
        details.append((res, amps))
    per_speed = jnp.stack(per_speed)
    if objective.combine == "mean":
        value = jnp.mean(per_speed)
    else:  # smooth maximum, temperature relative to the mean
        scale = objective.temperature * jnp.mean(per_speed)
        value = scale * jax.scipy.special.logsumexp(per_speed / scale) - scale * jnp.log(
            len(per_speed)
        )
    return (value, per_speed, details) if return_details else value


@dataclasses.dataclass
class Sensitivity:
    value: float  # J
    gradient: dict  # {path: dJ/dp} [J unit / p unit]
    normalized: dict  # {path: d ln J / d ln p} [-]
    finite_difference: dict | None  # {path: (fd at h, fd at h/4)} when checked
    warnings: list


def _value_at(values, system, objective: FaultLineObjective, wrt: tuple[str, ...]):
    """J with the leaves ``wrt`` set to ``values``."""
    q = system
    for i, path in enumerate(wrt):
        q = replace(q, path, values[i])
    return evaluate(objective, q)


# module-level programs with the parameters an argument: a second call (other values, the same
# objective and layout) reuses the compiled program instead of tracing a new closure
_value = jax.jit(_value_at, static_argnames=("objective", "wrt"))


@functools.partial(jax.jit, static_argnames=("objective", "wrt"))
def _gradient(values, system, objective, wrt):
    """(dJ/d values, J) from one evaluation: J is the jacfwd's aux output, without a tangent."""

    def value_twice(v):
        j = _value_at(v, system, objective, wrt)
        return j, j

    return jax.jacfwd(value_twice, has_aux=True)(values)


def sensitivities(
    objective: FaultLineObjective,
    system,
    wrt=None,
    *,
    check=True,
    relative_step=1e-3,
    tolerance=0.05,
) -> Sensitivity:
    """Gradient of J with respect to the leaves ``wrt`` of ``system`` (forward mode; paths,
    default the damper's clearance, retainer stiffness and viscosity,
    :func:`jaxrotor.model.machines.damper_paths`; a shaft element's diameter or a support's
    stiffness as well), and d ln J / d ln p.

    With ``check``, central finite differences at two relative steps (h and h/4) are also computed;
    if they disagree with each other by more than ``tolerance`` the response is probably not a
    single stable periodic orbit (or the record is too short), and a warning says so: the
    gradient then means little.
    """
    wrt = tuple(wrt) if wrt is not None else damper_paths(system)
    values = jnp.array([float(get(system, p)) for p in wrt])
    return checked_gradient(
        lambda v: _gradient(v, system, objective, wrt),
        lambda v: _value(v, system, objective, wrt),
        values,
        wrt,
        check=check,
        relative_step=relative_step,
        tolerance=tolerance,
    )


def checked_gradient(
    gradient, value_of, values, wrt, *, check=True, relative_step=1e-3, tolerance=0.05
) -> Sensitivity:
    """:class:`Sensitivity` of J at the leaves ``wrt`` = ``values``: ``gradient(v)`` gives
    (dJ/dv, J), ``value_of(v)`` J; with ``check`` central differences at relative steps h and
    h/4, and a warning where the two disagree by more than ``tolerance``."""
    jac, value = gradient(values)
    value = float(value)
    grad = {p: float(g) for p, g in zip(wrt, np.asarray(jac), strict=True)}
    norm = {p: grad[p] * float(values[i]) / value for i, p in enumerate(wrt)}
    fd, notes = None, []
    if check:
        fd = {}
        for i, path in enumerate(wrt):
            est = []
            for h in (relative_step, relative_step / 4):
                e = np.zeros(len(wrt))
                e[i] = h * float(values[i])
                est.append(float((value_of(values + e) - value_of(values - e)) / (2 * e[i])))
            fd[path] = tuple(est)
            spread = abs(est[0] - est[1]) / max(abs(est[1]), 1e-300)
            if spread > tolerance:
                notes.append(
                    f"{path}: finite differences at two steps disagree by {100 * spread:.0f} %"
                    " - the response may not be a single stable periodic orbit (multiple "
                    "solutions, chaos, or a transient not yet decayed); the gradient means little"
                )
        for msg in notes:
            warnings.warn(msg, stacklevel=3)
    return Sensitivity(value, grad, norm, fd, notes)
