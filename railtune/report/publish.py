"""Both renderings of one report into a results folder: ``report.html`` (self-contained) and ``report.md``."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from railtune.report.blocks import Section
from railtune.report.html import write_report
from railtune.report.markdown import write_markdown

__all__ = ["write_reports"]


def write_reports(folder: str | os.PathLike[str], title: str, sections: Sequence[Section]) -> tuple[Path, Path]:
    """Write ``folder/report.html`` and ``folder/report.md`` (each atomically); return their paths."""
    folder = Path(folder)
    return (write_report(folder / "report.html", title, sections),
            write_markdown(folder / "report.md", title, sections))
