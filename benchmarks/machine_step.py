"""Microseconds per RK4 step of the machine path (jaxrotor.machine) against the paper path
(jaxrotor.rotor), in one run, on the same machine (the paper's, Eq. 18), and on the example
machines of examples/machines/.

    python benchmarks/machine_step.py

The paper path keeps its tuned right-hand side: both bearings share one contact solve and one
cage angle, and the trig of each stage time is computed once. The machine path is general: each
ball bearing solves its own contact, and each stage assembles M^-1 (f - K q - (C + omega G) v).
Best of 3 after compilation; the machine is shared and noisy: compare rows of one run.
"""

import json
import time
from pathlib import Path

import jax
import numpy as np

import jaxrotor
from jaxrotor import integrate, machine_file, rotor
from jaxrotor import machine as mc
from jaxrotor.simulate import _run_chunk

ROOT = Path(__file__).parent.parent
N_SAMPLES, EVERY = 2000, 10


def best_of(run, repeats=3):
    jax.block_until_ready(run())
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(run())
        best = min(best, time.perf_counter() - t0)
    return 1e6 * best / (N_SAMPLES * EVERY)


@jax.jit
def _machine_chunk(model, y0):
    return integrate.integrate(mc.vector_field, y0, 0, 1e-5, N_SAMPLES, EVERY, model)[0]


def machine_row(machine, speed):
    model = mc.build_model(machine, speed)
    y0 = mc.equilibrium_state(machine, speed)
    return best_of(lambda: _machine_chunk(model, y0))


def paper_row(location):
    p = jaxrotor.paper_parameters(sfd_location=location)
    model = jaxrotor.build_model(p, 100.0)
    q, _ = jaxrotor.static_equilibrium(model)
    y = rotor.state_from_positions(q)
    return best_of(lambda: _run_chunk(model, y, 0, 1e-5, N_SAMPLES, EVERY))


def main():
    jaxrotor.runtime.setup()
    rows = {}
    for location in ("none", "B"):
        p = jaxrotor.paper_parameters(sfd_location=location)
        rows[f"paper machine, SFD {location}: paper path (rotor)"] = paper_row(location)
        rows[f"paper machine, SFD {location}: machine path"] = machine_row(
            mc.paper_machine(p), 100.0
        )
    for name, speed in (("friswell_5_9_1", 100.0), ("overhung", 300.0)):
        m = machine_file.load(ROOT / "examples" / "machines" / f"{name}.toml")
        rows[f"{name} ({mc.layout(m).n_dof} DOF): machine path"] = machine_row(m, speed)
    for k, v in rows.items():
        print(f"{k:55s} {v:7.2f} us/step")
    print(json.dumps({k: round(v, 3) for k, v in rows.items()}))
    assert all(np.isfinite(list(rows.values())))


if __name__ == "__main__":
    main()
