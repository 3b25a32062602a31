"""Matplotlib figures. Each function draws on ``ax`` and returns it, with units on every axis;
matplotlib is imported lazily and no global style is set.

The library's own figures (the study, the ``jaxrotor`` command) are
:class:`matplotlib.figure.Figure` objects made by :func:`new_figure`, which need no pyplot and no
backend; ``ax=None`` makes a pyplot figure instead, for interactive use (a notebook shows it
inline).
"""

from __future__ import annotations

import numpy as np

from . import analysis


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
    out = {}
    for n in range(1, orders + 1):
        for m in range(-sidebands, sidebands + 1):
            lines = {
                "inner": analysis.Line(n, m),
                "outer": analysis.Line(k=n, m=m),
                "ball": analysis.Line(b=2 * n, c=m),
            }
            for kind in kinds:
                line = lines[kind]
                out[line.label] = float(line.frequency(bearing, speed))
    return out


def fault_base_frequency(bearing, speed, kinds=("inner",)) -> float:
    """[Hz] of the lowest fault line of the defect ``kinds`` (f_i, Nf_cage, 2 f_b): the scale of
    a spectrum's axis and band."""
    fr = analysis.fault_frequencies(bearing, speed)
    base = {"inner": fr["f_i"], "outer": fr["Nf_cage"], "ball": 2 * fr["f_b"]}
    return max(base[k] for k in kinds)


def _place_labels(ax, peaks, f_max, log):
    """Number the labelled peaks (1 = largest) at their markers and list them beside the axes:
    number, label, frequency [Hz], amplitude [m]. Numbers do not collide where labels would."""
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
        rows.append(f"{k:>2} {p.label:<10} {p.frequency:8.2f} Hz {p.amplitude:.3g} m")
    if rows:
        ax.text(
            1.01,
            1.0,
            "\n".join(["peaks (at the line frequency)", *rows]),
            transform=ax.transAxes,
            va="top",
            ha="left",
            fontsize=6.5,
            family="monospace",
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
                ax.text(
                    f,
                    1.0,
                    label,
                    transform=ax.get_xaxis_transform(),
                    fontsize=7,
                    color="C3",
                    ha="center",
                    va="bottom",
                )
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
        ax.set_title(title, fontsize=9, pad=14 if cursors else None)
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
):
    """3-D waterfall: one spectrum per speed or width (like the paper's Figs. 7, 10, 11).

    ``orders=True`` plots frequency in multiples of the shaft frequency f."""
    ax = _axes(ax, projection="3d")
    for k, par in enumerate(wf.parameter):
        x = wf.freqs / wf.shaft_hz[k] if orders else wf.freqs
        sel = x <= (f_max if f_max else x[-1])
        ax.plot(
            x[sel],
            np.full(sel.sum(), par * parameter_scale),
            wf.amplitude[k][sel],
            lw=0.7,
            color=f"C{k % 10}",
        )
    ax.set_xlabel("frequency / f [-]" if orders else "frequency [Hz]")
    ax.set_ylabel(parameter_label)
    ax.set_zlabel("amplitude [m]")  # pyright: ignore[reportAttributeAccessIssue]  (a 3-D Axes)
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
    colour bar, and dashed white lines at ``order_lines`` {label: order} up to ``max_order``."""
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
    for name, order in (order_lines or {}).items():
        if order <= max_order:
            ax.axvline(order, color="w", lw=0.6, ls="--", alpha=0.7)
            ax.text(
                order,
                1.0,
                name,
                transform=ax.get_xaxis_transform(),
                fontsize=7,
                ha="center",
                va="bottom",
            )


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
    _log_order_map(ax, grid, par, rows, "amplitude [m]", 4, order_lines, max_order)
    ax.set_xlabel("order: frequency / shaft frequency f [-]")
    ax.set_ylabel(parameter_label)
    if title:
        ax.set_title(title, fontsize=9, pad=14)
    return ax


def bearing_orders(bearing, harmonics: int = 3) -> dict:
    """{label: order}: 1x, N f_cage / f and n f_i / f (constant at every speed)."""
    fr = analysis.fault_frequencies(bearing, 1.0)
    out = {"1x": 1.0, "Nf_cage": fr["Nf_cage"] / fr["f"]}
    out.update({analysis.line_label(n): n * fr["f_i"] / fr["f"] for n in range(1, harmonics + 1)})
    return out


def plot_orbit(x, y, *, ax=None, section=None, title=None, scale=1e6):
    """Orbit y vs x in um, with optional Poincaré points ``section = (xs, ys)`` [m]."""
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
    unit = "um" if scale == 1e6 else "m"
    ax.set_xlabel(f"x [{unit}]")
    ax.set_ylabel(f"y [{unit}]")
    ax.set_aspect("equal", adjustable="datalim")
    if title:
        ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    return ax


def plot_envelope_spectrum(freqs, amps, fault_hz=None, *, ax=None, f_max=None, title=None):
    """Envelope spectrum [m] with the multiples of f_i marked."""
    ax = _axes(ax)
    freqs, amps = np.asarray(freqs), np.asarray(amps)
    sel = freqs <= (f_max or freqs[-1])
    ax.plot(freqs[sel], amps[sel], lw=0.8)
    if fault_hz:
        for k in range(1, 6):
            if k * fault_hz <= freqs[sel][-1]:
                ax.axvline(k * fault_hz, color="C3", lw=0.6, ls="--")
                ax.text(
                    k * fault_hz,
                    ax.get_ylim()[1] * 0.95,
                    f"{k}f_i" if k > 1 else "f_i",
                    fontsize=7,
                    color="C3",
                    ha="center",
                )
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("envelope amplitude [m]")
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


def plot_campbell(campbell, *, ax=None, title=None, label_lines=True):
    """Campbell diagram: damped mode frequencies [Hz] against speed [rad/s], the excitation
    lines (1x bold, N f_cage dashed, fault lines n f_i +- m f thin), and where each excitation
    crosses a mode (large circles: 1x, the critical speeds; small crosses: the other lines)."""
    ax = _axes(ax)
    w = np.asarray(campbell.speeds)
    for j in range(campbell.frequency_hz.shape[1]):
        dominant = campbell.dominant[len(w) // 2][j]
        ax.plot(
            w,
            campbell.frequency_hz[:, j],
            lw=2.0,
            color=f"C{j % 10}",
            label=f"mode {j + 1} ({dominant})",
        )
    top = 1.15 * float(np.max(campbell.frequency_hz))
    for label, hz in campbell.excitations.items():
        style = (
            {"color": "k", "lw": 1.6}
            if label == "f"
            else {"color": "0.35", "lw": 1.0, "ls": "--"}
            if "Nf_cage" in label
            else {"color": "0.6", "lw": 0.6}
        )
        ax.plot(w, hz, **style)
        if label_lines:
            inside = np.nonzero(np.asarray(hz) <= top)[0]
            if len(inside):
                i = inside[-1]
                ax.annotate(
                    label,
                    (w[i], hz[i]),
                    fontsize=6,
                    color=style["color"],
                    xytext=(2, 0),
                    textcoords="offset points",
                )
    for c in campbell.crossings:
        if c.line == "f":
            ax.plot([c.speed], [c.frequency_hz], "o", ms=8, mfc="none", mec="C3", mew=1.5)
        else:
            ax.plot([c.speed], [c.frequency_hz], "x", ms=4, color="C3")
    ax.set_ylim(0, top)
    ax.set_xlim(w[0], w[-1])
    ax.set_xlabel("shaft speed [rad/s]")
    ax.set_ylabel("frequency [Hz]")
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def _unwrapped_deg(phase_deg):
    """Phase [deg] without the 360-degree jumps (continuous through resonance)."""
    values = np.asarray(phase_deg, dtype=float)
    ok = np.isfinite(values)
    out = values.copy()
    out[ok] = np.degrees(np.unwrap(np.radians(values[ok])))
    return out


def plot_bode(
    linear: dict,
    nonlinear: dict | None = None,
    *,
    axes=None,
    title=None,
    unit_scale=1e6,
    nonlinear_label="nonlinear simulation, 1x",
):
    """Unbalance response: amplitude [um] (log) and phase [deg] against speed [rad/s]: the linear
    model (line) and, if given, the 1x component of nonlinear simulations (markers).
    ``linear``/``nonlinear``: dicts with ``speeds_rad_s``, ``amplitude_m``, ``phase_deg``."""
    if axes is None:
        import matplotlib.pyplot as plt

        _, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    amp_ax, ph_ax = axes
    w = np.asarray(linear["speeds_rad_s"])
    amp_ax.semilogy(
        w, np.asarray(linear["amplitude_m"]) * unit_scale, "-", color="C0", label="linear model"
    )
    ph_ax.plot(w, _unwrapped_deg(linear["phase_deg"]), "-", color="C0")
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
        ph_ax.plot(wn, _unwrapped_deg(nonlinear["phase_deg"]), "o", ms=4, color="C3")
    amp_ax.set_ylabel("1x amplitude [um]")
    ph_ax.set_ylabel("phase against the unbalance [deg]")
    ph_ax.set_xlabel("shaft speed [rad/s]")
    for a in axes:
        a.grid(alpha=0.3, which="both")
    amp_ax.legend(fontsize=8)
    if title:
        amp_ax.set_title(title, fontsize=9)
    return axes


def plot_order_map(omap, *, ax=None, order_lines=None, max_order=20, title=None, unit_scale=1e6):
    """Order map: amplitude [um] (log colour) over shaft order [-] and speed [rad/s], with
    vertical lines at the orders of ``order_lines`` {label: order} (a bearing's fault orders are
    constant: every frequency scales with the speed)."""
    ax = _axes(ax)
    sel = omap.orders <= max_order
    amp = np.asarray(omap.amplitude)[:, sel] * unit_scale
    _log_order_map(
        ax, omap.orders[sel], omap.speeds, amp, "amplitude [um]", 5, order_lines, max_order
    )
    ax.set_xlabel("order (multiple of the shaft frequency) [-]")
    ax.set_ylabel("shaft speed [rad/s]")
    if title:
        ax.set_title(title, fontsize=9)
    return ax
