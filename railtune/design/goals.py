"""Design goals: a hard constraint or a soft objective on one metric, aggregated over a set of models.

A goal names a metric of the vehicle's evaluation (:data:`railtune.metrics.registry.METRICS`: its unit, its
meaning, whether lower or higher is better and the smallest value it can take) or a metric derived from one
(:data:`DERIVED`: the absolute gain margin from the margin in dB), and says

* ``kind = "hard"`` — a bound (``upper`` and/or ``lower``, in the metric's unit) every model must meet (worst
  case) or the models' mean must meet (``aggregate = "mean"``);
* ``kind = "soft"`` — a term ``weight × value`` of the objective, the value being the worst model's (the
  largest for a lower-is-better metric, the smallest for a higher-is-better one) or the models' mean; a
  higher-is-better metric enters negated (its increase lowers the objective). The weights carry the units:
  choose them so the terms compare (MATLAB ``systune`` normalises soft goals the same way, by the user's
  weights).

A model on which the closed loop is unstable violates every hard goal and makes the objective infinite:
the design is infeasible there, never an error (:mod:`railtune.design.robust`).

    Goal("pct_standing", "soft")                            # minimise the worst-case P_CT (standing)
    Goal("gain_margin", upper=None, lower=1.45)             # GM >= 1.45 (absolute) on every model
    Goal("ride_quality_degradation_pct", upper=7.5)         # rqd <= 7.5 % on every model
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from railtune.errors import ParameterError, check_choice, check_positive, check_real
from railtune.metrics.registry import EVALUATIONS, Metric
from railtune.params import suggest

__all__ = ["Goal", "GOAL_KINDS", "AGGREGATIONS", "DERIVED", "goal_metrics", "check_goals", "aggregate"]

GOAL_KINDS = ("hard", "soft")
AGGREGATIONS = ("worst", "mean")


@dataclass(frozen=True)
class Derived:
    """A goal metric computed from an assessed one (``source``) by ``value``."""

    metric: Metric
    source: str
    value: Callable[[float], float]


#: Goal metrics derived from assessed ones: the absolute gain margin (systune's and the tilt paper's GM ≥ 1.45).
DERIVED: dict[str, Derived] = {
    "gain_margin": Derived(Metric("gain_margin", "-", "gain margin as a factor, 10^(gain_margin_db/20)", "higher"),
                           "gain_margin_db", lambda db: 10.0 ** (db / 20.0)),
}


def goal_metrics(evaluation: str) -> dict[str, Metric]:
    """Every metric a goal can name on vehicles of ``evaluation``: the assessed ones and those derived from them."""
    own = {m.key: m for m in EVALUATIONS.get(evaluation).metrics}
    return own | {k: d.metric for k, d in DERIVED.items() if d.source in own}


def source_metric(metric: str) -> str:
    """The assessed metric a goal metric is computed from (itself unless :data:`DERIVED`)."""
    return DERIVED[metric].source if metric in DERIVED else metric


def goal_value(metric: str, values: Mapping[str, Any]) -> float:
    """The goal metric ``metric`` from one model's assessed ``values`` (NaN when absent)."""
    v = values.get(source_metric(metric))
    if v is None:
        return math.nan
    v = float(v)
    return DERIVED[metric].value(v) if metric in DERIVED else v


@dataclass(frozen=True)
class Goal:
    """One design goal (module docstring); ``check`` against an evaluation's metrics before use."""

    metric: str
    kind: str = "hard"
    upper: float | None = None
    lower: float | None = None
    weight: float = 1.0
    aggregate: str = "worst"
    #: filled by :meth:`check`: the metric's unit and which direction is better
    unit: str = ""
    better: str = "lower"

    @property
    def hard(self) -> bool:
        return self.kind == "hard"

    @property
    def key(self) -> str:
        """The goal's column in design tables: ``worst:pct_standing``, ``mean:ride_quality_pct_g``."""
        return f"{self.aggregate}:{self.metric}"

    @property
    def label(self) -> str:
        """``gain_margin >= 1.45 (worst)``, ``minimise pct_standing (worst, weight 1)``."""
        if not self.hard:
            verb = "minimise" if self.better == "lower" else "maximise"
            return f"{verb} {self.metric} ({self.aggregate}, weight {self.weight:g})"
        parts = [f"{self.metric} >= {self.lower:g}"] if self.lower is not None else []
        if self.upper is not None:
            parts.append(f"{self.metric} <= {self.upper:g}")
        return " and ".join(parts) + f" ({self.aggregate})"

    def check(self, evaluation: str, path: str = "goal") -> Goal:
        """This goal validated on ``evaluation`` (unit and direction filled); errors name ``path``."""
        library = goal_metrics(evaluation)
        if not isinstance(self.metric, str) or self.metric not in library:
            raise ParameterError(f"{path}.metric", self.metric, f"a metric of the {evaluation} evaluation: "
                                 + ", ".join(library), suggest(str(self.metric), list(library)))
        check_choice(f"{path}.kind", self.kind, GOAL_KINDS)
        check_choice(f"{path}.aggregate", self.aggregate, AGGREGATIONS)
        m = library[self.metric]
        upper = None if self.upper is None else check_real(f"{path}.upper", self.upper)
        lower = None if self.lower is None else check_real(f"{path}.lower", self.lower)
        if self.hard:
            if upper is None and lower is None:
                raise ParameterError(f"{path}.upper", None, f"an upper and/or lower bound [{m.unit}] on a hard goal")
            for name, bound in (("upper", upper), ("lower", lower)):
                if bound is not None and m.low is not None and bound < m.low:
                    raise ParameterError(f"{path}.{name}", bound, f"a bound >= {m.low:g} {m.unit}: {self.metric} "
                                         f"is never below {m.low:g}")
            if upper is not None and lower is not None and lower > upper:
                raise ParameterError(f"{path}.lower", lower, f"a lower bound <= upper = {upper:g}")
        elif upper is not None or lower is not None:
            raise ParameterError(f"{path}.{'upper' if upper is not None else 'lower'}", upper if upper is not None
                                 else lower, "no bound on a soft goal (kind = \"hard\" for a bound)")
        weight = check_positive(f"{path}.weight", self.weight)
        return Goal(self.metric, self.kind, upper, lower, weight, self.aggregate, m.unit, m.better)

    # ------------------------------------------------------------------ values
    def worst_index(self, values: Sequence[float]) -> int:
        """The model that is worst for this goal: an unstable one (NaN) first, else the largest value against an
        upper bound (the smallest against a lower one, the smallest slack between two), the worst value (soft)."""
        v = np.asarray(values, float)
        if np.any(np.isnan(v)):
            return int(np.flatnonzero(np.isnan(v))[0])
        if self.hard and self.upper is not None and self.lower is not None:
            return int(np.argmin(self.slacks(v)))
        largest = self.upper is not None if self.hard else self.better == "lower"
        return int(np.argmax(v) if largest else np.argmin(v))

    def slacks(self, values: np.ndarray) -> np.ndarray:
        """Slack of each value (≥ 0 satisfied; −inf for NaN: an unstable model)."""
        v = np.asarray(values, float)
        s = np.full(v.shape, np.inf)
        if self.upper is not None:
            s = np.minimum(s, self.upper - v)
        if self.lower is not None:
            s = np.minimum(s, v - self.lower)
        return np.where(np.isnan(v), -np.inf, s)

    def combine(self, values: Sequence[float]) -> float:
        """The aggregate over models: the worst model's value or the mean (NaN when any model is unstable)."""
        v = np.asarray(values, float)
        if v.size == 0:
            raise ParameterError(f"goal[{self.metric}].models", 0, "at least one model to aggregate over")
        if np.any(np.isnan(v)):
            return math.nan
        return float(v[self.worst_index(v)]) if self.aggregate == "worst" else float(np.mean(v))

    def slack(self, value: float) -> float:
        """Slack of the aggregated value (hard goals)."""
        return float(self.slacks(np.array([value]))[0])

    def cost(self, value: float) -> float:
        """The goal's term of the objective (soft goals): ``weight × value``, negated for higher-is-better."""
        return self.weight * (value if self.better == "lower" else -value)


def check_goals(goals: Sequence[Goal | Mapping[str, Any]], evaluation: str, path: str = "goals") -> tuple[Goal, ...]:
    """Goals (or mappings of their fields) validated on ``evaluation``; at least one soft goal is needed (an
    objective), one hard goal at most per (metric, aggregate)."""
    if isinstance(goals, (str, bytes)) or not isinstance(goals, Sequence) or not goals:
        raise ParameterError(path, goals, "a non-empty list of goals")
    out = []
    for i, g in enumerate(goals):
        if isinstance(g, Mapping):
            known = ("metric", "kind", "upper", "lower", "weight", "aggregate")
            bad = [k for k in g if k not in known]
            if bad:
                raise ParameterError(f"{path}[{i}].{bad[0]}", g[bad[0]], "a goal key: " + ", ".join(known))
            if "metric" not in g:
                raise ParameterError(f"{path}[{i}].metric", None, "the metric the goal is on")
            g = Goal(**g)
        out.append(g.check(evaluation, f"{path}[{i}]"))
    if not any(not g.hard for g in out):
        raise ParameterError(path, [g.label for g in out], "at least one soft goal (kind = \"soft\"): the objective")
    seen: set[str] = set()
    for i, g in enumerate(out):
        if g.hard and g.key in seen:
            raise ParameterError(f"{path}[{i}]", g.label, f"one hard goal per metric and aggregate ({g.key} twice)")
        seen.add(g.key if g.hard else f"soft {g.key}")
    return tuple(out)


def aggregate(goals: Sequence[Goal], per_model: Sequence[Mapping[str, Any] | None]) -> dict[str, float]:
    """Each goal's aggregate over the models' assessed values (``None``: an unstable model) and the soft
    objective ``objective`` = Σ cost; NaN/inf where a model is unstable."""
    out: dict[str, float] = {}
    objective = 0.0
    for g in goals:
        values = [math.nan if m is None else goal_value(g.metric, m) for m in per_model]
        value = g.combine(values)
        out[g.key] = value
        if not g.hard:
            objective += math.inf if math.isnan(value) else g.cost(value)
    out["objective"] = objective
    return out
