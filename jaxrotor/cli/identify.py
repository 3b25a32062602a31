"""``jaxrotor identify``: fit parameters to measured line amplitudes
(jaxrotor.gradients.identify)."""

from __future__ import annotations

import argparse
import datetime as _dt
import math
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
from jaxrotor.model.choices import DEFECT_PROFILES, SFD_LOCATIONS

HELP = "fit parameters to target line amplitudes (Levenberg-Marquardt, standard errors)"


def add_parser(sub, common) -> None:
    p = sub.add_parser(
        "identify",
        help=HELP,
        parents=[common],
        description="Fit the --free parameters so that the model's line amplitudes match the "
        "targets (a JSON list of {line, channel, speed [rad/s], amplitude [m], sigma [m]}): "
        "Levenberg-Marquardt in log space on jacfwd Jacobians, within bounds; writes "
        "identify.json (fitted values and standard errors, singular values, what is not "
        "identifiable, residuals). docs/model.md §10.",
    )
    p.add_argument(
        "--targets",
        type=Path,
        required=True,
        help="targets JSON file, or paper:fundamental / paper:figs7-9 for the paper's quoted "
        "amplitudes (no SFD, L = 1 mm, disk_y, sigma 10 %%)",
    )
    p.add_argument(
        "--free",
        default="rotor.unbalance_eccentricity",
        help="comma-separated dotted paths of the float leaves to fit (see `describe`), e.g. "
        "rotor.unbalance_eccentricity,damper.radial_clearance",
    )
    p.add_argument(
        "--bounds",
        default="",
        help="PATH=LOW:HIGH,... in the leaves' SI units (default: the plausible range of "
        "jaxrotor.gradients.identify.PLAUSIBLE_BOUNDS, else a factor 10 about the start)",
    )
    p.add_argument(
        "--start",
        default="",
        help="PATH=VALUE,... the free leaves' starting values in their SI units (default: the "
        "paper's parameters), e.g. rotor.unbalance_eccentricity=3e-5",
    )
    p.add_argument(
        "--sfd",
        choices=SFD_LOCATIONS,
        default="none",
        help="squeeze-film damper under bearing A, B or none",
    )
    p.add_argument(
        "--n-balls",
        default="8",
        help="number of balls, or a comma list to enumerate (a discrete unknown), e.g. 7,8,9",
    )
    p.add_argument(
        "--defect-width", type=non_negative("m"), default=1.0e-3, help="defect width L [m]"
    )
    p.add_argument(
        "--defect-profile",
        choices=DEFECT_PROFILES,
        default="rectangular",
        help="rectangular window (paper, Eq. 17) or smooth",
    )
    add_defect_flag(p)
    add_film_flag(p)
    p.add_argument(
        "--transient-seconds",
        type=non_negative("s"),
        default=0.3,
        help="discarded transient of each run [s] (the targets are steady-state lines)",
    )
    p.add_argument("--record", type=positive("s"), default=0.5, help="least record of each run [s]")
    p.add_argument(
        "--max-iterations", type=counting(1), default=25, help="Levenberg-Marquardt steps"
    )
    p.add_argument(
        "--out", type=Path, default=None, help="output folder (default ./results/identify-<time>)"
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    add_machine_flag(p)
    p.set_defaults(run=run)


def parse_bounds(text: str) -> dict:
    return parse_ranges(text, "--bounds", "damper.radial_clearance=4e-5:2.5e-4")


def apply_start(params, text: str, free):
    """``params`` with the --start values (each a free leaf's, > 0: the fit is in log space)."""
    import jaxrotor

    for item in (s for s in text.split(",") if s.strip()):
        path, sep, value = item.partition("=")
        path = path.strip()
        try:
            number = float(value)
        except ValueError:
            number = math.nan
        if not sep or not math.isfinite(number) or number <= 0:
            raise UsageError(
                f"--start = {item!r}; allowed: PATH=VALUE with a finite value > 0 (the fit is in "
                "log space), e.g. rotor.unbalance_eccentricity=3e-5"
            )
        if path not in free:
            raise UsageError(f"--start: {path!r} is not a --free leaf; allowed: {', '.join(free)}")
        params = jaxrotor.replace(params, path, number)
    return params


def _paper(args):
    """The paper's parameters the flags ask for (without --machine; the first of --n-balls)."""
    import jaxrotor

    params = jaxrotor.paper_parameters(
        sfd_location=args.sfd,
        defect_width=args.defect_width,
        defect_profile=args.defect_profile,
        **damper_model_kwargs(args),
        n_balls=parse_balls(args.n_balls)[0],
    )
    return apply_defects(params, args.defect, args.defect_width, args.defect_profile)


def system_from_args(args):
    """(the system whose leaves --free names, its machine): the paper's parameters (paths such
    as ``rotor.unbalance_eccentricity``) or the --machine file (its own paths; the paper's
    layout flags refused beside it, the model flags editing it)."""
    from jaxrotor.cli._common import machine_from_args
    from jaxrotor.model.params import leaf_paths

    machine, params = machine_from_args(args, _paper)
    system = machine if params is None else params
    paths = leaf_paths(system)
    bad = [p for p in args.free.split(",") if p and p not in paths]
    if bad and params is None:
        raise UsageError(
            f"--free = {args.free!r} with --machine: {bad} are not the machine's leaves; "
            f"allowed: {', '.join(paths)}"
        )
    return system, machine


def parse_balls(text: str) -> list[int]:
    try:
        values = [int(x) for x in text.split(",") if x]
    except ValueError:
        values = []
    if not values or min(values) < 3:
        raise UsageError(f"--n-balls = {text!r}; allowed: integers >= 3, comma-separated")
    return values


def run(args: argparse.Namespace) -> int:
    import jaxrotor
    from jaxrotor.files import write_json
    from jaxrotor.gradients import identify as ident
    from jaxrotor.model import machine as mc

    system, machine = system_from_args(args)
    name = str(args.targets)
    if name.startswith("paper:") and args.machine is None:
        targets = ident.paper_targets(name.removeprefix("paper:"))
    elif not args.targets.is_file():
        raise UsageError(f"--targets = {name!r}: no such file")
    else:
        targets = ident.load_targets(args.targets, mc.coordinate_names(machine))
    free = [p for p in args.free.split(",") if p]
    bounds = parse_bounds(args.bounds)
    balls = parse_balls(args.n_balls) if args.machine is None else None
    system = apply_start(system, args.start, free)
    out = args.out or Path("results") / _dt.datetime.now().strftime("identify-%Y%m%d-%H%M%S")
    args.out_folder = OutputFolder(out)
    kwargs = {
        "bounds": bounds,
        "transient_seconds": args.transient_seconds,
        "min_record": args.record,
        "max_iterations": args.max_iterations,
        "progress": None if args.quiet else eprint,
    }
    if not args.quiet:
        counts = f", N = {', '.join(map(str, balls))}" if balls else ""
        eprint(
            f"jaxrotor identify: {len(targets)} target{'s' if len(targets) != 1 else ''}, free "
            f"{', '.join(free)}, {machine.name}{counts}"
        )
    best, fits = ident.identify_discrete(system, targets, free, balls, **kwargs)
    estimates = ident.model_estimates(best.params, targets, args.transient_seconds, args.record)
    for row, estimate in zip(best.residuals, estimates, strict=True):
        row["model_lattice"] = estimate  # the fitted model's line with its uncertainty
    report = {
        "command": "jaxrotor " + " ".join(args.argv),
        "created": _dt.datetime.now().isoformat(timespec="seconds"),
        "targets": ident.target_dicts(targets),
        **best.as_dict(),
        "by_n_balls": {
            str(n): {"chi2": f.cost, "fitted": f.as_dict()["fitted"]} for n, f in fits.items()
        },
        "parameters": jaxrotor.describe(best.params),
        "machine": {"name": machine.name, "file": args.machine and str(args.machine)},
    }
    report["model_line_warnings"] = [
        f"target {t.line} at {t.speed:g} rad/s ({t.channel}): the fitted model's own line is "
        f"uncertain by {e['uncertainty_m']:.3g} m in its short runs, more than the target's "
        f"sigma {t.sigma:.3g} m: longer runs (--transient-seconds, --record)"
        for t, e in zip(targets, estimates, strict=True)
        if e is not None and e["uncertainty_m"] > t.sigma
    ]
    write_json(out / "identify.json", report, indent=2)
    described = jaxrotor.describe(best.params)
    scaled = best.stderr_scaled
    for path in best.free:
        unit = described[path]["unit"]
        rescaled = ""
        if math.isfinite(scaled[path]):
            rescaled = f" (± {scaled[path]:.2g} with chi2/nu = 1)"
        print(f"{path} = {best.values[path]:.6g} ± {best.stderr[path]:.2g} {unit}{rescaled}")
    dof = best.degrees_of_freedom
    print(f"chi2 = {best.cost:.4g} ({dof} degrees of freedom), N = {best.n_balls}")
    for words in report["model_line_warnings"]:
        eprint(f"jaxrotor identify: warning: {words}")
    for words in best.warnings:
        eprint(f"jaxrotor identify: warning: {words}")
    for words in best.unidentifiable:
        print(f"not identifiable: {words}")
    print(f"jaxrotor identify: wrote identify.json in {out}")
    return 0
