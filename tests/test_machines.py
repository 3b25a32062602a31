"""The named machines (jaxrotor.model.machines): each equals its file in examples/machines/, leaf by
leaf, and the paper's rig carries the paper's parameters."""

from pathlib import Path

import jax
import numpy as np
import pytest

import jaxrotor
from jaxrotor.model import machine_file, machines

EXAMPLES = Path(__file__).parent.parent / "examples" / "machines"


def assert_same_machine(a, b):
    """The same structure (nodes, components, static choices) and the same leaves."""
    leaves_a, tree_a = jax.tree.flatten(a)
    leaves_b, tree_b = jax.tree.flatten(b)
    assert tree_a == tree_b
    for x, y in zip(leaves_a, leaves_b, strict=True):
        np.testing.assert_allclose(np.asarray(x, float), np.asarray(y, float), rtol=1e-15)


def _without_name(m):
    import dataclasses

    return dataclasses.replace(m, name="")


@pytest.mark.parametrize(
    ("builder", "file"),
    [(machines.paper, "paper.toml"), (machines.jump_rig, "jump_rig.toml")],
)
def test_a_named_machine_equals_its_file(builder, file):
    assert_same_machine(_without_name(builder()), _without_name(machine_file.load(EXAMPLES / file)))


def test_the_paper_machine_carries_the_paper_parameters():
    """machines.paper(params): the bearings' geometry is params.bearing's, the defect sits on
    bearing B, the damper's journal carries B's outer race; choices alone build the same."""
    p = jaxrotor.paper_parameters(sfd_location="B")
    m = machines.paper(p)
    a, b, damper = m.supports
    assert a.bearing is p.bearing and b.bearing is p.bearing
    assert a.defects == () and b.defects == (p.defect,)
    assert b.housing == damper.journal == m.point_nodes.index("journal")
    assert_same_machine(m, machines.paper(sfd_location="B"))
    with pytest.raises(TypeError, match="not both"):
        machines.paper(p, sfd_location="A")
