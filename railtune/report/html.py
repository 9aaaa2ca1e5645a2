"""A self-contained HTML report: one file, inline CSS, figures embedded as base64 data URIs.

The output opens from disk in any browser without a server, contains no script and no timestamp, and
is byte-for-byte the same for the same inputs. All text is escaped with :func:`html.escape`.
"""

from __future__ import annotations

import base64
import html
import os
from collections.abc import Sequence
from pathlib import Path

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
    read_png,
    table_cells,
)
from railtune.report.markdown import write_markdown
from railtune.report.output import write_text_atomic
from railtune.report.scorecard import STATUSES

__all__ = ["STATUS_COLOURS", "render_html", "write_report", "write_markdown"]

#: Background colour of a scorecard row per status.
STATUS_COLOURS: dict[str, str] = {
    "match": "#d9f2d9",  # green
    "mismatch": "#f8d0d0",  # red
    "erratum": "#ffe7b3",  # amber
    "unreproducible": "#e3e3e3",  # grey
}

_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif;
       max-width: 72rem; margin: 2rem auto; padding: 0 1rem; color: #1d1d1d; line-height: 1.45; }
h1 { border-bottom: 2px solid #0b5394; padding-bottom: .3rem; }
h2 { margin-top: 2.2rem; border-bottom: 1px solid #ccc; padding-bottom: .2rem; }
nav ol { padding-left: 1.4rem; }
table { border-collapse: collapse; margin: .6rem 0 1.2rem; font-size: .9rem; }
caption { caption-side: top; text-align: left; font-weight: 600; padding: .3rem 0; }
th, td { border: 1px solid #bbb; padding: .25rem .5rem; vertical-align: top; }
th { background: #f0f0f0; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.status { font-weight: 600; }
pre { background: #f6f8fa; border: 1px solid #ddd; padding: .6rem; overflow-x: auto; }
figure { margin: 1rem 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { font-size: .9rem; color: #444; }
#summary figure img { max-width: 52rem; }
.summary span { display: inline-block; margin-right: .8rem; padding: .1rem .5rem; border-radius: .3rem; }
span.badge { display: inline-block; padding: 0 .4rem; border-radius: .3rem; border: 1px solid #999; }
ol.notes { font-size: .85rem; color: #333; }
details > summary { cursor: pointer; margin: .3rem 0; color: #0b5394; }
.bar { display: flex; width: 14rem; height: .9rem; border: 1px solid #999; }
.bar span { display: block; height: 100%; }
@media (max-width: 600px) { body { margin: 1rem auto; } .bar { width: 6rem; }
  table { font-size: .75rem; display: block; max-width: 100%; overflow-x: auto; } }
""".strip()

#: A scorecard longer than this is folded (``<details>``): its verdict stays in view, its rows one click away.
FOLD_ROWS = 25


def _e(text: object) -> str:
    return html.escape(str(text), quote=True)


def _status_css() -> str:
    return "\n".join(f"tr.status-{s} td, span.status-{s} {{ background: {c}; }}" for s, c in STATUS_COLOURS.items())


def _caption(caption: str) -> str:
    return f"<caption>{_e(caption)}</caption>" if caption else ""


def _table(headers: Sequence[str], rows: Sequence[Sequence[str]], numeric: Sequence[bool], caption: str) -> str:
    head = "".join(f"<th>{_e(h)}</th>" for h in headers)
    body = []
    for row in rows:
        cells = "".join(f'<td class="num">{_e(c)}</td>' if n else f"<td>{_e(c)}</td>" for c, n in zip(row, numeric))
        body.append(f"<tr>{cells}</tr>")
    return (
        f"<table>{_caption(caption)}\n<thead><tr>{head}</tr></thead>\n<tbody>\n"
        + "\n".join(body)
        + "\n</tbody></table>"
    )


def _scorecard(block: ScorecardBlock, anchor: str) -> str:
    """Counts by status first, then the rows: the ``table`` column only when rows of several tables share the
    card, the status as a badge, each distinct note once below the table, linked from the rows it explains
    (``anchor`` makes the links unique in the page); folded when longer than :data:`FOLD_ROWS`."""
    summary = block.scorecard.summary()
    rows = list(block.scorecard)
    badges = "".join(f'<span class="status-{s}">{_e(s)}: {summary[s]}</span>' for s in STATUSES)
    notes = list(dict.fromkeys(r.note for r in rows if r.note))
    number = {n: k for k, n in enumerate(notes, 1)}
    several = len({r.table for r in rows}) > 1
    headers = (("table",) if several else ()) + ("row", "quantity", "unit", "paper", "ours", "deviation",
                                                  "tolerance", "status", "note")
    head = "".join(f"<th>{h}</th>" for h in headers)
    body = []
    for row in rows:
        text = ([_e(row.table)] if several else []) + [_e(row.row), _e(row.quantity), _e(row.unit)]
        shown = row.display()            # the paper's digits plus one; the CSV keeps full precision
        numbers = [shown[k] for k in ("paper", "ours", "deviation", "tolerance")]
        cells = "".join(f"<td>{t}</td>" for t in text)
        cells += "".join(f'<td class="num">{_e(n)}</td>' for n in numbers)
        note = (f'<a href="#{anchor}-note-{number[row.note]}">[{number[row.note]}]</a>' if row.note else "")
        cells += (f'<td class="status"><span class="badge status-{_e(row.status)}">{_e(row.status)}</span></td>'
                  f"<td>{note}</td>")
        body.append(f'<tr class="status-{_e(row.status)}">{cells}</tr>')
    table = (f'<table class="scorecard">{_caption(block.caption)}\n<thead><tr>{head}</tr></thead>\n<tbody>\n'
             + "\n".join(body) + "\n</tbody></table>")
    listed = "".join(f'<li id="{anchor}-note-{k}">{_e(n)}</li>' for k, n in enumerate(notes, 1))
    if notes:
        table += f'\n<ol class="notes">{listed}</ol>'
    if len(rows) > FOLD_ROWS:                # rows and notes one click away, the counts in view
        table = f"<details><summary>all {len(rows)} rows and their notes</summary>\n{table}\n</details>"
    return f'<p class="summary">{badges}</p>\n{table}'


def _verdict(sections: Sequence[Section], headline: FigureBlock | None = None) -> str:
    """The report's first screen when it holds scorecards: per scorecard, its rows by status as counts and as a
    bar, linked to its section; then the ``headline`` figure (ours against the paper,
    :mod:`railtune.report.headline`)."""
    cards = [(i, s.title, b.scorecard.summary()) for i, s in enumerate(sections, 1) for b in s.blocks
             if isinstance(b, ScorecardBlock) and len(b.scorecard)]
    if not cards:
        return ""
    head = "".join(f"<th>{s}</th>" for s in ("scorecard", *STATUSES, "rows", ""))
    body = []
    for i, title, counts in cards:
        total = sum(counts.values())
        bar = "".join(f'<span class="status-{s}" style="width: {100 * n / total:.1f}%"></span>'
                      for s, n in counts.items() if n)
        cells = "".join(f'<td class="num">{counts[s]}</td>' for s in STATUSES)
        label = _e(", ".join(f"{s} {n}" for s, n in counts.items()))
        body.append(f'<tr><td><a href="#section-{i}">{_e(title)}</a></td>{cells}<td class="num">{total}</td>'
                    f'<td><div class="bar" role="img" aria-label="{label}">{bar}</div></td></tr>')
    return ('<section id="summary">\n<h2>What was reproduced</h2>\n'
            f'<table class="verdict">\n<thead><tr>{head}</tr></thead>\n<tbody>\n' + "\n".join(body)
            + "\n</tbody></table>\n" + (_figure(headline) + "\n" if headline is not None else "") + "</section>")


def _figure(block: FigureBlock) -> str:
    data = base64.b64encode(read_png(block.png_path)).decode("ascii")
    alt = block.caption or Path(os.fspath(block.png_path)).name
    caption = f"<figcaption>{_e(block.caption)}</figcaption>" if block.caption else ""
    return f'<figure><img alt="{_e(alt)}" src="data:image/png;base64,{data}">{caption}</figure>'


def _block(block: Block, anchor: str = "b") -> str:
    if isinstance(block, Paragraph):
        return f"<p>{_e(block.text)}</p>"
    if isinstance(block, ScorecardBlock):
        return _scorecard(block, anchor)
    if isinstance(block, FigureBlock):
        return _figure(block)
    if isinstance(block, TableBlock):
        return _table(*table_cells(block), block.caption)
    if isinstance(block, CodeBlock):
        caption = f'<p class="caption">{_e(block.caption)}</p>\n' if block.caption else ""
        return f"{caption}<pre><code>{_e(block.text)}</code></pre>"
    if isinstance(block, KeyValueBlock):
        rows = kv_cells(block)
        return _table(("key", "value"), [list(r) for r in rows], (False, False), block.caption)
    raise AssertionError(f"unhandled block {type(block).__name__}")  # pragma: no cover - check_sections


def render_html(title: str, sections: Sequence[Section], headline: FigureBlock | None = None) -> str:
    """The complete HTML document (a str) for ``title`` and ``sections``; ``headline`` is shown with the verdict."""
    sections = check_sections(title, sections)
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en">',
        "<head>",
        '<meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        '<meta name="generator" content="railtune.report">',
        f"<title>{_e(title)}</title>",
        f"<style>\n{_CSS}\n{_status_css()}\n</style>",
        "</head>",
        "<body>",
        f"<h1>{_e(title)}</h1>",
    ]
    verdict = _verdict(sections, headline)
    if verdict:
        parts.append(verdict)
    if len(sections) > 1:
        items = "".join(f'<li><a href="#section-{i}">{_e(s.title)}</a></li>' for i, s in enumerate(sections, 1))
        parts.append(f"<nav><ol>{items}</ol></nav>")
    for i, section in enumerate(sections, 1):
        parts.append(f'<section id="section-{i}">')
        parts.append(f"<h2>{_e(section.title)}</h2>")
        parts.extend(_block(block, f"s{i}b{j}") for j, block in enumerate(section.blocks, 1))
        parts.append("</section>")
    parts += ["</body>", "</html>"]
    return "\n".join(parts) + "\n"


def write_report(path: str | os.PathLike[str], title: str, sections: Sequence[Section],
                 headline: FigureBlock | None = None) -> Path:
    """Write the self-contained HTML report to ``path`` (UTF-8, atomically); return the path."""
    return write_text_atomic(path, render_html(title, sections, headline))
