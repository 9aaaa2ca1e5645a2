"""tilt-pid-2017 — Hassan, Zolotas & Margetts (2017), optimised PID control for tilting trains (SSCE): the
ARB tilt study reproduced, and its Table 4 re-optimised.

Modules by role: :mod:`.data` (the published values), :mod:`.config` (scenario, run settings, the study's
names), :mod:`.compute` (every number of Tables 5–6 and the figures), :mod:`.tables` (the scorecards of the
printed controllers: Tables 5–6, §4.1, rankings, Table 3 constraints), :mod:`.design` (Table 4
re-optimised, the robustness data of Tables 8–9 and Figs 14–15, the FO-PID), :mod:`.design_tables` (their
scorecards), :mod:`.figures` and :mod:`.run` (``railtune reproduce tilt-pid-2017``: compute, draw and write).
"""

from __future__ import annotations

from pathlib import Path

from railtune.studies.papers import Paper

__all__ = ["PAPER", "reproduce"]


def reproduce(out: Path, seed: int | None, quick: bool) -> list[Path]:
    """``railtune reproduce tilt-pid-2017``: :func:`.run.run_study`, imported when called (importing the package,
    e.g. for its :mod:`.data`, stays light)."""
    from railtune.studies.papers.tilt_pid_2017.run import run_study

    return run_study(out, seed=seed, quick=quick)


PAPER = Paper(name="tilt-pid-2017",
              title="Hassan, Zolotas & Margetts (2017), optimised PID control for tilting trains",
              run=reproduce)
"""This paper, as :mod:`railtune.studies.registry` lists it."""
