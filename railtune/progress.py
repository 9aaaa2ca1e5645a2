"""Progress bars on long work — reproductions, study runs, sweeps, multi-starts, Monte Carlo sets — through tqdm
(chosen for being the field's standard, small and dependency-free), shown only where someone watches:

* on a terminal (stderr is a TTY), in the main process (never from a worker process or a Dask worker, whose
  bars would interleave), and
* not inside :func:`quiet` (``railtune --quiet``) or with ``RAILTUNE_QUIET=1``.

Everything else — output files, tables, ``wrote …`` lines — is the same with or without bars.

    for result in track(executor_map(solve, starts), total=len(starts), desc="multi-start", unit="start"):
        ...
"""

from __future__ import annotations

import multiprocessing
import os
import sys
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from typing import Any, TypeVar

__all__ = ["QUIET_ENV", "quiet", "enabled", "bar", "track"]

QUIET_ENV = "RAILTUNE_QUIET"
_QUIET: ContextVar[bool] = ContextVar("railtune_quiet", default=False)
T = TypeVar("T")


@contextmanager
def quiet(on: bool = True) -> Iterator[None]:
    """No progress bars inside the block (``on``; ``False`` leaves the setting as it is)."""
    token = _QUIET.set(True) if on else None
    try:
        yield
    finally:
        if token is not None:
            _QUIET.reset(token)


def enabled() -> bool:
    """Whether a bar would be drawn here and now (module docstring)."""
    if _QUIET.get() or os.environ.get(QUIET_ENV, "") not in ("", "0"):
        return False
    if multiprocessing.current_process().name != "MainProcess":
        return False
    stream = sys.stderr
    return bool(stream is not None and hasattr(stream, "isatty") and stream.isatty())


def bar(total: int, desc: str, unit: str = "it") -> Any:
    """A tqdm bar on stderr (disabled where :func:`enabled` is false: then every call on it is a no-op); it
    disappears when done (``leave=False``), so the terminal keeps only the command's own output."""
    from tqdm import tqdm  # loaded with the first bar: the CLI imports this module at start-up

    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=False, dynamic_ncols=True,
                disable=not enabled(), mininterval=0.2)


def track(items: Iterable[T], total: int, desc: str, unit: str = "it") -> Iterator[T]:
    """``items`` as they arrive, ticking a :func:`bar` (an executor's map that returns a list ticks at its end)."""
    with bar(total, desc, unit) as b:
        for item in items:
            b.update(1)
            yield item
