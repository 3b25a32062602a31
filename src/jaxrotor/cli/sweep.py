"""``jaxrotor sweep``: every combination of speeds, defect widths and damper layouts, resumable."""

from __future__ import annotations

import argparse
import contextlib
import json
import time
from pathlib import Path

from ..choices import PROTOCOL
from ._common import (
    OutputFolder,
    UsageError,
    add_machine_flag,
    add_record_flag,
    add_transient_flags,
    counting,
    eprint,
    number_list,
    positive,
    print_sweep_progress,
    record_from_args,
    transient_from_args,
)

HELP = "sweep speeds, defect widths and damper layouts over the CPU cores (resumable)"
LAYOUTS = ("none", "A", "B")


def add_parser(sub, common) -> None:
    swp = sub.add_parser(
        "sweep",
        help=HELP,
        parents=[common],
        description="Run every combination of speeds, defect widths and SFD layouts in batches "
        "sharded over the CPU cores, writing each case as its batch finishes; rerun the same "
        "command to resume after an interruption (finished cases are skipped).",
    )
    swp.add_argument(
        "--speeds",
        required=True,
        help="START:STOP:COUNT (COUNT evenly spaced speeds, both ends included, "
        "e.g. 50:250:21) or a comma-separated list [rad/s]",
    )
    swp.add_argument(
        "--defect-widths", default="1e-3", help="defect widths [m], in the same two formats"
    )
    swp.add_argument("--sfd", default="none", help="comma-separated layouts among none,A,B")
    swp.add_argument(
        "--cpu-devices",
        type=counting(1),
        default=None,
        metavar="N",
        help="on a CPU, shard each batch over N XLA host devices (default: one per "
        "core; ignored when XLA_FLAGS sets the device count)",
    )
    add_transient_flags(swp, slowest=True)
    add_record_flag(swp)
    swp.add_argument(
        "--sample-rate",
        type=positive("Hz"),
        default=PROTOCOL.sample_rate,
        help="output sample rate [Hz]",
    )
    swp.add_argument("--batch-size", type=counting(1), default=8, help="cases per compiled batch")
    swp.add_argument(
        "--channel",
        default="disk_y",
        help="channel of the combined waterfall (a displacement, e.g. station_b_y)",
    )
    swp.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run the batches as Dask tasks: 'local' starts a cluster of worker processes on "
        "this machine, an address (tcp://host:8786) uses a running scheduler's workers "
        "(pip install 'jaxrotor[distributed]'; docs/distributed.md)",
    )
    swp.add_argument(
        "--workers",
        type=counting(1),
        default=None,
        help="with --scheduler local: worker processes, one thread each (default: one per core)",
    )
    add_machine_flag(swp)
    swp.add_argument("--out", type=Path, required=True, help="output folder")
    swp.set_defaults(run=run, spread_cores=True)


def _parse(args):
    import jaxrotor

    from ..simulate import CHANNEL_UNITS
    from ..sweeps import sweep_protocol
    from .simulate import check_spectra

    speeds = number_list(args.speeds, "--speeds")
    widths = number_list(args.defect_widths, "--defect-widths")
    layouts = [s.strip() for s in args.sfd.split(",") if s.strip()]
    bad = [s for s in layouts if s not in LAYOUTS]
    if bad or not layouts:
        raise UsageError(
            f"--sfd = {args.sfd!r}: {bad or 'no layout'}; allowed: none, A, B, comma-separated"
        )
    if any(not w > 0 for w in speeds):
        raise UsageError(f"--speeds = {args.speeds!r}: allowed: speeds > 0 rad/s")
    found = [
        transient_from_args(args, jaxrotor.paper_parameters(sfd_location=loc), speeds)
        for loc in layouts
    ]
    args.transient_used = max(found, key=lambda t: t.seconds)  # one protocol for every case
    args.record_used = record_from_args(args, jaxrotor.paper_parameters().bearing, speeds)
    proto = sweep_protocol(
        speeds,
        transient_seconds=args.transient_used.seconds,
        record_seconds=args.record_used,
        sample_rate=args.sample_rate,
    )
    for loc in layouts:
        params = jaxrotor.paper_parameters(sfd_location=loc)
        names = {n for n in CHANNEL_UNITS if not n.startswith("journal") and "damper" not in n}
        if loc != "none":
            names = set(CHANNEL_UNITS)
        if args.channel not in names:
            raise UsageError(
                f"--channel = {args.channel!r} (layout {loc}); allowed: {', '.join(sorted(names))}"
            )
        for w in widths:
            jaxrotor.validate(jaxrotor.replace(params, "defect.width", w))
    params = jaxrotor.paper_parameters()
    jaxrotor.check_resolution(params, max(speeds), proto.dt)
    check_spectra(params, min(speeds), proto, args.record_used)  # the record, at the slowest
    check_spectra(params, max(speeds), proto)  # the sample rate, at the fastest
    return speeds, widths, layouts, proto


def run(args: argparse.Namespace) -> int:
    from ..sweeps import sweep

    if args.machine is not None:
        return run_machine(args)
    speeds, widths, layouts, proto = _parse(args)
    if args.workers is not None and args.scheduler != "local":
        raise UsageError(f"--workers = {args.workers}: allowed only with --scheduler local")
    args.out_folder = OutputFolder(args.out)
    with contextlib.ExitStack() as stack:
        run_sweep = sweep
        if args.scheduler is not None:
            from .. import distributed

            clients = []

            def run_sweep(*a, **kw):  # connects when there is a case to run, not to resume none
                if not clients:
                    client = distributed.connect(args.scheduler, workers=args.workers)
                    clients.append(stack.enter_context(client))
                    info = clients[0].scheduler_info()
                    eprint(
                        f"jaxrotor sweep: Dask scheduler {info.get('address', args.scheduler)}, "
                        f"{len(info.get('workers', {}))} worker(s)"
                    )
                return distributed.cluster_sweep(clients[0], *a, **kw)

        return _run_cases(args, speeds, widths, layouts, proto, run_sweep)


def _run_cases(args, speeds, widths, layouts, proto, run_sweep) -> int:
    """Run the cases not yet on disk with ``run_sweep`` (:func:`jaxrotor.sweep` or its cluster
    form), writing each as its batch finishes, then the waterfalls."""
    import jaxrotor

    from .. import machines
    from ..files import remove_stray_temporaries, save_npz, write_json
    from ..simulate import channel_summary
    from ..sweeps import Case, sample_times
    from .simulate import frequencies_table, peak_table

    cases_dir = args.out / "cases"
    cases_dir.mkdir(parents=True, exist_ok=True)
    spec = {
        "speeds_rad_s": speeds,
        "defect_widths_m": widths,
        "sfd": layouts,
        "protocol": proto.as_dict() | {"transient": args.transient_used.as_dict()},
    }
    _claim_folder(args.out, spec)
    removed = remove_stray_temporaries(cases_dir) + remove_stray_temporaries(args.out)
    if removed:
        eprint(f"jaxrotor sweep: removed {len(removed)} unfinished file(s) of an interrupted run")
    times = sample_times(proto)
    total = len(speeds) * len(widths) * len(layouts)
    args.status.resumable = True

    def stem(loc, case, suffix):  # not Path.with_suffix: the keys hold dots (width-0.001)
        return cases_dir / f"{loc}_{case.key}{suffix}"

    def finished() -> int:
        return len(list(cases_dir.glob("*.json")))

    def status() -> str:
        which = _finished_speeds(cases_dir)
        return f"{finished()} of {total} cases finished{which}, in {cases_dir}"

    args.status.text = status()
    for loc in layouts:
        params = jaxrotor.paper_parameters(sfd_location=loc)
        done = {p.stem[len(loc) + 1 :] for p in cases_dir.glob(f"{loc}_*.json")}
        if done:
            eprint(f"jaxrotor sweep: SFD {loc}: {len(done)} finished cases found, skipping them")
        if len(done) >= len(speeds) * len(widths):
            continue  # all of this layout's cases are on disk

        def save(entries, protocol, loc=loc, params=params):
            for case, channels, diag, error in entries:
                case_params = jaxrotor.replace(params, "defect.width", case.leaves["defect.width"])
                diag = dict(
                    diag,
                    max_eccentricity_ratio=diag["max_eccentricity_ratio"]
                    if loc != "none"
                    else None,
                    finite=bool(diag["finite"]),
                )
                meta = {
                    "sfd": loc,
                    "speed_rad_s": case.speed,
                    "leaves": case.leaves,
                    "status": "failed" if error else "ok",
                    "error": error,
                    "diagnostics": diag,
                    "protocol": protocol.as_dict() | {"transient": args.transient_used.as_dict()},
                    "characteristic_frequencies_hz": frequencies_table(
                        machines.paper(params), case.speed
                    ),
                    "parameters": jaxrotor.describe(case_params),
                }
                if channels is not None:
                    meta["channels"] = channel_summary(channels)
                    meta["peaks"] = peak_table(
                        machines.paper(case_params),
                        channels,
                        protocol.transient_seconds + times,  # the time since the start
                        protocol.sample_rate,
                        case.speed,
                    )
                    save_npz(stem(loc, case, ".npz"), time=times, **channels)
                write_json(stem(loc, case, ".json"), meta)  # last: it marks the case done
            args.status.text = status()

        left = len(speeds) * len(widths) - len(done)
        batches = -(-left // args.batch_size)
        steps = proto.transient_steps + proto.n_samples * proto.steps_per_sample
        eprint(
            f"jaxrotor sweep: SFD {loc}: {left} case(s) in {batches} batch(es) of up to "
            f"{args.batch_size}, {steps:.3g} RK4 steps each; compiling, then running the first "
            "batch (a line after each batch; Ctrl-C keeps the finished ones)"
        )
        run_sweep(
            params,
            speeds,
            leaves={"defect.width": widths},
            batch_size=args.batch_size,
            protocol=proto,
            on_batch=save,
            skip=done,
            progress=print_sweep_progress,
        )
    failed = write_waterfalls(args, speeds, widths, layouts, proto, stem, Case)
    print(
        f"jaxrotor sweep: {total} cases in {cases_dir} ({failed} failed), waterfalls in {args.out}"
    )
    return 0


def _claim_folder(out: Path, spec: dict) -> None:
    """Write ``out/sweep.json`` (the sweep's definition), refusing a folder that holds another
    sweep's: a rerun of the same command resumes, a changed one starts elsewhere."""
    from ..files import write_json

    path = out / "sweep.json"
    if path.exists() and json.loads(path.read_text()) != json.loads(json.dumps(spec)):
        raise UsageError(
            f"--out = {out} holds a different sweep (sweep.json); allowed: the same sweep's "
            "folder (to resume) or a new one"
        )
    write_json(path, spec)


def _finished_speeds(cases_dir: Path) -> str:
    """' (SFD none: 80, 90 rad/s; ...)': which cases are on disk, from their file names."""
    by_layout: dict[str, list[str]] = {}
    for f in sorted(cases_dir.glob("*.json")):
        loc, _, key = f.stem.partition("_")
        speed = key.split("_")[0].removeprefix("speed-")
        by_layout.setdefault(loc, []).append(speed)
    if not by_layout:
        return ""
    parts = [
        f"SFD {loc}: {', '.join(v[:8])}{', ...' if len(v) > 8 else ''} rad/s"
        for loc, v in ((loc, list(dict.fromkeys(v))) for loc, v in by_layout.items())
    ]
    return f" ({'; '.join(parts)})"


def write_waterfalls(args, speeds, widths, layouts, proto, stem, case_type) -> int:
    """A waterfall per layout and width from the saved cases (``waterfall_<sfd>_L<w>mm.png``, its
    2-D order map ``..._map.png`` and ``.npz``); returns the number of failed cases."""
    import numpy as np

    from .. import analysis, plots
    from ..files import save_figure, save_npz
    from ..params import paper_parameters

    failed = 0
    for loc in layouts:
        for width in widths:
            rows = []
            for w in speeds:
                case = case_type(w, {"defect.width": width})
                meta = json.loads(stem(loc, case, ".json").read_text())
                if meta["status"] != "ok":
                    failed += 1
                    continue
                with np.load(stem(loc, case, ".npz")) as data:
                    rows.append((w, data[args.channel]))
            if not rows:
                continue
            wf = analysis.waterfall(
                [r[0] for r in rows],
                [r[1] for r in rows],
                proto.sample_rate,
                [r[0] for r in rows],
                f_max=2000.0,
            )
            tag = f"{loc}_L{width * 1e3:g}mm"
            save_npz(
                args.out / f"waterfall_{tag}.npz",
                speeds=wf.parameter,
                freqs=wf.freqs,
                amplitude=wf.amplitude,
            )
            fig, ax = plots.new_figure(figsize=(10, 6.5), projection="3d")
            plots.plot_waterfall(
                wf,
                ax=ax,
                orders=True,
                f_max=30,
                order_lines=plots.bearing_orders(paper_parameters().bearing),
                title=f"{args.channel}, SFD {loc}, L = {width * 1e3:g} mm (log amplitude)",
            )
            fig.subplots_adjust(left=0.0, right=0.95, bottom=0.02, top=0.95)
            save_figure(fig, args.out / f"waterfall_{tag}.png", dpi=100)
            fig, ax = plots.new_figure(figsize=(10, 5.5))
            plots.plot_waterfall_map(
                wf,
                ax=ax,
                order_lines=plots.bearing_orders(paper_parameters().bearing),
                title=f"{args.channel}, SFD {loc}, L = {width * 1e3:g} mm (log colour)",
            )
            fig.tight_layout()
            save_figure(fig, args.out / f"waterfall_{tag}_map.png", dpi=100)
    return failed


# ----------------------------------------------------------------------------- --machine FILE


def _machine_plan(args):
    """(machine, speeds, protocol, channel, reference bearing) of ``sweep --machine``."""
    import jaxrotor
    from jaxrotor import machine as mc

    from ..sweeps import sweep_protocol
    from ._common import load_machine, record_from_args, refuse_beside_machine, transient_from_args
    from .simulate import machine_channel

    refuse_beside_machine(
        args,
        ("--defect-widths", "--sfd", "--scheduler", "--workers", "--batch-size"),
        "the machine file gives the defects and dampers, and its cases run here one per core; "
        "allowed: --speeds, the protocol flags, --channel",
    )
    machine = load_machine(args)
    speeds = number_list(args.speeds, "--speeds")
    if any(not w > 0 for w in speeds):
        raise UsageError(f"--speeds = {args.speeds!r}: allowed: speeds > 0 rad/s")
    reference, kinds = mc.reference_bearing(machine)
    args.transient_used = transient_from_args(args, machine, speeds)
    if reference is None and args.record is None:
        args.record = jaxrotor.choices.PROTOCOL.record_seconds  # no lattice to resolve
    bearing = None if reference is None else reference.bearing
    args.record_used = record_from_args(args, bearing, speeds, kinds)
    proto = sweep_protocol(
        speeds,
        transient_seconds=args.transient_used.seconds,
        record_seconds=args.record_used,
        sample_rate=args.sample_rate,
    )
    channel = machine_channel(machine, args.channel)
    for w in (min(speeds), max(speeds)):
        mc.check_step(machine, w, proto.dt)
    return machine, speeds, proto, channel, reference, kinds


def run_machine(args: argparse.Namespace) -> int:
    """``sweep --machine FILE``: the machine's nonlinear response at each speed (the protocol
    flags as for the paper's machine; one protocol for every speed), each case written as it
    finishes (``cases/machine_speed-<w>.json`` and ``.npz``), one case per device at a time;
    rerun to resume. Then the waterfall of ``--channel`` with the reference bearing's orders."""
    import datetime as _dt

    import numpy as np

    import jaxrotor

    from ..errors import SimulationDiverged
    from ..files import remove_stray_temporaries, save_npz, write_json
    from ..sweeps import Case, parallel_map, sample_times
    from .simulate import frequencies_table, peak_table, speed_entry

    machine, speeds, proto, channel, reference, _ = _machine_plan(args)
    args.out_folder = OutputFolder(args.out)
    cases_dir = args.out / "cases"
    cases_dir.mkdir(parents=True, exist_ok=True)
    spec = {
        "machine": {"name": machine.name, "file": str(args.machine)},
        "parameters": jaxrotor.describe(machine),
        "speeds_rad_s": speeds,
        "protocol": proto.as_dict() | {"transient": args.transient_used.as_dict()},
    }
    _claim_folder(args.out, spec)
    remove_stray_temporaries(cases_dir)
    times = sample_times(proto)

    def stem(speed, suffix):
        return cases_dir / f"machine_{Case(speed, {}).key}{suffix}"

    todo = [w for w in speeds if not stem(w, ".json").exists()]
    if len(todo) < len(speeds):
        eprint(f"jaxrotor sweep: {len(speeds) - len(todo)} finished cases found, skipping them")
    steps = proto.transient_steps + proto.n_samples * proto.steps_per_sample
    if todo:
        eprint(
            f"jaxrotor sweep: {machine.name} ({args.machine}), {len(todo)} speed(s) of "
            f"{steps:.3g} RK4 steps, one per device at a time (a line after each)"
        )
    args.status.resumable = True
    args.status.text = f"{len(speeds) - len(todo)} of {len(speeds)} cases finished"

    def one(speed):
        start = time.perf_counter()
        error, channels = None, {}
        try:
            run = jaxrotor.simulate(machine, speed, protocol=proto)
            channels = {k: np.asarray(v) for k, v in run.channels.items()}
        except SimulationDiverged as err:
            error = str(err)
        ok = error is None
        meta = {
            "machine": spec["machine"],
            "speed": speed_entry(speed),
            "speed_rad_s": speed,
            "status": "ok" if ok else "failed",
            "error": error,
            "protocol": spec["protocol"],
            "run": {"wall_seconds": time.perf_counter() - start, "rk4_steps": steps,
                    "jaxrotor": jaxrotor.__version__},
            "created": _dt.datetime.now().isoformat(timespec="seconds"),
        }  # fmt: skip
        if reference is not None:
            meta["characteristic_frequencies_hz"] = frequencies_table(machine, speed)
        if ok:
            peaks = peak_table(
                machine, channels, times + proto.transient_seconds, proto.sample_rate, speed
            )
            meta["peaks"] = peaks
            save_npz(stem(speed, ".npz"), time=times, **channels)
        write_json(stem(speed, ".json"), meta)  # last: it marks the case done
        eprint(
            f"jaxrotor sweep: {speed:g} rad/s {'done' if ok else 'FAILED (diverged)'} "
            f"({meta['run']['wall_seconds']:.1f} s)"
        )
        return ok

    import jax

    parallel_map(one, todo, jax.local_devices())
    failed = _machine_waterfall(args, machine, speeds, proto, channel, reference, stem)
    print(
        f"jaxrotor sweep: {len(speeds)} cases in {cases_dir} ({failed} failed), waterfall in "
        f"{args.out}"
    )
    return 0


def _machine_waterfall(args, machine, speeds, proto, channel, reference, stem) -> int:
    """``waterfall_machine.png``, its order map and ``.npz`` of ``channel`` over the speeds, with
    the reference bearing's orders; returns the number of failed cases."""
    import numpy as np

    from .. import analysis, plots
    from ..files import save_figure, save_npz

    rows, failed = [], 0
    for w in speeds:
        if json.loads(stem(w, ".json").read_text())["status"] != "ok":
            failed += 1
            continue
        with np.load(stem(w, ".npz")) as data:
            rows.append((w, data[channel]))
    if len(rows) < 2:
        return failed
    wf = analysis.waterfall(
        [r[0] for r in rows],
        [r[1] for r in rows],
        proto.sample_rate,
        [r[0] for r in rows],
        f_max=2000.0,
    )
    save_npz(args.out / "waterfall_machine.npz", speeds=wf.parameter, freqs=wf.freqs,
             amplitude=wf.amplitude)  # fmt: skip
    orders = plots.bearing_orders(reference.bearing) if reference is not None else None
    title = f"{machine.name}: {channel}"
    fig, ax = plots.new_figure(figsize=(10, 6.5), projection="3d")
    plots.plot_waterfall(
        wf, ax=ax, orders=True, f_max=30, order_lines=orders, title=f"{title} (log amplitude)"
    )
    fig.subplots_adjust(left=0.0, right=0.95, bottom=0.02, top=0.95)
    save_figure(fig, args.out / "waterfall_machine.png", dpi=100)
    fig, ax = plots.new_figure(figsize=(10, 5.5))
    plots.plot_waterfall_map(wf, ax=ax, order_lines=orders, title=f"{title} (log colour)")
    fig.tight_layout()
    save_figure(fig, args.out / "waterfall_machine_map.png", dpi=100)
    return failed
