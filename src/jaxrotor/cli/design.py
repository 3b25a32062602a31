"""``jaxrotor design``: tune the damper by gradients, then verify with the full protocol."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..choices import (
    DAMPER_LOCATIONS,
    DEFECT_PROFILES,
    OBJECTIVE_QUANTITIES,
    PROTOCOL,
    SPEED_COMBINATIONS,
)
from ._common import (
    OutputFolder,
    UsageError,
    add_film_flag,
    add_machine_flag,
    counting,
    damper_model_kwargs,
    eprint,
    load_machine,
    non_negative,
    number_list,
    positive,
)

HELP = "tune the damper by gradients to lower fault-line amplitudes"
CHANNELS = ("disk_x", "disk_y", "station_b_x", "station_b_y", "journal_x", "journal_y")
DESIGN_NAMES = {
    "clearance": "damper.radial_clearance",
    "stiffness": "damper.retainer_stiffness",
    "viscosity": "damper.viscosity",
    "length": "damper.length",
    "radius": "damper.radius",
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
        "--channel", default="station_b_y", choices=list(CHANNELS), help="measured channel"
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
        default=PROTOCOL.transient_periods,
        help="transient periods of the verification runs (the paper's)",
    )
    des.add_argument("--out", type=Path, default=Path("results") / "design", help="output folder")
    add_machine_flag(des)
    des.add_argument(
        "--record",
        type=positive("s"),
        default=0.2,
        help="with --machine: the recorded time of each design run [s] (after a 0.1 s "
        "transient from the static equilibrium)",
    )
    des.set_defaults(run=run)


def _parse(args):
    import jaxrotor

    from .. import analysis

    names = [n.strip() for n in args.params.split(",") if n.strip()]
    unknown = [n for n in names if n not in DESIGN_NAMES]
    if unknown or not names:
        raise UsageError(
            f"--params = {args.params!r}: {unknown or 'none given'}; allowed: "
            f"{', '.join(DESIGN_NAMES)}, comma-separated"
        )
    wrt = tuple(DESIGN_NAMES[n] for n in names)
    bounds = {}
    for item in filter(None, args.bounds.split(",")):
        try:
            name, rng = item.split("=")
            lo, hi = (float(v) for v in rng.split(":"))
            path = DESIGN_NAMES[name.strip()]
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
    params = jaxrotor.paper_parameters(
        sfd_location=args.sfd, defect_profile=args.defect_profile, **damper_model_kwargs(args)
    )
    for w in speeds:
        jaxrotor.check_resolution(params, w, 1e-5)
    return wrt, bounds, speeds, lines, params


DAMPER_MODELS = {  # name -> (film, inertia, end_seal)
    "pi film": ("pi", False, 0.0),
    "full film": ("full", False, 0.0),
    "pi film + fluid inertia": ("pi", True, 0.0),
    "pi film + end seals (sigma_e = 1)": ("pi", False, 1.0),
}


def robustness(objective, initial, final) -> dict:
    """The objective [m] of the initial and the final design under each of :data:`DAMPER_MODELS`
    (the objective's short protocol): how much of the design's gain survives a different
    damper model. The design's own model is marked."""
    import dataclasses

    import numpy as np

    from .. import sensitivity as sens

    own = (initial.damper.film, initial.damper.inertia, float(initial.damper.end_seal))
    out = {}
    for name, (film, inertia, seal) in DAMPER_MODELS.items():
        row = {}
        for tag, p in (("initial", initial), ("final", final)):
            model = dataclasses.replace(p.damper, film=film, inertia=inertia, end_seal=seal)
            value = sens.evaluate(objective, dataclasses.replace(p, damper=model))
            row[tag] = float(np.asarray(value))
        row["ratio"] = row["final"] / row["initial"]
        row["design_model"] = (film, inertia, seal) == own
        out[name] = row
        eprint(
            f"jaxrotor design: under the {name}: J {row['initial']:.4e} -> {row['final']:.4e} m "
            f"({row['ratio']:.3f}x)" + (" (the design's model)" if row["design_model"] else "")
        )
    return out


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


def recording(args, path: Path, report, header: dict):
    """A progress callback that calls ``report(rec)``, then writes the iterations so far to
    ``path`` (``"finished": false``), so that an interrupted design keeps them, and keeps the
    interruption line up to date."""
    from ..files import write_json

    history: list[dict] = []

    def progress(rec) -> None:
        report(rec)
        history.append(rec)
        write_json(path, {**header, "finished": False, "history": history}, indent=2)
        args.status.text = (
            f'{len(history)} of {args.steps} iterations done, kept in {path} ("finished": false)'
        )

    return progress


def run_machine(args: argparse.Namespace) -> int:
    """``design --machine FILE``: the machine's damper (its first [[damper]]) tuned at the first
    of --speeds to lower the RMS of the faulty bearing's lines (--objective, default
    jaxrotor.machine_design.DEFAULT_LINES) in that bearing node's y; writes design.json."""
    import optax

    from .. import machine_design as md
    from ..files import write_json

    machine = load_machine(args)
    wrt, bounds, speeds, lines, _ = _parse(args)
    names = [path.split(".")[-1] for path in wrt]
    paths = md.damper_paths(machine, names)
    machine_bounds = {p: bounds[w] for p, w in zip(paths, wrt, strict=True) if w in bounds}
    labels = tuple(lines) if lines else md.DEFAULT_LINES
    args.out_folder = OutputFolder(args.out)
    args.status.text = "the design had not finished its first iteration"
    eprint(
        f"jaxrotor design: {machine.name}: lines {', '.join(labels)} of the faulty bearing's "
        f"node at {speeds[0]:g} rad/s, {args.steps} steps"
    )

    def report(rec):
        eprint(
            f"  iteration {rec['iteration'] + 1}: J = {rec['objective']:.4g} m "
            f"({rec['relative_objective']:.3f} of the start), eps_max "
            f"{rec['max_eccentricity']:.3f}"
        )

    header = {
        "command": "jaxrotor " + " ".join(args.argv),
        "machine": machine.name,
        "file": str(args.machine),
        "speed_rad_s": speeds[0],
        "lines": list(labels),
    }
    result = md.design(
        machine,
        speeds[0],
        lines=labels,
        wrt=paths,
        bounds=machine_bounds,
        steps=args.steps,
        record_seconds=args.record,
        eccentricity_limit=args.eccentricity_limit,
        optimizer=optax.adam(args.learning_rate),
        progress=recording(args, args.out / "design.json", report, header),
    )
    best = min(result.history, key=lambda r: r["loss"])
    args.status.text = "the design finished; its verification runs were not"
    eprint("jaxrotor design: verifying by longer runs (settled transient, resolving record) ...")
    signals: dict = {}
    check = md.verify(machine, result.params, speeds[0], labels, signals=signals)
    before, after = check["before"], check["after"]
    plot_machine_design(args.out, result, paths, check, signals, machine, speeds[0], labels)
    eprint(
        f"jaxrotor design: verified J {before['objective_m']:.4g} ± "
        f"{before['objective_uncertainty_m']:.2g} -> {after['objective_m']:.4g} ± "
        f"{after['objective_uncertainty_m']:.2g} m: {check['verdict']}"
    )
    write_json(
        args.out / "design.json",
        {
            **header,
            "finished": True,
            "initial_objective_m": result.initial_objective,
            "final_objective_m": result.final_objective,
            "design": best["params"],
            "history": result.history,
            "verification": check,
            "note": "objective: RMS amplitude of the lines in the y of the faulty bearing's node "
            "(each at its exact frequency, Hann projection), 0.1 s transient then --record; "
            "verification: the initial and the designed machine re-run with the settled "
            "transient and a record that resolves the bearing's lattice, the lines fitted with "
            "their one-sigma uncertainty (lattice estimator), J's sigma to first order, the "
            "verdict 'undecided' where the one-sigma intervals of J overlap; variables in SI "
            "units (m, N/m, Pa s)",
        },
        indent=2,
    )
    print(
        f"jaxrotor design: J {result.initial_objective:.4g} -> {result.final_objective:.4g} m "
        f"(verified: {check['verdict']}); wrote design.json, convergence.png, before_after.png "
        f"in {args.out}"
    )
    return 0


def plot_machine_design(out: Path, result, paths, check, signals, machine, speed, labels):
    """``convergence.png`` (J / J0 and each variable over the iterations) and
    ``before_after.png`` (the verification runs' spectra of the faulty bearing node's y, the
    objective's lines circled at their fitted amplitudes) of ``design --machine``."""
    import numpy as np

    from .. import analysis, plots
    from .. import machine_design as md
    from ..files import save_figure

    fig, ax = plots.new_figure()
    plots.plot_convergence(result.history, paths, ax=ax)
    ax.set_title(f"design convergence - {machine.name}", fontsize=9)
    fig.tight_layout()
    save_figure(fig, out / "convergence.png")
    bearing = md.faulty_bearing(machine).bearing
    freqs = {lab: float(analysis.line_frequency(lab, bearing, speed)) for lab in labels}
    colours = {"before": "0.55", "after": "C0"}
    fig, ax = plots.new_figure(figsize=(10, 4.6))
    for tag in ("before", "after"):
        _, x, rate = signals[tag]
        f, a = (np.asarray(v) for v in analysis.amplitude_spectrum(x, rate))
        if tag == "before":  # a shaded area beneath: the after line never hides it
            floor = float(np.max(a)) * 1e-5
            ax.fill_between(f, np.maximum(a, floor), floor, color="0.85", lw=0)
            ax.set_ylim(floor, 3 * float(np.max(a)))
        ax.semilogy(f, a, lw=0.6 if tag == "before" else 0.8, label=tag, color=colours[tag])
        for lab, fit in check[tag]["lines"].items():
            ax.plot([freqs[lab]], [fit["amplitude_m"]], "o", mfc="none", color=colours[tag])
    for lab, freq in freqs.items():
        ax.axvline(freq, color="C3", lw=0.6, ls="--")
        plots.label_line(ax, freq, lab)
    ax.set_xlim(0, 2.5 * max(freqs.values()))
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"{signals['before'][0]} amplitude [m]")
    ax.set_title(
        f"{speed:g} rad/s, before and after the design ({check['verdict']}): re-simulated with "
        "the settled transient;\ncircles: the objective's lines fitted at their exact "
        "frequencies",
        fontsize=9,
    )
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    save_figure(fig, out / "before_after.png")


def lattice_estimates(res, channel: str, params, speed: float, lines) -> dict:
    """{line: {"amplitude_m", "uncertainty_m"}} of the objective's lines in ``channel``'s
    displacement, from the lattice fit (jaxrotor.lattice; the objective's own amplitudes are
    projections, of its quantity)."""
    import numpy as np

    from .. import analysis, lattice
    from ..params import defect_kinds

    parsed = [analysis.parse_line(lab) for lab in lines]
    freqs = [float(line.frequency(params.bearing, speed)) for line in parsed]
    band = lattice.band_for(freqs, res.protocol.record_seconds, res.sample_rate)
    fit = lattice.fit_lattice(
        np.asarray(res.channels[channel]),
        np.asarray(res.absolute_time),
        params.bearing,
        speed,
        defect_kinds(params),
        f_max=band,
        extra=parsed,
    )
    out = {}
    for lab, line in zip(lines, parsed, strict=True):
        e = fit.estimate(line, params.bearing.n_balls)
        if e is not None:
            out[lab] = {"amplitude_m": e.amplitude, "uncertainty_m": e.uncertainty}
    return out


def objective_sigma(lines, amps, estimates: dict, bearing, speed: float, quantity: str):
    """sigma of the verification's J = sqrt(sum a_i^2) [its quantity's unit]: the lines'
    amplitudes ``amps`` with the lattice estimator's one-sigma errors of their displacement
    (``estimates``, :func:`lattice_estimates`), times (2 pi f)^2 for an acceleration objective
    (a line's acceleration amplitude is (2 pi f)^2 that of its displacement); a line the fit did
    not reach counts with its amplitude as its error."""
    import math

    from .. import analysis
    from .. import machine_design as md

    rows = {}
    for label, a in zip(lines, amps, strict=True):
        e = estimates.get(label)
        sigma = float(a) if e is None else e["uncertainty_m"]
        if quantity == "acceleration":
            sigma *= (2 * math.pi * float(analysis.line_frequency(label, bearing, speed))) ** 2
        rows[label] = (float(a), sigma)
    return md.objective_with_uncertainty(rows, mean=False)[1]


def run(args: argparse.Namespace) -> int:
    import numpy as np
    import optax

    if args.machine is not None:
        return run_machine(args)

    import jaxrotor

    from .. import analysis, plots
    from .. import design_loop as dsg
    from .. import machine_design as md
    from .. import sensitivity as sens
    from ..files import save_figure, write_json

    wrt, bounds, speeds, lines, params = _parse(args)
    args.out_folder = OutputFolder(args.out)
    out = args.out
    args.status.text = "the design had not finished its first iteration"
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
    units = {p: dsg.UNITS.get(p, "") for p in wrt}
    result = dsg.design(
        objective,
        params,
        wrt=wrt,
        bounds=bounds,
        steps=args.steps,
        optimizer=optax.adam(args.learning_rate),
        eccentricity_limit=args.eccentricity_limit,
        progress=recording(
            args, out / "history.json", _print_iteration, {"wrt": list(wrt), "units": units}
        ),
    )
    write_json(
        out / "history.json",
        {
            "wrt": list(result.wrt),
            "units": units,
            "finished": True,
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
    fig, axes = plots.new_figure(len(speeds), 1, figsize=(10, 4.6 * len(speeds)), squeeze=False)
    colours = {"before": "0.55", "after": "C0"}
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
            estimates = lattice_estimates(res, args.channel, params, w, objective.lines)
            row[tag] = {
                "line_amplitudes": dict(zip(objective.lines, map(float, amps), strict=True)),
                "line_estimates": estimates,
                "objective": float(np.sqrt(np.sum(amps**2))),
                "objective_uncertainty": objective_sigma(
                    objective.lines, amps, estimates, params.bearing, w, args.quantity
                ),
                "max_eccentricity_ratio": float(res.diagnostics["max_eccentricity_ratio"]),
            }
            f, a = analysis.amplitude_spectrum(res.channels[args.channel], res.sample_rate)
            f, a = np.asarray(f), np.asarray(a)
            ax = axes[k, 0]
            if tag == "before":  # a shaded area beneath: the after line never hides it
                floor = float(np.max(a)) * 1e-5
                ax.fill_between(f, np.maximum(a, floor), floor, color="0.85", lw=0)
                ax.semilogy(f, a, lw=0.6, label=tag, color=colours[tag])
                ax.set_ylim(floor, 3 * float(np.max(a)))
            else:
                ax.semilogy(f, a, lw=0.8, label=tag, color=colours[tag])
            for lab, amp in row[tag]["line_amplitudes"].items():
                freq = float(analysis.line_frequency(lab, params.bearing, w))
                ax.plot([freq], [amp], "o", mfc="none", color=colours[tag], ms=6)
        ax = axes[k, 0]
        freqs = [float(analysis.line_frequency(lab, params.bearing, w)) for lab in objective.lines]
        for lab, freq in zip(objective.lines, freqs, strict=True):
            ax.axvline(freq, color="C3", lw=0.6, ls="--")  # the objective's lines, labelled
            plots.label_line(ax, freq, lab)
        ax.set_xlim(0, min(14 * fr["f_i"], 2.5 * max(freqs)))
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"{args.channel} amplitude [m]")
        paper = " (the paper's)" if args.verify_periods == PROTOCOL.transient_periods else ""
        ax.set_title(
            f"{w:g} rad/s, before and after the design: re-simulated after "
            f"{args.verify_periods:g} transient periods{paper};\ncircles: the objective's lines "
            "at their exact frequencies",
            fontsize=9,
        )
        ax.legend(fontsize=8, loc="lower left")
        table = ["line        before [m]  after [m]   ratio"]
        for lab in objective.lines:
            b_amp = row["before"]["line_amplitudes"][lab]
            a_amp = row["after"]["line_amplitudes"][lab]
            table.append(f"{lab:<10} {b_amp:10.3g} {a_amp:10.3g} {a_amp / b_amp:7.3f}")
        ax.text(
            1.01,
            1.0,
            "\n".join(table),
            transform=ax.transAxes,
            va="top",
            ha="left",
            fontsize=7,
            family="monospace",
        )
        row["verdict"] = md.verdict(
            (row["before"]["objective"], row["before"]["objective_uncertainty"]),
            (row["after"]["objective"], row["after"]["objective_uncertainty"]),
        )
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
        "robustness": robustness(objective, params, result.params) if args.robustness else None,
        "parameters": jaxrotor.describe(result.params),
    }
    write_json(out / "design.json", report, default=float)
    for w, row in verify.items():
        before, after = row["before"], row["after"]
        print(
            f"jaxrotor design: {w} rad/s, full protocol: J {before['objective']:.4e} ± "
            f"{before['objective_uncertainty']:.2e} -> {after['objective']:.4e} ± "
            f"{after['objective_uncertainty']:.2e}: {row['verdict']}"
        )
    print(
        f"jaxrotor design: wrote {out / 'design.json'}, history.json, convergence.png, "
        "before_after.png"
    )
    return 0
