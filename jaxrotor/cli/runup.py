"""``jaxrotor runup``: a run-up or coast-down, its order map and its 1x against speed."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from jaxrotor.cli._common import (
    RPM,
    OutputFolder,
    ProgressPrinter,
    UsageError,
    add_machine_flag,
    eprint,
    non_negative,
    positive,
)
from jaxrotor.cli.modes import add_layout_flags, layout_parameters

HELP = "run-up or coast-down at a linear speed ramp: order map and 1x amplitude/phase"


def add_parser(sub, common) -> None:
    p = sub.add_parser(
        "runup",
        help=HELP,
        parents=[common],
        description="Integrate the system while the speed ramps linearly from A to B rad/s in S "
        "seconds (A > B: a coast-down), phase-continuous, with the m e omega_dot unbalance term; "
        "write the order map (speed x order, the record resampled to shaft angle), the 1x "
        "amplitude and phase against speed beside the linear unbalance response, runup.npz and "
        "runup.json.",
    )
    p.add_argument("--speeds", required=True, help="A:B, the start and end speeds [rad/s]")
    p.add_argument("--seconds", type=positive("s"), required=True, help="ramp duration [s]")
    p.add_argument(
        "--defect-width",
        type=non_negative("m"),
        default=1.0e-3,
        help="inner-race defect width L on bearing B [m]; 0 = healthy",
    )
    add_layout_flags(p)
    add_machine_flag(p)
    p.add_argument(
        "--channel",
        default="disk_y",
        help="channel of the order map and the 1x (with --machine: one of its coordinates; "
        "default the y of its first unbalanced disk or mass)",
    )
    p.add_argument(
        "--revolutions",
        type=int,
        default=16,
        help="revolutions per order-map window (order resolution 1/N)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("--out", type=Path, default=Path("results") / "runup", help="output folder")
    p.set_defaults(run=run)


def _speeds(text: str) -> tuple[float, float]:
    try:
        rpm = text.strip().lower().endswith("rpm")
        scale = RPM if rpm else 1.0
        a, b = (float(v) * scale for v in text.strip().lower().removesuffix("rpm").split(":"))
    except ValueError:
        raise UsageError(
            f"--speeds = {text!r}: allowed: START:STOP in rad/s, e.g. 50:1600 (a coast-down: "
            "1600:50)"
        ) from None
    if not (math.isfinite(a) and math.isfinite(b)) or a == b or min(a, b) <= 0:
        raise UsageError(f"--speeds = {text!r}: allowed: two different finite speeds > 0 rad/s")
    return a, b


def run(args: argparse.Namespace) -> int:
    """The run-up of the paper's rig (the layout flags) or of ``--machine FILE``
    (:func:`jaxrotor.runs.runup.runup`), its order map with the reference bearing's orders, and its
    1x beside the linear unbalance response of the machine linearised along the ramp."""
    import dataclasses

    import numpy as np

    import jaxrotor
    from jaxrotor.cli._common import machine_from_args
    from jaxrotor.cli.simulate import machine_channel
    from jaxrotor.linear import modal
    from jaxrotor.model import machine as mc
    from jaxrotor.runs import runup as R

    start, stop = _speeds(args.speeds)
    if args.revolutions < 2:
        raise UsageError(f"--revolutions = {args.revolutions}; allowed: an integer >= 2")
    _check_turns(args, start, stop)

    def paper(a):
        params = layout_parameters(a, min(start, stop))
        return dataclasses.replace(
            params, defect=dataclasses.replace(params.defect, width=a.defect_width)
        )

    machine, params = machine_from_args(args, paper)
    args.channel = machine_channel(machine, args.channel)
    if args.channel not in mc.coordinate_names(machine):  # the linear response is of one
        raise UsageError(
            f"--channel = {args.channel!r}: the linear response beside the run needs a "
            f"coordinate; allowed: {', '.join(mc.coordinate_names(machine))}"
        )
    profile = R.SpeedProfile.ramp(start, stop, args.seconds)
    jaxrotor.check_resolution(machine, max(start, stop), 1e-5)
    args.out_folder = OutputFolder(args.out)
    if not args.quiet:
        kind = "run-up" if stop > start else "coast-down"
        eprint(f"jaxrotor runup: {machine.name}: {kind} {start:g} -> {stop:g} rad/s in "
               f"{args.seconds:g} s")  # fmt: skip
    result = R.runup(machine, profile, progress=ProgressPrinter(args.status, quiet=args.quiet))
    args.status.text = "the run finished; writing its files"
    reference, kinds = mc.reference_bearing(machine)
    orders = {"1x": 1.0} if reference is None else fault_orders(reference.bearing, kinds)

    def linear(speeds):
        # each speed its own equilibrium and linearisation (one compiled program): 30 of them
        return modal.bode(machine, np.linspace(speeds[0], speeds[-1], 30).tolist(), args.channel)

    tag = f"{machine.name}, {start:g} -> {stop:g} rad/s"
    described = {
        "machine": machine.name,
        "file": None if args.machine is None else str(args.machine),
        "parameters": jaxrotor.describe(machine),
        **({} if params is None else {"paper_parameters": jaxrotor.describe(params)}),
    }
    return write_outputs(args, result, orders, tag, linear, described)


def _check_turns(args, start: float, stop: float) -> None:
    turns = 0.5 * (start + stop) * args.seconds / (2 * math.pi)
    if turns < args.revolutions:
        raise UsageError(
            f"--seconds = {args.seconds:g}: the shaft turns {turns:.1f} times, fewer than one "
            f"order-map window (--revolutions = {args.revolutions}); allowed: a longer ramp"
        )


def fault_orders(bearing, kinds) -> dict:
    """{label: shaft order}: 1x, N f_cage and the first three fault lines n x (the strike line)
    of each defect kind of ``bearing``, the order map's marks."""
    from jaxrotor.lines import analysis
    from jaxrotor.model import defects

    f = float(analysis.Line(0, 1).frequency(bearing, 1.0))
    out = {"1x": 1.0, "Nf_cage": float(analysis.fault_frequencies(bearing, 1.0)["Nf_cage"]) / f}
    for kind in kinds:
        for n in (1, 2, 3):
            line = analysis.Line(*defects.kind(kind).cursor(n, 0))
            out[line.label] = float(line.frequency(bearing, 1.0)) / f
    return out


def write_outputs(args, result, order_lines: dict, tag: str, linear_response, described) -> int:
    """The order map with ``order_lines`` ({label: order}), the 1x against speed beside
    ``linear_response(speeds)`` (the linear unbalance response on a fine grid), runup.npz and
    runup.json with the entries ``described`` (the parameters, or the machine and its file)."""

    import numpy as np

    from jaxrotor import plots
    from jaxrotor.files import save_figure, save_npz, write_json
    from jaxrotor.runs import runup as R

    profile = result.profile
    omap = R.order_map(result, args.channel, revolutions=args.revolutions, hop=0.125)
    sync = R.synchronous(omap)
    # the linear model on its own fine grid over the whole run, not only at the windows
    dense = np.linspace(float(np.min(omap.speeds)), float(np.max(omap.speeds)), 120)
    linear = linear_response([float(w) for w in dense])
    fig, ax = plots.new_figure(figsize=(9, 5.5))
    plots.plot_order_map(
        omap,
        ax=ax,
        order_lines=order_lines,
        max_order=20,
        title=f"order map of {args.channel} - {tag}",
    )
    fig.tight_layout()
    save_figure(fig, args.out / "order_map.png")
    fig, axes = plots.new_figure(2, 1, figsize=(8, 6))
    plots.plot_bode(
        linear,
        sync,
        axes=axes,
        title=f"1x of {args.channel} - {tag}",
        nonlinear_label="run-up, 1x (order tracking)",
    )
    fig.tight_layout()
    save_figure(fig, args.out / "synchronous.png")
    summary = {
        "command": "jaxrotor " + " ".join(args.argv),
        "profile": {"times_s": profile.times.tolist(), "speeds_rad_s": profile.speeds.tolist()},
        "channel": args.channel,
        "synchronous": sync,
        "linear_unbalance_response": linear,
        "order_map": {"revolutions_per_window": args.revolutions, "orders": len(omap.orders)},
        "protocol": {
            "dt_s": result.dt,
            "sample_rate_hz": result.sample_rate,
            "chunk_s": result.chunk_seconds,
            "note": "contact law (EHL film, centrifugal load) at each chunk's mid speed; angles, "
            "speed and the unbalance force (with m e omega_dot) exact at every step",
        },
        **described,
    }
    save_npz(
        args.out / "runup.npz",
        time=result.time,
        speed=result.speed,
        shaft_angle=result.shaft_angle,
        **result.channels,
        summary_json=json.dumps(summary),
    )
    write_json(args.out / "runup.json", summary, indent=2)
    print(
        f"jaxrotor runup: wrote order_map.png, synchronous.png, runup.npz, runup.json in {args.out}"
    )
    return 0
