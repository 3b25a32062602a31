"""Seconds to trace, lower and compile the programs of one run of the paper's machine (damper on
B, 100 rad/s): the paper path's (jaxrotor.rotor, as ``jaxrotor.simulate`` runs it) against the
one model's (jaxrotor.machine on ``machines.paper``), in one process, with no compilation
cache.

    python benchmarks/compile_time.py [--rounds 3]

The programs of a concrete run: the per-run constants (build), the static equilibrium, a chunk
of the time loop (200 samples of 10 steps) and the observation of a chunk's samples. Each round
lowers and compiles each program anew (a fresh ``jax.jit`` of the same function), the two paths
in turn; the fastest round of each row is reported. This is what holds back routing
``simulate`` through the one model (BENCHMARKS.md).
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
    from jaxrotor import integrate, machines, rotor
    from jaxrotor import machine as mc

    paper_sim = importlib.import_module("jaxrotor.simulate")
    p = jaxrotor.paper_parameters(sfd_location="B")
    model = jaxrotor.build_model(p, 100.0)
    y = paper_sim._initial(model, "equilibrium")
    states = paper_sim._run_chunk(model, y, 0, 1e-5, 200, 10)[1]
    times = jnp.arange(200) * 1e-4
    machine = machines.paper(p)
    m_model = mc.build_model(machine, 100.0)
    m_y = mc.equilibrium_state(machine, 100.0)

    def paper_chunk(mo, y0):
        return integrate.integrate(
            rotor.vector_field, y0, 0, 1e-5, 200, 10, mo, inputs=rotor.time_inputs
        )[1]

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
        "build": (
            (lambda pp, w: rotor.build_model(pp, w), (p, 100.0)),
            (lambda pp, w: mc.build_model(machines.paper(pp), w), (p, 100.0)),
        ),
        "static equilibrium": (
            (lambda mo: paper_sim._initial(mo, "equilibrium"), (model,)),
            (m_equilibrium, (m_model,)),
        ),
        "time-loop chunk": (
            (lambda mo, y0: paper_chunk(mo, y0), (model, y)),
            (m_chunk, (m_model, m_y)),
        ),
        "observation": (
            (paper_sim._observe, (model, times, states)),
            (m_observe, (m_model, times, jnp.concatenate([states[:, :8], states[:, 8:]], 1))),
        ),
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


def main():
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    os.environ.pop("JAX_COMPILATION_CACHE_DIR", None)
    import jaxrotor

    jaxrotor.runtime.setup()
    table = rows()
    best: dict = {}
    for _ in range(args.rounds):
        for name, (paper, one) in table.items():
            for path, (f, fargs) in (("paper path", paper), ("one model", one)):
                lower, comp = seconds(f, fargs)
                old = best.get((name, path), (float("inf"), float("inf")))
                best[(name, path)] = (min(old[0], lower), min(old[1], comp))
    total = {"paper path": [0.0, 0.0], "one model": [0.0, 0.0]}
    print(f"{'program':20s} {'path':11s} {'trace+lower s':>14s} {'compile s':>10s}")
    for (name, path), (lower, comp) in best.items():
        print(f"{name:20s} {path:11s} {lower:14.2f} {comp:10.2f}")
        total[path][0] += lower
        total[path][1] += comp
    for path, (lower, comp) in total.items():
        print(f"{'all four':20s} {path:11s} {lower:14.2f} {comp:10.2f}  (sum {lower + comp:.2f})")


if __name__ == "__main__":
    main()
