"""Goal-based robust design: one controller tuned against hard and soft goals over a set of models.

MATLAB's ``systune`` tunes a fixed-structure controller against a list of hard and soft goals over an array of
plant models, worst case; this module does that with every railway metric the vehicle's evaluator gives.

* A :class:`Model` is a named vehicle and scenario (a plant case, a speed, a load case or a Monte Carlo draw:
  :mod:`railtune.spec.models` builds them from a study's ``models``), evaluated by the vehicle's own evaluator
  (:mod:`railtune.metrics.registry`) — the numbers ``railtune assess`` prints for that model.
* A :class:`RobustProblem` is a controller family with design variables and fixed values, the goals
  (:mod:`railtune.design.goals`) and the models. The controller is built once per design point, on the
  nominal vehicle (the first model unless given), and the *same* controller is assessed on every model — as
  on a train, whose controller does not know which plant it drives.
* :meth:`RobustProblem.evaluate` gives the solver the soft objective and each hard goal's aggregate; a
  design point unstable on any model is infeasible (``None``), never an error. :meth:`RobustProblem.solve`
  runs the multi-start of :mod:`railtune.design.multistart` (SLSQP, COBYLA fallback), its local solves mapped
  by an executor's ``map`` (local processes or Dask).
* :meth:`RobustProblem.goal_table` reports, at a design, every goal on every model and, per goal, its
  aggregate, whether it is met and the worst model.

Cost: one design point is one controller realisation and one evaluation per model, each computing only the
metric groups the goals need; models that share a loop plant share nothing else (each has its own curve
response and ride quality), so the cost is at most the number of models times one nominal evaluation.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from railtune.controllers.family import Family
from railtune.controllers.registry import FAMILIES
from railtune.design import multistart as ms_
from railtune.design.goals import Goal, aggregate, goal_value, source_metric
from railtune.design.multistart import MARGIN_CAP, Constraint, LocalSolve, MultiStartResult, Transform
from railtune.design.quarter_car import Variable
from railtune.errors import ParameterError, ParameterTypeError, check_choice, check_int
from railtune.metrics.registry import evaluation_of

__all__ = ["Model", "RobustProblem", "RobustResult"]


@dataclass(frozen=True)
class Model:
    """One model of a set: its name, the values that define it (on top of the study's), vehicle and scenario."""

    name: str
    values: Mapping[str, Any]
    vehicle: Any
    scenario: Any

    def evaluator(self) -> Any:
        """The vehicle's evaluator on the scenario (made once per process; not pickled)."""
        ev = self.__dict__.get("_evaluator")
        if ev is None:
            ev = evaluation_of(self.vehicle).make(self.vehicle, self.scenario)
            object.__setattr__(self, "_evaluator", ev)
        return ev

    def __getstate__(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if k != "_evaluator"}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)


def _solver_value(v: float) -> float:
    """A goal aggregate as the solver sees it: an infinite margin (no crossover) capped, finite and satisfied."""
    return float(np.clip(v, -MARGIN_CAP, MARGIN_CAP)) if math.isinf(v) else float(v)


@dataclass(frozen=True)
class RobustProblem:
    """Tune ``variables`` of ``family`` against ``goals`` over ``models`` (module docstring)."""

    family: Family
    variables: tuple[Variable, ...]
    goals: tuple[Goal, ...]
    models: tuple[Model, ...]
    fixed: Mapping[str, Any] = field(default_factory=dict)
    nominal: Any = None
    log_scale: bool = True
    x0: tuple[float, ...] | None = None
    name: str = "robust design"

    def __post_init__(self) -> None:
        if not isinstance(self.family, Family):
            raise ParameterTypeError("family", self.family, "a controller Family of the registry")
        if not self.models:
            raise ParameterError("models", (), "at least one model (a worst case over an empty set is undefined)")
        if not self.variables:
            raise ParameterError("variables", (), "at least one design variable")
        if not self.goals or all(g.hard for g in self.goals):
            raise ParameterError("goals", [g.label for g in self.goals], "at least one soft goal (the objective)")
        names = [m.name for m in self.models]
        if len(set(names)) != len(names):
            raise ParameterError("models", names, "distinct model names")
        allowed = [*self.family.numeric, *self.family.alternatives]
        for v in self.variables:
            if v.target not in allowed:
                raise ParameterError(f"variables.{v.name}", v.target, "a numeric parameter of the "
                                     f"{self.family.name} family: " + ", ".join(allowed))
            if self.log_scale and v.low <= 0.0:
                raise ParameterError(f"variables.{v.name}.low", v.low, "a bound > 0 (log_scale)")
        if self.nominal is None:
            object.__setattr__(self, "nominal", self.models[0].vehicle)
        if self.x0 is not None:
            x0 = tuple(float(v) for v in self.x0)
            if len(x0) != len(self.variables) or not all(math.isfinite(v) for v in x0):
                raise ParameterError("x0", self.x0, f"{len(self.variables)} finite values")
            object.__setattr__(self, "x0", x0)

    # ------------------------------------------------------------------ pickling (the family by name)
    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["family"] = self.family.name          # its builder may be a lambda; workers look it up
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        state = dict(state)
        state["family"] = FAMILIES[state["family"]]
        self.__dict__.update(state)

    # ------------------------------------------------------------------ structure
    @property
    def names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    @property
    def keys(self) -> frozenset[str]:
        """The assessed metrics the goals need (each model computes only these)."""
        return frozenset(source_metric(g.metric) for g in self.goals)

    @property
    def hard_goals(self) -> tuple[Goal, ...]:
        return tuple(g for g in self.goals if g.hard)

    def constraints(self) -> tuple[Constraint, ...]:
        """The hard goals as the solver's constraints on their aggregates."""
        return tuple(Constraint(g.key, upper=g.upper, lower=g.lower) for g in self.hard_goals)

    def params(self, x: Sequence[float] | np.ndarray) -> dict[str, Any]:
        """The controller's parameter values at design point x (fixed ones included; orders rounded)."""
        p = dict(self.fixed)
        for v, xi in zip(self.variables, np.asarray(x, float).ravel()):
            p[v.target] = float(v.scale * xi)
        for q in self.family.params:
            if q.kind == "int" and q.name in p:
                p[q.name] = int(round(float(p[q.name])))
        return p

    def controller(self, x: Sequence[float] | np.ndarray) -> Any:
        """The one controller of design point x, built on the nominal vehicle."""
        return self.family.make(self.params(x), self.nominal)

    # ------------------------------------------------------------------ evaluation
    def model_metrics(self, x: Sequence[float] | np.ndarray, keys: frozenset[str] | None = None
                      ) -> list[dict[str, Any] | None] | None:
        """Each model's assessed metrics (``keys``, default those the goals need) at x: ``None`` for a model whose
        closed loop is unstable; ``None`` overall when x builds no controller (outside the family's ranges)."""
        x = np.asarray(x, float).ravel()
        if x.size != len(self.variables) or not np.all(np.isfinite(x)):
            return None
        try:
            params = self.params(x)
            ctrl = self.family.make(params, self.nominal)
        except (ParameterError, ParameterTypeError, ZeroDivisionError):
            return None
        return self.controller_metrics(ctrl, keys, params)

    def _batch_columns(self) -> dict[str, np.ndarray] | None:
        """The vehicle parameters that vary over the models, as columns of one batched call of the nominal
        evaluator's ``assess_points`` — when every model shares the scenario and the vehicle class and differs
        only in numeric parameters (a quarter car's ±20 % mass and stiffness); ``None`` otherwise."""
        if "_columns" in self.__dict__:
            return self.__dict__["_columns"]
        cols: dict[str, np.ndarray] | None = None
        m0 = self.models[0]
        if len(self.models) > 1 and hasattr(m0.evaluator(), "assess_points") and not self.family.needs_vehicle and all(
                type(m.vehicle) is type(m0.vehicle) and m.scenario == m0.scenario for m in self.models):
            values = [m.vehicle.values() for m in self.models]
            varying = [k for k, v in values[0].items() if any(d[k] != v for d in values)]
            if all(isinstance(d[k], (int, float)) and not isinstance(d[k], bool) for d in values for k in varying):
                cols = {k: np.array([float(d[k]) for d in values]) for k in varying}
        object.__setattr__(self, "_columns", cols)
        return cols

    def _batched(self, params: Mapping[str, Any], keys: frozenset[str]) -> list[dict[str, Any] | None] | None:
        """Every model's metrics in one batched call (:meth:`_batch_columns`), or ``None`` when not batchable."""
        cols = self._batch_columns()
        if cols is None:
            return None
        values = self.family.values(params)
        res = self.models[0].evaluator().assess_points(self.family.name, cols, values, only=keys or None)
        out: list[dict[str, Any] | None] = []
        for i in range(len(self.models)):
            if not bool(res["stable"][i]):
                out.append(None)
                continue
            row = {k: float(v[i]) for k, v in res.items() if k != "stable" and not k.startswith("_")
                   and np.ndim(v) == 1 and np.isfinite(v[i])}
            if not keys <= set(row):       # a metric the batch leaves out (the side view's margins): one by one
                return None
            out.append(row)
        return out

    def controller_metrics(self, ctrl: Any, keys: frozenset[str] | None = None,
                           params: Mapping[str, Any] | None = None) -> list[dict[str, Any] | None]:
        """Each model's assessed metrics (``keys``, default the goals') for a given controller (``None`` per
        unstable model): how any controller — a published one, a rival design — fares on the model set. With
        the controller's ``params`` (a design point) the models are evaluated in one batched call where the
        vehicle's evaluator has one (:meth:`_batch_columns`; equal to the single points to 1e-9)."""
        keys = self.keys if keys is None else keys
        if params is not None:
            batched = self._batched(params, keys)
            if batched is not None:
                return batched
        out = []
        for m in self.models:
            try:
                out.append(m.evaluator().evaluate(ctrl, only=keys))
            except (np.linalg.LinAlgError, FloatingPointError):
                out.append(None)
        return out

    def evaluate(self, x: Sequence[float] | np.ndarray) -> dict[str, float] | None:
        """What the solver sees at x: ``objective`` (Σ soft costs) and each hard goal's aggregate (``goal.key``);
        ``None`` when x is unstable on a model or builds no controller."""
        per_model = self.model_metrics(x)
        if per_model is None or any(m is None for m in per_model):
            return None
        agg = aggregate(self.goals, per_model)
        if any(math.isnan(v) for v in agg.values()):
            return None
        return {k: _solver_value(v) for k, v in agg.items()}

    def goal_table(self, x: Sequence[float] | np.ndarray | None = None, controller: Any = None
                   ) -> tuple[pd.DataFrame, pd.DataFrame]:
        """(per model, per goal) at design point x, or for ``controller``. Per model: ``model``, its defining
        values, ``stable``, every goal's metric, ``met:<goal key>`` for hard goals and ``met`` (all of them). Per
        goal: ``goal``, ``kind``, ``metric``, ``unit``, ``aggregate``, ``lower``, ``upper``, ``weight``, ``value``,
        ``met``, ``worst_model``, ``worst_value``."""
        if controller is not None:
            per_model = self.controller_metrics(controller)
        else:
            per_model = self.model_metrics(x)
            if per_model is None:
                raise ParameterError("x", None if x is None else list(np.asarray(x, float)),
                                     f"a point that builds a {self.family.name} controller")
        rows = []
        for m, v in zip(self.models, per_model):
            row: dict[str, Any] = {"model": m.name, **dict(m.values), "stable": v is not None}
            for g in self.goals:
                row[g.metric] = math.nan if v is None else goal_value(g.metric, v)
            for g in self.hard_goals:
                row[f"met:{g.key}"] = bool(v is not None and g.slack(row[g.metric]) >= -_tol(row[g.metric]))
            row["met"] = all(row[f"met:{g.key}"] for g in self.hard_goals) and v is not None
            rows.append(row)
        models = pd.DataFrame(rows)
        goals = []
        for g in self.goals:
            values = models[g.metric].to_numpy(float)
            value = g.combine(values)
            worst = g.worst_index(values)
            met = bool(not math.isnan(value) and g.slack(value) >= -_tol(value)) if g.hard else math.nan
            goals.append({"goal": g.label, "kind": g.kind, "metric": g.metric, "unit": g.unit, "aggregate": g.aggregate,
                          "lower": g.lower, "upper": g.upper, "weight": g.weight if not g.hard else math.nan,
                          "value": value, "met": met, "worst_model": self.models[worst].name,
                          "worst_value": float(values[worst])})
        return models, pd.DataFrame(goals)

    def verdicts(self, controllers: Mapping[str, Any]) -> pd.DataFrame:
        """Every controller on every model (tidy: ``controller`` then :meth:`goal_table`'s per-model columns): which
        stay stable and which meet every hard goal — issue 15's Table 9-style comparison."""
        frames = [self.goal_table(controller=c)[0].assign(controller=name) for name, c in controllers.items()]
        out = pd.concat(frames, ignore_index=True)
        return out[["controller", *[c for c in out.columns if c != "controller"]]]

    # ------------------------------------------------------------------ solving
    def transform(self) -> Transform:
        return Transform(np.array([v.low for v in self.variables]), np.array([v.high for v in self.variables]),
                         self.log_scale, clip=True)

    def reference_x(self) -> np.ndarray:
        """``x0``, else the family's reference point (its published optimum or defaults), clipped to the box."""
        if self.x0 is not None:
            x = np.array(self.x0)
        else:
            ref = {**{k: v for k, v in self.family.parameters.items() if v is not None}, **self.family.reference,
                   **self.fixed}
            x = np.array([float(ref.get(v.target, math.sqrt(abs(v.low * v.high)) * v.scale)) / v.scale
                          for v in self.variables])
        return np.clip(x, [v.low for v in self.variables], [v.high for v in self.variables])

    def starts(self, n_starts: int, seed: int, max_draws: int = 60, spread: float | None = None) -> np.ndarray:
        """``n_starts`` starts from the reference point and seeded draws — in the box (log-uniform with
        ``log_scale``), or with ``spread`` around the reference, x0 × U(1 − spread, 1 + spread) clipped to the box:
        those meeting every hard goal on every model first, then (of the first 10 × ``n_starts`` stable on every
        model) the least violating, padded with plain draws if too few are stable."""
        n_starts = check_int("n_starts", n_starts, 1)
        bounds = [(v.low, v.high) for v in self.variables]
        x0 = self.reference_x()
        if spread is None:
            pool = ms_.draw_starts(bounds, n_starts * max_draws, seed, self.log_scale)
        else:
            u = np.random.default_rng(seed).uniform(1.0 - spread, 1.0 + spread, (n_starts * max_draws, x0.size))
            pool = np.clip(x0 * u, [b[0] for b in bounds], [b[1] for b in bounds])
        pool = np.vstack([x0[None, :], pool])
        # feasible starts first (every hard goal met on every model), else the least violating stable ones: an
        # SLSQP start far outside a worst-case constraint often ends at a linesearch failure, infeasible
        feasible: list[np.ndarray] = []
        stable: list[tuple[float, int, np.ndarray]] = []
        cons = self.constraints()
        for i, x in enumerate(pool):
            if len(stable) >= 10 * n_starts:
                break
            v = self.evaluate(x)
            if v is None:
                continue
            violation = float(sum(max(0.0, -c.slack(v[c.metric])) / max(abs(c.upper if c.upper is not None
                                  else c.lower), 1.0) for c in cons))
            if violation == 0.0:
                feasible.append(x)
                if len(feasible) == n_starts:
                    break
            else:
                stable.append((violation, i, x))
        good = feasible + [x for _, _, x in sorted(stable, key=lambda t: t[:2])][:n_starts - len(feasible)]
        if len(good) < n_starts:
            good += list(pool[1:1 + n_starts - len(good)])
        return np.array(good)

    def solve(self, n_starts: int = 4, seed: int = 0, method: str = "SLSQP", starts: np.ndarray | None = None,
              tol: float = 1e-7, maxiter: int = 60, eps: float = 1e-6, map_fn: Callable | None = None,
              quick: bool = False, spread: float | None = None) -> RobustResult:
        """Multi-start constrained minimisation of the soft objective subject to the hard goals (module
        docstring) from :meth:`starts` (``spread``: around the reference) or explicit ``starts``; ``quick``: at
        most 2 starts, ``tol`` 1e-5, ``maxiter`` 25."""
        method = check_choice("method", method, ("SLSQP", "trust-constr"))
        if quick:
            n_starts, tol, maxiter = min(n_starts, 2), max(tol, 1e-5), min(maxiter, 25)
        t0 = time.perf_counter()
        if starts is None:
            starts = self.starts(n_starts, seed, spread=spread)
        starts = np.atleast_2d(np.asarray(starts, float))
        if starts.shape[1] != len(self.variables):
            raise ParameterError("starts", starts.shape, f"points with {len(self.variables)} coordinates")
        solve = LocalSolve(self.evaluate, "objective", self.constraints(), self.transform(), method, tol, maxiter, eps,
                           normalise=True, fallback=True, keep_best=True, slack_keys="bounds")
        ms = ms_.run_starts(solve, starts, seed, method, self.names, map_fn)
        return RobustResult(self, ms, time.perf_counter() - t0, sum(o.nfev for o in ms.optima))


def _tol(value: float) -> float:
    """The feasibility tolerance of :func:`railtune.design.multistart.feasible` (relative 1e-6, at least 1e-6)."""
    return 1e-6 * max(1.0, abs(value)) if math.isfinite(value) else 0.0


@dataclass(frozen=True)
class RobustResult:
    """Outcome of :meth:`RobustProblem.solve`: every local optimum and the best feasible design."""

    problem: RobustProblem
    multistart: MultiStartResult
    elapsed_s: float
    n_evaluations: int

    @property
    def best(self) -> ms_.LocalOptimum | None:
        return self.multistart.best

    @property
    def x(self) -> np.ndarray | None:
        return None if self.best is None else self.best.x

    @property
    def params(self) -> dict[str, Any] | None:
        return None if self.best is None else self.problem.params(self.best.x)

    @property
    def controller(self) -> Any:
        return None if self.best is None else self.problem.controller(self.best.x)

    def goal_table(self) -> tuple[pd.DataFrame, pd.DataFrame]:
        """:meth:`RobustProblem.goal_table` at the best design (a clear error when no start ended feasible)."""
        if self.best is None:
            raise ParameterError("design", None, "a feasible design (no start met every hard goal)")
        return self.problem.goal_table(self.best.x)
