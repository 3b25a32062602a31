"""``jaxrotor jump``: the multiple-orbit band of a rotor on a pi-film SFD, two ways."""

from __future__ import annotations

import argparse
from pathlib import Path

from jaxrotor.cli._common import (
    OutputFolder,
    UsageError,
    add_film_flag,
    add_machine_flag,
    damper_model_kwargs,
    eprint,
    non_negative,
    number_list,
    positive,
)

HELP = "the jump of a rigid rotor on the SFD: CCO band against run-up/run-down integration"


def add_parser(sub, common) -> None:
    p = sub.add_parser(
        "jump",
        help=HELP,
        parents=[common],
        description="A rigid rotor of mass M on the paper's pi-film damper with a centring "
        "spring k and unbalance u (docs/model.md §7): the band of coexisting orbits from the "
        "circular-centred-orbit balance and from stepped, phase-continuous run-up and run-down "
        "time integration; and, for the paper's rotor with the damper on B and on A, the number "
        "of distinct orbits reached from 16 initial states at each --attractor-speeds. Writes "
        "jump.json and jump.png.",
    )
    p.add_argument("--mass", type=positive("kg"), default=10.0, help="rotor mass M [kg]")
    p.add_argument("--stiffness", type=positive("N/m"), default=2.0e6, help="centring spring k")
    p.add_argument(
        "--unbalance-ratio",
        type=non_negative("(u / c_s)"),
        default=0.4,
        help="unbalance eccentricity u as a fraction of the damper clearance c_s = 80 µm",
    )
    p.add_argument("--gravity", type=non_negative("m/s^2"), default=0.0, help="gravity [m/s^2]")
    add_film_flag(p)
    p.add_argument(
        "--speeds",
        default="1300:1700:81",
        help="speed levels of the run-up (and, reversed, the run-down): START:STOP:COUNT or a "
        "comma-separated list [rad/s]",
    )
    p.add_argument("--dwell", type=positive("s"), default=0.15, help="time held at each level")
    p.add_argument(
        "--attractor-speeds",
        default="100,150,200",
        help="speeds [rad/s] of the paper's rotor searched for coexisting orbits ('none': skip)",
    )
    add_machine_flag(p)
    p.add_argument("--out", type=Path, default=Path("results") / "jump", help="output folder")
    p.set_defaults(run=run)


def _machine(args):
    """The machine of the run: the rig the flags describe (:func:`jaxrotor.runs.jump.rig_machine`),
    or the --machine file (the rig's flags refused beside it)."""
    import jaxrotor
    from jaxrotor.cli._common import load_machine, refuse_beside_machine
    from jaxrotor.runs import jump

    if args.machine is None:
        sfd = jaxrotor.paper_parameters(sfd_location="B", **damper_model_kwargs(args)).damper
        ratio = args.unbalance_ratio * float(sfd.radial_clearance)
        rig = jump.JumpRig(args.mass, args.stiffness, ratio, args.gravity, sfd)
        return jump.rig_machine(jump.check_rig(rig))
    refuse_beside_machine(
        args,
        ("--mass", "--stiffness", "--unbalance-ratio", "--gravity", "--film", "--fluid-inertia",
         "--end-seal"),
        "the machine file gives the rotor, its unbalance, gravity and the damper",
    )  # fmt: skip
    return load_machine(args)


def run(args: argparse.Namespace) -> int:
    """The jump of the rig (the flags) or of ``--machine FILE``: one path. The stepped run-up
    and run-down of the machine (:func:`jaxrotor.runs.jump.stepped_sweep`), the band where they
    differ, the CCO band where the machine is a rigid rotor on its damper
    (:func:`jaxrotor.runs.jump.cco_rig`), and the attractors at --attractor-speeds (of the paper's
    rotor, damper on B and on A; of the file's machine with --machine)."""
    import numpy as np

    import jaxrotor
    from jaxrotor import plots
    from jaxrotor.cli._common import ProgressPrinter
    from jaxrotor.files import save_figure, write_json
    from jaxrotor.runs import jump

    levels = number_list(args.speeds, "--speeds")
    if len(levels) < 3 or any(w <= 0 for w in levels) or np.any(np.diff(levels) <= 0):
        raise UsageError(
            f"--speeds = {args.speeds!r}: allowed: at least 3 increasing speeds > 0 rad/s"
        )
    attractor_speeds = (
        []
        if args.attractor_speeds == "none"
        else number_list(args.attractor_speeds, "--attractor-speeds")
    )
    if any(w <= 0 for w in attractor_speeds):
        raise UsageError(f"--attractor-speeds = {args.attractor_speeds!r}: allowed: speeds > 0")
    machine = _machine(args)
    if not any(s.has_film for s in machine.supports):
        raise UsageError(f"--machine {args.machine}: no [[damper]], so no journal orbit to follow")
    args.out_folder = OutputFolder(args.out)
    cco, rig, why = None, None, None
    try:
        rig = jump.cco_rig(machine)
    except jaxrotor.ParameterError as err:
        why = str(err)
        eprint(f"jaxrotor jump: no CCO band: {why}")
    if rig is not None:
        args.status.text = "the CCO analysis was not finished"
        cco = jump.cco_band(rig, levels)
        eprint(f"jaxrotor jump: CCO bands {cco.bands} rad/s")
    eprint(f"jaxrotor jump: {machine.name}: run-up and run-down over {len(levels)} levels ...")
    args.status.text = "the run-up/run-down integration was not finished"
    up, down = (
        jump.stepped_sweep(
            machine, order, dwell_s=args.dwell, progress=ProgressPrinter(args.status)
        )
        for order in (levels, levels[::-1])
    )
    band = jump.time_band(up, down)
    eprint(f"jaxrotor jump: time-integration band {band} rad/s")
    searched = (
        [(f"paper rotor, SFD {loc}", jaxrotor.paper_parameters(sfd_location=loc)) for loc in "BA"]
        if args.machine is None
        else [(machine.name, machine)]
    )
    attractors = []
    for label, system in searched:
        for w in attractor_speeds:
            args.status.text = f"searching the {label} for coexisting orbits"
            count, _ = jump.count_attractors(system, w)
            eprint(f"jaxrotor jump: {label}, {w:g} rad/s: {count} distinct orbit(s)")
            attractors.append(
                {"machine": label, "speed_rad_s": w, "initial_states": 16, "distinct_orbits": count}
            )
    main_band = cco.bands[0] if cco and cco.bands else None
    agreement = None
    if main_band and band:
        agreement = {
            "low_relative_difference": band[0] / main_band[0] - 1,
            "high_relative_difference": band[1] / main_band[1] - 1,
        }
    fig, ax = plots.new_figure(figsize=(8, 5))
    if cco is not None:
        for w, sols in zip(cco.speeds, cco.solutions, strict=True):
            ax.plot([w] * len(sols), sols, ".", color="0.6", ms=3)
        ax.plot([], [], ".", color="0.6", label="CCO solutions")
        for lo, hi in cco.bands:
            ax.axvspan(lo, hi, color="C2", alpha=0.12)
    elif band:
        ax.axvspan(*band, color="C2", alpha=0.12, label="the two differ")
    shaded = " (shaded: CCO band of 3 orbits)" if cco is not None else ""
    draw_sweeps(
        ax, up, down, "journal orbit eccentricity ratio |x| / c_s [-]",
        f"stepped run-up and run-down - {machine.name}{shaded}",
    )  # fmt: skip
    fig.tight_layout()
    save_figure(fig, args.out / "jump.png")
    write_json(
        args.out / "jump.json",
        {
            "command": "jaxrotor " + " ".join(args.argv),
            "machine": {"name": machine.name, "file": args.machine and str(args.machine)},
            "rig": None
            if rig is None
            else {
                "mass_kg": rig.mass,
                "stiffness_n_per_m": rig.stiffness,
                "unbalance_m": rig.unbalance,
                "gravity_m_per_s2": rig.gravity,
                "damper": jaxrotor.describe(rig.damper, "damper."),
            },
            "cco": None if why is None else {"applies": False, "why": why},
            "cco_band_rad_s": list(main_band) if main_band else None,
            "cco_bands_rad_s": [list(b) for b in cco.bands] if cco else None,
            "time_band_rad_s": band,
            "agreement": agreement,
            "run_up": {
                "speeds_rad_s": up.speeds.tolist(),
                "eccentricity": up.eccentricity.tolist(),
                "spread": up.spread.tolist(),
            },
            "run_down": {
                "speeds_rad_s": down.speeds.tolist(),
                "eccentricity": down.eccentricity.tolist(),
                "spread": down.spread.tolist(),
            },
            "cco_solutions": [s.tolist() for s in cco.solutions] if cco else None,
            "protocol": {"dwell_s": args.dwell, "ramp_s": 0.01, "dt_s": 1e-5, "measure_s": 0.02},
            "attractors": attractors,
            "note": "the first damper's journal, mean |x| / c_s over the last 0.02 s of each "
            "dwell ('spread': max - min there), by the machine's own equations; the CCO band "
            "by the closed-form balance of a rigid rotor on its damper (docs/model.md §7)",
        },
        indent=2,
    )
    print(
        f"jaxrotor jump: CCO band {main_band}, time band {band} rad/s; wrote jump.json, jump.png "
        f"in {args.out}"
    )
    return 0


def draw_sweeps(ax, up, down, ylabel: str, title: str) -> None:
    """The run-up and run-down orbits (:class:`jaxrotor.runs.jump.SweepResult`) against speed
    [rad/s], the eccentricity ratio on 0..1."""
    ax.plot(up.speeds, up.eccentricity, "-", color="C3", label="run-up (time integration)")
    ax.plot(down.speeds, down.eccentricity, "--", color="C0", label="run-down (time integration)")
    ax.set_xlabel("shaft speed [rad/s]")
    ax.set_ylabel(ylabel)
    ax.set_ylim(0, 1)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
