"""Output conventions shared by every layer: one CSV cell format and a header-only CSV writer.

CSV files have one header line (units in the column names), booleans ``true``/``false``, missing values
empty, floats in the given format; metadata go to sidecar JSON files.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

__all__ = ["csv_cell", "write_csv"]


def csv_cell(v, float_fmt: str | None = None):
    """One CSV cell: "" for None, true/false for booleans, floats in ``float_fmt`` (as given if None)."""
    if v is None:
        return ""
    if isinstance(v, bool | np.bool_):
        return "true" if v else "false"
    if float_fmt is not None and isinstance(v, float | np.floating):
        return format(float(v), float_fmt)
    return v


def write_csv(path: str | Path, rows: list[dict], columns: list[str] | None = None, *,
              float_fmt: str = ".8g") -> Path:
    """Rows (dicts) as a header-only CSV; ``columns`` fixes the header (needed for a possibly empty table)."""
    path = Path(path)
    cols = list(columns or (rows[0] if rows else []))
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: csv_cell(r.get(k), float_fmt) for k in cols})
    return path
