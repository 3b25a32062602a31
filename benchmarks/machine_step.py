"""Microseconds per RK4 step of the one model (jaxrotor.model.machine) on the paper's machine,
against the paper path and the machine path of commit ed03c1c (the code before the one-model
redesign), in one run, on the same machine; and the one model on the example machines of
examples/machines/.

    python benchmarks/machine_step.py [--baseline ed03c1c] [--ablation]

The baseline's code is taken from the repository's history (``git archive``) into a temporary
folder and imported by a child process, which times its rows when the parent asks: the rows of
both processes are timed in turn, ROUNDS rounds after compilation, so that a slow spell of the
machine hits every row alike. Each row reports its fastest and its median round (the machine is
shared and noisy: compare rows of one run, and the medians with care).

Every row: 20 000 RK4 steps at dt = 1e-5 s, 100 rad/s for the paper's machine (EHL contact,
fine table, inner-race defect of 1 mm on B), from the static equilibrium, one trajectory.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).parent.parent
N_SAMPLES, EVERY = 2000, 10
ROUNDS = 9
BASELINE = "ed03c1c"


def timed(run):
    """A function that times one call of ``run`` (compiled first) [us per step]."""
    import jax

    jax.block_until_ready(run())

    def once():
        t0 = time.perf_counter()
        jax.block_until_ready(run())
        return 1e6 * (time.perf_counter() - t0) / (N_SAMPLES * EVERY)

    return once


def baseline_rows() -> dict:
    """The baseline's rows (run in the child, with the baseline's jaxrotor imported): its paper
    path (rotor) and its machine path on the paper's machine, no damper and the damper on B."""
    import importlib

    import jax

    import jaxrotor

    # the baseline's own layout (flat modules), not this tree's
    integrate, rotor, mc, paper_sim = (
        importlib.import_module(f"jaxrotor.{name}")
        for name in ("integrate", "rotor", "machine", "simulate")
    )
    _run_chunk = paper_sim._run_chunk

    @jax.jit
    def machine_chunk(model, y0):
        return integrate.integrate(
            mc.vector_field, y0, 0, 1e-5, N_SAMPLES, EVERY, model, inputs=mc.time_inputs
        )[0]

    rows = {}
    for location in ("none", "B"):
        p = jaxrotor.paper_parameters(sfd_location=location)
        model = jaxrotor.build_model(p, 100.0)
        y = rotor.state_from_positions(jaxrotor.static_equilibrium(model)[0])
        rows[f"paper machine, SFD {location}: paper path (rotor) @{BASELINE}"] = timed(
            lambda model=model, y=y: _run_chunk(model, y, 0, 1e-5, N_SAMPLES, EVERY)
        )
        m = mc.paper_machine(p)  # pyright: ignore[reportAttributeAccessIssue]  (the baseline's)
        mm, y0 = mc.build_model(m, 100.0), mc.equilibrium_state(m, 100.0)
        rows[f"paper machine, SFD {location}: machine path @{BASELINE}"] = timed(
            lambda mm=mm, y0=y0: machine_chunk(mm, y0)
        )
    return rows


def own_rows(ablation: bool = False) -> dict:
    """This tree's rows: the one model on the paper's machine and on the example machines; with
    ``ablation``, also the one model on the paper's machine with each of its step's
    optimisations undone in turn (BENCHMARKS.md: where the time went)."""
    import jax

    import jaxrotor
    from jaxrotor.model import components, integrate, machine_file, machines
    from jaxrotor.model import machine as mc

    def row(machine, speed, stage_inputs=mc.stage_inputs):
        @jax.jit  # a function of its own per row: traced with the row's settings
        def chunk(model, y0):
            inputs = stage_inputs(model)
            return integrate.integrate(
                mc.vector_field, y0, 0, 1e-5, N_SAMPLES, EVERY, model, inputs=inputs
            )[0]

        model, y0 = mc.build_model(machine, speed), mc.equilibrium_state(machine, speed)
        return timed(lambda: chunk(model, y0))

    rows = {}
    for location in ("none", "B"):
        p = jaxrotor.paper_parameters(sfd_location=location)
        rows[f"paper machine, SFD {location}: one model"] = row(machines.paper(p), 100.0)
    for name, speed in (("friswell_5_9_1", 100.0), ("overhung", 300.0)):
        m = machine_file.load(ROOT / "examples" / "machines" / f"{name}.toml")
        rows[f"{name} ({mc.layout(m).n_dof} DOF): one model"] = row(m, speed)
    if not ablation:
        return rows
    paper = machines.paper(jaxrotor.paper_parameters(sfd_location="none"))
    label = "paper machine, SFD none: one model"
    rows[f"{label}, the trig at every stage time"] = row(
        paper, 100.0, stage_inputs=lambda model: mc.time_inputs
    )
    alone = components.BallBearing.batch_key
    setattr(components.BallBearing, "batch_key", lambda self: ("alone", id(self)))  # noqa: B010
    rows[f"{label}, each bearing's contact solved alone"] = row(paper, 100.0)
    setattr(components.BallBearing, "batch_key", alone)  # noqa: B010
    fused = mc.FUSED_MATVEC_SIZE
    mc.FUSED_MATVEC_SIZE = 0
    rows[f"{label}, every matrix-vector product a dot"] = row(paper, 100.0)
    mc.FUSED_MATVEC_SIZE = fused
    return rows


def serve() -> None:
    """The child: build the baseline's rows, print their names, then time the row named on each
    line of standard input and print the microseconds per step."""
    import jaxrotor

    unpacked = os.environ["PYTHONPATH"]
    assert jaxrotor.__file__.startswith(unpacked), f"{jaxrotor.__file__} is not the baseline's"
    jaxrotor.runtime.setup()
    rows = baseline_rows()
    print(json.dumps(list(rows)), flush=True)
    for line in sys.stdin:
        print(repr(rows[line.strip()]()), flush=True)


def baseline_child(commit: str, folder: Path) -> subprocess.Popen:
    """A child process serving ``commit``'s rows, its package unpacked into ``folder``."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", commit, "src/jaxrotor"],
        check=True,
        capture_output=True,
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    env = {**os.environ, "PYTHONPATH": str(folder / "src")}
    return subprocess.Popen(
        [sys.executable, __file__, "--serve"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        env=env,
        cwd=folder,
    )


def main():
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--baseline", default=BASELINE, help="the commit to compare against")
    parser.add_argument(
        "--ablation", action="store_true", help="also each of the step's optimisations undone"
    )
    parser.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve:
        return serve()
    import numpy as np

    import jaxrotor

    jaxrotor.runtime.setup()
    with tempfile.TemporaryDirectory() as folder:
        child = baseline_child(args.baseline, Path(folder))
        to_child, from_child = child.stdin, child.stdout
        assert to_child is not None and from_child is not None
        names = json.loads(from_child.readline())

        def ask(name):
            def once():
                to_child.write(name + "\n")
                to_child.flush()
                return float(from_child.readline())

            return once

        rows = {name: ask(name) for name in names}
        rows.update(own_rows(args.ablation))
        order = sorted(rows, key=lambda k: (not k.startswith("paper"), k.split(":")[0]))
        times = {k: [] for k in order}
        for _ in range(ROUNDS):  # in turn: a slow spell of the machine hits every row alike
            for k in order:
                times[k].append(rows[k]())
        to_child.close()
        child.wait()
    out = {k: {"min": min(v), "median": float(np.median(v))} for k, v in times.items()}
    for k, v in out.items():
        print(f"{k:60s} {v['min']:7.2f} us/step (median {v['median']:.2f})")
    for location in ("none", "B"):
        one = out[f"paper machine, SFD {location}: one model"]
        base = out[f"paper machine, SFD {location}: paper path (rotor) @{args.baseline}"]
        print(
            f"SFD {location}: one model / paper path @{args.baseline}: "
            f"{one['min'] / base['min']:.3f} (fastest), {one['median'] / base['median']:.3f} "
            "(median)"
        )
    print(json.dumps({k: {s: round(x, 3) for s, x in v.items()} for k, v in out.items()}))
    assert all(np.isfinite(v["min"]) for v in out.values())


if __name__ == "__main__":
    main()
