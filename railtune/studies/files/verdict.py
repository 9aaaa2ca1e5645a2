"""A user study's verdict, the first section of its report (issue 20): did the design meet what was asked, what
does it achieve, and how does it compare with the other schemes of the study (the passive vehicle first).

Built from what the study already computed: the design's constraints (``[[design.constraints]]``, checked on the
assessment of the design) or its goals (``[[design.goals]]``, the robust design's per-goal table over the model
set), the objective, and the assessment table with one row per scheme.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import pandas as pd

from railtune.design.multistart import Constraint, feasible
from railtune.report import Paragraph, Section, TableBlock

__all__ = ["VERDICT_TITLE", "design_verdict"]

#: Title of the verdict section; the study engine puts a section of this title first.
VERDICT_TITLE = "Verdict"


def _number(value: Any) -> float:
    """A metric value as a float (NaN when it is missing or not a number: a sequence-valued metric, None)."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        return math.nan
    return number


def design_verdict(design: Mapping[str, Any], assessment: pd.DataFrame, key: str,
                   goals: pd.DataFrame | None = None, best_objective: float | None = None,
                   metrics: Mapping[str, float] | None = None) -> Section:
    """The verdict section of a study with a ``[design]``.

    ``assessment`` has one row per scheme, named in column ``key`` (the design's row is ``"design"``) and a
    column per metric; ``goals`` is a robust design's per-goal table (:meth:`railtune.design.robust.RobustResult.
    goal_table`), ``best_objective`` the optimiser's objective at the best design and ``metrics`` its metrics
    there (used for a constraint whose metric the assessment table does not list).
    """
    schemes = assessment.set_index(key) if not assessment.empty else pd.DataFrame()
    if "design" not in schemes.index:
        return Section(VERDICT_TITLE, [Paragraph(
            "No design: no start of the optimiser ended at a point meeting every constraint (every hard goal on "
            "every model); the tables below show every local optimum and why.")])
    row = schemes.loc["design"]
    checks: list[dict[str, Any]] = []
    soft: list[str] = []
    if goals is not None and not goals.empty:
        for g in goals.itertuples(index=False):         # each goal as the goal table names it (Goal.label)
            if g.kind == "soft":
                soft.append(f"{g.goal} = {_number(g.value):.5g}")
                continue
            checks.append({"requirement": g.goal, "design": _number(g.value), "met": bool(g.met),
                           "worst model": str(g.worst_model)})
    for c in design.get("constraints") or []:
        constraint = Constraint(c["metric"], upper=c["upper"], lower=c["lower"])
        known = c["metric"] in row or c["metric"] in (metrics or {})
        value = _number(row[c["metric"]] if c["metric"] in row else (metrics or {}).get(c["metric"], math.nan))
        # the design's own feasibility rule and tolerance, so a design the optimiser accepted reads as met
        met = (math.isfinite(value) and feasible([constraint], {c["metric"]: value})) if known else "not assessed"
        checks.append({"requirement": constraint.label, "design": value, "met": met})
    n_met = sum(c["met"] is True for c in checks)
    objective = design.get("objective")
    compared = list(dict.fromkeys([m for m in ([objective] if isinstance(objective, str) else [])
                                   + [c["metric"] for c in design.get("constraints") or []]
                                   + ([] if goals is None or goals.empty else list(goals["metric"]))
                                   if m in schemes.columns]))
    text = (f"The design meets {n_met} of {len(checks)} requirements" if checks else "The design has no hard "
            "requirement") + "."
    if soft:
        text += " Minimised: " + "; ".join(soft) + "."
    elif isinstance(objective, str) and objective in schemes.columns:
        value = _number(row[objective])
        text += f" Objective {objective} = {value:.5g}"
        if "passive" in schemes.index:
            ref = _number(schemes.loc["passive", objective])
            if math.isfinite(ref) and ref != 0:
                text += f" ({100 * (value / ref - 1):+.1f} % against passive, {ref:.5g})"
        text += "."
    elif best_objective is not None and math.isfinite(best_objective):
        text += f" Objective (soft goals) at the design: {best_objective:.5g}."
    blocks: list = [Paragraph(text)]
    if checks:
        blocks.append(TableBlock(pd.DataFrame(checks), "each requirement at the design", float_format=".5g"))
    others = [n for n in schemes.index if n != "design"]
    if compared and others:
        comp = []
        for m in compared:
            mine = _number(row[m])
            entry: dict[str, Any] = {"metric": m, "design": mine}
            for n in others:
                v = _number(schemes.loc[n, m])
                entry[str(n)] = v
                entry[f"change vs {n} [%]"] = 100 * (mine / v - 1) if math.isfinite(v) and v else math.nan
            comp.append(entry)
        blocks.append(TableBlock(pd.DataFrame(comp), "the design against the study's other schemes (nominal "
                                 "vehicle)", float_format=".4g"))
    return Section(VERDICT_TITLE, blocks)
