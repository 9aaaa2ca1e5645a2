"""Pareto fronts of two or three goals over a model set: ε-constraint sweeps of the multi-start.

For objectives f₁, f₂ (, f₃) — goals on metrics, each aggregated over the models (worst case or mean) — the
front runs between the anchors, the designs that minimise each objective alone, and is traced by ε-problems:
one objective minimised subject to the problem's hard goals and the others bounded. Two objectives: the widest
gap of the front so far is bisected (:func:`_bisected`), so the points spread along the front; three: an ε-grid
(:func:`_gridded`). Each ε-problem is an ordinary :class:`~railtune.design.robust.RobustProblem` solve (SLSQP
with COBYLA fallback) from explicit starts, the solves of a round run on the executor in parallel, and the
result is a pure function of the problem and the seed (byte-identical CSV, locally or on Dask).

Why ε-constraint and not an evolutionary library — measured (``benchmarks/bench_pareto.py``, 2026-12-24) on
issue 15's skyhook front (self-zero skyhook c_t, ω_fc, ζ; ride quality against max deflection, ride quality
≤ 5 %g, nominal quarter car): this sweep with 9 points took 516 evaluations (2.1 s; 1 027 before the solver's
evaluation cache kept more than the last point, 2026-12-25) for a hypervolume of 954.7; pymoo 0.6.2's NSGA-II
(population 40) reached 981.5 (103 %, 40 points) with 520 evaluations — more front per evaluation — but its
designs are not optimal: at equal deflection their ride quality is worse than the local
optimum by 2.1 % (median) and 12 % (worst of six) after 520 evaluations, 0.4 % / 8.7 % after 1 000 and
0.9 % / 2.3 % after 3 000. A design taken from the front to the train should be the best one at its
deflection and meet the hard goals to the solver's tolerance, which every ε-point here does (a KKT point of its
problem); the sweep with 17 points (1 008 evaluations, 4.9 s; 1 911 before) gives 979.4. So railtune keeps its own
sweep and does not add pymoo's eleven packages; :func:`non_dominated` and :func:`knee_index` are a few lines of NumPy.

Every local optimum is kept: :class:`ParetoFront.points` marks ``feasible`` (the problem's hard goals met),
``solve_feasible`` (its ε-problem's bounds met too), ``dominated`` (by another feasible point) and
``knee`` — in the objectives normalised to [0, 1] over the non-dominated points, the point farthest below
the line joining the two extremes (two objectives) or nearest the utopia point (three).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from railtune.design.goals import Goal, check_goals, goal_value, source_metric
from railtune.design.robust import RobustProblem, RobustResult
from railtune.errors import ParameterError, check_int
from railtune.metrics.registry import evaluation_of

__all__ = ["ParetoFront", "pareto_front", "non_dominated", "knee_index"]


def non_dominated(values: np.ndarray) -> np.ndarray:
    """Mask of the rows of ``values`` (n × k, lower is better, NaN rows excluded) no other row dominates."""
    v = np.asarray(values, float)
    ok = ~np.any(np.isnan(v), axis=1)
    keep = ok.copy()
    for i in np.flatnonzero(ok):
        others = v[ok]
        if np.any(np.all(others <= v[i], axis=1) & np.any(others < v[i], axis=1)):
            keep[i] = False
    return keep


def knee_index(values: np.ndarray) -> int | None:
    """The knee of a front (rows of ``values``, lower is better; module docstring), or ``None`` under 3 points."""
    v = np.asarray(values, float)
    if v.shape[0] < 3:
        return None
    lo, hi = v.min(axis=0), v.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    z = (v - lo) / span
    if v.shape[1] == 2:
        a, b = z[np.argmin(z[:, 0])], z[np.argmin(z[:, 1])]
        d = b - a
        # signed distance below the chord from the f1-extreme a to the f2-extreme b (positive: towards utopia)
        dist = (d[0] * (z[:, 1] - a[1]) - d[1] * (z[:, 0] - a[0])) / max(float(np.hypot(*d)), 1e-300)
        return int(np.argmax(-dist))
    return int(np.argmin(np.linalg.norm(z, axis=1)))


def _minimised(goal: Goal, value: float) -> float:
    return value if goal.better == "lower" else -value


@dataclass(frozen=True)
class _EpsSolve:
    """One ε-problem (picklable: it runs on the executor): minimise objective ``free`` with the others bounded."""

    problem: RobustProblem
    seed: int
    quick: bool

    def __call__(self, job: tuple[int, dict[int, float], np.ndarray]) -> RobustResult:
        free, bounds, starts = job
        return self.problem_at(free, bounds).solve(starts=starts, seed=self.seed, quick=self.quick)

    def problem_at(self, free: int, bounds: Mapping[int, float]) -> RobustProblem:
        """``bounds``: objective index → ε in the objective's own direction (an upper bound for lower-is-better)."""
        objectives = [g for g in self.problem.goals if g.kind == "soft"]
        hard = list(self.problem.hard_goals)
        for j, e in bounds.items():
            g = objectives[j]
            hard.append(dataclasses.replace(g, kind="hard", weight=1.0,
                                            **({"upper": e} if g.better == "lower" else {"lower": e})))
        return dataclasses.replace(self.problem, goals=(objectives[free], *hard))


@dataclass(frozen=True)
class ParetoFront:
    """The traced front: every local optimum of every ε-problem with its objectives (module docstring)."""

    objectives: tuple[Goal, ...]
    points: pd.DataFrame
    elapsed_s: float
    n_evaluations: int

    @property
    def front(self) -> pd.DataFrame:
        """The feasible, non-dominated points, sorted by the first objective; a point whose objectives repeat an
        earlier one's to 7 significant digits (two starts of one ε-problem ending together) is listed once."""
        p = self.points
        p = p[p["feasible"] & ~p["dominated"]]
        keys = [g.key for g in self.objectives]
        rounded = p[keys].apply(lambda c: c.map(lambda v: float(f"{v:.7g}")))
        return p[~rounded.duplicated()].sort_values(keys[0]).reset_index(drop=True)

    @property
    def knee(self) -> pd.Series | None:
        k = self.points[self.points["knee"]]
        return None if k.empty else k.iloc[0]


def pareto_front(problem: RobustProblem, objectives: Sequence[Goal | Mapping[str, Any]], n_points: int = 9,
                 seed: int = 0, map_fn: Callable | None = None, quick: bool = False,
                 evaluation: str | None = None) -> ParetoFront:
    """The front of ``objectives`` (two or three goals: metric and aggregate; their kind is ignored) for
    ``problem``'s variables, models and hard goals: with two objectives ``n_points`` points on the front, anchors
    included (:func:`_bisected`); with three, f₁ minimised on an (``n_points`` − 2)² ε-grid (:func:`_gridded`).
    ``quick``: the solves' quick settings."""
    n_points = check_int("n_points", n_points, 2)
    raw = [dict(dataclasses.asdict(o) if isinstance(o, Goal) else o) for o in objectives]
    if not 2 <= len(raw) <= 3:
        raise ParameterError("objectives", [r.get("metric") for r in raw], "two or three objectives")
    for r in raw:
        r["kind"] = "soft"
        for k in ("upper", "lower", "unit", "better"):
            r.pop(k, None)
    ev = evaluation or evaluation_of(problem.models[0].vehicle).name
    goals = check_goals(raw, ev, "objectives")
    if len({g.key for g in goals}) != len(goals):
        raise ParameterError("objectives", [g.key for g in goals], "distinct objectives")
    t0 = time.perf_counter()
    base = dataclasses.replace(problem, goals=(*goals, *problem.hard_goals))
    anchors = []
    for i, g in enumerate(goals):          # the anchors: each objective alone, the other ones free
        only = dataclasses.replace(base, goals=(g, *problem.hard_goals))
        anchors.append(only.solve(n_starts=2 if not quick else 1, seed=seed + i, map_fn=map_fn, quick=quick))
    if any(a.best is None for a in anchors):
        bad = next(g for g, a in zip(goals, anchors) if a.best is None)
        raise ParameterError("objectives", bad.metric, "objectives with a feasible design each (no start met every "
                             f"hard goal minimising {bad.metric})")
    anchor_f = [[_minimised(g, v) for g, v in zip(goals, _objective_values(problem, a.best.x, goals))] for a in anchors]
    solver = _EpsSolve(base, seed, quick)
    if len(goals) == 2:
        solved = _bisected(problem, goals, anchors, anchor_f, solver, n_points, map_fn)
    else:
        solved = _gridded(problem, goals, anchors, anchor_f, solver, n_points, map_fn)
    rows = []
    for label, res, bounds in ([("anchor " + g.metric, a, {}) for g, a in zip(goals, anchors)] + solved):
        for o in res.multistart.optima:
            row: dict[str, Any] = {"point": label}
            for j, g in enumerate(goals):
                row[f"epsilon:{g.key}"] = bounds.get(j, math.nan)
            row.update({n: float(x) for n, x in zip(problem.names, o.x)})
            values = _objective_values(problem, o.x, goals)
            for g, v in zip(goals, values or [math.nan] * len(goals)):
                row[g.key] = v
            row["feasible"] = bool(values is not None and _meets(problem, o.x))
            row["solve_feasible"] = bool(o.feasible)      # its own ε-problem's bounds met too
            rows.append(row)
    points = pd.DataFrame(rows)
    f = np.column_stack([[_minimised(g, v) for v in points[g.key]] for g in goals])
    f[~points["feasible"].to_numpy()] = np.nan
    points["dominated"] = ~non_dominated(f)
    front = np.flatnonzero(~points["dominated"].to_numpy())
    knee = knee_index(f[front]) if front.size else None
    points["knee"] = False
    if knee is not None:
        points.loc[front[knee], "knee"] = True
    n_eval = sum(a.n_evaluations for a in anchors) + sum(r.n_evaluations for _, r, _ in solved)
    return ParetoFront(goals, points, time.perf_counter() - t0, n_eval)


def _native(goal: Goal, f: float) -> float:
    """An objective value back in its own direction (a higher-is-better metric was negated)."""
    return f if goal.better == "lower" else -f


def _bisected(problem: RobustProblem, goals: Sequence[Goal], anchors: Sequence[RobustResult], anchor_f: list,
              solver: _EpsSolve, n_points: int, map_fn: Callable | None) -> list[tuple[str, RobustResult, dict]]:
    """Two objectives: the widest gap of the front so far (in objectives normalised by the anchors) is bisected,
    two gaps per round, until ``n_points`` points: across a gap steeper in f₂ f₁ is minimised with f₂ ≤ its
    midpoint, across a flatter one f₂ with f₁ ≤ its midpoint — so the points spread along the front, not along
    one axis. Each ε-solve starts from the midpoint of the gap's ends in the unit box, and again from the end
    that meets the bound when that ends infeasible. Two gaps per round whatever the executor: the same front
    locally and on Dask."""
    lo = np.array([anchor_f[0][0], anchor_f[1][1]])
    span = np.maximum(np.array([anchor_f[1][0], anchor_f[0][1]]) - lo, 1e-300)
    tr = problem.transform()
    front = sorted([(np.array(f, float), a.best.x) for f, a in zip(anchor_f, anchors)], key=lambda p: p[0][0])
    tried: set[tuple[float, float]] = set()
    out: list[tuple[str, RobustResult, dict]] = []
    for _ in range(4 * n_points):
        if len(front) >= n_points:
            break
        pairs = enumerate(zip(front, front[1:]))
        gaps = sorted(((float(np.linalg.norm((q[0] - p[0]) / span)), i) for i, (p, q) in pairs
                       if (float(p[0][0]), float(q[0][0])) not in tried), reverse=True)[:2]
        if not gaps or gaps[0][0] < 1e-6:
            break
        jobs = []
        for _, i in gaps:
            p, q = front[i], front[i + 1]                 # p: lower f1, higher f2
            tried.add((float(p[0][0]), float(q[0][0])))
            mid = tr.x(0.5 * (tr.z(p[1]) + tr.z(q[1])))
            d = np.abs(q[0] - p[0]) / span
            if d[1] >= d[0]:
                jobs.append((0, {1: _native(goals[1], 0.5 * (p[0][1] + q[0][1]))}, np.array([mid])))
            else:
                jobs.append((1, {0: _native(goals[0], 0.5 * (p[0][0] + q[0][0]))}, np.array([mid])))
        results = list((map_fn or map)(solver, jobs))
        # a solve from the midpoint that ends outside its bound is repeated from the gap's end that meets it
        again = [i for i, r in enumerate(results) if r.best is None]
        if again:
            retry = [(jobs[i][0], jobs[i][1], np.array([(q if jobs[i][0] == 0 else p)[1]]))
                     for i in again for p, q in [(front[gaps[i][1]], front[gaps[i][1] + 1])]]
            for i, r in zip(again, (map_fn or map)(solver, retry)):
                out.append(("epsilon", results[i], jobs[i][1]))
                results[i] = r
        for job, res in zip(jobs, results):
            out.append(("epsilon", res, job[1]))
            if res.best is not None:
                f = _objective_values(problem, res.best.x, goals)
                if f is not None:
                    front.append((np.array([_minimised(g, v) for g, v in zip(goals, f)]), res.best.x))
        front = sorted(front, key=lambda p: p[0][0])
    return out


def _gridded(problem: RobustProblem, goals: Sequence[Goal], anchors: Sequence[RobustResult], anchor_f: list,
             solver: _EpsSolve, n_points: int, map_fn: Callable | None) -> list[tuple[str, RobustResult, dict]]:
    """Three objectives: f₁ minimised on an ε-grid of f₂ × f₃ (``n_points`` − 2 interior values each, between
    each objective's value at f₁'s anchor and its own minimum), started from the anchors interpolated."""
    axes = []
    for j in (1, 2):
        hi, lo = anchor_f[0][j], anchor_f[j][j]
        axes.append(np.linspace(hi, lo, n_points)[1:-1] if hi > lo else np.array([]))
    if not all(a.size for a in axes):
        return []
    tr = problem.transform()
    z0, zs = tr.z(anchors[0].best.x), [tr.z(a.best.x) for a in anchors]
    jobs = []
    for e1 in axes[0]:
        for e2 in axes[1]:
            w = [(anchor_f[0][j] - e) / max(anchor_f[0][j] - anchor_f[j][j], 1e-300) for j, e in ((1, e1), (2, e2))]
            z = np.clip(z0 + w[0] * (zs[1] - z0) + w[1] * (zs[2] - z0), 0.0, 1.0)
            jobs.append((0, {1: _native(goals[1], e1), 2: _native(goals[2], e2)},
                         np.array([tr.x(z), anchors[0].best.x])))
    return [("epsilon", r, j[1]) for j, r in zip(jobs, (map_fn or map)(solver, jobs))]


def _objective_values(problem: RobustProblem, x: np.ndarray, goals: Sequence[Goal]) -> list[float] | None:
    """Each objective's aggregate at x over the models (``None`` when a model is unstable)."""
    per_model = problem.model_metrics(x, frozenset({*problem.keys, *(source_metric(g.metric) for g in goals)}))
    if per_model is None or any(m is None for m in per_model):
        return None
    return [g.combine([goal_value(g.metric, m) for m in per_model]) for g in goals]


def _meets(problem: RobustProblem, x: np.ndarray) -> bool:
    v = problem.evaluate(x)
    return v is not None and all(g.slack(v[g.key]) >= -1e-6 * max(1.0, abs(v[g.key])) for g in problem.hard_goals)
