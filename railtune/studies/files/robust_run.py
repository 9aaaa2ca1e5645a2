"""The robust design of a study file, for every kind: ``[[design.goals]]`` over ``[design.models]``, and a
``[design.pareto]`` front.

The problem is built by the spec layer (:func:`railtune.spec.robust.robust_problem`) from the study's flat
values; this module solves it and writes what it finds: ``design.csv`` (the best design's parameters),
``goals.csv`` (per goal: aggregate, met, worst model), ``models.csv`` (every goal on every model),
``verdicts.csv`` (every other controller of the study on every model), ``optima.csv`` (every local optimum),
``front.csv`` and ``figures/front.png`` (every ε-point with ``dominated`` and ``knee``).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from railtune.design.pareto import ParetoFront, pareto_front
from railtune.design.robust import RobustProblem, RobustResult
from railtune.interop import results_frame
from railtune.parallel import run_map
from railtune.report import FigureBlock, KeyValueBlock, Paragraph, TableBlock, new_figure, save_figure, style
from railtune.spec.robust import robust_problem
from railtune.studies.files.common import QUICK_LIMITS, write_frame

__all__ = ["solve_robust", "robust_blocks", "front_figure"]


def solve_robust(kind: str, d: Mapping[str, Any], base: Mapping[str, Any], fixed: Mapping[str, Any], family: str,
                 name: str, seed: int, quick: bool) -> tuple[RobustProblem, RobustResult]:
    """The study's robust problem and its multi-start solve (quick: :data:`QUICK_LIMITS` starts)."""
    problem = robust_problem(kind, family, d["variables"], d["goals"], d["models"], base, fixed,
                             d.get("log_scale", True), name=name)
    n = min(d["n_starts"], QUICK_LIMITS["n_starts"]) if quick else d["n_starts"]
    return problem, problem.solve(n_starts=n, seed=seed, method=d["method"], quick=quick, map_fn=run_map())


def front_figure(front: ParetoFront, path: Path) -> Path:
    """The first two objectives: every feasible ε-point, the non-dominated ones joined, the knee marked."""
    a, b = (g.key for g in front.objectives[:2])
    p = front.points[front.points["feasible"]]
    with style():
        fig, ax = new_figure()
        dom = p[p["dominated"]]
        ax.plot(dom[a], dom[b], "o", color="0.7", label="dominated")
        f = front.front
        ax.plot(f[a], f[b], "o-", label="front")
        knee = front.knee
        if knee is not None:
            ax.plot([knee[a]], [knee[b]], "*", markersize=14, label="knee")
        units = [f" [{g.unit}]" if g.unit and g.unit != "-" else "" for g in front.objectives[:2]]
        ax.set_xlabel(a + units[0])
        ax.set_ylabel(b + units[1])
        ax.legend()
        return save_figure(fig, path)


def robust_blocks(problem: RobustProblem, result: RobustResult, d: Mapping[str, Any], others: Mapping[str, Any],
                  tmp: Path, tables: tuple[str, ...] | list[str], figures: tuple[str, ...] | list[str], seed: int,
                  quick: bool, found: dict | None = None) -> list:
    """Write the robust design's tables (module docstring) and return its report blocks; ``found`` receives the
    per-goal table and the objective at the best design (the study's verdict, without a second evaluation)."""
    blocks: list = [Paragraph(f"{len(problem.models)} models: " + ", ".join(m.name for m in problem.models) + ". "
                              "Goals: " + "; ".join(g.label for g in problem.goals) + ".")]
    if result.best is not None:
        per_model, per_goal = result.goal_table()
        if found is not None:
            found.update(goals=per_goal, best_objective=result.best.objective)
        blocks.append(KeyValueBlock({"objective (soft goals)": result.best.objective,
                                     **{f"x.{k}": v for k, v in (result.params or {}).items()},
                                     "feasible optima": f"{result.multistart.n_feasible} of "
                                                        f"{len(result.multistart.optima)}", "seed": seed},
                                    "best feasible robust design"))
        blocks.append(TableBlock(per_goal, "every goal: its aggregate over the models and the worst model "
                                 "(tables/goals.csv)", float_format=".5g"))
        blocks.append(TableBlock(per_model, "every goal on every model (tables/models.csv)", float_format=".5g"))
        frames = {"design": pd.DataFrame([{"parameter": k, "value": v} for k, v in (result.params or {}).items()]),
                  "goals": per_goal, "models": per_model}
        for name, frame in frames.items():
            if name in tables:
                write_frame(frame, tmp / "tables" / f"{name}.csv")
    else:
        blocks.append(Paragraph("No start ended at a design meeting every hard goal on every model: no 'design' "
                                "controller is assessed."))
    optima = results_frame(result)
    if "optima" in tables:
        write_frame(optima, tmp / "tables" / "optima.csv")
    blocks.append(TableBlock(optima, "every local optimum (tables/optima.csv)", float_format=".6g"))
    if others:
        verdicts = problem.verdicts(others)
        summary = verdicts.groupby("controller", sort=False).agg(
            models=("model", "size"), unstable=("stable", lambda s: int((~s).sum())),
            failing_a_hard_goal=("met", lambda s: int((~s).sum()))).reset_index()
        if "verdicts" in tables:
            write_frame(verdicts, tmp / "tables" / "verdicts.csv")
        blocks += [Paragraph("Every controller on every model of the set: how many are unstable and how many miss "
                             "a hard goal (tables/verdicts.csv has each model)."),
                   TableBlock(summary, "controllers on the model set", float_format=".5g")]
    if d.get("pareto") and result.best is None:
        blocks.append(Paragraph("No Pareto front: no design meets every hard goal on every model."))
    elif d.get("pareto"):
        pa = d["pareto"]
        front = pareto_front(problem, pa["objectives"], n_points=min(pa["points"], 5) if quick else pa["points"],
                             seed=seed, quick=quick, map_fn=run_map())
        if "front" in tables:
            write_frame(front.points, tmp / "tables" / "front.csv")
        knee = front.knee
        blocks.append(TableBlock(front.front, "the Pareto front: feasible, non-dominated points (tables/front.csv "
                                 "keeps every local optimum, dominated ones marked)", float_format=".5g"))
        if knee is not None:
            blocks.append(Paragraph("Knee: " + ", ".join(f"{n} = {float(knee[n]):.5g}" for n in problem.names) + "; "
                                    + ", ".join(f"{g.key} = {float(knee[g.key]):.5g}" for g in front.objectives)))
        if "front" in figures and np.any(front.points["feasible"]):
            blocks.append(FigureBlock(front_figure(front, tmp / "figures" / "front.png"),
                                      "Pareto front (" + " vs ".join(g.key for g in front.objectives[:2]) + ")"))
    return blocks
