"""``jaxrotor diagnose FILE``: diagnose a recorded vibration signal (kurtogram band, squared
envelope spectrum, fault families within a slip window), optionally with the model beside it."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from jaxrotor.cli._common import OutputFolder, UsageError, counting, eprint, positive

HELP = "diagnose a recorded vibration signal: kurtogram, envelope spectrum, fault families"


def add_parser(sub, common) -> None:
    p = sub.add_parser(
        "diagnose",
        help=HELP,
        parents=[common],
        description="Read one channel of a record (WAV, CSV, NPY/NPZ, MATLAB .mat), choose the "
        "demodulation band by the fast kurtogram, take the squared-envelope spectrum, search "
        "the BPFO, BPFI (with f_r sidebands), 2 BSF (with FTF sidebands) and FTF families "
        "within a slip window, and give a verdict (inner, outer, ball, cage or none) with its "
        "evidence. Writes diagnosis.json and diagnosis.png (docs/diagnosis.md). Frequencies in "
        "Hz. Given several records (a folder, a glob), it diagnoses each and writes one table "
        "(table.csv, table.json) with each record's verdict and category (clear, partial, not).",
    )
    p.add_argument(
        "file",
        nargs="+",
        help="the record (.wav, .csv/.txt, .npy, .npz or .mat), or several, a folder or a glob "
        "('data/*.mat'): then one folder per record in --out and table.csv, table.json",
    )
    p.add_argument(
        "--channel",
        default=None,
        help="the channel: a column index or name, an array name, or a MAT variable or "
        "struct field such as bearing.gs (default: the only one)",
    )
    p.add_argument(
        "--sample-rate",
        default=None,
        metavar="HZ|FIELD",
        help="sample rate [Hz], or the field that holds it (bearing.sr); default: from the file "
        "(WAV header, CSV time column)",
    )
    p.add_argument("--unit", default=None, help="the signal's unit (g, m/s^2, ...), for labels")
    speed = p.add_argument_group("shaft speed (one of)")
    speed.add_argument("--shaft-hz", type=positive("Hz"), default=None, help="shaft frequency [Hz]")
    speed.add_argument(
        "--tacho",
        default=None,
        metavar="CHANNEL",
        help="a tacho channel in the same file (its pulses give the shaft frequency)",
    )
    p.add_argument("--pulses-per-rev", type=counting(1), default=1, help="tacho pulses per rev")
    p.add_argument(
        "--refine-shaft",
        action="store_true",
        help="refine the shaft frequency from the spectrum within 2 %% of --shaft-hz",
    )
    bearing = p.add_argument_group("the bearing (one of)")
    bearing.add_argument(
        "--geometry",
        default=None,
        metavar="N,D_b,d_m,alpha",
        help="balls, ball diameter [m], pitch diameter [m], contact angle [deg]",
    )
    bearing.add_argument(
        "--orders",
        default=None,
        metavar="BPFO=..,BPFI=..,BSF=..,FTF=..",
        help="the fault frequencies as orders of the shaft frequency",
    )
    bearing.add_argument(
        "--bearing", default=None, metavar="DESIGNATION", help="a catalogue bearing (6205, ...)"
    )
    p.add_argument(
        "--band",
        default=None,
        metavar="LO:HI",
        help="demodulation band [Hz] instead of the kurtogram's",
    )
    p.add_argument(
        "--prewhiten",
        nargs="?",
        const="on",
        default="auto",
        choices=("auto", "on", "off"),
        help="cepstral pre-whitening first: on (the flag alone), off, or auto (the default): "
        "both analyses, the clearer reported and why",
    )
    p.add_argument(
        "--slip", type=positive("(relative)"), default=0.02, help="slip window, ± relative"
    )
    p.add_argument("--harmonics", type=counting(2), default=5, help="harmonics per family")
    p.add_argument(
        "--simulate",
        nargs="?",
        const="inner,outer,ball",
        default=None,
        metavar="KINDS",
        help="simulate the bearing with each defect of KINDS (inner,outer,ball) at the shaft "
        "speed, on the paper's machine with this bearing, process it as the record, and say "
        "which is closest",
    )
    p.add_argument(
        "--defect-width", type=positive("m"), default=1e-3, help="simulated defect width [m]"
    )
    p.add_argument(
        "--pitch-diameter",
        type=positive("m"),
        default=None,
        help="the simulated bearing's size when only --orders are given [m] (default: the "
        "paper's 47 mm)",
    )
    p.add_argument(
        "--sim-transient",
        type=positive("periods"),
        default=100.0,
        help="simulated transient [shaft periods]",
    )
    p.add_argument(
        "--sim-record", type=positive("s"), default=1.0, help="simulated record length [s]"
    )
    p.add_argument("--out", type=Path, default=Path("results") / "diagnose", help="output folder")
    p.set_defaults(run=run)


def _sample_rate(text):
    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        return text  # a field name
    if not (math.isfinite(value) and value > 0):
        raise UsageError(f"--sample-rate = {text!r}; allowed: a rate > 0 Hz or a field name")
    return value


def _orders(text: str) -> dict[str, float]:
    out = {}
    for part in text.split(","):
        name, eq, value = part.partition("=")
        try:
            out[name.strip().upper()] = float(value)
        except ValueError:
            raise UsageError(
                f"--orders: {part!r} is not NAME=NUMBER; allowed: BPFO=..,BPFI=..,BSF=..,FTF=.."
            ) from None
        if not eq:
            raise UsageError(f"--orders: {part!r} has no '='; allowed: BPFO=..,BPFI=..,...")
    return out


MAX_BALL_M, MAX_PITCH_M = 0.2, 2.0  # [m] larger is not a rolling bearing: a unit slip


def _geometry(text: str):
    from jaxrotor.measurement.diagnosis_model import BearingGeometry

    parts = text.split(",")
    try:
        n, db, dm, alpha = int(parts[0]), float(parts[1]), float(parts[2]), float(parts[3])
    except (ValueError, IndexError):
        raise UsageError(
            f"--geometry = {text!r}; allowed: N,D_b,d_m,alpha (balls, ball and pitch diameters "
            "in m, contact angle in deg), e.g. 8,5.97e-3,31.62e-3,0"
        ) from None
    if db > MAX_BALL_M or dm > MAX_PITCH_M:
        raise UsageError(
            f"--geometry = {text!r}: D_b = {db:g} m and d_m = {dm:g} m are not a rolling "
            f"bearing's; the likely slip is millimetres, which would be "
            f"{n},{db * 1e-3:g},{dm * 1e-3:g},{parts[3]}; allowed: D_b <= {MAX_BALL_M:g} m, "
            f"d_m <= {MAX_PITCH_M:g} m"
        )
    return BearingGeometry(n, db, dm, math.radians(alpha))


def bearing_and_frequencies(args, shaft_hz: float):
    """``(geometry or None, FaultFrequencies)`` from --geometry, --bearing or --orders."""
    from jaxrotor.measurement import diagnosis as dg
    from jaxrotor.measurement.diagnosis_model import BearingGeometry, geometry_from_orders
    from jaxrotor.model import catalogue

    given = [f for f in ("geometry", "orders", "bearing") if getattr(args, f) is not None]
    if len(given) != 1:
        raise UsageError(
            f"give the bearing once: one of --geometry, --orders, --bearing (got "
            f"{', '.join('--' + g for g in given) or 'none'})"
        )
    try:
        if args.orders is not None:
            orders = _orders(args.orders)
            ff = dg.fault_frequencies_from_orders(shaft_hz, orders)
            geometry = None
            if args.simulate is not None:
                geometry = geometry_from_orders(orders, args.pitch_diameter or 47.0e-3)
            return geometry, ff
        if args.bearing is not None:
            g = catalogue.geometry(args.bearing, where="--bearing")
            warning = catalogue.estimated_warning(args.bearing)
            if warning:
                eprint(f"jaxrotor diagnose: warning: {warning}")
                args.geometry_warning = warning
            geometry = BearingGeometry(g["n_balls"], g["ball_diameter"], g["pitch_diameter"])
        else:
            geometry = _geometry(args.geometry)
        return geometry, geometry.fault_frequencies(shaft_hz)
    except ValueError as err:
        raise UsageError(str(err)) from None


def _shaft_hz(args, record, path: Path) -> tuple[float, str]:
    from jaxrotor.measurement import diagnosis as dg
    from jaxrotor.measurement.records import RecordError, read_record

    if (args.shaft_hz is None) == (args.tacho is None):
        raise UsageError("give the shaft speed once: --shaft-hz HZ or --tacho CHANNEL")
    if args.tacho is not None:
        try:
            tacho = read_record(path, channel=args.tacho, sample_rate=record.sample_rate)
            return dg.shaft_speed_from_tacho(
                tacho.signal, record.sample_rate, args.pulses_per_rev
            ), f"tacho channel {args.tacho}"
        except (RecordError, ValueError) as err:
            raise UsageError(f"--tacho: {err}") from None
    if args.refine_shaft:
        refined = dg.refine_shaft_speed(record.signal, record.sample_rate, args.shaft_hz)
        return refined, f"refined from the spectrum near {args.shaft_hz:g} Hz"
    return args.shaft_hz, "given"


def _band(text):
    if text is None:
        return None
    try:
        lo, hi = (float(v) for v in text.split(":"))
    except ValueError:
        raise UsageError(f"--band = {text!r}; allowed: LO:HI in Hz, e.g. 2000:4000") from None
    if not 0 <= lo < hi:
        raise UsageError(f"--band = {text!r}; allowed: 0 <= LO < HI [Hz]")
    return lo, hi


def _kinds(text):
    from jaxrotor.measurement.diagnosis_model import KINDS

    kinds = tuple(k.strip() for k in text.split(",") if k.strip())
    bad = [k for k in kinds if k not in KINDS]
    if bad or not kinds:
        raise UsageError(f"--simulate = {text!r}; allowed: a comma list of {', '.join(KINDS)}")
    return kinds


def run(args: argparse.Namespace) -> int:
    from jaxrotor.errors import ParameterError
    from jaxrotor.measurement import survey

    band = _band(args.band)
    kinds = _kinds(args.simulate) if args.simulate is not None else ()
    try:
        paths = survey.record_paths(args.file)
    except ParameterError as err:
        raise UsageError(str(err)) from None
    single = len(paths) == 1 and len(args.file) == 1 and Path(args.file[0]) == paths[0]
    out = OutputFolder(args.out)
    args.out_folder = out
    if single:
        d = _one(args, paths[0], out.path, band, kinds)
        print(f"wrote {out.path / 'diagnosis.json'} and diagnosis.png")
        return 0
    rows, stems = [], set()
    for i, path in enumerate(paths, start=1):
        stem = path.stem if path.stem not in stems else f"{path.stem}-{i}"
        stems.add(stem)
        eprint(f"jaxrotor diagnose: record {i}/{len(paths)}: {path}")
        try:
            d = _one(args, path, out.path / stem, band, kinds)
        except UsageError as err:  # one record that cannot be read does not stop the others
            eprint(f"jaxrotor diagnose: {path}: {err}")
            rows.append(survey.error_row(path, str(err)))
            continue
        rows.append(survey.table_row(path, d))
    csv_path, _ = survey.write_table(rows, out.path)
    counts = {c: sum(r["category"] == c for r in rows) for c in survey.CATEGORIES}
    print(
        f"jaxrotor diagnose: {len(rows)} records: "
        + ", ".join(f"{n} {c}" for c, n in counts.items())
        + f"; wrote {csv_path} and table.json, and a folder per record"
    )
    return 0


def _one(args, path: Path, folder: Path, band, kinds):
    """Diagnose the record at ``path`` into ``folder`` (diagnosis.json, diagnosis.png and, with
    --simulate, model_beside.png) and print its summary; the diagnosis."""
    from jaxrotor import plots
    from jaxrotor.files import save_figure, write_json
    from jaxrotor.measurement import diagnosis as dg
    from jaxrotor.measurement.records import RecordError, read_record

    try:
        record = read_record(
            path,
            channel=args.channel,
            sample_rate=_sample_rate(args.sample_rate),
            unit=args.unit,
        )
    except RecordError as err:
        raise UsageError(str(err)) from None
    shaft_hz, shaft_source = _shaft_hz(args, record, path)
    geometry, fault = bearing_and_frequencies(args, shaft_hz)
    folder.mkdir(parents=True, exist_ok=True)
    try:
        d = dg.diagnose(
            record.signal,
            record.sample_rate,
            fault,
            band=band,
            prewhiten={"on": True, "off": False}.get(args.prewhiten, "auto"),
            harmonics=args.harmonics,
            slip=args.slip,
        )
    except ValueError as err:
        raise UsageError(str(err)) from None
    report = dg.as_json(d)
    report["record"] = {
        "file": str(path),
        "channel": record.channel,
        "sample_rate_hz": record.sample_rate,
        "unit": record.unit,
        "duration_s": record.duration,
        "samples": len(record.signal),
    }
    report["shaft_source"] = shaft_source
    report["warnings"] = [w for w in (getattr(args, "geometry_warning", None),) if w]
    report["settings"] = {
        "slip": args.slip,
        "harmonics": args.harmonics,
        "prewhiten": args.prewhiten,
        "band_from": "given" if band else "fast kurtogram",
        "command": "jaxrotor " + " ".join(args.argv),
    }
    comparison = None
    if kinds:
        comparison = _simulate(args, d, geometry, kinds)
        report["model"] = comparison_json(comparison, geometry, args)
    write_json(folder / "diagnosis.json", report)
    save_figure(
        plots.plot_diagnosis(d, unit=record.unit, title=path.name), folder / "diagnosis.png"
    )
    if comparison is not None:
        save_figure(
            plots.plot_model_beside(d, comparison.simulated, comparison.distance),
            folder / "model_beside.png",
        )
    _print(d, shaft_hz, shaft_source, comparison)
    return d


def _simulate(args, d, geometry, kinds):
    from jaxrotor.measurement import diagnosis_model as dm

    if geometry.contact_angle:
        eprint(
            "jaxrotor diagnose: the model's contact is radial; the simulated bearing drops the "
            f"contact angle {math.degrees(geometry.contact_angle):g} deg"
        )

    def say(kind):
        args.status.text = f"simulating the {kind} defect"
        eprint(
            f"jaxrotor diagnose: simulating the {kind}-race defect ..."
            if kind != "ball"
            else "jaxrotor diagnose: simulating the ball defect ..."
        )

    return dm.compare(
        d,
        geometry,
        kinds,
        defect_width=args.defect_width,
        transient_periods=args.sim_transient,
        record_seconds=args.sim_record,
        prewhiten=d.prewhitened,  # the simulated records go through the measurement's analysis
        slip=args.slip,
        progress=say,
    )


def comparison_json(comparison, geometry, args) -> dict:
    """The ``"model"`` section of diagnosis.json."""
    from jaxrotor.measurement import diagnosis as dg

    return {
        "machine": "the paper's (Eq. 18, no damper) with this bearing",
        "bearing": {
            "n_balls": geometry.n_balls,
            "ball_diameter_m": geometry.ball_diameter,
            "pitch_diameter_m": geometry.pitch_diameter,
            "pitch_diameter_source": "given"
            if args.orders is None or args.pitch_diameter
            else "assumed: the paper's 47 mm (orders carry no size; give --pitch-diameter)",
        },
        "defect_width_m": args.defect_width,
        "transient_periods": args.sim_transient,
        "record_s": args.sim_record,
        "signal": "vertical acceleration of the faulty bearing's station [m/s^2]",
        "closest": comparison.closest,
        "structure_distance_db": comparison.distance,
        "simulated": {
            kind: {"verdict": s.verdict, "band_hz": list(s.band_hz), **_families(dg.as_json(s))}
            for kind, s in comparison.simulated.items()
        },
    }


def _families(report: dict) -> dict:
    return {
        "families": {
            name: {k: f[k] for k in ("measured_hz", "slip", "strength", "detected")}
            for name, f in report["families"].items()
        }
    }


def _print(d, shaft_hz, shaft_source, comparison) -> None:
    print(f"jaxrotor diagnose: verdict {d.verdict!r}: {d.evidence}")
    print(f"  analysis: {d.analysis}")
    print(
        f"  shaft {shaft_hz:.4f} Hz ({shaft_source}); band {d.band_hz[0]:.0f}-{d.band_hz[1]:.0f} "
        "Hz"
        + (
            f" (kurtogram level {d.kurtogram.level:g}, kurtosis {d.kurtogram.max_kurtosis:.3g})"
            if d.kurtogram
            else " (given)"
        )
    )
    print(
        f"  {'family':8s} {'nominal [Hz]':>12} {'measured [Hz]':>13} {'slip':>8} "
        f"{'own/found/of':>12} {'sidebands':>9} {'strength':>10} {'shared':>8}"
    )
    for m in d.families:
        nominal = d.fault.of(m.spec.name)
        measured = (
            "-"
            if m.measured_hz is None
            else f"{m.measured_hz * nominal / m.spec.fundamental_hz:.3f}"
        )
        slip = "-" if m.slip is None else f"{100 * m.slip:+.2f}%"
        print(
            f"  {m.spec.name:8s} {nominal:12.3f} {measured:>13} {slip:>8} "
            f"{len(m.own):>4}/{len(m.harmonics)}/{m.spec.harmonics:<5} {len(m.sidebands):>9} "
            f"{m.strength:10.3g} {len(m.shared):>8}"
            + ("  on shaft harmonics" if m.on_shaft_harmonics else "")
        )
    if comparison is not None:
        dist = ", ".join(f"{k} {v:.1f} dB" for k, v in comparison.distance.items())
        print(f"  model beside it: closest simulated defect {comparison.closest!r} ({dist})")
