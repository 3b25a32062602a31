"""Microseconds per RK4 step of one trajectory, per contact law and damper layout.

    python benchmarks/step_time.py

Compile time is reported apart (first call minus a steady call). Timings are noisy on a shared
2-core machine: compare rows of one run, not across runs.
"""

import time

import jax

jax.config.update("jax_enable_x64", True)

import jaxrotor  # noqa: E402
from jaxrotor import rotor  # noqa: E402
from jaxrotor.simulate import _run_chunk  # noqa: E402


def measure(law, location, table="coarse", n_samples=2000, steps_per_sample=10, repeats=3):
    p = jaxrotor.paper_parameters(sfd_location=location, contact_law=law, ehl_table=table)
    model = jaxrotor.build_model(p, 100.0)
    q, _ = jaxrotor.static_equilibrium(model)
    y = rotor.state_from_positions(q)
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


if __name__ == "__main__":
    print(f"jax {jax.__version__}, device {jax.devices()[0].device_kind}")
    print(f"{'contact law':18s} {'SFD':5s} {'us/step':>8s} {'compile s':>10s}")
    for law, table in (("hertz", "coarse"), ("ehl", "coarse"), ("ehl", "fine")):
        for loc in ("none", "A", "B"):
            us, comp = measure(law, loc, table)
            name = law if law == "hertz" else f"ehl ({table} table)"
            print(f"{name:18s} {loc:5s} {us:8.2f} {comp:10.2f}")
