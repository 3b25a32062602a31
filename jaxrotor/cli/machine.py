"""``jaxrotor machine FILE``: print a machine file's machine and draw it as machine.png."""

from __future__ import annotations

import argparse
from pathlib import Path

from jaxrotor.cli._common import OutputFolder, non_negative

HELP = "print a machine file's machine (nodes, elements, mass, supports, first modes) and draw it"


def add_parser(sub, common) -> None:
    p = sub.add_parser(
        "machine",
        help=HELP,
        parents=[common],
        description="Read a machine file (TOML, SI units; docs/machine.md), print its nodes, "
        "elements, total mass, degrees of freedom, supports and first modes at --speed, and "
        "draw it as machine.png (shaft profile, disks, bearings, dampers, node numbers).",
    )
    p.add_argument("file", type=Path, help="the machine file (.toml)")
    p.add_argument(
        "--speed",
        type=non_negative("rad/s"),
        default=None,
        help="speed of the modes listed [rad/s] (default 0, or 100 with an EHL ball bearing: "
        "its film needs entrainment)",
    )
    p.add_argument("--modes", type=int, default=6, help="how many modes to list")
    p.add_argument("--out", type=Path, default=Path("results") / "machine", help="output folder")
    p.set_defaults(run=run)


def describe(machine) -> list[str]:
    """The lines that say what a machine is made of."""
    import numpy as np

    from jaxrotor.model import components as comp
    from jaxrotor.model import machine as mc

    lay = mc.layout(machine)
    names = mc.node_names(machine)
    mats = mc.linear_matrices(machine, 0.0)
    m = np.asarray(mats.mass)
    tx = np.zeros(lay.n_dof)
    for i in range(len(lay.sizes)):
        tx[lay.translation(i)[0]] = 1.0
    total = float(tx @ m @ tx)
    z = mc.node_positions(machine)
    lines = [
        f"machine: {machine.name}",
        f"  nodes: {machine.shaft_nodes} shaft (x, y, theta_x, theta_y), "
        f"{len(machine.point_nodes)} point (x, y): {', '.join(machine.point_nodes) or '-'}",
        f"  degrees of freedom: {lay.n_dof}; total mass {total:.4g} kg; gravity "
        f"({float(machine.gravity_x):g}, {float(machine.gravity_y):g}) m/s^2",
    ]
    if machine.elements:
        lines.append(f"  shaft: {len(machine.elements)} Timoshenko elements, {z[-1]:.4g} m long")
        for e in machine.elements:
            lines.append(
                f"    element {e.node}-{e.node + 1}: z {z[e.node]:.4g}..{z[e.node + 1]:.4g} m, "
                f"d_o {float(e.outer_diameter) * 1e3:.4g} mm, "
                f"d_i {float(e.inner_diameter) * 1e3:.4g} mm, {float(e.mass()):.4g} kg"
            )
    for d in machine.disks:
        lines.append(
            f"  disk at node {d.node}: {float(d.mass):.4g} kg, I_d {float(d.diametral_inertia):.4g}"
            f" kg m^2, I_p {float(d.polar_inertia):.4g} kg m^2, unbalance "
            f"{float(d.unbalance):.3g} kg m"
        )
    for p in machine.masses:
        lines.append(f"  mass at {names[p.node]}: {float(p.mass):.4g} kg")
    where = lambda n: "ground" if n == comp.GROUND else names[n]
    for s in machine.springs:
        lines.append(
            f"  spring {where(s.node)}-{where(s.other)}: {float(s.stiffness):.4g} N/m, "
            f"{float(s.damping):.4g} N s/m"
        )
    for s in machine.supports:
        lines.append(f"  {s.description(where)}")
    return lines


def run(args: argparse.Namespace) -> int:
    from jaxrotor import plots
    from jaxrotor.files import save_figure
    from jaxrotor.model import machine as mc
    from jaxrotor.model import machine_file

    machine = machine_file.load(args.file)
    for line in describe(machine):
        print(line)
    if args.speed is None:
        ehl = any(s.contact_law() == "ehl" for s in machine.supports)
        args.speed = 100.0 if ehl else 0.0
    lin, found = mc.machine_modes(machine, args.speed)
    table = mc.modes_table(lin, found, args.modes)
    print(f"  first modes at {args.speed:g} rad/s ({table['speed_rpm']:.5g} rpm):")
    for i, row in enumerate(table["modes"], 1):
        print(
            f"    {i:2d} {row['frequency_hz']:10.3f} Hz {row['frequency_rad_s']:10.2f} rad/s "
            f"zeta {row['damping_ratio']:7.4f} log dec {row['log_decrement']:7.4f} "
            f"{row['whirl']:>9} {row['dominant']}"
        )
    args.out_folder = OutputFolder(args.out)
    fig, ax = plots.new_figure(figsize=(10, 4.5))
    plots.plot_machine(machine, ax=ax)
    fig.tight_layout()
    save_figure(fig, args.out / "machine.png")
    print(f"jaxrotor machine: wrote machine.png in {args.out}")
    return 0
