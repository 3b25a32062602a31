"""Atomic writes (jaxrotor.files): a process killed while writing any kind of file the package
writes leaves the old file or none, never a torn one, and its temporary is cleared on resume."""

import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from jaxrotor import files

# writes one file of the given kind, but stops (forever) just before the rename, as a kill would
_CHILD = r"""
import os, sys, time
import numpy as np
from jaxrotor import files
kind, path = sys.argv[1], sys.argv[2]
real_replace = os.replace

def stuck(src, dst):
    print("ready", src, flush=True)
    time.sleep(120)
    real_replace(src, dst)

files.os.replace = stuck
if kind == "npz":
    files.save_npz(path, disk_y=np.arange(1000.0))
elif kind == "json":
    files.write_json(path, {"new": True})
elif kind == "text":
    files.write_text(path, "new report\n")
else:
    from jaxrotor import plots
    fig, ax = plots.new_figure()
    ax.plot([0, 1], [1, 0])
    files.save_figure(fig, path)
"""

KINDS = {"npz": "result.npz", "json": "summary.json", "text": "report.md", "png": "spectrum.png"}


def _write_old(path):
    path.write_bytes(b"old contents")


@pytest.mark.parametrize("existing", [False, True])
@pytest.mark.parametrize("kind", sorted(KINDS))
def test_a_kill_during_a_write_leaves_the_old_file_or_none(tmp_path, kind, existing):
    target = tmp_path / KINDS[kind]
    if existing:
        _write_old(target)
    proc = subprocess.Popen(
        [sys.executable, "-c", _CHILD, kind, str(target)], stdout=subprocess.PIPE, text=True
    )
    line = proc.stdout.readline() if proc.stdout else ""
    assert line.startswith("ready"), line
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    temporary = line.split(maxsplit=1)[1].strip()
    assert os.path.exists(temporary) and temporary.endswith(files.TEMPORARY_SUFFIX)
    assert os.path.dirname(temporary) == str(tmp_path), "the temporary lies beside the target"
    if existing:
        assert target.read_bytes() == b"old contents", "the old file is untouched"
    else:
        assert not target.exists(), "no torn file under the final name"
    assert files.remove_stray_temporaries(tmp_path) == [type(tmp_path)(temporary)]
    assert sorted(p.name for p in tmp_path.iterdir()) == ([target.name] if existing else [])


def test_an_error_during_a_write_leaves_no_temporary(tmp_path):
    target = tmp_path / "summary.json"
    _write_old(target)

    def half(f):
        f.write(b"{")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        files.write_atomic(target, half)
    assert target.read_bytes() == b"old contents"
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]


def test_writers_round_trip(tmp_path):
    files.write_json(tmp_path / "a.json", {"x": [1.0, None], "ok": True})
    assert json.loads((tmp_path / "a.json").read_text()) == {"x": [1.0, None], "ok": True}
    files.write_json(tmp_path / "b.json", {"x": float("nan"), "y": [float("inf"), 2.0]})
    assert json.loads((tmp_path / "b.json").read_text()) == {"x": None, "y": [None, 2.0]}
    files.save_npz(tmp_path / "c.npz", y=np.arange(3.0))
    with np.load(tmp_path / "c.npz") as data:
        np.testing.assert_array_equal(data["y"], [0.0, 1.0, 2.0])
    assert oct((tmp_path / "c.npz").stat().st_mode & 0o777) == "0o644"


def test_a_figure_saved_uncropped_keeps_its_canvas(tmp_path):
    from jaxrotor import plots

    fig, ax = plots.new_figure(figsize=(4, 3))
    ax.plot([0, 1], [1, 0])
    fig.tight_layout()
    files.save_figure(fig, tmp_path / "full.png", dpi=50, crop=False)
    files.save_figure(fig, tmp_path / "cropped.png", dpi=50)

    def size(path):  # width, height [px] from the PNG header
        head = path.read_bytes()[16:24]
        return int.from_bytes(head[:4], "big"), int.from_bytes(head[4:], "big")

    assert size(tmp_path / "full.png") == (200, 150)
    width, height = size(tmp_path / "cropped.png")
    assert width < 200 and height < 150  # cropped to what it draws, plus 0.1 in of padding
