"""Cost of one gradient (3 damper parameters, forward mode) relative to one primal run, and peak
memory, at two run lengths.

    python benchmarks/gradient.py            # 1e5 and 1e6 RK4 steps

Each configuration runs in a fresh subprocess so that its peak resident memory (VmHWM) is its
own; times are after compilation (compile time reported apart).
"""

import json
import os
import subprocess
import sys
from pathlib import Path

CHILD = r"""
import json, os, sys, time
import jaxrotor
jaxrotor.runtime.setup()
import jax
import jax.numpy as jnp
from jaxrotor.gradients import sensitivity as S
sys.path.insert(0, os.environ["BENCH_DIR"])
from memory import peak_rss_mb
steps, mode = int(sys.argv[1]), sys.argv[2]
p = jaxrotor.paper_parameters(sfd_location="B", defect_profile="smooth")
record = 0.2
proto = jaxrotor.make_protocol(
    100.0, transient_seconds=steps * 1e-5 - record, record_seconds=record
)
obj = S.FaultLineObjective(("2f_i+f", "2f_i", "3f_i-f"), protocols=(proto,))
wrt = ("damper.radial_clearance", "damper.retainer_stiffness", "damper.viscosity")
v0 = jnp.array([float(jaxrotor.get(p, w)) for w in wrt])
def f(v):
    q = p
    for i, w in enumerate(wrt):
        q = jaxrotor.replace(q, w, v[i])
    return S.evaluate(obj, q)
fn = jax.jit(f) if mode == "primal" else jax.jit(jax.jacfwd(f))
t0 = time.perf_counter(); jax.block_until_ready(fn(v0)); first = time.perf_counter() - t0
t0 = time.perf_counter(); jax.block_until_ready(fn(v0 * 1.0001)); run = time.perf_counter() - t0
print(json.dumps({"steps": steps, "mode": mode, "seconds": run, "compile_s": first - run,
                  "peak_rss_mb": peak_rss_mb()}))
"""

if __name__ == "__main__":
    rows = []
    for steps in (100_000, 1_000_000):
        for mode in ("primal", "jacfwd"):
            env = dict(os.environ, BENCH_DIR=str(Path(__file__).parent))
            out = subprocess.run(
                [sys.executable, "-c", CHILD, str(steps), mode],
                capture_output=True,
                text=True,
                check=True,
                env=env,
            ).stdout
            rows.append(json.loads(out.strip().splitlines()[-1]))
            print(rows[-1], flush=True)
    print()
    print(
        f"{'steps':>9s} {'primal s':>9s} {'gradient s':>11s} {'ratio':>6s} {'primal MB':>10s} "
        f"{'gradient MB':>12s}"
    )
    for steps in (100_000, 1_000_000):
        pr = next(r for r in rows if r["steps"] == steps and r["mode"] == "primal")
        gr = next(r for r in rows if r["steps"] == steps and r["mode"] == "jacfwd")
        print(
            f"{steps:9d} {pr['seconds']:9.2f} {gr['seconds']:11.2f} "
            f"{gr['seconds'] / pr['seconds']:6.2f} "
            f"{pr['peak_rss_mb']:10.0f} {gr['peak_rss_mb']:12.0f}"
        )
