"""Regenerate ``tests/data/golden.npz``, the end-to-end reference of ``tests/test_golden.py``.

    python tests/data/regenerate_golden.py

Short runs of the paper's model through the public API (float64 and the one-kernel loop option,
``jaxrotor.runtime.setup()``):
each damper layout at 100 rad/s with the paper's rectangular defect (EHL law, fine table), the
dry Hertz law without a damper, and the amplitude spectrum of a longer record. Read
``tests/data/README.md`` before regenerating: the file pins the physics, so a change that moves it
must say why.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import jaxrotor
from jaxrotor.files import save_npz
from jaxrotor.lines import analysis

HERE = Path(__file__).parent
SPEED = 100.0  # rad/s
# (name, sfd location, contact law): 0.005 s transient from the static equilibrium, 0.02 s record
TRAJECTORIES = (
    ("none_ehl", "none", "ehl"),
    ("A_ehl", "A", "ehl"),
    ("B_ehl", "B", "ehl"),
    ("none_hertz", "none", "hertz"),
)
SPECTRUM_RECORD = 0.2  # s, layout none, EHL: the disk's vertical amplitude spectrum


def trajectories() -> dict[str, np.ndarray]:
    out = {}
    for name, location, law in TRAJECTORIES:
        p = jaxrotor.paper_parameters(sfd_location=location, contact_law=law)
        res = jaxrotor.simulate(
            p, SPEED, transient_seconds=0.005, record_seconds=0.02, sample_rate=10_000.0
        )
        names = jaxrotor.model.machine.coordinate_names(jaxrotor.model.machines.paper(p))
        out[f"{name}/positions"] = np.stack([np.asarray(res.channels[n]) for n in names], axis=-1)
        out[f"{name}/bearing_b_force"] = np.stack(
            [np.asarray(res.channels["bearing_b_fx"]), np.asarray(res.channels["bearing_b_fy"])],
            axis=-1,
        )
        out[f"{name}/final_state"] = np.asarray(res.final_state)
    return out


def spectrum() -> dict[str, np.ndarray]:
    p = jaxrotor.paper_parameters()
    res = jaxrotor.simulate(p, SPEED, transient_seconds=0.05, record_seconds=SPECTRUM_RECORD)
    freqs, amps = analysis.amplitude_spectrum(res.channels["disk_y"], res.sample_rate)
    return {"spectrum/frequency_hz": np.asarray(freqs), "spectrum/disk_y_m": np.asarray(amps)}


def golden() -> dict[str, np.ndarray]:
    return {**trajectories(), **spectrum()}


if __name__ == "__main__":
    jaxrotor.runtime.setup()  # as the test suite's conftest.py does
    data = golden()
    save_npz(HERE / "golden.npz", **data)
    print(f"wrote {HERE / 'golden.npz'}: {', '.join(sorted(data))}")
