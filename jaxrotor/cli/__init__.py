"""The ``jaxrotor`` command: a thin layer over the API, one module per subcommand.

    jaxrotor simulate | sweep | design | reproduce | modes | campbell | machine | runup | jump |
    identify | uncertainty | diagnose
    [flags]
    (jaxrotor SUBCOMMAND --help)

Before any JAX computation it makes the process set-up of :func:`jaxrotor.runtime.setup` (float64,
one XLA:CPU kernel per time-stepping loop, JAX's persistent compilation cache unless
``--no-compile-cache``; for ``sweep`` and ``reproduce`` one XLA:CPU device per core). Every flag is
checked before anything is computed.

Exit status: 0 on success; 2 for bad flags or parameters (one line naming the flag, its value and
what is allowed); 1 if a simulation diverged or an unexpected error occurred (one line; the
traceback with ``--debug``); 130 on Ctrl-C and 143 on SIGTERM (one line saying what finished and
where it is).
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import warnings

from jaxrotor.cli import (
    _common,
    campbell,
    design,
    diagnose,
    identify,
    jump,
    machine,
    modes,
    reproduce,
    runup,
    simulate,
    sweep,
    uncertainty,
)
from jaxrotor.cli._common import (
    ArgumentParser,
    Status,
    Terminated,
    UsageError,
    eprint,
    join_negative_values,
)

SUBCOMMANDS = (
    simulate,
    reproduce,
    sweep,
    design,
    modes,
    campbell,
    machine,
    runup,
    jump,
    identify,
    uncertainty,
    diagnose,
)


def _version() -> str:
    from jaxrotor import __version__

    return __version__


def parser() -> ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "--debug", action="store_true", help="show the Python traceback of an unexpected error"
    )
    common.add_argument(
        "--no-compile-cache",
        action="store_true",
        help="do not keep compiled programs in the persistent cache "
        "(~/.cache/jaxrotor/jax, or $XDG_CACHE_HOME/jaxrotor/jax)",
    )
    p = ArgumentParser(
        prog="jaxrotor",
        description="Rotor / ball-bearing / squeeze-film-damper simulation with an inner-race "
        "defect (Zhang et al.), in JAX. SI units: m, s, rad/s, N, Hz.",
    )
    p.add_argument("--version", action="version", version=f"jaxrotor {_version()}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=ArgumentParser)
    for module in SUBCOMMANDS:
        module.add_parser(sub, common)
    return p


def console() -> None:
    """The ``jaxrotor`` executable: :func:`main`, then the exit. After Ctrl-C or SIGTERM the
    process ends at once (``os._exit``, once the last line is out): a batch still running in
    XLA's threads would otherwise hold the interpreter's shutdown for seconds. Every file is
    written atomically before that, so nothing is lost that had finished."""
    code = main()
    if code in (130, 143):
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


def _on_sigterm(signum, frame):
    raise Terminated()


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    known = {m.__name__.rpartition(".")[2] for m in SUBCOMMANDS}
    said = next((a for a in argv if not a.startswith("-")), None)
    try:
        args = parser().parse_args(join_negative_values(argv))
    except UsageError as err:
        eprint(f"jaxrotor{' ' + said if said in known else ''}: error: {err}")
        return 2
    except SystemExit as done:  # --help, --version
        return int(done.code or 0)
    args.argv, args.status, args.out_folder = argv, Status(), None
    name = f"jaxrotor {args.command}"
    _common.PREFIX = name
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        return _run(args, name)
    finally:
        signal.signal(signal.SIGTERM, previous)


# numpy's BLAS on one thread, set before numpy loads (the user's own setting wins): the lattice
# fits' matrices are a few hundred wide, and the BLAS threads, which wait for work by spinning,
# took the cores from the time stepping (`jaxrotor reproduce`: 62 s against 69 s, measured)
BLAS_THREADS = {"OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _run(args, name: str) -> int:
    for var, value in BLAS_THREADS.items():
        os.environ.setdefault(var, value)
    try:  # JAX is imported here, after the arguments are checked (3 s): Ctrl-C here is one line
        from jaxrotor import runtime
        from jaxrotor.errors import (
            InvalidStart,
            MissingExtra,
            ParameterError,
            RecordError,
            SimulationDiverged,
        )
        from jaxrotor.runs.simulate import PlausibilityWarning
    except KeyboardInterrupt:
        eprint(f"{name}: interrupted (Ctrl-C) while starting up; nothing written")
        return 130
    try:
        try:
            runtime.setup(
                spread_cores=getattr(args, "spread_cores", False),
                cpu_devices=getattr(args, "cpu_devices", None),
                compilation_cache=not args.no_compile_cache,
            )
        except ValueError as err:
            raise UsageError(f"--cpu-devices: {err}") from None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PlausibilityWarning)  # the commands print them
            return args.run(args)
    except (UsageError, ParameterError, RecordError, InvalidStart, MissingExtra) as err:
        _left(args)
        eprint(f"{name}: error: {err}")
        return 2
    except SimulationDiverged as err:
        eprint(f"{name}: {err}; {_left(args)}")
        return 1
    except BrokenPipeError:  # the reader of stdout went away (e.g. `| head`): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no error at exit
        return 0
    except KeyboardInterrupt:
        eprint(f"{name}: interrupted (Ctrl-C): {_stopped(args)}")
        return 130
    except Terminated:
        eprint(f"{name}: terminated (SIGTERM): {_stopped(args)}")
        return 143
    except Exception as err:
        if args.debug:
            raise
        eprint(
            f"{name}: unexpected error: {type(err).__name__}: {err} ({_left(args)}; rerun "
            "with --debug for the traceback)"
        )
        return 1


def _left(args) -> str:
    """Remove the output folder if this run created it and left it empty; say what is left."""
    if args.out_folder is None:
        return "nothing written"
    left = args.out_folder.cleanup()
    return f"left {left} file(s) in {args.out_folder.path}" if left else "nothing written"


def _stopped(args) -> str:
    status: Status = args.status
    tail = (
        "rerun the same command to resume"
        if status.resumable
        else "rerun the same command to start again"
    )
    return f"{status.text}; {_left(args)}; {tail}"
