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

BATCH_CHILD = r"""
import json, os, sys, time
sys.path.insert(0, os.environ["BENCH_DIR"])
import jaxrotor
jaxrotor.runtime.setup()
import jax
import jax.numpy as jnp, numpy as np
from jaxrotor.model import machine as mc
from jaxrotor.model.integrate import integrate
from jaxrotor.runs.simulate import _initial, build_model
from memory import peak_rss_mb
batch, n_steps, mode = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
record = sys.argv[4] == "record"
p = jaxrotor.paper_parameters(sfd_location="B", ehl_table=os.environ.get("BENCH_TABLE", "fine"))
devices = jax.devices()
from jax.sharding import Mesh, NamedSharding, PartitionSpec
mesh = Mesh(np.array(devices), ("b",))
speeds = jax.device_put(jnp.linspace(80.0, 120.0, batch), NamedSharding(mesh, PartitionSpec("b")))
def setup(w):  # per-run constants (EHL table) and static equilibrium: timed apart
    m = build_model(p, w)  # the one model of the paper's rig
    return m, _initial(m, "equilibrium")
t0 = time.perf_counter()
models, y0s = jax.block_until_ready(jax.jit(jax.vmap(setup))(speeds))
setup_s = time.perf_counter() - t0
def run(case):
    m, y0 = case
    u = mc.stage_inputs(m)
    if record:   # the paper's record: 1 s at 10 kHz, all 16 states stored
        return integrate(mc.vector_field, y0, 0, 1e-5, 10_000, 10, m, inputs=u)[1]
    return integrate(mc.vector_field, y0, 0, 1e-5, n_steps // 10, 10, m, inputs=u)[0]
# as jaxrotor.sweep does: a device's trajectories under vmap, or one after another (lax.map)
local = jax.vmap(run) if mode == "vmap" else (lambda c: jax.lax.map(run, c))
spec = PartitionSpec("b")
f = jax.jit(jax.shard_map(local, mesh=mesh, in_specs=(spec,), out_specs=spec, check_vma=False))
t0 = time.perf_counter(); jax.block_until_ready(f((models, y0s))); first = time.perf_counter() - t0
t0 = time.perf_counter(); jax.block_until_ready(f((models, y0s))); run_s = time.perf_counter() - t0
steps = 100_000 if record else n_steps
print(json.dumps({"batch": batch, "devices": len(devices), "mode": mode,
                  "us_per_traj_step": 1e6 * run_s / (batch * steps),
                  "compile_s": first - run_s, "setup_s": setup_s, "peak_rss_mb": peak_rss_mb()}))
"""


def child(batch, n_steps, devices=1, mode="map", record=False, table="fine"):
    """A batch in a fresh process: mode "map" (one trajectory after another on each device, what
    jaxrotor.sweep does on a CPU) or "vmap" (all of a device's trajectories in one kernel)."""
    env = dict(os.environ, BENCH_DIR=str(HERE), BENCH_TABLE=table)
    if devices > 1:
        env["XLA_FLAGS"] = f"--xla_force_host_platform_device_count={devices}"
    out = subprocess.run(
        [
            sys.executable,
            "-c",
            BATCH_CHILD,
            str(batch),
            str(n_steps),
            mode,
            "record" if record else "final",
        ],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    ).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    import jaxrotor

    jaxrotor.runtime.setup()
    import jax
    import numba_model as NM
    import numpy as np

    import jaxrotor
    from jaxrotor.runs.simulate import _run_chunk

    p = jaxrotor.paper_parameters(sfd_location="B")
    _, model, y0 = _model(sfd_location="B")
    c = NM.constants(p, 100.0)
    y0n = np.asarray(y0)
    print(
        f"jax {jax.__version__}; model: paper case, SFD on B, EHL contact, dt = 1e-5 s, 100 rad/s"
    )

    # (1) same trajectory, for each way of evaluating the contact law
    t0 = time.perf_counter()
    NM.integrate(y0n, c, 0, 10, 1e-5)
    numba_compile = time.perf_counter() - t0
    variants = [
        ("default: fine EHL table", p, model, y0),
        ("coarse EHL table + Halley step", *_model(sfd_location="B", ehl_table="coarse")),
        ("dry Hertz law", *_model(sfd_location="B", contact_law="hertz")),
    ]
    for label, pv, m, y in variants:
        y_j = np.asarray(_run_chunk(m, y, 0, 1e-5, 1000, 10)[0])
        y_n = NM.integrate(np.asarray(y), NM.constants(pv, 100.0), 0, 10_000, 1e-5)
        rel = float(np.max(np.abs(y_j - y_n)) / np.max(np.abs(y_j)))
        print(f"(1) numba vs jaxrotor after 1e4 steps, {label}: max relative difference {rel:.2e}")

    # (2) one trajectory: the default (fine EHL table), then the coarse table (its Halley step
    # in both codes) and the dry Hertz law (square roots only)
    n = 100_000
    t0 = time.perf_counter()
    jax.block_until_ready(_run_chunk(model, y0, 0, 1e-5, 2000, 10))
    jax_compile = time.perf_counter() - t0
    best_j, best_n = time_one_trajectory(model, y0, c, n)
    print(
        f"(2) one trajectory: jaxrotor {1e6 * best_j:.2f} us/step, "
        f"numba {1e6 * best_n:.2f} us/step,"
        f" ratio {best_j / best_n:.2f}"
    )
    for label, pv, m, y in variants[1:]:
        bj, bn = time_one_trajectory(m, y, NM.constants(pv, 100.0), n)
        print(
            f"    {label}: jaxrotor {1e6 * bj:.2f} us/step, numba {1e6 * bn:.2f} us/step, "
            f"ratio {bj / bn:.2f}"
        )

    _rest(p, c, y0n, best_j, best_n, numba_compile, jax_compile)


def _model(**kw):
    """(the paper's parameters of ``kw``, their one model at 100 rad/s, its equilibrium state)."""
    import jaxrotor
    from jaxrotor.runs.simulate import _initial

    p = jaxrotor.paper_parameters(**kw)
    m = jaxrotor.build_model(p, 100.0)
    return p, m, _initial(m, "equilibrium")


def time_one_trajectory(model, y0, c, n, repeats=3):
    """Best-of-``repeats`` seconds per RK4 step: jaxrotor (chunks of 2e4 steps) and numba."""
    import jax
    import numba_model as NM
    import numpy as np

    from jaxrotor.runs.simulate import _run_chunk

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

    import numba_model as NM
    import numpy as np
    from scipy.integrate import solve_ivp

    # (3) solve_ivp per simulated second
    t_sim = 0.05  # several defect passages (f_i = 75 Hz)
    t0 = time.perf_counter()
    sol = solve_ivp(
        lambda t, y: NM.rhs_numpy(t, y, c), (0.0, t_sim), y0n, method="RK45", rtol=1e-8, atol=1e-14
    )
    ivp_per_s = (time.perf_counter() - t0) / t_sim
    jax_per_s = best_j * 1e5
    print(
        f"(3) solve_ivp RK45 rtol 1e-8: {ivp_per_s:.1f} s per simulated second ({sol.t.size} steps "
        f"in {t_sim} s); jaxrotor {jax_per_s:.2f} s; speed-up {ivp_per_s / jax_per_s:.0f}x"
    )

    # (4) batches
    print(
        "(4) per-trajectory us/step (setup and compile apart): batch, jaxrotor 1 device one after "
        "another | 1 device vmap | 2 host devices one after another, numba (prange, 2 threads), "
        "ratio jaxrotor-best / numba single trajectory"
    )
    rows = []
    for batch in (1, 8, 32, 64, 128):
        steps = max(5000, 400_000 // batch // 10 * 10)
        j1 = child(batch, steps)
        jv = child(batch, steps, mode="vmap")
        j2 = child(batch, steps, devices=2) if batch % 2 == 0 else None
        ys = np.repeat(y0n[None], batch, 0)
        cs = np.stack([NM.constants(p, w) for w in np.linspace(80, 120, batch)])
        NM.integrate_batch(ys, cs, 10, 1e-5)
        t0 = time.perf_counter()
        NM.integrate_batch(ys, cs, steps, 1e-5)
        nb_us = 1e6 * (time.perf_counter() - t0) / (batch * steps)
        best = min(
            j1["us_per_traj_step"],
            jv["us_per_traj_step"],
            j2["us_per_traj_step"] if j2 else float("inf"),
        )
        rows.append((batch, j1, j2, nb_us))
        print(
            f"    {batch:4d}  {j1['us_per_traj_step']:7.2f} | {jv['us_per_traj_step']:7.2f} | "
            f"{(j2['us_per_traj_step'] if j2 else float('nan')):7.2f}  {nb_us:7.2f}   "
            f"{best / (1e6 * best_n):.2f} (vs numba batch {best / nb_us:.2f})  "
            f"(compile {j1['compile_s']:.1f} s, setup {j1['setup_s']:.2f} s)"
        )
    # (5) compile
    print(
        f"(5) compile: jaxrotor chunk {jax_compile:.1f} s (first call, includes the run); "
        f"numba {numba_compile:.1f} s (cached after the first run)"
    )
    # (6) memory
    mem = child(64, 0, devices=2, record=True)
    print(
        f"(6) 64 speeds with the paper's record (1 s at 10 kHz): "
        f"peak RSS {mem['peak_rss_mb']:.0f} MB "
        f"{mem['us_per_traj_step']:.2f} us per trajectory-step"
    )


if __name__ == "__main__":
    main()
