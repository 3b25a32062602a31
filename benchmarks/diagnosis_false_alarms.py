"""The diagnosis's detection threshold by its false-alarm rate (docs/diagnosis.md, "Detection").

Synthetic healthy records (shaft harmonics, a gear-like tone amplitude-modulated at the shaft
rate, white noise at -10 dB; shaft speed, gear and seed drawn per record) and synthetic faults
(inner, outer, ball at -10 dB SNR), diagnosed by ``jaxrotor.measurement.diagnosis.diagnose``.
Each record is diagnosed as by default (``prewhiten="auto"``: with and without pre-whitening, the
clearer reported), each analysis once at a low threshold; the verdict at a higher threshold is that
of the same lines filtered to it (the search does not depend on the threshold), so every threshold
is read from one pass. Prints, per threshold: the false alarms among the healthy records (with the
95 % upper bound of the rate, Clopper-Pearson) and the fault records diagnosed right.

    python benchmarks/diagnosis_false_alarms.py [--healthy 1000] [--faults 100]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from jaxrotor.measurement import diagnosis as dg

# the two bearings of the public data: MFPT's (N = 8) and the SKF 6205 of the CWRU benchmark
GEOMETRIES = {"MFPT": (8, 0.235, 1.245), "6205": (9, 0.3126, 1.537)}  # N, D_b, d_m [inch]
THRESHOLDS_DB = (10.0, 11.0, 12.0, 13.0, 14.0)
RATE = 20_000.0


def at_threshold(d: dg.Diagnosis, threshold_db: float) -> dg.Diagnosis:
    """``d`` with only its lines past ``threshold_db`` kept, lines reassigned and the verdict
    taken again."""
    kept = tuple(
        m._replace(
            harmonics=tuple(h for h in m.harmonics if h.prominence_db >= threshold_db),
            sidebands=tuple(s for s in m.sidebands if s.prominence_db >= threshold_db),
            shared=(),
            on_shaft_harmonics=False,
        )
        for m in d.families
    )
    df = d.envelope_freqs[1] - d.envelope_freqs[0]
    families = dg.assign_lines(kept, df, d.fault.shaft)
    found, evidence = dg.verdict(families)
    return d._replace(families=families, verdict=found, evidence=evidence)


def auto_verdicts(x, fault) -> list[str]:
    """The default analysis's verdict (``prewhiten="auto"``: both analyses, the clearer) at each
    of :data:`THRESHOLDS_DB`, from one pass of each analysis at the lowest."""
    low = min(THRESHOLDS_DB)
    raw, white = (dg.diagnose(x, RATE, fault, prewhiten=w, threshold_db=low) for w in (False, True))
    return [dg.clearer(at_threshold(raw, t), at_threshold(white, t)).verdict for t in THRESHOLDS_DB]


def record(kind: str, rng: np.random.Generator) -> tuple[np.ndarray, dg.FaultFrequencies]:
    n_balls, ball, pitch = GEOMETRIES[("MFPT", "6205")[int(rng.integers(2))]]
    fault = dg.fault_frequencies(float(rng.uniform(20.0, 40.0)), n_balls, ball, pitch)
    x = dg.synthetic_record(
        kind,
        fault,
        sample_rate=RATE,
        snr_db=-10.0,
        slip=float(rng.uniform(-0.015, 0.005)),
        resonance_hz=float(rng.uniform(2_000.0, 5_000.0)),
        gear_teeth=int(rng.choice([0, 19, 27, 41, 53])),
        seed=int(rng.integers(2**31)),
    )
    return x, fault


def upper_95(k: int, n: int) -> float:
    """The one-sided 95 % Clopper-Pearson upper bound of a rate seen k times in n."""
    from scipy.stats import beta

    return 1.0 if k >= n else float(beta.ppf(0.95, k + 1, n - k))


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--healthy", type=int, default=1000)
    parser.add_argument("--faults", type=int, default=100, help="records per fault kind")
    parser.add_argument("--seed", type=int, default=2026)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    t0 = time.perf_counter()
    verdicts: dict[str, list[list[str]]] = {}
    for kind, count in (
        ("none", args.healthy),
        *((k, args.faults) for k in ("inner", "outer", "ball")),
    ):
        rows = []
        for _ in range(count):
            x, fault = record(kind, rng)
            rows.append(auto_verdicts(x, fault))
        verdicts[kind] = rows
    seconds = time.perf_counter() - t0
    n_h = args.healthy
    print(f"{n_h} healthy records, {args.faults} per fault kind, -10 dB SNR ({seconds:.0f} s)")
    print(
        f"{'threshold':>9}  {'per-bin chance':>14}  {'false alarms':>12}  {'rate <= (95 %)':>14}  "
        f"{'inner':>6} {'outer':>6} {'ball':>6}"
    )
    for i, t in enumerate(THRESHOLDS_DB):
        alarms = sum(row[i] != "none" for row in verdicts["none"])
        right = {
            k: sum(row[i] == k for row in verdicts[k]) / args.faults
            for k in ("inner", "outer", "ball")
        }
        print(
            f"{t:7.1f} dB  {dg.false_alarm_per_bin(t):14.2e}  {alarms:>5} of {n_h:<5} "
            f"{upper_95(alarms, n_h):14.2e}  {right['inner']:6.0%} {right['outer']:6.0%} "
            f"{right['ball']:6.0%}"
        )


if __name__ == "__main__":
    main()
