"""Both renderings of one report into a results folder: ``report.html`` (self-contained) and ``report.md``, with
the headline figure (``figures/summary.png``, ours against the paper) when the report holds scorecards."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from railtune.report.blocks import FigureBlock, ScorecardBlock, Section, check_sections
from railtune.report.headline import comparable, deviation_figure
from railtune.report.html import write_report
from railtune.report.markdown import write_markdown

__all__ = ["write_reports", "SUMMARY_FIGURE"]

#: Where :func:`write_reports` draws the headline figure, relative to the folder.
SUMMARY_FIGURE = Path("figures") / "summary.png"


def _label(title: str, width: int = 40) -> str:
    """A scorecard's row label: its section title up to the first dash ("Table 4 - CF1-CF8 ..." -> "Table 4")."""
    for dash in (" - ", " \u2014 "):
        title = title.split(dash)[0]
    return title if len(title) <= width else title[:width - 1].rstrip() + "..."


def write_reports(folder: str | os.PathLike[str], title: str, sections: Sequence[Section]) -> tuple[Path, Path]:
    """Write ``folder/report.html`` and ``folder/report.md`` (each atomically); return their paths."""
    folder = Path(folder)
    sections = check_sections(title, sections)
    cards = [(_label(s.title), b.scorecard) for s in sections for b in s.blocks
             if isinstance(b, ScorecardBlock) and len(b.scorecard)]
    headline = None
    if cards:
        (folder / SUMMARY_FIGURE).parent.mkdir(parents=True, exist_ok=True)
        n = sum(comparable(r) for _, c in cards for r in c)
        headline = FigureBlock(deviation_figure(cards, folder / SUMMARY_FIGURE),
                               f"Every compared number ({n} rows), ours against the paper: deviation in units of its "
                               "tolerance, one row per scorecard; inside the green band is a match.")
    return (write_report(folder / "report.html", title, sections, headline),
            write_markdown(folder / "report.md", title, sections, headline))
