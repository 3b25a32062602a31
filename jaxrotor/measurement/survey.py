"""Diagnosing many records, as a benchmark study does: the records a folder or a glob names, each
one's category in the manner of the published benchmark of the Case Western Reserve University
data (Smith and Randall 2015: diagnosed clearly, partly, or not), and one table of them all
(``table.csv`` and ``table.json``; docs/diagnosis.md, "Many records")."""

from __future__ import annotations

import csv
import glob
import io
from pathlib import Path

from jaxrotor.errors import ParameterError
from jaxrotor.files import write_json, write_text
from jaxrotor.measurement import diagnosis as dg
from jaxrotor.measurement.records import SUFFIXES

CATEGORIES = ("clear", "partial", "not")
CLEAR_HARMONICS = 3  # own harmonics of the verdict's family for "clear"
CLEAR_SIGMAS = 10.0  # and its strength over its standard uncertainty (diagnosis.clarity)
FAMILY_NAMES = ("BPFO", "BPFI", "BSF", "FTF")


def record_paths(patterns) -> list[Path]:
    """The records named by ``patterns``: a file as it is; a folder, every record file in it
    (the suffixes :data:`jaxrotor.measurement.records.SUFFIXES`), sorted; a glob (``*``, ``?``,
    ``[``), the record files it matches, sorted. Each once, in order."""
    out: list[Path] = []
    for pattern in patterns:
        text = str(pattern)
        if any(c in text for c in "*?["):
            found = [Path(p) for p in sorted(glob.glob(text, recursive=True))]
            found = [p for p in found if p.is_file() and p.suffix.lower() in SUFFIXES]
            if not found:
                raise ParameterError(
                    f"{text}: the pattern matches no record ({', '.join(SUFFIXES)})"
                )
        elif Path(text).is_dir():
            found = sorted(
                p for p in Path(text).iterdir() if p.is_file() and p.suffix.lower() in SUFFIXES
            )
            if not found:
                raise ParameterError(f"{text}: the folder holds no record ({', '.join(SUFFIXES)})")
        else:
            found = [Path(text)]
        out += [p for p in found if p not in out]
    return out


def category(d: dg.Diagnosis) -> str:
    """How clearly ``d`` diagnoses its record: "clear" when the verdict names a fault whose
    family has at least :data:`CLEAR_HARMONICS` harmonics of its own and stands
    :data:`CLEAR_SIGMAS` standard uncertainties over its noise (``diagnosis.clarity``);
    "partial" for a fault with less, or an ``ambiguous`` verdict; "not" for ``none``. The
    benchmark's categories are an analyst's reading of the same evidence (a family's fundamental
    and harmonics clearly visible, some of them, or none); this rule makes that reading one a
    reader can repeat."""
    if d.verdict == "none":
        return "not"
    if d.verdict == "ambiguous":
        return "partial"
    best = max((m for m in d.families if m.detected), key=lambda m: m.strength)
    clear = len(best.own) >= CLEAR_HARMONICS and dg.clarity(d) >= CLEAR_SIGMAS
    return "clear" if clear else "partial"


def table_row(path: Path, d: dg.Diagnosis) -> dict:
    """One record's row: the file, verdict, category, band [Hz], the analysis chosen, and for each
    family its measured line [Hz], slip, own harmonics, strength and whether it is detected;
    the evidence last."""
    row = {
        "file": str(path),
        "verdict": d.verdict,
        "category": category(d),
        "band_lo_hz": float(d.band_hz[0]),
        "band_hi_hz": float(d.band_hz[1]),
        "prewhitened": d.prewhitened,
    }
    for m in d.families:
        name = m.spec.name
        nominal = d.fault.of(name)
        scale = nominal / m.spec.fundamental_hz  # BSF's lines are at 2 BSF
        row[f"{name}_nominal_hz"] = nominal
        row[f"{name}_measured_hz"] = None if m.measured_hz is None else m.measured_hz * scale
        row[f"{name}_slip"] = m.slip
        row[f"{name}_own_harmonics"] = len(m.own)
        row[f"{name}_strength"] = m.strength
        row[f"{name}_detected"] = m.detected
    row["evidence"] = d.evidence
    return row


def error_row(path: Path, message: str) -> dict:
    """The row of a record that could not be diagnosed: verdict "error", the message as its
    evidence."""
    return {"file": str(path), "verdict": "error", "category": "not", "evidence": message}


def write_table(rows: list[dict], folder: Path) -> tuple[Path, Path]:
    """``table.csv`` (one line per record; the columns of the fullest row, an empty cell where a
    row has none) and ``table.json`` (the rows as they are) in ``folder``."""
    columns: list[str] = []
    for row in rows:
        columns += [k for k in row if k not in columns]
    csv_path, json_path = folder / "table.csv", folder / "table.json"
    text = io.StringIO(newline="")
    writer = csv.DictWriter(text, fieldnames=columns, restval="")
    writer.writeheader()
    writer.writerows(rows)
    write_text(csv_path, text.getvalue())  # atomically, as every file jaxrotor writes
    write_json(json_path, {"records": rows, "categories": list(CATEGORIES)})
    return csv_path, json_path
