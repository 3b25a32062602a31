"""jaxrotor's assembled machines against ROSS (the open rotordynamics reference) on the same
rotors: natural frequencies, damped frequencies and logarithmic decrements over speed.

    python -m venv /tmp/rv && /tmp/rv/bin/pip install -e . ross-rotordynamics "plotly<6"
    /tmp/rv/bin/python benchmarks/ross_compare.py

ROSS is not a dependency of jaxrotor, nor of its tests: this benchmark needs it beside
jaxrotor in an environment of its own (ROSS 2.3 needs plotly < 6). Rotors:

- Friswell et al., Example 5.9.1 (examples/machines/friswell_5_9_1.toml): undamped isotropic
  bearings of 1 MN/m, Timoshenko elements with rotary inertia and gyroscopics;
- the same shaft and disks on anisotropic, damped, cross-coupled bearings (kxx 1 MN/m, kyy
  1.5 MN/m, kxy -kyx 0.2 MN/m, cxx 200 N s/m, cyy 300 N s/m), where forward and backward whirl
  and their decrements differ.

Writes ``benchmarks/ross_compare.json``; BENCHMARKS.md gives the table.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SPEEDS_RPM = (0.0, 2000.0, 4000.0)
BEARINGS = {
    "isotropic, undamped (Friswell 5.9.1)": {"kxx": 1e6, "kyy": 1e6},
    "anisotropic, damped, cross-coupled": {
        "kxx": 1e6, "kyy": 1.5e6, "kxy": 0.2e6, "kyx": -0.2e6, "cxx": 200.0, "cyy": 300.0,
    },
}  # fmt: skip
COUNT = 6  # the lowest modes compared (lateral and the torsional one)


def jaxrotor_modes(bearing: dict, speed: float) -> dict:
    from jaxrotor.model import machine as mc
    from jaxrotor.model import machine_file

    text = (ROOT / "examples" / "machines" / "friswell_5_9_1.toml").read_text()
    # torsion = true, as the file says: ROSS's 6-DOF nodes carry the torsional mode too
    head, _, _ = text.partition("[[bearing]]")
    for node in (0, 6):
        head += f'\n[[bearing]]\ntype = "linear"\nnode = {node}\n'
        head += "".join(f"{k} = {v!r}\n" for k, v in bearing.items())
    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
        f.write(head)
    machine = machine_file.load(f.name)
    lin, found = mc.machine_modes(machine, speed)
    table = mc.modes_table(lin, found, COUNT)["modes"]
    return {
        "wd_rad_s": [m["frequency_rad_s"] for m in table],
        "wn_rad_s": [m["undamped_frequency_rad_s"] for m in table],
        "log_dec": [m["log_decrement"] for m in table],
        "whirl": [m["whirl"] for m in table],
    }


def ross_modes(bearing: dict, speed: float) -> dict:
    import ross as rs  # pyright: ignore[reportMissingImports]  (its own environment)

    steel = rs.Material(name="friswell_steel", rho=7810.0, E=211e9, G_s=81.2e9)
    shaft = [
        rs.ShaftElement(L=0.25, idl=0.0, odl=0.05, material=steel, shear_effects=True,
                        rotary_inertia=True, gyroscopic=True)
        for _ in range(6)
    ]  # fmt: skip
    disks = [
        rs.DiskElement.from_geometry(n=2, material=steel, width=0.07, i_d=0.05, o_d=0.28),
        rs.DiskElement.from_geometry(n=4, material=steel, width=0.07, i_d=0.05, o_d=0.35),
    ]
    coefs = {"kxx": 0.0, "kyy": 0.0, "kxy": 0.0, "kyx": 0.0, "cxx": 0.0, "cyy": 0.0} | bearing
    bearings = [rs.BearingElement(n=n, **coefs) for n in (0, 6)]
    rotor = rs.Rotor(shaft, disks, bearings)
    modal = rotor.run_modal(speed=speed, num_modes=4 * COUNT)
    wd, wn, dec = (np.asarray(a, float) for a in (modal.wd, modal.wn, modal.log_dec))
    keep = wd > 1e-6  # the rigid axial motion of ROSS's 6-DOF nodes (no axial support): wd = 0
    order = np.argsort(wd[keep])[:COUNT]
    return {
        "wd_rad_s": wd[keep][order].tolist(),
        "wn_rad_s": wn[keep][order].tolist(),
        "log_dec": dec[keep][order].tolist(),
    }


def main() -> int:
    from jaxrotor import runtime

    runtime.setup()
    import ross  # pyright: ignore[reportMissingImports]

    rows = []
    for name, bearing in BEARINGS.items():
        for rpm in SPEEDS_RPM:
            speed = rpm * 2 * np.pi / 60
            a, b = jaxrotor_modes(bearing, speed), ross_modes(bearing, speed)
            rel = np.abs(np.array(a["wd_rad_s"]) / np.array(b["wd_rad_s"]) - 1)
            dec = np.abs(np.array(a["log_dec"]) - np.array(b["log_dec"]))
            rows.append(
                {"rotor": name, "speed_rpm": rpm, "jaxrotor": a, "ross": b,
                 "max_rel_wd": float(rel.max()), "max_abs_log_dec": float(dec.max())}
            )  # fmt: skip
            print(
                f"{name:38s} {rpm:6.0f} rpm  wd max rel diff {rel.max():.2e}  "
                f"log dec max abs diff {dec.max():.2e}"
            )
            for j in range(COUNT):
                print(
                    f"    {a['wd_rad_s'][j]:9.3f} {b['wd_rad_s'][j]:9.3f} rad/s   "
                    f"{a['log_dec'][j]:8.5f} {b['log_dec'][j]:8.5f}   {a['whirl'][j]}"
                )
    out = {"ross_version": ross.__version__, "rows": rows}
    (ROOT / "benchmarks" / "ross_compare.json").write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
