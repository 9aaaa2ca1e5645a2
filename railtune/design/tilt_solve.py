"""The local constrained solve of a tilt design problem (the paper's fmincon step, §4.1), in unit-scaled variables.

:class:`LocalSolve` runs SciPy SLSQP (or trust-constr) from one start in variables scaled to the unit box
(logarithmically by default, :class:`Transform`), with one evaluation per distinct point shared by the
objective and the constraints (:class:`EvaluationCache`, which also keeps the best feasible iterate), and
continues derivative-free (COBYLA) when SLSQP ends infeasible. Picklable: it travels to worker processes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import Bounds, NonlinearConstraint, minimize

from railtune.design.multistart import Constraint, LocalOptimum

__all__ = ["LocalSolve", "Transform", "EvaluationCache", "take_stable", "constraint_name"]


def constraint_name(c: Constraint) -> str:
    parts = []
    if c.lower is not None:
        parts.append(f"{c.metric}>={c.lower:g}")
    if c.upper is not None:
        parts.append(f"{c.metric}<={c.upper:g}")
    return ",".join(parts)


def take_stable(problem: Any, pool: np.ndarray, n: int) -> list[np.ndarray]:
    out = []
    for x in pool:
        if problem._evaluate(x, ()) is not None:          # stability only (no metric groups)
            out.append(x)
            if len(out) == n:
                break
    return out


class Transform:
    """Unit-box scaling of the design variables (logarithmic when ``log_scale``)."""

    def __init__(self, problem: Any) -> None:
        self.lo = np.array([v.low for v in problem.variables])
        self.hi = np.array([v.high for v in problem.variables])
        self.log = problem.log_scale

    def x(self, z: np.ndarray) -> np.ndarray:
        z = np.clip(np.asarray(z, float), 0.0, 1.0)
        if self.log:
            return np.exp(np.log(self.lo) + z * (np.log(self.hi) - np.log(self.lo)))
        return self.lo + z * (self.hi - self.lo)

    def z(self, x: np.ndarray) -> np.ndarray:
        x = np.clip(np.asarray(x, float), self.lo, self.hi)
        if self.log:
            return (np.log(x) - np.log(self.lo)) / (np.log(self.hi) - np.log(self.lo))
        return (x - self.lo) / (self.hi - self.lo)


class EvaluationCache:
    """One evaluation per distinct x, shared by the objective and the constraints."""

    def __init__(self, problem: Any) -> None:
        self.problem = problem
        self.x: np.ndarray | None = None
        self.value: dict[str, float] | None = None
        self.count = 0

        self.best: tuple[np.ndarray, dict[str, float]] | None = None     # best feasible point seen

    def __call__(self, x: np.ndarray) -> dict[str, float] | None:
        if self.x is None or not np.array_equal(x, self.x):
            self.x = np.array(x, float)
            self.count += 1
            self.value = v = self.problem.evaluate(self.x)
            if self.problem.feasible(v) and (self.best is None or v[self.problem.objective]
                                             < self.best[1][self.problem.objective]):
                self.best = (self.x.copy(), v)
        return self.value


@dataclass(frozen=True)
class LocalSolve:
    """One local constrained solve from x0 (picklable; the problem rebuilds its evaluator on arrival)."""

    problem: Any
    method: str
    tol: float
    maxiter: int
    eps: float
    penalty: float = 1e6
    fallback: bool = True

    def __call__(self, x0: np.ndarray) -> LocalOptimum:
        pb = self.problem
        tr = Transform(pb)
        cache = EvaluationCache(pb)
        # objectives differ by orders of magnitude (ITAE ~1e-2, P_CT ~60): normalise by the start value
        v0 = cache(np.asarray(x0, float))
        scale = abs(float(v0[pb.objective])) if v0 is not None and v0[pb.objective] != 0 else 1.0
        cscale = [max(abs(c.lower if c.lower is not None else c.upper), 1.0) for c in pb.constraints]

        def f(z: np.ndarray) -> float:
            v = cache(tr.x(z))
            return self.penalty if v is None else float(v[pb.objective]) / scale

        def g(z: np.ndarray) -> np.ndarray:
            v = cache(tr.x(z))
            if v is None:
                return -np.ones(len(pb.constraints))
            return np.array([c.slack(float(v[c.metric])) / s for c, s in zip(pb.constraints, cscale)])

        z0 = tr.z(x0)
        zb = Bounds(np.zeros_like(z0), np.ones_like(z0))
        if self.method == "SLSQP":
            cons = [{"type": "ineq", "fun": g}] if pb.constraints else []
            res = minimize(f, z0, method="SLSQP", bounds=zb, constraints=cons,
                           options={"ftol": self.tol, "maxiter": self.maxiter, "eps": self.eps})
        else:
            cons = [NonlinearConstraint(g, 0.0, np.inf)] if pb.constraints else []
            res = minimize(f, z0, method="trust-constr", bounds=zb, constraints=cons,
                           options={"gtol": self.tol, "xtol": self.tol, "maxiter": self.maxiter * 5,
                                    "finite_diff_rel_step": self.eps})
        z_end = np.clip(res.x, 0.0, 1.0)
        v = cache(tr.x(z_end))
        if self.fallback and pb.constraints and (v is None or not pb.feasible(v)):
            # SLSQP stalls where a constraint is a max over frequency peaks that swap (e.g. ‖S‖∞ with two
            # near-equal peaks): continue derivative-free (COBYLA, unit-box trust region) from its end point
            cons = [{"type": "ineq", "fun": g}]
            res2 = minimize(f, z_end, method="COBYLA", bounds=zb, constraints=cons,
                            options={"rhobeg": 0.02, "maxiter": 4 * self.maxiter, "tol": 1e-7})
            z2 = np.clip(res2.x, 0.0, 1.0)
            v2 = cache(tr.x(z2))
            if v2 is not None and pb.feasible(v2):
                res = res2
                res.message = f"SLSQP ended infeasible; COBYLA: {res2.message}"
                z_end, v = z2, v2
        x = tr.x(z_end)
        v = cache(x)
        if cache.best is not None and not pb.feasible(v):
            # the solver ended infeasible but passed through feasible points: keep the best of those
            x, v = cache.best
            res.message = f"{res.message} (ended infeasible; best feasible iterate kept)"
        if v is None:
            return LocalOptimum(np.asarray(x0, float), x, float("inf"), None, {}, False, bool(res.success),
                                str(res.message), int(getattr(res, "nit", 0)), cache.count)
        return LocalOptimum(np.asarray(x0, float), x, float(v[pb.objective]), dict(v), pb.slacks(v),
                            pb.feasible(v), bool(res.success), str(res.message), int(getattr(res, "nit", 0)),
                            cache.count)
