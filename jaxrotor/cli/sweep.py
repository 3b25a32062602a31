"""``jaxrotor sweep``: every combination of speeds, defect widths and damper layouts, resumable.

The paper's rig in each ``--sfd`` layout, or a ``--machine`` file: the same cases, files,
batches (sharded, or Dask tasks) and waterfalls for either (:func:`jaxrotor.sweep`)."""

from __future__ import annotations

import argparse
import contextlib
import json
from pathlib import Path

from jaxrotor.cli._common import (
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
from jaxrotor.model.choices import PROTOCOL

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
        "--defect-widths",
        default=None,
        help="defect widths [m], in the same two formats (default: the machine's own, the "
        "paper's 1 mm; a machine file must then have one defect)",
    )
    swp.add_argument(
        "--sfd",
        default="none",
        help="comma-separated layouts of the paper's rig among none,A,B (refused with --machine)",
    )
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


def _layouts(args) -> list[tuple[str, object]]:
    """[(tag, machine)] of the sweep: the paper's rig in each ``--sfd`` layout (tags none, A,
    B), or the ``--machine`` file (tag ``machine``; ``--sfd`` refused beside it)."""
    import jaxrotor
    from jaxrotor.cli._common import PAPER_LAYOUT_FLAGS, load_machine, refuse_beside_machine
    from jaxrotor.model import machines

    if args.machine is not None:
        refuse_beside_machine(
            args,
            PAPER_LAYOUT_FLAGS,
            "it places the paper's damper; a machine file places its own ([[damper]], "
            "docs/machine.md); allowed: --speeds, --defect-widths, the protocol flags, --channel",
        )
        return [("machine", load_machine(args))]
    layouts = [s.strip() for s in args.sfd.split(",") if s.strip()]
    bad = [s for s in layouts if s not in LAYOUTS]
    if bad or not layouts:
        raise UsageError(
            f"--sfd = {args.sfd!r}: {bad or 'no layout'}; allowed: none, A, B, comma-separated"
        )
    return [(loc, machines.paper(jaxrotor.paper_parameters(sfd_location=loc))) for loc in layouts]


def defect_width_path(machine) -> str | None:
    """The dotted path of the machine's one defect width (``supports.1.defects.0.width``), or
    None where it has no defect or several."""
    import re

    from jaxrotor.model.params import leaf_paths

    paths = [
        p for p in leaf_paths(machine) if re.fullmatch(r"supports\.\d+\.defects\.\d+\.width", p)
    ]
    return paths[0] if len(paths) == 1 else None


def _widths(args, tag, machine) -> tuple[str | None, list]:
    """(the defect-width path, the widths [m]) of a layout: ``--defect-widths`` where given
    (the machine must have exactly one defect), else the machine's own width; (None, [None])
    for a machine with no defect or several and no ``--defect-widths``."""
    import jaxrotor

    path = defect_width_path(machine)
    if args.defect_widths is None:
        return path, [float(jaxrotor.get(machine, path))] if path else [None]
    if path is None:
        which = "the paper's rig" if args.machine is None else f"--machine {args.machine}"
        raise UsageError(
            f"--defect-widths with {which}: the machine has no single defect to edit; allowed: "
            "a machine with one [[bearing.defect]], or leave --defect-widths out"
        )
    return path, number_list(args.defect_widths, "--defect-widths")


def _parse(args):
    """(speeds [rad/s], [(tag, machine, width path, widths)], protocol, channel) of the flags,
    every input checked before a case runs."""
    from jaxrotor.cli.simulate import check_spectra, machine_channel
    from jaxrotor.model import machine as mc
    from jaxrotor.model.params import ParameterError, replace
    from jaxrotor.runs.simulate import check_resolution, check_system
    from jaxrotor.runs.sweeps import sweep_protocol

    speeds = number_list(args.speeds, "--speeds")
    if any(not w > 0 for w in speeds):
        raise UsageError(f"--speeds = {args.speeds!r}: allowed: speeds > 0 rad/s")
    layouts = []
    for tag, machine in _layouts(args):
        path, widths = _widths(args, tag, machine)
        for w in widths:
            if path is not None:
                try:
                    check_system(replace(machine, path, w))
                except ParameterError as err:
                    raise UsageError(f"--defect-widths: {err}") from None
        layouts.append((tag, machine, path, widths))
    found = [transient_from_args(args, m, speeds) for _, m, _, _ in layouts]
    args.transient_used = max(found, key=lambda t: t.seconds)  # one protocol for every case
    reference, kinds = mc.reference_bearing(layouts[0][1])
    if reference is None and args.record is None:
        args.record = PROTOCOL.record_seconds  # no lattice to resolve
    bearing = None if reference is None else reference.bearing
    args.record_used = record_from_args(args, bearing, speeds, kinds)
    proto = sweep_protocol(
        speeds,
        transient_seconds=args.transient_used.seconds,
        record_seconds=args.record_used,
        sample_rate=args.sample_rate,
    )
    channel = args.channel
    for tag, machine, _, _ in layouts:
        try:
            channel = machine_channel(machine, args.channel)
        except UsageError as err:
            raise UsageError(f"{err} (layout {tag})") from None
        check_resolution(machine, max(speeds), proto.dt)
        check_spectra(machine, min(speeds), proto, args.record_used)  # the record, slowest
        check_spectra(machine, max(speeds), proto)  # the sample rate, at the fastest
        mc.check_step(machine, min(speeds), proto.dt)  # the fastest: jaxrotor.runs.sweeps.plan
    return speeds, layouts, proto, channel


def run(args: argparse.Namespace) -> int:
    from jaxrotor.runs.sweeps import sweep

    speeds, layouts, proto, channel = _parse(args)
    if args.workers is not None and args.scheduler != "local":
        raise UsageError(f"--workers = {args.workers}: allowed only with --scheduler local")
    args.out_folder = OutputFolder(args.out)
    with contextlib.ExitStack() as stack:
        run_sweep = sweep
        if args.scheduler is not None:
            from jaxrotor.runs import distributed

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

        return _run_cases(args, speeds, layouts, proto, channel, run_sweep)


def case_stem(tag: str, speed: float, width: float | None) -> str:
    """A case's file stem: ``B_speed-100_defect.width-0.001`` (``machine_speed-100`` without
    a defect width); not Path.with_suffix, since the stems hold dots."""
    from jaxrotor.runs.sweeps import Case

    return f"{tag}_{Case(speed, {} if width is None else {'defect.width': width}).key}"


def _run_cases(args, speeds, layouts, proto, channel, run_sweep) -> int:
    """Run the cases not yet on disk with ``run_sweep`` (:func:`jaxrotor.sweep` or its cluster
    form), writing each as its batch finishes, then the waterfalls."""
    import jaxrotor
    from jaxrotor.cli.simulate import frequencies_table, peak_table
    from jaxrotor.files import remove_stray_temporaries, save_npz, write_json
    from jaxrotor.runs.simulate import channel_summary, channel_units
    from jaxrotor.runs.sweeps import make_cases, sample_times

    cases_dir = args.out / "cases"
    cases_dir.mkdir(parents=True, exist_ok=True)
    spec = {
        "speeds_rad_s": speeds,
        "layouts": {tag: {"defect_width_path": path, "defect_widths_m": widths}
                    for tag, _, path, widths in layouts},
        "protocol": proto.as_dict() | {"transient": args.transient_used.as_dict()},
    }  # fmt: skip
    if args.machine is not None:
        spec["machine"] = {"name": layouts[0][1].name, "file": str(args.machine)}
        spec["parameters"] = jaxrotor.describe(layouts[0][1])
    _claim_folder(args.out, spec)
    removed = remove_stray_temporaries(cases_dir) + remove_stray_temporaries(args.out)
    if removed:
        eprint(f"jaxrotor sweep: removed {len(removed)} unfinished file(s) of an interrupted run")
    times = sample_times(proto)
    total = len(speeds) * sum(len(widths) for *_, widths in layouts)
    args.status.resumable = True

    def finished() -> int:
        return len(list(cases_dir.glob("*.json")))

    def status() -> str:
        which = _finished_speeds(cases_dir)
        return f"{finished()} of {total} cases finished{which}, in {cases_dir}"

    args.status.text = status()
    for tag, machine, path, widths in layouts:
        name = "SFD " + tag if args.machine is None else f"{machine.name} ({args.machine})"
        stems = {case_stem(tag, w, L): (w, L) for L in widths for w in speeds}
        done = {s for s in stems if (cases_dir / f"{s}.json").exists()}
        if done:
            eprint(f"jaxrotor sweep: {name}: {len(done)} finished cases found, skipping them")
        if len(done) >= len(stems):
            continue  # all of this layout's cases are on disk
        leaves = {} if path is None else {path: widths}

        def save(entries, protocol, tag=tag, machine=machine, path=path):
            for case, channels, diag, error in entries:
                width = None if path is None else case.leaves[path]
                case_machine = machine if path is None else jaxrotor.replace(machine, path, width)
                diag: dict = {k: float(v) for k, v in diag.items()}
                diag["finite"] = bool(diag["finite"])
                if not any(s.has_film for s in machine.supports):
                    diag["max_eccentricity_ratio"] = None  # no damper
                meta = {
                    "layout": tag,
                    "machine": case_machine.name,
                    "speed_rad_s": case.speed,
                    "leaves": case.leaves,
                    "status": "failed" if error else "ok",
                    "error": error,
                    "diagnostics": diag,
                    "protocol": protocol.as_dict() | {"transient": args.transient_used.as_dict()},
                    "characteristic_frequencies_hz": frequencies_table(case_machine, case.speed),
                    "parameters": jaxrotor.describe(case_machine),
                }
                stem = cases_dir / case_stem(tag, case.speed, width)
                if channels is not None:
                    meta["channels"] = channel_summary(channels, channel_units(machine))
                    meta["peaks"] = peak_table(
                        case_machine,
                        channels,
                        protocol.transient_seconds + times,  # the time since the start
                        protocol.sample_rate,
                        case.speed,
                    )
                    save_npz(stem.with_name(stem.name + ".npz"), time=times, **channels)
                write_json(stem.with_name(stem.name + ".json"), meta)  # last: it marks it done
            args.status.text = status()

        left = len(stems) - len(done)
        batches = -(-left // args.batch_size)
        steps = proto.transient_steps + proto.n_samples * proto.steps_per_sample
        eprint(
            f"jaxrotor sweep: {name}: {left} case(s) in {batches} batch(es) of up to "
            f"{args.batch_size}, {steps:.3g} RK4 steps each; compiling, then running the first "
            "batch (a line after each batch; Ctrl-C keeps the finished ones)"
        )
        skip = {
            case.key
            for case in make_cases(speeds, leaves)
            if case_stem(tag, case.speed, case.leaves.get(path)) in done
        }
        run_sweep(
            machine,
            speeds,
            leaves=leaves,
            batch_size=args.batch_size,
            protocol=proto,
            on_batch=save,
            skip=skip,
            progress=print_sweep_progress,
        )
    failed = write_waterfalls(args, speeds, layouts, proto, channel, cases_dir)
    print(
        f"jaxrotor sweep: {total} cases in {cases_dir} ({failed} failed), waterfalls in {args.out}"
    )
    return 0


def _claim_folder(out: Path, spec: dict) -> None:
    """Write ``out/sweep.json`` (the sweep's definition), refusing a folder that holds another
    sweep's: a rerun of the same command resumes, a changed one starts elsewhere."""
    from jaxrotor.files import write_json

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
        f"{'SFD ' if loc in LAYOUTS else ''}{loc}: {', '.join(v[:8])}"
        f"{', ...' if len(v) > 8 else ''} rad/s"
        for loc, v in ((loc, list(dict.fromkeys(v))) for loc, v in by_layout.items())
    ]
    return f" ({'; '.join(parts)})"


def write_waterfalls(args, speeds, layouts, proto, channel, cases_dir: Path) -> int:
    """A waterfall per layout and width from the saved cases (``waterfall_<tag>[_L<w>mm].png``,
    its 2-D order map ``..._map.png`` and ``.npz``), with the orders of the bearing that names
    the machine's lines; returns the number of failed cases."""
    import numpy as np

    from jaxrotor import plots
    from jaxrotor.files import save_figure, save_npz
    from jaxrotor.lines import analysis
    from jaxrotor.model import machine as mc

    failed = 0
    for tag, machine, _, widths in layouts:
        reference, _ = mc.reference_bearing(machine)
        orders = plots.bearing_orders(reference.bearing) if reference is not None else None
        for width in widths:
            rows = []
            for w in speeds:
                stem = cases_dir / case_stem(tag, w, width)
                meta = json.loads(stem.with_name(stem.name + ".json").read_text())
                if meta["status"] != "ok":
                    failed += 1
                    continue
                with np.load(stem.with_name(stem.name + ".npz")) as data:
                    rows.append((w, data[channel]))
            if len(rows) < 2:
                continue
            wf = analysis.waterfall(
                [r[0] for r in rows],
                [r[1] for r in rows],
                proto.sample_rate,
                [r[0] for r in rows],
                f_max=2000.0,
            )
            name = tag if width is None else f"{tag}_L{width * 1e3:g}mm"
            what = f"SFD {tag}" if args.machine is None else machine.name
            title = what if width is None else f"{what}, L = {width * 1e3:g} mm"
            save_npz(
                args.out / f"waterfall_{name}.npz",
                speeds=wf.parameter,
                freqs=wf.freqs,
                amplitude=wf.amplitude,
            )
            fig, ax = plots.new_figure(figsize=(10, 6.5), projection="3d")
            plots.plot_waterfall(
                wf, ax=ax, orders=True, f_max=30, order_lines=orders,
                title=f"{channel}, {title} (log amplitude)",
            )  # fmt: skip
            fig.subplots_adjust(left=0.0, right=0.95, bottom=0.02, top=0.95)
            save_figure(fig, args.out / f"waterfall_{name}.png", dpi=100)
            fig, ax = plots.new_figure(figsize=(10, 5.5))
            plots.plot_waterfall_map(
                wf, ax=ax, order_lines=orders, title=f"{channel}, {title} (log colour)"
            )
            fig.tight_layout()
            save_figure(fig, args.out / f"waterfall_{name}_map.png", dpi=100)
    return failed
