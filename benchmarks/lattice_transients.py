"""The lattice estimator against the transient's length: the issue's case, 150 rad/s, no damper.

    python benchmarks/lattice_transients.py [--record SECONDS]

The paper's rotor (1 mm inner-race defect on B, no damper) at 150 rad/s runs from the static
equilibrium with transients of 500, 503, 510, 550 and 700 shaft periods, each followed by the
record that resolves the defect's lattice (``jaxrotor.lines.lattice.resolving_record``, 3.8 s here;
``--record`` sets another). For the lines f, f_i, 2f_i, 3f_i, f_i+f, 2f_i+-f, 2f_i+-2f of the
defective station's and of the disk's vertical displacement it prints the lattice estimate and
its one-sigma uncertainty after each transient, the spread across the five (max/min - 1), the
largest |difference| / combined uncertainty over the pairs, and, for comparison, the spread of
the Hann-windowed projection at each line's frequency (``jaxrotor.lines.analysis.line_amplitude``).
Writes ``benchmarks/lattice_transients.json``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import time
from pathlib import Path

import numpy as np

import jaxrotor
from jaxrotor.lines import analysis, lattice

SPEED = 150.0
PERIODS = (500, 503, 510, 550, 700)
LINES = ("f", "f_i", "2f_i", "3f_i", "f_i+f", "2f_i+f", "2f_i-f", "2f_i+2f", "2f_i-2f")
CHANNELS = ("station_b_y", "disk_y")


def main() -> None:
    parser = argparse.ArgumentParser(description=str(__doc__).splitlines()[0])
    parser.add_argument("--record", type=float, default=None, help="record [s]")
    args = parser.parse_args()
    jaxrotor.runtime.setup()
    params = jaxrotor.paper_parameters()
    bearing = params.bearing
    record = args.record or lattice.resolving_record(bearing, SPEED)
    out: dict = {"speed_rad_s": SPEED, "record_s": record, "periods": PERIODS, "channels": {}}
    runs = []
    for periods in PERIODS:
        t0 = time.perf_counter()
        runs.append(
            jaxrotor.simulate(params, SPEED, transient_periods=periods, record_seconds=record)
        )
        print(f"{periods} periods: {time.perf_counter() - t0:.1f} s", flush=True)
    for ch in CHANNELS:
        fits, projections = [], []
        for r in runs:
            x, t = np.asarray(r.channels[ch]), np.asarray(r.absolute_time)
            fits.append(lattice.fit_lattice(x, t, bearing, SPEED, f_max=1500.0))
            projections.append(
                [
                    analysis.line_amplitude(
                        x, t, float(analysis.line_frequency(lab, bearing, SPEED))
                    )
                    for lab in LINES
                ]
            )
        largest = fits[0].lines[0].amplitude
        rows = {}
        print(f"\n{ch} (record {record:.3f} s; the largest line {largest:.4g} m)")
        print("line | " + " | ".join(f"{p} periods" for p in PERIODS) + " | spread | max |z| | "
              "projection spread")  # fmt: skip
        for i, lab in enumerate(LINES):
            est = [f.get(lab) for f in fits]
            amps = np.array([e.amplitude for e in est])
            errs = np.array([e.uncertainty for e in est])
            z = max(
                abs(amps[a] - amps[b]) / math.hypot(errs[a], errs[b])
                for a, b in itertools.combinations(range(len(amps)), 2)
            )
            proj = np.array([p[i] for p in projections])
            rows[lab] = {
                "amplitudes_m": amps.tolist(),
                "uncertainties_m": errs.tolist(),
                "relative_uncertainty_max": float(np.max(errs / amps)),
                "above_a_tenth_of_the_largest": bool(amps.mean() > 0.1 * largest),
                "spread": float(amps.max() / amps.min() - 1),
                "max_z": float(z),
                "projection_spread": float(proj.max() / proj.min() - 1),
            }
            cells = " | ".join(
                f"{a:.4g} ± {100 * e / a:.2f} %" for a, e in zip(amps, errs, strict=True)
            )
            print(
                f"{lab} | {cells} | {100 * rows[lab]['spread']:.2f} % | {z:.2f} | "
                f"{100 * rows[lab]['projection_spread']:.1f} %"
            )
        out["channels"][ch] = {"largest_m": largest, "orders": fits[0].orders, "lines": rows}
    Path(__file__).with_name("lattice_transients.json").write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
