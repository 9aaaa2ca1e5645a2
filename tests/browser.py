"""Driving the explorer in a real headless Chromium (Debian's chromium and chromium-driver, which `make test`
installs when missing) through Selenium, and running ``railtune explore`` as a user does (a subprocess).

Bokeh renders every widget inside a shadow root: :func:`shadow` finds an element inside the host that carries
the widget's CSS class (``rt-slider-c_t``, ``rt-box-c_t``, ``rt-metrics-table``, ...).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"
ARTIFACTS = Path(__file__).resolve().parent.parent / ".artifacts"
RAILTUNE = [sys.executable, "-m", "railtune"]


def require_browser() -> None:
    """Fail under CI (the Makefile installs the browser), skip elsewhere when it is missing."""
    if Path(CHROMIUM).exists() and Path(CHROMEDRIVER).exists():
        return
    if os.environ.get("CI"):
        pytest.fail("chromium and chromedriver are missing: `make tools` installs them")
    pytest.skip("chromium / chromedriver not installed (make tools installs them)")


def chromium(width: int = 1700, height: int = 1300):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    require_browser()
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-quic",
                 "--no-first-run", "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", f"--window-size={width},{height}"):
        opts.add_argument(flag)
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)


class Explorer:
    """``railtune explore ... --no-browser`` in a subprocess; :attr:`url` once it serves."""

    def __init__(self, *args: str, out: Path, timeout_s: float = 60.0) -> None:
        env = {**os.environ, "PYTHONUNBUFFERED": "1", "MPLBACKEND": "Agg"}
        self.proc = subprocess.Popen([*RAILTUNE, "explore", *args, "--no-browser", "--out", str(out)],
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
        self.lines: list[str] = []
        self.url = ""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                if self.proc.poll() is not None:
                    break
                continue
            self.lines.append(line)
            m = re.search(r"serving (http://\S+)", line)
            if m:
                self.url = m.group(1)
                return

    @property
    def output(self) -> str:
        return "".join(self.lines)

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(10)
        self.proc.stdout.close()


_SHADOW_JS = """
const deep = (root, css) => {
    const hit = root.querySelector(css);
    if (hit) return hit;
    for (const el of root.querySelectorAll('*')) {
        if (el.shadowRoot) { const h = deep(el.shadowRoot, css); if (h) return h; }
    }
    return null;
};
const host = deep(document, arguments[0]);
if (!host) return null;
if (!arguments[1]) return host;
return deep(host.shadowRoot || host, arguments[1]);
"""


def shadow(driver, host_css: str, inner_css: str | None = None):
    """The element ``inner_css`` inside the shadow root of the first ``host_css`` (or the host itself); both are
    looked for through nested shadow roots (Bokeh's layouts nest them)."""
    return driver.execute_script(_SHADOW_JS, host_css, inner_css)


def wait_for(predicate, timeout_s: float = 30.0, interval_s: float = 0.05):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(interval_s)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {predicate}")


_TEXT_JS = _SHADOW_JS.split("const host")[0] + """
const host = deep(document, arguments[0]);
const el = host && deep(host.shadowRoot || host, arguments[1]);
if (!el) return "";
return arguments[2] ? el.getAttribute(arguments[2]) : el.innerText;
"""


def text_of(driver, host_css: str, inner_css: str, attribute: str | None = None) -> str:
    """The text (or ``attribute``) of an element, read in the page in one step: Bokeh re-creates a widget's DOM
    when its content changes or it is shown, so a reference kept across steps goes stale."""
    return driver.execute_script(_TEXT_JS, host_css, inner_css, attribute) or ""


def evaluations(driver) -> int:
    n = text_of(driver, ".rt-status", "[data-evaluations]", "data-evaluations")
    return int(n) if n else 0


def metric_cell(driver, key: str) -> str:
    return text_of(driver, ".rt-metrics-table", f"tr[data-metric='{key}'] td.value")


def model_value(driver, name: str):
    return driver.execute_script("return Bokeh.documents[0].get_model_by_name(arguments[0]).value", name)


def page_text(driver) -> str:
    """Every text of the page, shadow roots included."""
    return driver.execute_script("""
        const out = [];
        const walk = (node) => { if (node.shadowRoot) walk(node.shadowRoot);
            for (const c of node.children || []) walk(c);
            if (node.nodeType === 1 && node.children.length === 0) out.push(node.textContent); };
        walk(document.body); return out.join('\\n');""")


def type_into(driver, box_class: str, text: str) -> None:
    from selenium.webdriver.common.keys import Keys

    box = shadow(driver, f".{box_class}", "input")
    box.clear()
    box.send_keys(text + Keys.ENTER)
