"""Studies by name and ``railtune reproduce``: the paper packages of :mod:`railtune.studies.papers`, listed."""

from __future__ import annotations

from pathlib import Path

from railtune.errors import ParameterError, check_int
from railtune.progress import bar
from railtune.studies.papers import Paper, RunFunction, fo_skyhook_2018, tilt_pid_2017

__all__ = ["PAPERS", "STUDIES", "reproduce"]

#: The reproduced papers, in the order ``reproduce("all")`` runs them (each package declares its ``PAPER``).
PAPERS: tuple[Paper, ...] = (fo_skyhook_2018.PAPER, tilt_pid_2017.PAPER)

#: Study name → run function ``(out, seed, quick) -> written files``.
STUDIES: dict[str, RunFunction] = {paper.name: paper.run for paper in PAPERS}


def reproduce(study: str, out: str | Path, seed: int | None = None, quick: bool = False) -> list[Path]:
    """Run one study (or ``all``) and write its results under ``out/<study>/``; returns written files."""
    if seed is not None:
        seed = check_int("seed", seed, 0)
    names = list(STUDIES) if study == "all" else [study]
    for name in names:
        if name not in STUDIES:
            raise ParameterError("study", study, "one of " + ", ".join(["all", *STUDIES]))
    written: list[Path] = []
    with bar(len(names), "reproduce", "study") as progress:
        for name in names:
            progress.set_postfix_str(name)
            written += STUDIES[name](Path(out), seed, quick)
            progress.update(1)
    return written
