"""Per-trajectory cost against batch size on an accelerator: float64 and float32, both EHL tables.

    python benchmarks/gpu.py [--batches 1,8,64,256,1024,4096] [--steps 20000]

Each configuration (dtype, EHL table) runs in a fresh process (float64 is a process-wide JAX
switch): the paper's case with the damper on B, speeds 80-120 rad/s, one device, all
trajectories in one vmapped kernel (``lanes=None``, what a GPU wants). It prints µs per
trajectory-step (compilation and the per-run setup timed apart) and, for float32, the largest
relative difference of the final states from float64's and whether any trajectory went
non-finite: float32 is reported "unstable" where a state is non-finite or differs by more than
1e-3. Runs on the CPU too (then it measures the CPU), which is how it is tested here; on a GPU
machine it measures the GPU. The figures in BENCHMARKS.md name the card.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

CHILD = r"""
import json, sys, time
import jaxrotor
x64 = sys.argv[1] == "float64"
jaxrotor.runtime.setup(x64=x64)
import jax, jax.numpy as jnp, numpy as np
from jaxrotor.model import machine as mc
from jaxrotor.model.integrate import integrate
from jaxrotor.runs.simulate import _initial, build_model
table, steps = sys.argv[2], int(sys.argv[3])
batches = [int(b) for b in sys.argv[4].split(",")]
p = jaxrotor.paper_parameters(sfd_location="B", ehl_table=table)
def setup(w):
    m = build_model(p, w)  # the one model of the paper's rig
    return m, _initial(m, "equilibrium")
def run(case):
    m, y0 = case
    return integrate(mc.vector_field, y0, 0, 1e-5, steps // 10, 10, m, inputs=mc.stage_inputs(m))[0]
f = jax.jit(jax.vmap(run))
g = jax.jit(jax.vmap(setup))
device = jax.devices()[0]
def timed(fn, *a):
    t0 = time.perf_counter()
    out = jax.block_until_ready(fn(*a))
    return out, time.perf_counter() - t0
for b in batches:
    cases, setup_s = timed(g, jnp.linspace(80.0, 120.0, b))
    _, first = timed(f, cases)
    out, run_s = timed(f, cases)
    out = np.asarray(out, dtype=np.float64)
    print(json.dumps({"batch": b, "dtype": sys.argv[1], "table": table,
                      "device": f"{device.platform}: {device.device_kind}",
                      "us_per_traj_step": 1e6 * run_s / (b * steps), "compile_s": first - run_s,
                      "setup_s": setup_s, "finite": bool(np.all(np.isfinite(out))),
                      "final": out.tolist()}), flush=True)
"""


def run_config(dtype: str, table: str, steps: int, batches: str) -> list[dict]:
    proc = subprocess.run(
        [sys.executable, "-c", CHILD, dtype, table, str(steps), batches],
        capture_output=True,
        text=True,
        env=dict(os.environ),
    )
    rows = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]
    if proc.returncode != 0 and not rows:
        tail = proc.stderr.strip().splitlines()[-1:] or ["(no message)"]
        return [{"dtype": dtype, "table": table, "error": tail[0]}]
    return rows


def main(argv=None) -> int:
    import numpy as np

    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--batches", default="1,8,64,256,1024,4096")
    ap.add_argument("--steps", type=int, default=20_000)
    args = ap.parse_args(argv)
    print("dtype    table   batch  us/traj-step  compile s  setup s  device  float32 vs float64")
    for table in ("fine", "coarse"):
        reference = {r["batch"]: r for r in run_config("float64", table, args.steps, args.batches)}
        single = run_config("float32", table, args.steps, args.batches)
        for dtype, rows in (("float64", list(reference.values())), ("float32", single)):
            for r in rows:
                if "error" in r:
                    print(f"{dtype:8} {table:7} fails: {r['error']}")
                    continue
                note = ""
                if dtype == "float32" and r["batch"] in reference:
                    ref = np.asarray(reference[r["batch"]]["final"])
                    got = np.asarray(r["final"])
                    rel = float(np.max(np.abs(got - ref)) / np.max(np.abs(ref)))
                    ok = r["finite"] and rel < 1e-3
                    note = f"max rel. diff {rel:.1e}: {'stable' if ok else 'unstable'}"
                print(
                    f"{dtype:8} {table:7} {r['batch']:5d}  {r['us_per_traj_step']:12.3f}  "
                    f"{r['compile_s']:9.1f}  {r['setup_s']:7.2f}  {r['device']}  {note}"
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
