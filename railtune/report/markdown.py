"""A Markdown copy of the report (GitHub flavour): scorecards as pipe tables, figures as relative links."""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from pathlib import Path

from railtune.report._text import md_escape, md_table
from railtune.report.blocks import (
    Block,
    CodeBlock,
    FigureBlock,
    KeyValueBlock,
    Paragraph,
    ScorecardBlock,
    Section,
    TableBlock,
    check_sections,
    kv_cells,
    table_cells,
)
from railtune.report.output import write_text_atomic
from railtune.report.scorecard import STATUSES

__all__ = ["render_markdown", "write_markdown"]


def _fence(text: str) -> str:
    longest = max((len(run) for run in re.findall(r"`+", text)), default=0)
    fence = "`" * max(3, longest + 1)
    return f"{fence}\n{text.rstrip(chr(10))}\n{fence}"


def _caption(caption: str) -> str:
    return f"**{md_escape(caption)}**\n\n" if caption else ""


def _figure_link(block: FigureBlock, base: Path | None) -> str:
    target = Path(os.path.abspath(os.fspath(block.png_path)))
    if base is not None:
        try:
            link = os.path.relpath(target, base)
        except ValueError:  # different drive on Windows
            link = str(target)
    else:
        link = os.fspath(block.png_path)
    link = link.replace(os.sep, "/")
    alt = md_escape(block.caption or Path(link).name)
    image = f"![{alt}](<{link.replace('<', '%3C').replace('>', '%3E')}>)"
    return image + (f"\n\n*{md_escape(block.caption)}*" if block.caption else "")


def _block(block: Block, base: Path | None) -> str:
    if isinstance(block, Paragraph):
        return md_escape(block.text)
    if isinstance(block, ScorecardBlock):
        summary = block.scorecard.summary()
        counts = ", ".join(f"{s}: {summary[s]}" for s in STATUSES)
        table = block.scorecard.to_markdown(shown=True)      # the paper's digits plus one, as in the HTML
        return _caption(block.caption) + f"{counts}\n\n" + table.rstrip("\n")
    if isinstance(block, FigureBlock):
        return _figure_link(block, base)
    if isinstance(block, TableBlock):
        headers, rows, numeric = table_cells(block)
        return _caption(block.caption) + md_table(headers, rows, numeric).rstrip("\n")
    if isinstance(block, CodeBlock):
        return _caption(block.caption) + _fence(block.text)
    if isinstance(block, KeyValueBlock):
        rows = [list(r) for r in kv_cells(block)]
        return _caption(block.caption) + md_table(("key", "value"), rows).rstrip("\n")
    raise AssertionError(f"unhandled block {type(block).__name__}")  # pragma: no cover - check_sections


def render_markdown(title: str, sections: Sequence[Section], base_dir: str | os.PathLike[str] | None = None,
                    headline: FigureBlock | None = None) -> str:
    """The Markdown text; figure links are made relative to ``base_dir`` (the Markdown file's folder); the
    ``headline`` figure comes first, under "What was reproduced"."""
    sections = check_sections(title, sections)
    base = Path(os.path.abspath(os.fspath(base_dir))) if base_dir is not None else None
    parts = [f"# {md_escape(title)}"]
    if headline is not None:
        parts += ["## What was reproduced", _figure_link(headline, base)]
    for section in sections:
        parts.append(f"## {md_escape(section.title)}")
        parts.extend(_block(block, base) for block in section.blocks)
    return "\n\n".join(parts) + "\n"


def write_markdown(path: str | os.PathLike[str], title: str, sections: Sequence[Section],
                   headline: FigureBlock | None = None) -> Path:
    """Write the Markdown copy to ``path`` (UTF-8, atomically), figures linked relative to it; return the path."""
    target = Path(os.path.abspath(os.fspath(path)))
    return write_text_atomic(target, render_markdown(title, sections, base_dir=target.parent, headline=headline))
