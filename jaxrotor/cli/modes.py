"""``jaxrotor modes``: natural frequencies, damping ratios and whirl of the linearised system."""

from __future__ import annotations

import argparse
import json

from jaxrotor.cli._common import (
    add_film_flag,
    add_machine_flag,
    damper_model_kwargs,
    eprint,
    non_negative,
)
from jaxrotor.model.choices import CONTACT_LAWS, SFD_LOCATIONS

HELP = "natural frequencies, damping ratios, whirl and mode shapes at one speed"


def add_layout_flags(parser) -> None:
    """``--sfd`` and ``--contact-law``, shared with ``campbell``."""
    parser.add_argument(
        "--sfd",
        choices=SFD_LOCATIONS,
        default="none",
        help="squeeze-film damper under bearing A, B (the one with the paper's defect) or none",
    )
    parser.add_argument(
        "--contact-law",
        choices=CONTACT_LAWS,
        default="ehl",
        help="ball contact: Hertz with EHL films in series (paper) or dry Hertz (speed 0 too)",
    )
    add_film_flag(parser)
    parser.add_argument(
        "--centre-damper",
        action="store_true",
        help="offset the retainer spring so the static journal sits at the centre",
    )


def add_parser(sub, common) -> None:
    p = sub.add_parser(
        "modes",
        help=HELP,
        parents=[common],
        description="Linearise the healthy machine about its static equilibrium at --speed "
        "(bearing tangent stiffness with the EHL film and centrifugal load, the pi-film's "
        "damping averaged over velocity directions; docs/model.md §6) and print its damped "
        "modes sorted by frequency.",
    )
    p.add_argument("--speed", type=non_negative("rad/s"), default=100.0, help="shaft speed [rad/s]")
    add_layout_flags(p)
    add_machine_flag(p)
    p.add_argument("--json", action="store_true", help="print one JSON object (key 'modes')")
    p.set_defaults(run=run)


def layout_parameters(args, speed: float):
    import jaxrotor

    params = jaxrotor.paper_parameters(
        sfd_location=args.sfd, contact_law=args.contact_law, **damper_model_kwargs(args)
    )
    if args.centre_damper:
        params = jaxrotor.centre_damper(params, max(speed, 1e-9))
    return params


def run(args: argparse.Namespace) -> int:
    """The modes at --speed of the paper's rig (the layout flags) or of ``--machine FILE``
    (:func:`jaxrotor.model.machine.machine_modes`), with log decrement, whirl and the undamped
    natural frequency beside the damped one."""
    from jaxrotor.cli._common import machine_from_args
    from jaxrotor.files import json_ready
    from jaxrotor.model import machine as mc

    machine, _ = machine_from_args(args, lambda a: layout_parameters(a, a.speed))
    lin, found = mc.machine_modes(machine, args.speed)
    table = {
        "machine": machine.name,
        "file": None if args.machine is None else str(args.machine),
        **mc.modes_table(lin, found),
    }
    if args.json:
        print(json.dumps(json_ready(table), indent=2))
        return 0
    print(f"jaxrotor modes: {machine.name}, {args.speed:g} rad/s ({table['speed_rpm']:.5g} rpm)")
    print(
        f"{'mode':>4} {'damped [Hz]':>12} {'[rad/s]':>10} {'undamped [rad/s]':>17} "
        f"{'zeta':>8} {'log dec':>8} {'whirl':>9}  dominant"
    )
    for i, row in enumerate(table["modes"], 1):
        print(
            f"{i:4d} {row['frequency_hz']:12.3f} {row['frequency_rad_s']:10.2f} "
            f"{row['undamped_frequency_rad_s']:17.2f} {row['damping_ratio']:8.4f} "
            f"{row['log_decrement']:8.4f} {row['whirl']:>9}  {row['dominant']}"
        )
    if len(found.modes.overdamped):
        eprint(f"overdamped eigenvalues [1/s]: {[float(x) for x in found.modes.overdamped]}")
    return 0
