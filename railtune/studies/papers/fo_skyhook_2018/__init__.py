"""fo-skyhook-2018 — Zolotas & Goodall (2018), fractional-order skyhook damping for railway vehicles (VSD):
the quarter-car study, integer and fractional order, reproduced.

Modules by role: :mod:`.data` (the published values), :mod:`.config` (scenario and run settings),
:mod:`.designs` (the conventional designs of §4), :mod:`.scorecard_rows` (printed metrics against ours,
re-optimised designs and their indifference tolerances), :mod:`.tables` (Tables 2–3, conventional rows),
:mod:`.fractional` (the fractional rows of §6), :mod:`.grids` (design-space grids), :mod:`.figures`,
:mod:`.fractional_figures`, :mod:`.grid_figures` (the figures) and :mod:`.run` (``railtune reproduce
fo-skyhook-2018``: compute, draw and write).
"""

from __future__ import annotations

from pathlib import Path

from railtune.studies.papers import Paper

__all__ = ["PAPER", "reproduce"]


def reproduce(out: Path, seed: int | None, quick: bool) -> list[Path]:
    """``railtune reproduce fo-skyhook-2018``: :func:`.run.run_study`, imported when called (importing the package,
    e.g. for its :mod:`.data`, stays light)."""
    from railtune.studies.papers.fo_skyhook_2018.run import run_study

    return run_study(out, seed=seed, quick=quick)


PAPER = Paper(name="fo-skyhook-2018",
              title="Zolotas & Goodall (2018), fractional-order skyhook damping for railway vehicles",
              run=reproduce)
"""This paper, as :mod:`railtune.studies.registry` lists it."""
