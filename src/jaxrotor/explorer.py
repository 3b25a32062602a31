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
from .simulate import Protocol, simulate

LAYOUTS = ("none", "A", "B")


class View(NamedTuple):
    """What one setting gives: the result (a :class:`jaxrotor.SimulationResult`, or a
    :class:`jaxrotor.SimulationResult` of :class:`MachineExplorer`), its spectrum [Hz, m],
    labelled peaks and the time the move took [s] (simulation and drawing)."""

    result: Any
    freqs: np.ndarray
    amps: np.ndarray
    peaks: list
    seconds: float


class _Figure:
    """The figure of an explorer: the spectrum on the left, an orbit on the right."""

    def _new_figure(self) -> None:
        self.figure, (self.spectrum_ax, self.orbit_ax) = plots.new_figure(1, 2, figsize=(12, 4.5))

    def png(self, dpi: int = 90) -> bytes:
        """The current figure as PNG bytes (``IPython.display.Image(explorer.png())`` shows it
        without pyplot)."""
        buffer = io.BytesIO()
        self.figure.savefig(buffer, format="png", dpi=dpi)
        return buffer.getvalue()

    def _widget(self, update, controls: dict, rows) -> Any:
        """``controls`` {keyword of ``update``: ipywidget} laid out in ``rows`` (lists of keys),
        a status line and the figure, redrawn (``update(**settings)``) on every move."""
        w = _ipywidgets()
        from IPython.display import Image, display

        output, status = w.Output(), w.Label()

        def redraw(**settings):
            view = update(**settings)
            output.clear_output(wait=True)
            with output:
                display(Image(self.png()))
            status.value = f"simulated and drawn in {view.seconds:.2f} s"

        w.interactive_output(redraw, controls)
        boxes = [w.HBox([controls[k] for k in row]) for row in rows]
        return w.VBox([*boxes, status, output])


def _ipywidgets():
    try:
        import ipywidgets
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise MissingExtra(
            'the explorer\'s sliders need ipywidgets: pip install -e ".[explore]"'
        ) from err
    return ipywidgets


class Explorer(_Figure):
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
        self._new_figure()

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

    def widget(self) -> Any:
        """Sliders and the figure, for a notebook (needs ipywidgets: the ``explore`` extra)."""
        w = _ipywidgets()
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
        return self._widget(self.update, controls, [["speed", "width"], ["layout", "clearance"]])


class MachineExplorer(_Figure):
    """Re-simulates a :class:`jaxrotor.Machine` at a speed with some of its leaves set, and
    draws the spectrum of ``channel`` (default the y of the node of its defective bearing, else
    of its first unbalanced disk) with the reference bearing's lines labelled at their exact
    frequencies (:func:`jaxrotor.analysis.line_peaks`), and that node's orbit.

    ``leaves`` {path: (low, high)} are the sliders' leaves (default: the first damper's
    clearance and the first defect's width, where the machine has them). Every run has
    ``transient_seconds`` [s] from the static equilibrium and ``record_seconds`` [s] of record
    at ``sample_rate`` [Hz], whatever the speed: a move compiles nothing (the lines are fitted
    at their exact frequencies, so the record needs no bin alignment)."""

    def __init__(
        self,
        machine,
        leaves: dict | None = None,
        *,
        transient_seconds: float = 0.1,
        record_seconds: float = 0.3,
        sample_rate: float = 10_000.0,
        dt: float = 1e-5,
        channel: str | None = None,
        speeds: tuple[float, float] = (30.0, 600.0),
    ):
        from . import machine as mc
        from .params import get

        self.machine, self.speeds = machine, speeds
        self.leaves = _default_leaves(machine) if leaves is None else dict(leaves)
        for path, box in self.leaves.items():
            get(machine, path)  # a path the machine does not have is a ParameterError
            if len(box) != 2 or not 0 < box[0] < box[1]:
                raise ParameterError(
                    f"leaves[{path!r}] = {box!r}; allowed: (low, high), 0 < low < high"
                )
        self.every = round(1.0 / (sample_rate * dt))
        if abs(self.every * dt * sample_rate - 1.0) > 1e-9:
            raise ParameterError(
                f"sample_rate = {sample_rate:g} Hz; allowed: 1/(dt n), n an integer"
            )
        self.dt, self.sample_rate = dt, sample_rate
        self.transient_steps = round(transient_seconds * sample_rate) * self.every
        self.n_samples = round(record_seconds * sample_rate)
        names = mc.coordinate_names(machine)
        self.channel = channel or _default_channel(machine)
        if self.channel not in names:
            raise ParameterError(f"channel = {self.channel!r}; allowed: {', '.join(names)}")
        self.reference, self.kinds = mc.reference_bearing(machine)
        self._new_figure()

    def machine_at(self, **values):
        """The machine with the leaves ``values`` ({path: value}, SI units) set."""
        from .params import replace as set_leaf

        m = self.machine
        for path, value in values.items():
            if path not in self.leaves:
                raise ParameterError(
                    f"{path!r}: not one of the explorer's leaves {list(self.leaves)}"
                )
            m = set_leaf(m, path, float(value))
        return m

    def update(self, speed: float = 100.0, **values) -> View:
        """Simulate ``speed`` [rad/s] with the leaves ``values`` ({path: value}); redraw."""
        from . import machine as mc

        start = time.perf_counter()
        m = self.machine_at(**values)
        protocol = Protocol(
            self.dt, self.transient_steps, self.every, self.n_samples, "equilibrium"
        )
        run = simulate(m, float(speed), protocol=protocol)
        names = mc.coordinate_names(m)
        x = np.asarray(run.channels[self.channel])
        freqs, amps = analysis.amplitude_spectrum(x, self.sample_rate)
        freqs, amps = np.asarray(freqs), np.asarray(amps)
        peaks = []
        if self.reference is not None:
            peaks = analysis.line_peaks(
                x, np.asarray(run.absolute_time), self.sample_rate, self.reference.bearing, speed,
                count=8,
                kinds=self.kinds,
            )  # fmt: skip
        self._draw(run, names, freqs, amps, peaks, float(speed), values)
        return View(run, freqs, amps, peaks, time.perf_counter() - start)

    def _draw(self, run, names, freqs, amps, peaks, speed, values) -> None:
        self.spectrum_ax.clear()
        self.orbit_ax.clear()
        f_max = None
        if self.reference is not None:
            base = plots.fault_base_frequency(self.reference.bearing, speed, self.kinds)
            f_max = min(14 * base, 0.45 * self.sample_rate)
        settings = ", ".join(f"{p.split('.')[-1]} = {v:.3g}" for p, v in values.items())
        plots.plot_spectrum(
            freqs,
            amps,
            peaks,
            ax=self.spectrum_ax,
            f_max=f_max,
            log=True,
            title=f"{self.channel}: {speed:g} rad/s" + (f", {settings}" if settings else ""),
        )
        self.spectrum_ax.set_ylim(max(float(amps.max()) * 1e-4, 1e-15), None)  # four decades
        node = self.channel.rsplit("_", 1)[0]
        plots.plot_orbit(
            np.asarray(run.channels[f"{node}_x"]),
            np.asarray(run.channels[f"{node}_y"]),
            ax=self.orbit_ax,
            title=f"orbit of {node}",
        )
        self.figure.tight_layout()

    def widget(self) -> Any:
        """A speed slider and one log slider per leaf, and the figure, for a notebook (needs
        ipywidgets: the ``explore`` extra)."""
        from .params import get

        w = _ipywidgets()
        lo, hi = self.speeds
        controls: dict[str, Any] = {
            "speed": w.FloatSlider(
                min(max(100.0, lo), hi), min=lo, max=hi, step=(hi - lo) / 100,
                description="speed [rad/s]",
            )
        }  # fmt: skip
        for path, (low, high) in self.leaves.items():
            value = min(max(float(get(self.machine, path)), low), high)
            controls[path] = w.FloatLogSlider(
                value, base=10, min=np.log10(low), max=np.log10(high), step=0.02,
                readout_format=".3g", description=path.split(".")[-1],
            )  # fmt: skip
        keys = list(controls)
        return self._widget(
            self.update, controls, [keys[i : i + 2] for i in range(0, len(keys), 2)]
        )


def _default_leaves(machine) -> dict:
    """The first damper's clearance (a half to twice its value) and the first defect's width
    (0.1 to 2.5 mm), where the machine has them."""
    out = {}
    for i, s in enumerate(machine.supports):
        if s.has_film:
            c = float(s.damper.radial_clearance)
            out[f"supports.{i}.damper.radial_clearance"] = (0.5 * c, 2.0 * c)
            break
    for i, s in enumerate(machine.supports):
        if s.defect_kinds():
            out[f"supports.{i}.defects.0.width"] = (0.1e-3, 2.5e-3)
            break
    return out


def _default_channel(machine) -> str:
    """The y of the defective bearing's node, else of the first unbalanced disk or mass, else
    the first y."""
    from . import machine as mc

    names = mc.coordinate_names(machine)
    lay = mc.layout(machine)
    reference, _ = mc.reference_bearing(machine)
    if reference is not None and reference.defects:
        return names[int(lay.translation(reference.node)[1])]
    for d in (*machine.disks, *machine.masses):
        if float(d.unbalance) > 0:
            return names[int(lay.translation(d.node)[1])]
    return names[1]
