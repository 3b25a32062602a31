"""``jaxrotor design``: tune the damper by gradients, then verify with the full protocol."""

from __future__ import annotations

import argparse
from pathlib import Path

from ._common import UsageError, eprint, non_negative_float, positive_float

HELP = "tune the damper by gradients to lower fault-line amplitudes"
DESIGN_NAMES = {
    "clearance": "damper.radial_clearance",
    "stiffness": "damper.retainer_stiffness",
    "viscosity": "damper.viscosity",
    "length": "damper.length",
    "radius": "damper.radius",
}


def add_parser(sub) -> None:
    des = sub.add_parser(
        "design",
        help=HELP,
        description="Optimise damper parameters (log space, within bounds, optax adam) to lower "
        "the amplitude of fault lines n f_i +- m f, then verify the design by an "
        "independent re-simulation with the full protocol.",
    )
    des.add_argument(
        "--objective",
        default=None,
        help="comma-separated fault lines, e.g. '2f_i+f,2f_i' (default: the k largest)",
    )
    des.add_argument("--k-largest", type=int, default=3, help="k for the default objective (3)")
    des.add_argument(
        "--channel",
        default="station_b_y",
        choices=["disk_x", "disk_y", "station_b_x", "station_b_y", "journal_x", "journal_y"],
        help="measured channel (station_b_y)",
    )
    des.add_argument(
        "--quantity",
        choices=["displacement", "acceleration"],
        default="displacement",
        help="lines in displacement [m] or acceleration [m/s^2] (displacement)",
    )
    des.add_argument("--speeds", default="100", help="comma-separated speeds [rad/s] (100)")
    des.add_argument(
        "--combine",
        choices=["mean", "max"],
        default="mean",
        help="combine speeds by mean or smooth max (mean)",
    )
    des.add_argument(
        "--params",
        default="clearance,stiffness,viscosity",
        help="design variables among clearance, stiffness, viscosity, length, radius",
    )
    des.add_argument(
        "--bounds",
        default="",
        help="e.g. 'clearance=4e-5:2.5e-4,stiffness=5e5:2e7,viscosity=2e-3:0.2' (SI)",
    )
    des.add_argument("--steps", type=int, default=20, help="optimizer iterations (20)")
    des.add_argument(
        "--learning-rate",
        type=positive_float,
        default=0.2,
        help="adam step in log-sigmoid coordinates (0.2)",
    )
    des.add_argument("--sfd", choices=["A", "B"], default="B", help="damper location (B)")
    des.add_argument(
        "--eccentricity-limit",
        type=positive_float,
        default=0.8,
        help="largest allowed journal eccentricity ratio (0.8)",
    )
    des.add_argument(
        "--defect-profile",
        choices=["rectangular", "smooth"],
        default="rectangular",
        help="defect window: the paper's rectangular one, or smooth",
    )
    des.add_argument(
        "--verify-periods",
        type=non_negative_float,
        default=500,
        help="transient periods of the verification runs (500, the paper's)",
    )
    des.add_argument(
        "--out",
        type=Path,
        default=Path("results") / "design",
        help="output folder (./results/design)",
    )
    des.set_defaults(run=run)


def _parse(args):
    from .. import sensitivity as sens

    try:
        wrt = tuple(DESIGN_NAMES[n.strip()] for n in args.params.split(",") if n.strip())
    except KeyError as err:
        raise UsageError(f"--params: unknown {err}; allowed: {sorted(DESIGN_NAMES)}") from None
    bounds = {}
    try:
        for item in filter(None, args.bounds.split(",")):
            name, rng = item.split("=")
            lo, hi = (float(v) for v in rng.split(":"))
            bounds[DESIGN_NAMES[name.strip()]] = (lo, hi)
    except (ValueError, KeyError):
        raise UsageError(
            f"--bounds = {args.bounds!r}: expected name=lo:hi,... with names among "
            f"{sorted(DESIGN_NAMES)}, e.g. clearance=4e-5:2.5e-4"
        ) from None
    try:
        speeds = tuple(float(s) for s in args.speeds.split(","))
    except ValueError:
        raise UsageError(f"--speeds = {args.speeds!r}: expected comma-separated numbers") from None
    if any(not w > 0 for w in speeds):
        raise UsageError("--speeds must be > 0 rad/s")
    lines = tuple(s.strip() for s in args.objective.split(",")) if args.objective else None
    try:
        for lab in lines or ():
            sens.parse_line(lab)
    except ValueError as err:
        raise UsageError(f"--objective: {err}") from None
    return wrt, bounds, speeds, lines


def _print_iteration(rec) -> None:
    from ..design_loop import UNITS

    ps = ", ".join(
        f"{p.split('.')[-1]} = {x:.4g} {UNITS.get(p, '')}" for p, x in rec["params"].items()
    )
    eprint(
        f"iter {rec['iteration']:3d}  J = {rec['objective']:.4e}  "
        f"({rec['relative_objective']:.3f} J0)  eps_max = {rec['max_eccentricity']:.3f}  "
        f"|grad| = {rec['gradient_norm']:.2e}  {ps}"
    )


def run(args: argparse.Namespace) -> int:
    import numpy as np
    import optax

    import jaxrotor

    from .. import analysis, plots
    from .. import design_loop as dsg
    from .. import sensitivity as sens
    from ..files import save_figure, write_json

    try:
        wrt, bounds, speeds, lines = _parse(args)
    except UsageError as err:
        eprint(f"jaxrotor design: error: {err}")
        return 2
    params = jaxrotor.paper_parameters(sfd_location=args.sfd, defect_profile=args.defect_profile)
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    objective = sens.make_objective(
        params,
        lines,
        k_largest=args.k_largest,
        channel=args.channel,
        quantity=args.quantity,
        speeds=speeds,
        combine=args.combine,
    )
    eprint(
        f"jaxrotor design: objective lines {objective.lines} of {args.channel} at {speeds} rad/s"
    )
    try:
        result = dsg.design(
            objective,
            params,
            wrt=wrt,
            bounds=bounds,
            steps=args.steps,
            optimizer=optax.adam(args.learning_rate),
            eccentricity_limit=args.eccentricity_limit,
            progress=_print_iteration,
        )
    except ValueError as err:
        eprint(f"jaxrotor design: error: {err}")
        return 2
    units = {p: dsg.UNITS.get(p, "") for p in result.wrt}
    write_json(
        out / "history.json",
        {
            "wrt": list(result.wrt),
            "units": units,
            "initial_objective": result.initial_objective,
            "final_objective": result.final_objective,
            "history": result.history,
        },
    )
    fig, ax = plots.new_figure()
    plots.plot_convergence(result.history, result.wrt, ax=ax)
    ax.set_title("design convergence", fontsize=9)
    fig.tight_layout()
    save_figure(fig, out / "convergence.png")

    # independent verification: concrete runs with the full protocol, before and after
    verify = {}
    fig, axes = plots.new_figure(len(speeds), 1, figsize=(9, 3.5 * len(speeds)), squeeze=False)
    for k, w in enumerate(speeds):
        record, _ = analysis.bin_aligned_record(w, params.bearing, 1.0)
        proto = jaxrotor.make_protocol(
            w, transient_periods=args.verify_periods, record_seconds=record
        )
        fr = analysis.fault_frequencies(params.bearing, w)
        row = {}
        for tag, p in (("before", params), ("after", result.params)):
            res = jaxrotor.simulate(p, w, protocol=proto)
            amps = np.asarray(sens.line_amplitudes(res, objective, w))
            row[tag] = {
                "line_amplitudes": dict(zip(objective.lines, map(float, amps), strict=True)),
                "objective": float(np.sqrt(np.sum(amps**2))),
                "max_eccentricity_ratio": float(res.diagnostics["max_eccentricity_ratio"]),
            }
            f, a = analysis.amplitude_spectrum(res.channels[args.channel], res.sample_rate)
            axes[k, 0].plot(np.asarray(f), np.asarray(a), lw=0.8, label=tag)
        axes[k, 0].set_xlim(0, 14 * fr["f_i"])
        axes[k, 0].set_xlabel("frequency [Hz]")
        axes[k, 0].set_ylabel(f"{args.channel} amplitude [m]")
        axes[k, 0].set_title(f"{w:g} rad/s: before / after design (full protocol)", fontsize=9)
        axes[k, 0].legend()
        verify[str(w)] = row
    fig.tight_layout()
    save_figure(fig, out / "before_after.png")
    report = {
        "objective": {
            "lines": objective.lines,
            "channel": args.channel,
            "quantity": args.quantity,
            "speeds_rad_s": speeds,
            "combine": args.combine,
        },
        "initial": {p: float(jaxrotor.get(params, p)) for p in wrt},
        "final": {p: float(jaxrotor.get(result.params, p)) for p in wrt},
        "units": units,
        "objective_short_protocol": {
            "before": result.initial_objective,
            "after": result.final_objective,
        },
        "verification_full_protocol": verify,
        "parameters": jaxrotor.describe(result.params),
    }
    write_json(out / "design.json", report, default=float)
    for w, row in verify.items():
        print(
            f"jaxrotor design: {w} rad/s, full protocol: J {row['before']['objective']:.4e} -> "
            f"{row['after']['objective']:.4e} m"
        )
    print(f"jaxrotor: wrote {out / 'design.json'}, history.json, convergence.png, before_after.png")
    return 0
