"""Error types and parameter validation shared by the whole package.

Every error raised for bad input names the parameter, the value received and the valid range, so that a
user (or the CLI, which prints ``str(error)`` on one line and exits with status 2) can fix the input
without reading a traceback. The classes subclass the built-in ``ValueError``/``TypeError`` so callers
that catch those keep working.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from numbers import Real
from typing import Any, TypeVar

T = TypeVar("T")

__all__ = [
    "RailtuneError",
    "ParameterError",
    "ParameterTypeError",
    "ToolchainError",
    "OutputError",
    "EngineError",
    "RailtuneWarning",
    "PointFailedWarning",
    "describe_failure",
    "guarded",
    "check_real",
    "check_positive",
    "check_nonnegative",
    "check_in_range",
    "check_choice",
    "check_int",
]


class RailtuneError(Exception):
    """Base class of every error the package raises on purpose."""


class ParameterError(RailtuneError, ValueError):
    """A parameter has a value outside its valid range (or a name that does not exist)."""

    def __init__(self, name: str, value: Any, valid: str, detail: str = "") -> None:
        self.name = name
        self.value = value
        self.valid = valid
        message = f"{name}={_show(value)} is invalid: expected {valid}"
        if detail:
            message += f" ({detail})"
        super().__init__(message)


class ParameterTypeError(RailtuneError, TypeError):
    """A parameter has the wrong type (e.g. a string where a number is needed)."""

    def __init__(self, name: str, value: Any, expected: str) -> None:
        self.name = name
        self.value = value
        self.valid = expected
        super().__init__(f"{name}={_show(value)} has type {type(value).__name__}: expected {expected}")


class ToolchainError(RailtuneError):
    """An outside build tool (the C compiler, CMake) is missing or failed; the message says which and ends with
    the tool's last output lines."""


class OutputError(RailtuneError, OSError):
    """Results could not be written (disk full, quota, read-only or unwritable folder): the message names the
    folder and the system's reason; an earlier result in that folder is intact (:mod:`railtune.report.output`).
    An ``OSError`` too, so callers that caught the system's error still catch it."""

    def __init__(self, path: str, reason: str, file: str = "") -> None:
        self.path, self.reason, self.file = path, reason, file
        where = f" ({file})" if file else ""
        super().__init__(f"could not write {path}: {reason}{where}; earlier results there are intact")


class EngineError(RailtuneError):
    """The engine a run was given failed under it (a Dask scheduler lost mid-run): the message names the engine
    and what happened; nothing of the run was written, earlier results are intact."""


class RailtuneWarning(UserWarning):
    """A warning of the package's own; ``railtune`` prints it as one line, ``railtune: warning: …``."""


class PointFailedWarning(RailtuneWarning):
    """One point of a sweep, a Monte Carlo set or one start of a multi-start raised an unexpected error: it is
    reported with its parameters and left empty (infeasible), every other point is kept."""


def describe_failure(exc: BaseException) -> str:
    """``Type: message`` of an unexpected error, on one line (for :class:`PointFailedWarning`)."""
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def guarded(fn: Callable[..., T], *args: Any) -> tuple[T | None, str]:
    """``(fn(*args), "")``, or ``(None, "Type: message")`` when it raises an unexpected error — one point of a
    sweep, a Monte Carlo set or a multi-start, which then costs only that point. A :class:`RailtuneError` (bad
    input) is raised as it is: it stays an error of the whole run."""
    try:
        return fn(*args), ""
    except RailtuneError:
        raise
    except Exception as exc:
        return None, describe_failure(exc)


def _show(value: Any) -> str:
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else str(value)
    shape = getattr(value, "shape", None)
    if isinstance(shape, tuple) and getattr(value, "size", 0) > 8:
        return _show_array(value)      # a grid of thousands of values would bury the message
    return repr(value) if isinstance(value, str) else str(value)


def _show_array(value: Any) -> str:
    """A large array as its shape and range (and how many entries are not finite), not its every element."""
    try:
        import numpy as np  # here, not at the top: railtune.errors is imported before anything else, numpy-free

        a = np.asarray(value, float)
        finite = np.isfinite(a)
        span = f", from {a[finite].min():g} to {a[finite].max():g}" if finite.any() else ""
        bad = f", {int((~finite).sum())} not finite" if not finite.all() else ""
        return f"<array of shape {a.shape}{span}{bad}>"
    except (TypeError, ValueError):
        return f"<array of shape {value.shape}>"


def check_real(name: str, value: Any) -> float:
    """Return ``value`` as a finite float, or raise naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, Real):
        try:
            import numpy as np

            if isinstance(value, np.generic) and np.isrealobj(value) and not isinstance(value, np.bool_):
                value = float(value)
            else:
                raise ParameterTypeError(name, value, "a real number")
        except ImportError:  # pragma: no cover - numpy is a hard dependency
            raise ParameterTypeError(name, value, "a real number") from None
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(name, value, "a finite real number")
    return value


def check_positive(name: str, value: Any, unit: str = "") -> float:
    """Finite and > 0."""
    value = check_real(name, value)
    if value <= 0.0:
        raise ParameterError(name, value, f"a finite number > 0{(' ' + unit) if unit else ''}")
    return value


def check_nonnegative(name: str, value: Any, unit: str = "") -> float:
    """Finite and >= 0."""
    value = check_real(name, value)
    if value < 0.0:
        raise ParameterError(name, value, f"a finite number >= 0{(' ' + unit) if unit else ''}")
    return value


def check_in_range(
    name: str,
    value: Any,
    low: float,
    high: float,
    *,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
) -> float:
    """Finite and inside the interval [low, high] (ends open where asked)."""
    value = check_real(name, value)
    too_low = value <= low if low_open else value < low
    too_high = value >= high if high_open else value > high
    if too_low or too_high:
        lo = "(" if low_open else "["
        hi = ")" if high_open else "]"
        raise ParameterError(name, value, f"a number in {lo}{low:g}, {high:g}{hi}{(' ' + unit) if unit else ''}")
    return value


def check_int(name: str, value: Any, minimum: int) -> int:
    """An integer >= ``minimum`` (floats with integral value are accepted)."""
    if isinstance(value, bool):
        raise ParameterTypeError(name, value, f"an integer >= {minimum}")
    if isinstance(value, Real) and float(value).is_integer():
        value = int(value)
    if not isinstance(value, int):
        raise ParameterTypeError(name, value, f"an integer >= {minimum}")
    if value < minimum:
        raise ParameterError(name, value, f"an integer >= {minimum}")
    return value


def check_choice(name: str, value: Any, choices: tuple[str, ...] | list[str]) -> str:
    """One of ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise ParameterError(name, value, "one of " + ", ".join(choices))
    return value
