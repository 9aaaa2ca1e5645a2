"""Pareto front of a skyhook design: railtune's ε-constraint sweep against pymoo's NSGA-II, by measurement.

    .venv/bin/python benchmarks/bench_pareto.py [--points 9] [--budgets 500,1000,2000,4000]

The front is issue 15's: ride quality against max deflection (worst case over the models) of the self-zero
skyhook (c_t, ω_fc, ζ) on the quarter car, here on the nominal model so that NSGA-II's many evaluations stay
affordable, with ride quality ≤ 5 %g as a hard goal (the part of the front an engineer would use). Printed:
for the ε-constraint sweep (:func:`railtune.design.pareto.pareto_front`) and for NSGA-II at several evaluation
budgets (population 40, pymoo's defaults otherwise, seeded), the evaluations, the wall time, the number of
non-dominated points and the hypervolume of the front against the reference point 1.1 × the worst anchor
values. pymoo is not a railtune dependency (the ε-constraint sweep was chosen by this measurement); to rerun
the comparison install it beside: ``pip install pymoo==0.6.2``. The python-control column of the other
benchmarks has no counterpart here (python-control has no multi-objective design).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from railtune.design.pareto import non_dominated, pareto_front
from railtune.spec.robust import robust_problem

VARIABLES = [{"name": "c_t", "low": 2e4, "high": 4e5}, {"name": "w_fc", "low": 0.1, "high": 5.0},
             {"name": "zeta", "low": 0.3, "high": 1.0}]
OBJECTIVES = [{"metric": "ride_quality_pct_g"}, {"metric": "max_deflection_mm"}]
HARD = {"metric": "ride_quality_pct_g", "upper": 5.0}


def hypervolume_2d(front: np.ndarray, ref: np.ndarray) -> float:
    """Area dominated by the 2-D ``front`` (lower is better) up to ``ref``."""
    f = front[np.all(front < ref, axis=1)]
    if f.size == 0:
        return 0.0
    f = f[np.argsort(f[:, 0])]
    area, best2 = 0.0, ref[1]
    for (a, b), a_next in zip(f, [*f[1:, 0], ref[0]]):
        best2 = min(best2, b)
        area += (a_next - a) * (ref[1] - best2)
    return float(area)


def nsga2(problem, budget: int, seed: int) -> tuple[np.ndarray, int, float]:
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import ElementwiseProblem
    from pymoo.optimize import minimize

    tr = problem.transform()

    class Skyhook(ElementwiseProblem):
        def __init__(self):
            super().__init__(n_var=3, n_obj=2, n_ieq_constr=1, xl=0.0, xu=1.0)

        def _evaluate(self, z, out, *args, **kwargs):
            v = problem.model_metrics(tr.x(z), frozenset({"ride_quality_pct_g", "max_deflection_mm"}))
            if v is None or v[0] is None or "max_deflection_mm" not in v[0]:
                out["F"], out["G"] = [1e3, 1e4], [1.0]
                return
            rq, d = v[0]["ride_quality_pct_g"], v[0]["max_deflection_mm"]
            out["F"], out["G"] = [rq, d], [rq - HARD["upper"]]

    t = time.perf_counter()
    res = minimize(Skyhook(), NSGA2(pop_size=40), ("n_eval", budget), seed=seed, verbose=False)
    F = np.atleast_2d(res.F) if res.F is not None else np.zeros((0, 2))
    return F, int(res.algorithm.evaluator.n_eval), time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=9)
    ap.add_argument("--budgets", default="500,1000,2000,4000")
    args = ap.parse_args()
    pb = robust_problem("quarter-car", "self-zero-skyhook", VARIABLES,
                        [{"metric": "ride_quality_pct_g", "kind": "soft"}, HARD], None)
    t = time.perf_counter()
    fr = pareto_front(pb, OBJECTIVES, n_points=args.points, seed=0)
    t_eps = time.perf_counter() - t
    ours = fr.front[["worst:ride_quality_pct_g", "worst:max_deflection_mm"]].to_numpy(float)
    ref = 1.1 * ours.max(axis=0)
    hv = hypervolume_2d(ours, ref)
    print(f"reference point: ride quality {ref[0]:.4g} %g, max deflection {ref[1]:.4g} mm")
    print(f"epsilon-constraint ({args.points} points): {fr.n_evaluations:6d} evaluations {t_eps:7.1f} s "
          f"{len(ours):3d} points  hypervolume {hv:.5g}")
    try:
        import pymoo  # noqa: F401
    except ImportError:
        print("pymoo not installed: pip install pymoo==0.6.2 to compare NSGA-II")
        return
    for budget in (int(b) for b in args.budgets.split(",")):
        F, n, dt = nsga2(pb, budget, seed=0)
        F = F[non_dominated(F)] if len(F) else F
        print(f"NSGA-II, budget {budget:5d}:              {n:6d} evaluations {dt:7.1f} s {len(F):3d} points  "
              f"hypervolume {hypervolume_2d(F, ref):.5g} ({100 * hypervolume_2d(F, ref) / hv:.1f} % of ours)")


if __name__ == "__main__":
    main()
