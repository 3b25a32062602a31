"""The settled transient against the paper's 500 periods, case by case, for the study's cases.

    python benchmarks/settled.py [--record SECONDS] [--cases N]

Each of the study's 24 cases (``jaxrotor.study.study_cases``) runs twice from the static
equilibrium, once after the settled transient (``jaxrotor.linear.settling``) and once after 500
shaft periods, each with the record that resolves the defect's lattice
(``jaxrotor.lines.lattice.resolving_record``, 90 shaft periods here), or with the study's 1 s record
and ``--record 1``. The lines below 1.5 kHz of the disk's and the defective station's vertical
displacement are fitted on the defect's lattice (``jaxrotor.lines.lattice.fit_lattice``, the orders
chosen on the paper run and used for both). For every line above a tenth of the largest, the
difference of the two amplitudes is divided by the two uncertainties combined (z); a case
agrees when every |z| <= 2.
Prints one row per case and writes ``benchmarks/settled.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import jaxrotor
from jaxrotor.linear import settling
from jaxrotor.lines import analysis, lattice
from jaxrotor.study import study_cases
from jaxrotor.study.runner import parallel_map

CHANNELS = ("disk_y", "station_b_y")
F_MAX = 1500.0  # the band of the fits [Hz]: the lines above a tenth of the largest lie below


def compare(first: lattice.LineFit, second: lattice.LineFit, share: float = 0.1) -> dict:
    """|z| of the lines above ``share`` of the largest in ``first``, both fits' lines matched."""
    largest = first.lines[0].amplitude
    other = {e.label: e for e in second.lines}
    rows = []
    for e in first.lines:
        if e.amplitude < share * largest:
            break
        o = other[e.label]
        z = abs(e.amplitude - o.amplitude) / math.hypot(e.uncertainty, o.uncertainty)
        rows.append((e.label, e.amplitude, o.amplitude, e.uncertainty / e.amplitude, z))
    worst = max(rows, key=lambda r: r[4])
    return {
        "lines": len(rows),
        "max_z": worst[4],
        "worst_line": worst[0],
        "worst_relative_difference": abs(worst[2] / worst[1] - 1),
        "largest_relative_uncertainty": max(r[3] for r in rows),
        "within_2_sigma": sum(r[4] <= 2 for r in rows),
    }


def run_case(case, record_min: float | None) -> dict:
    params = jaxrotor.paper_parameters(sfd_location=case.location, defect_width=case.width)
    speed = float(case.speed)
    if record_min is None:
        record = lattice.resolving_record(params.bearing, speed)
    else:
        record, _ = analysis.bin_aligned_record(speed, params.bearing, record_min)
    settled = settling.settled_transient(params, speed)
    kinds = ("inner",) if case.width > 0 else ()
    runs, seconds = {}, {}
    for rule, transient in (("paper", settling.paper_transient(speed)), ("settled", settled)):
        t0 = time.perf_counter()
        runs[rule] = jaxrotor.simulate(
            params, speed, transient_seconds=transient.seconds, record_seconds=record
        )
        seconds[rule] = time.perf_counter() - t0
    out = {
        "case": list(case),
        "settled_transient_s": settled.seconds,
        "paper_transient_s": settling.paper_transient(speed).seconds,
        "record_s": record,
        "run_seconds": seconds,
    }
    for ch in CHANNELS:
        fits = {}
        for rule, r in runs.items():
            orders = fits["paper"].orders if fits else {}
            fits[rule] = lattice.fit_lattice(
                r.channels[ch], r.time, params.bearing, speed, kinds, f_max=F_MAX, **orders
            )
        out[ch] = compare(fits["paper"], fits["settled"]) | {"orders": fits["paper"].orders}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=str(__doc__).splitlines()[0])
    parser.add_argument(
        "--record", type=float, default=None, help="record [s] (default: the resolving one)"
    )
    parser.add_argument("--cases", type=int, default=None, help="only the first N cases")
    args = parser.parse_args()
    jaxrotor.runtime.setup(cpu_devices=2)
    import jax

    cases = study_cases(False)[: args.cases]
    t0 = time.perf_counter()
    rows = parallel_map(lambda c: run_case(c, args.record), cases, jax.local_devices())
    print(f"{len(rows)} cases in {time.perf_counter() - t0:.0f} s")
    print(
        "case | settled s | paper s | channel: lines, max |z| (line), worst rel. diff, max rel. u"
    )
    for r in rows:
        loc, speed, width = r["case"]
        cells = [
            f"{ch}: {r[ch]['lines']}, {r[ch]['max_z']:.2f} ({r[ch]['worst_line']}), "
            f"{100 * r[ch]['worst_relative_difference']:.2f} %, "
            f"{100 * r[ch]['largest_relative_uncertainty']:.2f} %"
            for ch in CHANNELS
        ]
        print(
            f"{loc} {speed:g} rad/s {width * 1e3:g} mm | {r['settled_transient_s']:.3f} | "
            f"{r['paper_transient_s']:.1f} | " + " | ".join(cells)
        )
    agree = sum(all(r[ch]["max_z"] <= 2 for ch in CHANNELS) for r in rows)
    print(
        f"{agree} of {len(rows)} cases agree within 2 sigma on every line above 1/10 of the largest"
    )
    name = "settled.json" if args.record is None else f"settled-record-{args.record:g}.json"
    Path(__file__).with_name(name).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
