"""The one evaluator of vertical vehicles (the quarter car, a user's): assess, design, sweeps, studies and
robustness ask it.

:class:`VerticalEvaluator` (``QuarterCarEvaluator``, its first name) holds the scenario (vehicle, gradient,
irregularity, ride-quality band) and gives

* :meth:`~QuarterCarEvaluator.assess` — one design point, :class:`~railtune.metrics.QuarterCarMetrics`
  (:func:`railtune.metrics.assess_quarter_car`: the closed loop by the vehicle, exact H2, exact time
  response, modal damping, ‖S‖∞; exact fractional families by :mod:`railtune.metrics.fractional_exact`);
* :meth:`~QuarterCarEvaluator.evaluate` — the metrics an optimiser asks for as a dict, ``None`` when the
  loop is unstable (infeasible), with the deflection lobes for smooth peak constraints;
* :meth:`~QuarterCarEvaluator.assess_points` — many design points at once, through the one batched dispatch
  of the sweep, the study files' sweeps and any grid: the family's batched builder
  (:mod:`railtune.metrics.batch_quarter_car`), the vectorised approximants of a fractional family
  (:mod:`railtune.metrics.batch_fractional`), the vectorised exact evaluation
  (:mod:`railtune.metrics.batch_fractional_exact`), else point by point. A ride-quality band is only
  evaluated point by point (the batched kernels give the exact H2 norm), and so is any vehicle other than the
  quarter car (the batched kernels are written for its two states).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from railtune.controllers.registry import family as family_of
from railtune.controllers.registry import make_controller
from railtune.errors import ParameterError, check_positive
from railtune.lti.shaping import shape_system
from railtune.lti.timeresp import held_input_response, modal_form
from railtune.metrics.batch_fractional import assess_fractional_batch
from railtune.metrics.batch_fractional_exact import FAMILIES as EXACT_FAMILIES
from railtune.metrics.batch_fractional_exact import assess_fractional_exact_batch
from railtune.metrics.batch_quarter_car import assess_quarter_car_batch, batch_family
from railtune.metrics.quarter_car import assess_quarter_car
from railtune.metrics.quarter_car_metrics import LOBES, METRIC_KEYS, VERTICAL_EXTRA_KEYS, closed_loop_is_stable
from railtune.metrics.scenario import VerticalScenario
from railtune.models.base import Vehicle
from railtune.models.quarter_car import QUARTER_CAR_DEFAULTS, QuarterCar
from railtune.track import GradientProfile, MeasuredTrack, VerticalIrregularity

__all__ = ["VerticalEvaluator", "QuarterCarEvaluator", "VEHICLE_PARAMETERS", "batched_method"]

#: Vehicle parameters a grid may vary (the quarter car's).
VEHICLE_PARAMETERS = tuple(QUARTER_CAR_DEFAULTS)


def batched_method(family: str, settings: Mapping[str, Any], band_hz: Any = None) -> str:
    """How :meth:`QuarterCarEvaluator.assess_points` evaluates ``family`` with ``settings``: ``"batched"``,
    ``"approximant-batched"``, ``"exact-batched"`` or ``"point-by-point"``."""
    if band_hz is not None:
        return "point-by-point"
    if batch_family(family) is not None:
        return "batched"
    if settings.get("approx", "exact") != "exact":
        return "approximant-batched"
    if family in EXACT_FAMILIES:
        return "exact-batched"
    return "point-by-point"


class VerticalEvaluator:
    """Everything of a vertical vehicle's design point but the controller (module docstring)."""

    def __init__(self, vehicle: Vehicle | None = None, gradient: GradientProfile | None = None,
                 irregularity: VerticalIrregularity | None = None, band_hz: tuple[float, float] | None = None) -> None:
        self.vehicle = vehicle or QuarterCar()
        self.gradient = gradient or GradientProfile()
        self.irregularity = irregularity or VerticalIrregularity()
        self.band_hz = band_hz

    @classmethod
    def from_scenario(cls, vehicle: Vehicle | None, scenario: VerticalScenario) -> VerticalEvaluator:
        return cls(vehicle, scenario.gradient_profile(), scenario.irregularity(), scenario.rq_band)

    # ------------------------------------------------------------------ one point
    def assess(self, controller: Any, only: frozenset[str] | None = None):
        """The metrics of one design point (``controller=None``: the passive vehicle)."""
        return assess_quarter_car(self.vehicle, controller, self.gradient, self.irregularity, self.band_hz, only=only)

    def evaluate(self, controller: Any, only: frozenset[str] | None = None) -> dict[str, Any] | None:
        """The metrics an optimiser needs (``only``), with the deflection lobes; ``None`` when unstable."""
        m = self.assess(controller, only)
        if not m.stable:
            return None
        # the metrics themselves, not as_dict's JSON view: an infinite gain margin stays inf (a goal meets it)
        out: dict[str, Any] = {k: float(getattr(m, k)) for k in (*METRIC_KEYS, *VERTICAL_EXTRA_KEYS)
                               if k != "stable" and getattr(m, k) is not None}
        if m.deflection_lobes_mm is not None:
            out[LOBES] = m.deflection_lobes_mm
        return out

    # ------------------------------------------------------------------ time domain
    def simulate(self, controller: Any, seed: int, duration_s: float, dt_s: float = 2e-3,
                 outputs: tuple[str, ...] = ("zm_ddot", "deflection"), track: MeasuredTrack | None = None
                 ) -> dict[str, Any]:
        """A seeded time-domain run on the stochastic track: white noise of level S₀ held over Δt = ``dt_s``
        (:meth:`VerticalIrregularity.white_sequence`; the track velocity itself for ``ar-n2``, else through the
        track's shaping filter, stepped with the loop), the closed loop (rational: an approximant for a fractional
        family) stepped exactly (modal ZOH). ``track``: a measured geometry instead (its velocity at the
        scenario's speed, held over Δt; ``seed`` unused). Returns ``t`` [s], each output's history and ``dt``."""
        if controller is not None and controller != "passive" and not getattr(controller, "is_rational", True):
            raise ParameterError("approx", "exact", "a rational approximant (oustaloup) for a time-domain run")
        duration_s = check_positive("duration_s", duration_s, "s")
        dt = check_positive("dt_s", dt_s, "s")
        loop = self.vehicle.close(None if controller == "passive" else controller)
        if not closed_loop_is_stable(loop):
            raise ParameterError("controller", controller, "a stable closed loop for a time-domain run")
        sys = loop.select(inputs="zr_dot", outputs=list(outputs))
        if track is None:                 # a coloured track: its shaping filter stepped with the loop
            sys = shape_system(sys, self.irregularity.velocity_shaping)
        mf = modal_form(sys)
        if mf is None:
            raise ParameterError("controller", controller, "a closed loop with a diagonalisable A (modal stepping)")
        n = int(np.ceil(duration_s / dt))
        u = (self.irregularity.white_sequence(seed, n, dt) if track is None
             else track.velocity_sequence(self.irregularity.speed, n, dt))
        y = held_input_response(mf, u[:, None], dt)
        return {"t": np.arange(n) * dt, **{o: y[:, k] for k, o in enumerate(outputs)}, "dt": dt}

    # ------------------------------------------------------------------ many points
    def assess_points(self, family: str, columns: Mapping[str, np.ndarray], fixed: Mapping[str, Any] | None = None,
                      only: frozenset[str] | None = None) -> dict[str, np.ndarray]:
        """The metrics (``METRIC_KEYS`` arrays, NaN where unstable or not applicable) of the points whose
        varying parameters are the equal-length ``columns`` (controller or vehicle parameters) and whose
        other controller parameters and settings are ``fixed``."""
        fixed = dict(fixed or {})
        n = len(next(iter(columns.values()))) if columns else 1
        names = tuple(p.name for p in self.vehicle.parameters())
        base = self.vehicle.values()
        veh = {k: np.asarray(columns.get(k, base[k]), float) * np.ones(n) for k in names if k in columns}
        ctrl = {k: np.asarray(v, float) for k, v in columns.items() if k not in names}
        words = family_of(family).settings
        settings = {k: fixed[k] for k in words if k in fixed}
        numeric = {k: v for k, v in fixed.items() if k not in words}
        method = batched_method(family, settings, self.band_hz) if isinstance(self.vehicle, QuarterCar) \
            else "point-by-point"
        if method != "point-by-point":
            veh = {k: np.asarray(columns.get(k, base[k]), float) * np.ones(n) for k in VEHICLE_PARAMETERS}
        params = {**{k: np.full(n, float(v)) for k, v in numeric.items()}, **ctrl}
        if method == "batched":
            return assess_quarter_car_batch(veh, family, params, self.gradient, self.irregularity)
        if method == "approximant-batched":
            return assess_fractional_batch(veh, family, params, settings, self.gradient, self.irregularity)
        if method == "exact-batched":
            res = assess_fractional_exact_batch(veh, family, params, self.gradient, self.irregularity, only=only,
                                                error_estimate=only is None)
            # an unbounded deflection is reported as not applicable (null), as assess --json does
            res["max_deflection_mm"] = np.where(np.isinf(res["max_deflection_mm"]), np.nan, res["max_deflection_mm"])
            return res
        out = {k: np.full(n, np.nan) for k in METRIC_KEYS if k != "stable"}
        out["stable"] = np.zeros(n, bool)
        fam = family_of(family)
        for i in range(n):
            vehicle = self.vehicle.replace(**{k: float(v[i]) for k, v in veh.items()}) if veh else self.vehicle
            point = VerticalEvaluator(vehicle, self.gradient, self.irregularity, self.band_hz)
            c = make_controller(fam.name, {**fixed, **{k: float(v[i]) for k, v in ctrl.items()}})
            m = point.assess(c, only).as_dict()
            for k in out:
                v = m[k]
                out[k][i] = (bool(v) if k == "stable" else (np.nan if v is None else v))
        return out


#: The first wave's name.
QuarterCarEvaluator = VerticalEvaluator
