"""What every subcommand shares: the parser, flag types, number lists, the output folder, the run's
status for interruption messages, and progress printing."""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from pathlib import Path

from jaxrotor.model.choices import FILM_MODELS

# "jaxrotor COMMAND", set by jaxrotor.cli.main once the command is known: every line a command
# prints starts with it
PREFIX = "jaxrotor"


def eprint(*parts) -> None:
    print(*parts, file=sys.stderr, flush=True)


class UsageError(ValueError):
    """A bad flag or flag value (exit status 2); the message names the flag, the value and what
    is allowed."""


class Terminated(BaseException):
    """SIGTERM, raised where the process is so that cleanup runs (exit status 143)."""


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Each default shown once: not when it is None or False, nor when the help already says
    what the default is."""

    def _get_help_string(self, action):
        text = action.help or ""
        if action.default in (None, False, argparse.SUPPRESS) or "default" in text.lower():
            return text
        return super()._get_help_string(action)


class ArgumentParser(argparse.ArgumentParser):
    """argparse with every default shown in ``--help`` and errors raised as :class:`UsageError`
    (the command prints them on one line instead of argparse's usage block)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):  # pyright: ignore[reportIncompatibleMethodOverride]
        if "(choose from " in message:  # argparse's choices: say "allowed", as every message does
            message = message.replace(" (choose from ", "; allowed: ").removesuffix(")")
        raise UsageError(f"{message} (see {self.prog} --help)")


RPM = 2 * math.pi / 60  # rad/s per rpm


def speed_in_rad_s(text: str) -> float:
    """A speed as given: a number [rad/s], or with the unit written after it, ``12000rpm`` or
    ``1256.6rad/s`` (spaces allowed). Raises ValueError if it is not one."""
    t = text.strip().lower().replace(" ", "")
    if t.endswith("rpm"):
        return float(t[:-3]) * RPM
    return float(t.removesuffix("rad/s"))


def _number(text: str, allowed: str, ok, speed: bool = False) -> float:
    try:
        value = speed_in_rad_s(text) if speed else float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number; allowed: {allowed}") from None
    if not (math.isfinite(value) and ok(value)):
        raise argparse.ArgumentTypeError(f"{text!r} is out of range; allowed: {allowed}")
    return value


def positive(unit: str = ""):
    """A flag type: a finite number > 0 (in ``unit``; a speed in rad/s may be given in rpm,
    ``12000rpm``)."""
    speed = unit == "rad/s"
    allowed = f"a finite number > 0{' ' + unit if unit else ''}" + (
        " (or NUMBERrpm)" if speed else ""
    )

    def parse(text: str) -> float:
        return _number(text, allowed, lambda v: v > 0, speed)

    parse.__name__ = "number"
    return parse


def non_negative(unit: str = ""):
    """A flag type: a finite number >= 0 (in ``unit``; a speed may be given in rpm)."""
    speed = unit == "rad/s"
    allowed = f"a finite number >= 0{' ' + unit if unit else ''}" + (
        " (or NUMBERrpm)" if speed else ""
    )

    def parse(text: str) -> float:
        return _number(text, allowed, lambda v: v >= 0, speed)

    parse.__name__ = "number"
    return parse


def counting(least: int = 1):
    """A flag type: an integer >= ``least``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not an integer; allowed: an integer >= {least}"
            ) from None
        if value < least:
            raise argparse.ArgumentTypeError(
                f"{text!r} is out of range; allowed: an integer >= {least}"
            )
        return value

    parse.__name__ = "integer"
    return parse


def add_machine_flag(parser) -> None:
    """``--machine FILE``: a machine file (TOML, docs/machine.md) instead of the paper's machine."""
    parser.add_argument(
        "--machine",
        type=Path,
        default=None,
        metavar="FILE",
        help="a machine file (TOML, SI units; docs/machine.md) instead of the paper's machine "
        "(examples/machines/paper.toml); the flags that place the paper's parts (--sfd, "
        "--n-balls, --defect) are then refused, the model flags (--contact-law, "
        "--defect-width, --film, ...) edit the file's bearings and dampers",
    )


def given_flags(args, flags) -> list[str]:
    """Those of ``flags`` the command line gave (``--flag`` or ``--flag=...``)."""
    return [f for f in flags if any(a == f or a.startswith(f + "=") for a in args.argv)]


def refuse_beside_machine(args, flags, why: str) -> None:
    """UsageError naming each of ``flags`` the command line gave (``--flag`` or ``--flag=...``)
    beside ``--machine``: they describe the paper's machine, which the file replaces."""
    given = given_flags(args, flags)
    if given:
        raise UsageError(f"{', '.join(given)} with --machine: {why}")


# the flags that place the paper's parts: a machine file says where its own are
PAPER_LAYOUT_FLAGS = ("--sfd", "--n-balls", "--defect", "--centre-damper")
# the model flags a machine file's supports take: (flag, field path, what the machine needs)
MODEL_FLAGS = (
    ("--contact-law", "bearing.contact_law", "contact_law", "ball bearing"),
    ("--ehl-table", "bearing.ehl_table", "ehl_table", "ball bearing"),
    ("--defect-profile", "defects.profile", "defect_profile", "defect"),
    ("--defect-width", "defects.width", "defect_width", "defect"),
    ("--film", "damper.film", "film", "damper"),
    ("--fluid-inertia", "damper.inertia", "fluid_inertia", "damper"),
    ("--end-seal", "damper.end_seal", "end_seal", "damper"),
)


def machine_from_args(args, paper_from_args):
    """(the machine the command runs, the paper's parameters it was built from or None):
    without --machine the paper's rig (:func:`jaxrotor.model.machines.paper`, which is
    examples/machines/paper.toml) with the parameters ``paper_from_args(args)`` (the command's
    flags); with it the file, the model flags given on the command line applied to every
    support that has the part (UsageError where none has) and the paper's layout flags
    refused."""
    from jaxrotor.model import machine as mc
    from jaxrotor.model import machines

    if args.machine is None:
        params = paper_from_args(args)
        return machines.paper(params), params
    refuse_beside_machine(
        args,
        PAPER_LAYOUT_FLAGS,
        "they place the paper's damper, balls and defects; a machine file places its own "
        "(docs/machine.md: [[damper]], [[bearing]], [[bearing.defect]], spring_preload)",
    )
    machine = load_machine(args)
    wanted = {
        path: (flag, need, getattr(args, attr))
        for flag, path, attr, need in MODEL_FLAGS
        if flag in given_flags(args, [f for f, *_ in MODEL_FLAGS])
    }
    machine, missing = mc.with_model(machine, {p: v for p, (_, _, v) in wanted.items()})
    for path in sorted(missing):
        flag, need, _ = wanted[path]
        raise UsageError(f"{flag} with --machine {args.machine}: the machine has no {need}")
    mc.validate(machine)
    return machine, None


def load_machine(args):
    """The machine of ``--machine`` (:func:`jaxrotor.model.machine_file.load`)."""
    from jaxrotor.model import machine_file

    return machine_file.load(args.machine)


def add_transient_flags(parser, slowest: bool = False) -> None:
    """--transient settled|paper, or a transient in periods or seconds (one of the three)."""
    from jaxrotor.model.choices import PROTOCOL, TRANSIENT_RULES

    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "--transient",
        choices=TRANSIENT_RULES,
        default=PROTOCOL.transient,
        help="discarded transient: settled (until the slowest mode of the linearised system has "
        "decayed by 1e-6, at most 500 periods; the default) or paper (500 shaft periods)",
    )
    group.add_argument(
        "--transient-periods",
        type=non_negative("shaft periods"),
        default=None,
        help="discarded transient in shaft periods" + (" of the slowest speed" if slowest else ""),
    )
    group.add_argument(
        "--transient-seconds", type=non_negative("s"), default=None, help="discarded transient [s]"
    )


def add_record_flag(parser) -> None:
    """--record SECONDS (default: the record that resolves the defect's lattice of lines after a
    settled transient, the paper's 1 s after --transient paper or a given transient)."""
    parser.add_argument(
        "--record",
        type=positive("s"),
        default=None,
        help="recorded time [s] (default: with the settled transient, the record that resolves "
        "the defect's lattice of lines, 90 shaft periods for the paper's bearing, at least 1 s; "
        "otherwise the paper's 1 s)",
    )


def record_from_args(args, bearing, speeds, kinds=("inner",)) -> float:
    """The record [s] the flags ask for at ``speeds`` [rad/s] (the slowest's, for a sweep)."""
    from jaxrotor.lines.lattice import resolving_record
    from jaxrotor.model.choices import PROTOCOL

    if args.record is not None:
        return float(args.record)
    if args.transient_used.rule != "settled":
        return PROTOCOL.record_seconds
    return resolving_record(bearing, min(float(s) for s in speeds), kinds or ("inner",))


def transient_from_args(args, system, speeds):
    """The :class:`jaxrotor.linear.settling.Transient` the flags ask for, for ``system`` (parameters
    or a machine) at ``speeds`` [rad/s]: a settled one is the longest of the speeds', a paper
    one the slowest speed's 500 periods."""
    from jaxrotor.linear import settling

    speeds = [float(s) for s in speeds]
    slowest = min(speeds)
    if args.transient_periods is not None or args.transient_seconds is not None:
        return settling.given_transient(slowest, args.transient_periods, args.transient_seconds)
    if args.transient == "paper":
        return settling.paper_transient(slowest)
    return settling.settled_over(system, speeds)


def add_film_flag(parser) -> None:
    """``--film pi|full`` (:data:`jaxrotor.model.params.FILM_MODELS`), ``--fluid-inertia`` and
    ``--end-seal``: the damper's model, shared by every subcommand that builds a damper."""
    parser.add_argument(
        "--film",
        choices=FILM_MODELS,
        default="pi",
        help="damper film: the pi-film (cavitated half film, the paper's) or the full 2 pi film",
    )
    parser.add_argument(
        "--fluid-inertia",
        action="store_true",
        help="the damper film's fluid inertia (an added mass and the axial convective term; "
        "docs/model.md §12); off in the paper's lubrication theory",
    )
    parser.add_argument(
        "--end-seal",
        type=non_negative("-"),
        default=0.0,
        help="damper end-seal coefficient sigma_e: the seal pressure over the film's centre "
        "pressure (0 = open ends, the paper's)",
    )


def damper_model_kwargs(args) -> dict:
    """The ``paper_parameters`` keywords of ``--film``, ``--fluid-inertia`` and ``--end-seal``."""
    return {
        "sfd_film": args.film,
        "sfd_inertia": args.fluid_inertia,
        "sfd_end_seal": args.end_seal,
    }


DEFECT_SPEC_KEYS = {"width": "m", "depth": "m", "angle": "rad", "ball": "index"}


def add_defect_flag(parser) -> None:
    """``--defect KIND[@BEARING][,key=value...]``, repeatable (the defects of a run)."""
    parser.add_argument(
        "--defect",
        action="append",
        default=None,
        metavar="KIND[@BEARING][,KEY=VALUE]",
        help="a defect: KIND inner (the paper's), outer or ball, on bearing A or B (default B); "
        "keys width [m] (default --defect-width), depth [m] (default inf), angle [rad] (inner: "
        "the centre at t = 0, default 0; outer: fixed in the housing, default -1.5708 = the "
        "bottom, in the load zone; ball: the pit's spin angle, default 0) and ball (which ball, "
        "default 0). Repeat for several defects, e.g. --defect outer --defect ball@A,width=5e-4. "
        "Default: one inner-race defect on B",
    )


def parse_defect(spec: str, width: float, profile: str):
    """One ``--defect`` value as a :class:`jaxrotor.DefectParams` (``width`` [m] and ``profile``
    the defaults); :class:`UsageError` naming the flag, the value and what is allowed."""
    from jaxrotor.model.params import BEARINGS, DEFECT_KINDS, DefectParams

    head, *pairs = spec.split(",")
    kind, _, bearing = head.partition("@")
    bearing = bearing or "B"
    if kind not in DEFECT_KINDS or bearing not in BEARINGS:
        raise UsageError(
            f"--defect = {spec!r}: allowed KIND[@BEARING] with KIND one of {DEFECT_KINDS} and "
            f"BEARING one of {BEARINGS}, e.g. 'outer' or 'ball@A,width=5e-4'"
        )
    from jaxrotor.model import defects

    values = {"width": width, "depth": math.inf}
    values["angle"] = defects.kind(kind).default_initial_angle
    values["ball"] = 0
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep or key not in DEFECT_SPEC_KEYS:
            raise UsageError(
                f"--defect = {spec!r}: {pair!r} is not KEY=VALUE; allowed keys "
                f"{tuple(DEFECT_SPEC_KEYS)}"
            )
        try:
            values[key] = int(text) if key == "ball" else float(text)
        except ValueError:
            unit = DEFECT_SPEC_KEYS[key]
            raise UsageError(
                f"--defect = {spec!r}: {key} = {text!r} is not a number; allowed: "
                + ("an integer ball index" if key == "ball" else f"a number [{unit}]")
            ) from None
    return DefectParams(
        width=values["width"],
        depth=values["depth"],
        initial_angle=values["angle"],
        profile=profile,
        kind=kind,
        bearing=bearing,
        ball=values["ball"],
    )


def apply_defects(params, specs, width: float, profile: str):
    """``params`` with the defects of the ``--defect`` values ``specs`` (None: unchanged, the
    paper's one inner-race defect on B)."""
    import dataclasses

    if not specs:
        return params
    defects = [parse_defect(spec, width, profile) for spec in specs]
    return dataclasses.replace(params, defect=defects[0], extra_defects=tuple(defects[1:]))


def describe_defects(params) -> str:
    """'inner@B 1 mm' or 'outer@B 1 mm + ball@A 0.5 mm': the defects, in words, for titles."""
    from jaxrotor.model.params import all_defects

    return " + ".join(
        f"{d.kind}@{d.bearing} {float(d.width) * 1e3:g} mm" for d in all_defects(params)
    )


def parse_ranges(text: str, flag: str, example: str) -> dict:
    """``PATH=LOW:HIGH,...`` as ``{path: (low, high)}`` (``--bounds``, ``--vary``);
    :class:`UsageError` naming ``flag`` for an item that is not of that form."""
    out = {}
    for item in filter(None, text.split(",")):
        path, sep, span = item.partition("=")
        low, sep2, high = span.partition(":")
        try:
            if not (sep and sep2):
                raise ValueError
            out[path] = (float(low), float(high))
        except ValueError:
            raise UsageError(
                f"{flag} = {text!r}: {item!r} is not PATH=LOW:HIGH; allowed e.g. {example}"
            ) from None
    return out


def join_negative_values(argv: list[str]) -> list[str]:
    """``--flag -1e-3`` -> ``--flag=-1e-3``: argparse takes a negative number in scientific
    notation for an option, so the value would be lost ("expected one argument") before its range
    could be checked."""
    out: list[str] = []
    for token in argv:
        prev = out[-1] if out else ""
        if prev.startswith("--") and "=" not in prev and _looks_negative(token):
            out[-1] = f"{prev}={token}"
        else:
            out.append(token)
    return out


def _looks_negative(text: str) -> bool:
    """'-1e-3', '-5', '-.5', '-5,10': a value, not a flag (flags start with a letter)."""
    return len(text) > 1 and text[0] == "-" and (text[1].isdigit() or text[1] == ".")


def number_list(text: str, flag: str) -> list[float]:
    """'START:STOP:COUNT' (COUNT evenly spaced values, both ends included) or 'a,b,c'. For a
    speed flag (``--speeds``...) a trailing ``rpm`` converts every value from rpm to rad/s
    (``1000:6000:11rpm``, ``1000rpm,2000rpm``)."""
    text = text.strip()
    scale = 1.0
    if "speed" in flag and text.lower().replace(" ", "").endswith("rpm"):
        text, scale = text.replace(" ", "")[:-3].replace("rpm", "").replace("RPM", ""), RPM
    try:
        if text.count(":") == 2:
            a, b, n = text.split(":")
            count = int(n)
            if count < 1:
                raise ValueError
            import numpy as np  # here, so that --help and --version need no numpy

            values = [float(v) for v in np.linspace(float(a), float(b), count)]
        else:
            values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UsageError(
            f"{flag} = {text!r}: not a list of numbers; allowed: START:STOP:COUNT (COUNT >= 1 "
            "evenly spaced values, e.g. 50:250:21) or a comma-separated list"
        ) from None
    if not values:
        raise UsageError(f"{flag} = {text!r}: no values")
    if not all(math.isfinite(v) for v in values):
        raise UsageError(f"{flag} = {text!r}: allowed: finite numbers")
    return [v * scale for v in values]


class OutputFolder:
    """The ``--out`` folder, checked before any computation: a folder (not a file) that can be
    created and written. :meth:`cleanup` removes what this run created if it is still empty."""

    def __init__(self, path: Path, flag: str = "--out"):
        self.path = Path(path)
        if self.path.exists() and not self.path.is_dir():
            raise UsageError(f"{flag} = {path} is a file; allowed: a folder (new or existing)")
        missing, p = [], self.path
        while not p.exists():
            missing.append(p)
            p = p.parent
        if not p.is_dir():
            raise UsageError(f"{flag} = {path}: {p} is a file; allowed: a folder (new or existing)")
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            # the nearest folder that exists is the one that refused: say so, not "no such file"
            raise UsageError(
                f"{flag} = {path}: cannot create it: {p} does not allow a new folder "
                f"({err.strerror}); allowed: a folder you can write"
            ) from None
        self.created = missing  # deepest first
        try:
            fd, probe = tempfile.mkstemp(dir=self.path, prefix=".jaxrotor-write-test-")
            os.close(fd)
            os.remove(probe)
        except OSError as err:
            self.cleanup()
            raise UsageError(f"{flag} = {path}: cannot write there ({err.strerror})") from None

    def cleanup(self) -> int:
        """Remove the folders this run created that are still empty; returns how many files
        are left in the output folder."""
        for folder in self.created:
            try:
                folder.rmdir()
            except OSError:
                break
        return sum(f.is_file() for f in self.path.rglob("*")) if self.path.exists() else 0


class Status:
    """What the run has done so far, in words, for the line printed on an interruption."""

    def __init__(self, text: str = "nothing finished yet", resumable: bool = False):
        self.text, self.resumable = text, resumable


class ProgressPrinter:
    """Prints :class:`jaxrotor.runs.simulate.SimulationProgress` events to stderr: a line before
    compiling, then the share done at most every ``every`` seconds and, once the rate is steady,
    the time left. The first chunk's rate includes compilation, so the estimate starts after it
    (and after at least 2 s of steady running). Always keeps ``status`` up to date, even when
    ``quiet``."""

    def __init__(self, status: Status | None = None, every: float = 2.0, quiet: bool = False):
        self.every, self.quiet = every, quiet
        self.status = status or Status()
        self.last = -float("inf")
        self.mark = None  # (time, steps) after the first chunk: the steady rate starts there

    def __call__(self, event) -> None:
        frac = event.steps_done / max(event.steps_total, 1)
        self.status.text = (
            f"{event.phase} {100 * frac:.1f} % done ({event.steps_done:.3g} of "
            f"{event.steps_total:.3g} RK4 steps)"
        )
        if self.quiet:
            return
        if event.phase == "setup":
            eprint(
                f"{PREFIX}: building and compiling the model (kept in the compilation cache for "
                "the next run) ..."
            )
            return
        now = time.perf_counter()
        first = self.mark is None
        if first:
            self.mark = (now, event.steps_done)
        done = event.steps_done >= event.steps_total
        if now - self.last < self.every and not done and not first:
            return
        self.last = now
        line = (
            f"{PREFIX}: {event.phase:9s} {100 * frac:5.1f}%  {event.steps_done:.2e}/"
            f"{event.steps_total:.2e} steps, {event.elapsed_s:6.1f} s elapsed"
        )
        t0, s0 = self.mark or (now, 0)
        if done:
            line += ", done"
        elif now - t0 >= 2.0 and event.steps_done > s0:
            rate = (event.steps_done - s0) / (now - t0)
            line += f", ~{(event.steps_total - event.steps_done) / rate:.0f} s left"
        eprint(line)


def print_sweep_progress(event) -> None:
    """Prints a :class:`jaxrotor.runs.sweeps.SweepProgress` event (the time left once a batch after
    the first, which includes compilation, is done)."""
    line = (
        f"jaxrotor sweep: batch {event.batch}/{event.n_batches} ({event.cases_done}/"
        f"{event.cases_total} cases, {event.failed} failed), {event.elapsed_s:.1f} s elapsed"
    )
    if getattr(event, "workers", None) is not None:
        line += f"; cluster: {event.workers} worker(s), {event.in_flight} batch(es) in flight"
    if 1 < event.batch < event.n_batches:
        per_batch = event.elapsed_s / event.batch
        line += f", ~{per_batch * (event.n_batches - event.batch):.0f} s left"
    eprint(line)


# measured step time of the paper's machine here, rounded up (BENCHMARKS.md: 3.3-4.0 us), for the
# estimate a long run prints before it starts
ESTIMATE_SECONDS_PER_STEP = 4e-6


def available_memory_bytes() -> int | None:
    """MemAvailable of /proc/meminfo [bytes], or the free physical pages; None if unknown."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_request(protocol, n_outputs: int, seconds_per_step: float = ESTIMATE_SECONDS_PER_STEP):
    """Before a run: refuse one whose recorded output cannot fit in the available memory (naming
    the numbers and the flags that shrink it), and say the time of one over about 10 minutes.

    ``n_outputs``: values kept per sample (channels and state). The estimate counts each sample
    twice (the chunks, then the joined record) in float64."""
    steps = protocol.transient_steps + protocol.n_samples * protocol.steps_per_sample
    need = 2 * 8 * n_outputs * protocol.n_samples
    have = available_memory_bytes()
    if have is not None and need > have:
        raise UsageError(
            f"--record = {protocol.record_seconds:g} s at --sample-rate "
            f"{protocol.sample_rate:g} Hz keeps {protocol.n_samples:.3g} samples of {n_outputs} "
            f"values: about {need / 1e9:.3g} GB of memory, and {have / 1e9:.3g} GB is available "
            f"({steps:.3g} RK4 steps); allowed: a shorter --record or a lower --sample-rate"
        )
    seconds = steps * seconds_per_step
    if seconds > 600:
        eprint(
            f"{PREFIX}: note: {steps:.3g} RK4 steps, about {seconds / 60:.0f} min at "
            f"~{seconds_per_step * 1e6:.0f} us a step here, and {need / 1e9:.3g} GB of output"
        )
    return steps
