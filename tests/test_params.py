"""Parameters: PyTree structure, the paper set, and validation errors that name the parameter."""

import math

import jax
import numpy as np
import pytest

import jaxrotor


def test_paper_parameters_values_and_sources():
    p = jaxrotor.paper_parameters()
    d = jaxrotor.describe(p)
    # values printed in the paper's Sec. 2.4 (read as docs/model.md §1)
    expect = {
        "bearing.pitch_diameter": 47e-3,
        "bearing.ball_diameter": 8.731e-3,
        "rotor.disk_mass": 15.0,
        "rotor.station_mass_a": 1.0,
        "rotor.station_mass_b": 1.0,
        "rotor.disk_damping": 1500.0,
        "rotor.station_damping": 2100.0,
        "damper.retainer_stiffness": 2e6,
        "rotor.shaft_stiffness": 2.5e7,
        "damper.viscosity": 0.02,
        "damper.radial_clearance": 8e-5,
        "damper.length": 11e-3,
        "damper.radius": 0.03,
    }
    for path, value in expect.items():
        assert d[path]["value"] == value and d[path]["source"] == "paper", path
    for path in (
        "bearing.radial_clearance",
        "rotor.unbalance_eccentricity",
        "damper.journal_mass",
        "bearing.n_balls",
    ):
        assert d[path]["source"] == "assumed", path
    assert all(v["unit"] for v in d.values())
    assert d["defect.depth"]["value"] == "inf"


def test_every_physical_value_is_a_float_leaf_and_choices_are_static():
    p = jaxrotor.paper_parameters(sfd_location="B")
    leaves = jax.tree_util.tree_leaves(p)
    assert len(leaves) == len(jaxrotor.leaf_paths(p)) == 8 + 11 + 3 + 9
    assert all(isinstance(x, float) for x in leaves)
    treedef = jax.tree_util.tree_structure(p)
    assert "'B'" in str(treedef) and "ehl" in str(treedef)
    doubled = jax.tree_util.tree_map(lambda x: 2 * x, p)
    assert doubled.damper.viscosity == 0.04 and doubled.bearing.n_balls == 8
    # grad reaches a leaf through the damper model
    g = jax.grad(
        lambda v: jaxrotor.squeeze_film_force(
            jaxrotor.replace(p, "damper.viscosity", v).damper, 1e-5, 0.0, 0.0, 0.01
        )[1]
    )(0.02)
    assert np.isfinite(g) and g != 0


def test_get_and_replace_by_path():
    p = jaxrotor.paper_parameters()
    q = jaxrotor.replace(p, "damper.radial_clearance", 1e-4)
    assert jaxrotor.get(q, "damper.radial_clearance") == 1e-4
    assert jaxrotor.get(p, "damper.radial_clearance") == 8e-5  # frozen: p unchanged


BAD = [
    ("rotor.disk_mass", -1.0, "rotor.disk_mass.*> 0"),
    ("rotor.station_mass_b", 0.0, "station_mass_b.*> 0"),
    ("damper.journal_mass", -0.5, "journal_mass"),
    ("damper.radial_clearance", 0.0, r"damper.radial_clearance.*> 0"),
    ("damper.radial_clearance", -1e-5, r"damper.radial_clearance.*> 0"),
    ("bearing.radial_clearance", -1e-6, r"bearing.radial_clearance.*>= 0"),
    ("defect.width", 9e-3, r"defect.width.*ball_diameter"),
    ("defect.width", -1e-3, r"defect.width"),
    ("damper.viscosity", math.nan, r"damper.viscosity.*not finite"),
    ("rotor.shaft_stiffness", math.inf, r"rotor.shaft_stiffness.*not finite"),
    ("bearing.poisson_ratio", 0.6, r"poisson_ratio"),
    ("bearing.inner_groove_curvature", 0.45, r"inner_groove_curvature.*0.5"),
    ("bearing.ball_diameter", 50e-3, r"ball_diameter.*pitch_diameter"),
]


@pytest.mark.parametrize("path,value,message", BAD)
def test_bad_values_are_rejected_with_the_parameter_named(path, value, message):
    p = jaxrotor.replace(jaxrotor.paper_parameters(sfd_location="B"), path, value)
    with pytest.raises(jaxrotor.ParameterError, match=message):
        jaxrotor.validate(p)
    with pytest.raises(jaxrotor.ParameterError, match=path.split(".")[-1]):
        jaxrotor.simulate(p, 100.0, transient_seconds=0.0, record_seconds=0.001)


def test_bad_discrete_choices():
    with pytest.raises(jaxrotor.ParameterError, match=r"damper.location.*'none', 'A', 'B'"):
        jaxrotor.validate(jaxrotor.paper_parameters(sfd_location="C"))
    with pytest.raises(jaxrotor.ParameterError, match="contact_law"):
        jaxrotor.validate(jaxrotor.paper_parameters(contact_law="wet"))
    with pytest.raises(jaxrotor.ParameterError, match=r"defect\.profile"):
        jaxrotor.validate(jaxrotor.paper_parameters(defect_profile="round"))
    with pytest.raises(jaxrotor.ParameterError, match=r"ehl_table.*'coarse', 'fine'"):
        jaxrotor.validate(jaxrotor.paper_parameters(ehl_table="medium"))
    with pytest.raises(jaxrotor.ParameterError, match="n_balls"):
        jaxrotor.validate(jaxrotor.paper_parameters(n_balls=2))


def test_infinite_defect_depth_is_allowed_and_traced_values_skip_checks():
    p = jaxrotor.paper_parameters()
    assert jaxrotor.validate(p) is p
    jax.jit(lambda v: jaxrotor.validate(jaxrotor.replace(p, "rotor.disk_mass", v)).rotor.disk_mass)(
        -1.0
    )


def test_a_mistyped_path_names_itself_and_the_paths_near_it():
    p = jaxrotor.paper_parameters()
    with pytest.raises(
        jaxrotor.ParameterError,
        match=r"'damper\.clearance': no such parameter.*"
        r"near it: damper\.radial_clearance",
    ):
        jaxrotor.replace(p, "damper.clearance", 1e-4)
    with pytest.raises(jaxrotor.ParameterError, match=r"'dampr\.viscosity'.*damper\.viscosity"):
        jaxrotor.get(p, "dampr.viscosity")
    with pytest.raises(jaxrotor.ParameterError, match="'0' is not a field of extra_defects"):
        jaxrotor.get(p, "extra_defects.0.width")
    assert jaxrotor.replace(p, "damper.viscosity", 0.03).damper.viscosity == 0.03
