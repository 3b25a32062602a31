"""An interactive explorer: sliders for the speed, the layout and any leaves of a machine (by
default the paper's rig: its defect width, its damper layout and clearance) that re-simulate
it and redraw the spectrum and the orbit.

:class:`Explorer` does the work and needs nothing interactive: :meth:`Explorer.update` simulates
one setting and draws it (a test calls it directly). :meth:`Explorer.widget` adds the sliders
(ipywidgets, the ``explore`` extra: ``pip install -e ".[explore]"``), for a notebook
(``notebooks/05_explorer.ipynb``).

A move of a slider costs no compilation: the protocol is fixed (a transient and a record in
seconds, whatever the speed) and every setting but the layout is a traced parameter. The first
use of each layout compiles it once (the layout changes the model's structure).
"""

from __future__ import annotations

import io
import time
from typing import Any, NamedTuple

import numpy as np

from jaxrotor import plots
from jaxrotor.errors import MissingExtra, ParameterError
from jaxrotor.lines import analysis, lattice
from jaxrotor.model import machines
from jaxrotor.model.params import get, leaf_paths, replace
from jaxrotor.runs.simulate import Protocol, simulate


class View(NamedTuple):
    """What one setting gives: the result (a :class:`jaxrotor.SimulationResult`), its spectrum
    [Hz, m], labelled peaks and the time the move took [s] (simulation and drawing)."""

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


PAPER_LAYOUTS = ("none", "A", "B")


class Explorer(_Figure):
    """Re-simulates a machine at a speed with some of its leaves set, and draws the spectrum of
    ``channel`` (default the y of the node of its defective bearing, else of its first
    unbalanced disk) with the reference bearing's lines labelled at their exact frequencies
    (:func:`jaxrotor.lines.lattice.line_peaks`), and that node's orbit.

    ``system``: a :class:`jaxrotor.Machine` (or the paper's parameters), or several as
    ``{layout: system}`` to switch between (default: the paper's rig with its damper under
    none, A or B, :func:`jaxrotor.model.machines.paper`). ``leaves`` {path: (low, high)} are the
    sliders' leaves (default: the first damper's clearance and the first defect's width, where
    a layout has them); a leaf a layout lacks is left out there. Every run has
    ``transient_seconds`` [s] from the static equilibrium and ``record_seconds`` [s] of record
    at ``sample_rate`` [Hz], whatever the speed: a move compiles nothing (the lines are fitted
    at their exact frequencies, so the record needs no bin alignment); each layout compiles
    once, on its first use."""

    def __init__(
        self,
        system=None,
        leaves: dict | None = None,
        *,
        transient_seconds: float = 0.1,
        record_seconds: float = 0.3,
        sample_rate: float = 10_000.0,
        dt: float = 1e-5,
        channel: str | None = None,
        speeds: tuple[float, float] = (30.0, 600.0),
    ):
        from jaxrotor.model import machine as mc

        if system is None:
            system = {loc: machines.paper(sfd_location=loc) for loc in PAPER_LAYOUTS}
        systems = dict(system) if isinstance(system, dict) else {"machine": system}
        self.layouts = {name: machines.as_machine(s) for name, s in systems.items()}
        self.speeds = speeds
        self._paths = {name: set(leaf_paths(m)) for name, m in self.layouts.items()}
        if leaves is None:
            leaves = {}
            for m in self.layouts.values():
                for path, box in _default_leaves(m).items():
                    leaves.setdefault(path, box)
        self.leaves = dict(leaves)
        for path, box in self.leaves.items():
            if not any(path in paths for paths in self._paths.values()):
                get(next(iter(self.layouts.values())), path)  # names the nearest paths
            if len(box) != 2 or not 0 < box[0] < box[1]:
                raise ParameterError(
                    f"leaves[{path!r}] = {box!r}; allowed: (low, high), 0 < low < high"
                )
        short = [p.split(".")[-1] for p in self.leaves]
        self.names = {n: p for n, p in zip(short, self.leaves, strict=True) if short.count(n) == 1}
        self.every = round(1.0 / (sample_rate * dt))
        if abs(self.every * dt * sample_rate - 1.0) > 1e-9:
            raise ParameterError(
                f"sample_rate = {sample_rate:g} Hz; allowed: 1/(dt n), n an integer"
            )
        self.dt, self.sample_rate = dt, sample_rate
        self.transient_steps = round(transient_seconds * sample_rate) * self.every
        self.n_samples = round(record_seconds * sample_rate)
        first = next(iter(self.layouts.values()))
        self.channel = channel or _default_channel(first)
        for name, m in self.layouts.items():
            names = mc.coordinate_names(m)
            if self.channel not in names:
                raise ParameterError(
                    f"channel = {self.channel!r} (layout {name}); allowed: {', '.join(names)}"
                )
        self._new_figure()

    @property
    def machine(self):
        """The first layout's machine."""
        return next(iter(self.layouts.values()))

    def _layout(self, layout: str | None) -> str:
        if layout is None:
            return next(iter(self.layouts))
        if layout not in self.layouts:
            raise ParameterError(f"layout = {layout!r}; allowed: {', '.join(self.layouts)}")
        return layout

    def machine_at(self, layout: str | None = None, **values):
        """The ``layout``'s machine (default the first) with the leaves ``values`` set ({path or
        its last part: value}, SI units); a leaf the layout lacks is left out."""
        layout = self._layout(layout)
        m = self.layouts[layout]
        for key, value in values.items():
            path = self.names.get(key, key)
            if path not in self.leaves:
                raise ParameterError(
                    f"{key!r}: not one of the explorer's leaves {list(self.leaves)} (or their "
                    f"last parts {list(self.names)})"
                )
            if path in self._paths[layout]:
                m = replace(m, path, float(value))
        return m

    def update(self, speed: float = 100.0, layout: str | None = None, **values) -> View:
        """Simulate ``speed`` [rad/s] of ``layout`` with the leaves ``values`` ({path or its
        last part: value}); redraw."""
        from jaxrotor.model import machine as mc

        start = time.perf_counter()
        layout = self._layout(layout)
        m = self.machine_at(layout, **values)
        protocol = Protocol(
            self.dt, self.transient_steps, self.every, self.n_samples, "equilibrium"
        )
        run = simulate(m, float(speed), protocol=protocol)
        x = np.asarray(run.channels[self.channel])
        freqs, amps = analysis.amplitude_spectrum(x, self.sample_rate)
        freqs, amps = np.asarray(freqs), np.asarray(amps)
        reference, kinds = mc.reference_bearing(m)
        peaks = []
        if reference is not None:
            peaks = lattice.line_peaks(
                x, np.asarray(run.absolute_time), self.sample_rate, reference.bearing, speed,
                count=8, kinds=kinds,
            )  # fmt: skip
        shown = {p: get(m, p) for p in self.leaves if p in self._paths[layout]}
        self._draw(run, reference, kinds, freqs, amps, peaks, float(speed), layout, shown)
        return View(run, freqs, amps, peaks, time.perf_counter() - start)

    def _draw(self, run, reference, kinds, freqs, amps, peaks, speed, layout, shown) -> None:
        self.spectrum_ax.clear()
        self.orbit_ax.clear()
        f_max = None
        if reference is not None:
            base = plots.fault_base_frequency(reference.bearing, speed, kinds)
            f_max = min(14 * base, 0.45 * self.sample_rate)
        settings = [f"{p.split('.')[-1]} = {float(v):.3g}" for p, v in shown.items()]
        if len(self.layouts) > 1:
            settings.insert(0, f"layout {layout}")
        plots.plot_spectrum(
            freqs,
            amps,
            peaks,
            ax=self.spectrum_ax,
            f_max=f_max,
            log=True,
            title=f"{self.channel}: {speed:g} rad/s" + "".join(f", {x}" for x in settings),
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
        """A speed slider, the layouts' buttons (several layouts), one log slider per leaf and
        the figure, for a notebook (needs ipywidgets: the ``explore`` extra)."""
        w = _ipywidgets()
        lo, hi = self.speeds
        controls: dict[str, Any] = {
            "speed": w.FloatSlider(
                min(max(100.0, lo), hi), min=lo, max=hi, step=(hi - lo) / 100,
                description="speed [rad/s]",
            )
        }  # fmt: skip
        if len(self.layouts) > 1:
            controls["layout"] = w.ToggleButtons(options=list(self.layouts), description="layout")
        for path, (low, high) in self.leaves.items():
            owner = next(m for n, m in self.layouts.items() if path in self._paths[n])
            value = min(max(float(get(owner, path)), low), high)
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
    from jaxrotor.model import machine as mc

    names = mc.coordinate_names(machine)
    lay = mc.layout(machine)
    reference, _ = mc.reference_bearing(machine)
    if reference is not None and reference.defect_kinds():
        return names[int(lay.translation(reference.inner_node())[1])]
    for d in (*machine.disks, *machine.masses):
        if float(d.unbalance) > 0:
            return names[int(lay.translation(d.node)[1])]
    return names[1]
