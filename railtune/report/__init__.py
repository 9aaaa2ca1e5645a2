"""Reports: scorecards, manifests, figures and HTML/Markdown reports, written atomically and deterministically.

This layer knows nothing of physics: it takes numbers, tables and figures and writes files. Typical use::

    from railtune.report import Scorecard, compare, printed_tolerance, atomic_output_dir, ...

    rows = Scorecard([compare("Table 3", "skyhook", "RMS body acc.", "m/s^2", 0.337, ours, printed_tolerance("0.337"))])
    with atomic_output_dir(results / "study") as out:
        rows.write_csv(out / "scorecard.csv")
        write_manifest(out / "manifest.json", build_manifest("study", config, seed))
        save_figure(fig, out / "psd.png")
        write_report(out / "report.html", "Study", [Section("Scorecard", [ScorecardBlock(rows, "")])])

The figure helpers (``new_figure``, ``save_figure``, ``style``) and ``write_reports`` (which draws the headline
figure) are loaded on first use: importing this package does not load matplotlib (~0.2 s of a command's
start-up of a command that draws nothing). Importing
:mod:`railtune.report.figures` selects matplotlib's Agg backend.
"""

import importlib
from typing import Any

from railtune.report.blocks import (
    CodeBlock,
    FigureBlock,
    KeyValueBlock,
    Paragraph,
    ScorecardBlock,
    Section,
    TableBlock,
)
from railtune.report.html import STATUS_COLOURS, render_html, write_report
from railtune.report.manifest import NONDETERMINISTIC_KEY, build_manifest, git_info, manifest_json, write_manifest
from railtune.report.markdown import render_markdown, write_markdown
from railtune.report.output import atomic_output_dir, clean_stale_temporaries, write_bytes_atomic, write_text_atomic
from railtune.report.scorecard import COLUMNS, STATUSES, Scorecard, ScoreRow, compare, printed_tolerance

__all__ = [
    "COLUMNS",
    "STATUSES",
    "STATUS_COLOURS",
    "NONDETERMINISTIC_KEY",
    "ScoreRow",
    "Scorecard",
    "compare",
    "printed_tolerance",
    "atomic_output_dir",
    "clean_stale_temporaries",
    "write_text_atomic",
    "write_bytes_atomic",
    "build_manifest",
    "manifest_json",
    "write_manifest",
    "git_info",
    "style",
    "new_figure",
    "save_figure",
    "Section",
    "Paragraph",
    "ScorecardBlock",
    "FigureBlock",
    "TableBlock",
    "CodeBlock",
    "KeyValueBlock",
    "render_html",
    "write_report",
    "render_markdown",
    "write_markdown",
    "write_reports",
]

#: Names loaded on first use, and the module each comes from (module docstring).
_LAZY = {"new_figure": "railtune.report.figures", "save_figure": "railtune.report.figures",
         "style": "railtune.report.figures", "write_reports": "railtune.report.publish"}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value
