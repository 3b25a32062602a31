"""The model beside the measurement: simulate the measured bearing with each candidate defect,
process the simulated signal exactly as the record
(:func:`jaxrotor.measurement.diagnosis.diagnose`), and say which defect's family structure is
closest to the measured one (docs/diagnosis.md).

The machine is the paper's (Eq. 18, no damper) with the measured bearing's geometry (number of
balls, ball and pitch diameters) in place of the paper's; its other values (clearance, grooves,
oil, the rotor) stay the paper's, since a record does not carry them. The contact is radial (the
model has no contact angle). The simulated signal is the vertical acceleration of the station
under the faulty bearing, from the model's equations of motion at each recorded state (not a
finite difference). A simulated bearing rolls without slip, so its lines sit at the nominal
frequencies, where a measured one sits about 1 % below.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from jaxrotor.errors import ParameterError
from jaxrotor.measurement import diagnosis as dg
from jaxrotor.model.choices import DEFECT_KINDS

KINDS = DEFECT_KINDS  # the model's defect kinds (jaxrotor.model.defects)
FLOOR_DB = -40.0  # a line more than 40 dB under the strongest counts as absent


class BearingGeometry(NamedTuple):
    """A bearing as a record describes it: ``n_balls``, ``ball_diameter`` D_b [m],
    ``pitch_diameter`` d_m [m], ``contact_angle`` [rad]."""

    n_balls: int
    ball_diameter: float
    pitch_diameter: float
    contact_angle: float = 0.0

    def fault_frequencies(self, shaft_hz: float) -> dg.FaultFrequencies:
        return dg.fault_frequencies(
            shaft_hz, self.n_balls, self.ball_diameter, self.pitch_diameter, self.contact_angle
        )


def geometry_from_orders(orders: dict[str, float], pitch_diameter: float) -> BearingGeometry:
    """The geometry that has these fault orders (radial contact): N = BPFO + BPFI orders and
    D_b / d_m = (BPFI - BPFO) / (BPFI + BPFO); the size is ``pitch_diameter`` [m], which orders
    cannot give."""
    o = {k.upper(): float(v) for k, v in orders.items()}
    total = o["BPFO"] + o["BPFI"]
    n = round(total)
    if abs(total - n) > 0.05 or n < 3:
        raise ParameterError(
            f"orders BPFO + BPFI = {total:.4g}, not a whole number of balls: these orders are "
            "not of a radial ball bearing; give the geometry instead"
        )
    ratio = (o["BPFI"] - o["BPFO"]) / total
    return BearingGeometry(n, ratio * pitch_diameter, pitch_diameter, 0.0)


def model_parameters(geometry: BearingGeometry, kind: str, defect_width: float = 1e-3):
    """The paper's parameters, no damper, with ``geometry``'s bearing and a defect of ``kind``
    and ``defect_width`` [m] on bearing B."""
    import dataclasses

    from jaxrotor.model.params import paper_parameters

    if kind not in KINDS:
        raise ParameterError(f"kind = {kind!r}; allowed: {', '.join(KINDS)}")
    p = paper_parameters(
        sfd_location="none",
        defect_kind=kind,
        defect_width=defect_width,
        n_balls=int(geometry.n_balls),
    )
    bearing = dataclasses.replace(
        p.bearing,
        ball_diameter=float(geometry.ball_diameter),
        pitch_diameter=float(geometry.pitch_diameter),
    )
    return dataclasses.replace(p, bearing=bearing)


def simulated_acceleration(
    params,
    shaft_hz: float,
    *,
    transient_periods: float = 100.0,
    record_seconds: float = 1.0,
    sample_rate: float = 50_000.0,
    progress=None,
):
    """``(signal, sample_rate)``: the vertical acceleration [m/s^2] of station B, whose bearing
    carries the defect, simulated at ``shaft_hz`` (RK4, dt 1e-5 s) after ``transient_periods``
    shaft periods (:func:`station_acceleration`)."""
    from jaxrotor.runs.simulate import simulate

    res = simulate(
        params,
        2 * math.pi * shaft_hz,
        transient_periods=transient_periods,
        record_seconds=record_seconds,
        sample_rate=sample_rate,
        progress=progress,
    )
    return station_acceleration(res), res.sample_rate


def station_acceleration(result, coordinate: str = "station_b_y") -> np.ndarray:
    """The acceleration [m/s^2] of one coordinate of a :class:`jaxrotor.SimulationResult` at each
    sample, from the equations of motion at the recorded state (M^-1 f(t, q, v))."""
    import jax
    import jax.numpy as jnp

    from jaxrotor.model import machine as mc
    from jaxrotor.runs.simulate import velocity_name

    machine = result.machine
    names = mc.coordinate_names(machine)
    q = jnp.stack([jnp.asarray(result.channels[n]) for n in names], axis=1)
    v = jnp.stack([jnp.asarray(result.channels[velocity_name(n)]) for n in names], axis=1)
    model = mc.build_model(machine, result.speed, result.start_angle)
    acc = jax.jit(jax.vmap(lambda t, qq, vv: mc.accelerations(model, t, qq, vv)))(
        jnp.asarray(result.absolute_time), q, v
    )
    return np.asarray(acc[:, names.index(coordinate)])


def signature(d: dg.Diagnosis) -> np.ndarray:
    """The family structure of a diagnosis as one vector [dB]: for every family, each harmonic
    and each sideband's level relative to the strongest of them all, read at the family's
    measured line spacing (the nominal where none was found) and clipped at :data:`FLOOR_DB`.
    It holds which family dominates, how its harmonics decay and how strong its sidebands are."""
    freqs, amps = d.envelope_freqs, d.envelope
    df = freqs[1] - freqs[0]
    levels = []
    for m in d.families:
        spacing = m.measured_hz or m.spec.fundamental_hz
        for k in range(1, m.spec.harmonics + 1):
            sides = (0, -1, 1) if m.spec.sideband_hz else (0,)
            for side in sides:
                f = k * spacing + side * m.spec.sideband_hz
                levels.append(amps[dg._peak_index(freqs, amps, f, df)] if f < freqs[-2] else 0.0)
    levels = np.asarray(levels)
    top = max(float(levels.max()), 1e-300)
    return np.clip(20 * np.log10(np.maximum(levels, 1e-300) / top), FLOOR_DB, 0.0)


def structure_distance(a: dg.Diagnosis, b: dg.Diagnosis) -> float:
    """RMS difference [dB] of two diagnoses' :func:`signature` over the entries where either is
    above the floor."""
    sa, sb = signature(a), signature(b)
    keep = (sa > FLOOR_DB) | (sb > FLOOR_DB)
    return float(np.sqrt(np.mean((sa[keep] - sb[keep]) ** 2))) if np.any(keep) else 0.0


class Comparison(NamedTuple):
    """The measured diagnosis beside one simulated per defect ``kind``: ``simulated`` {kind:
    Diagnosis}, ``distance`` {kind: dB}, and the ``closest`` kind."""

    simulated: dict
    distance: dict
    closest: str


def compare(
    measured: dg.Diagnosis,
    geometry: BearingGeometry,
    kinds=KINDS,
    *,
    defect_width: float = 1e-3,
    transient_periods: float = 100.0,
    record_seconds: float = 1.0,
    prewhiten: bool = False,
    slip: float = 0.02,
    progress=None,
) -> Comparison:
    """Simulate each defect of ``kinds`` at the measured shaft speed, diagnose the simulated
    acceleration with the measurement's settings, and rank the kinds by
    :func:`structure_distance` to the measured diagnosis."""
    shaft = measured.fault.shaft
    fault = geometry.fault_frequencies(shaft)
    simulated, distance = {}, {}
    for kind in kinds:
        if progress is not None:
            progress(kind)
        x, rate = simulated_acceleration(
            model_parameters(geometry, kind, defect_width),
            shaft,
            transient_periods=transient_periods,
            record_seconds=record_seconds,
        )
        simulated[kind] = dg.diagnose(x, rate, fault, prewhiten=prewhiten, slip=slip)
        distance[kind] = structure_distance(measured, simulated[kind])
    closest = min(distance, key=lambda k: distance[k])
    return Comparison(simulated, distance, closest)
