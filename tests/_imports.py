"""The import graph of the ``railtune`` package, read from the source (no code is imported or run).

Every ``import``/``from … import`` statement counts, at module level or inside a function, class or
``if TYPE_CHECKING`` block alike: an import hidden inside a function is still a dependency (and a cycle
through one is still a cycle, only deferred to run time). ``from railtune.x import y`` is an edge to
``railtune.x.y`` when that is a module of the package, else to ``railtune.x``.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "railtune"


def module_name(path: Path) -> str:
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def modules() -> dict[str, Path]:
    """Module name → source file, every module of the package."""
    return {module_name(p): p for p in sorted(ROOT.rglob("*.py"))}


def _resolve(name: str, known: set[str]) -> str | None:
    """The longest prefix of ``name`` that is a module of the package."""
    parts = name.split(".")
    while parts:
        cand = ".".join(parts)
        if cand in known:
            return cand
        parts.pop()
    return None


def imports_of(path: Path, known: set[str]) -> set[str]:
    """Modules of the package imported anywhere in the file (relative imports resolved)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    me = module_name(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("railtune"):
                    target = _resolve(alias.name, known)
                    if target:
                        out.add(target)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if not mod.startswith("railtune"):
                continue
            for alias in node.names:
                target = _resolve(f"{mod}.{alias.name}", known)
                if target:
                    out.add(target)
    out.discard(me)
    return out


def graph() -> dict[str, set[str]]:
    """Module → the package modules it imports; a package's ``__init__`` also reaches its parent's."""
    mods = modules()
    known = set(mods)
    g = {m: imports_of(p, known) for m, p in mods.items()}
    # importing railtune.a.b runs railtune/__init__ and railtune/a/__init__ first
    for m in list(g):
        for t in list(g[m]):
            parts = t.split(".")
            for k in range(1, len(parts)):
                parent = ".".join(parts[:k])
                if parent in known and parent != m and not m.startswith(parent + "."):
                    g[m].add(parent)
    return g


def cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(g.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def package_of(module: str) -> str:
    """``railtune.lti.zpk`` → ``lti``; top-level modules (``railtune.errors``) → their own name."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""
