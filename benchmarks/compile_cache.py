"""Time to the first progress line of ``jaxrotor simulate``, a first run against a second one
that finds its compiled programs in the persistent compilation cache.

    python benchmarks/compile_cache.py

Each run is a fresh process with the same command (the default case) and a cache folder that is
empty before the first run (XDG_CACHE_HOME points at a temporary folder); the clock starts when
the process is started and stops at the first line that reports a share of the RK4 steps done.
A third run with ``--no-compile-cache`` is the baseline without a cache.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time


def first_progress_line(env, *extra) -> tuple[float, float]:
    """(seconds to the first progress line, seconds to the end) of one ``jaxrotor simulate``."""
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "jaxrotor.cli", "simulate", "--out", out, "--no-plot", *extra]
        start = time.perf_counter()
        proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True, env=env)
        assert proc.stderr is not None
        first = None
        for line in proc.stderr:
            if first is None and "%" in line and "steps" in line:
                first = time.perf_counter() - start
        proc.wait()
        assert proc.returncode == 0 and first is not None
        return first, time.perf_counter() - start


def main():
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, XDG_CACHE_HOME=cache)
        cold = first_progress_line(env)
        warm = first_progress_line(env)
        none = first_progress_line(env, "--no-compile-cache")
    print("jaxrotor simulate (the default case), seconds from process start:")
    print(
        f"  first run, empty cache:   first progress line {cold[0]:5.2f} s, done {cold[1]:5.2f} s"
    )
    print(
        f"  second run, same cache:   first progress line {warm[0]:5.2f} s, done {warm[1]:5.2f} s"
    )
    print(
        f"  --no-compile-cache:       first progress line {none[0]:5.2f} s, done {none[1]:5.2f} s"
    )
    print(f"  second / first, to the first progress line: {warm[0] / cold[0]:.2f}")


if __name__ == "__main__":
    main()
