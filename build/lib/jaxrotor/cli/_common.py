"""What every subcommand shares: flag types, number lists, error reporting and progress printing."""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np


def eprint(*parts) -> None:
    print(*parts, file=sys.stderr, flush=True)


class UsageError(ValueError):
    """A bad flag value found after parsing (exit status 2); the message names the flag."""


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (value > 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0")
    return value


def non_negative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (value >= 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number >= 0")
    return value


def number_list(text: str, flag: str) -> list[float]:
    """'START:STOP:COUNT' (COUNT evenly spaced values, both ends included) or 'a,b,c'."""
    text = text.strip()
    try:
        if text.count(":") == 2:
            a, b, n = text.split(":")
            count = int(n)
            if count < 1:
                raise ValueError
            values = [float(v) for v in np.linspace(float(a), float(b), count)]
        else:
            values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UsageError(
            f"{flag} = {text!r}: expected START:STOP:COUNT (e.g. 50:250:21) or a "
            "comma-separated list of numbers"
        ) from None
    if not values:
        raise UsageError(f"{flag} = {text!r}: no values")
    return values


class ProgressPrinter:
    """Prints :class:`jaxrotor.simulate.SimulationProgress` events to stderr, at most every
    ``every`` seconds: a line before compiling, then the share done and, once the rate is steady,
    the time left. The first chunk's rate includes compilation, so the estimate starts after it
    (and after at least 2 s of steady running)."""

    def __init__(self, every: float = 2.0):
        self.every = every
        self.last = -float("inf")
        self.mark = None  # (time, steps) after the first chunk: the steady rate starts there

    def __call__(self, event) -> None:
        if event.phase == "setup":
            eprint("jaxrotor: building the model and compiling it ...")
            return
        now = time.perf_counter()
        if self.mark is None:
            self.mark = (now, event.steps_done)
            return
        done = event.steps_done >= event.steps_total
        if now - self.last < self.every and not done:
            return
        self.last = now
        frac = event.steps_done / max(event.steps_total, 1)
        t0, s0 = self.mark
        line = (
            f"jaxrotor: {event.phase:9s} {100 * frac:5.1f}%  {event.steps_done:.2e}/"
            f"{event.steps_total:.2e} steps, {event.elapsed_s:6.1f} s elapsed"
        )
        if done:
            line += ", done"
        elif now - t0 >= 2.0 and event.steps_done > s0:
            rate = (event.steps_done - s0) / (now - t0)
            line += f", ~{(event.steps_total - event.steps_done) / rate:.0f} s left"
        eprint(line)


def print_sweep_progress(event) -> None:
    """Prints a :class:`jaxrotor.sweeps.SweepProgress` event (ETA after the first batch, which
    includes compilation)."""
    line = (
        f"jaxrotor sweep: batch {event.batch}/{event.n_batches} ({event.cases_done}/"
        f"{event.cases_total} cases, {event.failed} failed), {event.elapsed_s:.1f} s elapsed"
    )
    if 1 < event.batch < event.n_batches:
        per_batch = event.elapsed_s / event.batch
        line += f", ~{per_batch * (event.n_batches - event.batch):.0f} s left"
    eprint(line)
