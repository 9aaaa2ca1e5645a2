"""Constrained multi-start local optimisation with every local optimum kept.

The papers' recipe (fo-skyhook-2018 footnote 4; tilt-pid-2017 §4.1): random seeded starts, a local
constrained solver from each (MATLAB ``fmincon`` there; SciPy SLSQP or trust-constr here), the best
feasible outcome kept. Every local optimum is returned with its objective, constraint values, solver
status and iteration counts so the multiplicity of minima (visible in Fig. 13) can be inspected.

Design points that cannot be evaluated (an unstable closed loop) are *infeasible*, not errors: the
objective and constraint callables return ``None`` or non-finite values there; the wrapper maps that to
a large penalty objective and violated constraints so the local solver steps back.
"""

from __future__ import annotations

import warnings
from collections import OrderedDict
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from railtune.errors import ParameterError, PointFailedWarning, check_choice, check_int, guarded
from railtune.progress import track

__all__ = ["Constraint", "LocalOptimum", "MultiStartResult", "multistart_minimize", "draw_starts", "feasible",
           "Transform", "EvaluationCache", "LocalSolve", "run_starts", "MARGIN_CAP"]

Evaluate = Callable[[np.ndarray], "dict[str, float] | None"]

#: Value reported for an infinite gain margin (absolute) / phase margin (deg) — no crossover — so that optimisers
#: see a finite, satisfied value.
MARGIN_CAP = 1.0e3


@dataclass(frozen=True)
class Constraint:
    """``metric <= upper`` and/or ``metric >= lower`` on a named metric of the evaluation."""

    metric: str
    upper: float | None = None
    lower: float | None = None
    #: for a sequence-valued metric (e.g. deflection lobes): how many components enter the solver
    components: int = 1

    def __post_init__(self) -> None:
        if self.upper is None and self.lower is None:
            raise ParameterError(f"constraint[{self.metric}]", None, "an upper and/or lower bound")

    @property
    def label(self) -> str:
        """``metric>=lower,metric<=upper``: the constraint's name in tables."""
        parts = [f"{self.metric}>={self.lower:g}"] if self.lower is not None else []
        if self.upper is not None:
            parts.append(f"{self.metric}<={self.upper:g}")
        return ",".join(parts)

    def slack(self, value: float) -> float:
        """≥ 0 when satisfied (the smaller of the two slacks; for a sequence of values, of all of them)."""
        if isinstance(value, (tuple, list, np.ndarray)):
            return float(np.min(self.slacks(value)))
        s = np.inf
        if self.upper is not None:
            s = min(s, self.upper - value)
        if self.lower is not None:
            s = min(s, value - self.lower)
        return float(s)

    def slacks(self, value, size: int | None = None) -> np.ndarray:
        """Slack of each component (a scalar metric gives one); padded to ``size`` with the smallest."""
        vals = np.atleast_1d(np.asarray(value, float))
        s = np.full(vals.shape, np.inf)
        if self.upper is not None:
            s = np.minimum(s, self.upper - vals)
        if self.lower is not None:
            s = np.minimum(s, vals - self.lower)
        if size is not None:
            s = np.sort(s)[:size]
            if s.size < size:
                s = np.concatenate([s, np.full(size - s.size, s.min() if s.size else -1.0)])
        return s


@dataclass(frozen=True)
class LocalOptimum:
    """One local solve: where it started and ended, and how."""

    start: np.ndarray
    x: np.ndarray
    objective: float
    metrics: dict[str, float] | None
    slacks: dict[str, float]
    feasible: bool
    success: bool
    message: str
    nit: int
    nfev: int


@dataclass(frozen=True)
class MultiStartResult:
    """All local optima, the best feasible one, and the settings that produced them."""

    best: LocalOptimum | None
    optima: tuple[LocalOptimum, ...]
    seed: int
    method: str
    names: tuple[str, ...] = field(default=())

    @property
    def n_feasible(self) -> int:
        return sum(o.feasible for o in self.optima)


def draw_starts(bounds: Sequence[tuple[float, float]], n: int, seed: int,
                log_scale: bool = False) -> np.ndarray:
    """``n`` uniform random points in the box (uniform in log where ``log_scale``); seeded."""
    rng = np.random.default_rng(seed)
    lo = np.array([b[0] for b in bounds], float)
    hi = np.array([b[1] for b in bounds], float)
    u = rng.random((n, len(bounds)))
    if log_scale:
        return np.exp(np.log(lo) + u * (np.log(hi) - np.log(lo)))
    return lo + u * (hi - lo)


def _evaluable_starts(evaluate: Evaluate, bounds: Sequence[tuple[float, float]], n: int, seed: int,
                      max_draws_per_start: int = 50) -> np.ndarray:
    """The first ``n`` seeded uniform draws at which ``evaluate`` succeeds (e.g. a stable closed loop).

    Starting a local solver where the model cannot be evaluated wastes the start (the penalty surface is
    flat there). If too few evaluable points are found, the remaining starts are plain draws.
    """
    pool = draw_starts(bounds, n * max_draws_per_start, seed)
    good = []
    for x in pool:
        if evaluate(x) is not None:
            good.append(x)
            if len(good) == n:
                break
    rest = [x for x in pool[: n] if not any(x is g for g in good)][: n - len(good)]
    return np.array(good + rest, float)


def feasible(constraints: Sequence[Constraint], metrics: Mapping[str, Any] | None, rtol: float = 1e-6) -> bool:
    """Every constraint satisfied to ``rtol`` relative to the metric's magnitude (at least 1); ``None``
    (an unevaluable point) is infeasible. The one feasibility rule of every design problem."""
    if metrics is None:
        return False
    return all(c.slack(metrics[c.metric]) >= -rtol * max(1.0, float(np.max(np.abs(np.atleast_1d(
        np.asarray(metrics[c.metric], float)))))) for c in constraints)


class Transform:
    """The design variables x in [lo, hi] as unit-box coordinates z in [0, 1]: linear, or logarithmic
    (``log_scale``, positive bounds). ``clip`` keeps x inside the box for any z (finite differences at a
    bound then evaluate the bound itself)."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray, log_scale: bool = False, clip: bool = False) -> None:
        self.lo, self.hi = np.asarray(lo, float), np.asarray(hi, float)
        self.log, self.clip = bool(log_scale), bool(clip)

    def x(self, z: np.ndarray) -> np.ndarray:
        z = np.clip(np.asarray(z, float), 0.0, 1.0) if self.clip else np.asarray(z, float)
        if self.log:
            return np.exp(np.log(self.lo) + z * (np.log(self.hi) - np.log(self.lo)))
        return self.lo + z * (self.hi - self.lo)

    def z(self, x: np.ndarray) -> np.ndarray:
        x = np.clip(np.asarray(x, float), self.lo, self.hi)
        if self.log:
            return (np.log(x) - np.log(self.lo)) / (np.log(self.hi) - np.log(self.lo))
        return (x - self.lo) / (self.hi - self.lo)


class EvaluationCache:
    """One evaluation per distinct x among the last :attr:`RECENT` points, shared by the objective and the
    constraints; a point with a non-finite metric counts as unevaluable. With an ``objective``, keeps the best
    feasible point seen (``best``).

    SLSQP's finite differences of the objective and of the constraints visit the same n points x + h e_i (the
    same step rule): keeping only the last point re-evaluated all n for the constraints' Jacobian, half of a
    design's evaluations (26 % of the tilt reproduction's CPU, 13 % of fo-skyhook's). ``evaluate`` must be a pure
    function of x (every problem's is), so a hit returns exactly what a re-evaluation would; ``count`` is the
    number of evaluations made."""

    #: points kept (an SLSQP iteration visits n + 1 distinct points; designs have up to ~10 variables)
    RECENT = 64

    def __init__(self, evaluate: Evaluate, objective: str = "", constraints: Sequence[Constraint] = ()) -> None:
        self.evaluate, self.objective, self.constraints = evaluate, objective, tuple(constraints)
        self._recent: OrderedDict[bytes, dict[str, Any] | None] = OrderedDict()
        self.count = 0
        self.best: tuple[np.ndarray, dict[str, Any]] | None = None

    def __call__(self, x: np.ndarray) -> dict[str, Any] | None:
        x = np.array(x, float)
        key = x.tobytes()
        if key in self._recent:
            self._recent.move_to_end(key)
            return self._recent[key]
        self.count += 1
        v = self.evaluate(x)
        if v is not None and not all(np.all(np.isfinite(np.asarray(val, float))) for val in v.values()):
            v = None
        self._recent[key] = v
        if len(self._recent) > self.RECENT:
            self._recent.popitem(last=False)
        if self.objective and feasible(self.constraints, v) and (
                self.best is None or v[self.objective] < self.best[1][self.objective]):
            self.best = (x.copy(), v)
        return v


@dataclass(frozen=True)
class LocalSolve:
    """One local constrained solve from a start x0 (picklable: it travels to worker processes).

    SciPy SLSQP (or trust-constr) in the unit-box coordinates of :class:`Transform`, one evaluation per
    distinct point (:class:`EvaluationCache`); an unevaluable point gets the objective ``penalty`` and
    violated constraints so the solver steps back. Options a problem chooses:

    - ``normalise``: the objective divided by its value at the start and each constraint by its bound
      (objectives differ by orders of magnitude: ITAE ~1e-2, P_CT ~60);
    - ``eps``: the finite-difference step (``None``: SciPy's default);
    - ``fallback``: continue derivative-free (COBYLA) when SLSQP ends infeasible — it stalls where a
      constraint is a max over frequency peaks that swap (e.g. ‖S‖∞ with two near-equal peaks);
    - ``keep_best``: when the solver ends infeasible but passed through feasible points, keep the best;
    - ``slack_keys``: the slacks of the result keyed by ``"metric"`` or by ``"bounds"`` (``gain_margin>=1.45``).

    A vector-valued metric (``Constraint.components`` > 1, e.g. the deflection lobes) enters the solver as
    that many constraints.
    """

    evaluate: Evaluate
    objective: str
    constraints: tuple[Constraint, ...]
    transform: Transform
    method: str = "SLSQP"
    tol: float = 1e-10
    maxiter: int = 200
    eps: float | None = None
    penalty: float = 1e6
    normalise: bool = False
    fallback: bool = False
    keep_best: bool = False
    slack_keys: str = "metric"

    def _slacks(self, v: Mapping[str, Any]) -> dict[str, float]:
        if self.slack_keys == "bounds":
            return {c.label: c.slack(v[c.metric]) for c in self.constraints}
        return {c.metric: c.slack(v[c.metric]) for c in self.constraints}

    def __call__(self, x0: np.ndarray) -> LocalOptimum:
        from scipy.optimize import Bounds, NonlinearConstraint, minimize

        tr, cons_ = self.transform, self.constraints
        cache = EvaluationCache(self.evaluate, self.objective if self.keep_best else "", cons_)
        scale, cscale = 1.0, [1.0] * len(cons_)
        if self.normalise:
            v0 = cache(np.asarray(x0, float))
            scale = abs(float(v0[self.objective])) if v0 is not None and v0[self.objective] != 0 else 1.0
            cscale = [max(abs(c.lower if c.lower is not None else c.upper), 1.0) for c in cons_]
        size = sum(c.components for c in cons_)

        def f(z: np.ndarray) -> float:
            v = cache(tr.x(z))
            return self.penalty if v is None else float(v[self.objective]) / scale

        def g(z: np.ndarray) -> np.ndarray:
            v = cache(tr.x(z))
            if v is None:
                return -np.ones(size)
            return np.concatenate([c.slacks(v[c.metric], c.components) / s for c, s in zip(cons_, cscale)])

        z0 = tr.z(x0)
        zb = Bounds(np.zeros_like(z0), np.ones_like(z0))
        if self.method == "SLSQP":
            cons = [{"type": "ineq", "fun": g}] if cons_ else []
            options = {"ftol": self.tol, "maxiter": self.maxiter} | ({"eps": self.eps} if self.eps else {})
            res = minimize(f, z0, method="SLSQP", bounds=zb, constraints=cons, options=options)
        else:
            cons = [NonlinearConstraint(g, 0.0, np.inf)] if cons_ else []
            options = {"gtol": self.tol, "xtol": self.tol, "maxiter": self.maxiter * 5} | (
                {"finite_diff_rel_step": self.eps} if self.eps else {})
            res = minimize(f, z0, method="trust-constr", bounds=zb, constraints=cons, options=options)
        z_end = np.clip(res.x, 0.0, 1.0)
        v = cache(tr.x(z_end))
        if self.fallback and cons_ and not feasible(cons_, v):
            res2 = minimize(f, z_end, method="COBYLA", bounds=zb, constraints=[{"type": "ineq", "fun": g}],
                            options={"rhobeg": 0.02, "maxiter": 4 * self.maxiter, "tol": 1e-7})
            z2 = np.clip(res2.x, 0.0, 1.0)
            v2 = cache(tr.x(z2))
            if feasible(cons_, v2):
                res = res2
                res.message = f"SLSQP ended infeasible; COBYLA: {res2.message}"
                z_end, v = z2, v2
        x = tr.x(z_end)
        v = cache(x)
        if self.keep_best and cache.best is not None and not feasible(cons_, v):
            x, v = cache.best
            res.message = f"{res.message} (ended infeasible; best feasible iterate kept)"
        nit = int(getattr(res, "nit", 0))
        if v is None:
            return LocalOptimum(np.asarray(x0, float), x, float("inf"), None, {}, False, bool(res.success),
                                str(res.message), nit, cache.count)
        return LocalOptimum(np.asarray(x0, float), x, float(v[self.objective]), dict(v), self._slacks(v),
                            feasible(cons_, v), bool(res.success), str(res.message), nit, cache.count)


#: How a start that raised an unexpected error is marked in its :attr:`LocalOptimum.message`.
FAILED_START = "failed: "


@dataclass(frozen=True)
class GuardedSolve:
    """A local solve whose unexpected error (not a :class:`~railtune.errors.RailtuneError`) ends that start
    only: an infeasible :class:`LocalOptimum` at the start, its message ``failed: Type: message`` (picklable,
    like the solve it wraps)."""

    solve: Callable[[np.ndarray], LocalOptimum]

    def __call__(self, x0: np.ndarray) -> LocalOptimum:
        optimum, reason = guarded(self.solve, x0)
        if not reason:
            return optimum
        x0 = np.asarray(x0, float)
        return LocalOptimum(x0, x0.copy(), float("inf"), None, {}, False, False, FAILED_START + reason, 0, 0)


def run_starts(solve: Callable[[np.ndarray], LocalOptimum], starts: np.ndarray, seed: int, method: str,
               names: Sequence[str] = (), map_fn: Callable | None = None) -> MultiStartResult:
    """The one multi-start driver: ``solve`` from every start (``map_fn``: an executor's map; default serial),
    every local optimum kept, the best feasible one chosen."""
    starts = list(starts)
    optima = tuple(track((map_fn or map)(GuardedSolve(solve), starts), len(starts), "multi-start", "start"))
    for o in optima:
        if o.message.startswith(FAILED_START):
            where = ", ".join(f"{n}={v:.6g}" for n, v in zip(names, np.asarray(o.start, float))) if names else \
                str(np.asarray(o.start, float).tolist())
            warnings.warn(PointFailedWarning(f"the start {where} of the multi-start failed ("
                                             f"{o.message[len(FAILED_START):]}); the other starts are kept"),
                          stacklevel=2)
    good = [o for o in optima if o.feasible]
    best = min(good, key=lambda o: o.objective) if good else None
    return MultiStartResult(best, optima, seed, method, tuple(names))


def multistart_minimize(evaluate: Evaluate, objective: str, constraints: Sequence[Constraint],
                        bounds: Sequence[tuple[float, float]], starts: np.ndarray | None = None,
                        n_starts: int = 10, seed: int = 0, method: str = "SLSQP",
                        names: Sequence[str] = (), penalty: float = 1e6, tol: float = 1e-10,
                        maxiter: int = 200, map_fn: Callable | None = None) -> MultiStartResult:
    """Minimise ``evaluate(x)[objective]`` subject to ``constraints`` from several starts.

    Parameters
    ----------
    evaluate : callable
        x → dict of metric values, or ``None`` for an infeasible (e.g. unstable) point.
    objective : str
        Key of the metric to minimise.
    constraints : sequence of Constraint
        Bounds on other metrics.
    bounds : sequence of (low, high)
        Box bounds of the design variables (linearly scaled to the unit box).
    starts : array (k, n), optional
        Explicit starting points; otherwise ``n_starts`` seeded uniform draws in the box at which
        ``evaluate`` succeeds.
    method : {"SLSQP", "trust-constr"}
        SciPy local solver (:class:`LocalSolve`).
    map_fn : callable, optional
        ``map``-like function used to run the local solves (e.g. an executor's map); default serial.
    """
    method = check_choice("method", method, ("SLSQP", "trust-constr"))
    n_starts = check_int("n_starts", n_starts, 1)
    lo = np.array([b[0] for b in bounds], float)
    hi = np.array([b[1] for b in bounds], float)
    if np.any(~np.isfinite(lo)) or np.any(~np.isfinite(hi)) or np.any(hi <= lo):
        raise ParameterError("bounds", list(bounds), "finite (low, high) pairs with low < high")
    if starts is None:
        starts = _evaluable_starts(evaluate, bounds, n_starts, seed)
    starts = np.atleast_2d(np.asarray(starts, float))
    if starts.shape[1] != len(bounds):
        raise ParameterError("starts", starts.shape, f"points with {len(bounds)} coordinates")
    solve = LocalSolve(evaluate, objective, tuple(constraints), Transform(lo, hi), method, tol, maxiter,
                       penalty=penalty)
    return run_starts(solve, starts, seed, method, names, map_fn)
