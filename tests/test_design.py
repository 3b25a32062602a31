"""The design loop against a brute-force grid (the independent check), bounds, no recompilation."""

import jax
import numpy as np
import optax
import pytest

import jaxrotor
from jaxrotor.gradients import design as D
from jaxrotor.gradients import sensitivity as S


def test_design_loop_finds_the_grid_optimum_within_bounds(count_compilations):
    p = jaxrotor.paper_parameters(sfd_location="B")
    obj = S.make_objective(p, lines=("2f_i+f", "2f_i"), transient_seconds=0.05, min_record=0.2)
    lo, hi = 5e-5, 3e-4
    seen = []
    with count_compilations("step") as compiled:
        res = D.design(
            obj,
            p,
            wrt=("damper.radial_clearance",),
            bounds={"damper.radial_clearance": (lo, hi)},
            steps=10,
            optimizer=optax.adam(0.3),
            progress=seen.append,
        )
    assert compiled.count == 1, "the jitted step must not recompile"
    assert seen == res.history
    cs = [h["params"]["damper.radial_clearance"] for h in res.history]
    assert all(lo <= c <= hi for c in cs), "bounds hold at every iterate"
    assert res.final_objective < 0.8 * res.initial_objective, "the objective falls"
    # brute force over the same bounds
    f = jax.jit(lambda c: S.evaluate(obj, jaxrotor.replace(p, "damper.radial_clearance", c)))
    grid = np.geomspace(lo, hi, 12)
    values = np.array([float(f(c)) for c in grid])
    i = int(np.argmin(values))
    ratio = grid[1] / grid[0]
    c_best = res.params.damper.radial_clearance
    assert grid[max(i - 1, 0)] / ratio**0.01 <= c_best <= grid[min(i + 1, 11)] * ratio**0.01, (
        c_best,
        grid[i],
    )
    assert res.final_objective <= values[i] * 1.02


def test_design_rejects_a_rotor_without_damper_and_bad_bounds():
    p = jaxrotor.paper_parameters()
    obj = S.FaultLineObjective(("2f_i",))
    with pytest.raises(ValueError, match="needs a damper"):
        D.design(obj, p)
    with pytest.raises(ValueError, match="0 < lo < hi"):
        D.design(
            obj,
            jaxrotor.paper_parameters(sfd_location="B"),
            bounds={"viscosity": (0.1, 0.01)},
        )


def test_log_space_mapping_round_trip():
    b = np.array([[1e-5, 1e-3], [1e5, 1e7]])
    p = np.array([8e-5, 2e6])
    np.testing.assert_allclose(
        np.asarray(D.to_physical(D.to_unconstrained(p, b), b)), p, rtol=1e-12
    )


def test_the_command_keeps_each_iteration_as_it_goes(tmp_path):
    """An interrupted ``design`` keeps the iterations it has done: each one is written to the
    history file as it finishes ("finished": false), and the interruption line says so."""
    import argparse
    import json

    from jaxrotor.cli import design as cli_design
    from jaxrotor.cli._common import Status

    args = argparse.Namespace(steps=5, status=Status())
    seen = []
    path = tmp_path / "history.json"
    progress = cli_design.recording(args, path, seen.append, {"wrt": ["damper.viscosity"]})
    for k in range(2):
        progress({"iteration": k, "objective": 1.0 / (k + 1)})
        kept = json.loads(path.read_text())
        assert kept["finished"] is False and len(kept["history"]) == k + 1
        assert kept["wrt"] == ["damper.viscosity"]
    assert [r["iteration"] for r in seen] == [0, 1]
    assert args.status.text.startswith("2 of 5 iterations done, kept in ")
