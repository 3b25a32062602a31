"""How long the study must take here: its RK4 steps at this machine's measured step time, beside
the study itself, in one run.

    python benchmarks/study_floor.py           # the floor only (about 1 min)
    python benchmarks/study_floor.py --study   # and `jaxrotor reproduce`'s own time after it

The plan is the study's own (``jaxrotor.study``): its cases with their protocol (the settled
transient and the records that resolve the lattice), the sensitivity section's short runs
(their bin-aligned records), Fig. 6's 2 x 16 attractor starts and the rig's run-up and
run-down. The step time is that of the study's own call, ``simulate`` of the paper's rotor with
no damper at 150 rad/s, with two runs at once on two threads (both cores busy, as in the
study), after compilation, the fastest of ROUNDS. The floor is the steps times that time over
the cores: stepping only, with no compilation, no fit, no figure and no report. The figures are
timed too, drawn from runs made here (``--study`` only).
"""

import argparse
import json
import os
import threading
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the jaxrotor command (jaxrotor.cli)

import jaxrotor

jaxrotor.runtime.setup(spread_cores=True, compilation_cache=True)

from jaxrotor.model.params import paper_parameters  # noqa: E402
from jaxrotor.runs.simulate import simulate  # noqa: E402
from jaxrotor.study import causes, runner, study_cases, study_tasks  # noqa: E402

DT = 1e-5  # [s] the study's step
ROUNDS = 5
CORES = os.cpu_count() or 1


def case_steps() -> float:
    total = 0.0
    for case in study_cases(False):
        proto = runner.case_protocol(False, case)
        total += (proto["transient_seconds"] + proto["record_seconds"]) / DT
    return total


def probe_steps() -> float:
    return sum(t.rk4_steps for t in causes.sensitivity_tasks(False))


def attractor_steps() -> float:
    return sum(t.rk4_steps for t in study_tasks(False) if t.name == "fig6-attractors")


def step_time(concurrent: int) -> float:
    """us per RK4 step of one trajectory with ``concurrent`` runs at once (threads)."""
    p = paper_parameters()
    transient, record = 0.2, 2.0  # [s]

    def run():
        simulate(p, 150.0, transient_seconds=transient, record_seconds=record)

    run()  # compiled
    steps = (transient + record) / DT
    best = float("inf")
    for _ in range(ROUNDS):
        threads = [threading.Thread(target=run) for _ in range(concurrent)]
        t0 = time.perf_counter()
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        best = min(best, time.perf_counter() - t0)
    return best / steps * 1e6


def study_seconds() -> dict:
    """``jaxrotor reproduce``'s phases [s] from its progress lines."""
    from jaxrotor.study import reproduce

    lines: list[tuple[float, str]] = []
    t0 = time.perf_counter()
    reproduce("results/study_floor", progress=lambda s: lines.append((time.perf_counter(), s)))
    total = time.perf_counter() - t0
    runs_done = next(t for t, s in lines if "every run done" in s) - t0
    figures_done = next(t for t, s in lines if "cases and figures done" in s) - t0
    return {
        "study_s": total,
        "runs_s": runs_done,
        "figures_s": figures_done - runs_done,
        "after_figures_s": total - figures_done,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--study", action="store_true", help="also time the study itself")
    args = parser.parse_args()
    steps = {"cases": case_steps(), "sensitivity": probe_steps(), "attractors": attractor_steps()}
    alone, busy = step_time(1), step_time(CORES)
    total = sum(steps.values())
    print(f"{CORES} cores; us per RK4 step: {alone:.2f} alone, {busy:.2f} with {CORES} at once")
    print("| part | RK4 steps (millions) | core-seconds at the busy step time |")
    print("|---|---|---|")
    for name, n in steps.items():
        print(f"| {name} | {n / 1e6:.2f} | {n * busy * 1e-6:.1f} |")
    floor = total * busy * 1e-6 / CORES
    print(f"| all | {total / 1e6:.2f} | {total * busy * 1e-6:.1f} |")
    print(f"stepping floor on {CORES} cores: {floor:.1f} s (the rig's 4-DOF run-ups left out)")
    out = {"cores": CORES, "us_per_step": {"alone": alone, "busy": busy}, "steps": steps}
    out["floor_s"] = floor
    if args.study:
        phases = study_seconds()
        print("study: " + ", ".join(f"{k} {v:.1f}" for k, v in phases.items()))
        out["study"] = phases
    print(json.dumps(out))


if __name__ == "__main__":
    main()
