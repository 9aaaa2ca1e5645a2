"""Studies by name and ``railtune reproduce``."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from railtune.errors import ParameterError, check_int

__all__ = ["STUDIES", "reproduce"]


def _fo_skyhook(out: Path, seed: int | None, quick: bool) -> list[Path]:
    from railtune.studies.papers.fo_skyhook_2018.run import run_study

    return run_study(out, seed=seed, quick=quick)


def _tilt_pid(out: Path, seed: int | None, quick: bool) -> list[Path]:
    from railtune.studies.papers.tilt_pid_2017.run import run_study

    return run_study(out, seed=seed, quick=quick)


STUDIES: dict[str, Callable[[Path, int | None, bool], list[Path]]] = {
    "fo-skyhook-2018": _fo_skyhook,
    "tilt-pid-2017": _tilt_pid,
}


def reproduce(study: str, out: str | Path, seed: int | None = None, quick: bool = False) -> list[Path]:
    """Run one study (or ``all``) and write its results under ``out/<study>/``; returns written files."""
    if seed is not None:
        seed = check_int("seed", seed, 0)
    names = list(STUDIES) if study == "all" else [study]
    for name in names:
        if name not in STUDIES:
            raise ParameterError("study", study, "one of " + ", ".join(["all", *STUDIES]))
    written: list[Path] = []
    for name in names:
        written += STUDIES[name](Path(out), seed, quick)
    return written
