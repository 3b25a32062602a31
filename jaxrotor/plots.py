"""Matplotlib figures. Each function draws on ``ax`` and returns it, with units on every axis;
matplotlib is imported lazily and no global style is set.

The library's own figures (the study, the ``jaxrotor`` command) are
:class:`matplotlib.figure.Figure` objects made by :func:`new_figure`, which need no pyplot and no
backend; ``ax=None`` makes a pyplot figure instead, for interactive use (a notebook shows it
inline).
"""

from __future__ import annotations

import numpy as np

from jaxrotor.errors import ParameterError
from jaxrotor.lines import analysis


def new_figure(
    nrows: int = 1, ncols: int = 1, *, figsize=(8, 4.5), projection=None, squeeze: bool = True
):
    """``(figure, axes)``: a :class:`matplotlib.figure.Figure` (no pyplot state) and its axes
    (one Axes, or an array of them unless ``squeeze`` and a single panel)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    subplot_kw = None if projection is None else {"projection": projection}
    return fig, fig.subplots(nrows, ncols, squeeze=squeeze, subplot_kw=subplot_kw)


def _axes(ax, projection=None):
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(8, 4.5) if projection is None else (9, 6))
    return fig.add_subplot(111, projection=projection)


def fault_cursors(bearing, speed, orders: int = 4, sidebands: int = 2, kinds=("inner",)) -> dict:
    """{label: frequency [Hz]}: the fault lines of the defect ``kinds`` for
    :func:`plot_spectrum`'s ``cursors``: n f_i +- m f (inner race), k Nf_cage +- m f (outer
    race), 2b f_b +- c f_cage (a ball's pit, twice per spin), n, k, b = 1..``orders``,
    m, c = 0..``sidebands``."""
    from jaxrotor.model import defects

    out = {}
    for n in range(1, orders + 1):
        for m in range(-sidebands, sidebands + 1):
            for kind in kinds:
                line = analysis.Line(*defects.kind(kind).cursor(n, m))
                out[line.label] = float(line.frequency(bearing, speed))
    return out


def fault_base_frequency(bearing, speed, kinds=("inner",)) -> float:
    """[Hz] of the lowest fault line of the defect ``kinds`` (f_i, Nf_cage, 2 f_b): the scale of
    a spectrum's axis and band."""
    from jaxrotor.model import defects

    return max(
        float(analysis.Line(*defects.kind(k).strike_line).frequency(bearing, speed)) for k in kinds
    )


def _place_labels(ax, peaks, f_max, log):
    """Number the labelled peaks (1 = largest) at their markers and list them beside the axes:
    number, label, frequency [Hz], amplitude [m] and its one-sigma uncertainty where it has one
    (as a share of the amplitude). Numbers do not collide where labels would."""
    shown = [p for p in peaks if p.label and not (f_max and p.frequency > f_max)]
    shown.sort(key=lambda pk: -pk.amplitude)
    rows = []
    for k, p in enumerate(shown, 1):
        ax.annotate(
            str(k),
            (p.frequency, p.amplitude),
            textcoords="offset points",
            xytext=(0, 5),
            ha="center",
            fontsize=6,
        )
        error = getattr(p, "uncertainty", None)
        share = f" ±{100 * error / p.amplitude:.2g}%" if error and p.amplitude > 0 else ""
        rows.append(
            f"{k:>2} {p.label:<10} {analysis.parse_line(p.label).field_label:<11} "
            f"{p.frequency:7.2f} {p.amplitude:.3g}{share}"
        )
    if rows:
        ax.text(
            1.01,
            1.0,
            "\n".join(["peaks at the line frequency: Hz, m, ±1σ", *rows]),
            transform=ax.transAxes,
            va="top",
            ha="left",
            fontsize=6.5,
            family="monospace",
        )


def label_line(ax, frequency: float, label: str, color="C3") -> None:
    """The line ``label`` (the paper's name and the field's) written vertically inside the top of
    the axes at ``frequency`` [Hz]: neighbouring lines' labels do not run together."""
    ax.text(
        frequency,
        0.985,
        f" {analysis.both_labels(label)}",
        transform=ax.get_xaxis_transform(),
        fontsize=6.5,
        color=color,
        ha="right",
        va="top",
        rotation=90,
    )


def plot_spectrum(
    freqs,
    amps,
    peaks=None,
    *,
    ax=None,
    f_max=None,
    shaft_hz=None,
    title=None,
    log=False,
    cursors=None,
    reference=None,
    band=None,
    channel=None,
):
    """Amplitude spectrum [m] vs frequency [Hz], peaks marked and labelled (n f_i ± m f ...).

    ``log``: a logarithmic amplitude axis; ``cursors`` {label: Hz}: dashed lines at n f_i (and
    dotted at their sidebands, labels with + or -), e.g. :func:`fault_cursors`; ``reference``
    ``(freqs, amps, label)``: a spectrum drawn beneath in grey (e.g. the healthy bearing);
    ``band`` (low, high) [Hz]: shaded, where the fault lines are; ``channel``: named on the
    amplitude axis."""
    ax = _axes(ax)
    freqs, amps = np.asarray(freqs), np.asarray(amps)
    top = f_max or freqs[-1]
    sel = freqs <= top
    if band is not None:
        ax.axvspan(*band, color="C1", alpha=0.08, lw=0)
    if reference is not None:
        rf, ra, rlabel = reference
        rf, ra = np.asarray(rf), np.asarray(ra)
        rsel = rf <= top
        ax.plot(rf[rsel], ra[rsel], lw=0.8, color="0.6", label=rlabel)
    ax.plot(freqs[sel], amps[sel], lw=0.8, color="C0", label="this run" if reference else None)
    for label, f in (cursors or {}).items():
        if f <= top:
            side = "+" in label or "-" in label
            ax.axvline(f, color="C3", lw=0.5, ls=":" if side else "--", alpha=0.5 if side else 0.8)
            if not side:
                label_line(ax, f, label)
    for p in peaks or []:
        if f_max and p.frequency > f_max:
            continue
        ax.plot([p.frequency], [p.amplitude], "v", color="C3" if p.label else "0.5", ms=4)
    _place_labels(ax, peaks or [], f_max, log)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"{channel} amplitude [m]" if channel else "amplitude [m]")
    if log:
        ax.set_yscale("log")
        positive = amps[sel][amps[sel] > 0]
        if positive.size:
            ax.set_ylim(max(positive.min(), positive.max() * 1e-5), positive.max() * 3)
    if shaft_hz and not cursors:
        sec = ax.secondary_xaxis("top", functions=(lambda f: f / shaft_hz, lambda r: r * shaft_hz))
        sec.set_xlabel("frequency / shaft frequency f [-]")
    if reference is not None:
        ax.legend(fontsize=7, loc="upper right")
    if title:
        ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    return ax


def plot_waterfall(
    wf: analysis.Waterfall,
    *,
    ax=None,
    parameter_label="speed [rad/s]",
    parameter_scale=1.0,
    orders=False,
    f_max=None,
    title=None,
    log=True,
    decades=4,
    order_lines=None,
):
    """3-D waterfall: one spectrum per speed or width (like the paper's Figs. 7, 10, 11).

    ``orders=True`` plots frequency in multiples of the shaft frequency f. ``log`` (the
    default): the amplitude axis is log10 of the amplitude [m] over ``decades`` below the
    largest, so that the fault lines beside 1x show; the spectra are coloured by the parameter
    (light for the largest). ``order_lines`` {label: order}: dashed guides on the floor (with
    ``orders``), e.g. :func:`bearing_orders`."""
    import matplotlib
    from matplotlib.colors import Normalize

    ax = _axes(ax, projection="3d")
    top = float(np.max(wf.amplitude)) if np.size(wf.amplitude) else 1.0
    floor = np.log10(top) - decades if log else 0.0
    norm = Normalize(float(np.min(wf.parameter)), float(np.max(wf.parameter)) or 1.0)
    cmap = matplotlib.colormaps["viridis"]
    x_top = 0.0
    for k, par in enumerate(wf.parameter):
        x = wf.freqs / wf.shaft_hz[k] if orders else wf.freqs
        sel = x <= (f_max if f_max else x[-1])
        z = wf.amplitude[k][sel]
        z = np.maximum(np.log10(np.maximum(z, 1e-300)), floor) if log else z
        ax.plot(x[sel], np.full(sel.sum(), par * parameter_scale), z, lw=0.7, color=cmap(norm(par)))
        x_top = max(x_top, float(x[sel][-1]) if sel.any() else 0.0)
    lo, hi = (float(v) * parameter_scale for v in (np.min(wf.parameter), np.max(wf.parameter)))
    for i, (label, order) in enumerate((order_lines or {}).items() if orders else ()):
        if order <= x_top:
            ax.plot(
                [order, order],
                [lo, hi],
                [floor, floor],
                ls="--",
                lw=0.8,
                color=f"C{i % 10}",
                label=f"{label} (order {order:.3g})",
            )
    ax.set_xlabel("frequency / f [-]" if orders else "frequency [Hz]")
    ax.set_ylabel(parameter_label)
    zlabel = "log10 amplitude [m]" if log else "amplitude [m]"
    ax.set_zlabel(zlabel)  # pyright: ignore[reportAttributeAccessIssue]  (a 3-D Axes)
    if log:
        ax.set_zlim(floor, np.log10(top) + 0.2)  # pyright: ignore[reportAttributeAccessIssue]
    ax.set_box_aspect((2.2, 1.3, 0.9), zoom=1.15)  # pyright: ignore[reportCallIssue]
    if order_lines and orders:
        ax.legend(fontsize=7, loc="upper left")
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def plot_time_frequency(
    tf: analysis.TimeFrequency,
    *,
    ax=None,
    f_max=None,
    shaft_hz=None,
    title=None,
    vmax=None,
    log=False,
):
    """Time–frequency map (like Figs. 16–19): amplitude [m] colour over time [s] and frequency.

    ``vmax`` [m]: the top of the colour scale (pass the same to panels that are compared);
    ``log``: a logarithmic colour scale over 4 decades below it."""
    from matplotlib.colors import LogNorm, Normalize

    ax = _axes(ax)
    sel = tf.freqs <= (f_max or tf.freqs[-1])
    y = tf.freqs[sel] / shaft_hz if shaft_hz else tf.freqs[sel]
    z = tf.amplitude[:, sel].T
    top = float(vmax if vmax is not None else np.max(z))
    norm = LogNorm(vmin=top * 1e-4, vmax=top) if log else Normalize(vmin=0.0, vmax=top)
    shown = np.maximum(z, top * 1e-4) if log else z
    mesh = ax.pcolormesh(tf.times, y, shown, shading="auto", cmap="viridis", norm=norm)
    ax.figure.colorbar(mesh, ax=ax, label="amplitude [m]")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("frequency / f [-]" if shaft_hz else "frequency [Hz]")
    ax.set_title(
        (title + "\n" if title else "")
        + f"resolution {tf.frequency_resolution:.2f} Hz x {tf.time_step * 1e3:.1f} ms",
        fontsize=9,
    )
    return ax


def _log_order_map(ax, orders, parameter, amplitude, label, decades, order_lines, max_order):
    """pcolormesh of ``amplitude`` (parameter, order) on a log colour scale ``decades`` deep, a
    colour bar, and dashed white lines at ``order_lines`` {label: order} up to ``max_order``,
    labelled above the axes; returns the title's pad [points] above those labels."""
    from matplotlib.colors import LogNorm

    top = float(np.max(amplitude))
    floor = top * 10.0**-decades
    mesh = ax.pcolormesh(
        orders,
        parameter,
        np.maximum(amplitude, floor),
        shading="nearest",
        norm=LogNorm(vmin=floor, vmax=top),
        cmap="viridis",
    )
    ax.figure.colorbar(mesh, ax=ax, label=label)
    shown = sorted((o, n) for n, o in (order_lines or {}).items() if o <= max_order)
    ends: list[float] = []  # per row of labels above the axes: where its last label ends
    for order, name in shown:
        ax.axvline(order, color="w", lw=0.6, ls="--", alpha=0.7)
        half = 0.0045 * max_order * len(name)  # about half the label's width at 7 pt
        row = next((i for i, end in enumerate(ends) if order - half > end), len(ends))
        if row == len(ends):
            ends.append(0.0)
        ends[row] = order + half
        ax.text(
            order,
            1.0 + 0.045 * row,  # close lines' labels on rows of their own, not over each other
            name,
            transform=ax.get_xaxis_transform(),
            fontsize=7,
            ha="center",
            va="bottom",
        )
    return 4.0 + 11.0 * len(ends)


def plot_waterfall_map(
    wf: analysis.Waterfall,
    *,
    ax=None,
    parameter_label="speed [rad/s]",
    parameter_scale=1.0,
    max_order=30.0,
    order_lines=None,
    title=None,
):
    """Waterfall as a 2-D map: amplitude [m] (log colour, 4 decades) over order (frequency / f)
    and the swept parameter, with dashed lines at ``order_lines`` {label: order} (constant orders:
    every bearing frequency scales with the speed)."""
    ax = _axes(ax)
    par = np.asarray(wf.parameter) * parameter_scale
    order = np.asarray(wf.freqs)[None, :] / np.asarray(wf.shaft_hz)[:, None]
    amp = np.asarray(wf.amplitude)
    grid = np.linspace(0.0, max_order, 1200)
    rows = np.stack([np.interp(grid, order[k], amp[k]) for k in range(len(par))])
    pad = _log_order_map(ax, grid, par, rows, "amplitude [m]", 4, order_lines, max_order)
    ax.set_xlabel("order: frequency / shaft frequency f [-]")
    ax.set_ylabel(parameter_label)
    if title:
        ax.set_title(title, fontsize=9, pad=max(pad, 14.0))
    return ax


def bearing_orders(bearing, harmonics: int = 3) -> dict:
    """{label: order}: 1x, N f_cage / f and n f_i / f (constant at every speed)."""
    fr = analysis.fault_frequencies(bearing, 1.0)
    out = {"1x": 1.0, "Nf_cage (BPFO)": fr["Nf_cage"] / fr["f"]}
    out.update(
        {
            analysis.both_labels(analysis.line_label(n)): n * fr["f_i"] / fr["f"]
            for n in range(1, harmonics + 1)
        }
    )
    return out


def plot_orbit(x, y, *, ax=None, section=None, title=None, scale=1e6):
    """Orbit y vs x in µm, with optional Poincaré points ``section = (xs, ys)`` [m]."""
    ax = _axes(ax)
    ax.plot(np.asarray(x) * scale, np.asarray(y) * scale, lw=0.5)
    if section is not None:
        ax.plot(
            np.asarray(section[0]) * scale,
            np.asarray(section[1]) * scale,
            ".",
            color="C3",
            ms=3,
            label="once per revolution",
        )
        ax.legend(fontsize=8)
    unit = "µm" if scale == 1e6 else "m"
    ax.set_xlabel(f"x [{unit}]")
    ax.set_ylabel(f"y [{unit}]")
    ax.set_aspect("equal", adjustable="datalim")
    if title:
        ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    return ax


def plot_convergence(history: list[dict], wrt, *, ax=None):
    """Design convergence: J/J0 and each parameter relative to its start, per iteration
    (``history``: the records of :func:`jaxrotor.design`)."""
    ax = _axes(ax)
    it = [r["iteration"] for r in history]
    ax.plot(it, [r["relative_objective"] for r in history], "o-", label="J / J0")
    for p in wrt:
        x0 = history[0]["params"][p]
        ax.plot(
            it, [r["params"][p] / x0 for r in history], "--", label=f"{p.split('.')[-1]} / start"
        )
    ax.set_xlabel("iteration")
    ax.set_ylabel("relative value [-]")
    ax.set_yscale("log")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax


# units: (speed axis scale from rad/s, its label, frequency axis scale from Hz, its label)
CAMPBELL_UNITS = {
    "hz": (1 / (2 * np.pi), "shaft speed [Hz]", 1.0, "frequency [Hz]"),
    "rad/s": (1.0, "shaft speed [rad/s]", 2 * np.pi, "frequency [rad/s]"),
    "rpm": (60 / (2 * np.pi), "shaft speed [rpm]", 60.0, "frequency [cpm]"),
}


def _spaced(points, min_gap):
    """The (x, y, label) points whose y keep ``min_gap`` from the last kept (sorted by y)."""
    kept = []
    for x, y, label in sorted(points, key=lambda p: p[1]):
        if not kept or y - kept[-1][1] >= min_gap:
            kept.append((x, y, label))
    return kept


def plot_campbell(campbell, *, ax=None, title=None, label_lines=True, units="hz", f_max=None):
    """Campbell diagram of any machine (:func:`jaxrotor.linear.modal.campbell`): damped mode
    frequencies against speed in one unit family (``units``: 'hz', both axes in Hz; 'rad/s';
    or 'rpm' against cpm), each mode a colour, its whirl the line style (forward solid,
    backward dashed, planar solid and thinner, torsional dotted); the excitation lines (1x
    bold, N f_cage dashed, fault lines n f_i +- m f thin, each labelled once where it leaves
    the plot, labels that would overlap left out), the critical speeds (circled, with their
    value) and the other crossings (small crosses, above the lowest tenth of the speed range,
    where they would crowd). ``f_max`` [Hz]: the top of the plot (default: 1.15 x the highest
    mode); the legend lists the modes in range."""
    if units not in CAMPBELL_UNITS:
        raise ParameterError(f"units = {units!r}; allowed: {', '.join(CAMPBELL_UNITS)}")
    xs, xlabel, ys, ylabel = CAMPBELL_UNITS[units]
    ax = _axes(ax)
    w = np.asarray(campbell.speeds)
    x = w * xs
    top_hz = f_max or 1.15 * float(np.max(campbell.frequency_hz))
    styles = {"forward": ("-", 2.0), "backward": ("--", 1.6), "torsional": (":", 1.6)}
    for j in range(campbell.frequency_hz.shape[1]):
        hz = np.asarray(campbell.frequency_hz[:, j])
        shown = np.min(hz) <= top_hz
        middle = len(w) // 2
        label = f"mode {j + 1} ({campbell.dominant[middle][j]}, {campbell.whirl[middle][j]})"
        for i in range(len(w) - 1):
            ls, lw = styles.get(campbell.whirl[i][j], ("-", 1.4))
            ax.plot(
                x[i : i + 2], hz[i : i + 2] * ys, ls=ls, lw=lw, color=f"C{j % 10}",
                label=label if shown and i == 0 else None,
            )  # fmt: skip
    labels = []
    for label, hz in campbell.excitations.items():
        hz = np.asarray(hz)
        style = (
            {"color": "k", "lw": 1.6}
            if label == "f"
            else {"color": "0.35", "lw": 1.0, "ls": "--"}
            if "Nf_cage" in label
            else {"color": "0.6", "lw": 0.6}
        )
        ax.plot(x, hz * ys, **style)
        inside = np.nonzero(hz <= top_hz)[0]
        if label_lines and len(inside):
            i = inside[-1]
            text = "1×" if label == "f" else analysis.both_labels(label)
            labels.append((x[i], hz[i] * ys, (text, style["color"])))
    for lx, ly, (text, colour) in _spaced(labels, 0.035 * top_hz * ys):
        ax.annotate(
            text,
            (lx, ly),
            fontsize=6,
            color=colour,
            xytext=(2, 0),
            textcoords="offset points",
            va="center",
        )
    low = w[0] + 0.1 * (w[-1] - w[0])
    for c in campbell.crossings:
        if c.frequency_hz <= top_hz and c.line != "f" and c.speed >= low:
            ax.plot([c.speed * xs], [c.frequency_hz * ys], "x", ms=3.5, color="C3", alpha=0.7)
    span, last = x[-1] - x[0], None
    for k, speed in enumerate(campbell.critical_speeds):  # on 1x: the frequency is the speed's
        cx, cy = speed * xs, speed / (2 * np.pi) * ys
        if cy > top_hz * ys:
            continue
        ax.plot([cx], [cy], "o", ms=8, mfc="none", mec="C3", mew=1.5)
        crowded = last is not None and cx - last < 0.06 * span  # labels apart, one above
        ax.annotate(
            f"{cx:.4g}", (cx, cy), fontsize=7, color="C3",
            xytext=(-30, 6) if crowded and k % 2 else (5, -10), textcoords="offset points",
        )  # fmt: skip
        last = cx
    ax.set_ylim(0, top_hz * ys)
    ax.set_xlim(x[0], x[-1])
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.plot(
        [], [], "o", ms=8, mfc="none", mec="C3", mew=1.5, label="critical speed (1× meets a mode)"
    )
    ax.plot([], [], "x", ms=3.5, color="C3", label="a fault line meets a mode")
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def plot_critical_speed_map(stiffnesses, critical, operating=None, *, ax=None, title=None):
    """The undamped critical speed map (:func:`jaxrotor.linear.api684.critical_speed_map`): each
    critical speed [rad/s] against the support stiffness [N/m], log-log, with the operating
    range (MIN, MAX) [rad/s] shaded."""
    ax = _axes(ax)
    critical = np.asarray(critical)
    for j in range(critical.shape[1]):
        ax.loglog(stiffnesses, critical[:, j], "o-", label=f"critical {j + 1}")
    if operating is not None:
        ax.axhspan(*operating, color="0.85", label="operating range")
    ax.set_xlabel("support stiffness [N/m]")
    ax.set_ylabel("undamped critical speed [rad/s]")
    ax.set_title(
        f"undamped critical speed map - {title}" if title else "undamped critical speed map",
        fontsize=9,
    )
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")
    return ax


def plot_design_verification(verification: dict, signals: dict, objective, machine):
    """A figure of :func:`jaxrotor.gradients.design.verify`: for each speed, the verification runs'
    amplitude spectra of the objective's channel before (shaded) and after the design, the
    objective's lines marked at their frequencies and circled at their amplitudes, and a table
    of each line's amplitude before and after."""
    from jaxrotor.model import machine as mc

    reference, _ = mc.reference_bearing(machine)
    if reference is None:
        raise ParameterError(f"{machine.name}: no ball bearing to place the objective's lines")
    bearing = reference.bearing
    speeds = [float(w) for w in verification]
    fig, axes = new_figure(len(speeds), 1, figsize=(10, 4.6 * len(speeds)), squeeze=False)
    colours = {"before": "0.55", "after": "C0"}
    for k, row in enumerate(verification.values()):
        w, ax = speeds[k], axes[k, 0]
        freqs = {lab: float(analysis.line_frequency(lab, bearing, w)) for lab in objective.lines}
        for tag in ("before", "after"):
            x, rate = signals[(w, tag)]
            f, a = (np.asarray(v) for v in analysis.amplitude_spectrum(x, rate))
            if tag == "before":  # a shaded area beneath: the after line never hides it
                floor = float(np.max(a)) * 1e-5
                ax.fill_between(f, np.maximum(a, floor), floor, color="0.85", lw=0)
                ax.set_ylim(floor, 3 * float(np.max(a)))
            ax.semilogy(f, a, lw=0.6 if tag == "before" else 0.8, label=tag, color=colours[tag])
            if objective.quantity == "displacement":
                for lab, amp in row[tag]["line_amplitudes"].items():
                    ax.plot([freqs[lab]], [amp], "o", mfc="none", color=colours[tag], ms=6)
        for lab, freq in freqs.items():
            ax.axvline(freq, color="C3", lw=0.6, ls="--")
            label_line(ax, freq, lab)
        ax.set_xlim(0, 2.5 * max(freqs.values()))
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"{objective.channel} amplitude [m]")
        seconds = row["transient"]["seconds"]
        ax.set_title(
            f"{machine.name}, {w:g} rad/s, before and after the design ({row['verdict']}): "
            f"re-simulated after a {seconds:.3g} s transient;\ncircles: the objective's lines "
            "at their exact frequencies",
            fontsize=9,
        )
        ax.legend(fontsize=8, loc="lower left")
        unit = "m" if objective.quantity == "displacement" else "m/s2"
        table = [f"[{unit}]", f"{'line':<10} {'before':>10} {'after':>10} {'ratio':>7}"]
        for lab in objective.lines:
            b = row["before"]["line_amplitudes"][lab]
            a = row["after"]["line_amplitudes"][lab]
            table.append(f"{lab:<10} {b:10.3g} {a:10.3g} {a / b:7.3f}")
        ax.text(
            1.01, 1.0, "\n".join(table), transform=ax.transAxes, va="top", ha="left",
            fontsize=7, family="monospace",
        )  # fmt: skip
    fig.tight_layout()
    return fig


def _unwrapped_deg(phase_deg):
    """Phase [deg] without the 360-degree jumps (continuous through resonance)."""
    values = np.asarray(phase_deg, dtype=float)
    ok = np.isfinite(values)
    out = values.copy()
    out[ok] = np.degrees(np.unwrap(np.radians(values[ok])))
    return out


def phase_lag_deg(phase_deg, reference=None):
    """ROSS's phase convention: the lag [deg] of the response behind the force, positive, the
    first value in [0, 360) and continuous after it (``reference``: a lag curve whose first
    value sets the turn, so that two curves share it)."""
    lag = -_unwrapped_deg(phase_deg)
    ok = np.isfinite(lag)
    base = reference if reference is not None else (lag[ok][0] if ok.any() else 0.0)
    return lag - 360.0 * np.floor(base / 360.0)


def plot_bode(
    linear: dict,
    nonlinear: dict | None = None,
    *,
    axes=None,
    title=None,
    unit_scale=1e6,
    nonlinear_label="nonlinear simulation, 1x",
):
    """Unbalance response: amplitude [µm] (log) and phase [deg] against speed [rad/s]: the linear
    model (line) and, if given, the 1x component of nonlinear simulations (markers). The phase
    is drawn as ROSS draws it: the lag of the response behind the unbalance force (minus the
    angle of u in x = Re(u e^{i omega t})), positive, starting in [0, 360) and continuous, through
    +90 degrees at an undamped resonance (:func:`phase_lag_deg`); its axis spans at least 30
    degrees.
    ``linear``/``nonlinear``: dicts with ``speeds_rad_s``, ``amplitude_m``, ``phase_deg``."""
    if axes is None:
        import matplotlib.pyplot as plt

        _, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    amp_ax, ph_ax = axes
    w = np.asarray(linear["speeds_rad_s"])
    amp_ax.semilogy(
        w, np.asarray(linear["amplitude_m"]) * unit_scale, "-", color="C0", label="linear model"
    )
    lag = phase_lag_deg(linear["phase_deg"])
    ph_ax.plot(w, lag, "-", color="C0")
    if nonlinear is not None:
        wn = np.asarray(nonlinear["speeds_rad_s"])
        amp_ax.semilogy(
            wn,
            np.asarray(nonlinear["amplitude_m"]) * unit_scale,
            "o",
            ms=4,
            color="C3",
            label=nonlinear_label,
        )
        first = lag[np.isfinite(lag)][0] if np.isfinite(lag).any() else None
        lag_n = phase_lag_deg(nonlinear["phase_deg"], reference=first)
        if first is not None and np.isfinite(lag_n).any():  # the same turn as the linear curve
            lag_n -= 360.0 * np.round((lag_n[np.isfinite(lag_n)][0] - first) / 360.0)
        ph_ax.plot(wn, lag_n, "o", ms=4, color="C3")
    amp_ax.set_ylabel("1x amplitude [µm]")
    ph_ax.set_ylabel("phase lag [deg]")
    ph_ax.set_xlabel("shaft speed [rad/s]")
    ph_ax.text(
        0.01,
        0.03,
        "lag of the response behind the unbalance force (ROSS's convention: positive, 0-360)",
        transform=ph_ax.transAxes,
        fontsize=7,
        color="0.3",
    )
    lo, hi = ph_ax.get_ylim()
    if hi - lo < 30.0:  # a narrow phase axis magnifies noise: at least 30 degrees
        mid = 0.5 * (lo + hi)
        ph_ax.set_ylim(mid - 15.0, mid + 15.0)
    for a in axes:
        a.grid(alpha=0.3, which="both")
    amp_ax.legend(fontsize=8, loc="best")
    if title:
        amp_ax.set_title(title, fontsize=9)
    return axes


def plot_order_map(omap, *, ax=None, order_lines=None, max_order=20, title=None, unit_scale=1e6):
    """Order map: amplitude [µm] (log colour) over shaft order [-] and speed [rad/s], with
    vertical lines at the orders of ``order_lines`` {label: order} (a bearing's fault orders are
    constant: every frequency scales with the speed)."""
    ax = _axes(ax)
    sel = omap.orders <= max_order
    amp = np.asarray(omap.amplitude)[:, sel] * unit_scale
    pad = _log_order_map(
        ax, omap.orders[sel], omap.speeds, amp, "amplitude [µm]", 5, order_lines, max_order
    )
    ax.set_xlabel("order (multiple of the shaft frequency) [-]")
    ax.set_ylabel("shaft speed [rad/s]")
    if title:
        ax.set_title(title, fontsize=9, pad=pad)
    return ax


# ----------------------------------------------------------------------------- machines


def plot_machine(machine, *, ax=None, title=None):
    """A machine drawn as ROSS draws a rotor: the shaft profile (outer diameter against z [mm]),
    the disks, the bearings (triangles to ground, squares on a journal), the dampers (hatched),
    the node numbers; point nodes (lumped masses) in a row beneath, named."""
    from matplotlib.patches import Polygon, Rectangle

    from jaxrotor.model import components as comp
    from jaxrotor.model import machine as mc

    ax = _axes(ax)
    z = [float(x) for x in mc.node_positions(machine) * 1e3]  # [mm]
    top = 1.0
    for e in machine.elements:
        do, di = float(e.outer_diameter) * 1e3, float(e.inner_diameter) * 1e3
        z0, length = z[e.node], float(e.length) * 1e3
        ax.add_patch(Rectangle((z0, -do / 2), length, do, fc="0.75", ec="0.3", lw=0.8))
        if di > 0:
            ax.add_patch(Rectangle((z0, -di / 2), length, di, fc="white", ec="0.5", lw=0.5))
        top = max(top, do / 2)
    for d in machine.disks:
        r = np.sqrt(max(float(d.polar_inertia), 0.0) * 2.0 / max(float(d.mass), 1e-12)) * 1e3
        w = max(0.02 * (z[-1] if len(z) else 1.0), 2.0)
        ax.add_patch(Rectangle((z[d.node] - w / 2, -r), w, 2 * r, fc="C0", ec="C0", alpha=0.7))
        ax.annotate(
            f"disk {float(d.mass):.3g} kg",
            (z[d.node], r),
            xytext=(0, 3),
            textcoords="offset points",
            ha="center",
            fontsize=7,
        )
        top = max(top, r)
    names = mc.node_names(machine)
    shaft = lambda n: 0 <= n < machine.shaft_nodes
    journals = {s.inner_node() for s in machine.supports if s.has_film}
    for s in machine.supports:
        node = None if s.has_film else s.inner_node()
        if node is None or not shaft(node):
            continue
        r = (
            float(
                next(
                    (e.outer_diameter for e in machine.elements if e.node in (node, node - 1)), 0.02
                )
            )
            * 1e3
            / 2
        )
        h = 0.25 * top
        color = "C3" if s.defect_kinds() else "C2"
        for sign in (1, -1):
            tri = [
                (z[node], sign * r),
                (z[node] - h / 2, sign * (r + h)),
                (z[node] + h / 2, sign * (r + h)),
            ]
            ax.add_patch(Polygon(tri, fc=color, ec="k", lw=0.6))
        label = s.label()
        on_journal = [n for n in s.nodes() if n != node and n in journals]
        if on_journal:  # the damper: hatched, above the bearing (the label is below)
            label += f"\non damper ({names[on_journal[0]]})"
            ax.add_patch(
                Rectangle(
                    (z[node] - h / 2, r + 1.05 * h),
                    h,
                    0.5 * h,
                    fc="none",
                    ec="C1",
                    hatch="////",
                    lw=0.8,
                )
            )
        ax.annotate(
            label,
            (z[node], -(r + h)),
            xytext=(0, -4),
            textcoords="offset points",
            ha="center",
            va="top",
            fontsize=7,
            color=color,
        )
        top = max(top, r + 2 * h)
    for i, zi in enumerate(z):
        ax.annotate(
            str(i),
            (zi, 0),
            ha="center",
            va="center",
            fontsize=7,
            bbox={"boxstyle": "circle,pad=0.15", "fc": "white", "ec": "0.4", "lw": 0.5},
        )
    if machine.point_nodes:
        span = z[-1] if len(z) else 1.0
        xs = np.linspace(0, span if span > 0 else 1.0, len(machine.point_nodes) + 2)[1:-1]
        y = -1.9 * top
        where = {machine.shaft_nodes + i: (float(x), y) for i, x in enumerate(xs)}
        where.update({i: (zi, 0.0) for i, zi in enumerate(z)})
        ground = y - 0.5 * top
        for sp in machine.springs:  # springs and dashpots between nodes, or down to ground
            a = where.get(sp.node)
            b = where.get(sp.other, (a[0] + 0.04 * (span or 1.0), ground) if a else None)
            if a is None or b is None:
                continue
            kind = []
            if float(sp.stiffness) > 0:
                kind.append(f"k {float(sp.stiffness):.3g} N/m")
            if float(sp.damping) > 0:
                kind.append(f"c {float(sp.damping):.3g} N s/m")
            gap = abs(b[0] - a[0]) / max(float(xs[1] - xs[0]) if len(xs) > 1 else 1.0, 1e-12)
            rad = -0.25 if gap > 1.5 else 0.0  # a spring past a node: an arc above the row
            ax.annotate(
                "",
                xy=b,
                xytext=a,
                arrowprops={
                    "arrowstyle": "-",
                    "color": "0.45",
                    "lw": 1.0,
                    "connectionstyle": f"arc3,rad={rad}",
                },
            )
            mid_x, mid_y = (a[0] + b[0]) / 2, (a[1] + b[1]) / 2
            if rad:  # at the arc's top (arc3 bends by rad times the chord, in display units)
                mid_y = mid_y + 0.43 * (gap / 2.0)
            ax.annotate(
                ", ".join(kind), (mid_x, mid_y), fontsize=6, color="0.35", ha="center", va="bottom"
            )
        for sup in machine.supports:  # bearings on point nodes: a red/green bar to the housing
            if sup.has_film or sup.inner_node() not in where:
                continue
            node, *others = sup.nodes()
            a = where[node]
            b = where.get(
                others[0] if others else comp.GROUND, (a[0] - 0.04 * (span or 1.0), ground)
            )
            faulty = bool(sup.defect_kinds())
            ax.plot([a[0], b[0]], [a[1], b[1]], color="C3" if faulty else "C2", lw=3, alpha=0.7)
            if shaft(node):  # drawn and labelled on the shaft above: the bar alone
                continue
            ax.annotate(
                sup.label(), b, fontsize=6, color="C3" if faulty else "C2", ha="center", va="top"
            )
        for x, name in zip(xs, machine.point_nodes, strict=True):
            mass = sum(float(p.mass) for p in machine.masses if names[p.node] == name)
            ax.plot([x], [y], "o", ms=10, mfc="C4", mec="k", zorder=3)
            ax.annotate(
                f"{name}\n{mass:.3g} kg",
                (x, y),
                xytext=(0, 8),
                textcoords="offset points",
                ha="center",
                va="bottom",
                fontsize=7,
            )
        ax.annotate(
            "point nodes (x, y); bars: bearings to their housing; lines: springs and dashpots",
            (0.01, 0.02),
            xycoords="axes fraction",
            fontsize=7,
            color="C4",
        )
        top = max(top, 2.8 * top)
        if not machine.elements:  # a lumped machine: the axes carry no lengths
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_xlim(-0.05, 1.05)
            ax.set_ylim(ground - 0.6, y + 0.9)
            ax.set_title(title or machine.name, fontsize=9)
            return ax
    left = -0.05 * (z[-1] if len(z) and z[-1] > 0 else 1.0)
    right = (z[-1] if len(z) and z[-1] > 0 else 1.0) * 1.05
    ax.set_xlim(left, right)
    ax.set_ylim(-1.15 * top, 1.15 * top)
    if machine.elements:
        ax.set_xlabel("axial position z [mm]")
        ax.set_ylabel("radius [mm]")
    ax.set_title(title or machine.name, fontsize=9)
    ax.grid(alpha=0.2)
    return ax


# ----------------------------------------------------------------------------- diagnosis

FAMILY_COLOURS = {"BPFO": "C0", "BPFI": "C3", "BSF": "C2", "FTF": "C4"}
FAULT_WORDS = {"BPFO": "outer race", "BPFI": "inner race", "BSF": "ball (2 BSF)", "FTF": "cage"}


def plot_kurtogram(kurtogram, *, ax=None, title=None):
    """The fast kurtogram: each band's kurtosis over frequency [Hz] (x) and the tree's level (y),
    the chosen band outlined; bands left out (no signal in them) blank, and the range above the
    usable top (the anti-alias region) not drawn."""
    ax = _axes(ax)
    image = kurtogram.image()
    n = len(kurtogram.levels)
    mesh = ax.imshow(
        np.ma.masked_invalid(image),  # a band left out (no signal, or the anti-alias region): blank
        aspect="auto",
        origin="upper",
        extent=(0.0, kurtogram.top_hz, n - 0.5, -0.5),
        cmap="viridis",
        interpolation="nearest",
    )
    ax.set_yticks(range(n), [f"{lv:g}" for lv in kurtogram.levels])
    lo, hi = kurtogram.band_hz
    row = kurtogram.levels.index(kurtogram.level)
    from matplotlib.patches import Rectangle

    ax.add_patch(Rectangle((lo, row - 0.5), hi - lo, 1.0, fill=False, ec="w", lw=1.5))
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("level (log2 of bands)")
    ax.figure.colorbar(mesh, ax=ax, label="kurtosis [-]", pad=0.01)
    ax.set_title(
        title
        or f"fast kurtogram: band {lo:.0f}-{hi:.0f} Hz (level {kurtogram.level:g}, kurtosis "
        f"{kurtogram.max_kurtosis:.3g}); above {kurtogram.top_hz:.0f} Hz (anti-alias) and "
        "empty bands (blank) left out",
        fontsize=9,
    )
    return ax


def _mark_lines(ax, match, lines, label, *, scale=1.0, marker="v", ms: float = 6.0):
    """Markers just above the found ``lines`` (harmonics or sidebands) of a family ``match``, in
    its colour; faint, and said so, when the family is not detected."""
    if not lines:
        return
    ax.plot(
        [ln.frequency_hz for ln in lines],
        [ln.amplitude / scale * 1.08 for ln in lines],
        marker,
        color=FAMILY_COLOURS[match.spec.name],
        alpha=1.0 if match.detected else 0.4,
        ms=ms,
        mfc="none" if marker == "o" else None,
        ls="none",
        label=label + ("" if match.detected else " (not detected)"),
    )


def plot_diagnosed_envelope(diagnosis, *, ax=None, unit=None, f_max=None, title=None):
    """The squared-envelope spectrum with each family's harmonics (triangles) and sidebands
    (dots) marked where they were found, and the nominal harmonics as faint ticks."""
    ax = _axes(ax)
    freqs, amps = diagnosis.envelope_freqs, diagnosis.envelope
    top = max(m.spec.fundamental_hz * (m.spec.harmonics + 0.5) for m in diagnosis.families)
    f_max = f_max or min(top, freqs[-1])
    sel = (freqs > 0) & (freqs <= f_max)
    ax.plot(freqs[sel], amps[sel], color="0.35", lw=0.7)
    peak = float(np.max(amps[sel])) if np.any(sel) else 1.0
    for m in diagnosis.families:
        colour = FAMILY_COLOURS[m.spec.name]
        for k in range(1, m.spec.harmonics + 1):
            ax.axvline(k * m.spec.fundamental_hz, color=colour, lw=0.5, alpha=0.25, ls=":")
        _mark_lines(
            ax,
            m,
            m.harmonics,
            f"{m.spec.name} ({FAULT_WORDS[m.spec.name]}): {len(m.own)} of "
            f"{m.spec.harmonics} its own, strength {m.strength:.2g}"
            + (f", {len(m.shared)} shared" if m.shared else "")
            + (", on shaft harmonics" if m.on_shaft_harmonics else ""),
        )
        _mark_lines(
            ax,
            m,
            m.sidebands,
            f"{m.spec.name} ±{m.spec.sideband} sidebands: {len(m.sidebands)}",
            marker="o",
            ms=3.5,
        )
    ax.set_xlim(0, f_max)
    ax.set_ylim(0, 1.25 * peak)
    ax.set_xlabel("frequency [Hz]")
    squared = f"[{unit}²]" if unit else "[signal unit²]"
    ax.set_ylabel(f"squared envelope {squared}")
    lo, hi = diagnosis.band_hz
    ax.set_title(
        title
        or f"squared-envelope spectrum{', pre-whitened' if diagnosis.prewhitened else ''}, band "
        f"{lo:.0f}-{hi:.0f} Hz: verdict {diagnosis.verdict!r}",
        fontsize=9,
    )
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="upper right", framealpha=0.9)
    ax.grid(alpha=0.3)
    return ax


def plot_raw_spectrum(diagnosis, *, ax=None, unit=None, title=None):
    """The record's amplitude spectrum on a log scale, the demodulation band shaded."""
    ax = _axes(ax)
    freqs, amps = diagnosis.freqs, diagnosis.spectrum
    sel = freqs > 0
    ax.semilogy(freqs[sel], np.maximum(amps[sel], 1e-300), color="0.3", lw=0.5)
    ax.axvspan(*diagnosis.band_hz, color="C1", alpha=0.2, label="demodulation band")
    ax.set_xlim(0, freqs[-1])
    positive = amps[sel][amps[sel] > 0]
    if positive.size:
        ax.set_ylim(np.percentile(positive, 1), 2 * positive.max())
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"amplitude [{unit or 'signal unit'}]")
    ax.set_title(title or "raw spectrum (Hann)", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(alpha=0.3, which="both")
    return ax


def plot_diagnosis(diagnosis, *, unit=None, title=None):
    """The figure of ``diagnosis.png``: the kurtogram, the envelope spectrum with the families
    marked, the raw spectrum."""
    fig, axes = new_figure(3, 1, figsize=(10, 11))
    if diagnosis.kurtogram is not None:
        plot_kurtogram(diagnosis.kurtogram, ax=axes[0])
    else:
        axes[0].text(0.5, 0.5, "band given (no kurtogram)", ha="center", va="center")
        axes[0].set_axis_off()
    plot_diagnosed_envelope(diagnosis, ax=axes[1], unit=unit)
    plot_raw_spectrum(diagnosis, ax=axes[2], unit=unit)
    if title:
        fig.suptitle(f"{title}: verdict {diagnosis.verdict!r}", fontsize=11)
    fig.tight_layout()
    return fig


def plot_model_beside(measured, simulated: dict, distance: dict | None = None):
    """The measured envelope spectrum beside each simulated defect's, each normalised to its
    largest line (the model's and the record's units and sensors differ), with the fault
    families marked; ``distance`` {kind: dB} is the structure distance in each title."""
    kinds = list(simulated)
    fig, axes = new_figure(len(kinds) + 1, 1, figsize=(10, 2.6 * (len(kinds) + 1)), squeeze=False)
    panels = [("measured", measured)] + [(k, simulated[k]) for k in kinds]
    f_max = max(m.spec.fundamental_hz * (m.spec.harmonics + 0.5) for m in measured.families)
    for ax, (name, d) in zip(axes[:, 0], panels, strict=True):
        freqs, amps = d.envelope_freqs, d.envelope
        sel = (freqs > 0) & (freqs <= f_max)
        scale = float(np.max(amps[sel])) if np.any(sel) else 1.0
        ax.plot(freqs[sel], amps[sel] / scale, color="0.3", lw=0.7)
        for m in d.families:
            _mark_lines(ax, m, m.harmonics, m.spec.name, scale=scale, ms=5)
        label = "measured" if name == "measured" else f"model, {name} defect"
        if distance and name in distance:
            label += f": structure distance {distance[name]:.1f} dB"
        ax.set_title(f"{label} (verdict {d.verdict!r})", fontsize=9)
        ax.set_xlim(0, f_max)
        ax.set_ylim(0, 1.2)
        ax.set_ylabel("SES / max [-]")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="upper right", ncol=4)
    axes[-1, 0].set_xlabel("frequency [Hz]")
    fig.tight_layout()
    return fig
