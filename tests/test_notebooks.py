"""Every notebook in notebooks/ runs top to bottom (nbclient, a fresh kernel); the executed copy
is kept in build/notebooks/ for the documentation, the source stays without outputs.

Each notebook runs in its own Python process (nbclient there, the kernel under it), apart from
the test processes, which have run Dask clusters and other event loops by then: twice in fifteen
runs a kernel sat idle while its client waited for a reply that never came, and once a notebook
took 300 s where it takes 15 (the cause is not found). The kernel talks to its client over Unix
sockets in a folder of its own, so that no TCP port is shared with a Dask cluster or another
kernel, one suspect. A run that has not finished after NOTEBOOK_SECONDS is killed and started
once more; a second hang fails. A slow run warns with the time of each cell, to tell a slow cell
from a slow handshake."""

import json
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = sorted((Path(__file__).parent.parent / "notebooks").glob("*.ipynb"))
# where each executed notebook is kept (ignored by git): the documentation renders it with its
# outputs (mkdocs_hooks.py)
EXECUTED = Path(__file__).parent.parent / "build" / "notebooks"
NOTEBOOK_SECONDS = 240  # the slowest notebook takes about 40 s here, 45 s beside other tests
SLOW_SECONDS = 90

RUNNER = r"""
import json, sys, tempfile, time
from datetime import datetime
from pathlib import Path
import nbclient, nbformat
from jupyter_client.manager import KernelManager
start = time.perf_counter()
path = sys.argv[1]
nb = nbformat.read(path, as_version=4)
with tempfile.TemporaryDirectory(prefix="jaxrotor-kernel-") as sockets:
    km = KernelManager(kernel_name="python3", transport="ipc", ip=str(Path(sockets) / "k"))
    client = nbclient.NotebookClient(
        nb, km=km, timeout=200, resources={"metadata": {"path": sys.argv[2]}}
    )
    client.execute()
Path(sys.argv[3]).parent.mkdir(parents=True, exist_ok=True)
nbformat.write(nb, sys.argv[3])  # the executed copy, with its outputs, for the documentation
def seconds(cell):
    t = cell.get("metadata", {}).get("execution", {})
    a, b = t.get("iopub.execute_input"), t.get("shell.execute_reply")
    if not (a and b):
        return None
    parse = lambda s: datetime.fromisoformat(s.replace("Z", "+00:00"))
    return round((parse(b) - parse(a)).total_seconds(), 1)
cells = [seconds(c) for c in nb.cells if c.cell_type == "code"]
print(json.dumps({"cells": cells, "total": round(time.perf_counter() - start, 1)}))
errors = [
    o.get("ename", "") + ": " + o.get("evalue", "")
    for c in nb.cells
    if c.cell_type == "code"
    for o in c.get("outputs", [])
    if o.get("output_type") == "error"
]
if errors:
    print("\n".join(errors), file=sys.stderr)
    sys.exit(1)
"""


def test_there_are_notebooks():
    assert len(NOTEBOOKS) >= 3


def _execute(path: Path):
    return subprocess.run(
        [sys.executable, "-c", RUNNER, str(path), str(path.parent), str(EXECUTED / path.name)],
        capture_output=True,
        text=True,
        timeout=NOTEBOOK_SECONDS,
    )


@pytest.mark.notebook
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_executes(path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    try:
        proc = _execute(path)
    except subprocess.TimeoutExpired:  # a hung kernel handshake: once more, then it fails
        print(f"{path.name}: no result after {NOTEBOOK_SECONDS} s; running it once more")
        proc = _execute(path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    timing = json.loads(proc.stdout.strip().splitlines()[-1])
    if timing["total"] > SLOW_SECONDS:
        message = f"{path.name} took {timing['total']} s; its cells [s]: {timing['cells']}"
        warnings.warn(message, stacklevel=1)
