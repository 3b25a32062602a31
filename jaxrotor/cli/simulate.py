"""``jaxrotor simulate``: one operating point, saved as result.npz, summary.json and plots."""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import platform
import time
from pathlib import Path

from jaxrotor.cli._common import (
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
    eprint,
    non_negative,
    positive,
    record_from_args,
    transient_from_args,
)
from jaxrotor.model.choices import (
    CONTACT_LAWS,
    DEFECT_PROFILES,
    EHL_TABLE_NAMES,
    INITIAL_STATES,
    PROTOCOL,
    SFD_LOCATIONS,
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


def check_spectra(machine, speed: float, protocol, record_seconds: float | None = None) -> None:
    """The record and sample rate must carry the spectra that are reported: a record of at least
    2 shaft periods (lines f apart land 2 bins apart, which the Hann window resolves) and a
    sample rate above twice 3 f_i (the first three defect harmonics below the Nyquist frequency).
    ``record_seconds``: the record as asked for (default: the protocol's)."""
    from jaxrotor.runs.simulate import resolved_line

    shaft_hz = speed / (2 * math.pi)
    least = 2.0 / shaft_hz
    record = protocol.record_seconds if record_seconds is None else record_seconds
    if record < least * (1 - 1e-9):
        raise UsageError(
            f"--record = {record:g} s is too short for the spectra at "
            f"{speed:g} rad/s; allowed: >= {least:.4g} s (2 shaft periods, so that lines f apart "
            "are resolved)"
        )
    label, line = resolved_line(machine, speed)
    label = "3 f_i" if label == "3f_i" else label
    if line > 0 and protocol.sample_rate <= 2 * line:
        raise UsageError(
            f"--sample-rate = {protocol.sample_rate:g} Hz at {speed:g} rad/s puts {label} "
            f"({line:.4g} Hz) above the Nyquist frequency; allowed: > {2 * line:.4g} Hz"
        )


def speed_entry(speed: float) -> dict:
    """summary.json's speed: rad/s, and the same in Hz and rpm."""
    return {"value": speed, "unit": "rad/s", "hz": speed / (2 * math.pi), "rpm": speed / RPM}


def peak_rows(peaks) -> list[dict]:
    """summary.json's rows of :func:`jaxrotor.lines.lattice.line_peaks`' peaks: the paper's label
    (2f_i+f) and the field's (2·BPFI+1×)."""
    from jaxrotor.lines.analysis import parse_line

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


PEAKS_NOTE = (
    "peaks of the Hann-windowed amplitude spectrum, named n f_i +- m f, k Nf_cage +- m f, "
    "b f_b +- c f_cage (the families of the run's defect kinds) when a line "
    "lies within 1.5 bins (bin = 1/record); a named line's frequency and amplitude are then "
    "those of the line itself, from the least-squares fit of the defect's whole lattice of "
    "lines at their exact frequencies (jaxrotor.lines.lattice), with its one-sigma uncertainty "
    "[m] (residual, conditioning and the lattice orders); label null = off the grid (bin "
    "maximum, no uncertainty)"
)


def peak_channels(machine) -> dict:
    """{channel: (the ball bearing whose lines name its peaks, their defect kinds)}: the y of
    each unbalanced disk or mass (named from the reference bearing,
    :func:`jaxrotor.model.machine.reference_bearing`, with every defective bearing's kinds), then
    the y of the node of each defective ball bearing (named from that bearing and its kinds)."""
    from jaxrotor.model import machine as mc

    reference, kinds = mc.reference_bearing(machine)
    if reference is None:
        return {}
    names, lay = mc.coordinate_names(machine), mc.layout(machine)
    y_of = lambda node: names[int(lay.translation(node)[1])]
    faulty = [s for s in machine.supports if s.defect_kinds()]
    every = tuple(dict.fromkeys(k for s in faulty for k in s.defect_kinds())) or kinds
    out = {}
    for body in (*machine.disks, *machine.masses):
        if float(body.unbalance) > 0:
            out.setdefault(y_of(body.node), (reference, every))
    for support in faulty:
        out.setdefault(y_of(support.inner_node()), (support, support.defect_kinds()))
    return out


def machine_channel(machine, requested: str) -> str:
    """The channel a ``--channel`` names on a machine (:func:`jaxrotor.runs.simulate.channel_units`:
    a coordinate, its velocity, a support's force, the journals' eccentricity ratio): the
    flag's default (the paper's ``disk_y``) becomes the first channel of :func:`peak_channels`
    where the machine has no such coordinate; another name must be one of the machine's
    (UsageError otherwise)."""
    from jaxrotor.model import machine as mc
    from jaxrotor.runs.simulate import channel_units

    names = list(channel_units(machine))
    if requested == "disk_y" and requested not in names:
        requested = next(iter(peak_channels(machine)), mc.coordinate_names(machine)[1])
    if requested not in names:
        raise UsageError(f"--channel = {requested!r}; allowed: {', '.join(names)}")
    return requested


def peak_table(machine, channels: dict, time, sample_rate: float, speed: float) -> dict:
    """summary.json's ``peaks``: the labelled largest spectral lines of each channel of
    :func:`peak_channels`, each labelled line measured at its exact frequency
    (:func:`jaxrotor.lines.lattice.line_peaks`), named from that channel's bearing and defect kinds
    (``bearing``: the support's name)."""
    from jaxrotor.lines import lattice
    from jaxrotor.model import machine as mc

    # by identity: a support's leaves may be arrays, which do not hash
    named = {
        id(s): n
        for s, n in zip(mc.nonlinear_supports(machine), mc.support_names(machine), strict=True)
    }
    out: dict = {}
    for channel, (support, kinds) in peak_channels(machine).items():
        found = lattice.line_peaks(
            channels[channel], time, sample_rate, support.bearing, speed, kinds=kinds
        )
        out[channel] = peak_rows(found)
        out.setdefault("bearing", {})[channel] = named.get(id(support), "")
    if not out:
        return {"note": "no ball bearing: no fault lines to name"}
    out["note"] = PEAKS_NOTE
    return out


def frequencies_table(machine, speed: float) -> dict:
    """summary.json's ``characteristic_frequencies_hz``: the reference bearing's
    (:func:`jaxrotor.model.machine.reference_bearing`) values and what each name means, with every
    ball bearing's under ``by_bearing`` (the field's BPFO, BPFI, BSF and FTF of each)."""
    from jaxrotor.lines import analysis
    from jaxrotor.model import machine as mc

    reference, _ = mc.reference_bearing(machine)
    if reference is None:
        return {"note": "no ball bearing"}
    rolling = [
        (name, s)
        for name, s in zip(mc.support_names(machine), mc.nonlinear_supports(machine), strict=True)
        if s.defect_kinds() is not None
    ]
    return {
        **analysis.fault_frequencies(reference.bearing, speed),
        "names": analysis.FREQUENCY_NAMES,
        "bearing": next(name for name, s in rolling if s is reference),
        "by_bearing": {name: analysis.fault_frequencies(s.bearing, speed) for name, s in rolling},
    }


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


def paper_from_args(args):
    """The paper's parameters the flags ask for (validated), centred at --speed with
    --centre-damper."""
    import jaxrotor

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
    return params


def machine_from_args(args):
    """(the machine ``simulate`` runs, the paper's parameters it was built from or None)
    (:func:`jaxrotor.cli._common.machine_from_args` with :func:`paper_from_args`)."""
    from jaxrotor.cli._common import machine_from_args as from_args

    return from_args(args, paper_from_args)


def describe_machine_defects(machine) -> str:
    """'inner@bearing_b 1 mm' or 'healthy': the defects of a machine, in words, for titles."""
    from jaxrotor.model import machine as mc

    named = zip(mc.support_names(machine), mc.nonlinear_supports(machine), strict=True)
    words = [
        f"{d.kind}@{name} {float(d.width) * 1e3:g} mm"
        for name, s in named
        for d in getattr(s, "defects", ())
    ]
    return " + ".join(words) or "healthy"


def run(args: argparse.Namespace) -> int:
    import jax
    import numpy as np

    import jaxrotor
    from jaxrotor.files import save_npz, write_json
    from jaxrotor.model import machine as mc
    from jaxrotor.runs.simulate import channel_units

    machine, params = machine_from_args(args)
    reference, kinds = mc.reference_bearing(machine)
    bearing = None if reference is None else reference.bearing
    if bearing is None and args.record is None:
        args.record = PROTOCOL.record_seconds  # no ball bearing: no lattice to resolve
    protocol = protocol_from_args(args, machine, bearing, kinds)
    jaxrotor.check_resolution(machine, args.speed, protocol.dt)
    check_spectra(machine, args.speed, protocol, args.record_used)
    units = channel_units(machine)
    check_request(protocol, len(units) + 2 * len(mc.coordinate_names(machine)))
    out = args.out or default_out()
    args.out_folder = OutputFolder(out)
    steps = protocol.transient_steps + protocol.n_samples * protocol.steps_per_sample
    tag = run_tag(machine, args.speed)
    if not args.quiet:
        eprint(f"jaxrotor simulate: {tag}, {steps:.3g} RK4 steps of {protocol.dt:g} s")
    start = time.perf_counter()
    result = jaxrotor.simulate(
        machine,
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
        "machine": {
            "name": machine.name,
            "file": None if args.machine is None else str(args.machine),
            "defects": describe_machine_defects(machine),
        },
        "speed": speed_entry(args.speed),
        "parameters": jaxrotor.describe(machine),
        **({} if params is None else {"paper_parameters": jaxrotor.describe(params)}),
        "protocol": protocol.as_dict() | {"transient": args.transient_used.as_dict()},
        "characteristic_frequencies_hz": frequencies_table(machine, args.speed),
        "diagnostics": result.diagnostics,
        "warnings": list(result.warnings),
        "channels": result.summary(),
        "peaks": peak_table(
            machine, result.channels, result.absolute_time, result.sample_rate, args.speed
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
    if args.plot and reference is not None:
        healthy = None
        if args.healthy_overlay:
            args.status.text = "the run finished; simulating the healthy bearing for the overlay"
            healthy = jaxrotor.simulate(mc.healthy(machine), args.speed, protocol=protocol)
        plot_run(result, machine, args.speed, out, healthy)
        written += ["spectrum.png", "time_frequency.png", "orbit.png"]
    elif args.plot:
        eprint("jaxrotor simulate: no ball bearing, so no fault lines: no plots written")
    print(
        f"jaxrotor simulate: wrote {', '.join(written)} in {out} ({wall:.1f} s, "
        f"{1e6 * wall / max(steps, 1):.1f} us/step)"
    )
    return 0


def run_tag(machine, speed: float) -> str:
    """'100 rad/s, inner@bearing_b 1 mm, paper (SFD none)': a run in words, for titles."""
    return f"{speed:g} rad/s, {describe_machine_defects(machine)}, {machine.name}"


def orbit_bodies(machine) -> list[tuple[str, str]]:
    """(coordinate prefix, words) of the orbits a run draws: each unbalanced disk or mass, then
    the node each nonlinear support carries (a bearing's shaft node, a damper's journal), each
    once, at most four."""
    from jaxrotor.model import machine as mc

    nodes = mc.node_names(machine)
    carried = dict(
        zip(
            (s.inner_node() for s in mc.nonlinear_supports(machine)),
            mc.support_names(machine),
            strict=True,
        )
    )
    wanted = [b.node for b in (*machine.disks, *machine.masses) if float(b.unbalance) > 0]
    wanted += list(carried)
    words = lambda n: (
        nodes[n].replace("_", " ")
        + (f" ({carried[n]})" if n in carried and carried[n] not in nodes[n] else "")
    )
    return [(nodes[n], words(n)) for n in dict.fromkeys(wanted)][:4]


def plot_run(result, machine, speed, out: Path, healthy=None) -> None:
    """``spectrum.png`` (log amplitude, n f_i cursors and sidebands, the fault band shaded, the
    healthy run beneath if given), ``time_frequency.png`` (a long window beside a few-ms window
    that resolves the impacts) and ``orbit.png`` (each unbalanced body and supported node) of
    the first channel of :func:`peak_channels`, named from its bearing. Atomic writes."""
    import numpy as np

    from jaxrotor import plots
    from jaxrotor.files import save_figure
    from jaxrotor.lines import analysis, lattice

    channel, (support, kinds) = next(iter(peak_channels(machine).items()))
    bearing = support.bearing
    fr = analysis.fault_frequencies(bearing, speed)
    base = plots.fault_base_frequency(bearing, speed, kinds)
    x = np.asarray(result.channels[channel])
    f, a = analysis.amplitude_spectrum(x, result.sample_rate)
    t = np.asarray(result.absolute_time)
    peaks = lattice.line_peaks(x, t, result.sample_rate, bearing, speed, kinds=kinds)
    tag = run_tag(machine, speed)
    reference = None
    if healthy is not None:
        hf, ha = analysis.amplitude_spectrum(
            np.asarray(healthy.channels[channel]), result.sample_rate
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
        title=f"{channel.replace('_', ' ')} displacement - {tag}",
        log=True,
        cursors=plots.fault_cursors(bearing, speed, kinds=kinds),
        reference=reference,
        band=(0.5 * base, min(4.5 * base, f_max)),
        channel=channel,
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
        long, ax=axes[0], f_max=20 * fr["f"], title=f"the lines: {channel}, {tag}", log=True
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
    bodies = orbit_bodies(machine)
    fig, axes = plots.new_figure(1, len(bodies), figsize=(4.2 * len(bodies), 4.2), squeeze=False)
    for ax, (name, words) in zip(axes[0], bodies, strict=True):
        cx, cy = result.channels[f"{name}_x"], result.channels[f"{name}_y"]
        _, (xs, ys) = analysis.poincare_section(t, [cx, cy], speed)
        plots.plot_orbit(cx, cy, ax=ax, section=(xs, ys), title=f"{words} orbit")
    fig.suptitle(tag, fontsize=9)
    fig.tight_layout()
    save_figure(fig, out / "orbit.png")
