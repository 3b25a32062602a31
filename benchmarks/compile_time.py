"""Seconds to trace, lower and compile the programs of one run of the paper's machine (damper on
B, 100 rad/s) on the one model (jaxrotor.model.machine on ``machines.paper``, as
``jaxrotor.simulate`` runs it), with no compilation cache; and, first, the same table from the
baseline commit (``--baseline``, default d410375, where the paper path jaxrotor.rotor still ran
``simulate`` beside the one model), its code unpacked from git into a temporary folder and run in a
child.

    python benchmarks/compile_time.py [--rounds 3] [--baseline d410375 | --baseline none]

The programs of a concrete run: the per-run constants (build), the static equilibrium, a chunk
of the time loop (200 samples of 10 steps) and the observation of a chunk's samples. Each round
lowers and compiles each program anew (a fresh ``jax.jit`` of the same function); the fastest
round of each row is reported (BENCHMARKS.md).
"""

from __future__ import annotations

import argparse
import os
import time


def rows():
    import importlib

    import jax
    import jax.numpy as jnp

    import jaxrotor
    from jaxrotor.model import integrate, machines
    from jaxrotor.model import machine as mc

    paper_sim = importlib.import_module("jaxrotor.runs.simulate")
    p = jaxrotor.paper_parameters(sfd_location="B")
    states = paper_sim._run_chunk(
        jaxrotor.build_model(p, 100.0), mc.equilibrium_state(machines.paper(p), 100.0), 0, 1e-5,
        200, 10,
    )[1]  # fmt: skip
    times = jnp.arange(200) * 1e-4
    machine = machines.paper(p)
    m_model = mc.build_model(machine, 100.0)
    m_y = mc.equilibrium_state(machine, 100.0)

    def m_chunk(mm, y0):
        return integrate.integrate(
            mc.vector_field, y0, 0, 1e-5, 200, 10, mm, inputs=mc.stage_inputs(mm)
        )[1]

    def m_observe(mm, t, s):
        n = s.shape[1] // 2
        return jax.vmap(lambda ti, si: mc.observe_supports(mm, ti, si[:n], si[n:]))(t, s)

    def m_equilibrium(mm):
        return mc.static_equilibrium(mm)[0]

    return {
        "build": (lambda pp, w: mc.build_model(machines.paper(pp), w), (p, 100.0)),
        "static equilibrium": (m_equilibrium, (m_model,)),
        "time-loop chunk": (m_chunk, (m_model, m_y)),
        "observation": (m_observe, (m_model, times, states)),
    }


def seconds(f, args) -> tuple[float, float]:
    """(trace and lower, compile) [s] of a fresh ``jax.jit`` of ``f`` at ``args``."""
    import jax

    jax.clear_caches()  # no traced, lowered or compiled program kept from before
    t0 = time.perf_counter()
    lowered = jax.jit(f).lower(*args)
    t1 = time.perf_counter()
    lowered.compile()
    return t1 - t0, time.perf_counter() - t1


def baseline(commit: str, rounds: int) -> str:
    """The table of ``commit``'s own compile_time.py, run in a child with its package."""
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as folder:
        archive = subprocess.run(
            ["git", "-C", str(root), "archive", commit, "src/jaxrotor", "benchmarks"],
            check=True,
            capture_output=True,
        ).stdout
        subprocess.run(["tar", "-x", "-C", folder], input=archive, check=True)
        env = {**os.environ, "PYTHONPATH": str(Path(folder) / "src")}
        script = str(Path(folder) / "benchmarks" / "compile_time.py")
        done = subprocess.run(
            [sys.executable, script, "--rounds", str(rounds)],
            check=True,
            capture_output=True,
            text=True,
            env=env,
            cwd=folder,
        )
    return done.stdout


def main():
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--baseline", default="d410375", help="a commit, or 'none'")
    args = parser.parse_args()
    os.environ.pop("JAX_COMPILATION_CACHE_DIR", None)
    if args.baseline != "none":
        print(f"baseline @{args.baseline} (its own benchmark, in a child process):")
        print(baseline(args.baseline, args.rounds))
    import jaxrotor

    jaxrotor.runtime.setup()
    table = rows()
    best: dict = {}
    for _ in range(args.rounds):
        for name, (f, fargs) in table.items():
            lower, comp = seconds(f, fargs)
            old = best.get(name, (float("inf"), float("inf")))
            best[name] = (min(old[0], lower), min(old[1], comp))
    print("this tree (the one model):")
    print(f"{'program':20s} {'trace+lower s':>14s} {'compile s':>10s}")
    for name, (lower, comp) in best.items():
        print(f"{name:20s} {lower:14.2f} {comp:10.2f}")
    lower, comp = (sum(v[i] for v in best.values()) for i in (0, 1))
    print(f"{'all four':20s} {lower:14.2f} {comp:10.2f}  (sum {lower + comp:.2f})")


if __name__ == "__main__":
    main()
