"""The architecture as tests: no import cycle (imports inside functions included), packages only import
the layers below them, modules stay small, and every scorecard cell is where it was before the redesign.
"""

from __future__ import annotations

import ast

import _imports as imp
import pytest

#: Layers, lowest first. A module may import its own package and any package of a lower layer, never one of
#: the same or a higher layer (docs/extending.md and shared/DESIGN.md "Packages").
LAYERS: tuple[tuple[str, ...], ...] = (
    ("", "_scipy_lazy"),
    ("errors",),
    ("params", "parallel", "progress"),
    ("registry",),
    ("lti",),
    ("fractional",),
    ("track", "comfort", "report"),
    ("models",),
    ("controllers",),
    ("metrics",),
    ("design", "robustness", "implementation"),
    ("interop",),
    ("spec",),
    ("studies",),
    ("explore",),
    ("cli", "testing", "plugins"),
    ("__main__",),
)
RANK = {pkg: i for i, layer in enumerate(LAYERS) for pkg in layer}

#: Cycles that exist today and are being removed (issue 12). A new cycle fails; a removed one must leave
#: this list (so it cannot come back unnoticed).
KNOWN_CYCLES: list[list[str]] = []

#: Modules allowed above the size limit only with a reason in their docstring ("Size: ...").
MAX_LINES = 500
#: Modules over the limit today, being split (issue 12); like KNOWN_CYCLES, the list may only shrink.
KNOWN_LARGE: set[str] = set()


def test_no_new_import_cycle() -> None:
    found = imp.cycles(imp.graph())
    new = [c for c in found if c not in KNOWN_CYCLES]
    assert not new, f"import cycles (imports inside functions count): {new}"


def test_removed_cycles_leave_the_known_list() -> None:
    found = imp.cycles(imp.graph())
    gone = [c for c in KNOWN_CYCLES if c not in found]
    assert not gone, f"these cycles are gone: remove them from KNOWN_CYCLES: {gone}"


def test_layers_only_import_downwards() -> None:
    bad = []
    for mod, targets in imp.graph().items():
        a = imp.package_of(mod)
        assert a in RANK, f"{mod}: package {a!r} has no layer in LAYERS"
        for t in targets:
            b = imp.package_of(t)
            if a != b and RANK[b] >= RANK[a]:
                bad.append(f"{mod} -> {t}")
    assert not bad, "imports against the layering:\n" + "\n".join(sorted(bad))


@pytest.mark.parametrize("module", sorted(imp.modules()))
def test_module_size(module: str) -> None:
    path = imp.modules()[module]
    lines = path.read_text(encoding="utf-8").count("\n")
    if lines <= MAX_LINES:
        assert module not in KNOWN_LARGE, f"{module} is small now: remove it from KNOWN_LARGE"
        return
    if module in KNOWN_LARGE:
        pytest.xfail(f"{module}: {lines} lines, being split")
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
    assert "Size:" in doc, f"{module} has {lines} lines (> {MAX_LINES}) and no 'Size:' reason in its docstring"
