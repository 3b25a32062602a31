"""Writing results to disk: every file the package writes goes through here, atomically.

A file is written to a temporary file in the same folder, then renamed over its target
(``os.replace``, atomic on POSIX and Windows): a reader, or a run that resumes after a kill, sees
either the old file or the complete new one, never a torn one. Temporaries are named
``<name>.<random>.tmp``; :func:`remove_stray_temporaries` clears those a killed run left behind.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

TEMPORARY_SUFFIX = ".tmp"


def write_atomic(path: Path | str, write: Callable[[Any], None], *, binary: bool = True) -> Path:
    """Call ``write(file)`` on an open temporary file beside ``path``, then rename it to ``path``.

    The temporary is removed if ``write`` raises (or the process is interrupted in Python).
    Returns ``path``.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=TEMPORARY_SUFFIX)
    try:
        with os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", encoding="utf-8") as f:
            write(f)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return path


def write_text(path: Path | str, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return write_atomic(path, lambda f: f.write(text), binary=False)


def json_ready(data: Any) -> Any:
    """``data`` with every non-finite float (NaN, inf: a diverged run's diagnostics) as None,
    since JSON has no such numbers (``null`` then means "not a finite number")."""
    if isinstance(data, float):
        return data if math.isfinite(data) else None
    if isinstance(data, dict):
        return {k: json_ready(v) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        return [json_ready(v) for v in data]
    return data


def write_json(path: Path | str, data: Any, **dump_kw: Any) -> Path:
    """Write ``data`` as indented JSON to ``path`` atomically (non-finite floats as null)."""
    text = json.dumps(json_ready(data), indent=dump_kw.pop("indent", 1), allow_nan=False, **dump_kw)
    return write_text(path, text + "\n")


def save_npz(path: Path | str, **arrays: Any) -> Path:
    """``numpy.savez`` to ``path`` atomically."""
    import numpy as np

    return write_atomic(path, lambda f: np.savez(f, **arrays))


def save_figure(figure: Any, path: Path | str, dpi: int = 110, crop: bool = True) -> Path:
    """Save a matplotlib figure (PNG by the suffix of ``path``) atomically, cropped to what it
    draws (``crop``: a table beside the axes is not cut at the figure's edge; it costs one more
    drawing of the figure, so a figure laid out by ``tight_layout`` may leave it out)."""
    fmt = Path(path).suffix.lstrip(".") or "png"
    box = {"bbox_inches": "tight", "pad_inches": 0.1} if crop else {}
    return write_atomic(path, lambda f: figure.savefig(f, dpi=dpi, format=fmt, **box))


def remove_stray_temporaries(folder: Path | str) -> list[Path]:
    """Delete the temporaries a killed run left in ``folder``; returns what was removed."""
    removed = []
    for tmp in Path(folder).glob(f"*{TEMPORARY_SUFFIX}"):
        if tmp.is_file():
            tmp.unlink()
            removed.append(tmp)
    return removed
