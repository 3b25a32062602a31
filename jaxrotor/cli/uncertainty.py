"""``jaxrotor uncertainty``: line amplitude distributions over uncertain parameters."""

from __future__ import annotations

import argparse
import datetime as _dt
from pathlib import Path

from jaxrotor.cli._common import (
    OutputFolder,
    UsageError,
    add_defect_flag,
    add_film_flag,
    add_machine_flag,
    apply_defects,
    counting,
    damper_model_kwargs,
    eprint,
    non_negative,
    parse_ranges,
    positive,
)
from jaxrotor.model.choices import SFD_LOCATIONS

HELP = "sample uncertain parameters, simulate them in batches, report line amplitude quantiles"
DEFAULT_VARY = (
    "bearing.radial_clearance=2.5e-6:1e-5,rotor.unbalance_eccentricity=1e-5:4e-5,"
    "bearing.oil_viscosity=0.01:0.04,defect.width=5e-4:1.5e-3"
)


def add_parser(sub, common) -> None:
    p = sub.add_parser(
        "uncertainty",
        help=HELP,
        parents=[common],
        description="Latin-hypercube samples of the --vary ranges (log-uniform for positive "
        "ranges), simulated in vmapped batches over the CPU cores; writes uncertainty.json (per "
        "line the 5/50/95 % quantiles, the cost per sample beside one run alone) and "
        "uncertainty.png.",
    )
    p.add_argument("--samples", type=counting(2), default=256, help="number of samples")
    p.add_argument(
        "--vary", default=DEFAULT_VARY, help="PATH=LOW:HIGH,... ranges in the leaves' SI units"
    )
    p.add_argument("--speed", type=positive("rad/s"), default=100.0, help="shaft speed [rad/s]")
    p.add_argument(
        "--lines", default="f,f_i,2f_i,2f_i+f,2f_i+2f", help="comma-separated line labels"
    )
    p.add_argument("--channel", default="disk_y", help="measured channel")
    p.add_argument("--sfd", choices=SFD_LOCATIONS, default="none", help="damper under A, B or none")
    p.add_argument(
        "--defect-width", type=non_negative("m"), default=1.0e-3, help="defect width L [m]"
    )
    add_defect_flag(p)
    add_film_flag(p)
    p.add_argument("--transient-seconds", type=non_negative("s"), default=0.3, help="transient [s]")
    p.add_argument("--record", type=positive("s"), default=0.5, help="record [s]")
    p.add_argument("--batch-size", type=counting(1), default=32, help="samples per batch")
    p.add_argument("--seed", type=int, default=0, help="sampling seed")
    p.add_argument(
        "--out", type=Path, default=None, help="output folder (default ./results/uncertainty-*)"
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    add_machine_flag(p)
    p.set_defaults(run=run, spread_cores=True)


def parse_vary(text: str) -> dict:
    out = parse_ranges(text, "--vary", "bearing.radial_clearance=2.5e-6:1e-5")
    if not out:
        raise UsageError("--vary: allowed at least one PATH=LOW:HIGH")
    return out


def _paper(args):
    """The paper's parameters the flags ask for (without --machine)."""
    import jaxrotor

    params = jaxrotor.paper_parameters(
        sfd_location=args.sfd, defect_width=args.defect_width, **damper_model_kwargs(args)
    )
    return apply_defects(params, args.defect, args.defect_width, "rectangular")


def system_from_args(args):
    """(the system whose leaves --vary names, its machine): the paper's parameters (paths such
    as ``bearing.radial_clearance``, which set both of its bearings) or the --machine file
    (its own paths; the default --vary, which names the paper's, is then refused)."""
    from jaxrotor.cli._common import machine_from_args
    from jaxrotor.model.params import leaf_paths

    machine, params = machine_from_args(args, _paper)
    if params is None and args.vary == DEFAULT_VARY:
        raise UsageError(
            "--vary with --machine: name the machine's leaves (PATH=LOW:HIGH), among: "
            + ", ".join(leaf_paths(machine))
        )
    return (machine if params is None else params), machine


def run(args: argparse.Namespace) -> int:
    import jaxrotor
    from jaxrotor.cli.simulate import machine_channel
    from jaxrotor.files import save_figure, write_json
    from jaxrotor.gradients import uncertainty as unc
    from jaxrotor.model import machine as mc

    system, machine = system_from_args(args)
    args.channel = machine_channel(machine, args.channel)
    if mc.reference_bearing(machine)[0] is None:
        raise UsageError("--machine: the machine has no ball bearing to name the lines by")
    vary = parse_vary(args.vary)
    lines = [x for x in args.lines.split(",") if x]
    protocol = jaxrotor.make_protocol(
        args.speed, transient_seconds=args.transient_seconds, record_seconds=args.record
    )
    jaxrotor.check_resolution(machine, args.speed, protocol.dt)
    out = args.out or Path("results") / _dt.datetime.now().strftime("uncertainty-%Y%m%d-%H%M%S")
    args.out_folder = OutputFolder(out)

    def progress(done, total, seconds):
        if not args.quiet:
            eprint(f"jaxrotor uncertainty: {done}/{total} samples, {seconds:.1f} s elapsed")
            args.status.text = f"{done} of {total} samples simulated"

    common = {
        "n_samples": args.samples,
        "channel": args.channel,
        "seed": args.seed,
        "batch_size": args.batch_size,
        "protocol": protocol,
        "progress": progress,
    }
    result = unc.propagate(system, args.speed, vary, lines, **common)
    quantiles = result.quantiles()
    report = {
        "command": "jaxrotor " + " ".join(args.argv),
        "created": _dt.datetime.now().isoformat(timespec="seconds"),
        "speed_rad_s": args.speed,
        "channel": args.channel,
        "vary": {p: list(v) for p, v in vary.items()},
        "sampling": "Latin hypercube, log-uniform for positive ranges",
        "n_samples": args.samples,
        "failed": [{"sample": i, "reason": r} for i, r in result.failed],
        "lines": quantiles,
        "cost": {
            "seconds_per_sample": result.seconds_per_sample,
            "seconds_per_sample_compiled": result.seconds_per_sample_warm,
            "seconds_one_run_alone": result.seconds_single_run,
            "ratio_per_sample_to_one_run": result.seconds_per_sample_warm
            / result.seconds_single_run,
        },
        "protocol": protocol.as_dict(),
        "samples": {p: v.tolist() for p, v in result.samples.items()},
        "amplitudes_m": {k: v.tolist() for k, v in result.amplitudes.items()},
        "parameters": jaxrotor.describe(system),
        "machine": {
            "name": machine.name,
            "file": None if args.machine is None else str(args.machine),
        },
    }
    write_json(out / "uncertainty.json", report, indent=2)
    from jaxrotor import plots

    fig, ax = plots.new_figure(figsize=(9, 1.0 + 1.1 * len(lines)))
    unc.plot(result, ax=ax)
    fig.tight_layout()
    save_figure(fig, out / "uncertainty.png")
    for line, q in quantiles.items():
        print(
            f"{line:>10}: 5 % {q['q05']:.3g} m, median {q['q50']:.3g} m, 95 % {q['q95']:.3g} m "
            f"(Hazen, {q['samples']} samples, {q['failed']} failed; the median's resampling "
            f"interval {q['q50_interval'][0]:.3g}-{q['q50_interval'][1]:.3g} m)"
        )
    c = report["cost"]
    print(
        f"cost per sample {c['seconds_per_sample_compiled']:.3g} s (compiled) against "
        f"{c['seconds_one_run_alone']:.3g} s for one run alone: "
        f"{c['ratio_per_sample_to_one_run']:.2f}x"
    )
    print(f"jaxrotor uncertainty: wrote uncertainty.json, uncertainty.png in {out}")
    return 0
