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
