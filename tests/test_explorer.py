"""The explorer (jaxrotor.explorer): a move of a slider re-simulates without compiling the model
again, and the spectrum it draws is the simulation's."""

from typing import Any

import jax
import numpy as np
import pytest

from jaxrotor.explorer import Explorer
from jaxrotor.lines import analysis
from jaxrotor.model import machine as mc
from jaxrotor.model.params import get

MODEL_PROGRAMS = ("build_model", "_initial", "_run_chunk", "_observe")


def test_moves_reuse_the_compiled_model_and_redraw(count_compilations):
    """The default explorer is the paper's rig in its three layouts: each layout compiles on
    its first use, then no move compiles; each view is the simulation of its setting."""
    ex = Explorer(transient_seconds=0.02, record_seconds=0.2)
    assert list(ex.layouts) == ["none", "A", "B"] and ex.channel == "station_b_y"
    assert set(ex.names) == {"width", "radial_clearance"}
    jax.clear_caches()  # a test before this one on the same worker may have compiled them
    with count_compilations(*MODEL_PROGRAMS) as first:  # the first use of a layout compiles it
        ex.update(100.0, "none", width=1e-3)
        ex.update(100.0, "B", width=1e-3, radial_clearance=80e-6)
    assert first.count > 0  # the names counted are the model's programs
    moves = [
        (140.0, 1e-3, "none", 80e-6),
        (140.0, 2e-3, "none", 80e-6),
        (90.0, 2e-3, "B", 80e-6),
        (90.0, 2e-3, "B", 150e-6),
        (60.0, 0.5e-3, "B", 150e-6),
    ]
    with count_compilations(*MODEL_PROGRAMS) as compiled:
        views = [
            ex.update(speed, layout, width=width, radial_clearance=clearance)
            for speed, width, layout, clearance in moves
        ]
    assert compiled.count == 0, compiled.seen
    for (speed, width, layout, clearance), view in zip(moves, views, strict=True):
        m = view.result.machine
        assert float(get(m, "supports.1.defects.0.width")) == width
        has_damper = "journal_eccentricity_ratio" in view.result.channels
        assert has_damper == (layout != "none") and view.result.speed == speed
        if has_damper:
            assert float(get(m, "supports.2.damper.radial_clearance")) == clearance
        # the drawn spectrum is the simulated channel's
        _, a = analysis.amplitude_spectrum(view.result.channels[ex.channel], ex.sample_rate)
        np.testing.assert_array_equal(view.amps, np.asarray(a))
        assert view.peaks and view.seconds > 0
    title = ex.spectrum_ax.get_title()
    assert title.startswith("station_b_y: 60 rad/s, layout B, width = 0.0005"), title
    assert ex.png().startswith(b"\x89PNG")
    # a wider defect raises the fault lines at the same speed
    bearing = views[0].result.machine.supports[1].bearing
    line = analysis.line_frequency("f_i", bearing, 140.0)
    assert analysis.amplitude_at(views[1].freqs, views[1].amps, line) > analysis.amplitude_at(
        views[0].freqs, views[0].amps, line
    )


def test_bad_layout_is_refused():
    with pytest.raises(ValueError, match="layout"):
        Explorer().machine_at("C")


def test_a_machine_explorer_moves_without_compiling_and_draws_its_own_lines(count_compilations):
    from pathlib import Path

    from jaxrotor.model.machine_file import load

    m = load(Path(__file__).resolve().parent.parent / "examples" / "machines" / "overhung.toml")
    ex = Explorer(m, transient_seconds=0.02, record_seconds=0.12)
    clearance, width = list(ex.leaves)  # the defaults: the damper's clearance, the defect's width
    assert clearance.endswith("damper.radial_clearance") and width.endswith("defects.0.width")
    assert ex.channel == "node4_y"  # the y of the defective 6206's node
    with count_compilations(*MODEL_PROGRAMS) as first:
        ex.update(300.0)  # the first move compiles
    assert first.count > 0
    moves = [(300.0, 1e-4, 0.3e-3), (300.0, 1e-4, 2.0e-3), (240.0, 2e-4, 1.0e-3)]
    with count_compilations(*MODEL_PROGRAMS) as compiled:
        views = [ex.update(w, **leaf_values(clearance, c, width, L)) for w, c, L in moves]
    assert compiled.count == 0, compiled.seen
    for (_, c, L), view in zip(moves, views, strict=True):
        m_set = ex.machine_at(**leaf_values(clearance, c, width, L))
        assert float(get(m_set, width)) == L == float(get(view.result.machine, width))
        y = np.asarray(view.result.channels[ex.channel])
        _, a = analysis.amplitude_spectrum(y, ex.sample_rate)
        np.testing.assert_array_equal(view.amps, np.asarray(a))
        assert len(view.result.time) == 1200  # the same record at every speed
    # the lines are named from the 6206's inner-race family (2f_i - f: not a 6205's), and a
    # wider defect raises them
    labels = {pk.label for pk in views[1].peaks}
    assert "2f_i-f" in labels
    reference, _ = mc.reference_bearing(m)
    assert reference is not None
    f_line = analysis.line_frequency("2f_i-f", reference.bearing, 300.0)
    assert reference.bearing.pitch_diameter == pytest.approx(0.046)  # (30 + 62) / 2 mm
    lines = [
        analysis.line_amplitude(
            np.asarray(v.result.channels["node4_y"]), np.asarray(v.result.absolute_time), f_line
        )
        for v in views[:2]
    ]
    assert lines[1] > 3 * lines[0]
    assert ex.spectrum_ax.get_title().startswith("node4_y: 240 rad/s")
    assert ex.png().startswith(b"\x89PNG")
    with pytest.raises(ValueError, match="leaves"):
        ex.machine_at(**leaf_values("supports.0.bearing.n_balls", 9))
    pytest.importorskip("ipywidgets")
    assert ex.widget() is not None


def leaf_values(*pairs) -> dict[str, Any]:
    """{path: value} of alternating paths and values (keyword arguments of the explorer)."""
    return dict(zip(pairs[::2], pairs[1::2], strict=True))
