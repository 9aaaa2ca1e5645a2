"""The headline figure of a report with scorecards (issue 20): every compared number, ours against the paper,
as its deviation in units of its tolerance, one row per scorecard.

A point inside the shaded band |ours − paper| ≤ tolerance is a match. The axis is linear within ±1 tolerance and
logarithmic beyond (symlog), so a value 3 % off and one 300 % off can both be read; deviations beyond ±10³
tolerances (and any deviation of a row whose tolerance is 0) sit on the axis edge as triangles. Rows that were not
compared (unreproducible cells, or no tolerance) cannot be placed and are counted in the row's label.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from railtune.report.figures import new_figure, save_figure, style
from railtune.report.scorecard import Scorecard, ScoreRow

__all__ = ["MARKER_COLOURS", "EDGE", "comparable", "deviation_figure"]

#: Marker colour per status (strong versions of the report's row colours).
MARKER_COLOURS = {"match": "#2e7d32", "mismatch": "#c62828", "erratum": "#d98c00", "unreproducible": "#757575"}
#: Deviations (in tolerances) beyond this are drawn on the axis edge.
EDGE = 1e3


def comparable(row: ScoreRow) -> bool:
    """Whether ``row`` can be placed: a compared number (not unreproducible, with a deviation and a tolerance)."""
    return row.deviation is not None and row.tolerance is not None and row.status != "unreproducible"


def _ratio(deviation: float, tolerance: float | None) -> float:
    """(ours − paper)/tolerance, ±∞ for a non-zero deviation with a zero (or missing) tolerance."""
    if tolerance:
        return deviation / tolerance
    return 0.0 if deviation == 0 else math.copysign(math.inf, deviation)


def deviation_figure(cards: Sequence[tuple[str, Scorecard]], path: str | os.PathLike[str]) -> Path:
    """Draw the headline figure for ``cards`` ((label, scorecard) pairs, top to bottom) to ``path`` (PNG)."""
    with style():
        fig, ax = new_figure(figsize=(7.2, 0.45 * len(cards) + 1.4))
        ax.axvspan(-1.0, 1.0, color="#d9f2d9", zorder=0, label="within tolerance")
        ax.axvline(0.0, color="#2e7d32", linewidth=0.8, zorder=1)
        seen: set[str] = set()
        labels = []
        for k, (name, card) in enumerate(cards):
            y = len(cards) - 1 - k
            missing = 0
            for j, row in enumerate(card):
                if not comparable(row):
                    missing += 1
                    continue
                r = _ratio(row.deviation, row.tolerance)
                edge = not abs(r) <= EDGE
                x = math.copysign(EDGE, r) if edge else r
                jitter = ((j * 0.618034) % 1.0 - 0.5) * 0.5         # deterministic spread within the row
                label = row.status if row.status not in seen else None
                seen.add(row.status)
                ax.scatter([x], [y + jitter], s=22 if edge else 14, marker=(">" if x > 0 else "<") if edge else "o",
                           color=MARKER_COLOURS[row.status], edgecolors="black" if edge else "none",
                           linewidths=0.4, zorder=3, label=label)
            labels.append(f"{name}\n({len(card) - missing} compared, {missing} not)" if missing else name)
        ax.set_xscale("symlog", linthresh=1.0)
        ax.set_xlim(-EDGE * 1.6, EDGE * 1.6)
        ticks = [-1000, -100, -10, -1, 0, 1, 10, 100, 1000]
        ax.set_xticks(ticks)
        ax.set_xticklabels([f"{t:g}" for t in ticks])
        ax.set_yticks(np.arange(len(cards)))
        ax.set_yticklabels(labels[::-1], fontsize=7)
        ax.set_ylim(-0.7, len(cards) - 0.3)
        ax.set_xlabel("(ours - paper) / tolerance   (linear within +-1, logarithmic beyond)")
        ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=4, fontsize=7, frameon=False)
        return save_figure(fig, path)
