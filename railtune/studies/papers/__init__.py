"""The reproductions of the published papers, one package per paper, and the declaration they share.

Each paper package declares itself once as ``PAPER``, a :class:`Paper` (its study name, title and run
function); :mod:`railtune.studies.registry` lists them for ``railtune reproduce``. The study-file (TOML)
engine is not here: it is ``railtune.studies.toml_*``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Paper", "RunFunction"]

RunFunction = Callable[[Path, int | None, bool], list[Path]]
"""``run(out, seed, quick)``: compute a paper's study, write it under ``out/<name>/``, return the written files."""


@dataclass(frozen=True)
class Paper:
    """A reproduced paper: ``name`` is its study name in ``railtune reproduce`` and its output folder,
    ``title`` the paper (authors, year, title), ``run`` its :data:`RunFunction`."""

    name: str
    title: str
    run: RunFunction
