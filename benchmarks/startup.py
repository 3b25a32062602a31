"""Wall time of the command's answers that need no computation, against the Python start-up
and the JAX import, in one run.

    python benchmarks/startup.py

Each command is a fresh process (``python -m jaxrotor.cli ...``); the figure is the median of 7.
The target (issue 25): ``--version`` and an argument error under 0.5 s.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time

COMMANDS = {
    "python -c pass (baseline)": [sys.executable, "-c", "pass"],
    "python -c 'import jax' (what was imported before)": [sys.executable, "-c", "import jax"],
    "jaxrotor --version": [sys.executable, "-m", "jaxrotor.cli", "--version"],
    "jaxrotor simulate --speed abc": [
        sys.executable,
        "-m",
        "jaxrotor.cli",
        "simulate",
        "--speed",
        "abc",
    ],
    "jaxrotor simulate --help": [sys.executable, "-m", "jaxrotor.cli", "simulate", "--help"],
}


def wall(cmd: list[str], repeats: int = 7) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        subprocess.run(cmd, capture_output=True, check=False)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    for name, cmd in COMMANDS.items():
        print(f"{name:52s} {wall(cmd):6.3f} s")


if __name__ == "__main__":
    main()
