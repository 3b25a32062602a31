"""``jaxrotor reproduce``: the paper's study, its figures and a claim-by-claim report."""

from __future__ import annotations

import argparse
from pathlib import Path

from jaxrotor.cli._common import OutputFolder, UsageError, counting, eprint
from jaxrotor.model.choices import PROTOCOL, TRANSIENT_RULES

HELP = "reproduce the paper's study (Figs. 5-19) and write report.md"


def add_parser(sub, common) -> None:
    rep = sub.add_parser(
        "reproduce",
        help=HELP,
        parents=[common],
        description="Run every case of the paper's Sec. 3 (dt = 1e-5 s from the static "
        "equilibrium; the settled transient and a record that resolves the defect's lattice of "
        "lines, or --transient paper: 500 periods and 1 s), write the figures and report.md "
        "comparing each of the paper's numbers with the simulation, each verdict with the "
        "uncertainty of the line amplitudes it reads.",
    )
    rep.add_argument(
        "--out",
        type=Path,
        default=Path("results") / "reproduce",
        help="output folder",
    )
    rep.add_argument(
        "--transient",
        choices=TRANSIENT_RULES,
        default=PROTOCOL.transient,
        help="settled (the default: the slowest linear mode decayed by 1e-6, records of 90 shaft "
        "periods that resolve the lattice) or paper (500 periods, records of 1 s)",
    )
    rep.add_argument(
        "--cpu-devices",
        type=counting(1),
        default=None,
        metavar="N",
        help="on a CPU, run N cases at once, on N threads (default: one per core; "
        "with XLA_FLAGS setting the host device count, one per device)",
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

    from jaxrotor.study import reproduce

    if args.workers is not None and args.scheduler != "local":
        raise UsageError(f"--workers = {args.workers}: allowed only with --scheduler local")
    args.out_folder = OutputFolder(args.out)
    args.status.text = "the study's runs were not finished; no figure written yet"
    with contextlib.ExitStack() as stack:
        client = None
        if args.scheduler is not None:
            from jaxrotor.runs import distributed

            client = stack.enter_context(distributed.connect(args.scheduler, workers=args.workers))
        report = reproduce(args.out, progress=eprint, client=client, transient=args.transient)
    print(f"jaxrotor reproduce: wrote the figures and {report}")
    return 0
