"""Every ```python block of README.md and docs/*.md runs.

The blocks of one file run in order in one fresh namespace (a later block may use what an earlier one
defined), in a subprocess that imports this checkout's railtune, with matplotlib's Agg backend, in a
temporary working directory holding a link to ``examples/`` (the docs' relative paths are those of the
repository root; whatever a block writes lands in the temporary directory). Each block is one test case,
named by file and the line of its first line of code; a failure shows the traceback with the Markdown
file's own line numbers. Shell sessions and program output are fenced ```bash / ```text, never ```python,
and every fence names its language, so no Python block escapes the test by being unlabelled.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
PYTHON = {"python", "py", "python3"}
_OPEN = re.compile(r"^(?P<indent>[ ]*)(?P<fence>`{3,}|~{3,})\s*(?P<info>[^`]*)$")


@dataclass(frozen=True)
class Block:
    path: Path
    line: int  # 1-based line of the block's first line of code
    lang: str
    code: str

    @property
    def name(self) -> str:
        return f"{self.path.relative_to(ROOT).as_posix()}:{self.line}"


def fenced_blocks(path: Path) -> list[Block]:
    """Every fenced code block of a Markdown file (``` or ~~~ fences, also indented in a list item; an
    unclosed fence is an error)."""
    lines = path.read_text(encoding="utf-8").splitlines()
    out: list[Block] = []
    i = 0
    while i < len(lines):
        m = _OPEN.match(lines[i])
        if not m:
            i += 1
            continue
        indent, fence = len(m["indent"]), m["fence"]
        lang = m["info"].split()[0].lower() if m["info"].strip() else ""
        close = re.compile(rf"^ *{re.escape(fence[0])}{{{len(fence)},}}\s*$")
        j = i + 1
        while j < len(lines) and not close.match(lines[j]):
            j += 1
        if j == len(lines):
            raise AssertionError(f"{path.relative_to(ROOT)}:{i + 1}: fence never closed")
        body = [ln[min(indent, len(ln) - len(ln.lstrip(" "))):] for ln in lines[i + 1:j]]  # a list item's indent
        out.append(Block(path, i + 2, lang, "\n".join(body) + "\n"))
        i = j + 1
    return out


PY_BLOCKS = [b for p in DOCS for b in fenced_blocks(p) if b.lang in PYTHON]

#: Runs in the subprocess: the blocks (JSON on stdin) in order in one namespace; a JSON report to argv[1].
_RUNNER = r"""
import json, sys, time, traceback
blocks = json.load(sys.stdin)
namespace = {"__name__": "__main__", "__builtins__": __builtins__}
report, failed = {}, None
for b in blocks:
    if failed is not None:
        report[b["line"]] = {"status": "not run", "after": failed}
        continue
    t0 = time.perf_counter()
    try:
        code = compile("\n" * (b["line"] - 1) + b["code"], b["file"], "exec")
        exec(code, namespace)
        report[b["line"]] = {"status": "passed", "seconds": time.perf_counter() - t0}
    except BaseException as exc:
        failed = b["line"]
        tb = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__.tb_next))  # from the block on
        report[b["line"]] = {"status": "failed", "traceback": tb}
    sys.stdout.flush()
    sys.stderr.flush()
with open(sys.argv[1], "w", encoding="utf-8") as f:
    json.dump(report, f)
"""

_REPORTS: dict[Path, dict[str, Any]] = {}


def _run_file(path: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """Run all Python blocks of ``path`` once (cached for the file's other test cases)."""
    if path not in _REPORTS:
        work = tmp_path_factory.mktemp("docs")
        (work / "examples").symlink_to(ROOT / "examples", target_is_directory=True)
        blocks = [{"file": str(b.path.relative_to(ROOT)), "line": b.line, "code": b.code}
                  for b in PY_BLOCKS if b.path == path]
        env = {**os.environ, "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
               "PYTHONPATH": os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}
        env.pop("RAILTUNE_DASK", None)
        proc = subprocess.run([sys.executable, "-c", _RUNNER, str(work / "report.json")], input=json.dumps(blocks),
                              capture_output=True, text=True, timeout=300, env=env, cwd=str(work))
        report_file = work / "report.json"
        if proc.returncode != 0 or not report_file.exists():
            pytest.fail(f"the runner of {path.relative_to(ROOT)} crashed (exit {proc.returncode}):\n{proc.stderr}")
        report = json.loads(report_file.read_text(encoding="utf-8"))
        _REPORTS[path] = {"blocks": report, "stdout": proc.stdout, "stderr": proc.stderr}
    return _REPORTS[path]


@pytest.mark.parametrize("block", PY_BLOCKS, ids=lambda b: b.name)
def test_doc_block_runs(block: Block, tmp_path_factory: pytest.TempPathFactory) -> None:
    run = _run_file(block.path, tmp_path_factory)
    result = run["blocks"][str(block.line)]
    rel = block.path.relative_to(ROOT).as_posix()
    if result["status"] == "not run":
        first = run["blocks"][str(result["after"])]["traceback"].strip().splitlines()[-1]
        pytest.fail(f"{block.name} not run: the block at {rel}:{result['after']} failed first ({first})",
                    pytrace=False)
    if result["status"] == "failed":
        stderr = run["stderr"].strip()
        pytest.fail(f"{block.name} failed\n{result['traceback']}"
                    + (f"\n--- stderr of the file's run ---\n{stderr[-3000:]}" if stderr else ""), pytrace=False)


def test_the_docs_have_python_blocks() -> None:
    files = {b.path.name for b in PY_BLOCKS}
    assert {"README.md", "user-guide.md", "study-files.md"} <= files, files


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_fence_names_its_language(path: Path) -> None:
    unnamed = [b.line - 1 for b in fenced_blocks(path) if not b.lang]
    assert not unnamed, (f"{path.relative_to(ROOT)}: fences without a language at lines {unnamed} "
                         "(```python runs in this test; shell is ```bash, output ```text)")


def test_parameter_reference_is_generated_from_the_declarations():
    """docs/parameters.md is exactly what the registries declare (regenerate:
    ``railtune --no-plugins describe --markdown > docs/parameters.md``)."""
    from railtune.cli.describe import reference_markdown

    text = (ROOT / "docs" / "parameters.md").read_text(encoding="utf-8")
    assert text == reference_markdown(), ("docs/parameters.md differs from the declarations: regenerate it with "
                                          "`railtune --no-plugins describe --markdown > docs/parameters.md`")
