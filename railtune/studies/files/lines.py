"""Where each key of a TOML document is written: key path → line number, for error messages.

:mod:`tomllib` gives values, not positions. :func:`key_lines` scans the text line by line and records
the line of every table header (``[vehicle]`` → ``vehicle``), array-of-tables entry
(``[[design.constraints]]`` → ``design.constraints[0]``, ``[1]``, …), assignment (``m = 30e3`` under
``[vehicle]`` → ``vehicle.m``; dotted keys ``a.b = 1`` → ``table.a.b``) and key of a one-line inline
table (``w_fc = {start = 1, stop = 3}`` → ``sweep.w_fc.start``). It is a best-effort locator, not a
parser: lines inside multi-line strings and arrays are skipped, and a key it cannot place simply has
no line.
"""

from __future__ import annotations

import re

__all__ = ["key_lines", "line_of"]

_BARE = r"[A-Za-z0-9_-]+"
_QUOTED = r'"(?:[^"\\]|\\.)*"|\'[^\']*\''
_KEY = rf"(?:{_BARE}|{_QUOTED})"
_DOTTED = rf"{_KEY}(?:\s*\.\s*{_KEY})*"
_HEADER = re.compile(rf"^\s*\[\s*({_DOTTED})\s*\]\s*(?:#.*)?$")
_ARRAY_HEADER = re.compile(rf"^\s*\[\[\s*({_DOTTED})\s*\]\]\s*(?:#.*)?$")
_ASSIGN = re.compile(rf"^\s*({_DOTTED})\s*=\s*(.*)$")
_INLINE_KEY = re.compile(rf"(?:^|[{{,])\s*({_DOTTED})\s*=")


def _split_key(dotted: str) -> list[str]:
    parts = re.findall(rf"{_KEY}", dotted)
    return [p[1:-1] if p[:1] in "\"'" else p for p in parts]


def _path(parts: list[str]) -> str:
    return ".".join(parts)


def key_lines(text: str) -> dict[str, int]:
    """Key path → 1-based line number of where it is written (first occurrence)."""
    lines: dict[str, int] = {}
    table: list[str] = []
    counts: dict[str, int] = {}
    in_multiline: str | None = None
    bracket_depth = 0
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw
        if in_multiline is not None:
            if in_multiline in line:
                in_multiline = None
            continue
        if bracket_depth > 0:
            bracket_depth += line.count("[") - line.count("]")
            continue
        m = _ARRAY_HEADER.match(line)
        if m:
            base = _path(_split_key(m.group(1)))
            index = counts.get(base, 0)
            counts[base] = index + 1
            table = [*_split_key(m.group(1))[:-1], f"{_split_key(m.group(1))[-1]}[{index}]"]
            lines.setdefault(base, number)
            lines.setdefault(_path(table), number)
            continue
        m = _HEADER.match(line)
        if m:
            table = _split_key(m.group(1))
            lines.setdefault(_path(table), number)
            continue
        m = _ASSIGN.match(line)
        if not m:
            continue
        key = [*table, *_split_key(m.group(1))]
        lines.setdefault(_path(key), number)
        rest = m.group(2)
        for quote in ('"""', "'''"):
            if rest.lstrip().startswith(quote) and rest.count(quote) == 1:
                in_multiline = quote
        stripped = rest.split("#", 1)[0] if '"' not in rest and "'" not in rest else rest
        if stripped.lstrip().startswith("{"):
            for inner in _INLINE_KEY.finditer(stripped):
                lines.setdefault(_path([*key, *_split_key(inner.group(1))]), number)
        elif stripped.lstrip().startswith("["):
            depth = stripped.count("[") - stripped.count("]")
            if depth > 0:
                bracket_depth = depth
    return lines


def line_of(lines: dict[str, int], path: str) -> int | None:
    """The line of ``path`` or of its nearest written ancestor (``a.b.c`` → ``a.b`` → ``a``)."""
    parts = path.split(".")
    while parts:
        candidate = ".".join(parts)
        if candidate in lines:
            return lines[candidate]
        parts.pop()
    return None
