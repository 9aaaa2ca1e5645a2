"""Compare two sets of scorecards cell by cell: what moved between two runs (or two versions) of a study.

    railtune compare-scorecards OLD_DIR NEW_DIR [--rtol 1e-6]

Both folders hold scorecard CSVs (``tables/*.csv`` of a results folder, or the files themselves). Rows are
matched on (table, row, quantity); a cell has *moved* when ``ours`` differs by more than ``rtol``
relative (``atol`` absolute near zero) or its ``status`` changed. Rows present on one side only are
reported too. Used to check that a refactoring leaves every published number where it was
(``tests/data/scorecards-before-redesign``).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

from railtune.errors import ParameterError

__all__ = ["CellChange", "read_scorecards", "compare_scorecards"]

Key = tuple[str, str, str, str]


@dataclass(frozen=True)
class CellChange:
    """One difference between two scorecard sets (``kind``: moved, status, added, removed)."""

    file: str
    table: str
    row: str
    quantity: str
    kind: str
    old: str
    new: str
    relative: float

    def __str__(self) -> str:
        rel = "" if not math.isfinite(self.relative) else f" ({self.relative:+.2e} relative)"
        return f"{self.file}: {self.table} / {self.row} / {self.quantity}: {self.kind} {self.old} -> {self.new}{rel}"


def read_scorecards(path: str | Path) -> dict[Key, dict[str, str]]:
    """Every scorecard row under ``path`` (recursively), keyed by (file, table, row, quantity)."""
    root = Path(path)
    if not root.exists():
        raise ParameterError("scorecards", str(root), "an existing folder of scorecard CSVs")
    out: dict[Key, dict[str, str]] = {}
    files = sorted(p for p in root.rglob("*.csv"))
    for file in files:
        with file.open(newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            if not reader.fieldnames or not {"table", "row", "quantity", "ours", "status"} <= set(reader.fieldnames):
                continue
            rel = file.relative_to(root)
            name = str(rel.parent / rel.name) if rel.parent != Path(".") else rel.name
            name = name.replace("/tables/", "/")
            for rec in reader:
                key = (name, rec["table"], rec["row"], rec["quantity"])
                k, j = key, 1
                while k in out:                     # repeated rows keep their order
                    k, j = (*key[:3], f"{key[3]} #{j}"), j + 1
                out[k] = rec
    return out


def _number(text: str) -> float | None:
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def compare_scorecards(old: str | Path, new: str | Path, rtol: float = 1e-6, atol: float = 1e-12
                       ) -> list[CellChange]:
    """The cells of the scorecards under ``new`` that differ from those under ``old`` (module docstring)."""
    a, b = read_scorecards(old), read_scorecards(new)
    changes: list[CellChange] = []
    for key in sorted(set(a) | set(b)):
        f, t, r, q = key
        if key not in b:
            changes.append(CellChange(f, t, r, q, "removed", a[key]["ours"], "", math.nan))
            continue
        if key not in a:
            changes.append(CellChange(f, t, r, q, "added", "", b[key]["ours"], math.nan))
            continue
        ra, rb = a[key], b[key]
        x, y = _number(ra["ours"]), _number(rb["ours"])
        if x is not None and y is not None:
            if not math.isclose(x, y, rel_tol=rtol, abs_tol=atol):
                rel = (y - x) / abs(x) if x != 0 else math.inf
                changes.append(CellChange(f, t, r, q, "moved", ra["ours"], rb["ours"], rel))
        elif ra["ours"] != rb["ours"]:
            changes.append(CellChange(f, t, r, q, "moved", ra["ours"], rb["ours"], math.nan))
        if ra["status"] != rb["status"]:
            changes.append(CellChange(f, t, r, q, "status", ra["status"], rb["status"], math.nan))
    return changes
