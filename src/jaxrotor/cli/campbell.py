"""``jaxrotor campbell``: Campbell diagram, critical speeds and the unbalance response (Bode)."""

from __future__ import annotations

import argparse
import itertools
import math
from pathlib import Path

from ..choices import SPEED_UNITS
from ._common import (
    OutputFolder,
    UsageError,
    add_machine_flag,
    eprint,
    load_machine,
    number_list,
)
from .modes import add_layout_flags, layout_parameters

HELP = "Campbell diagram with the fault lines, critical speeds and the Bode plot"


def add_parser(sub, common) -> None:
    p = sub.add_parser(
        "campbell",
        help=HELP,
        parents=[common],
        description="Modes of the linearised healthy machine over --speeds, the excitation lines "
        "(1x, N f_cage, n f_i +- m f) and where they cross the modes; the critical speeds (1x "
        "crossings); the linear unbalance response beside the 1x amplitude of the nonlinear "
        "simulation at the same speeds. Writes campbell.png, campbell.json, bode.png.",
    )
    p.add_argument(
        "--speeds",
        required=True,
        help="START:STOP:COUNT (COUNT evenly spaced speeds, both ends included, e.g. 50:1600:32) "
        "or a comma-separated list [rad/s], at least 2, increasing",
    )
    add_layout_flags(p)
    add_machine_flag(p)
    p.add_argument(
        "--units",
        choices=SPEED_UNITS,
        default="rad/s",
        help="the Campbell diagram's unit family: rad/s against rad/s, or rpm against cycles "
        "per minute (--speeds are in rad/s, or in rpm written NUMBERrpm)",
    )
    p.add_argument(
        "--operating",
        default=None,
        metavar="MIN:MAX",
        help="with --machine: the operating speed range [rad/s]; campbell.json and the output "
        "then give each critical speed's API 684 amplification factor and its separation margin "
        "beside API 617's required one",
    )
    p.add_argument(
        "--map",
        default=None,
        metavar="LO:HI:COUNT",
        help="with --machine (linear bearings only): the undamped critical speed map over COUNT "
        "support stiffnesses from LO to HI [N/m], log-spaced: critical_speed_map.png",
    )
    p.add_argument(
        "--channel",
        default=None,
        help="coordinate of the Bode plot (disk_x, disk_y, station_a_x, ..., journal_y; with "
        "--machine e.g. node8_y; default disk_y, or the first unbalanced node's y)",
    )
    p.add_argument(
        "--nonlinear",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="simulate the nonlinear model at the same speeds (0.3 s transient, then >= 3 "
        "shaft periods) for the 1x beside the linear Bode plot",
    )
    p.add_argument("--out", type=Path, default=Path("results") / "campbell", help="output folder")
    p.set_defaults(run=run, spread_cores=True)


def _speeds(args) -> list[float]:
    speeds = number_list(args.speeds, "--speeds")
    if len(speeds) < 2 or any(b <= a for a, b in itertools.pairwise(speeds)):
        raise UsageError(f"--speeds = {args.speeds!r}: allowed: at least 2 increasing speeds")
    if speeds[0] < 0:
        raise UsageError(f"--speeds = {args.speeds!r}: allowed: speeds >= 0 rad/s")
    return speeds


def nonlinear_synchronous(params, speeds, channel: str, progress=None) -> dict:
    """The 1x amplitude [m] and phase [deg] of ``channel`` from nonlinear runs of the healthy
    machine (the one the linear model describes) at ``speeds`` (> 0 only): a 0.3 s transient from
    the static equilibrium, then the last whole shaft periods of the record."""
    import numpy as np

    import jaxrotor
    from jaxrotor import modal

    speeds = [w for w in speeds if w > 0]
    record = max(0.2, 3 * 2 * math.pi / min(speeds))
    results = jaxrotor.sweep(
        modal.healthy(params),  # the machine the linear model describes
        speeds,
        transient_seconds=0.3,
        record_seconds=record,
        batch_size=2,
        progress=progress,
    )
    proto = jaxrotor.sweeps.sweep_protocol(speeds, transient_seconds=0.3, record_seconds=record)
    t = proto.transient_seconds + jaxrotor.sweeps.sample_times(proto)
    amp, phase = [], []
    for case, channels, _, error in results.values():
        if error is not None:
            amp.append(float("nan"))
            phase.append(float("nan"))
            continue
        x = np.asarray(channels[channel])
        periods = math.floor(proto.record_seconds * case.speed / (2 * math.pi))
        n = max(round(periods * 2 * math.pi / case.speed * proto.sample_rate), 8)
        u = modal.synchronous_component(x[-n:], t[-n:], case.speed)
        amp.append(abs(u))
        phase.append(math.degrees(math.atan2(u.imag, u.real)))
    return {"speeds_rad_s": speeds, "amplitude_m": amp, "phase_deg": phase}


def run(args: argparse.Namespace) -> int:
    import jaxrotor
    from jaxrotor import modal, plots

    from ..files import save_figure, write_json
    from ._common import print_sweep_progress

    speeds = _speeds(args)
    if args.machine is not None:
        return run_machine(args, speeds)
    args.channel = args.channel or "disk_y"
    params = layout_parameters(args, speeds[0])
    names = jaxrotor.machine.coordinate_names(jaxrotor.machines.paper(params))
    if args.channel not in names:
        raise UsageError(f"--channel = {args.channel!r}; allowed: {', '.join(names)}")
    if speeds[0] == 0 and args.contact_law == "ehl":
        raise UsageError(
            "--speeds starts at 0 rad/s with --contact-law ehl (no EHL film at standstill); "
            "allowed: speeds > 0, or --contact-law hertz"
        )
    if args.nonlinear:
        jaxrotor.check_resolution(params, max(speeds), 1e-5)
    args.out_folder = OutputFolder(args.out)
    args.status.text = "the linear analysis was not finished"
    eprint(f"jaxrotor campbell: modes at {len(speeds)} speeds ...")
    camp = modal.campbell(params, speeds)
    linear = modal.bode(params, speeds, args.channel)
    nonlinear = None
    if args.nonlinear:
        args.status.text = "the linear analysis is done; the nonlinear runs were not finished"
        eprint(f"jaxrotor campbell: nonlinear runs at {len(speeds)} speeds for the 1x ...")
        nonlinear = nonlinear_synchronous(params, speeds, args.channel, print_sweep_progress)
    tag = f"SFD {args.sfd}, {args.contact_law} contact"
    fig, ax = plots.new_figure(figsize=(9, 6))
    plots.plot_campbell(
        camp, ax=ax, title=f"Campbell diagram - healthy machine, {tag}", units=args.units
    )
    fig.tight_layout()
    save_figure(fig, args.out / "campbell.png")
    fig, axes = plots.new_figure(2, 1, figsize=(8, 6))
    plots.plot_bode(
        linear, nonlinear, axes=axes, title=f"unbalance response of {args.channel} - {tag}"
    )
    fig.tight_layout()
    save_figure(fig, args.out / "bode.png")
    write_json(
        args.out / "campbell.json",
        {
            "command": "jaxrotor " + " ".join(args.argv),
            "sfd": args.sfd,
            "contact_law": args.contact_law,
            "speeds_rad_s": speeds,
            "critical_speeds_rad_s": camp.critical_speeds,
            "modes_hz": camp.frequency_hz.tolist(),
            "damping_ratios": camp.damping_ratio.tolist(),
            "dominant": [list(d) for d in camp.dominant],
            "whirl": [list(d) for d in camp.whirl],
            "excitations_hz": {k: v.tolist() for k, v in camp.excitations.items()},
            "crossings": [c._asdict() for c in camp.crossings],
            "bode": {"channel": args.channel, "linear": linear, "nonlinear": nonlinear},
            "parameters": jaxrotor.describe(params),
            "note": "modes of the healthy machine linearised at each speed (docs/model.md §6); "
            "critical speeds: where 1x meets a damped mode frequency",
        },
        indent=2,
    )
    crit = ", ".join(f"{w:.4g}" for w in camp.critical_speeds) or "none in range"
    print(
        f"jaxrotor campbell: critical speeds {crit} rad/s; wrote campbell.png, campbell.json, "
        "bode.png in "
        f"{args.out}"
    )
    return 0


def run_machine(args: argparse.Namespace, speeds: list[float]) -> int:
    """``campbell --machine FILE``: the machine's modes over the speeds with their whirl
    (forward and backward split by the gyroscopic coupling), the critical speeds (1x meeting a
    forward or planar mode) and the linear unbalance response of ``--channel``."""
    import numpy as np

    from .. import api684, plots
    from .. import machine as mc
    from ..files import save_figure, write_json

    machine = load_machine(args)
    names = mc.coordinate_names(machine)
    lay = mc.layout(machine)
    operating = None
    if args.operating is not None:
        try:
            lo, hi = (float(v) for v in args.operating.split(":"))
        except ValueError:
            raise UsageError(
                f"--operating = {args.operating!r}; allowed: MIN:MAX [rad/s]"
            ) from None
        if not 0 <= lo <= hi:
            raise UsageError(f"--operating = {args.operating!r}; allowed: 0 <= MIN <= MAX [rad/s]")
        operating = (lo, hi)
    stiffnesses = None
    if args.map is not None:
        try:
            a, b, count = args.map.split(":")
            lo_k, hi_k, count = float(a), float(b), int(count)
        except ValueError:
            raise UsageError(f"--map = {args.map!r}; allowed: LO:HI:COUNT [N/m]") from None
        if not (0 < lo_k < hi_k and count >= 2):
            raise UsageError(f"--map = {args.map!r}; allowed: 0 < LO < HI [N/m], COUNT >= 2")
        stiffnesses = np.geomspace(lo_k, hi_k, count)
    if args.channel is None:
        unbalanced = [d.node for d in (*machine.disks, *machine.masses) if float(d.unbalance) > 0]
        node = unbalanced[0] if unbalanced else 0
        args.channel = names[int(lay.translation(node)[1])]
    if args.channel not in names:
        raise UsageError(f"--channel = {args.channel!r}; allowed: {', '.join(names)}")
    args.out_folder = OutputFolder(args.out)
    args.status.text = "the linear analysis was not finished"
    eprint(f"jaxrotor campbell: {machine.name}: modes at {len(speeds)} speeds ...")
    camp = mc.campbell(machine, speeds)
    i = names.index(args.channel)
    response = [mc.unbalance_response(mc.linearize(machine, w), machine)[i] for w in speeds]
    fig, ax = plots.new_figure(figsize=(9, 6))
    plots.plot_machine_campbell(
        camp, ax=ax, units=args.units, title=f"Campbell diagram - {machine.name}"
    )
    fig.tight_layout()
    save_figure(fig, args.out / "campbell.png")
    bode = {
        "speeds_rad_s": speeds,
        "amplitude_m": np.abs(response).tolist(),
        "phase_deg": np.degrees(np.angle(response)).tolist(),
    }
    written = ["campbell.png", "campbell.json"]
    if max(bode["amplitude_m"]) > 0:
        fig, axes = plots.new_figure(2, 1, figsize=(8, 6))
        plots.plot_bode(bode, None, axes=axes, title=f"unbalance response of {args.channel}")
        fig.tight_layout()
        save_figure(fig, args.out / "bode.png")
        written.append("bode.png")
    else:
        eprint("jaxrotor campbell: the machine has no unbalance: no bode.png, no AF")
    responding = len(speeds) >= 3 and max(bode["amplitude_m"]) > 0
    peaks = api684.criticals(speeds, bode["amplitude_m"], operating) if responding else []
    for c in peaks:
        af = "-" if c.amplification_factor is None else f"{c.amplification_factor:.3g}"
        line = f"jaxrotor campbell: response peak at {c.speed:.4g} rad/s, AF {af}"
        if c.separation_margin is not None:
            req = "-" if c.required_margin is None else f"{c.required_margin:.3g} %"
            verdict = {True: "meets", False: "FAILS", None: "no AF"}[c.meets]
            line += f", separation margin {c.separation_margin:.3g} % (API 617: {req}, {verdict})"
        eprint(line)
    speed_map = None
    if stiffnesses is not None:
        crit_map = api684.critical_speed_map(machine, stiffnesses)
        speed_map = {
            "stiffness_n_per_m": stiffnesses.tolist(),
            "critical_speeds_rad_s": crit_map.tolist(),
        }
        fig, ax = plots.new_figure(figsize=(7, 5))
        for j in range(crit_map.shape[1]):
            ax.loglog(stiffnesses, crit_map[:, j], "o-", label=f"critical {j + 1}")
        if operating is not None:
            ax.axhspan(*operating, color="0.85", label="operating range")
        ax.set_xlabel("support stiffness [N/m]")
        ax.set_ylabel("undamped critical speed [rad/s]")
        ax.set_title(f"undamped critical speed map - {machine.name}", fontsize=9)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3, which="both")
        fig.tight_layout()
        save_figure(fig, args.out / "critical_speed_map.png")
        written.append("critical_speed_map.png")
    write_json(
        args.out / "campbell.json",
        {
            "command": "jaxrotor " + " ".join(args.argv),
            "machine": machine.name,
            "file": str(args.machine),
            "speeds_rad_s": speeds,
            "critical_speeds_rad_s": camp.critical_speeds,
            "modes_hz": camp.frequency_hz.tolist(),
            "damping_ratios": camp.damping_ratio.tolist(),
            "log_decrements": camp.log_decrement.tolist(),
            "whirl": [list(w) for w in camp.whirl],
            "bode": {"channel": args.channel, "linear": bode},
            "api684": {
                "operating_rad_s": operating,
                "criticals": [c._asdict() for c in peaks],
                "note": "response peaks of the linear unbalance response on the --speeds grid; "
                "AF by the half-power method; separation margins in % of the nearer end of the "
                "operating range, required per API 617 (none when AF < 2.5)",
            },
            "critical_speed_map": speed_map,
            "note": "damped natural frequencies of the machine linearised at each speed, in "
            "frequency order; whirl of the translations ('forward' = with the spin); critical "
            "speeds where 1x meets a mode that does not whirl backward",
        },
        indent=2,
    )
    crit = ", ".join(f"{w:.4g}" for w in camp.critical_speeds) or "none in range"
    print(
        f"jaxrotor campbell: critical speeds {crit} rad/s; wrote {', '.join(written)} in {args.out}"
    )
    return 0
