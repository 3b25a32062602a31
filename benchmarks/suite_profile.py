"""Where the test suite's time goes: wall time, XLA compilation and tracing per test.

    python benchmarks/suite_profile.py            # runs the suite with the profile, then reports
    python benchmarks/suite_profile.py --report   # the report of the last run only

A pytest plugin (this file, loaded with ``-p suite_profile``) listens to JAX's monitoring events
in each test process (the pytest-xdist workers; not the notebooks' kernels, the command
processes or Dask workers the tests start) and writes, per process, the wall time of each test
and the seconds of its backend compilations and of tracing and lowering, into
``$SUITE_PROFILE_DIR`` (default: ``suite-profile/`` here). The report lists the slowest tests
with those shares, the files by the sum over their tests, and the totals; it counts the
compilations shorter than 0.1 s (single operations run eagerly, op by op).
"""

from __future__ import annotations

import collections
import json
import logging
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

OUT = Path(os.environ.get("SUITE_PROFILE_DIR", Path(__file__).parent / "suite-profile"))
COMPILE = "/jax/core/compile/backend_compile_duration"
TRACE = (
    "/jax/core/compile/jaxpr_trace_duration",
    "/jax/core/compile/jaxpr_to_mlir_module_duration",
)

SHORT = "eager"  # the seconds of a test's compilations under 0.1 s

_current = ["<collection>"]
_seconds: dict = collections.defaultdict(lambda: collections.defaultdict(float))
_short = [0, 0.0]  # compilations under 0.1 s: count, seconds
_misses: list = []  # [test, program name, persistent-cache key, compile seconds]


def _listener(event: str, duration_secs: float, **kwargs: str | int) -> None:
    _seconds[_current[0]][event] += duration_secs
    if event == COMPILE:
        if _misses and _misses[-1][3] is None:  # the compilation of the last cache miss
            _misses[-1][3] = duration_secs
        if duration_secs < 0.1:
            _short[0] += 1
            _short[1] += duration_secs
            _seconds[_current[0]][SHORT] += duration_secs


class _CacheMisses(logging.Handler):
    """JAX's log line of each program not found in the persistent compilation cache."""

    def emit(self, record: logging.LogRecord) -> None:
        message = record.getMessage()
        if message.startswith("PERSISTENT COMPILATION CACHE MISS"):
            _, name, _, key = message.split("'")[:4]
            _misses.append([_current[0], name, key, None])


def pytest_configure(config):
    import jax.monitoring

    jax.monitoring.register_event_duration_secs_listener(_listener)
    logger = logging.getLogger("jax._src.compiler")
    logger.addHandler(_CacheMisses(logging.DEBUG))
    logger.setLevel(logging.DEBUG)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    _current[0] = item.nodeid
    start = time.perf_counter()
    yield
    _seconds[item.nodeid]["wall"] += time.perf_counter() - start
    _current[0] = "<between tests>"


def pytest_sessionfinish(session):
    if not _seconds:
        return
    OUT.mkdir(parents=True, exist_ok=True)
    data = {"tests": {k: dict(v) for k, v in _seconds.items()}, "short": _short, "misses": _misses}
    (OUT / f"{os.environ.get('PYTEST_XDIST_WORKER', 'main')}.json").write_text(json.dumps(data))


def report() -> None:
    rows, short = [], [0, 0.0]
    for path in sorted(OUT.glob("*.json")):
        data = json.loads(path.read_text())
        short = [short[0] + data["short"][0], short[1] + data["short"][1]]
        for name, v in data["tests"].items():
            trace = sum(v.get(e, 0.0) for e in TRACE)
            rows.append((v.get("wall", 0.0), v.get(COMPILE, 0.0), trace, name))
    rows.sort(reverse=True)
    print(f"{'wall s':>7} {'compile s':>9} {'trace s':>7}  test")
    for wall, comp, trace, name in rows[:30]:
        print(f"{wall:7.1f} {comp:9.1f} {trace:7.1f}  {name}")
    files: dict = collections.defaultdict(lambda: [0.0, 0.0, 0.0])
    for path in sorted(OUT.glob("*.json")):
        for name, v in json.loads(path.read_text())["tests"].items():
            row = files[name.split("::")[0]]
            for i, key in enumerate(("wall", COMPILE, SHORT)):
                row[i] += v.get(key, 0.0)
    print(f"\n{'wall s':>7} {'compile s':>9} {'eager s':>7}  file (all its tests)")
    for name, (wall, comp, eager) in sorted(files.items(), key=lambda kv: -kv[1][0])[:20]:
        print(f"{wall:7.1f} {comp:9.1f} {eager:7.1f}  {name}")
    # the same program compiled by several processes: each compiled it before another had
    # written it to the shared persistent cache
    by_key: dict = collections.defaultdict(list)
    for path in sorted(OUT.glob("*.json")):
        for test, name, key, seconds in json.loads(path.read_text()).get("misses", []):
            by_key[(name, key)].append((seconds or 0.0, test))
    programs: dict = collections.defaultdict(lambda: [0, 0, 0.0, 0.0])
    for (name, _), compiles in by_key.items():
        row = programs[name]
        row[0] += 1
        row[1] += len(compiles)
        row[2] += sum(c[0] for c in compiles)
        row[3] += sum(c[0] for c in sorted(compiles)[:-1])  # all but one: duplicates
    print(f"\n{'compile s':>9} {'of it again s':>13} {'programs':>8} {'compiles':>8}  name")
    for name, (n_keys, n, secs, again) in sorted(programs.items(), key=lambda kv: -kv[1][2])[:20]:
        print(f"{secs:9.1f} {again:13.1f} {n_keys:8d} {n:8d}  {name}")
    total = [sum(r[i] for r in rows) for i in range(3)]
    print(
        f"all tests in the test processes: {total[0]:.0f} s, of which XLA compilation "
        f"{total[1]:.0f} s and tracing/lowering {total[2]:.0f} s; {short[0]} compilations "
        f"under 0.1 s ({short[1]:.0f} s: single operations run eagerly)"
    )


def main() -> None:
    if "--report" not in sys.argv:
        for old in OUT.glob("*.json"):
            old.unlink()
        paths = [str(Path(__file__).parent), os.environ.get("PYTHONPATH", "")]
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in paths if p))
        root = Path(__file__).parent.parent
        start = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "pytest", "-q", "-p", "suite_profile"], cwd=root, env=env
        )
        print(f"suite wall time: {time.perf_counter() - start:.0f} s")
    report()


if __name__ == "__main__":
    main()
