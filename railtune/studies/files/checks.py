"""Collecting validation of a parsed study file: every problem at once, each with path, value, expectation, line.

A :class:`Checker` walks the parsed TOML (nested dicts/lists) and records a :class:`Problem` for every
key that is unknown, missing, of the wrong type or out of range, instead of stopping at the first. The
schemas of the study kinds (:mod:`railtune.studies.files.vertical`, :mod:`railtune.studies.files.tilt`) are
written with its helpers; :meth:`Checker.param` checks a key by the parameter declaration of the object it
builds, so a study file and the Python API accept the same values. :class:`StudyFileError` carries the list.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from numbers import Real
from typing import Any

from railtune.errors import ParameterError, ParameterTypeError
from railtune.params import Param
from railtune.studies.files.lines import line_of

__all__ = ["Problem", "StudyFileError", "StudySyntaxError", "Checker", "MISSING"]


class _Missing:
    def __repr__(self) -> str:
        return "<missing>"


#: Marks a value that is absent from the study file.
MISSING: Any = _Missing()


def _show(value: Any) -> str:
    if value is MISSING:
        return "(missing)"
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k} = {_show(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_show(v) for v in value) + "]"
    return str(value)


@dataclass(frozen=True)
class Problem:
    """One problem in a study file: key path (``vehicle.m``), the value found, what was expected, line."""

    path: str
    value: Any
    expected: str
    line: int | None = None

    def __str__(self) -> str:
        where = f"line {self.line}: " if self.line is not None else ""
        return f"{where}{self.path} = {_show(self.value)}: expected {self.expected}"


class StudyFileError(ParameterError):
    """A study file with one or more problems; ``problems`` lists them all, ``str()`` shows every one."""

    def __init__(self, source: str, problems: Sequence[Problem]) -> None:
        self.source = source
        self.problems = tuple(problems)
        self.name = source
        self.value = f"{len(self.problems)} problem(s)"
        self.valid = "a valid study file"
        n = len(self.problems)
        head = f"{source}: {n} problem{'s' if n != 1 else ''} in the study file"
        message = head + "".join(f"\n  {p}" for p in self.problems)
        ValueError.__init__(self, message)


class StudySyntaxError(StudyFileError):
    """The file is not valid TOML (one problem: the parser's message and its line)."""

    def __init__(self, source: str, message: str, line: int | None) -> None:
        super().__init__(source, [Problem("<file>", MISSING, "valid TOML", line)])
        where = f"line {line}: " if line is not None else ""
        ValueError.__init__(self, f"{source}: {where}invalid TOML: {message}")


class Checker:
    """Collects :class:`Problem` s; the ``lines`` map locates each key path in the source text."""

    def __init__(self, lines: Mapping[str, int], base_dir: str | None = None) -> None:
        self.lines = dict(lines)
        self.problems: list[Problem] = []
        #: the study file's folder: file paths in it (a vehicle's ``file_parameters``) are relative to it
        self.base_dir = base_dir

    # ------------------------------------------------------------------ recording
    def add(self, path: str, value: Any, expected: str) -> None:
        self.problems.append(Problem(path, value, expected, line_of(self.lines, path)))

    def keys(self, path: str, table: Mapping[str, Any], allowed: Iterable[str], what: str = "") -> None:
        """Every key of ``table`` must be in ``allowed`` (a did-you-mean suggestion is added)."""
        allowed = list(allowed)
        for key in table:
            if key not in allowed:
                close = _suggest(key, allowed)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                valid = ", ".join(allowed) if allowed else "no keys"
                label = f"a key of {what or path}: " if (what or path) else "a section: "
                self.add(f"{path}.{key}" if path else key, table[key], f"{label}{valid}{hint}")

    # ------------------------------------------------------------------ typed getters
    def table(self, path: str, parent: Mapping[str, Any], key: str, required: bool = False) -> dict[str, Any]:
        value = parent.get(key, MISSING)
        if value is MISSING:
            if required:
                self.add(path, MISSING, "a table")
            return {}
        if not isinstance(value, Mapping):
            self.add(path, value, "a table")
            return {}
        return dict(value)

    def number(self, path: str, table: Mapping[str, Any], key: str, default: Any = MISSING, *,
               low: float | None = None, high: float | None = None, low_open: bool = False,
               high_open: bool = False, unit: str = "") -> Any:
        """A finite real number in the given range; ``default`` if absent (MISSING default = required)."""
        value = table.get(key, MISSING)
        if value is MISSING:
            if default is MISSING:
                self.add(path, MISSING, "a number" + (f" [{unit}]" if unit else ""))
            return None if default is MISSING else default   # required and absent: reported
        expect = _range_text(low, high, low_open, high_open, unit)
        if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(float(value)):
            self.add(path, value, expect)
            return default if default is not MISSING else None
        v = float(value)
        bad = ((low is not None and (v <= low if low_open else v < low))
               or (high is not None and (v >= high if high_open else v > high)))
        if bad:
            self.add(path, value, expect)
            return default if default is not MISSING else None
        return v

    def integer(self, path: str, table: Mapping[str, Any], key: str, default: Any = MISSING,
                minimum: int = 0, maximum: int | None = None) -> Any:
        value = table.get(key, MISSING)
        expect = f"an integer >= {minimum}" + (f" and <= {maximum}" if maximum is not None else "")
        if value is MISSING:
            if default is MISSING:
                self.add(path, MISSING, expect)
            return None if default is MISSING else default   # required and absent: reported
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum or (
                maximum is not None and value > maximum):
            self.add(path, value, expect)
            return default if default is not MISSING else None
        return int(value)

    def choice(self, path: str, table: Mapping[str, Any], key: str, choices: Sequence[str],
               default: Any = MISSING) -> Any:
        value = table.get(key, MISSING)
        if value is MISSING:
            if default is MISSING:
                self.add(path, MISSING, "one of " + ", ".join(choices))
            return None if default is MISSING else default   # required and absent: reported
        if not isinstance(value, str) or value not in choices:
            close = _suggest(str(value), list(choices))
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            self.add(path, value, "one of " + ", ".join(choices) + hint)
            return None
        return value

    def boolean(self, path: str, table: Mapping[str, Any], key: str, default: bool) -> bool:
        value = table.get(key, MISSING)
        if value is MISSING:
            return default
        if not isinstance(value, bool):
            self.add(path, value, "true or false")
            return default
        return value

    def string(self, path: str, table: Mapping[str, Any], key: str, default: Any = MISSING,
               pattern: str | None = None, expect: str = "a string") -> Any:
        import re

        value = table.get(key, MISSING)
        if value is MISSING:
            if default is MISSING:
                self.add(path, MISSING, expect)
            return None if default is MISSING else default   # required and absent: reported
        if not isinstance(value, str) or (pattern is not None and not re.fullmatch(pattern, value)):
            self.add(path, value, expect)
            return None
        return value

    def string_list(self, path: str, table: Mapping[str, Any], key: str, choices: Sequence[str],
                    default: Sequence[str]) -> list[str]:
        value = table.get(key, MISSING)
        if value is MISSING:
            return list(default)
        if not isinstance(value, list):
            self.add(path, value, "a list of names among " + ", ".join(choices))
            return list(default)
        out = []
        for i, item in enumerate(value):
            if not isinstance(item, str) or item not in choices:
                self.add(f"{path}[{i}]", item, "one of " + ", ".join(choices))
            elif item not in out:
                out.append(item)
        return out

    def param(self, path: str, table: Mapping[str, Any], key: str, p: Param, default: Any = None) -> Any:
        """The value of ``key`` checked by its declaration ``p`` (:class:`railtune.params.Param`): range, type
        and choices as the object it builds checks them, recorded as a problem instead of raised. Absent:
        ``default`` (a required parameter without one is a problem)."""
        value = table.get(key, MISSING)
        if value is MISSING:
            if p.required and default is None:
                self.add(path, MISSING, p.range_text())
            return default
        if p.kind == "text":
            return value                                 # its owner parses it (bands: :meth:`band`)
        try:
            return p.check(value, key)
        except (ParameterError, ParameterTypeError) as exc:
            close = _suggest(str(value), list(p.choices)) if p.kind == "choice" else []
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            self.add(path, value, f"{exc.valid}{hint}")
            return None

    def band(self, path: str, table: Mapping[str, Any], key: str, unit: str) -> tuple[float, float] | None:
        """``[LO, HI]`` or ``"LO:HI"`` with 0 < LO < HI; ``None`` when absent or bad."""
        value = table.get(key, MISSING)
        if value is MISSING:
            return None
        expect = f"[LO, HI] or \"LO:HI\" in {unit} with 0 < LO < HI"
        try:
            if isinstance(value, str):
                lo_s, sep, hi_s = value.partition(":")
                if not sep:
                    raise ValueError
                lo, hi = float(lo_s), float(hi_s)
            elif isinstance(value, list) and len(value) == 2 and all(
                    isinstance(v, Real) and not isinstance(v, bool) for v in value):
                lo, hi = float(value[0]), float(value[1])
            else:
                raise ValueError
        except ValueError:
            self.add(path, value, expect)
            return None
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
            self.add(path, value, expect)
            return None
        return lo, hi


def _suggest(word: str, candidates: list[str]) -> list[str]:
    """The closest candidate (difflib), else one that is a prefix of ``word`` or starts with it."""
    close = difflib.get_close_matches(word, candidates, n=1, cutoff=0.6)
    if close:
        return close
    prefixes = sorted((c for c in candidates if word.startswith(c) or c.startswith(word)), key=len, reverse=True)
    return prefixes[:1]


def _range_text(low: float | None, high: float | None, low_open: bool, high_open: bool, unit: str) -> str:
    u = f" [{unit}]" if unit else ""
    if low is not None and high is not None:
        return f"a number in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}{u}"
    if low is not None:
        return f"a number {'>' if low_open else '>='} {low:g}{u}"
    if high is not None:
        return f"a number {'<' if high_open else '<='} {high:g}{u}"
    return f"a finite number{u}"
