"""``jaxrotor simulate``: one operating point, saved as ``result.npz`` and ``summary.json``."""

from __future__ import annotations

import argparse
import datetime as _dt
import platform
import time
from pathlib import Path

from ._common import ProgressPrinter, eprint, non_negative_float, positive_float

HELP = "simulate one operating point and save the response"


def add_parser(sub) -> None:
    sim = sub.add_parser(
        "simulate",
        help=HELP,
        description="Simulate one speed with the paper's parameters (changed by the flags) and "
        "write result.npz and summary.json. With no flags: the paper's default case "
        "(100 rad/s, 1 mm defect, no damper, 500 transient periods).",
    )
    sim.add_argument(
        "--speed", type=positive_float, default=100.0, help="shaft speed [rad/s] (100)"
    )
    sim.add_argument(
        "--defect-width",
        type=non_negative_float,
        default=1.0e-3,
        help="inner-race defect width L on bearing B [m] (1e-3; 0 = healthy)",
    )
    sim.add_argument(
        "--sfd",
        choices=["none", "A", "B"],
        default="none",
        help="squeeze-film damper under bearing A (healthy), B (faulty) or none",
    )
    group = sim.add_mutually_exclusive_group()
    group.add_argument(
        "--transient-periods",
        type=non_negative_float,
        default=None,
        help="discarded transient in shaft periods (default 500, the paper's)",
    )
    group.add_argument(
        "--transient-seconds", type=non_negative_float, default=None, help="discarded transient [s]"
    )
    sim.add_argument("--record", type=positive_float, default=1.0, help="recorded time [s] (1.0)")
    sim.add_argument(
        "--sample-rate",
        type=positive_float,
        default=10_000.0,
        help="output sample rate [Hz] (10000; must be 1/(dt n))",
    )
    sim.add_argument("--dt", type=positive_float, default=1.0e-5, help="RK4 time step [s] (1e-5)")
    sim.add_argument(
        "--ehl-table",
        choices=["coarse", "fine"],
        default="fine",
        help="EHL load table: fine (16 384 nodes; the default, fastest on a CPU) or "
        "coarse (1 024 nodes + a Halley step); equal to 1e-12",
    )
    sim.add_argument(
        "--contact-law",
        choices=["ehl", "hertz"],
        default="ehl",
        help="ball contact: Hertz with EHL films in series (paper) or dry Hertz",
    )
    sim.add_argument(
        "--defect-profile",
        choices=["rectangular", "smooth"],
        default="rectangular",
        help="rectangular window (paper, Eq. 17) or smooth geometric entry/exit",
    )
    sim.add_argument("--n-balls", type=int, default=8, help="number of balls (8, assumed)")
    sim.add_argument(
        "--centre-damper",
        action="store_true",
        help="offset the retainer spring so the static journal sits at the centre",
    )
    sim.add_argument(
        "--initial-state",
        choices=["equilibrium", "rest"],
        default="equilibrium",
        help="start at rest at the static equilibrium (default) or at the centres",
    )
    sim.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output folder (default: ./results/simulate-<date-time>)",
    )
    sim.add_argument(
        "--plot",
        action="store_true",
        help="also write spectrum.png, time_frequency.png and orbit.png",
    )
    sim.add_argument("--quiet", action="store_true", help="no progress lines")
    sim.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    import jax
    import numpy as np

    import jaxrotor

    from .. import analysis
    from ..files import save_npz, write_json

    params = jaxrotor.paper_parameters(
        sfd_location=args.sfd,
        defect_width=args.defect_width,
        n_balls=args.n_balls,
        contact_law=args.contact_law,
        defect_profile=args.defect_profile,
        ehl_table=args.ehl_table,
    )
    try:
        jaxrotor.validate(params)
        protocol = jaxrotor.make_protocol(
            args.speed,
            dt=args.dt,
            transient_periods=args.transient_periods,
            transient_seconds=args.transient_seconds,
            record_seconds=args.record,
            sample_rate=args.sample_rate,
            initial_state=args.initial_state,
        )
        if args.centre_damper:
            params = jaxrotor.centre_damper(params, args.speed)
    except jaxrotor.ParameterError as err:
        eprint(f"jaxrotor simulate: error: {err}")
        return 2
    out = args.out or Path("results") / _dt.datetime.now().strftime("simulate-%Y%m%d-%H%M%S")
    out.mkdir(parents=True, exist_ok=True)
    steps = protocol.transient_steps + protocol.n_samples * protocol.steps_per_sample
    if not args.quiet:
        eprint(
            f"jaxrotor: {args.speed:g} rad/s, defect {args.defect_width:g} m, SFD {args.sfd}, "
            f"{steps:.3g} RK4 steps of {protocol.dt:g} s"
        )
    start = time.perf_counter()
    try:
        result = jaxrotor.simulate(
            params,
            args.speed,
            protocol=protocol,
            progress=None if args.quiet else ProgressPrinter(),
        )
    except jaxrotor.SimulationDiverged as err:
        eprint(f"jaxrotor simulate: {err}")
        return 1
    wall = time.perf_counter() - start

    freqs = jaxrotor.characteristic_frequencies(params.bearing, args.speed)
    summary = {
        "command": "jaxrotor " + " ".join(args.argv),
        "created": _dt.datetime.now().isoformat(timespec="seconds"),
        "speed": {"value": args.speed, "unit": "rad/s", "hz": args.speed / (2 * np.pi)},
        "parameters": jaxrotor.describe(params),
        "protocol": protocol.as_dict(),
        "characteristic_frequencies_hz": {k: float(v) for k, v in freqs._asdict().items()},
        "diagnostics": {
            k: (bool(v) if isinstance(v, (bool, np.bool_)) else float(v))
            for k, v in result.diagnostics.items()
        },
        "channels": result.summary(),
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
    summary["peaks"] = {}
    for channel in ("disk_y", "station_b_y"):
        f, a = analysis.amplitude_spectrum(result.channels[channel], result.sample_rate)
        summary["peaks"][channel] = [
            {"frequency_hz": pk.frequency, "amplitude_m": pk.amplitude, "label": pk.label}
            for pk in analysis.label_peaks(f, a, params.bearing, args.speed, count=12)
        ]
    summary["peaks"]["note"] = (
        "Hann-windowed amplitude spectrum; labels n f_i +- m f, k Nf_cage "
        "within 1.5 bins (bin = 1/record); label null = off the grid"
    )
    import json

    arrays = {
        "time": np.asarray(result.time),
        **{k: np.asarray(v) for k, v in result.channels.items()},
    }
    save_npz(out / "result.npz", **arrays, summary_json=json.dumps(summary))
    write_json(out / "summary.json", summary, indent=2)
    print(
        f"jaxrotor: wrote {out / 'result.npz'} and {out / 'summary.json'} "
        f"({wall:.1f} s, {1e6 * wall / max(steps, 1):.1f} us/step)"
    )
    if args.plot:
        plot_run(result, params, args.speed, out)
        print(
            f"jaxrotor: wrote {out / 'spectrum.png'}, {out / 'time_frequency.png'}, "
            f"{out / 'orbit.png'}"
        )
    return 0


def plot_run(result, params, speed, out: Path) -> None:
    """``spectrum.png``, ``time_frequency.png`` and ``orbit.png`` of the disk (atomic writes)."""
    import numpy as np

    from .. import analysis, plots
    from ..files import save_figure

    fr = analysis.fault_frequencies(params.bearing, speed)
    x = np.asarray(result.channels["disk_y"])
    f, a = analysis.amplitude_spectrum(x, result.sample_rate)
    peaks = analysis.label_peaks(f, a, params.bearing, speed, count=12)
    tag = (
        f"{speed:g} rad/s, L = {float(params.defect.width) * 1e3:g} mm, "
        f"SFD {params.damper.location}"
    )
    fig, ax = plots.new_figure()
    plots.plot_spectrum(
        f,
        a,
        peaks,
        ax=ax,
        f_max=min(14 * fr["f_i"], float(f[-1])),
        shaft_hz=fr["f"],
        title=f"disk vertical displacement - {tag}",
    )
    fig.tight_layout()
    save_figure(fig, out / "spectrum.png")
    tf = analysis.stft(
        x, result.sample_rate, window_seconds=min(0.1, 0.5 * result.protocol.record_seconds)
    )
    fig, ax = plots.new_figure()
    plots.plot_time_frequency(
        tf, ax=ax, f_max=20 * fr["f"], shaft_hz=fr["f"], title=f"disk vertical displacement - {tag}"
    )
    fig.tight_layout()
    save_figure(fig, out / "time_frequency.png")
    t = np.asarray(result.absolute_time)
    _, (xs, ys) = analysis.poincare_section(
        t, [result.channels["disk_x"], result.channels["disk_y"]], speed
    )
    fig, ax = plots.new_figure()
    plots.plot_orbit(
        result.channels["disk_x"],
        result.channels["disk_y"],
        ax=ax,
        section=(xs, ys),
        title=f"disk orbit - {tag}",
    )
    fig.tight_layout()
    save_figure(fig, out / "orbit.png")
