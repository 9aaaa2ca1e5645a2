"""HTML and Markdown reports: self-contained, escaped, coloured by status, deterministic."""

from __future__ import annotations

import base64
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from railtune.errors import ParameterError, ParameterTypeError
from railtune.report import (
    STATUS_COLOURS,
    CodeBlock,
    FigureBlock,
    KeyValueBlock,
    Paragraph,
    Scorecard,
    ScorecardBlock,
    Section,
    TableBlock,
    atomic_output_dir,
    build_manifest,
    compare,
    new_figure,
    save_figure,
    write_markdown,
    write_report,
)

EVIL = "<script>alert('x')</script> & \"quotes\""


def _card() -> Scorecard:
    return Scorecard(
        [
            compare("Table 2", "passive", "RMS acc.", "m/s^2", 0.337, 0.3372, 0.0005),
            compare("Table 2", "skyhook", EVIL, "m/s^2", 0.1, 0.3, 0.001, note=EVIL),
            compare("Table 3", "tilt", "delay", "s", 2.5, 2.0, None, status="erratum", note="typo in paper"),
            compare("Fig. 4", "H-inf", "peak", "dB", None, None, None, status="unreproducible", note="no weights"),
        ]
    )


def _figure(path: Path) -> Path:
    fig, ax = new_figure()
    ax.plot([0, 1, 2], [0, 1, 0])
    return save_figure(fig, path)


def _sections(png: Path) -> list[Section]:
    frame = pd.DataFrame({"speed [km/h]": [100, 200], "gain": [0.5, np.nan], "name": ["a", EVIL]})
    return [
        Section("Scorecard", [Paragraph(EVIL), ScorecardBlock(_card(), "Table 2 " + EVIL)]),
        Section(
            "Figures & tables",
            [
                FigureBlock(png, "PSD <b>"),
                TableBlock(frame, "gains"),
                CodeBlock("railtune run --study x\n" + EVIL, "command"),
                KeyValueBlock({"seed": 1, "nested": {"b": 2, "a": [1, 2]}, "evil": EVIL}, "manifest"),
            ],
        ),
    ]


def test_html_is_deterministic(tmp_path: Path) -> None:
    png = _figure(tmp_path / "fig.png")
    a = write_report(tmp_path / "a.html", "Study " + EVIL, _sections(png)).read_bytes()
    b = write_report(tmp_path / "b.html", "Study " + EVIL, _sections(png)).read_bytes()
    assert a == b and a.startswith(b"<!DOCTYPE html>") and a.endswith(b"</html>\n")


def test_html_escapes_text(tmp_path: Path) -> None:
    png = _figure(tmp_path / "fig.png")
    text = write_report(tmp_path / "r.html", "Study " + EVIL, _sections(png)).read_text("utf-8")
    assert "<script" not in text.lower()
    assert "&lt;script&gt;alert(&#x27;x&#x27;)&lt;/script&gt; &amp; &quot;quotes&quot;" in text
    assert "<b>" not in text and "PSD &lt;b&gt;" in text


def test_scorecard_rows_coloured_by_status(tmp_path: Path) -> None:
    png = _figure(tmp_path / "fig.png")
    text = write_report(tmp_path / "r.html", "t", _sections(png)).read_text("utf-8")
    for status, colour in STATUS_COLOURS.items():
        assert f'<tr class="status-{status}">' in text
        assert re.search(rf"tr\.status-{status} td[^{{]*\{{ background: {colour}; \}}", text)
    assert STATUS_COLOURS["match"].startswith("#d") and len(set(STATUS_COLOURS.values())) == 4
    row = re.search(r'<tr class="status-erratum">(.*?)</tr>', text).group(1)
    # paper 2.5 as printed, ours and the deviation to its digits plus one (issue 20)
    assert ">2.5<" in row and ">2.00<" in row and ">-0.50<" in row
    assert '<span class="badge status-erratum">erratum</span>' in row
    # the note once, below the table, linked from its row (issue 20: one note per reason)
    k = re.search(r'<a href="#(s1b2-note-\d)">', row).group(1)
    assert re.search(rf'<li id="{k}">typo in paper</li>', text) and text.count("typo in paper") == 1
    for header in ("paper", "ours", "deviation", "tolerance", "status", "note"):
        assert f"<th>{header}</th>" in text


def test_figure_embedded_as_data_uri(tmp_path: Path) -> None:
    png = _figure(tmp_path / "fig.png")
    text = write_report(tmp_path / "r.html", "t", _sections(png)).read_text("utf-8")
    match = re.search(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', text)
    assert match and base64.b64decode(match.group(1)) == png.read_bytes()
    assert "fig.png" not in text  # self-contained: no reference to the file


def test_table_and_key_value_blocks(tmp_path: Path) -> None:
    png = _figure(tmp_path / "fig.png")
    text = write_report(tmp_path / "r.html", "t", _sections(png)).read_text("utf-8")
    assert "<th>speed [km/h]</th>" in text and '<td class="num">0.5</td><td>a</td>' in text
    assert '<td class="num"></td>' in text  # NaN -> empty
    assert "{&quot;a&quot;: [1, 2], &quot;b&quot;: 2}" in text  # nested values as sorted JSON
    assert "<pre><code>railtune run --study x\n&lt;script&gt;" in text


def test_bad_sections(tmp_path: Path) -> None:
    with pytest.raises(ParameterTypeError):
        write_report(tmp_path / "r.html", "t", [Section("s", ["just a string"])])  # type: ignore[list-item]
    with pytest.raises(ParameterTypeError):
        write_report(tmp_path / "r.html", "t", Section("s", []))  # type: ignore[arg-type]
    with pytest.raises(ParameterError):
        write_report(tmp_path / "r.html", "t", [Section("s", [FigureBlock(tmp_path / "missing.png")])])
    (tmp_path / "fake.png").write_bytes(b"not a png")
    with pytest.raises(ParameterError):
        write_report(tmp_path / "r.html", "t", [Section("s", [FigureBlock(tmp_path / "fake.png")])])
    assert not (tmp_path / "r.html").exists()


def test_markdown_copy(tmp_path: Path) -> None:
    png = _figure(tmp_path / "figures" / "fig.png")
    path = write_markdown(tmp_path / "report.md", "Study " + EVIL, _sections(png))
    text = path.read_text("utf-8")
    assert text.startswith("# Study \\<script\\>")
    outside_code = re.sub(r"```.*?```", "", text, flags=re.DOTALL)
    assert re.search(r"(?<!\\)<script", outside_code) is None  # raw HTML only inside the code fence
    assert "![PSD \\<b\\>](<figures/fig.png>)" in text  # relative link
    assert _card().to_markdown().splitlines()[2] in text
    assert "match: 1, mismatch: 1, erratum: 1, unreproducible: 1" in text
    assert "```\nrailtune run --study x\n" in text
    assert "| 100 | 0.5 | a |" in text
    assert write_markdown(tmp_path / "again.md", "Study " + EVIL, _sections(png)).read_bytes() == path.read_bytes()


def test_full_run_in_atomic_dir(tmp_path: Path) -> None:
    final = tmp_path / "study"

    def run() -> dict[str, bytes]:
        with atomic_output_dir(final) as out:
            card = _card()
            card.write_csv(out / "scorecard.csv")
            png = _figure(out / "fig.png")
            manifest = build_manifest("study", {"v": 1.0}, 3)
            sections = [
                Section("Results", [ScorecardBlock(card, ""), FigureBlock(png, "fig")]),
                Section("Manifest", [KeyValueBlock(manifest, "")]),
            ]
            write_report(out / "report.html", "Study", sections)
            write_markdown(out / "report.md", "Study", sections)
        return {p.name: p.read_bytes() for p in sorted(final.iterdir())}

    first = run()
    assert set(first) == {"scorecard.csv", "fig.png", "report.html", "report.md"}
    assert b"](<fig.png>)" in first["report.md"]
    assert run() == first


def test_report_opens_with_the_verdict_and_reads_well(tmp_path: Path) -> None:
    """Issue 20, report: the first screen is what was reproduced (each scorecard's rows by status, counts and a
    bar, linked to its section); a note shared by many rows is printed once; a card of one table has no
    repeated ``table`` column; a long card is folded with its counts in view; tags balance (a structural check
    with the standard library's HTML parser) and every figure has alt text."""
    from html.parser import HTMLParser

    from railtune.report.html import FOLD_ROWS

    rows = [compare("Table 5", f"CF{i}", "P_CT", "%", 50.0 + i, 50.0 + i + (3.0 if i % 3 else 0.0), 0.05,
                    note="model differs from the paper's (shared reason)" if i % 3 else "") for i in range(40)]
    png = _figure(tmp_path / "fig.png")
    sections = [Section("About", [Paragraph("intro")]), Section("Table 5", [ScorecardBlock(Scorecard(rows), "t5")]),
                Section("Figures", [FigureBlock(png, "a figure")])]
    text = write_report(tmp_path / "r.html", "t", sections).read_text("utf-8")
    assert text.index('<section id="summary">') < text.index("<nav>") < text.index('<section id="section-1">')
    verdict = text[text.index('<section id="summary">'):text.index("</section>")]
    assert '<a href="#section-2">Table 5</a>' in verdict and '<td class="num">14</td><td class="num">26</td>' in verdict
    assert 'aria-label="match 14, mismatch 26, erratum 0, unreproducible 0"' in verdict
    assert text.count("shared reason") == 1 and text.count('href="#s2b1-note-1"') == 26
    assert "<th>table</th>" not in text.split('<section id="section-2">')[1]
    assert len(rows) > FOLD_ROWS and "<details><summary>all 40 rows and their notes</summary>" in text
    assert text.index('<p class="summary">') < text.index("<details>")

    class Balance(HTMLParser):
        VOID = {"meta", "img", "br", "hr", "link", "input"}

        def __init__(self) -> None:
            super().__init__()
            self.stack: list[str] = []
            self.images: list[dict] = []

        def handle_starttag(self, tag, attrs):
            if tag == "img":
                self.images.append(dict(attrs))
            if tag not in self.VOID:
                self.stack.append(tag)

        def handle_endtag(self, tag):
            assert self.stack and self.stack.pop() == tag, (tag, self.stack[-3:])

    parser = Balance()
    parser.feed(text)
    assert parser.stack == [] and parser.images and all(i.get("alt") for i in parser.images)


def test_reports_are_valid_html5_with_the_headline_figure_first(tmp_path: Path) -> None:
    """Issue 20: ``write_reports`` draws the headline figure (every compared number as deviation/tolerance, one
    row per scorecard) into the verdict of both renderings; the HTML parses without a single error in html5lib's
    strict WHATWG parser, and every image has alt text."""
    import html5lib

    from railtune.report import write_reports
    from railtune.report.publish import SUMMARY_FIGURE

    png = _figure(tmp_path / "fig.png")
    far = [compare("Table 9", f"P{i}", "P_CT", "%", 50.0, 50.0 + 10.0 ** (i - 2), 0.05) for i in range(6)]
    sections = [*_sections(png), Section("Table 9", [ScorecardBlock(Scorecard(far), "t9")])]
    folder = tmp_path / "out"
    folder.mkdir()
    html_path, md_path = write_reports(folder, "railtune - report", sections)
    assert (folder / SUMMARY_FIGURE).read_bytes().startswith(b"\x89PNG")
    text = html_path.read_text("utf-8")
    parser = html5lib.HTMLParser(strict=True, namespaceHTMLElements=False)
    tree = parser.parse(text)
    assert parser.errors == []
    images = tree.findall(".//img")
    assert len(images) == 2 and all(img.get("alt") for img in images)
    summary = text[text.index('<section id="summary">'):text.index("</section>")]
    assert 'alt="Every compared number (8 rows)' in summary          # the erratum without tolerance is not one
    md = md_path.read_text("utf-8")
    assert md.index("## What was reproduced") < md.index("](<figures/summary.png>)") < md.index("## Scorecard")
    # the paper's digits plus one in both renderings: 0.337 printed, ours 0.3372 shown as 0.3372
    assert '<td class="num">0.337</td><td class="num">0.3372</td><td class="num">0.0002</td>' in text
    assert "| 0.337 | 0.3372 | 0.0002 |" in md
    # a report without scorecards gets no headline figure
    plain = tmp_path / "plain"
    plain.mkdir()
    write_reports(plain, "t", [Section("About", [Paragraph("x")])])
    assert not (plain / SUMMARY_FIGURE).exists()


def test_html5_strict_parser_catches_broken_markup() -> None:
    """The validity check above can fail: html5lib's strict mode rejects a stray end tag."""
    import html5lib

    with pytest.raises(html5lib.html5parser.ParseError):
        html5lib.HTMLParser(strict=True).parse("<!DOCTYPE html><html><head><title>t</title></head>"
                                               "<body><p>x</span></p></body></html>")
