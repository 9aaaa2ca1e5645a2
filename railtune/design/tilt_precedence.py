"""Designing tilt with precedence: the command filter tuned with the tilt design machinery (issue 16).

The filter's cut-off is a continuous design variable of :class:`railtune.design.tilt.TiltDesignProblem` (the
same multi-start and local solver as the PID's Table 3 problems, the same evaluator as ``railtune assess
tilt``); its order is an integer, so :func:`design_precedence` solves one problem per order and keeps the
best feasible. The default problem is CF7's trade-off for the curve: minimise P_CT (standing) subject to
ride-quality degradation ≤ 7.5 % (exact spectral convention).

Measured on the nominal vehicle (25 m preview, 58 m/s): P_CT against the cut-off has a kink where the
preview stops covering the filter delay (τ_f + τ_a = τ_p) and is not unimodal for orders 3–4, so every
order gets several starts.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from railtune.design.multistart import Constraint
from railtune.design.quarter_car import Variable
from railtune.design.tilt import TiltDesignProblem, TiltDesignResult
from railtune.errors import ParameterError

__all__ = ["PRECEDENCE_VARIABLES", "precedence_problem", "design_precedence", "PrecedenceDesign"]

#: The cut-off [Hz] as the design variable (bounds wider than every reasonable command filter).
PRECEDENCE_VARIABLES: tuple[Variable, ...] = (Variable("cutoff_hz", 0.05, 5.0),)


def precedence_problem(order: int = 2, rqd_limit: float = 7.5, objective: str = "pct_standing",
                       fixed: Mapping[str, Any] | None = None, **kwargs: Any) -> TiltDesignProblem:
    """minimise ``objective`` over the cut-off of an ``order`` filter subject to rqd ≤ ``rqd_limit`` [%];
    ``fixed``: other precedence parameters (preview_m, filter_type, tilt_ratio, leading, ...); other keyword
    arguments go to :class:`TiltDesignProblem` (vehicle, curve, constraints added to the rqd bound, ...)."""
    cons = (Constraint("ride_quality_degradation_pct", upper=float(rqd_limit)), *kwargs.pop("constraints", ()))
    return TiltDesignProblem(objective=objective, constraints=cons, controller_family="precedence",
                             variables=kwargs.pop("variables", PRECEDENCE_VARIABLES),
                             fixed={**(fixed or {}), "filter_order": int(order)},
                             name=kwargs.pop("name", f"precedence order {order}"), **kwargs)


@dataclass(frozen=True)
class PrecedenceDesign:
    """The per-order designs of :func:`design_precedence` and the best feasible one."""

    results: dict[int, TiltDesignResult]
    objective: str

    @property
    def best_order(self) -> int | None:
        feasible = {o: r for o, r in self.results.items() if r.best is not None}
        if not feasible:
            return None
        return min(feasible, key=lambda o: feasible[o].best.objective)

    @property
    def best(self) -> TiltDesignResult | None:
        o = self.best_order
        return None if o is None else self.results[o]

    @property
    def controller(self) -> Any:
        """The best feasible :class:`~railtune.controllers.precedence.PrecedenceTilt` (``None`` if none)."""
        b = self.best
        return None if b is None else b.controller

    def rows(self) -> list[dict[str, Any]]:
        """One row per order: cut-off [Hz], objective, every metric of the design, feasibility."""
        out = []
        for order, r in sorted(self.results.items()):
            row: dict[str, Any] = {"filter_order": order, "feasible": r.best is not None}
            if r.best is not None:
                row["cutoff_hz"] = r.params["cutoff_hz"]
                row.update(r.problem.metrics(r.x) or {})
            out.append(row)
        return out


def design_precedence(orders: Sequence[int] = (1, 2, 3, 4), n_starts: int = 3, seed: int = 0,
                      map_fn: Callable | None = None, quick: bool = False, **problem_kw: Any) -> PrecedenceDesign:
    """:func:`precedence_problem` solved for each filter order (seeded multi-start, ``n_starts`` each)."""
    if not orders:
        raise ParameterError("orders", orders, "at least one filter order in 1..4")
    results = {}
    for order in orders:
        pb = precedence_problem(order, **problem_kw)
        results[int(order)] = pb.solve(n_starts=n_starts, seed=seed, map_fn=map_fn, quick=quick)
    return PrecedenceDesign(results, results[int(orders[0])].problem.objective)
