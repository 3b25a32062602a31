"""Microseconds per RK4 step of the machine path (jaxrotor.machine) against the paper path
(jaxrotor.rotor), in one run, on the same machine (the paper's, Eq. 18), and on the example
machines of examples/machines/.

    python benchmarks/machine_step.py

The paper path keeps its tuned right-hand side: both bearings share one contact solve and one
cage angle, and the trig of each stage time is computed once. The machine path is general: each
ball bearing solves its own contact, and each stage assembles M^-1 (f - K q - (C + omega G) v);
the trig of each stage time is computed once for every bearing and unbalance
(``machine.time_inputs``). The rows "trig per stage" are the machine path without that, as it
was before.
The rows are timed in turn, ROUNDS rounds after compilation, and each reports its fastest and
its median round: the machine is shared and noisy (a row timed alone drifts by 2x between
runs), so compare rows of one run, and the medians with care.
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
ROUNDS = 9


def timed(run):
    """A function that times one call of ``run`` (compiled first) [us per step]."""
    jax.block_until_ready(run())

    def once():
        t0 = time.perf_counter()
        jax.block_until_ready(run())
        return 1e6 * (time.perf_counter() - t0) / (N_SAMPLES * EVERY)

    return once


@jax.jit
def _machine_chunk(model, y0):
    return integrate.integrate(
        mc.vector_field, y0, 0, 1e-5, N_SAMPLES, EVERY, model, inputs=mc.stage_inputs(model)
    )[0]


@jax.jit
def _machine_chunk_per_stage(model, y0):
    """The machine path as it was before its time inputs: each bearing's and each unbalance's
    trig at every stage."""
    return integrate.integrate(mc.vector_field, y0, 0, 1e-5, N_SAMPLES, EVERY, model)[0]


def machine_row(machine, speed, chunk=_machine_chunk):
    model = mc.build_model(machine, speed)
    y0 = mc.equilibrium_state(machine, speed)
    return timed(lambda: chunk(model, y0))


def paper_row(location):
    p = jaxrotor.paper_parameters(sfd_location=location)
    model = jaxrotor.build_model(p, 100.0)
    q, _ = jaxrotor.static_equilibrium(model)
    y = rotor.state_from_positions(q)
    return timed(lambda: _run_chunk(model, y, 0, 1e-5, N_SAMPLES, EVERY))


def main():
    jaxrotor.runtime.setup()
    rows = {}
    for location in ("none", "B"):
        p = jaxrotor.paper_parameters(sfd_location=location)
        rows[f"paper machine, SFD {location}: paper path (rotor)"] = paper_row(location)
        rows[f"paper machine, SFD {location}: machine path"] = machine_row(
            mc.paper_machine(p), 100.0
        )
        rows[f"paper machine, SFD {location}: machine path, trig per stage"] = machine_row(
            mc.paper_machine(p), 100.0, _machine_chunk_per_stage
        )
    for name, speed in (("friswell_5_9_1", 100.0), ("overhung", 300.0)):
        m = machine_file.load(ROOT / "examples" / "machines" / f"{name}.toml")
        rows[f"{name} ({mc.layout(m).n_dof} DOF): machine path"] = machine_row(m, speed)
    rows["overhung: machine path, trig per stage"] = machine_row(m, 300.0, _machine_chunk_per_stage)
    times = {k: [] for k in rows}
    for _ in range(ROUNDS):  # in turn: a slow spell of the machine hits every row alike
        for k, once in rows.items():
            times[k].append(once())
    out = {k: {"min": min(v), "median": float(np.median(v))} for k, v in times.items()}
    for k, v in out.items():
        print(f"{k:55s} {v['min']:7.2f} us/step (median {v['median']:.2f})")
    print(json.dumps({k: {s: round(x, 3) for s, x in v.items()} for k, v in out.items()}))
    assert all(np.isfinite(v["min"]) for v in out.values())


if __name__ == "__main__":
    main()
