"""Wall time of ``jaxrotor.runs.jump.count_attractors`` call after call: the first compiles, the
rest should not (the attractor search of Fig. 6 and of ``jaxrotor jump`` calls it once per speed).

    python benchmarks/attractors.py [--starts 8]

The paper's rotor with the damper on B, 8 random starts (the quick study's number; 16 in the full
study), at 100 and 150 rad/s, twice over, in one process. Then the same starts one after another
against all of them vmapped (the library's way), both compiled first, best of 3.
"""

from __future__ import annotations

import argparse
import time


def main() -> None:
    import jaxrotor

    jaxrotor.runtime.setup()
    import jax
    import jax.numpy as jnp
    import numpy as np

    from jaxrotor.runs import jump
    from jaxrotor.runs.simulate import _initial_jit, make_protocol

    parser = argparse.ArgumentParser(description="count_attractors call after call")
    parser.add_argument("--starts", type=int, default=8)
    n = parser.parse_args().starts
    p = jaxrotor.paper_parameters(sfd_location="B")
    for rep in (1, 2):
        for speed in (100.0, 150.0):
            start = time.perf_counter()
            count, _ = jump.count_attractors(p, speed, n_initial=n)
            took = time.perf_counter() - start
            print(f"call {rep}, {speed:g} rad/s: {took:.2f} s ({count} distinct orbit(s))")

    proto = make_protocol(100.0, transient_seconds=0.3, record_seconds=0.05, initial_state="given")
    q = np.asarray(_initial_jit(jaxrotor.build_model(p, 100.0), "equilibrium"))
    rng = np.random.default_rng(0)
    starts = jnp.asarray(np.tile(q, (n, 1)) + 1e-7 * rng.normal(size=(n, q.size)))
    channels = ("disk_x", "disk_y", "journal_x", "journal_y")
    w = jnp.asarray(100.0)
    batched = jax.jit(
        jax.vmap(jump._orbit_features, in_axes=(None, 0, None, None, None)), static_argnums=(3, 4)
    )

    def one_after_another():
        return np.stack(
            [np.asarray(jump._orbit_features(p, y, w, proto, channels)) for y in starts]
        )

    def vmapped():
        return np.asarray(batched(p, starts, w, proto, channels))

    best = {"one after another": [], "vmapped": []}
    one_after_another()  # compiled first
    vmapped()
    for _ in range(3):
        for name, run in (("one after another", one_after_another), ("vmapped", vmapped)):
            start = time.perf_counter()
            run()
            best[name].append(time.perf_counter() - start)
    for name, times in best.items():
        print(f"{n} starts {name}: best {min(times):.3f} s of 3")


if __name__ == "__main__":
    main()
