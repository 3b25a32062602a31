"""simulate(): transformations (jit, vmap, jacfwd), paths, protocol, divergence reporting."""

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxrotor

SHORT: dict[str, Any] = {"transient_seconds": 0.01, "record_seconds": 0.01, "sample_rate": 20_000.0}


def short_protocol(speed=100.0):
    return jaxrotor.make_protocol(speed, **SHORT)


def test_result_fields_and_units():
    p = jaxrotor.paper_parameters(sfd_location="B")
    res = jaxrotor.simulate(p, 100.0, **SHORT)
    assert res.sample_rate == 20_000.0 and len(res.time) == 200
    np.testing.assert_allclose(np.diff(res.time), 5e-5, rtol=1e-12)
    for name in (
        "disk_x",
        "disk_y",
        "station_a_x",
        "station_b_y",
        "journal_x",
        "journal_vy",
        "disk_vx",
        "bearing_a_fx",
        "bearing_b_fy",
        "damper_fx",
        "damper_fy",
    ):
        assert name in res.channels and name in jaxrotor.CHANNEL_UNITS
        assert np.all(np.isfinite(res.channels[name]))
    assert res.params is p and res.speed == 100.0
    s = res.summary()
    assert s["disk_y"]["unit"] == "m" and s["bearing_b_fy"]["unit"] == "N"
    assert (
        "journal_x" not in jaxrotor.simulate(jaxrotor.paper_parameters(), 100.0, **SHORT).channels
    )


def test_concrete_chunked_path_equals_traced_path():
    p = jaxrotor.paper_parameters(sfd_location="A")
    concrete = jaxrotor.simulate(p, 100.0, chunk_seconds=0.003, **SHORT)
    proto = short_protocol()
    traced = jax.jit(lambda pp: jaxrotor.simulate(pp, 100.0, protocol=proto))(p)
    for k in ("disk_y", "station_a_x", "journal_y", "damper_fx"):
        np.testing.assert_allclose(
            np.asarray(traced.channels[k]),
            concrete.channels[k],
            rtol=1e-10,
            atol=1e-13 * np.abs(concrete.channels[k]).max(),
        )
    assert bool(traced.diagnostics["finite"])


def test_vmap_over_speeds_and_a_parameter_leaf_equals_loop(count_compilations):
    """One vmapped program over (speed, defect width) pairs: the speed (the model's kinematics
    and contact law) and a parameter leaf batched together, each lane the run alone. A bare
    vmap (no jit around it) compiles the run as one program, not operation by operation."""
    p = jaxrotor.paper_parameters(sfd_location="B")
    speeds = jnp.array([80.0, 100.0, 130.0])
    widths = jnp.array([0.5e-3, 1.0e-3, 2.0e-3])
    proto = short_protocol()

    def run(w, width):
        q = jaxrotor.replace(p, "defect.width", width)
        return jaxrotor.simulate(q, w, protocol=proto).channels["station_b_y"]

    with count_compilations() as compiled:  # every compilation
        batched = np.asarray(jax.vmap(run)(speeds, widths))
    assert compiled.seen.count("Compiling jit(_traced_run)") == 1
    assert compiled.count < 10, compiled.seen  # op by op it was 138 in a fresh process
    looped = np.stack([np.asarray(run(w, width)) for w, width in zip(speeds, widths, strict=True)])
    np.testing.assert_allclose(batched, looped, rtol=1e-12, atol=1e-18)


DESIGN_LEAVES = ("damper.radial_clearance", "damper.retainer_stiffness", "damper.viscosity")


@pytest.fixture(scope="module")
def vibration_power():
    """(f, x0, grad): f the vibration power [m^2] of station B as a function of the three
    damper leaves (one vector, so that one compiled jacfwd gives every derivative), jitted; x0
    the paper's values; grad the jacfwd gradient there."""
    p = jaxrotor.paper_parameters(sfd_location="B", defect_profile="smooth")
    proto = jaxrotor.make_protocol(
        100.0, transient_seconds=0.02, record_seconds=0.02, sample_rate=20_000.0
    )

    def objective(values):
        q = p
        for i, path in enumerate(DESIGN_LEAVES):
            q = jaxrotor.replace(q, path, values[i])
        x = jaxrotor.simulate(q, 100.0, protocol=proto).channels["station_b_y"]
        return jnp.mean((x - jnp.mean(x)) ** 2)

    x0 = np.array([float(jaxrotor.get(p, path)) for path in DESIGN_LEAVES])
    return jax.jit(objective), x0, np.asarray(jax.jit(jax.jacfwd(objective))(jnp.asarray(x0)))


@pytest.mark.parametrize("path", DESIGN_LEAVES)
def test_jacfwd_matches_central_differences(path, vibration_power):
    f, x0, grad = vibration_power
    i = DESIGN_LEAVES.index(path)
    h = np.zeros(3)
    h[i] = 1e-4 * x0[i]
    fd = float((f(x0 + h) - f(x0 - h)) / (2 * h[i]))
    fd2 = float((f(x0 + h / 2) - f(x0 - h / 2)) / h[i])
    assert np.isclose(fd, fd2, rtol=1e-4, atol=0), "finite differences not converged"
    np.testing.assert_allclose(grad[i], fd2, rtol=1e-5, err_msg=f"d objective / d {path}")


def test_protocol_validation():
    p = jaxrotor.paper_parameters()
    with pytest.raises(jaxrotor.ParameterError, match="speed"):
        jaxrotor.simulate(p, -5.0)
    with pytest.raises(jaxrotor.ParameterError, match="sample_rate"):
        jaxrotor.simulate(p, 100.0, sample_rate=30_000.0)
    with pytest.raises(jaxrotor.errors.CallError, match="not both"):
        jaxrotor.simulate(p, 100.0, transient_periods=5, transient_seconds=0.1)
    with pytest.raises(jaxrotor.ParameterError, match="record_seconds"):
        jaxrotor.simulate(p, 100.0, record_seconds=0.0)
    with pytest.raises(jaxrotor.errors.CallError, match="protocol"):
        jax.vmap(lambda w: jaxrotor.simulate(p, w).channels["disk_x"])(jnp.array([1.0, 2.0]))
    proto = jaxrotor.make_protocol(100.0, transient_periods=500)
    assert proto.transient_steps == int(np.ceil(500 * 2 * np.pi / 100.0 / 1e-5 / 10)) * 10
    # a hand-made protocol must keep the transient a whole number of samples (the record's
    # first sample then comes one sample after it, in the same loop)
    with pytest.raises(jaxrotor.ParameterError, match="transient_steps = 15; allowed: a multiple"):
        dataclasses.replace(proto, transient_steps=15)


def test_divergence_from_a_too_large_step_is_reported():
    """At 10 rad/s a 2 ms step resolves the defect lines (22 steps per period of 3 f_i) but not
    the ball contacts (about 1e4 rad/s on the station masses): RK4 diverges, and says so."""
    p = jaxrotor.paper_parameters()
    with pytest.raises(jaxrotor.SimulationDiverged, match=r"t = .* s") as err:
        jaxrotor.simulate(
            p, 10.0, dt=2e-3, transient_seconds=0.0, record_seconds=1.0, sample_rate=500.0
        )
    assert err.value.time > 0 and err.value.state.shape == (12,)
    assert "ball load" in err.value.cause or "non-finite" in err.value.cause


def test_too_coarse_a_step_for_the_defect_lines_is_refused_before_running():
    p = jaxrotor.paper_parameters()
    with pytest.raises(jaxrotor.ParameterError, match=r"dt = 0.002 s at speed = 100 rad/s gives"):
        jaxrotor.simulate(p, 100.0, dt=2e-3, record_seconds=1.0, sample_rate=500.0)
    with pytest.raises(jaxrotor.ParameterError, match=r"speed <= 2208 rad/s"):
        jaxrotor.simulate(p, 1e5, record_seconds=0.01)


def test_damper_too_stiff_for_the_step_is_reported():
    """A 12 um damper clearance (static sag ~9 um): squeeze damping ~ 1/c^3 makes RK4 unstable."""
    p = jaxrotor.replace(
        jaxrotor.paper_parameters(sfd_location="B"), "damper.radial_clearance", 12e-6
    )
    with pytest.raises(
        jaxrotor.SimulationDiverged, match="too large for the damper's radial squeeze"
    ):
        jaxrotor.simulate(p, 100.0, transient_seconds=0.0, record_seconds=0.1)


def test_journal_at_the_clearance_is_reported():
    p = jaxrotor.paper_parameters(sfd_location="B")
    state = np.zeros(16)
    state[7] = -1.05 * p.damper.radial_clearance
    # refused before any step: the start is not a state of the model
    with pytest.raises(jaxrotor.errors.InvalidStart, match=r"eps = 1.050 >= 1"):
        jaxrotor.simulate(p, 100.0, transient_seconds=0.0, record_seconds=0.01, initial_state=state)
    # and a clearance smaller than the static sag of the journal on its retainer (~9 um)
    tight = jaxrotor.replace(p, "damper.radial_clearance", 5e-6)
    with pytest.raises(
        jaxrotor.errors.InvalidStart, match="no static equilibrium inside the damper"
    ):
        jaxrotor.simulate(tight, 100.0, transient_seconds=0.0, record_seconds=0.01)


def test_silent_by_default_and_progress_goes_to_the_callback(capsys):
    p = jaxrotor.paper_parameters()
    kw: dict[str, Any] = {"transient_seconds": 0.01, "record_seconds": 0.01, "chunk_seconds": 0.004}
    events = []
    jaxrotor.simulate(p, 100.0, progress=events.append, **kw)
    jaxrotor.simulate(p, 100.0, **kw)
    assert capsys.readouterr() == ("", ""), "the library prints nothing"
    assert events[0] == (*events[0][:3], events[0].elapsed_s) and events[0][:2] == ("setup", 0)
    done = [e.steps_done for e in events]
    assert done == sorted(done) and done[-1] == events[-1].steps_total == 2000
    assert [e.phase for e in events[1:]] == ["transient"] * 3 + ["record"] * 3  # 0.004 s chunks
    with pytest.raises(jaxrotor.errors.CallError, match="progress"):
        jaxrotor.simulate(p, 100.0, progress=True, **kw)


def test_initial_state_with_a_protocol_is_honoured_or_refused():
    """A state array beside a protocol is the start (zeros = the "rest" start, run here by
    name); a start name that differs from the protocol's is refused; make_protocol refuses an
    array and says where it goes."""
    p = jaxrotor.paper_parameters(contact_law="hertz")
    proto = jaxrotor.make_protocol(100.0, transient_seconds=0.002, record_seconds=0.004)
    rest = jaxrotor.make_protocol(
        100.0, transient_seconds=0.002, record_seconds=0.004, initial_state="rest"
    )
    n = 2 * len(jaxrotor.model.machine.coordinate_names(jaxrotor.model.machines.paper(p)))
    given = jaxrotor.simulate(p, 100.0, protocol=proto, initial_state=np.zeros(n))
    by_name = jaxrotor.simulate(p, 100.0, protocol=rest)
    assert given.protocol.initial_state == "given"
    np.testing.assert_array_equal(given.channels["disk_y"], by_name.channels["disk_y"])
    equilibrium = jaxrotor.simulate(p, 100.0, protocol=proto)
    assert not np.allclose(equilibrium.channels["disk_y"], by_name.channels["disk_y"])
    with pytest.raises(jaxrotor.errors.CallError, match=r"protocol\.initial_state = 'equilibrium'"):
        jaxrotor.simulate(p, 100.0, protocol=proto, initial_state="rest")
    with pytest.raises(jaxrotor.errors.CallError, match="pass a state array to simulate"):
        jaxrotor.make_protocol(100.0, initial_state=np.zeros(n))  # pyright: ignore[reportArgumentType]
