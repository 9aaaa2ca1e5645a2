"""``make report-shots`` (issue 20): ``tools/report_shots.py`` screenshots a report in a real headless Chromium
at 1 400 px and 400 px, and the first section a reader sees is the verdict."""

from __future__ import annotations

import struct
import sys
from pathlib import Path

from browser import require_browser

from railtune.report import Paragraph, Scorecard, ScorecardBlock, Section, compare, write_report

TOOLS = Path(__file__).resolve().parents[1] / "tools"


def _png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", head[16:24])


def test_screenshots_at_both_widths_show_the_verdict_first(tmp_path: Path, capsys) -> None:
    require_browser()
    sys.path.insert(0, str(TOOLS))
    import report_shots

    card = Scorecard([compare("Table 2", f"row {i}", "ride quality", "%g", 1.0 + i, 1.0 + i * 1.001, 0.01)
                      for i in range(30)])
    report = write_report(tmp_path / "study" / "report.html", "railtune - a study",
                          [Section("About", [Paragraph("what this is")]), Section("Table 2", [ScorecardBlock(card)])])
    assert report_shots.main([str(report), "--out", str(tmp_path / "shots")]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 2 and all("first section: What was reproduced" in line for line in out)
    for width in (1400, 400):
        w, h = _png_size(tmp_path / "shots" / f"study-{width}.png")
        assert w == width and h > 300
