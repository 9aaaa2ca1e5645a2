"""The explorer in a real headless Chromium (issue 18): ``railtune explore`` started as a user starts it, the page
driven by Selenium — a slider dragged, the ride-quality cell read and compared with ``railtune assess`` for the
same point, a bad value refused in the page, a design saved and run with ``railtune run``, a snapshot added to
the report, an unstable point shown as such, and no process left once the browser is closed. Screenshots are kept
in ``.artifacts/``."""

from __future__ import annotations

import csv
import re
import subprocess
import time
from pathlib import Path

import pytest
from browser import (
    ARTIFACTS,
    RAILTUNE,
    Explorer,
    chromium,
    evaluations,
    metric_cell,
    model_value,
    page_text,
    require_browser,
    shadow,
    text_of,
    type_into,
    wait_for,
)

pytestmark = pytest.mark.filterwarnings("ignore::ResourceWarning")


@pytest.fixture
def explorer_factory(tmp_path: Path):
    require_browser()
    started: list[Explorer] = []

    def start(*args: str) -> Explorer:
        ex = Explorer(*args, out=tmp_path / "explore")
        started.append(ex)
        assert ex.url, ex.output
        return ex

    yield start
    for ex in started:
        ex.stop()


def _assess_line(kind: str, family: str, values: dict[str, str], key: str) -> str:
    r = subprocess.run([*RAILTUNE, "assess", kind, "--controller", family, "--set",
                        *[f"{k}={v}" for k, v in values.items()]], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    for line in r.stdout.splitlines():
        name, _, value = line.partition(" ")
        if name == key:
            return value.strip()
    raise AssertionError(r.stdout)


def _box(driver, name: str) -> str:
    return shadow(driver, f".rt-box-{name}", "input").get_attribute("value")


def _click(driver, css: str) -> None:
    shadow(driver, css, "button").click()


def test_quarter_car_in_chromium(explorer_factory, tmp_path: Path) -> None:
    from selenium.webdriver.common.action_chains import ActionChains

    ex = explorer_factory("quarter-car")
    driver = chromium()
    try:
        driver.get(ex.url)
        wait_for(lambda: evaluations(driver) >= 1)
        html = driver.page_source
        off_machine = re.search(r"<script[^>]+src=\"https?://(?!127\.0\.0\.1|localhost)", html)
        assert not off_machine, "an asset served from off this machine"
        first = metric_cell(driver, "ride_quality_pct_g")
        # drag the c_t slider's handle 60 px to the right, as a user does
        n = evaluations(driver)
        handle = shadow(driver, ".rt-slider-c_t", ".noUi-handle")
        ActionChains(driver).click_and_hold(handle).move_by_offset(60, 0).release().perform()
        wait_for(lambda: evaluations(driver) > n and metric_cell(driver, "ride_quality_pct_g") != first)
        time.sleep(0.5)                                   # the last move of the drag
        wait_for(lambda: float(_box(driver, "c_t")) != 79610.0)
        values = {k: _box(driver, k) for k in ("c_t", "w_fc", "zeta")}
        cell = metric_cell(driver, "ride_quality_pct_g")
        assert cell == _assess_line("quarter-car", "self-zero-skyhook", values, "ride_quality_pct_g")
        assert float(values["c_t"]) > 79610.0            # moved right: a larger gain

        # a bad value is refused in the page, with the range; nothing reaches the model
        n = evaluations(driver)
        type_into(driver, "rt-box-c_t", "-5")
        error = lambda: text_of(driver, ".rt-error-c_t", "div")  # noqa: E731
        err = wait_for(lambda: error() if "refused" in error() else "")
        assert "c_t = -5 refused (out of range): expected a finite number > 0 N s/m" in err
        time.sleep(1.0)
        assert evaluations(driver) == n and metric_cell(driver, "ride_quality_pct_g") == cell

        # a typed value is taken exactly
        type_into(driver, "rt-box-c_t", "120000")
        wait_for(lambda: evaluations(driver) > n)
        wait_for(lambda: metric_cell(driver, "ride_quality_pct_g") == _assess_line(
            "quarter-car", "self-zero-skyhook", {**values, "c_t": "120000"}, "ride_quality_pct_g"), timeout_s=10)
        assert 10.0 ** model_value(driver, "slider-c_t") == pytest.approx(120000.0)   # a log-scaled slider

        # save the design and run the saved study with railtune run
        _click(driver, ".rt-save")
        msg = wait_for(lambda: re.search(r"saved (\S+\.toml)", text_of(driver, ".rt-message", "div")))
        saved = Path(msg.group(1))
        r = subprocess.run([*RAILTUNE, "run", str(saved), "--out", str(tmp_path / "run")], capture_output=True,
                           text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        with open(tmp_path / "run" / saved.stem / "tables" / "assessment.csv", newline="") as fh:
            rows = list(csv.DictReader(fh))
        ours = [row for row in rows if row.get("scheme") == "controller"] or rows[-1:]
        assert f"{float(ours[0]['ride_quality_pct_g']):.6g}" == metric_cell(driver, "ride_quality_pct_g")

        # add a snapshot to the report
        _click(driver, ".rt-report")
        wait_for(lambda: "added to" in text_of(driver, ".rt-message", "div"))
        report = tmp_path / "explore" / "report.html"
        assert "Snapshot 1" in report.read_text() and (tmp_path / "explore" / "snapshots" / "snapshot-1.png").exists()

        ARTIFACTS.mkdir(exist_ok=True)
        driver.save_screenshot(str(ARTIFACTS / "explore-quarter-car.png"))
        assert "NaN" not in page_text(driver)
    finally:
        driver.quit()
    # closing the browser leaves no process behind: the server stops by itself
    assert ex.proc.wait(timeout=30) == 0


def test_tilt_unstable_point_in_chromium(explorer_factory) -> None:
    ex = explorer_factory("tilt")
    driver = chromium()
    try:
        driver.get(ex.url)
        wait_for(lambda: evaluations(driver) >= 1)
        n = evaluations(driver)
        type_into(driver, "rt-box-kp", "1.0")
        wait_for(lambda: evaluations(driver) > n)
        wait_for(lambda: shadow(driver, ".rt-metrics-table", "[data-metric='verdict']") is not None)
        text = page_text(driver)
        assert "unstable" in text and "NaN" not in text and "nan" not in text.lower().split()
        assert metric_cell(driver, "ride_quality_pct_g") == "unstable"
        ARTIFACTS.mkdir(exist_ok=True)
        driver.save_screenshot(str(ARTIFACTS / "explore-tilt-unstable.png"))
    finally:
        driver.quit()
    assert ex.proc.wait(timeout=30) == 0


def test_second_explorer_takes_another_port(explorer_factory) -> None:
    first = explorer_factory("quarter-car", "--keep-alive")
    second = explorer_factory("quarter-car", "--keep-alive")
    assert first.url != second.url
