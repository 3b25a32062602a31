"""``jaxrotor campbell``: Campbell diagram, critical speeds and the unbalance response (Bode)."""

from __future__ import annotations

import argparse
import itertools
import math
from pathlib import Path

from jaxrotor.cli._common import OutputFolder, UsageError, add_machine_flag, eprint, number_list
from jaxrotor.cli.modes import add_layout_flags, layout_parameters
from jaxrotor.model.choices import SPEED_UNITS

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
        help="the operating speed range [rad/s]; campbell.json and the output "
        "then give each critical speed's API 684 amplification factor and its separation margin "
        "beside API 617's required one",
    )
    p.add_argument(
        "--map",
        default=None,
        metavar="LO:HI:COUNT",
        help="on a machine with linear bearings only: the undamped critical speed map over COUNT "
        "support stiffnesses from LO to HI [N/m], log-spaced: critical_speed_map.png",
    )
    p.add_argument(
        "--channel",
        default=None,
        help="coordinate of the Bode plot (disk_x, disk_y, station_a_x, ..., journal_y; on a "
        "machine file e.g. node8_y; default disk_y, or the first unbalanced node's y)",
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


def nonlinear_synchronous(machine, speeds, channel: str, progress=None) -> dict:
    """The 1x amplitude [m] and phase [deg] of ``channel`` from nonlinear runs of the healthy
    machine (the one the linear model describes, :func:`jaxrotor.model.machine.healthy`) at
    ``speeds`` (> 0 only): a 0.3 s transient from the static equilibrium, then the last whole shaft
    periods of the record."""
    import numpy as np

    import jaxrotor
    from jaxrotor.linear import modal
    from jaxrotor.model import machine as mc

    speeds = [w for w in speeds if w > 0]
    record = max(0.2, 3 * 2 * math.pi / min(speeds))
    results = jaxrotor.sweep(
        mc.healthy(machine),
        speeds,
        transient_seconds=0.3,
        record_seconds=record,
        batch_size=2,
        progress=progress,
    )
    proto = jaxrotor.runs.sweeps.sweep_protocol(
        speeds, transient_seconds=0.3, record_seconds=record
    )
    t = proto.transient_seconds + jaxrotor.runs.sweeps.sample_times(proto)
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


def _operating(args):
    """--operating MIN:MAX [rad/s], or None."""
    if args.operating is None:
        return None
    try:
        lo, hi = (float(v) for v in args.operating.split(":"))
    except ValueError:
        raise UsageError(f"--operating = {args.operating!r}; allowed: MIN:MAX [rad/s]") from None
    if not 0 <= lo <= hi:
        raise UsageError(f"--operating = {args.operating!r}; allowed: 0 <= MIN <= MAX [rad/s]")
    return (lo, hi)


def _map_stiffnesses(args):
    """--map LO:HI:COUNT: COUNT log-spaced support stiffnesses [N/m], or None."""
    import numpy as np

    if args.map is None:
        return None
    try:
        a, b, count = args.map.split(":")
        lo_k, hi_k, count = float(a), float(b), int(count)
    except ValueError:
        raise UsageError(f"--map = {args.map!r}; allowed: LO:HI:COUNT [N/m]") from None
    if not (0 < lo_k < hi_k and count >= 2):
        raise UsageError(f"--map = {args.map!r}; allowed: 0 < LO < HI [N/m], COUNT >= 2")
    return np.geomspace(lo_k, hi_k, count)


def bode_channel(machine, requested: str | None) -> str:
    """The coordinate of the Bode plot: ``--channel``, else the paper's ``disk_y`` where the
    machine has it, else the y of the first unbalanced node (UsageError for an unknown name)."""
    from jaxrotor.model import machine as mc

    names = mc.coordinate_names(machine)
    if requested is None:
        if "disk_y" in names:
            return "disk_y"
        bodies = (*machine.disks, *machine.masses)
        unbalanced = [d.node for d in bodies if float(d.unbalance) > 0]
        node = unbalanced[0] if unbalanced else 0
        return names[int(mc.layout(machine).translation(node)[1])]
    if requested not in names:
        raise UsageError(f"--channel = {requested!r}; allowed: {', '.join(names)}")
    return requested


def run(args: argparse.Namespace) -> int:
    """The Campbell diagram, critical speeds, Bode plot (linear, and the nonlinear 1x beside
    it), API 684 margins and the critical speed map of the paper's rig (the layout flags) or of
    ``--machine FILE``: one path."""
    import numpy as np

    import jaxrotor
    from jaxrotor import plots
    from jaxrotor.cli._common import machine_from_args, print_sweep_progress
    from jaxrotor.files import save_figure, write_json
    from jaxrotor.linear import api684, modal

    speeds = _speeds(args)
    machine, params = machine_from_args(args, lambda a: layout_parameters(a, speeds[0]))
    args.channel = bode_channel(machine, args.channel)
    operating, stiffnesses = _operating(args), _map_stiffnesses(args)
    if speeds[0] == 0 and any(s.contact_law() == "ehl" for s in machine.supports):
        raise UsageError(
            "--speeds starts at 0 rad/s with --contact-law ehl (no EHL film at standstill); "
            "allowed: speeds > 0, or --contact-law hertz"
        )
    if args.nonlinear:
        jaxrotor.check_resolution(machine, max(speeds), 1e-5)
    args.out_folder = OutputFolder(args.out)
    args.status.text = "the linear analysis was not finished"
    eprint(f"jaxrotor campbell: {machine.name}: modes at {len(speeds)} speeds ...")
    camp = modal.campbell(machine, speeds)
    linear = modal.bode(machine, speeds, args.channel)
    nonlinear = None
    if args.nonlinear:
        args.status.text = "the linear analysis is done; the nonlinear runs were not finished"
        eprint(f"jaxrotor campbell: nonlinear runs at {len(speeds)} speeds for the 1x ...")
        nonlinear = nonlinear_synchronous(machine, speeds, args.channel, print_sweep_progress)
    fig, ax = plots.new_figure(figsize=(9, 6))
    plots.plot_campbell(
        camp, ax=ax, title=f"Campbell diagram - {machine.name}, healthy", units=args.units
    )
    fig.tight_layout()
    save_figure(fig, args.out / "campbell.png")
    written = ["campbell.png", "campbell.json"]
    responding = max(linear["amplitude_m"]) > 0
    if responding:
        fig, axes = plots.new_figure(2, 1, figsize=(8, 6))
        plots.plot_bode(
            linear, nonlinear, axes=axes,
            title=f"unbalance response of {args.channel} - {machine.name}",
        )  # fmt: skip
        fig.tight_layout()
        save_figure(fig, args.out / "bode.png")
        written.append("bode.png")
    else:
        eprint("jaxrotor campbell: the machine has no unbalance: no bode.png, no AF")
    peaks = []
    if responding and len(speeds) >= 3:
        peaks = api684.criticals(speeds, linear["amplitude_m"], operating)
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
        try:
            crit_map = api684.critical_speed_map(machine, stiffnesses)
        except jaxrotor.ParameterError as err:
            raise UsageError(f"--map: {err}") from None
        speed_map = {
            "stiffness_n_per_m": stiffnesses.tolist(),
            "critical_speeds_rad_s": crit_map.tolist(),
        }
        fig, ax = plots.new_figure(figsize=(7, 5))
        plots.plot_critical_speed_map(stiffnesses, crit_map, operating, ax=ax, title=machine.name)
        fig.tight_layout()
        save_figure(fig, args.out / "critical_speed_map.png")
        written.append("critical_speed_map.png")
    report = {
        "command": "jaxrotor " + " ".join(args.argv),
        "machine": {"name": machine.name, "file": args.machine and str(args.machine)},
        "speeds_rad_s": speeds,
        "critical_speeds_rad_s": camp.critical_speeds,
        "modes_hz": camp.frequency_hz.tolist(),
        "damping_ratios": camp.damping_ratio.tolist(),
        "log_decrements": camp.log_decrement.tolist(),
        "dominant": [list(d) for d in camp.dominant],
        "whirl": [list(w) for w in camp.whirl],
        "excitations_hz": {k: np.asarray(v).tolist() for k, v in camp.excitations.items()},
        "crossings": [c._asdict() for c in camp.crossings],
        "bode": {"channel": args.channel, "linear": linear, "nonlinear": nonlinear},
        "api684": {
            "operating_rad_s": operating,
            "criticals": [c._asdict() for c in peaks],
            "note": "response peaks of the linear unbalance response on the --speeds grid; "
            "AF by the half-power method; separation margins in % of the nearer end of the "
            "operating range, required per API 617 (none when AF < 2.5)",
        },
        "critical_speed_map": speed_map,
        "parameters": jaxrotor.describe(machine),
        "note": "damped natural frequencies of the healthy machine linearised at each speed "
        "(docs/model.md §6), in frequency order; whirl of the translations ('forward' = with "
        "the spin); critical speeds where 1x meets a mode that whirls neither backward nor in "
        "torsion",
    }
    if params is not None:
        report["paper_parameters"] = jaxrotor.describe(params)
    write_json(args.out / "campbell.json", report, indent=2)
    crit = ", ".join(f"{w:.4g}" for w in camp.critical_speeds) or "none in range"
    print(
        f"jaxrotor campbell: critical speeds {crit} rad/s; wrote {', '.join(written)} in {args.out}"
    )
    return 0
