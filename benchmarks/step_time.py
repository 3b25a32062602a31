"""Microseconds per RK4 step of one trajectory, per contact law and damper layout.

    python benchmarks/step_time.py

Compile time is reported apart (first call minus a steady call). The same rows are measured
again in a child process with XLA's default small-while-loop threshold (1 kB;
``jaxrotor.runtime.setup()`` raises it, see ``jaxrotor.runtime``): the step as a loop of one
thunk per fusion, the baseline.
Timings are noisy on a shared 2-core machine: compare rows of one run, not across runs.
"""

import json
import os
import subprocess
import sys
import time

import jax

import jaxrotor
from jaxrotor.runs.simulate import _initial, _run_chunk


def measure(law, location, table="coarse", n_samples=2000, steps_per_sample=10, repeats=3):
    p = jaxrotor.paper_parameters(sfd_location=location, contact_law=law, ehl_table=table)
    model = jaxrotor.build_model(p, 100.0)  # the one model of the paper's rig
    y = _initial(model, "equilibrium")
    t0 = time.perf_counter()
    jax.block_until_ready(_run_chunk(model, y, 0, 1e-5, n_samples, steps_per_sample))
    first = time.perf_counter() - t0
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(_run_chunk(model, y, 0, 1e-5, n_samples, steps_per_sample))
        best = min(best, time.perf_counter() - t0)
    steps = n_samples * steps_per_sample
    return 1e6 * best / steps, first - best


LAWS = (("hertz", "coarse"), ("ehl", "coarse"), ("ehl", "fine"))  # (contact law, EHL table)
ROWS = [(law, table, loc) for law, table in LAWS for loc in ("none", "A", "B")]


def thunk_baseline():
    """The rows measured in a child process with XLA's default loop threshold: {row: (us, s)}."""
    env = dict(
        os.environ, XLA_FLAGS=f"--xla_backend_extra_options={jaxrotor.runtime.LOOP_OPTION}=1024"
    )
    out = subprocess.run(
        [sys.executable, __file__, "--json"], env=env, capture_output=True, text=True, check=True
    ).stdout
    return {tuple(r[:3]): tuple(r[3:]) for r in json.loads(out.strip().splitlines()[-1])}


if __name__ == "__main__":
    jaxrotor.runtime.setup()  # the loop option, unless XLA_FLAGS sets extra options (the child)
    if "--json" in sys.argv:
        rows = [[law, table, loc, *measure(law, loc, table)] for law, table, loc in ROWS]
        print(json.dumps(rows))
        sys.exit()
    print(
        f"jax {jax.__version__}, device {jax.devices()[0].device_kind}, "
        f"XLA_FLAGS={os.environ.get('XLA_FLAGS', '')!r}"
    )
    rows = {(law, table, loc): measure(law, loc, table) for law, table, loc in ROWS}
    base = thunk_baseline()
    print(
        f"{'contact law':18s} {'SFD':5s} {'us/step':>8s} {'compile s':>10s}   "
        f"{'XLA default: us/step':>20s} {'compile s':>10s} {'speed-up':>9s}"
    )
    for (law, table, loc), (us, comp) in rows.items():
        name = law if law == "hertz" else f"ehl ({table} table)"
        b_us, b_comp = base[(law, table, loc)]
        print(
            f"{name:18s} {loc:5s} {us:8.2f} {comp:10.2f}   {b_us:20.2f} {b_comp:10.2f} "
            f"{b_us / us:8.2f}x"
        )
