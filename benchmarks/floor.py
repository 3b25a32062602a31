"""jaxrotor against the hand-written C loop of the same model, measured side by side in one run.

    pip install -e ".[bench]" && python benchmarks/floor.py

The paper's case with the damper on the faulty bearing (EHL contact, fine table, dt = 1e-5 s,
100 rad/s). Prints (1) the C loop's agreement with jaxrotor over 1e5 steps; (2) µs per RK4 step
of one trajectory, jaxrotor against C, best of 7 interleaved; (3) per-trajectory µs per step of
64 trajectories: jaxrotor's best of one-after-another, vmap and 2 host devices (fresh processes,
as benchmarks/run.py; best of 3 processes, vmap once), against the C loop on 2 OpenMP threads
(best of 7); (4) the ratios. Needs a C compiler (``cc``); the loop is built by
benchmarks/c_loop.py.
"""

import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))


REPEATS = 7  # interleaved, best of each: the machine is noisy


def main():
    import jaxrotor

    jaxrotor.runtime.setup()
    import c_loop
    import jax
    import numba_model as NM
    import numpy as np
    from run import child

    from jaxrotor.runs.simulate import _initial, _run_chunk

    t0 = time.perf_counter()
    c_loop.build()
    print(f"C loop built with {' '.join(c_loop.FLAGS)} ({time.perf_counter() - t0:.1f} s)")
    p = jaxrotor.paper_parameters(sfd_location="B")
    model = jaxrotor.build_model(p, 100.0)  # the one model of the paper's rig
    y0 = _initial(model, "equilibrium")
    c = NM.constants(p, 100.0)
    y0n = np.asarray(y0)

    # (1) agreement
    n = 100_000
    y_j = y0
    for k in range(n // 20_000):
        y_j = _run_chunk(model, y_j, k * 20_000, 1e-5, 2000, 10)[0]
    y_j = np.asarray(y_j)
    y_c = c_loop.integrate(y0n, c, 0, n, 1e-5)
    rel = float(np.max(np.abs(y_j - y_c)) / np.max(np.abs(y_j)))
    print(f"(1) C loop vs jaxrotor after 1e5 steps: max relative difference {rel:.2e}")

    # (2) one trajectory
    best_j = best_c = float("inf")
    jax.block_until_ready(_run_chunk(model, y0, 0, 1e-5, 2000, 10))
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        for k in range(n // 20_000):
            jax.block_until_ready(_run_chunk(model, y0, k * 20_000, 1e-5, 2000, 10))
        best_j = min(best_j, (time.perf_counter() - t0) / n)
        t0 = time.perf_counter()
        c_loop.integrate(y0n, c, 0, n, 1e-5)
        best_c = min(best_c, (time.perf_counter() - t0) / n)
    print(
        f"(2) one trajectory: jaxrotor {1e6 * best_j:.2f} us/step, C loop {1e6 * best_c:.2f} "
        f"us/step: ratio {best_j / best_c:.2f}"
    )

    # (3) 64 trajectories
    batch, steps = 64, 6250

    def best_child(repeats=3, **kw):  # each in a fresh process; vmap is never the best here
        return min((child(batch, steps, **kw) for _ in range(repeats)), key=lambda r: r[KEY])

    KEY = "us_per_traj_step"
    runs = {
        "one after another": best_child(),
        "vmap": best_child(1, mode="vmap"),
        "2 host devices": best_child(devices=2),
    }
    best = min(r[KEY] for r in runs.values())
    ys = np.repeat(y0n[None], batch, 0)
    cs = np.stack([NM.constants(p, w) for w in np.linspace(80, 120, batch)])
    threads = os.environ.get("OMP_NUM_THREADS", str(os.cpu_count()))
    c_loop.integrate_batch(ys, cs, 10, 1e-5)
    best_cb = float("inf")
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        c_loop.integrate_batch(ys, cs, steps, 1e-5)
        best_cb = min(best_cb, 1e6 * (time.perf_counter() - t0) / (batch * steps))
    print(
        "(3) 64 trajectories, us per trajectory-step: jaxrotor "
        + ", ".join(f"{k} {r['us_per_traj_step']:.2f}" for k, r in runs.items())
        + f"; C loop ({threads} threads) {best_cb:.2f}"
    )
    print(
        f"(4) jaxrotor / C loop: one trajectory {best_j / best_c:.2f}, 64 trajectories "
        f"{best / best_cb:.2f} (target of issue 13: 1.5)"
    )


if __name__ == "__main__":
    main()
