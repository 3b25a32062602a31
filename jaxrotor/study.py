"""The paper's study (Sec. 3, Figs. 5–19) reproduced, figure by figure, with a claim-by-claim report.

``reproduce(out, quick=False)`` runs every case with the paper's protocol (dt = 1e-5 s, 500
transient periods; ``quick`` shortens the transient to 0.2 s from the static equilibrium and the
records, and thins the speed grid, but still makes every figure), writes the PNGs and
``report.md``. Signals: the disk's vertical displacement (``disk_y``), the paper's "rotor
response"; records of whole shaft periods with f_i within 0.05 bin of a bin.
"""

from __future__ import annotations

import json
import queue
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import jax
import numpy as np

from . import analysis as A
from .params import paper_parameters, replace
from .simulate import simulate

CHANNEL = "disk_y"


class _Runner:
    """Runs and caches the study's cases; :meth:`prefetch` runs a list of them concurrently, one
    per local device (``jaxrotor reproduce`` gives the CPU one device per core)."""

    def __init__(self, quick: bool, log, devices=None):
        self.quick, self.log, self.cache, self.start = quick, log, {}, time.perf_counter()
        self.devices = list(devices) if devices is not None else jax.local_devices()
        self.outside_plan = []  # cases a figure asked for that prefetch did not run

    def protocol(self, speed):
        record, _ = A.bin_aligned_record(speed, paper_parameters().bearing,
                                         0.25 if self.quick else 1.0)
        if self.quick:
            return dict(transient_seconds=0.2, record_seconds=record)
        return dict(transient_periods=500, record_seconds=record)

    def _steps(self, speed):
        proto = self.protocol(speed)
        transient = proto.get("transient_seconds") or proto["transient_periods"] * 2 * np.pi / speed
        return (transient + proto["record_seconds"]) / 1e-5

    @staticmethod
    def _key(location, speed, width, extra):
        return (location, float(speed), float(width), tuple(sorted(extra.items())))

    @staticmethod
    def _params(key):
        location, _, width, extra = key
        p = paper_parameters(sfd_location=location, defect_width=width)
        for path, value in extra:
            p = replace(p, path.replace("__", "."), value)
        return p

    def _entry(self, res):
        freqs, amps = A.amplitude_spectrum(res.channels[CHANNEL], res.sample_rate)
        return res, np.asarray(freqs), np.asarray(amps)

    def _simulate(self, key):
        t0 = time.perf_counter()
        res = simulate(self._params(key), key[1], progress=False, **self.protocol(key[1]))
        location, speed, width, _ = key
        self.log(f"[{time.perf_counter() - self.start:7.1f} s] SFD {location:4s} {speed:6.1f} "
                 f"rad/s  L = {width * 1e3:.2f} mm  ({time.perf_counter() - t0:.1f} s)")
        return {key: self._entry(res)}

    def prefetch(self, cases, tasks=()):
        """Run ``cases`` [(location, speed, width)] not yet cached and the extra ``tasks``
        [(name, RK4 steps, fn)], spread over the devices, longest first.

        Each case runs alone on its device: batching same-speed cases with ``vmap`` lowered the
        cost per trajectory on an idle core (3.5 against 4.4 us per step for 3) but made the
        whole study slower with both cores busy (4 min 49 s against 4 min 18 s, measured).
        """
        todo = list(dict.fromkeys(k for k in (self._key(*c, {}) for c in cases)
                                  if k not in self.cache))
        jobs = [(self._steps(k[1]), lambda k=k: self._simulate(k)) for k in todo]
        jobs += [(steps, lambda f=fn, n=name: {n: f()}) for name, steps, fn in tasks]
        jobs.sort(key=lambda job: -job[0])
        for result in parallel_map(lambda job: job[1](), jobs, self.devices):
            self.cache.update(result)

    def run(self, location="none", speed=100.0, width=1e-3, **extra):
        key = self._key(location, speed, width, extra)
        if key not in self.cache:
            self.outside_plan.append(key)
            self.cache.update(self._simulate(key))
        return self.cache[key]


def parallel_map(fn, items, devices):
    """[fn(item) for item in items], each call run under ``jax.default_device`` of a free device,
    as many at once as there are devices (XLA releases the GIL while it computes)."""
    items = list(items)
    if len(devices) <= 1 or len(items) <= 1:
        return [fn(item) for item in items]
    free = queue.SimpleQueue()
    for d in devices:
        free.put(d)

    def on_free_device(item):
        device = free.get()
        try:
            with jax.default_device(device):
                return fn(item)
        finally:
            free.put(device)

    with ThreadPoolExecutor(max_workers=len(devices)) as pool:
        return list(pool.map(on_free_device, items))


def _line(n, m, speed):
    fr = A.fault_frequencies(paper_parameters().bearing, speed)
    return n * fr["f_i"] + m * fr["f"]


_LINES = {"f": (0, 1), "f_i": (1, 0), "f_i+f": (1, 1), "f_i+2f": (1, 2), "2f_i": (2, 0),
          "2f_i-f": (2, -1), "2f_i-2f": (2, -2), "2f_i+f": (2, 1), "2f_i+2f": (2, 2),
          "3f_i-f": (3, -1), "4f_i+f": (4, 1)}


def _amp(entry, label, speed):
    _, freqs, amps = entry
    n, m = _LINES[label]
    return A.amplitude_at(freqs, amps, _line(n, m, speed), search_bins=1)


def _top_fault_line(entry, speed):
    """(label, amplitude) of the largest labelled line other than the 1x and VC lines."""
    _, freqs, amps = entry
    p = paper_parameters()
    for peak in A.label_peaks(freqs, amps, p.bearing, speed, count=30):
        if peak.label and "f_i" in peak.label:
            return peak.label, peak.amplitude
    return None, 0.0


def _fault_rms(entry, speed):
    """RMS [m] of the spectrum above 2.5 f (the fault band), from the amplitude spectrum."""
    _, freqs, amps = entry
    f = speed / (2 * np.pi)
    sel = freqs > 2.5 * f
    return float(np.sqrt(0.5 * np.sum(amps[sel] ** 2) / 1.5))  # Hann: ENBW 1.5 bins


def _fmt(x):
    return f"{x:.3g}" if isinstance(x, float) else str(x)


WIDTHS = [0.5e-3, 1.0e-3, 1.5e-3, 2.0e-3, 2.5e-3]  # Figs. 10, 11, 17 [m]


def waterfall_speeds(quick: bool):
    """Fig. 7's speeds [rad/s]."""
    return [50.0, 100.0, 150.0, 200.0, 250.0] if quick else list(np.arange(50.0, 251.0, 25.0))


def study_cases(quick: bool):
    """Every (SFD location, speed [rad/s], defect width [m]) that Figs. 5 and 7-19 read."""
    cases = [("none", 100.0, 0.0)]
    cases += [("none", w, 1e-3) for w in waterfall_speeds(quick)]
    cases += [("none", w, width) for w in (100.0, 150.0) for width in WIDTHS]
    cases += [(loc, w, 1e-3) for loc in ("none", "A", "B") for w in (100.0, 150.0, 200.0)]
    return list(dict.fromkeys(cases))


def reproduce(out: Path, quick: bool = False, log=None, devices=None) -> Path:
    """Run the study, write the figures and ``report.md`` into ``out``; returns the report path.

    The cases run concurrently, one per device of ``devices`` (default: all local devices; the
    CLI gives the CPU one device per core), longest first.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import plots

    log = log or (lambda s: print(s, file=sys.stderr, flush=True))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    r = _Runner(quick, log, devices)
    bearing = paper_parameters().bearing
    cases = study_cases(quick)
    log(f"jaxrotor reproduce: {len(cases)} cases + Fig. 6's run-up/run-down on "
        f"{len(r.devices)} device(s)")
    speeds6 = np.linspace(1400.0, 1650.0, 3 if quick else 6)
    fig6_steps = len(speeds6) * (0.15 if quick else 0.7) / 1e-5
    r.prefetch(cases, [(f"fig6-{d}", fig6_steps, lambda d=d: _continued(speeds6, quick, log, d))
                       for d in ("up", "down")])
    log(f"[{time.perf_counter() - r.start:7.1f} s] every run done; drawing the figures")
    rows = []  # (figure, claim, paper, simulated, holds)

    def save(ax, name):
        ax.figure.tight_layout()
        ax.figure.savefig(out / name, dpi=110)
        plt.close(ax.figure)

    def spectrum_fig(entry, speed, name, title):
        _, freqs, amps = entry
        fr = A.fault_frequencies(bearing, speed)
        peaks = A.label_peaks(freqs, amps, bearing, speed, count=10, f_max=14 * fr["f_i"])
        save(plots.plot_spectrum(freqs, amps, peaks, f_max=14 * fr["f_i"], shaft_hz=fr["f"],
                                 title=title), name)

    # Fig. 5: healthy bearing, varying-compliance lines
    e = r.run("none", 100.0, 0.0)
    spectrum_fig(e, 100.0, "fig05_healthy_spectrum.png",
                 "Fig. 5 - healthy bearing, 100 rad/s: varying compliance N f_cage and harmonics")
    _, freqs, amps = e
    pk = [p for p in A.label_peaks(freqs, amps, bearing, 100.0, count=10)
          if p.label and "Nf_cage" in p.label]
    rows.append(("5", "healthy bearing shows the VC frequency and its harmonics", "VC, 2VC, 3VC",
                 ", ".join(p.label for p in pk[:3]) or "none", len(pk) >= 2))

    # Fig. 6: multiple solutions of the SFD rotor (run-up vs run-down, centred damper)
    fig6 = {"up": r.cache["fig6-up"], "down": r.cache["fig6-down"]}
    ax = plots._axes(None)
    ax.plot(speeds6, np.array(fig6["up"]) * 1e6, "o-", label="run-up")
    ax.plot(speeds6, np.array(fig6["down"]) * 1e6, "s--", label="run-down")
    ax.set_xlabel("speed [rad/s]")
    ax.set_ylabel("journal orbit radius [um]")
    ax.set_title("Fig. 6 - SFD on B, centred, e = 100 um: run-up vs run-down", fontsize=9)
    ax.legend()
    save(ax, "fig06_multiple_solutions.png")
    jump = float(np.max(np.abs(np.array(fig6["up"]) - np.array(fig6["down"]))))
    rows.append(("6", "co-existing orbits (jump) in a speed band", "multiple solutions in "
                 "1480-1550 rad/s (their SFD rotor, parameters not given)",
                 f"max run-up/run-down difference {jump * 1e6:.3g} um", jump > 1e-6))

    # Fig. 7: waterfall over speed at L = 1 mm
    speeds = waterfall_speeds(quick)
    entries = [r.run("none", w) for w in speeds]
    wf = A.waterfall(speeds, [np.asarray(en[0].channels[CHANNEL]) for en in entries], 1e4,
                     speeds, f_max=1500.0)
    save(plots.plot_waterfall(wf, orders=True, f_max=30,
                              title="Fig. 7 - waterfall over speed, L = 1 mm"), "fig07_waterfall_speed.png")
    top50, top250 = _top_fault_line(entries[0], 50.0), _top_fault_line(entries[-1], 250.0)
    rows.append(("7", "50 rad/s: largest line 4f_i+f", "4f_i+f, 4.5e-7 m",
                 f"{top50[0]}, {top50[1]:.3g} m", top50[0] == "4f_i+f"))
    rows.append(("7", "250 rad/s: largest line f_i", "f_i, 1.01e-6 m",
                 f"{top250[0]}, {top250[1]:.3g} m", top250[0] == "f_i"))
    o50 = _label_order(top50[0], 50.0)
    o250 = _label_order(top250[0], 250.0)
    rows.append(("7", "with speed the largest line moves to lower orders", "down",
                 f"{o50:.1f}x f -> {o250:.1f}x f", o250 < o50))
    rows.append(("7", "with speed the largest line grows", "up",
                 f"{top50[1]:.3g} -> {top250[1]:.3g} m", top250[1] > top50[1]))

    # Figs. 8, 9: spectra at 100 and 150 rad/s
    e100, e150 = r.run("none", 100.0), r.run("none", 150.0)
    spectrum_fig(e100, 100.0, "fig08_spectrum_100.png", "Fig. 8 - L = 1 mm, 100 rad/s, no SFD")
    spectrum_fig(e150, 150.0, "fig09_spectrum_150.png", "Fig. 9 - L = 1 mm, 150 rad/s, no SFD")
    t100 = _top_fault_line(e100, 100.0)
    rows.append(("8", "100 rad/s: largest line 2f_i+f", "2f_i+f, 8.1e-7 m",
                 f"{t100[0]}, {t100[1]:.3g} m", t100[0] == "2f_i+f"))
    fund = _amp(e100, "f", 100.0)
    rows.append(("8", "fundamental at 100 rad/s", "2.2e-7 m", f"{fund:.3g} m",
                 0.5 < fund / 2.2e-7 < 2.0))
    rows.append(("8", "largest fault line ~4x the fundamental", "3.7x", f"{t100[1] / fund:.2g}x",
                 t100[1] / fund > 2.0))
    for lab in ("2f_i", "2f_i+2f", "3f_i-f", "2f_i-f"):
        a = _amp(e100, lab, 100.0)
        rows.append(("8", f"{lab} above the fundamental", "yes", f"{a:.3g} m", a > fund))
    t150 = _top_fault_line(e150, 150.0)
    rows.append(("9", "150 rad/s: largest line 2f_i-2f", "2f_i-2f, 7.9e-7 m",
                 f"{t150[0]}, {t150[1]:.3g} m", t150[0] == "2f_i-2f"))
    for lab in ("f_i+2f", "2f_i-f"):
        rows.append(("9", f"{lab} among the dominant lines", "yes", f"{_amp(e150, lab, 150.0):.3g} m",
                     _amp(e150, lab, 150.0) > _amp(e150, "f", 150.0)))

    # Figs. 10, 11: widths
    widths = WIDTHS
    for fig, speed, lab, lo, hi in (("10", 100.0, "2f_i+f", 3.87e-7, 1.381e-6),
                                     ("11", 150.0, "2f_i-2f", 3.67e-7, 1.569e-6)):
        ens = [r.run("none", speed, w) for w in widths]
        wf = A.waterfall(np.array(widths) * 1e3, [np.asarray(en[0].channels[CHANNEL]) for en in ens],
                         1e4, speed, f_max=1500.0)
        save(plots.plot_waterfall(wf, orders=True, f_max=30, parameter_label="defect width [mm]",
                                  title=f"Fig. {fig} - waterfall over defect width, {speed:g} rad/s"),
             f"fig{fig}_waterfall_width_{speed:g}.png")
        tops = [_top_fault_line(en, speed) for en in ens]
        same = sum(t[0] == lab for t in tops)
        rows.append((fig, f"largest line {lab} for every width", f"{lab} (5/5)",
                     f"{same}/5: " + ", ".join(str(t[0]) for t in tops), same == 5))
        amps = [_amp(en, lab, speed) for en in ens]
        end = 3 if fig == "10" else 4
        rows.append((fig, f"{lab} grows with width (0.5 -> {widths[end] * 1e3:g} mm)",
                     f"{lo:.3g} -> {hi:.3g} m", f"{amps[0]:.3g} -> {amps[end]:.3g} m",
                     amps[end] > amps[0]))
    # Figs. 12-15: damper on A and on B
    eA100, eA150 = r.run("A", 100.0), r.run("A", 150.0)
    eB100, eB150 = r.run("B", 100.0), r.run("B", 150.0)
    spectrum_fig(eA100, 100.0, "fig12_sfd_A_100.png", "Fig. 12 - SFD on healthy bearing A, 100 rad/s")
    spectrum_fig(eA150, 150.0, "fig13_sfd_A_150.png", "Fig. 13 - SFD on healthy bearing A, 150 rad/s")
    spectrum_fig(eB100, 100.0, "fig14_sfd_B_100.png", "Fig. 14 - SFD on faulty bearing B, 100 rad/s")
    spectrum_fig(eB150, 150.0, "fig15_sfd_B_150.png", "Fig. 15 - SFD on faulty bearing B, 150 rad/s")
    for fig, entry, paper in (("12", eA100, {"2f_i+f": 6.7e-7, "2f_i": 4.8e-7, "2f_i+2f": 5.3e-7}),
                              ("14", eB100, {"2f_i+f": 1.52e-7, "2f_i": 1.9e-7, "2f_i+2f": 6.5e-8})):
        side = "A" if fig == "12" else "B"
        for lab, val in paper.items():
            a, a0 = _amp(entry, lab, 100.0), _amp(e100, lab, 100.0)
            rows.append((fig, f"SFD on {side}, 100 rad/s: {lab} decreases", f"{val:.3g} m (from "
                         f"{ {'2f_i+f': 8.1e-7, '2f_i': 5.3e-7, '2f_i+2f': 6.6e-7}[lab]:.3g})",
                         f"{a:.3g} m (from {a0:.3g})", a < a0))
    fA, fB = _amp(eA100, "f", 100.0), _amp(eB100, "f", 100.0)
    rows.append(("12", "SFD on A: fundamental unchanged", "2.2e-7 m", f"{fA:.3g} m (none: {fund:.3g})",
                 abs(fA / fund - 1) < 0.2))
    rows.append(("14", "SFD on B: fundamental falls", "2.2e-7 -> 1.5e-7 m", f"{fund:.3g} -> {fB:.3g} m",
                 fB < fund))
    tA, tB = _top_fault_line(eA100, 100.0), _top_fault_line(eB100, 100.0)
    rows.append(("12", "SFD on A: largest line still 2f_i+f", "2f_i+f", str(tA[0]), tA[0] == "2f_i+f"))
    rows.append(("14", "SFD on B: dominant line shifts to 2f_i", "2f_i", str(tB[0]), tB[0] == "2f_i"))
    for lab, before, after in (("f_i+f", 1.04e-6, 1.02e-7), ("f_i", 5.3e-7, 2.01e-7)):
        a, a0 = _amp(eB150, lab, 150.0), _amp(e150, lab, 150.0)
        rows.append(("15", f"SFD on B, 150 rad/s: {lab} falls", f"{before:.3g} -> {after:.3g} m",
                     f"{a0:.3g} -> {a:.3g} m", a < a0))
    tB150 = _top_fault_line(eB150, 150.0)
    fB150 = _amp(eB150, "f", 150.0)
    rows.append(("15", "SFD on B, 150 rad/s: fault lines below the fundamental", "yes",
                 f"{tB150[1]:.3g} vs {fB150:.3g} m", tB150[1] < fB150))

    # Figs. 16-19: time-frequency maps
    tf_rows = {}
    for fig, loc, speeds_tf in (("16", "none", (100.0, 150.0, 200.0)), ("18", "A", (100.0, 150.0, 200.0)),
                                ("19", "B", (100.0, 150.0, 200.0))):
        fig_, axes = plt.subplots(1, 3, figsize=(15, 4))
        for ax, w in zip(axes, speeds_tf):
            res = r.run(loc, w)[0]
            fr = A.fault_frequencies(bearing, w)
            tf = A.stft(np.asarray(res.channels[CHANNEL]), res.sample_rate,
                        window_seconds=min(0.1, 0.5 * res.protocol.record_seconds))
            plots.plot_time_frequency(tf, ax=ax, f_max=20 * fr["f"], shaft_hz=fr["f"],
                                      title=f"SFD {loc}, {w:g} rad/s")
            sel = tf.freqs > 1.5 * fr["f"]
            energy = (tf.amplitude[:, sel] ** 2).mean(axis=0)
            tf_rows[(loc, w)] = tf.freqs[sel][int(np.argmax(energy))] / fr["f"]
        fig_.suptitle(f"Fig. {fig} - time-frequency maps, L = 1 mm", fontsize=10)
        fig_.tight_layout()
        fig_.savefig(out / f"fig{fig}_time_frequency_{loc}.png", dpi=100)
        plt.close(fig_)
    fig17, axes = plt.subplots(1, 5, figsize=(22, 4))
    for ax, w in zip(axes, widths):
        res = r.run("none", 100.0, w)[0]
        fr = A.fault_frequencies(bearing, 100.0)
        tf = A.stft(np.asarray(res.channels[CHANNEL]), res.sample_rate,
                    window_seconds=min(0.1, 0.5 * res.protocol.record_seconds))
        plots.plot_time_frequency(tf, ax=ax, f_max=20 * fr["f"], shaft_hz=fr["f"],
                                  title=f"L = {w * 1e3:g} mm, 100 rad/s")
    fig17.suptitle("Fig. 17 - time-frequency maps over defect width", fontsize=10)
    fig17.tight_layout()
    fig17.savefig(out / "fig17_time_frequency_width.png", dpi=90)
    plt.close(fig17)
    for w, paper, ok in ((100.0, "near 10x f (2f_i+f)", lambda o: 8 <= o <= 12),
                         (150.0, "between 5x and 10x f", lambda o: 5 <= o <= 10),
                         (200.0, "near 5x f (f_i+f)", lambda o: 4 <= o <= 6)):
        o = tf_rows[("none", w)]
        rows.append(("16", f"{w:g} rad/s: energy (above 1.5 f) concentrates", paper, f"{o:.1f}x f", ok(o)))

    # Conclusion 3
    rms = {loc: _fault_rms(r.run(loc, 100.0), 100.0) for loc in ("none", "A", "B")}
    rows.append(("concl. 3", "fault-band vibration: slight decrease with SFD on A, large on B",
                 "A slight, B large", f"none {rms['none']:.3g}, A {rms['A']:.3g}, B {rms['B']:.3g} m",
                 rms["B"] < 0.5 * rms["none"] and rms["A"] < rms["none"] and rms["B"] < rms["A"]))

    report = _write_report(out, rows, quick, r)
    log(f"[{time.perf_counter() - r.start:7.1f} s] wrote {report}")
    return report


def _label_order(label, speed):
    if label is None:
        return float("nan")
    n = m = 0
    s = label.replace("-", "+-")
    for term in filter(None, s.split("+")):
        sign = -1 if term.startswith("-") else 1
        term = term.lstrip("-")
        if term.endswith("f_i"):
            n = sign * int(term[:-3] or 1)
        elif term.endswith("Nf_cage"):
            return float("nan")
        elif term.endswith("f"):
            m = sign * int(term[:-1] or 1)
    return _line(n, m, speed) / (speed / (2 * np.pi))


def _continued(speeds, quick, log, direction):
    """Fig. 6: journal orbit radius [m] at each speed, each run continued from the previous
    speed's final state, going ``up`` or ``down`` (SFD on B, centred spring, 100 um unbalance);
    returned in the order of ``speeds``."""
    from .rotor import centre_damper
    p = paper_parameters(sfd_location="B", defect_width=0.0)
    p = replace(p, "rotor.unbalance_eccentricity", 100e-6)
    order = list(speeds) if direction == "up" else list(speeds)[::-1]
    state, radii = None, []
    for w in order:
        pc = centre_damper(p, w)
        log(f"        Fig. 6 run-{direction} {w:7.1f} rad/s")
        res = simulate(pc, w, progress=False, transient_seconds=0.1 if quick else 0.5,
                       record_seconds=0.05 if quick else 0.2,
                       initial_state="equilibrium" if state is None else state)
        x, y = np.asarray(res.channels["journal_x"]), np.asarray(res.channels["journal_y"])
        radii.append(float(np.max(np.hypot(x - x.mean(), y - y.mean()))))
        state = res.final_state
    return radii if direction == "up" else radii[::-1]


def _write_report(out, rows, quick, runner):
    lines = [
        "# jaxrotor: the paper's Section 3, reproduced",
        "",
        f"Protocol: {'QUICK (transient 0.2 s from the static equilibrium, records >= 0.25 s)' if quick else 'paper (dt = 1e-5 s, 500 transient periods, records >= 1 s)'}; "
        f"signal `{CHANNEL}` (disk, vertical), Hann-windowed amplitude spectra; default parameters of "
        "`jaxrotor.paper_parameters()` (values the paper does not give are assumed, see README).",
        "",
        "| Fig. | claim | paper | simulated | holds |",
        "|---|---|---|---|---|",
    ]
    for fig, claim, paper, sim, holds in rows:
        lines.append(f"| {fig} | {claim} | {paper} | {sim} | {'yes' if holds else 'no'} |")
    held = sum(1 for r in rows if r[4])
    lines += [
        "",
        f"{held} of {len(rows)} statements hold.",
        "",
        "## Where the simulation and the paper differ, and why",
        "",
        "- Absolute amplitudes and which n f_i ± m f line is largest depend on values the paper does "
        "not give: the number of balls (8 assumed), the bearing clearance (5 um), the unbalance "
        "(20 um), the damper journal mass (0.5 kg) and the measured channel. None was tuned to the "
        "paper's numbers; a 'no' in the table is reported as computed.",
        "- The paper's rectangular defect window is used (as in the paper); its load jumps make "
        "fixed-step RK4 first-order accurate at the edges, so small lines carry errors of order "
        "1e-5 relative (README).",
        "- Fig. 6 of the paper is Zhu et al.'s SFD rotor, whose parameters are not given; here the "
        "damper-on-B rotor with a centred spring and a 100 um unbalance is run up and down.",
        "- Eq. 18 shares the static load between the bearings by path stiffness, so the damper side "
        "carries less weight than a half-and-half split would give.",
        "",
        f"Cases run concurrently on {len(runner.devices)} device(s); run outside that plan: "
        f"{len(runner.outside_plan)}. Wall time {time.perf_counter() - runner.start:.0f} s.",
        "",
        "Runs: " + ", ".join(f"{k[0]}/{k[1]:g} rad/s/L={k[2] * 1e3:g} mm" for k in runner.cache
                             if isinstance(k, tuple)),
        "",
    ]
    path = out / "report.md"
    path.write_text("\n".join(lines))
    (out / "report.json").write_text(json.dumps(
        [{"figure": f, "claim": c, "paper": p, "simulated": s, "holds": bool(h)}
         for f, c, p, s, h in rows], indent=1))
    return path
