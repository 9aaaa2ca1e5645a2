"""Tilt controller design by constrained optimisation (tilt-pid-2017 §4, Table 3, eqs. (10)–(13)).

A design problem is data (:class:`TiltDesignProblem`): the controller family (a tilt family of the
registry) and its design variables with bounds, the objective and the constraints on other metrics of one
evaluation, and the vehicle / track / loop plant the evaluation uses. :data:`CF_PROBLEMS` holds the paper's
eight problems of Table 3.

Evaluation (:meth:`TiltDesignProblem.evaluate`, pure and picklable): the one tilt evaluator,
:class:`railtune.metrics.tilt_evaluator.TiltEvaluator` — the same numbers ``railtune assess tilt`` prints for
the same point (tested to 1e-9). Only the metric groups the objective and constraints need are computed
(:meth:`TiltDesignProblem.metrics` computes all). ``gain_margin`` is **absolute** (Table 3's GM ≥ 1.2 /
1.45), ``gain_margin_db`` also given; an infinite margin or bandwidth (no crossover) is reported as
:data:`MARGIN_CAP` so that optimisers see a finite, satisfied value. An unstable closed loop (full model or
loop plant) returns ``None``: the candidate is infeasible, never an error. ``itae`` [rad s²] and ``iae``
[rad s] integrate e = −y_ecd over the run (eqs. (11), (12)).

Solving (:meth:`TiltDesignProblem.solve`): the paper's multi-start (§4.1) — starts uniform in
[0.01 x0, 2 x0] around the Ziegler–Nichols original gains x0 of the loop plant's ultimate gain (k_u, T_u)
(drawn with a seeded generator; unstable draws are skipped, as a start from an unstable point is
wasted), a local constrained solver from each (:class:`railtune.design.multistart.LocalSolve`, the one
local solve of every design problem: SciPy SLSQP in place of MATLAB ``fmincon``), in variables scaled to the
unit box (logarithmically by default), objective and constraints normalised, continued by COBYLA when SLSQP
ends infeasible and keeping the best feasible iterate, the best feasible optimum kept. Optionally a global
``differential_evolution`` stage whose best point is then polished by the local solver.

Constraint convention: the ride-quality-degradation constraint rqd ≤ 7.5 % is evaluated on the exact
spectral ride quality, which is 1.5–2× the paper's single-realisation degradations
(``shared/reference/comfort-and-track.md``); it is therefore *stricter* than the paper's and the CF3,
CF5–CF8 designs necessarily differ from Table 4.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import NonlinearConstraint, differential_evolution

from railtune.controllers.pid import PID, ziegler_nichols
from railtune.controllers.registry import FAMILIES, families_for, family
from railtune.controllers.ultimate import ultimate_gain
from railtune.design import multistart as ms_
from railtune.design.multistart import MARGIN_CAP, Constraint, LocalOptimum, LocalSolve, MultiStartResult, Transform
from railtune.design.quarter_car import Variable
from railtune.errors import ParameterError, ParameterTypeError, check_choice, check_int, check_positive
from railtune.lti.plant import SisoPlant, as_siso_plant
from railtune.metrics.tilt_evaluator import DESIGN_METRICS, GROUP_OF, GROUPS, TiltEvaluator, itae_iae
from railtune.metrics.tilt_evaluator import evaluator as shared_evaluator
from railtune.models.tilt import TiltEndView, tilt_design_plant_zpk
from railtune.track.curve import CurveProfile
from railtune.track.lateral import LateralIrregularity

__all__ = [
    "DESIGN_METRICS", "OBJECTIVES", "MARGIN_CAP", "ABSOLUTE_STABILITY", "PID_VARIABLES", "LoopPlant",
    "as_loop_plant", "TiltEvaluator", "TiltDesignProblem", "TiltDesignResult", "CF_PROBLEMS", "CF_TABLE3",
    "cf_problem", "zn_start", "draw_tilt_starts", "itae_iae", "design_all", "sel_ecd",
]

#: Objectives accepted by :class:`TiltDesignProblem` (Table 3's f(x): ITAE, IAE, P_CT standing).
OBJECTIVES: tuple[str, ...] = ("itae", "iae", "pct_standing", "pct_seated", "n_mv")   # n_mv: EN 12299 (issue 14)

#: "At least absolute stability" (paper §4.2 remark (i)): GM ≥ 1.2 (absolute) and PM ≥ 20°.
ABSOLUTE_STABILITY: tuple[Constraint, ...] = (Constraint("gain_margin", lower=1.2),
                                              Constraint("phase_margin_deg", lower=20.0))

#: Default PID design variables (kp, ti [s], td [s]) of eq. (10). The bounds contain the start box
#: [0.01 x0, 2 x0] around the Z-N gains (x0 ≈ (0.195, 0.413, 0.103)) and every Table 4 controller.
PID_VARIABLES: tuple[Variable, ...] = (Variable("kp", 1e-3, 1.0), Variable("ti", 1e-3, 5.0),
                                       Variable("td", 1e-3, 2.0))

#: The first wave's name of a normalised SISO loop plant (now :class:`railtune.lti.plant.SisoPlant`).
LoopPlant = SisoPlant


def as_loop_plant(plant: Any) -> SisoPlant:
    """A SISO plant in any accepted form (:func:`railtune.lti.plant.as_siso_plant`)."""
    return as_siso_plant(plant)


def sel_ecd(vehicle: TiltEndView) -> SisoPlant:
    """The default loop plant of ``vehicle`` (:meth:`TiltEndView.loop_plant`, rule ``"auto"``)."""
    return vehicle.loop_plant()


# ====================================================================== starts
def zn_start(plant: Any = None, variant: str = "original", N: float = 1000.0) -> PID:
    """The Ziegler–Nichols PID (§4.1) from the ultimate gain of ``plant`` (default: eq. (6)):
    kp = 0.6 k_u, ti = 0.5 T_u (0.25 T_u ``"detuned"``), td = 0.125 T_u."""
    lp = as_siso_plant(tilt_design_plant_zpk() if plant is None else plant)
    ku = ultimate_gain(lp)
    return ziegler_nichols(ku.k_u, ku.T_u, variant, N=N)


def draw_tilt_starts(x0: Sequence[float], n: int, seed: int, low: float = 0.01, high: float = 2.0) -> np.ndarray:
    """``n`` seeded points uniform in the box [low·x0, high·x0] (paper §4.1: [0.01 x0, 2 x0])."""
    x0 = np.asarray(x0, float)
    rng = np.random.default_rng(seed)
    return low * x0 + rng.random((n, x0.size)) * (high - low) * x0


# ====================================================================== problems
@dataclass(frozen=True)
class TiltDesignResult:
    """Outcome of :meth:`TiltDesignProblem.solve`: every local optimum, the best feasible design."""

    problem: TiltDesignProblem
    multistart: MultiStartResult
    elapsed_s: float
    n_evaluations: int
    global_result: dict[str, Any] | None = None

    @property
    def best(self) -> LocalOptimum | None:
        return self.multistart.best

    @property
    def x(self) -> np.ndarray | None:
        return None if self.best is None else self.best.x

    @property
    def controller(self) -> Any:
        """The best feasible controller (``None`` if no start ended feasible)."""
        return None if self.best is None else self.problem.controller(self.best.x)

    @property
    def params(self) -> dict[str, float] | None:
        return None if self.best is None else self.problem.params(self.best.x)


@dataclass(frozen=True)
class TiltDesignProblem:
    """minimise ``objective`` over ``variables`` subject to ``constraints`` (paper eq. (13), Table 3).

    Parameters
    ----------
    objective : one of :data:`OBJECTIVES` ("itae", "iae", "pct_standing", "pct_seated", "n_mv").
    constraints : :class:`Constraint` s on any metric of :data:`DESIGN_METRICS` (``gain_margin`` absolute).
    controller_family : a tilt family of the registry: "pid" (eq. (10)) or "fopid" (:mod:`railtune.controllers.fopid`).
    variables : design variables (:class:`railtune.design.quarter_car.Variable`, name = parameter) with
        bounds; PID parameters kp, ti, td (or ki, kd), N.
    fixed : parameters held fixed (default N = 1000 rad/s, §4).
    vehicle, curve, irregularity, weighting : evaluation model (defaults: nominal vehicle at 58 m/s, the
        paper's curve and irregularity, Sperling B_y).
    plant : loop plant for the margins (None: :meth:`TiltEndView.loop_plant`, eq. (6) for the nominal vehicle,
        else the model channel); any SISO plant :func:`railtune.lti.plant.as_siso_plant` accepts.
    x0 : reference point for the multi-start box [0.01 x0, 2 x0] (default: the Z-N original PID of the
        loop plant for the PID family; the family's default for others).
    log_scale : optimise the variables on a logarithmic unit scale (needs positive bounds).
    dt : time step of the curve grid [s].
    name : label (e.g. "CF7").
    """

    objective: str
    constraints: tuple[Constraint, ...] = ()
    controller_family: str = "pid"
    variables: tuple[Variable, ...] = PID_VARIABLES
    fixed: Mapping[str, float] = field(default_factory=lambda: {"N": 1000.0})
    vehicle: TiltEndView = field(default_factory=TiltEndView)
    curve: CurveProfile | None = None
    irregularity: LateralIrregularity | None = None
    weighting: str = "sperling"
    plant: Any = None
    x0: tuple[float, ...] | None = None
    log_scale: bool = True
    dt: float = 0.005
    name: str = ""

    def __post_init__(self) -> None:
        check_choice("objective", self.objective, OBJECTIVES)
        object.__setattr__(self, "constraints", tuple(self.constraints))
        object.__setattr__(self, "variables", tuple(self.variables))
        object.__setattr__(self, "fixed", dict(self.fixed))
        for c in self.constraints:
            if not isinstance(c, Constraint):
                raise ParameterTypeError("constraints", c, "railtune.design.multistart.Constraint objects")
            if c.metric not in DESIGN_METRICS:
                raise ParameterError(f"constraint[{c.metric}]", c.metric,
                                     "a metric of the evaluation: " + ", ".join(DESIGN_METRICS))
            if c.lower is not None and c.upper is not None and c.lower > c.upper:
                raise ParameterError(f"constraint[{c.metric}]", (c.lower, c.upper), "lower <= upper")
            for bound in (c.lower, c.upper):
                if bound is not None and not math.isfinite(bound):
                    raise ParameterError(f"constraint[{c.metric}]", bound, "finite bounds")
        # a built-in family is found without loading plugins (CF_PROBLEMS is built while railtune is imported)
        fam = FAMILIES.builtin(self.controller_family) if isinstance(self.controller_family, str) else None
        if fam is None or not fam.fits("tilt"):
            tilt_families = families_for("tilt")
            if self.controller_family not in tilt_families:
                raise ParameterError("controller_family", self.controller_family,
                                     "one of " + ", ".join(tilt_families))
            fam = family(self.controller_family)
        allowed = tuple(fam.parameters) + tuple(fam.alternatives)
        names = [v.name for v in self.variables]
        if not names:
            raise ParameterError("variables", names, "at least one design variable")
        if len(set(names)) != len(names):
            raise ParameterError("variables", names, "distinct variable names")
        for v in self.variables:
            if not isinstance(v, Variable):
                raise ParameterTypeError("variables", v, "railtune.design.quarter_car.Variable objects")
            if v.target not in allowed:
                raise ParameterError(f"variable[{v.name}]", v.target, "a parameter among " + ", ".join(allowed))
            if self.log_scale and v.low <= 0.0:
                raise ParameterError(f"variable[{v.name}].low", v.low, "a bound > 0 (log_scale=True)")
        for k in self.fixed:
            if k not in allowed:
                raise ParameterError(f"fixed[{k}]", self.fixed[k], "a parameter among " + ", ".join(allowed))
        if not isinstance(self.vehicle, TiltEndView):
            raise ParameterTypeError("vehicle", self.vehicle, "a TiltEndView")
        check_positive("dt", self.dt, "s")
        if self.x0 is not None:
            x0 = tuple(float(v) for v in self.x0)
            if len(x0) != len(self.variables) or not all(math.isfinite(v) and v > 0 for v in x0):
                raise ParameterError("x0", self.x0, f"{len(self.variables)} positive finite values")
            object.__setattr__(self, "x0", x0)
        if self.plant is not None:
            as_siso_plant(self.plant)               # validate early
        # the builder must accept the mid-box point (catches incomplete variable sets)
        self._build(self.params(np.array([math.sqrt(v.low * v.high) if v.low > 0 else 0.5 * (v.low + v.high)
                                          for v in self.variables])))

    # ------------------------------------------------------------------ pickling (drop the cache)
    def __getstate__(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def __setstate__(self, state: dict[str, Any]) -> None:
        for k, v in state.items():
            object.__setattr__(self, k, v)

    # ------------------------------------------------------------------ structure
    @property
    def bounds(self) -> list[tuple[float, float]]:
        return [(v.low, v.high) for v in self.variables]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    @property
    def groups(self) -> tuple[str, ...]:
        """Metric groups the objective and constraints need."""
        needed = {GROUP_OF[self.objective]} | {GROUP_OF[c.metric] for c in self.constraints}
        return tuple(g for g in GROUPS if g in needed)

    def params(self, x: Sequence[float] | np.ndarray) -> dict[str, float]:
        """Controller parameters at design point x (fixed ones included)."""
        p = dict(self.fixed)
        for v, xi in zip(self.variables, np.asarray(x, float).ravel()):
            p[v.target] = float(v.scale * xi)
        return p

    def _build(self, p: Mapping[str, float]) -> Any:
        values = dict(p)
        fam = FAMILIES.builtin(self.controller_family) or family(self.controller_family)
        for q in fam.params:                        # integer parameters (an order) designed as reals
            if q.kind == "int" and q.name in values:
                values[q.name] = int(round(float(values[q.name])))
        if "order" in values:
            values["order"] = int(round(float(values["order"])))
        return fam.make(values)

    def controller(self, x: Sequence[float] | np.ndarray) -> Any:
        """The controller at design point x."""
        return self._build(self.params(x))

    def evaluator(self) -> TiltEvaluator:
        """The (shared) :class:`~railtune.metrics.tilt_evaluator.TiltEvaluator` of this problem's vehicle, track,
        weighting, time step and loop plant: the evaluator ``assess`` uses for the same scenario."""
        ev = self.__dict__.get("_ev")
        if ev is None:
            curve = CurveProfile(speed=self.vehicle.speed, g=self.vehicle.g) if self.curve is None else self.curve
            irr = LateralIrregularity(speed=self.vehicle.speed) if self.irregularity is None else self.irregularity
            ev = shared_evaluator(self.vehicle, curve, irr, self.weighting,
                                  "auto" if self.plant is None else self.plant, self.dt)
            object.__setattr__(self, "_ev", ev)
        return ev

    def reference_x(self) -> np.ndarray:
        """x0 of the multi-start box: ``self.x0`` or the Z-N original PID gains (kp, ti, td / ki, kd)."""
        if self.x0 is not None:
            return np.array(self.x0)
        fam = FAMILIES.builtin(self.controller_family) or family(self.controller_family)
        if {v.target for v in self.variables} <= {"kp", "ti", "td", "ki", "kd", "N", "lam", "mu"}:
            zn = zn_start(self.evaluator().loop_plant)
            # the Z-N PID is the reference of every tilt family that contains it (FO-PID: lam = mu = 1)
            ref = {"kp": zn.kp, "ti": zn.ti, "td": zn.td, "ki": zn.ki, "kd": zn.kd, "N": zn.N, "lam": 1.0, "mu": 1.0}
        else:                                       # another family: its published point, else its defaults
            ref = {**fam.parameters, **fam.reference}
        return np.array([float(ref[v.target]) / v.scale for v in self.variables])

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, x: Sequence[float] | np.ndarray) -> dict[str, float] | None:
        """Metrics needed by the objective and constraints at x; ``None`` when infeasible (unstable closed
        loop or parameters outside the family's valid range). Never raises for a bad candidate."""
        return self._evaluate(x, self.groups)

    def metrics(self, x: Sequence[float] | np.ndarray) -> dict[str, float] | None:
        """Every metric of :data:`DESIGN_METRICS` at x (``None`` when infeasible)."""
        return self._evaluate(x, tuple(GROUPS))

    def _evaluate(self, x: Sequence[float] | np.ndarray, groups: Sequence[str]) -> dict[str, float] | None:
        x = np.asarray(x, float).ravel()
        if x.size != len(self.variables) or not np.all(np.isfinite(x)):
            return None
        try:
            ctrl = self.controller(x)
        except (ParameterError, ParameterTypeError, ZeroDivisionError):
            return None
        try:
            m = self.evaluator().evaluate(ctrl, groups)
        except (np.linalg.LinAlgError, FloatingPointError):
            return None
        if m is None:
            return None
        undefined = [k for k, v in m.items() if v is None]  # e.g. ‖W_δ T‖∞ of a precedence scheme
        for k in undefined:
            if k == self.objective or any(c.metric == k for c in self.constraints):
                raise ParameterError("objective" if k == self.objective else f"constraint[{k}]", k,
                                     f"a metric the {self.controller_family} family defines")
            m.pop(k)
        # an infinite margin (no crossover) is reported as MARGIN_CAP, a finite and satisfied value
        if "gain_margin" in m:
            m["gain_margin"] = min(m["gain_margin"], MARGIN_CAP)
            m["gain_margin_db"] = 20.0 * math.log10(m["gain_margin"])
            m["phase_margin_deg"] = min(m["phase_margin_deg"], MARGIN_CAP)
        if "bandwidth_rad_s" in m:
            m["bandwidth_rad_s"] = min(m["bandwidth_rad_s"], MARGIN_CAP)
        if not all(math.isfinite(v) for v in m.values()):
            return None
        return m

    def slacks(self, metrics: Mapping[str, float]) -> dict[str, float]:
        """Constraint slacks (≥ 0 satisfied), keyed ``metric>=bound`` / ``metric<=bound``."""
        return {c.label: c.slack(float(metrics[c.metric])) for c in self.constraints}

    def feasible(self, metrics: Mapping[str, float] | None, rtol: float = 1e-6) -> bool:
        """Every constraint met (:func:`railtune.design.multistart.feasible`)."""
        return ms_.feasible(self.constraints, metrics, rtol)

    def transform(self) -> Transform:
        """The unit-box coordinates of the solver (logarithmic when ``log_scale``), clipped to the box."""
        return Transform(np.array([v.low for v in self.variables]), np.array([v.high for v in self.variables]),
                         self.log_scale, clip=True)

    def _take_stable(self, pool: np.ndarray, n: int) -> list[np.ndarray]:
        """The first ``n`` points of ``pool`` with a stable closed loop (no metric groups evaluated)."""
        out = []
        for x in pool:
            if self._evaluate(x, ()) is not None:
                out.append(x)
                if len(out) == n:
                    break
        return out

    # ------------------------------------------------------------------ solving
    def starts(self, n_starts: int, seed: int, max_draws: int = 50) -> np.ndarray:
        """The first ``n_starts`` stable seeded draws in [0.01 x0, 2 x0] (clipped to the bounds)."""
        n_starts = check_int("n_starts", n_starts, 1)
        lo = np.array([v.low for v in self.variables])
        hi = np.array([v.high for v in self.variables])
        pool = np.clip(draw_tilt_starts(self.reference_x(), n_starts * max_draws, seed), lo, hi)
        good = self._take_stable(pool, n_starts)
        if len(good) < n_starts:
            good += [x for x in pool[:n_starts - len(good)]]
        return np.array(good)

    def solve(self, n_starts: int = 10, seed: int = 0, method: str = "SLSQP", global_method: str | None = None,
              starts: np.ndarray | None = None, tol: float = 1e-8, maxiter: int = 100, eps: float = 1e-6,
              map_fn: Callable | None = None, quick: bool = False) -> TiltDesignResult:
        """Multi-start constrained minimisation (§4.1; eq. (13)).

        ``n_starts`` seeded starts in [0.01 x0, 2 x0] (or explicit ``starts``), a local ``method``
        ("SLSQP" or "trust-constr") from each in unit-scaled variables with forward-difference gradients of
        step ``eps``; ``global_method="differential_evolution"`` adds a seeded global search over the bounds
        whose best point becomes one more local start. ``quick`` trades accuracy for time: at most 4 starts,
        ``tol`` 1e-6, ``maxiter`` 40. ``map_fn`` (e.g. an executor's ``map``) runs the local solves.
        """
        method = check_choice("method", method, ("SLSQP", "trust-constr"))
        if global_method is not None:
            check_choice("global_method", global_method, ("differential_evolution",))
        if quick:
            n_starts, tol, maxiter = min(n_starts, 4), max(tol, 1e-6), min(maxiter, 40)
        t0 = time.perf_counter()
        if starts is None:
            starts = self.starts(n_starts, seed)
        starts = np.atleast_2d(np.asarray(starts, float))
        if starts.shape[1] != len(self.variables):
            raise ParameterError("starts", starts.shape, f"points with {len(self.variables)} coordinates")
        glob = None
        if global_method is not None:
            glob = self._global(seed, quick)
            starts = np.vstack([starts, glob["x"][None, :]])
        solve = LocalSolve(self.evaluate, self.objective, tuple(self.constraints), self.transform(), method, tol,
                           maxiter, eps, normalise=True, fallback=True, keep_best=True, slack_keys="bounds")
        ms = ms_.run_starts(solve, starts, seed, method, self.names, map_fn)
        nfev = sum(o.nfev for o in ms.optima) + (glob["nfev"] if glob else 0)
        return TiltDesignResult(self, ms, time.perf_counter() - t0, nfev, glob)

    def _global(self, seed: int, quick: bool) -> dict[str, Any]:
        tr = self.transform()
        cache = ms_.EvaluationCache(self.evaluate)

        def f(z: np.ndarray) -> float:
            v = cache(tr.x(z))
            return 1e6 if v is None else float(v[self.objective])

        def g(z: np.ndarray) -> np.ndarray:
            v = cache(tr.x(z))
            if v is None:
                return -np.ones(len(self.constraints))
            return np.array([c.slack(float(v[c.metric])) for c in self.constraints])

        cons = [NonlinearConstraint(g, 0.0, np.inf)] if self.constraints else ()
        res = differential_evolution(f, [(0.0, 1.0)] * len(self.variables), constraints=cons, seed=seed,
                                     maxiter=15 if quick else 60, popsize=8 if quick else 15, tol=1e-6,
                                     polish=False, init="sobol")
        return {"x": tr.x(res.x), "fun": float(res.fun), "nfev": int(res.nfev), "message": str(res.message)}


# ====================================================================== Table 3
CF_TABLE3: dict[str, tuple[str, str]] = {
    "CF1": ("ITAE", "At least absolute stability"),
    "CF2": ("IAE", "At least absolute stability"),
    "CF3": ("ITAE", "rqd <= 7.5%"),
    "CF4": ("ITAE", "GM >= 1.45, PM >= 45 deg"),
    "CF5": ("ITAE", "GM >= 1.45, PM >= 45 deg, rqd <= 7.5%"),
    "CF6": ("P_CT (standing)", "GM >= 1.45, PM >= 45 deg, rqd <= 7.5%"),
    "CF7": ("P_CT (standing)", "rqd <= 7.5%, ||S||inf <= 2"),
    "CF8": ("P_CT (standing)", "rqd <= 7.5%, ||S||inf <= 2, ||W_delta T||inf <= 1"),
}
"""Table 3 as printed (f(x), constraints)."""

_RQD = Constraint("ride_quality_degradation_pct", upper=7.5)
_MARGINS_145 = (Constraint("gain_margin", lower=1.45), Constraint("phase_margin_deg", lower=45.0))
_MS2 = Constraint("sensitivity_peak", upper=2.0)
_RS1 = Constraint("robust_stability_peak", upper=1.0)

_CF_SPECS: dict[str, tuple[str, tuple[Constraint, ...]]] = {
    "CF1": ("itae", ABSOLUTE_STABILITY),
    "CF2": ("iae", ABSOLUTE_STABILITY),
    "CF3": ("itae", (_RQD,)),
    "CF4": ("itae", _MARGINS_145),
    "CF5": ("itae", _MARGINS_145 + (_RQD,)),
    "CF6": ("pct_standing", _MARGINS_145 + (_RQD,)),
    "CF7": ("pct_standing", (_RQD, _MS2)),
    "CF8": ("pct_standing", (_RQD, _MS2, _RS1)),
}


def cf_problem(cf: str, rqd_limit: float | None = 7.5, **kwargs: Any) -> TiltDesignProblem:
    """The Table 3 problem ``cf`` ("CF1".."CF8"); ``rqd_limit`` replaces the 7.5 % bound where the problem
    has one (e.g. a bound on the exact convention equivalent to the paper's single-run 7.5 %); other keyword
    arguments go to :class:`TiltDesignProblem`."""
    if cf not in _CF_SPECS:
        raise ParameterError("cf", cf, "one of " + ", ".join(_CF_SPECS))
    obj, cons = _CF_SPECS[cf]
    if rqd_limit is not None and rqd_limit != 7.5:
        cons = tuple(Constraint(c.metric, upper=float(rqd_limit)) if c.metric == _RQD.metric else c for c in cons)
    return TiltDesignProblem(objective=obj, constraints=cons, name=kwargs.pop("name", cf), **kwargs)


#: Table 3's eight problems on the nominal vehicle (exact spectral rqd; see the module docstring).
CF_PROBLEMS: dict[str, TiltDesignProblem] = {name: cf_problem(name) for name in _CF_SPECS}


def design_all(problems: Mapping[str, TiltDesignProblem] | None = None, n_starts: int = 10, seed: int = 0,
               quick: bool = False, map_fn: Callable | None = None, **solve_kw: Any) -> dict[str, TiltDesignResult]:
    """Solve several problems (default :data:`CF_PROBLEMS`); with ``map_fn`` the local solves of each
    problem run through it (e.g. ``ProcessPoolExecutor(2).map``)."""
    problems = CF_PROBLEMS if problems is None else problems
    return {k: p.solve(n_starts=n_starts, seed=seed, quick=quick, map_fn=map_fn, **solve_kw)
            for k, p in problems.items()}
