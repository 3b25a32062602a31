"""An interactive explorer: sliders for the speed, the defect width, the damper layout and its
clearance that re-simulate the system and redraw the spectrum and the orbit.

:class:`Explorer` does the work and needs nothing interactive: :meth:`Explorer.update` simulates
one setting and draws it (a test calls it directly). :meth:`Explorer.widget` adds the sliders
(ipywidgets, the ``explore`` extra: ``pip install -e ".[explore]"``), for a notebook
(``notebooks/05_explorer.ipynb``).

A move of a slider costs no compilation: the protocol's step counts do not depend on the
settings (a fixed transient in seconds; the record varies in length, which only changes how many
compiled chunks run), and every setting but the layout is a traced parameter. The first use of
each damper layout compiles it once (the layout changes the model's structure).
"""

from __future__ import annotations

import io
import time
from typing import Any, NamedTuple

import numpy as np

from . import analysis, plots
from .errors import MissingExtra, ParameterError
from .params import paper_parameters, replace
from .simulate import SimulationResult, simulate

LAYOUTS = ("none", "A", "B")


class View(NamedTuple):
    """What one setting gives: the result, its spectrum [Hz, m], labelled peaks and the time
    the move took [s] (simulation and drawing)."""

    result: SimulationResult
    freqs: np.ndarray
    amps: np.ndarray
    peaks: list
    seconds: float


class Explorer:
    """Re-simulates the paper's system for a setting and draws the spectrum of ``channel``
    (with the lines n f_i ± m f labelled) and the disk's orbit on one figure.

    ``transient_seconds`` [s] from the static equilibrium, records of whole shaft periods of at
    least ``min_record`` [s] on which f_i falls near a bin.
    """

    def __init__(
        self, *, transient_seconds: float = 0.1, min_record: float = 0.3, channel: str = "disk_y"
    ):
        self.transient_seconds, self.min_record, self.channel = (
            transient_seconds,
            min_record,
            channel,
        )
        self.figure, (self.spectrum_ax, self.orbit_ax) = plots.new_figure(1, 2, figsize=(12, 4.5))

    def params(self, width: float, layout: str, clearance: float):
        """The paper's parameters with this defect width [m], damper layout and clearance [m]."""
        if layout not in LAYOUTS:
            raise ParameterError(f"layout = {layout!r}; allowed: {LAYOUTS}")
        p = paper_parameters(sfd_location=layout)
        p = replace(p, "defect.width", float(width))
        return replace(p, "damper.radial_clearance", float(clearance))

    def update(
        self,
        speed: float = 100.0,
        width: float = 1e-3,
        layout: str = "none",
        clearance: float = 80e-6,
    ) -> View:
        """Simulate speed [rad/s], defect width [m], layout and damper clearance [m]; redraw."""
        start = time.perf_counter()
        p = self.params(width, layout, clearance)
        record, _ = analysis.bin_aligned_record(speed, p.bearing, self.min_record)
        res = simulate(p, speed, transient_seconds=self.transient_seconds, record_seconds=record)
        freqs, amps = analysis.amplitude_spectrum(res.channels[self.channel], res.sample_rate)
        freqs, amps = np.asarray(freqs), np.asarray(amps)
        peaks = analysis.label_peaks(freqs, amps, p.bearing, speed, count=8)
        self._draw(res, freqs, amps, peaks, speed, width, layout, clearance)
        return View(res, freqs, amps, peaks, time.perf_counter() - start)

    def _draw(self, res, freqs, amps, peaks, speed, width, layout, clearance) -> None:
        fr = analysis.fault_frequencies(res.params.bearing, speed)
        self.spectrum_ax.clear()
        self.orbit_ax.clear()
        damper = f", c_s = {clearance * 1e6:.0f} µm" if layout != "none" else ""
        plots.plot_spectrum(
            freqs,
            amps,
            peaks,
            ax=self.spectrum_ax,
            f_max=14 * fr["f_i"],
            log=True,
            title=f"{self.channel}: {speed:g} rad/s, L = {width * 1e3:.2f} mm, "
            f"SFD {layout}{damper}",
        )
        self.spectrum_ax.set_ylim(max(float(amps.max()) * 1e-4, 1e-15), None)  # four decades
        plots.plot_orbit(
            res.channels["disk_x"], res.channels["disk_y"], ax=self.orbit_ax, title="disk orbit"
        )
        self.figure.tight_layout()

    def png(self, dpi: int = 90) -> bytes:
        """The current figure as PNG bytes (``IPython.display.Image(explorer.png())`` shows it
        without pyplot)."""
        buffer = io.BytesIO()
        self.figure.savefig(buffer, format="png", dpi=dpi)
        return buffer.getvalue()

    def widget(self) -> Any:
        """Sliders and the figure, for a notebook (needs ipywidgets: the ``explore`` extra)."""
        try:
            import ipywidgets as w
        except ImportError as err:  # pragma: no cover - depends on the environment
            raise MissingExtra(
                'the explorer\'s sliders need ipywidgets: pip install -e ".[explore]"'
            ) from err
        from IPython.display import Image, display

        controls = {
            "speed": w.FloatSlider(
                100.0, min=30.0, max=300.0, step=5.0, description="speed [rad/s]"
            ),
            "width": w.FloatSlider(
                1e-3,
                min=0.0,
                max=2.5e-3,
                step=0.1e-3,
                readout_format=".1e",
                description="defect width [m]",
            ),
            "layout": w.ToggleButtons(options=list(LAYOUTS), value="none", description="SFD"),
            "clearance": w.FloatSlider(
                80e-6,
                min=40e-6,
                max=250e-6,
                step=5e-6,
                readout_format=".0e",
                description="SFD clearance [m]",
            ),
        }
        output, status = w.Output(), w.Label()

        def redraw(**settings):
            view = self.update(**settings)
            output.clear_output(wait=True)
            with output:
                display(Image(self.png()))
            status.value = f"simulated and drawn in {view.seconds:.2f} s"

        w.interactive_output(redraw, controls)
        return w.VBox(
            [
                w.HBox(list(controls.values())[:2]),
                w.HBox(list(controls.values())[2:]),
                status,
                output,
            ]
        )
