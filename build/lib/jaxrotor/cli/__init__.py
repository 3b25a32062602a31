"""The ``jaxrotor`` command: a thin layer over the API, one module per subcommand.

    jaxrotor simulate | sweep | design | reproduce [flags]   (jaxrotor SUBCOMMAND --help)

Before any JAX computation it makes the process set-up of :func:`jaxrotor.runtime.setup`
(float64, one XLA:CPU kernel per time-stepping loop; for ``sweep`` and ``reproduce`` one XLA:CPU
device per core). Exit status: 0 on success, 2 for bad flags or parameters, 1 if a simulation
diverged.
"""

from __future__ import annotations

import argparse
import sys

from . import design, reproduce, simulate, sweep

SUBCOMMANDS = (simulate, reproduce, sweep, design)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="jaxrotor",
        description="Rotor / ball-bearing / squeeze-film-damper simulation with an inner-race "
        "defect (Zhang et al.), in JAX. SI units: m, s, rad/s, N, Hz.",
    )
    sub = p.add_subparsers(dest="command", required=True)
    for module in SUBCOMMANDS:
        module.add_parser(sub)
    return p


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser().parse_args(argv)
    args.argv = argv
    from .. import runtime
    from ._common import eprint

    try:
        runtime.setup(
            spread_cores=getattr(args, "spread_cores", False),
            cpu_devices=getattr(args, "cpu_devices", None),
        )
    except ValueError as err:
        eprint(f"jaxrotor {args.command}: error: --cpu-devices: {err}")
        return 2
    return args.run(args)
