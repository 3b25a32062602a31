"""Every notebook in notebooks/ runs top to bottom (nbclient, a fresh kernel, no outputs kept).

Each notebook runs in its own Python process (nbclient there, the kernel under it), apart from
this one: the test process has run Dask clusters and other event loops by then, and twice in
fifteen runs a kernel sat idle while its client waited for a reply that never came. A run that
has not finished after NOTEBOOK_SECONDS is killed and started once more; a second hang fails."""

import subprocess
import sys
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = sorted((Path(__file__).parent.parent / "notebooks").glob("*.ipynb"))
NOTEBOOK_SECONDS = 420  # the slowest notebook takes about 40 s here

RUNNER = r"""
import sys
import nbclient, nbformat
path = sys.argv[1]
nb = nbformat.read(path, as_version=4)
client = nbclient.NotebookClient(
    nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": sys.argv[2]}}
)
client.execute()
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
        [sys.executable, "-c", RUNNER, str(path), str(path.parent)],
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
