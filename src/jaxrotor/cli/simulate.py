"""``jaxrotor simulate``: one operating point, saved as result.npz, summary.json and plots."""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import platform
import time
from pathlib import Path

from ..choices import (
    CONTACT_LAWS,
    DEFECT_PROFILES,
    EHL_TABLE_NAMES,
    INITIAL_STATES,
    PROTOCOL,
    SFD_LOCATIONS,
)
from ._common import (
    RPM,
    OutputFolder,
    ProgressPrinter,
    UsageError,
    add_defect_flag,
    add_film_flag,
    add_machine_flag,
    add_record_flag,
    add_transient_flags,
    apply_defects,
    check_request,
    counting,
    damper_model_kwargs,
    describe_defects,
    eprint,
    load_machine,
    non_negative,
    positive,
    record_from_args,
    transient_from_args,
)

HELP = "simulate one operating point and save the response"
PEAK_CHANNELS = ("disk_y", "station_a_y", "station_b_y")  # the stations with a defect only


def add_parser(sub, common) -> None:
    sim = sub.add_parser(
        "simulate",
        help=HELP,
        parents=[common],
        description="Simulate one speed with the paper's parameters (changed by the flags) and "
        "write result.npz, summary.json and the plots. With no flags: the paper's default case "
        "(100 rad/s, 1 mm defect, no damper), after the settled transient.",
    )
    sim.add_argument("--speed", type=positive("rad/s"), default=100.0, help="shaft speed [rad/s]")
    sim.add_argument(
        "--defect-width",
        type=non_negative("m"),
        default=1.0e-3,
        help="defect width L [m] (of the paper's inner-race defect on bearing B, or the "
        "default of each --defect); 0 = healthy",
    )
    sim.add_argument(
        "--sfd",
        choices=SFD_LOCATIONS,
        default="none",
        help="squeeze-film damper under bearing A, B (the one with the paper's defect) or none",
    )
    add_transient_flags(sim)
    add_record_flag(sim)
    sim.add_argument(
        "--sample-rate",
        type=positive("Hz"),
        default=PROTOCOL.sample_rate,
        help="output sample rate [Hz]; must be 1/(dt n) for an integer n",
    )
    sim.add_argument("--dt", type=positive("s"), default=PROTOCOL.dt, help="RK4 time step [s]")
    sim.add_argument(
        "--ehl-table",
        choices=EHL_TABLE_NAMES,
        default="fine",
        help="EHL load table: fine (16 384 nodes, fastest on a CPU) or coarse "
        "(1 024 nodes + a Halley step); equal to 1e-12",
    )
    sim.add_argument(
        "--contact-law",
        choices=CONTACT_LAWS,
        default="ehl",
        help="ball contact: Hertz with EHL films in series (paper) or dry Hertz",
    )
    sim.add_argument(
        "--defect-profile",
        choices=DEFECT_PROFILES,
        default="rectangular",
        help="rectangular window (paper, Eq. 17) or smooth geometric entry/exit",
    )
    sim.add_argument("--n-balls", type=counting(3), default=8, help="number of balls (assumed)")
    add_defect_flag(sim)
    add_film_flag(sim)
    sim.add_argument(
        "--centre-damper",
        action="store_true",
        help="offset the retainer spring so the static journal sits at the centre",
    )
    sim.add_argument(
        "--initial-state",
        choices=INITIAL_STATES,
        default="equilibrium",
        help="start at rest at the static equilibrium or at the bearing centres",
    )
    sim.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output folder (default: ./results/simulate-<date-time>)",
    )
    sim.add_argument(
        "--plot",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="write spectrum.png, time_frequency.png and orbit.png",
    )
    sim.add_argument(
        "--healthy-overlay",
        action="store_true",
        help="also simulate the healthy bearing (L = 0) and draw its spectrum beneath "
        "(doubles the run time)",
    )
    sim.add_argument("--quiet", action="store_true", help="no progress lines")
    add_machine_flag(sim)
    sim.set_defaults(run=run)


def check_spectra(params, speed: float, protocol, record_seconds: float | None = None) -> None:
    """The record and sample rate must carry the spectra that are reported: a record of at least
    2 shaft periods (lines f apart land 2 bins apart, which the Hann window resolves) and a
    sample rate above twice 3 f_i (the first three defect harmonics below the Nyquist frequency).
    ``record_seconds``: the record as asked for (default: the protocol's)."""
    from ..simulate import resolved_line

    shaft_hz = speed / (2 * math.pi)
    least = 2.0 / shaft_hz
    record = protocol.record_seconds if record_seconds is None else record_seconds
    if record < least * (1 - 1e-9):
        raise UsageError(
            f"--record = {record:g} s is too short for the spectra at "
            f"{speed:g} rad/s; allowed: >= {least:.4g} s (2 shaft periods, so that lines f apart "
            "are resolved)"
        )
    label, line = resolved_line(params, speed)
    label = "3 f_i" if label == "3f_i" else label
    if protocol.sample_rate <= 2 * line:
        raise UsageError(
            f"--sample-rate = {protocol.sample_rate:g} Hz at {speed:g} rad/s puts {label} "
            f"({line:.4g} Hz) above the Nyquist frequency; allowed: > {2 * line:.4g} Hz"
        )


def speed_entry(speed: float) -> dict:
    """summary.json's speed: rad/s, and the same in Hz and rpm."""
    return {"value": speed, "unit": "rad/s", "hz": speed / (2 * math.pi), "rpm": speed / RPM}


def peak_rows(peaks) -> list[dict]:
    """summary.json's rows of :func:`jaxrotor.analysis.line_peaks`' peaks: the paper's label
    (2f_i+f) and the field's (2·BPFI+1×)."""
    from ..analysis import parse_line

    return [
        {
            "frequency_hz": pk.frequency,
            "amplitude_m": pk.amplitude,
            "uncertainty": pk.uncertainty,  # one-sigma, m (null: a bin maximum)
            "label": pk.label,
            "field_label": None if pk.label is None else parse_line(pk.label).field_label,
            "measured": "at the line frequency" if pk.exact else "bin maximum",
        }
        for pk in peaks
    ]


def peak_table(channels: dict, time, sample_rate: float, bearing, speed: float, defects) -> dict:
    """The labelled largest spectral lines of the disk and of each station with a defect
    (summary.json's ``peaks``): each labelled line measured at its exact frequency
    (:func:`jaxrotor.analysis.line_peaks`), named from the line families of the ``defects``
    (:func:`jaxrotor.all_defects` of the run's parameters)."""
    from .. import analysis

    kinds = tuple(dict.fromkeys(d.kind for d in defects))
    stations = {f"station_{d.bearing.lower()}_y" for d in defects}
    out = {}
    for channel in PEAK_CHANNELS:
        if channel not in channels or (channel.startswith("station") and channel not in stations):
            continue
        out[channel] = peak_rows(
            analysis.line_peaks(channels[channel], time, sample_rate, bearing, speed, kinds=kinds)
        )
    out["note"] = (
        "peaks of the Hann-windowed amplitude spectrum, named n f_i +- m f, k Nf_cage +- m f, "
        "b f_b +- c f_cage (the families of the run's defect kinds) when a line "
        "lies within 1.5 bins (bin = 1/record); a named line's frequency and amplitude are then "
        "those of the line itself, from the least-squares fit of the defect's whole lattice of "
        "lines at their exact frequencies (jaxrotor.lattice), with its one-sigma uncertainty "
        "[m] (residual, conditioning and the lattice orders); label null = off the grid (bin "
        "maximum, no uncertainty)"
    )
    return out


def frequencies_table(bearing, speed: float) -> dict:
    """summary.json's ``characteristic_frequencies_hz``: the values and what each name means."""
    from .. import analysis

    return {**analysis.fault_frequencies(bearing, speed), "names": analysis.FREQUENCY_NAMES}


def protocol_from_args(args, system, bearing, kinds=("inner",)):
    """The run's :class:`jaxrotor.Protocol` from the protocol flags, for ``system`` (parameters
    or a machine) whose defective ``bearing`` has defects of ``kinds``; ``args.transient_used``
    keeps the transient and why (summary.json)."""
    import jaxrotor

    args.transient_used = transient_from_args(args, system, [args.speed])
    args.record_used = record_from_args(args, bearing, [args.speed], kinds)
    return jaxrotor.make_protocol(
        args.speed,
        dt=args.dt,
        transient_seconds=args.transient_used.seconds,
        record_seconds=args.record_used,
        sample_rate=args.sample_rate,
        initial_state=args.initial_state,
    )


def default_out() -> Path:
    """./results/simulate-<date-time>."""
    return Path("results") / _dt.datetime.now().strftime("simulate-%Y%m%d-%H%M%S")


def reference_bearing(machine):
    """(the ball bearing whose lines name the peaks, its defect kinds): the first defective one,
    else the first; (None, ()) without a ball bearing."""
    from .. import machine as mc

    return mc.reference_bearing(machine)


def machine_peak_channels(machine) -> list[str]:
    """The channels whose peaks a machine run reports: the y of each unbalanced disk or mass,
    then of each node that carries a defective ball bearing (each once)."""
    from .. import machine as mc

    names = mc.coordinate_names(machine)
    lay = mc.layout(machine)
    y_of = lambda node: names[int(lay.translation(node)[1])]
    faulty = [s for s in machine.supports if s.defect_kinds()]
    wanted = [y_of(d.node) for d in (*machine.disks, *machine.masses) if float(d.unbalance) > 0]
    wanted += [y_of(s.node) for s in faulty]
    return list(dict.fromkeys(wanted))


def machine_channel(machine, requested: str) -> str:
    """The coordinate a ``--channel`` names on a machine: the flag's default (the paper's
    ``disk_y``) becomes the first channel of :func:`machine_peak_channels` where the machine has
    no such coordinate; another name must be one of the machine's (UsageError otherwise)."""
    from .. import machine as mc
    from ._common import UsageError

    names = mc.coordinate_names(machine)
    if requested == "disk_y" and requested not in names:
        requested = (machine_peak_channels(machine) or [names[1]])[0]
    if requested not in names:
        raise UsageError(f"--channel = {requested!r}; allowed: {', '.join(names)}")
    return requested


def machine_peak_table(machine, channels: dict, time, sample_rate: float, speed: float) -> dict:
    """summary.json's ``peaks`` of a machine run: the labelled largest lines of the y of each
    unbalanced disk or mass and of each node that carries a defective ball bearing, named from
    that bearing's geometry and defect kinds (:func:`jaxrotor.analysis.line_peaks`)."""
    from .. import analysis

    reference, kinds = reference_bearing(machine)
    if reference is None:
        return {"note": "no ball bearing: no fault lines to name"}
    out = {}
    for channel in machine_peak_channels(machine):
        out[channel] = peak_rows(
            analysis.line_peaks(
                channels[channel], time, sample_rate, reference.bearing, speed, kinds=kinds
            )
        )
    out["note"] = (
        "as jaxrotor simulate's peaks, named from the defective bearing's geometry "
        f"(node {reference.node})"
    )
    return out


def run_machine(args: argparse.Namespace) -> int:
    """``simulate --machine FILE``: the machine's nonlinear response at --speed (RK4, the
    protocol flags as for the paper's machine), written as result.npz and summary.json."""
    import numpy as np

    import jaxrotor
    from jaxrotor import machine as mc

    from ..files import save_npz, write_json

    machine = load_machine(args)
    reference, kinds = reference_bearing(machine)
    bearing = None if reference is None else reference.bearing
    if bearing is None and args.record is None:
        args.record = PROTOCOL.record_seconds  # no ball bearing: no lattice to resolve
    protocol = protocol_from_args(args, machine, bearing, kinds)
    check_request(protocol, 4 * len(mc.coordinate_names(machine)))
    out = args.out or default_out()
    args.out_folder = OutputFolder(out)
    steps = protocol.transient_steps + protocol.n_samples * protocol.steps_per_sample
    if not args.quiet:
        eprint(
            f"jaxrotor simulate: {machine.name} ({args.machine}), {args.speed:g} rad/s, "
            f"{steps:.3g} RK4 "
            f"steps of {protocol.dt:g} s (one compiled run: no progress lines)"
        )
    start = time.perf_counter()
    n = mc.layout(machine).n_dof
    run = mc.simulate(
        machine,
        args.speed,
        protocol=protocol,
        initial_state=np.zeros(2 * n) if args.initial_state == "rest" else "equilibrium",
    )
    wall = time.perf_counter() - start
    channels = {name: run.states[:, i] for i, name in enumerate(run.coordinates)}
    channels.update({f"{name}_v": run.states[:, n + i] for i, name in enumerate(run.coordinates)})
    record_time = run.time - protocol.transient_seconds
    summary = {
        "command": "jaxrotor " + " ".join(args.argv),
        "created": _dt.datetime.now().isoformat(timespec="seconds"),
        "machine": {"name": machine.name, "file": str(args.machine)},
        "speed": speed_entry(args.speed),
        "parameters": jaxrotor.describe(machine),
        "protocol": protocol.as_dict() | {"transient": args.transient_used.as_dict()},
        "channels": {
            name: {
                "unit": "rad" if "theta" in name else "m",
                "rms": float(np.sqrt(np.mean(x**2))),
                "mean": float(np.mean(x)),
                "peak_to_peak": float(np.ptp(x)),
            }
            for name, x in channels.items()
            if not name.endswith("_v")
        },
        "peaks": machine_peak_table(machine, channels, run.time, protocol.sample_rate, args.speed),
        "run": {"wall_seconds": wall, "rk4_steps": steps, "jaxrotor": jaxrotor.__version__},
    }
    arrays = {"time": record_time, **channels}
    save_npz(out / "result.npz", **arrays, summary_json=json.dumps(summary))
    write_json(out / "summary.json", summary, indent=2)
    print(f"jaxrotor simulate: wrote result.npz, summary.json in {out} ({wall:.1f} s)")
    return 0


def run(args: argparse.Namespace) -> int:
    import jax
    import numpy as np

    import jaxrotor

    from ..files import save_npz, write_json

    if args.machine is not None:
        return run_machine(args)

    params = jaxrotor.paper_parameters(
        sfd_location=args.sfd,
        defect_width=args.defect_width,
        n_balls=args.n_balls,
        contact_law=args.contact_law,
        defect_profile=args.defect_profile,
        ehl_table=args.ehl_table,
        **damper_model_kwargs(args),
    )
    params = apply_defects(params, args.defect, args.defect_width, args.defect_profile)
    jaxrotor.validate(params)
    if args.centre_damper:
        params = jaxrotor.centre_damper(params, args.speed)
    from ..params import defect_kinds

    protocol = protocol_from_args(args, params, params.bearing, defect_kinds(params))
    jaxrotor.check_resolution(params, args.speed, protocol.dt)
    check_spectra(params, args.speed, protocol, args.record_used)
    check_request(protocol, 4 * len(jaxrotor.rotor.coordinate_names(params)) + 8)
    out = args.out or default_out()
    args.out_folder = OutputFolder(out)
    steps = protocol.transient_steps + protocol.n_samples * protocol.steps_per_sample
    if not args.quiet:
        eprint(
            f"jaxrotor simulate: {args.speed:g} rad/s, defect {describe_defects(params)}, "
            f"SFD {args.sfd}, "
            f"{steps:.3g} RK4 steps of {protocol.dt:g} s"
        )
    start = time.perf_counter()
    result = jaxrotor.simulate(
        params,
        args.speed,
        protocol=protocol,
        progress=ProgressPrinter(args.status, quiet=args.quiet),
    )
    wall = time.perf_counter() - start
    args.status.text = "the simulation finished; writing its files"
    for note in result.warnings:
        eprint(f"jaxrotor simulate: warning: {note}")
    summary = {
        "command": "jaxrotor " + " ".join(args.argv),
        "created": _dt.datetime.now().isoformat(timespec="seconds"),
        "speed": speed_entry(args.speed),
        "parameters": jaxrotor.describe(params),
        "protocol": protocol.as_dict() | {"transient": args.transient_used.as_dict()},
        "characteristic_frequencies_hz": frequencies_table(params.bearing, args.speed),
        "diagnostics": result.diagnostics,
        "warnings": list(result.warnings),
        "channels": result.summary(),
        "peaks": peak_table(
            result.channels,
            result.absolute_time,
            result.sample_rate,
            params.bearing,
            args.speed,
            jaxrotor.params.all_defects(params),
        ),
        "run": {
            "wall_seconds": wall,
            "rk4_steps": steps,
            "microseconds_per_step": 1e6 * wall / max(steps, 1),
            "jaxrotor": jaxrotor.__version__,
            "jax": jax.__version__,
            "python": platform.python_version(),
            "machine": platform.machine(),
        },
    }
    arrays = {
        "time": np.asarray(result.time),
        **{k: np.asarray(v) for k, v in result.channels.items()},
    }
    save_npz(out / "result.npz", **arrays, summary_json=json.dumps(summary))
    write_json(out / "summary.json", summary, indent=2)
    written = ["result.npz", "summary.json"]
    if args.plot:
        healthy = None
        if args.healthy_overlay:
            args.status.text = "the run finished; simulating the healthy bearing for the overlay"
            healthy = jaxrotor.simulate(
                jaxrotor.params.healthy(params), args.speed, protocol=protocol
            )
        plot_run(result, params, args.speed, out, healthy)
        written += ["spectrum.png", "time_frequency.png", "orbit.png"]
    print(
        f"jaxrotor simulate: wrote {', '.join(written)} in {out} ({wall:.1f} s, "
        f"{1e6 * wall / max(steps, 1):.1f} us/step)"
    )
    return 0


def plot_run(result, params, speed, out: Path, healthy=None) -> None:
    """``spectrum.png`` (log amplitude, n f_i cursors and sidebands, the fault band shaded, the
    healthy run beneath if given), ``time_frequency.png`` (a long window beside a few-ms window
    that resolves the impacts) and ``orbit.png`` (disk, stations, journal). Atomic writes."""
    import numpy as np

    from .. import analysis, plots
    from ..files import save_figure
    from ..params import defect_kinds

    fr = analysis.fault_frequencies(params.bearing, speed)
    kinds = defect_kinds(params)
    base = plots.fault_base_frequency(params.bearing, speed, kinds)
    x = np.asarray(result.channels["disk_y"])
    f, a = analysis.amplitude_spectrum(x, result.sample_rate)
    t = np.asarray(result.absolute_time)
    peaks = analysis.line_peaks(x, t, result.sample_rate, params.bearing, speed, kinds=kinds)
    tag = f"{speed:g} rad/s, {describe_defects(params)}, SFD {params.damper.location}"
    reference = None
    if healthy is not None:
        hf, ha = analysis.amplitude_spectrum(
            np.asarray(healthy.channels["disk_y"]), result.sample_rate
        )
        reference = (hf, ha, "healthy bearings (L = 0)")
    f_max = min(14 * base, float(f[-1]))
    fig, ax = plots.new_figure(figsize=(10, 5))
    plots.plot_spectrum(
        f,
        a,
        peaks,
        ax=ax,
        f_max=f_max,
        title=f"disk vertical displacement - {tag}",
        log=True,
        cursors=plots.fault_cursors(params.bearing, speed, kinds=kinds),
        reference=reference,
        band=(0.5 * base, min(4.5 * base, f_max)),
        channel="disk_y",
    )
    fig.tight_layout()
    save_figure(fig, out / "spectrum.png")
    long = analysis.stft(
        x, result.sample_rate, window_seconds=min(0.1, 0.5 * result.protocol.record_seconds)
    )
    short_window = 0.005  # [s] shorter than a ball pass, so the impacts show
    revolution = 2 * np.pi / speed  # [s]: three of them, so that a load-zone pattern shows
    span = min(max(0.1, 3 * revolution), result.protocol.record_seconds)
    head = x[: max(int(span * result.sample_rate), 4 * int(short_window * result.sample_rate))]
    short = analysis.stft(head, result.sample_rate, window_seconds=short_window, overlap=0.9)
    fig, axes = plots.new_figure(1, 2, figsize=(13, 4.8))
    f_top = min(2000.0, 0.5 * result.sample_rate)
    plots.plot_time_frequency(
        long, ax=axes[0], f_max=20 * fr["f"], title=f"the lines: disk_y, {tag}", log=True
    )
    loaded = (
        f";\nthe inner-race defect meets the load zone once a revolution "
        f"({1e3 * revolution:.1f} ms)"
        if "inner" in kinds
        else ""
    )
    plots.plot_time_frequency(
        short,
        ax=axes[1],
        f_max=f_top,
        log=True,
        title=f"the impacts (the first {1e3 * span:.0f} ms): a ball passes the defect every "
        f"{1e3 / base:.1f} ms{loaded}",
    )
    fig.tight_layout()
    save_figure(fig, out / "time_frequency.png")
    bodies = [("disk", "disk"), ("station_a", "station A"), ("station_b", "station B")]
    if params.damper.location != "none":
        bodies.append(("journal", "damper journal"))
    fig, axes = plots.new_figure(1, len(bodies), figsize=(4.2 * len(bodies), 4.2), squeeze=False)
    for ax, (name, words) in zip(axes[0], bodies, strict=True):
        cx, cy = result.channels[f"{name}_x"], result.channels[f"{name}_y"]
        _, (xs, ys) = analysis.poincare_section(t, [cx, cy], speed)
        plots.plot_orbit(cx, cy, ax=ax, section=(xs, ys), title=f"{words} orbit")
    fig.suptitle(tag, fontsize=9)
    fig.tight_layout()
    save_figure(fig, out / "orbit.png")
