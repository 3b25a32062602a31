"""``jaxrotor reproduce``: the paper's study, its figures and a claim-by-claim report."""

from __future__ import annotations

import argparse
from pathlib import Path

from ._common import OutputFolder, UsageError, counting, eprint

HELP = "reproduce the paper's study (Figs. 5-19) and write report.md"


def add_parser(sub, common) -> None:
    rep = sub.add_parser(
        "reproduce",
        help=HELP,
        parents=[common],
        description="Run every case of the paper's Sec. 3 with its protocol (dt = 1e-5 s, 500 "
        "transient periods), write the figures and report.md comparing each of the "
        "paper's numbers with the simulation. --quick shortens the protocol (CI).",
    )
    rep.add_argument(
        "--out",
        type=Path,
        default=Path("results") / "reproduce",
        help="output folder",
    )
    rep.add_argument(
        "--quick",
        action="store_true",
        help="0.2 s transient from equilibrium, short records, 5 speeds",
    )
    rep.add_argument(
        "--cpu-devices",
        type=counting(1),
        default=None,
        metavar="N",
        help="on a CPU, run N cases at once, one per XLA host device (default: one "
        "per core; ignored when XLA_FLAGS sets the device count)",
    )
    rep.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run the cases as Dask tasks: 'local' (worker processes on this machine) or a "
        "scheduler's address (pip install 'jaxrotor[distributed]'; docs/distributed.md)",
    )
    rep.add_argument(
        "--workers",
        type=counting(1),
        default=None,
        help="with --scheduler local: worker processes, one thread each (default: one per core)",
    )
    rep.set_defaults(run=run, spread_cores=True)


def run(args: argparse.Namespace) -> int:
    import contextlib

    from ..study import reproduce

    if args.workers is not None and args.scheduler != "local":
        raise UsageError(f"--workers = {args.workers}: allowed only with --scheduler local")
    args.out_folder = OutputFolder(args.out)
    args.status.text = "the study's runs were not finished; no figure written yet"
    with contextlib.ExitStack() as stack:
        client = None
        if args.scheduler is not None:
            from .. import distributed

            client = stack.enter_context(distributed.connect(args.scheduler, workers=args.workers))
        report = reproduce(args.out, quick=args.quick, progress=eprint, client=client)
    print(f"jaxrotor reproduce: wrote the figures and {report}")
    return 0
