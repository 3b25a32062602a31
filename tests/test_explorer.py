"""The explorer (jaxrotor.explorer): a move of a slider re-simulates without compiling the model
again, and the spectrum it draws is the simulation's."""

import numpy as np
import pytest

from jaxrotor import analysis
from jaxrotor.explorer import Explorer

MODEL_PROGRAMS = ("build_model", "_initial", "_run_chunk", "_observe")


def test_moves_reuse_the_compiled_model_and_redraw(count_compilations):
    ex = Explorer(transient_seconds=0.02, min_record=0.2)
    ex.update(100.0, 1e-3, "none")  # the first use of each layout compiles it
    ex.update(100.0, 1e-3, "B", 80e-6)
    moves = [
        (140.0, 1e-3, "none", 80e-6),
        (140.0, 2e-3, "none", 80e-6),
        (90.0, 2e-3, "B", 80e-6),
        (90.0, 2e-3, "B", 150e-6),
        (60.0, 0.5e-3, "B", 150e-6),
    ]
    with count_compilations(*MODEL_PROGRAMS) as compiled:
        views = [ex.update(*move) for move in moves]
    assert compiled.count == 0, compiled.seen
    for (speed, width, layout, clearance), view in zip(moves, views, strict=True):
        p = view.result.params
        assert float(p.defect.width) == width and p.damper.location == layout
        assert float(p.damper.radial_clearance) == clearance and view.result.speed == speed
        # the drawn spectrum is the simulated channel's
        _, a = analysis.amplitude_spectrum(view.result.channels["disk_y"], view.result.sample_rate)
        np.testing.assert_array_equal(view.amps, np.asarray(a))
        assert view.peaks and view.seconds > 0
    assert ex.spectrum_ax.get_title().startswith("disk_y: 60 rad/s, L = 0.50 mm, SFD B")
    assert ex.png().startswith(b"\x89PNG")
    # a wider defect raises the fault lines at the same speed
    line = analysis.line_frequency("f_i", views[0].result.params.bearing, 140.0)
    assert analysis.amplitude_at(views[1].freqs, views[1].amps, line) > analysis.amplitude_at(
        views[0].freqs, views[0].amps, line
    )


def test_bad_layout_is_refused():
    with pytest.raises(ValueError, match="layout"):
        Explorer().params(1e-3, "C", 80e-6)


def test_a_machine_explorer_moves_without_compiling_and_draws_its_own_lines(count_compilations):
    from pathlib import Path

    from jaxrotor.explorer import MachineExplorer
    from jaxrotor.machine_file import load

    m = load(Path(__file__).resolve().parent.parent / "examples" / "machines" / "overhung.toml")
    ex = MachineExplorer(m, transient_seconds=0.02, record_seconds=0.12)
    clearance, width = list(ex.leaves)  # the defaults: the damper's clearance, the defect's width
    assert clearance.endswith("damper.radial_clearance") and width.endswith("defects.0.width")
    assert ex.channel == "node4_y"  # the y of the defective 6206's node
    ex.update(300.0)  # the first move compiles
    moves = [(300.0, 1e-4, 0.3e-3), (300.0, 1e-4, 2.0e-3), (240.0, 2e-4, 1.0e-3)]
    with count_compilations("_run", "_start") as compiled:
        views = [ex.update(w, **{clearance: c, width: L}) for w, c, L in moves]
    assert compiled.count == 0, compiled.seen
    for (_, c, L), view in zip(moves, views, strict=True):
        m_set = ex.machine_at(**{clearance: c, width: L})
        assert float(jaxrotor_get(m_set, width)) == L
        y = np.asarray(view.result.channels[ex.channel])
        _, a = analysis.amplitude_spectrum(y, ex.sample_rate)
        np.testing.assert_array_equal(view.amps, np.asarray(a))
        assert len(view.result.time) == 1200  # the same record at every speed
    # the lines are named from the 6206's inner-race family (2f_i - f: not a 6205's), and a
    # wider defect raises them
    labels = {pk.label for pk in views[1].peaks}
    assert "2f_i-f" in labels
    assert ex.reference is not None
    f_line = analysis.line_frequency("2f_i-f", ex.reference.bearing, 300.0)
    assert ex.reference.bearing.pitch_diameter == pytest.approx(0.046)  # (30 + 62) / 2 mm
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
        ex.machine_at(**{"supports.0.bearing.n_balls": 9})
    pytest.importorskip("ipywidgets")
    assert ex.widget() is not None


def jaxrotor_get(machine, path):
    from jaxrotor.params import get

    return get(machine, path)
