"""Speed of jaxrotor against its baselines, measured side by side in one run.

    pip install -e ".[bench]" && python benchmarks/run.py

Prints, for the paper's case with the damper on the faulty bearing (EHL contact, Δt = 1e-5 s,
100 rad/s): (1) the numba loop's agreement with jaxrotor over 1e4 steps; (2) µs per RK4 step of
one trajectory, jaxrotor vs numba; (3) solve_ivp (RK45, rtol 1e-8, numpy right-hand side) per
simulated second; (4) per-trajectory µs per step for batches of 1, 8, 32, 64, 128 speeds, jaxrotor
(vmap, one device) vs numba (prange over 2 cores), and jaxrotor sharded over 2 host devices;
(5) compile times; (6) peak memory of a 64-speed batch with the paper's record (1 s at 10 kHz;
the transient is not stored, so memory does not depend on its length).
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))

BATCH_CHILD = r'''
import json, os, sys, time
sys.path.insert(0, os.environ["BENCH_DIR"])
import jax
jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp, numpy as np
import jaxrotor
from jaxrotor import rotor
from jaxrotor.integrate import integrate
from memory import peak_rss_mb
batch, n_steps, record = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3] == "record"
p = jaxrotor.paper_parameters(sfd_location="B")
speeds = jnp.linspace(80.0, 120.0, batch)
def run(w):
    m = rotor.build_model(p, w)
    q, _ = rotor.static_equilibrium(m)
    y0 = rotor.state_from_positions(q)
    if record:   # the paper's record: 1 s at 10 kHz, all 16 states stored
        return integrate(rotor.vector_field, y0, 0, 1e-5, 10_000, 10, m)[1]
    return integrate(rotor.vector_field, y0, 0, 1e-5, n_steps // 10, 10, m)[0]
devices = jax.devices()
f = jax.jit(jax.vmap(run))
if len(devices) > 1:
    from jax.sharding import Mesh, NamedSharding, PartitionSpec
    speeds = jax.device_put(speeds, NamedSharding(Mesh(np.array(devices), ("b",)), PartitionSpec("b")))
t0 = time.perf_counter(); jax.block_until_ready(f(speeds)); first = time.perf_counter() - t0
t0 = time.perf_counter(); jax.block_until_ready(f(speeds * 1.0)); run_s = time.perf_counter() - t0
steps = 100_000 if record else n_steps
print(json.dumps({"batch": batch, "devices": len(devices), "us_per_traj_step": 1e6 * run_s / (batch * steps),
                  "compile_s": first - run_s,
                  "peak_rss_mb": peak_rss_mb()}))
'''


def child(batch, n_steps, devices=1, record=False):
    env = dict(os.environ, BENCH_DIR=str(HERE))
    if devices > 1:
        env["XLA_FLAGS"] = f"--xla_force_host_platform_device_count={devices}"
    out = subprocess.run([sys.executable, "-c", BATCH_CHILD, str(batch), str(n_steps),
                          "record" if record else "final"], capture_output=True, text=True,
                         env=env, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    import jax

    jax.config.update("jax_enable_x64", True)
    import numpy as np
    from scipy.integrate import solve_ivp

    import jaxrotor
    import numba_model as NM
    from jaxrotor import rotor
    from jaxrotor.simulate import _run_chunk

    p = jaxrotor.paper_parameters(sfd_location="B")
    model = jaxrotor.build_model(p, 100.0)
    q, _ = jaxrotor.static_equilibrium(model)
    y0 = rotor.state_from_positions(q)
    c = NM.constants(model)
    y0n = np.asarray(y0)
    print(f"jax {jax.__version__}; model: paper case, SFD on B, EHL contact, dt = 1e-5 s, 100 rad/s")

    # (1) same trajectory
    t0 = time.perf_counter()
    NM.integrate(y0n, c, 0, 10, 1e-5)
    numba_compile = time.perf_counter() - t0
    y_j = np.asarray(_run_chunk(model, y0, 0, 1e-5, 1000, 10)[0])
    y_n = NM.integrate(y0n, c, 0, 10_000, 1e-5)
    rel = float(np.max(np.abs(y_j - y_n)) / np.max(np.abs(y_j)))
    print(f"(1) numba vs jaxrotor after 1e4 steps: max relative difference {rel:.2e} (target <= 1e-9)")

    # (2) one trajectory; then the fine EHL table (no Halley step; the fastest for one trajectory,
    # in both codes) and the dry Hertz law (square roots only)
    n = 100_000
    t0 = time.perf_counter()
    jax.block_until_ready(_run_chunk(model, y0, 0, 1e-5, 2000, 10))
    jax_compile = time.perf_counter() - t0
    best_j, best_n = time_one_trajectory(model, y0, c, n)
    print(f"(2) one trajectory: jaxrotor {1e6 * best_j:.2f} us/step, numba {1e6 * best_n:.2f} us/step,"
          f" ratio {best_j / best_n:.2f} (target <= 1.5)")
    for label, pd in (("fine EHL table", jaxrotor.paper_parameters(sfd_location="B", ehl_table="fine")),
                      ("dry Hertz law", jaxrotor.paper_parameters(sfd_location="B", contact_law="hertz"))):
        md = jaxrotor.build_model(pd, 100.0)
        yd = rotor.state_from_positions(jaxrotor.static_equilibrium(md)[0])
        bj, bn = time_one_trajectory(md, yd, NM.constants(md), n)
        print(f"    {label}: jaxrotor {1e6 * bj:.2f} us/step, numba {1e6 * bn:.2f} us/step, "
              f"ratio {bj / bn:.2f}")

    _rest(p, c, y0n, best_j, best_n, numba_compile, jax_compile)


def time_one_trajectory(model, y0, c, n, repeats=3):
    """Best-of-``repeats`` seconds per RK4 step: jaxrotor (chunks of 2e4 steps) and the numba loop."""
    import jax
    import numpy as np

    import numba_model as NM
    from jaxrotor.simulate import _run_chunk

    y0n = np.asarray(y0)
    jax.block_until_ready(_run_chunk(model, y0, 0, 1e-5, 2000, 10))  # compile
    NM.integrate(y0n, c, 0, 10, 1e-5)
    best_j = best_n = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for k in range(n // 20_000):
            jax.block_until_ready(_run_chunk(model, y0, k * 20_000, 1e-5, 2000, 10))
        best_j = min(best_j, (time.perf_counter() - t0) / n)
        t0 = time.perf_counter()
        NM.integrate(y0n, c, 0, n, 1e-5)
        best_n = min(best_n, (time.perf_counter() - t0) / n)
    return best_j, best_n


def _rest(p, c, y0n, best_j, best_n, numba_compile, jax_compile):
    import time

    import numpy as np
    from scipy.integrate import solve_ivp

    import jaxrotor
    import numba_model as NM

    # (3) solve_ivp per simulated second
    t_sim = 0.05  # several defect passages (f_i = 75 Hz)
    t0 = time.perf_counter()
    sol = solve_ivp(lambda t, y: NM.rhs_numpy(t, y, c), (0.0, t_sim), y0n, method="RK45",
                    rtol=1e-8, atol=1e-14)
    ivp_per_s = (time.perf_counter() - t0) / t_sim
    jax_per_s = best_j * 1e5
    print(f"(3) solve_ivp RK45 rtol 1e-8: {ivp_per_s:.1f} s per simulated second ({sol.t.size} steps "
          f"in {t_sim} s); jaxrotor {jax_per_s:.2f} s; speed-up {ivp_per_s / jax_per_s:.0f}x "
          f"(target >= 100x)")

    # (4) batches
    print("(4) per-trajectory us/step: batch, jaxrotor (1 device), jaxrotor (2 host devices), numba "
          "(prange, 2 threads), ratio jaxrotor-best/numba-single-trajectory")
    rows = []
    for batch in (1, 8, 32, 64, 128):
        steps = max(2000, 200_000 // batch // 10 * 10)
        j1 = child(batch, steps)
        j2 = child(batch, steps, devices=2) if batch % 2 == 0 else None
        ys = np.repeat(y0n[None], batch, 0)
        cs = np.stack([NM.constants(jaxrotor.build_model(p, w)) for w in np.linspace(80, 120, batch)])
        NM.integrate_batch(ys, cs, 10, 1e-5)
        t0 = time.perf_counter()
        NM.integrate_batch(ys, cs, steps, 1e-5)
        nb_us = 1e6 * (time.perf_counter() - t0) / (batch * steps)
        best = min(j1["us_per_traj_step"], j2["us_per_traj_step"] if j2 else float("inf"))
        rows.append((batch, j1, j2, nb_us))
        print(f"    {batch:4d}  {j1['us_per_traj_step']:7.2f}  "
              f"{(j2['us_per_traj_step'] if j2 else float('nan')):7.2f}  {nb_us:7.2f}   "
              f"{best / (1e6 * best_n):.2f} (vs numba batch {best / nb_us:.2f})  "
              f"(compile {j1['compile_s']:.1f} s)")
    # (5) compile
    print(f"(5) compile: jaxrotor chunk {jax_compile:.1f} s (first call, includes the run); "
          f"numba {numba_compile:.1f} s (cached after the first run)")
    # (6) memory
    mem = child(64, 0, record=True)
    print(f"(6) 64 speeds with the paper's record (1 s at 10 kHz): peak RSS {mem['peak_rss_mb']:.0f} MB "
          f"(target <= 2048 MB), {mem['us_per_traj_step']:.2f} us per trajectory-step")


if __name__ == "__main__":
    main()
