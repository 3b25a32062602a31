"""``jaxrotor design``: tune the damper by gradients, then verify with the full protocol."""

from __future__ import annotations

import argparse
from pathlib import Path

from jaxrotor.cli._common import (
    OutputFolder,
    UsageError,
    add_film_flag,
    add_machine_flag,
    counting,
    damper_model_kwargs,
    eprint,
    non_negative,
    number_list,
    positive,
)
from jaxrotor.model.choices import (
    DAMPER_LOCATIONS,
    DEFECT_PROFILES,
    OBJECTIVE_QUANTITIES,
    SPEED_COMBINATIONS,
)

HELP = "tune the damper by gradients to lower fault-line amplitudes"
DESIGN_NAMES = {  # flag name -> the damper's variable
    "clearance": "radial_clearance",
    "stiffness": "retainer_stiffness",
    "viscosity": "viscosity",
    "length": "length",
    "radius": "radius",
}


def add_parser(sub, common) -> None:
    des = sub.add_parser(
        "design",
        help=HELP,
        parents=[common],
        description="Optimise damper parameters (log space, within bounds, optax adam) to lower "
        "the amplitude of fault lines n f_i +- m f, then verify the design by an independent "
        "re-simulation with the full protocol.",
    )
    des.add_argument(
        "--objective",
        default=None,
        help="comma-separated fault lines, e.g. '2f_i+f,2f_i' (default: the "
        "--k-largest largest fault lines of the channel)",
    )
    des.add_argument("--k-largest", type=counting(1), default=3, help="k for the default objective")
    des.add_argument(
        "--channel",
        default=None,
        help="measured coordinate (default: the y of the faulty bearing's node, the paper's "
        "station_b_y)",
    )
    des.add_argument(
        "--quantity",
        choices=OBJECTIVE_QUANTITIES,
        default="displacement",
        help="lines in displacement [m] or acceleration [m/s^2]",
    )
    des.add_argument("--speeds", default="100", help="comma-separated speeds [rad/s]")
    des.add_argument(
        "--combine",
        choices=SPEED_COMBINATIONS,
        default="mean",
        help="combine speeds by mean or smooth max",
    )
    des.add_argument(
        "--params",
        default="clearance,stiffness,viscosity",
        help=f"design variables among {', '.join(DESIGN_NAMES)}",
    )
    des.add_argument(
        "--bounds",
        default="",
        help="name=lo:hi,... in SI units, e.g. 'clearance=4e-5:2.5e-4,"
        "stiffness=5e5:2e7,viscosity=2e-3:0.2' (default: those)",
    )
    des.add_argument("--steps", type=counting(1), default=20, help="optimizer iterations")
    des.add_argument(
        "--learning-rate", type=positive(), default=0.2, help="adam step in log-sigmoid coordinates"
    )
    des.add_argument("--sfd", choices=DAMPER_LOCATIONS, default="B", help="damper location")
    des.add_argument(
        "--eccentricity-limit",
        type=positive(),
        default=0.8,
        help="largest allowed journal eccentricity ratio (< 1)",
    )
    des.add_argument(
        "--defect-profile",
        choices=DEFECT_PROFILES,
        default="rectangular",
        help="defect window: the paper's rectangular one, or smooth",
    )
    add_film_flag(des)
    des.add_argument(
        "--robustness",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="report the objective of the initial and the final design under the other damper "
        "models (pi/full film, fluid inertia, end seals), short protocol",
    )
    des.add_argument(
        "--verify-periods",
        type=non_negative("shaft periods"),
        default=None,
        help="transient periods of the verification runs (default: the settled transient; "
        "the paper's protocol is 500)",
    )
    des.add_argument("--out", type=Path, default=Path("results") / "design", help="output folder")
    add_machine_flag(des)
    des.add_argument(
        "--record",
        type=positive("s"),
        default=0.25,
        help="the least recorded time of each design run [s] (after a 0.1 s transient from "
        "the static equilibrium; whole shaft periods)",
    )
    des.set_defaults(run=run)


def _paper(args):
    """The paper's parameters the flags ask for (without --machine)."""
    import jaxrotor

    return jaxrotor.paper_parameters(
        sfd_location=args.sfd, defect_profile=args.defect_profile, **damper_model_kwargs(args)
    )


def _parse(args):
    """(machine, design paths, bounds by path, speeds, objective lines or None, channel) of
    the flags, each checked."""
    import jaxrotor
    from jaxrotor.cli._common import machine_from_args
    from jaxrotor.lines import analysis
    from jaxrotor.model import machine as mc
    from jaxrotor.model import machines

    names = [n.strip() for n in args.params.split(",") if n.strip()]
    unknown = [n for n in names if n not in DESIGN_NAMES]
    if unknown or not names:
        raise UsageError(
            f"--params = {args.params!r}: {unknown or 'none given'}; allowed: "
            f"{', '.join(DESIGN_NAMES)}, comma-separated"
        )
    machine, _ = machine_from_args(args, _paper)
    try:
        paths = machines.damper_paths(machine, [DESIGN_NAMES[n] for n in names])
    except jaxrotor.ParameterError as err:
        raise UsageError(f"{err}; allowed: a machine with a [[damper]]") from None
    by_name = dict(zip(names, paths, strict=True))
    bounds = {}
    for item in filter(None, args.bounds.split(",")):
        try:
            name, rng = item.split("=")
            lo, hi = (float(v) for v in rng.split(":"))
            path = by_name.get(name.strip()) or _path_of(machine, name.strip())
        except (ValueError, KeyError):
            raise UsageError(
                f"--bounds = {args.bounds!r}: {item!r} is not name=lo:hi; allowed: names among "
                f"{', '.join(DESIGN_NAMES)}, e.g. clearance=4e-5:2.5e-4"
            ) from None
        if not 0 < lo < hi < float("inf"):
            raise UsageError(
                f"--bounds = {args.bounds!r}: {name} = {lo:g}:{hi:g}; allowed: "
                "0 < lo < hi (SI units)"
            )
        bounds[path] = (lo, hi)
    speeds = tuple(number_list(args.speeds, "--speeds"))
    if not speeds or any(not 0 < w < float("inf") for w in speeds):
        raise UsageError(f"--speeds = {args.speeds!r}; allowed: comma-separated speeds > 0 rad/s")
    if not args.eccentricity_limit < 1:
        raise UsageError(
            f"--eccentricity-limit = {args.eccentricity_limit:g}; allowed: "
            "0 < limit < 1 (the journal must stay off the damper wall)"
        )
    lines = tuple(s.strip() for s in args.objective.split(",")) if args.objective else None
    try:
        for lab in lines or ():
            analysis.parse_line(lab)
    except ValueError as err:
        raise UsageError(f"--objective = {args.objective!r}: {err}") from None
    channel = args.channel or mc.reference_channel(machine)
    if channel not in mc.coordinate_names(machine):
        raise UsageError(
            f"--channel = {channel!r}; allowed: {', '.join(mc.coordinate_names(machine))}"
        )
    for w in speeds:
        jaxrotor.check_resolution(machine, w, 1e-5)
    return machine, paths, bounds, speeds, lines, channel


def _path_of(machine, name: str) -> str:
    """The damper path of a --bounds name that --params did not list."""
    from jaxrotor.model import machines

    return machines.damper_paths(machine, [DESIGN_NAMES[name]])[0]


def _print_iteration(rec) -> None:
    from jaxrotor.gradients.design import unit_of

    ps = ", ".join(f"{p.split('.')[-1]} = {x:.4g} {unit_of(p)}" for p, x in rec["params"].items())
    eprint(
        f"iter {rec['iteration']:3d}  J = {rec['objective']:.4e}  "
        f"({rec['relative_objective']:.3f} J0)  eps_max = {rec['max_eccentricity']:.3f}  "
        f"|grad| = {rec['gradient_norm']:.2e}  {ps}"
    )


def recording(args, path: Path, report, header: dict):
    """A progress callback that calls ``report(rec)``, then writes the iterations so far to
    ``path`` (``"finished": false``), so that an interrupted design keeps them, and keeps the
    interruption line up to date."""
    from jaxrotor.files import write_json

    history: list[dict] = []

    def progress(rec) -> None:
        report(rec)
        history.append(rec)
        write_json(path, {**header, "finished": False, "history": history}, indent=2)
        args.status.text = (
            f'{len(history)} of {args.steps} iterations done, kept in {path} ("finished": false)'
        )

    return progress


def run(args: argparse.Namespace) -> int:
    """The damper of the paper's rig (the layout flags) or of ``--machine FILE`` tuned by
    gradients, then verified by longer runs and under the other damper models: one path."""
    import optax

    import jaxrotor
    from jaxrotor import plots
    from jaxrotor.files import save_figure, write_json
    from jaxrotor.gradients import design as dsg
    from jaxrotor.gradients import sensitivity as sens

    machine, wrt, bounds, speeds, lines, channel = _parse(args)
    args.out_folder = OutputFolder(args.out)
    out = args.out
    args.status.text = "the design had not finished its first iteration"
    objective = sens.make_objective(
        machine,
        lines,
        k_largest=args.k_largest,
        channel=channel,
        quantity=args.quantity,
        speeds=speeds,
        combine=args.combine,
        min_record=args.record,
    )
    eprint(
        f"jaxrotor design: {machine.name}: objective lines {', '.join(objective.lines)} of "
        f"{channel} at {', '.join(f'{w:g}' for w in speeds)} rad/s, {args.steps} steps"
    )
    units = {p: dsg.unit_of(p) for p in wrt}
    header = {
        "command": "jaxrotor " + " ".join(args.argv),
        "machine": {"name": machine.name, "file": args.machine and str(args.machine)},
        "wrt": list(wrt),
        "units": units,
    }
    result = dsg.design(
        objective,
        machine,
        wrt=wrt,
        bounds=bounds,
        steps=args.steps,
        optimizer=optax.adam(args.learning_rate),
        eccentricity_limit=args.eccentricity_limit,
        progress=recording(args, out / "history.json", _print_iteration, header),
    )
    write_json(
        out / "history.json",
        {
            **header,
            "finished": True,
            "initial_objective": result.initial_objective,
            "final_objective": result.final_objective,
            "history": result.history,
        },
    )
    fig, ax = plots.new_figure()
    plots.plot_convergence(result.history, result.wrt, ax=ax)
    ax.set_title(f"design convergence - {machine.name}", fontsize=9)
    fig.tight_layout()
    save_figure(fig, out / "convergence.png")
    args.status.text = "the design finished; its verification runs were not"
    eprint("jaxrotor design: verifying by longer runs (settled transient, resolving record) ...")
    signals: dict = {}
    verification = dsg.verify(
        objective, machine, result.params, transient_periods=args.verify_periods, signals=signals
    )
    fig = plots.plot_design_verification(verification, signals, objective, machine)
    save_figure(fig, out / "before_after.png")
    robust = None
    if args.robustness:
        robust = dsg.model_robustness(objective, machine, result.params)
        for name, row in robust.items():
            eprint(
                f"jaxrotor design: under the {name}: J {row['initial']:.4e} -> "
                f"{row['final']:.4e} m ({row['ratio']:.3f}x)"
                + (" (the design's model)" if row["design_model"] else "")
            )
    report = {
        **header,
        "objective": {
            "lines": objective.lines,
            "channel": channel,
            "quantity": args.quantity,
            "speeds_rad_s": speeds,
            "combine": args.combine,
        },
        "initial": {p: float(jaxrotor.get(machine, p)) for p in wrt},
        "final": {p: float(jaxrotor.get(result.params, p)) for p in wrt},
        "objective_short_protocol": {
            "before": result.initial_objective,
            "after": result.final_objective,
        },
        "verification": verification,
        "robustness": robust,
        "parameters": jaxrotor.describe(result.params),
        "note": "objective: J = sqrt(sum of the lines' squared amplitudes) in the channel, each "
        "line at its exact frequency (Hann projection), a short run (0.1 s transient, a record "
        "of whole shaft periods); verification: the initial and the designed machine re-run "
        "with the settled transient (or --verify-periods) and a record that resolves the "
        "bearing's lattice, the lines fitted with their one-sigma uncertainty (lattice "
        "estimator), J's sigma to first order, the verdict 'undecided' where the one-sigma "
        "intervals of J overlap; variables in SI units (m, N/m, Pa s)",
    }
    write_json(out / "design.json", report, default=float)
    for w, row in verification.items():
        before, after = row["before"], row["after"]
        print(
            f"jaxrotor design: {w} rad/s, verified: J {before['objective']:.4e} ± "
            f"{before['objective_uncertainty']:.2e} -> {after['objective']:.4e} ± "
            f"{after['objective_uncertainty']:.2e}: {row['verdict']}"
        )
    print(
        f"jaxrotor design: wrote design.json, history.json, convergence.png, before_after.png "
        f"in {out}"
    )
    return 0
