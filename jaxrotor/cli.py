"""The ``jaxrotor`` command: a thin layer over the API.

    jaxrotor simulate [--speed RAD_S] [--defect-width M] [--sfd none|A|B]
                      [--transient-periods N | --transient-seconds T] [--record S]
                      [--sample-rate HZ] [--out DIR] ...

writes ``DIR/result.npz`` (time and channels, SI units) and ``DIR/summary.json`` (every parameter
with its unit and source, the protocol, RMS and peak-to-peak of each channel, the run time).
Exit status: 0 on success, 2 for bad flags or parameters, 1 if the simulation diverged.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path


def _positive_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number")
    if not (value > 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0")
    return value


def _non_negative_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number")
    if not (value >= 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number >= 0")
    return value


def _parser():
    parser = argparse.ArgumentParser(
        prog="jaxrotor",
        description="Rotor / ball-bearing / squeeze-film-damper simulation with an inner-race "
                    "defect (Zhang et al.), in JAX. SI units: m, s, rad/s, N, Hz.")
    sub = parser.add_subparsers(dest="command", required=True)
    sim = sub.add_parser(
        "simulate", help="simulate one operating point and save the response",
        description="Simulate one speed with the paper's parameters (changed by the flags) and "
                    "write result.npz and summary.json. With no flags: the paper's default case "
                    "(100 rad/s, 1 mm defect, no damper, 500 transient periods).")
    sim.add_argument("--speed", type=_positive_float, default=100.0, help="shaft speed [rad/s] (100)")
    sim.add_argument("--defect-width", type=_non_negative_float, default=1.0e-3,
                     help="inner-race defect width L on bearing B [m] (1e-3; 0 = healthy)")
    sim.add_argument("--sfd", choices=["none", "A", "B"], default="none",
                     help="squeeze-film damper under bearing A (healthy), B (faulty) or none")
    group = sim.add_mutually_exclusive_group()
    group.add_argument("--transient-periods", type=_non_negative_float, default=None,
                       help="discarded transient in shaft periods (default 500, the paper's)")
    group.add_argument("--transient-seconds", type=_non_negative_float, default=None,
                       help="discarded transient [s]")
    sim.add_argument("--record", type=_positive_float, default=1.0, help="recorded time [s] (1.0)")
    sim.add_argument("--sample-rate", type=_positive_float, default=10_000.0,
                     help="output sample rate [Hz] (10000; must be 1/(dt n))")
    sim.add_argument("--dt", type=_positive_float, default=1.0e-5, help="RK4 time step [s] (1e-5)")
    sim.add_argument("--ehl-table", choices=["coarse", "fine"], default="fine",
                     help="EHL load table: fine (16 384 nodes; the default, fastest on a CPU) or "
                          "coarse (1 024 nodes + a Halley step); equal to 1e-12")
    sim.add_argument("--contact-law", choices=["ehl", "hertz"], default="ehl",
                     help="ball contact: Hertz with EHL films in series (paper) or dry Hertz")
    sim.add_argument("--defect-profile", choices=["rectangular", "smooth"], default="rectangular",
                     help="rectangular window (paper, Eq. 17) or smooth geometric entry/exit")
    sim.add_argument("--n-balls", type=int, default=8, help="number of balls (8, assumed)")
    sim.add_argument("--centre-damper", action="store_true",
                     help="offset the retainer spring so the static journal sits at the centre")
    sim.add_argument("--initial-state", choices=["equilibrium", "rest"], default="equilibrium",
                     help="start at rest at the static equilibrium (default) or at the centres")
    sim.add_argument("--out", type=Path, default=None,
                     help="output folder (default: ./results/simulate-<date-time>)")
    sim.add_argument("--plot", action="store_true",
                     help="also write spectrum.png, time_frequency.png and orbit.png")
    sim.add_argument("--quiet", action="store_true", help="no progress lines")
    rep = sub.add_parser(
        "reproduce", help="reproduce the paper's study (Figs. 5-19) and write report.md",
        description="Run every case of the paper's Sec. 3 with its protocol (dt = 1e-5 s, 500 "
                    "transient periods), write the figures and report.md comparing each of the "
                    "paper's numbers with the simulation. --quick shortens the protocol (CI).")
    rep.add_argument("--out", type=Path, default=Path("results") / "reproduce",
                     help="output folder (./results/reproduce)")
    rep.add_argument("--quick", action="store_true",
                     help="0.2 s transient from equilibrium, short records, 5 speeds")
    rep.add_argument("--cpu-devices", type=int, default=None, metavar="N",
                     help="on a CPU, run N cases at once, one per XLA host device (default: one "
                          "per core; ignored when XLA_FLAGS sets the device count)")
    swp = sub.add_parser(
        "sweep", help="vectorized sweep over speeds, defect widths and damper layouts (resumable)",
        description="Run every combination of speeds, defect widths and SFD layouts in vmapped "
                    "batches, writing each case as its batch finishes; rerun the same command to "
                    "resume after an interruption (finished cases are skipped).")
    swp.add_argument("--speeds", required=True, help="START:STOP:COUNT (e.g. 50:250:21) or a list")
    swp.add_argument("--defect-widths", default="1e-3", help="comma-separated widths [m] (1e-3)")
    swp.add_argument("--sfd", default="none", help="comma-separated layouts among none,A,B")
    swp.add_argument("--cpu-devices", type=int, default=None, metavar="N",
                     help="on a CPU, shard each batch over N XLA host devices (default: one per "
                          "core; ignored when XLA_FLAGS sets the device count)")
    grp = swp.add_mutually_exclusive_group()
    grp.add_argument("--transient-periods", type=_non_negative_float, default=None,
                     help="transient in periods of the slowest speed (default 500)")
    grp.add_argument("--transient-seconds", type=_non_negative_float, default=None)
    swp.add_argument("--record", type=_positive_float, default=0.5, help="recorded time [s] (0.5)")
    swp.add_argument("--sample-rate", type=_positive_float, default=10_000.0)
    swp.add_argument("--batch-size", type=int, default=8, help="cases per vmapped batch (8)")
    swp.add_argument("--channel", default="disk_y", help="channel of the combined waterfall")
    swp.add_argument("--out", type=Path, required=True)
    des = sub.add_parser(
        "design", help="tune the damper by gradients to lower fault-line amplitudes",
        description="Optimise damper parameters (log space, within bounds, optax adam) to lower "
                    "the amplitude of fault lines n f_i +- m f, then verify the design by an "
                    "independent re-simulation with the full protocol.")
    des.add_argument("--objective", default=None,
                     help="comma-separated fault lines, e.g. '2f_i+f,2f_i' (default: the k largest)")
    des.add_argument("--k-largest", type=int, default=3, help="k for the default objective (3)")
    des.add_argument("--channel", default="station_b_y",
                     choices=["disk_x", "disk_y", "station_b_x", "station_b_y", "journal_x",
                              "journal_y"], help="measured channel (station_b_y)")
    des.add_argument("--quantity", choices=["displacement", "acceleration"], default="displacement")
    des.add_argument("--speeds", default="100", help="comma-separated speeds [rad/s] (100)")
    des.add_argument("--combine", choices=["mean", "max"], default="mean",
                     help="combine speeds by mean or smooth max")
    des.add_argument("--params", default="clearance,stiffness,viscosity",
                     help="design variables among clearance, stiffness, viscosity, length, radius")
    des.add_argument("--bounds", default="",
                     help="e.g. 'clearance=4e-5:2.5e-4,stiffness=5e5:2e7,viscosity=2e-3:0.2' (SI)")
    des.add_argument("--steps", type=int, default=20, help="optimizer iterations (20)")
    des.add_argument("--learning-rate", type=_positive_float, default=0.2,
                     help="adam step in log-sigmoid coordinates (0.2)")
    des.add_argument("--sfd", choices=["A", "B"], default="B", help="damper location (B)")
    des.add_argument("--eccentricity-limit", type=_positive_float, default=0.8)
    des.add_argument("--defect-profile", choices=["rectangular", "smooth"], default="rectangular",
                     help="defect window: the paper's rectangular one, or smooth")
    des.add_argument("--verify-periods", type=_non_negative_float, default=500,
                     help="transient periods of the verification runs (500, the paper's)")
    des.add_argument("--out", type=Path, default=Path("results") / "design")
    return parser


def _number_list(text, name):
    text = text.strip()
    if text.count(":") == 2:
        a, b, n = text.split(":")
        import numpy as np

        values = list(np.linspace(float(a), float(b), int(n)))
    else:
        values = [float(v) for v in text.split(",") if v.strip()]
    if not values:
        raise ValueError(f"{name}: no values in {text!r}")
    return values


def _use_cpu_cores(n):
    """Give XLA:CPU ``n`` host devices (default: one per core) so that work placed on different
    devices runs in parallel; a single XLA:CPU device runs this model on one core. Does nothing
    when XLA_FLAGS already sets the count or the backend is already running (then the devices
    it has are used)."""
    import jax

    if "xla_force_host_platform_device_count" in os.environ.get("XLA_FLAGS", ""):
        return
    try:
        jax.config.update("jax_num_cpu_devices", int(n or os.cpu_count() or 1))
    except RuntimeError:  # backend initialised already (an in-process caller)
        pass


def _sweep(args) -> int:
    import jax

    _use_cpu_cores(args.cpu_devices)
    jax.config.update("jax_enable_x64", True)
    import numpy as np

    import jaxrotor
    from . import analysis
    from .sweeps import sample_times, sweep, sweep_protocol

    try:
        speeds = _number_list(args.speeds, "--speeds")
        widths = _number_list(args.defect_widths, "--defect-widths")
        layouts = [s.strip() for s in args.sfd.split(",") if s.strip()]
        bad = [s for s in layouts if s not in ("none", "A", "B")]
        if bad or not layouts:
            raise ValueError(f"--sfd: {bad or layouts} not among none, A, B")
        if any(w <= 0 for w in speeds):
            raise ValueError("--speeds: every speed must be > 0 rad/s")
        if args.batch_size < 1:
            raise ValueError("--batch-size must be >= 1")
        proto = sweep_protocol(speeds, transient_periods=args.transient_periods,
                               transient_seconds=args.transient_seconds, record_seconds=args.record,
                               sample_rate=args.sample_rate)
        for loc in layouts:
            for w in widths:
                jaxrotor.validate(jaxrotor.paper_parameters(sfd_location=loc, defect_width=w))
    except (ValueError, jaxrotor.ParameterError) as err:
        print(f"jaxrotor sweep: error: {err}", file=sys.stderr)
        return 2
    cases_dir = args.out / "cases"
    cases_dir.mkdir(parents=True, exist_ok=True)
    spec = {"speeds_rad_s": speeds, "defect_widths_m": widths, "sfd": layouts,
            "protocol": proto.as_dict()}
    spec_path = args.out / "sweep.json"
    if spec_path.exists() and json.loads(spec_path.read_text()) != json.loads(json.dumps(spec)):
        print(f"jaxrotor sweep: error: {args.out} holds a different sweep; use another --out",
              file=sys.stderr)
        return 2
    _write_atomic(spec_path, lambda tmp: Path(tmp).write_text(json.dumps(spec, indent=1)))
    times = sample_times(proto)
    for loc in layouts:
        params = jaxrotor.paper_parameters(sfd_location=loc)
        done = {p.stem[len(loc) + 1:] for p in cases_dir.glob(f"{loc}_*.json")}
        if done:
            print(f"jaxrotor sweep: SFD {loc}: {len(done)} finished cases found, skipping them",
                  file=sys.stderr)

        def save(entries, protocol, loc=loc, params=params):
            for case, channels, diag, error in entries:
                stem = f"{cases_dir / (loc + '_' + case.key)}"
                meta = {"sfd": loc, "speed_rad_s": case.speed, "leaves": case.leaves,
                        "status": "failed" if error else "ok", "error": error,
                        "diagnostics": diag, "protocol": protocol.as_dict(),
                        "parameters": jaxrotor.describe(jaxrotor.replace(
                            params, "defect.width", case.leaves["defect.width"]))}
                if channels is not None:
                    _write_atomic(Path(stem + ".npz"), lambda tmp: np.savez(
                        open(tmp, "wb"), time=times, **channels))
                _write_atomic(Path(stem + ".json"),
                              lambda tmp: Path(tmp).write_text(json.dumps(meta, indent=1)))

        sweep(params, speeds, leaves={"defect.width": widths}, batch_size=args.batch_size,
              protocol=proto, on_batch=save, skip=done)
    # combined waterfall per layout and width, from the saved cases
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import plots

    failed = 0
    for loc in layouts:
        for width in widths:
            rows = []
            for w in speeds:
                stem = f"{cases_dir / loc}_speed-{w:.6g}_defect.width-{width:.6g}"
                meta = json.loads(Path(stem + ".json").read_text())
                if meta["status"] != "ok":
                    failed += 1
                    continue
                rows.append((w, np.load(stem + ".npz")[args.channel]))
            if not rows:
                continue
            wf = analysis.waterfall([r[0] for r in rows], [r[1] for r in rows], proto.sample_rate,
                                    [r[0] for r in rows], f_max=2000.0)
            tag = f"{loc}_L{width * 1e3:g}mm"
            np.savez(args.out / f"waterfall_{tag}.npz", speeds=wf.parameter, freqs=wf.freqs,
                     amplitude=wf.amplitude)
            ax = plots.plot_waterfall(wf, orders=True, f_max=30,
                                      title=f"{args.channel}, SFD {loc}, L = {width * 1e3:g} mm")
            ax.figure.savefig(args.out / f"waterfall_{tag}.png", dpi=100)
            plt.close(ax.figure)
    n = len(speeds) * len(widths) * len(layouts)
    print(f"jaxrotor: {n} cases in {cases_dir} ({failed} failed), waterfalls in {args.out}")
    return 0


_DESIGN_NAMES = {"clearance": "damper.radial_clearance", "stiffness": "damper.retainer_stiffness",
                 "viscosity": "damper.viscosity", "length": "damper.length",
                 "radius": "damper.radius"}


def _design(args) -> int:
    import jax

    jax.config.update("jax_enable_x64", True)
    import numpy as np
    import optax

    import jaxrotor
    from . import analysis
    from . import design_loop as dsg
    from . import sensitivity as sens

    try:
        wrt = tuple(_DESIGN_NAMES[n.strip()] for n in args.params.split(",") if n.strip())
    except KeyError as err:
        print(f"jaxrotor design: error: --params: unknown {err}; allowed: {sorted(_DESIGN_NAMES)}",
              file=sys.stderr)
        return 2
    bounds = {}
    try:
        for item in filter(None, args.bounds.split(",")):
            name, rng = item.split("=")
            lo, hi = (float(v) for v in rng.split(":"))
            bounds[_DESIGN_NAMES[name.strip()]] = (lo, hi)
        speeds = tuple(float(s) for s in args.speeds.split(","))
        lines = tuple(s.strip() for s in args.objective.split(",")) if args.objective else None
        for lab in lines or ():
            sens.parse_line(lab)
        if any(not (w > 0) for w in speeds):
            raise ValueError("--speeds must be > 0 rad/s")
    except (ValueError, KeyError) as err:
        print(f"jaxrotor design: error: {err} (bounds as name=lo:hi, e.g. clearance=4e-5:2.5e-4)",
              file=sys.stderr)
        return 2
    params = jaxrotor.paper_parameters(sfd_location=args.sfd, defect_profile=args.defect_profile)
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    objective = sens.make_objective(params, lines, k_largest=args.k_largest, channel=args.channel,
                                    quantity=args.quantity, speeds=speeds, combine=args.combine)
    print(f"jaxrotor design: objective lines {objective.lines} of {args.channel} at {speeds} rad/s",
          file=sys.stderr)
    try:
        result = dsg.design(objective, params, wrt=wrt, bounds=bounds, steps=args.steps,
                            optimizer=optax.adam(args.learning_rate),
                            eccentricity_limit=args.eccentricity_limit,
                            log=lambda s: print(s, file=sys.stderr, flush=True))
    except ValueError as err:
        print(f"jaxrotor design: error: {err}", file=sys.stderr)
        return 2
    dsg.save_history(result, out)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import plots

    ax = dsg.plot_convergence(result)
    ax.set_title("design convergence", fontsize=9)
    ax.figure.tight_layout()
    ax.figure.savefig(out / "convergence.png", dpi=110)
    plt.close(ax.figure)

    # independent verification: concrete runs with the full protocol, before and after
    verify = {}
    fig, axes = plt.subplots(len(speeds), 1, figsize=(9, 3.5 * len(speeds)), squeeze=False)
    for k, w in enumerate(speeds):
        record, _ = analysis.bin_aligned_record(w, params.bearing, 1.0)
        proto = jaxrotor.make_protocol(w, transient_periods=args.verify_periods,
                                       record_seconds=record)
        fr = analysis.fault_frequencies(params.bearing, w)
        row = {}
        for tag, p in (("before", params), ("after", result.params)):
            res = jaxrotor.simulate(p, w, protocol=proto, progress=False)
            amps = np.asarray(sens.line_amplitudes(res, objective, w))
            row[tag] = {"line_amplitudes": dict(zip(objective.lines, map(float, amps))),
                        "objective": float(np.sqrt(np.sum(amps**2))),
                        "max_eccentricity_ratio": float(res.diagnostics["max_eccentricity_ratio"])}
            f, a = analysis.amplitude_spectrum(res.channels[args.channel], res.sample_rate)
            axes[k, 0].plot(np.asarray(f), np.asarray(a), lw=0.8, label=tag)
        axes[k, 0].set_xlim(0, 14 * fr["f_i"])
        axes[k, 0].set_xlabel("frequency [Hz]")
        axes[k, 0].set_ylabel(f"{args.channel} amplitude [m]")
        axes[k, 0].set_title(f"{w:g} rad/s: before / after design (full protocol)", fontsize=9)
        axes[k, 0].legend()
        verify[str(w)] = row
    fig.tight_layout()
    fig.savefig(out / "before_after.png", dpi=110)
    plt.close(fig)
    final = {p: float(jaxrotor.get(result.params, p)) for p in wrt}
    report = {"objective": {"lines": objective.lines, "channel": args.channel,
                            "quantity": args.quantity, "speeds_rad_s": speeds,
                            "combine": args.combine},
              "initial": {p: float(jaxrotor.get(params, p)) for p in wrt},
              "final": final, "units": {p: dsg.UNITS.get(p, "") for p in wrt},
              "objective_short_protocol": {"before": result.initial_objective,
                                           "after": result.final_objective},
              "verification_full_protocol": verify,
              "parameters": jaxrotor.describe(result.params)}
    (out / "design.json").write_text(json.dumps(report, indent=1, default=float))
    for w, row in verify.items():
        print(f"jaxrotor design: {w} rad/s, full protocol: J {row['before']['objective']:.4e} -> "
              f"{row['after']['objective']:.4e} m")
    print(f"jaxrotor: wrote {out / 'design.json'}, history.json, convergence.png, before_after.png")
    return 0


def _write_atomic(path: Path, write):
    """Write through a temporary file in the same folder, then rename."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def _simulate(args) -> int:
    import jax

    jax.config.update("jax_enable_x64", True)
    import numpy as np

    import jaxrotor

    params = jaxrotor.paper_parameters(
        sfd_location=args.sfd, defect_width=args.defect_width, n_balls=args.n_balls,
        contact_law=args.contact_law, defect_profile=args.defect_profile,
        ehl_table=args.ehl_table)
    try:
        jaxrotor.validate(params)
        protocol = jaxrotor.make_protocol(
            args.speed, dt=args.dt, transient_periods=args.transient_periods,
            transient_seconds=args.transient_seconds, record_seconds=args.record,
            sample_rate=args.sample_rate, initial_state=args.initial_state)
        if args.centre_damper:
            params = jaxrotor.centre_damper(params, args.speed)
    except jaxrotor.ParameterError as err:
        print(f"jaxrotor simulate: error: {err}", file=sys.stderr)
        return 2
    out = args.out or Path("results") / _dt.datetime.now().strftime("simulate-%Y%m%d-%H%M%S")
    out.mkdir(parents=True, exist_ok=True)
    steps = protocol.transient_steps + protocol.n_samples * protocol.steps_per_sample
    if not args.quiet:
        print(f"jaxrotor: {args.speed:g} rad/s, defect {args.defect_width:g} m, SFD {args.sfd}, "
              f"{steps:.3g} RK4 steps of {protocol.dt:g} s", file=sys.stderr)
    start = time.perf_counter()
    try:
        result = jaxrotor.simulate(params, args.speed, protocol=protocol,
                                   progress=not args.quiet)
    except jaxrotor.SimulationDiverged as err:
        print(f"jaxrotor simulate: {err}", file=sys.stderr)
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
        "diagnostics": {k: (bool(v) if isinstance(v, (bool, np.bool_)) else float(v))
                        for k, v in result.diagnostics.items()},
        "channels": result.summary(),
        "run": {"wall_seconds": wall, "rk4_steps": steps,
                "microseconds_per_step": 1e6 * wall / max(steps, 1),
                "jaxrotor": jaxrotor.__version__, "jax": jax.__version__,
                "python": platform.python_version(), "machine": platform.machine()},
    }
    from . import analysis

    fr = analysis.fault_frequencies(params.bearing, args.speed)
    summary["peaks"] = {}
    for channel in ("disk_y", "station_b_y"):
        f, a = analysis.amplitude_spectrum(result.channels[channel], result.sample_rate)
        summary["peaks"][channel] = [
            {"frequency_hz": pk.frequency, "amplitude_m": pk.amplitude, "label": pk.label}
            for pk in analysis.label_peaks(f, a, params.bearing, args.speed, count=12)]
    summary["peaks"]["note"] = ("Hann-windowed amplitude spectrum; labels n f_i +- m f, k Nf_cage "
                                "within 1.5 bins (bin = 1/record); label null = off the grid")
    arrays = {"time": np.asarray(result.time), **{k: np.asarray(v) for k, v in result.channels.items()}}
    _write_atomic(out / "result.npz", lambda tmp: np.savez(open(tmp, "wb"), **arrays,
                                                           summary_json=json.dumps(summary)))
    _write_atomic(out / "summary.json",
                  lambda tmp: Path(tmp).write_text(json.dumps(summary, indent=2) + "\n"))
    print(f"jaxrotor: wrote {out / 'result.npz'} and {out / 'summary.json'} "
          f"({wall:.1f} s, {1e6 * wall / max(steps, 1):.1f} us/step)")
    if args.plot:
        _plot_run(result, params, args.speed, out, fr)
        print(f"jaxrotor: wrote {out / 'spectrum.png'}, {out / 'time_frequency.png'}, "
              f"{out / 'orbit.png'}")
    return 0


def _plot_run(result, params, speed, out, fr):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from . import analysis, plots

    x = np.asarray(result.channels["disk_y"])
    f, a = analysis.amplitude_spectrum(x, result.sample_rate)
    peaks = analysis.label_peaks(f, a, params.bearing, speed, count=12)
    loc = params.damper.location
    tag = f"{speed:g} rad/s, L = {float(params.defect.width) * 1e3:g} mm, SFD {loc}"
    ax = plots.plot_spectrum(f, a, peaks, f_max=min(14 * fr["f_i"], float(f[-1])),
                             shaft_hz=fr["f"], title=f"disk vertical displacement - {tag}")
    ax.figure.tight_layout()
    ax.figure.savefig(out / "spectrum.png", dpi=110)
    plt.close(ax.figure)
    tf = analysis.stft(x, result.sample_rate,
                       window_seconds=min(0.1, 0.5 * result.protocol.record_seconds))
    ax = plots.plot_time_frequency(tf, f_max=20 * fr["f"], shaft_hz=fr["f"],
                                   title=f"disk vertical displacement - {tag}")
    ax.figure.tight_layout()
    ax.figure.savefig(out / "time_frequency.png", dpi=110)
    plt.close(ax.figure)
    t = np.asarray(result.absolute_time)
    ts, (xs, ys) = analysis.poincare_section(t, [result.channels["disk_x"], result.channels["disk_y"]],
                                             speed)
    ax = plots.plot_orbit(result.channels["disk_x"], result.channels["disk_y"], section=(xs, ys),
                          title=f"disk orbit - {tag}")
    ax.figure.tight_layout()
    ax.figure.savefig(out / "orbit.png", dpi=110)
    plt.close(ax.figure)


def _reproduce(args) -> int:
    import jax

    _use_cpu_cores(args.cpu_devices)
    jax.config.update("jax_enable_x64", True)
    from .study import reproduce

    report = reproduce(args.out, quick=args.quick)
    print(f"jaxrotor: wrote the figures and {report}")
    return 0


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = _parser().parse_args(argv)
    args.argv = argv
    if args.command == "simulate":
        return _simulate(args)
    if args.command == "reproduce":
        return _reproduce(args)
    if args.command == "design":
        return _design(args)
    if args.command == "sweep":
        return _sweep(args)
    return 2  # pragma: no cover (argparse requires a command)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
