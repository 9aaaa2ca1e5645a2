"""Vertical-vehicle design problems (fo-skyhook-2018 eqs. (5) and (19)): the quarter car by default, any
registered vertical vehicle (``vehicle=``) with a family that fits it.

A problem is data: controller family, fixed parameters, design variables with bounds (each a controller
parameter, optionally scaled — the paper tunes c_t = c̄_t·ω_ig with c̄_t = 190 kN s/m so all variables
have comparable magnitude), the objective metric and constraints on other metrics. ``evaluate`` is pure
and picklable, so it can be shipped to worker processes or a Dask cluster.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from railtune.controllers.registry import FAMILIES, families_for, make_controller
from railtune.controllers.skyhook import routh_hurwitz_wfc_max
from railtune.design.multistart import Constraint, MultiStartResult, multistart_minimize
from railtune.errors import ParameterError
from railtune.metrics import METRIC_KEYS
from railtune.metrics.quarter_car import LOBES
from railtune.metrics.quarter_car_evaluator import QuarterCarEvaluator
from railtune.metrics.registry import evaluation_of, evaluator_for
from railtune.models import QuarterCar
from railtune.models.base import Vehicle
from railtune.track import GradientProfile, VerticalIrregularity

__all__ = ["Variable", "QuarterCarProblem", "DEFLECTION_LIMIT_60MM"]

#: The paper's deterministic constraint: max |z_r − z_m| ≤ 60 mm.
DEFLECTION_LIMIT_60MM = Constraint("max_deflection_mm", upper=60.0)


@dataclass(frozen=True)
class Variable:
    """Design variable x with bounds; the controller parameter ``param`` equals ``scale``·x."""

    name: str
    low: float
    high: float
    param: str | None = None
    scale: float = 1.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.low) and np.isfinite(self.high) and self.high > self.low):
            raise ParameterError(f"{self.name}.bounds", (self.low, self.high), "finite bounds with low < high")

    @property
    def target(self) -> str:
        return self.param or self.name


@dataclass(frozen=True)
class QuarterCarProblem:
    """minimise ``objective`` over ``variables`` subject to ``constraints`` for one controller family.

    ``tilted_gain`` (k̄_t) turns a design variable ``w_tig`` into the fractional gain k_t = k̄_t ω_tig^(1/n)
    (paper §6.1), so every variable keeps a comparable magnitude.
    """

    family: str
    variables: tuple[Variable, ...]
    fixed: Mapping[str, float] = field(default_factory=dict)
    objective: str = "ride_quality_pct_g"
    constraints: tuple[Constraint, ...] = (DEFLECTION_LIMIT_60MM,)
    vehicle: Vehicle = field(default_factory=QuarterCar)
    gradient: GradientProfile = field(default_factory=GradientProfile)
    irregularity: VerticalIrregularity = field(default_factory=VerticalIrregularity)
    band_hz: tuple[float, float] | None = None
    routh_hurwitz: bool = True
    tilted_gain: float | None = None
    #: the scenario of a vehicle of another evaluation (the side view): its evaluator and metric keys are used
    #: (``gradient``, ``irregularity``, ``band_hz`` then unused)
    scenario: object = None

    def __post_init__(self) -> None:
        fitting = families_for(self.vehicle.kind)
        if self.family not in FAMILIES or not FAMILIES[self.family].fits_vehicle(self.vehicle):
            raise ParameterError("controller", self.family, "one of " + ", ".join(fitting)
                                 + f" (the families for a {self.vehicle.kind} vehicle)")
        evaluation = evaluation_of(self.vehicle)
        keys = METRIC_KEYS if self.scenario is None else evaluation.metric_keys
        # every declared metric (N_MV too: single points only, so not among the sweep columns)
        public = sorted((set(keys) | {m.key for m in evaluation.metrics}) - {"stable"})
        for name in [self.objective] + [c.metric for c in self.constraints]:
            if name not in public and name not in ("rh_slack", LOBES):
                raise ParameterError("metric", name, "one of " + ", ".join(public))

    @property
    def bounds(self) -> list[tuple[float, float]]:
        return [(v.low, v.high) for v in self.variables]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    def params(self, x: np.ndarray) -> dict[str, float]:
        """Controller parameters at design point x."""
        p = dict(self.fixed)
        for v, xi in zip(self.variables, np.asarray(x, float)):
            p[v.target] = float(v.scale * xi)
        if self.tilted_gain is not None:
            # fo-skyhook-2018 §6.1: k_t = k̄_t · ω_tig^(1/n), tuning the tilted integrator's gain crossover
            p["k_t"] = self.tilted_gain * p.pop("w_tig") ** (1.0 / p["n"])
        return p

    def controller(self, x: np.ndarray):
        return make_controller(self.family, self.params(x), vehicle=self.vehicle)

    def evaluate(self, x: np.ndarray) -> dict[str, float] | None:
        """Metrics at x, or ``None`` when the closed loop is unstable (infeasible). A pure function of x: a solver's
        repeated points (SLSQP's finite differences of objective and constraints) are served by its
        :class:`~railtune.design.multistart.EvaluationCache`."""
        p = self.params(np.asarray(x, float))
        try:
            ctrl = make_controller(self.family, p, vehicle=self.vehicle)
        except ParameterError:
            return None
        needed = frozenset({self.objective, *(c.metric for c in self._solver_constraints())} - {"rh_slack"})
        out = self.evaluator().evaluate(ctrl, needed)
        if out is None:
            return None
        if self._uses_routh_hurwitz():
            full = {**FAMILIES[self.family].parameters, **p}
            out["rh_slack"] = (routh_hurwitz_wfc_max(full["c_t"], self.vehicle.m, self.vehicle.k_s, full["zeta"])
                               - full["w_fc"])
        return out

    def evaluator(self) -> QuarterCarEvaluator:
        """The evaluator of this problem's vehicle and track (the one ``assess`` uses)."""
        if self.scenario is not None:
            return evaluator_for(self.vehicle, self.scenario)
        return QuarterCarEvaluator(self.vehicle, self.gradient, self.irregularity, self.band_hz)

    def assess(self, x: np.ndarray) -> dict:
        """All metrics at x (the ``assess --json`` dict), whatever the objective needs."""
        return self.evaluator().assess(self.controller(x)).as_dict()

    def _uses_routh_hurwitz(self) -> bool:
        """Eq. (4) applies to the integer self-zero skyhook when its cut-off is a design variable."""
        return (self.routh_hurwitz and self.family == "self-zero-skyhook"
                and isinstance(self.vehicle, QuarterCar) and "w_fc" in {v.target for v in self.variables})

    def _solver_constraints(self) -> tuple[Constraint, ...]:
        """Constraints as the local solver sees them: a max-deflection bound becomes a bound on each of the
        (up to three) lobes of |deflection| near the peak — smooth where the plain maximum has kinks."""
        out = []
        for c in self.constraints:
            if c.metric == "max_deflection_mm" and self.scenario is None:
                out.append(Constraint(LOBES, upper=c.upper, lower=c.lower, components=3))
            else:
                out.append(c)
        return tuple(out)

    def solve(self, n_starts: int = 10, seed: int = 0, method: str = "SLSQP", starts: np.ndarray | None = None,
              map_fn: Callable | None = None, tol: float = 1e-8) -> MultiStartResult:
        """Multi-start constrained solve (seeded uniform starts in the box).

        ``tol`` is SLSQP's ``ftol`` on the objective (ride quality ~1-3 %g: 1e-8 resolves it far below its
        printed digits).
        """
        cons = self._solver_constraints()
        if self._uses_routh_hurwitz():
            cons = cons + (Constraint("rh_slack", lower=1e-3),)
        return multistart_minimize(self.evaluate, self.objective, cons, self.bounds, starts=starts,
                                   n_starts=n_starts, seed=seed, method=method, names=self.names, map_fn=map_fn,
                                   tol=tol)
