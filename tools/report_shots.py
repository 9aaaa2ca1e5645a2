"""Screenshots of railtune reports in a real headless Chromium, at 1 400 px and at 400 px width (issue 20).

    python tools/report_shots.py REPORT.html [REPORT.html ...] --out DIR      # make report-shots

Writes ``DIR/<report folder>-1400.png`` and ``-400.png`` (the first screen a reader sees) and prints, for each
report, the heading of its first section — "What was reproduced" for a paper's report. Needs Debian's
``chromium`` and ``chromium-driver`` (``make tools`` installs them) and Selenium (a test dependency).
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

WIDTHS = (1400, 400)
HEIGHT = 1000


def _driver(width: int):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = shutil.which("chromium") or "/usr/bin/chromium"
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--hide-scrollbars",
                 "--no-first-run", "--disable-background-networking", f"--window-size={width},{HEIGHT}"):
        opts.add_argument(flag)
    return webdriver.Chrome(service=Service(shutil.which("chromedriver") or "/usr/bin/chromedriver"), options=opts)


def shoot(reports: list[Path], out: Path) -> list[tuple[Path, int, str]]:
    """(screenshot, width, first section heading) for every report at every width."""
    from selenium.webdriver.common.by import By

    out.mkdir(parents=True, exist_ok=True)
    shots = []
    for width in WIDTHS:
        driver = _driver(width)
        try:
            driver.set_window_size(width, HEIGHT)
            for report in reports:
                driver.get(report.resolve().as_uri())
                first = driver.find_elements(By.CSS_SELECTOR, "section h2")
                heading = first[0].text if first else ""
                path = out / f"{report.parent.name}-{width}.png"
                driver.save_screenshot(str(path))
                shots.append((path, width, heading))
        finally:
            driver.quit()
    return shots


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("reports", nargs="+", type=Path)
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args(argv)
    missing = [r for r in args.reports if not r.is_file()]
    if missing:
        print(f"report_shots: no such report: {missing[0]}", file=sys.stderr)
        return 2
    for path, width, heading in shoot(args.reports, args.out):
        print(f"{path}  ({width} px; first section: {heading})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
