"""Evaluations by name: what a vehicle is assessed on (scenario), which numbers come out (metric keys, units)
and which evaluator computes them.

A vehicle names its evaluation (:attr:`railtune.models.base.Vehicle.evaluation`):

* ``"vertical"`` — :class:`~railtune.metrics.scenario.VerticalScenario` (gradient, A_r/n² track, speed,
  ride-quality band) and :class:`~railtune.metrics.quarter_car_evaluator.VerticalEvaluator`: ride quality,
  max deflection, min damping, ‖S‖∞ (:data:`railtune.metrics.METRIC_KEYS`);
* ``"tilt"`` — :class:`~railtune.metrics.scenario.TiltScenario` (curve, lateral irregularity, metric
  settings) and :class:`~railtune.metrics.tilt_evaluator.TiltEvaluator`: the Table 5–6 metrics
  (:data:`railtune.metrics.TILT_METRIC_KEYS`).

A new kind of evaluation (its own physics and metrics) is one module and one :func:`register_evaluation`.
Every metric's unit and meaning is here too (:data:`METRICS`): the docs, the CLI help and the design goals
read them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from railtune.metrics.quarter_car_evaluator import VerticalEvaluator
from railtune.metrics.quarter_car_metrics import METRIC_KEYS
from railtune.metrics.scenario import TiltScenario, VerticalScenario
from railtune.metrics.side_view import (
    SIDE_VIEW_EXTRA_KEYS,
    SIDE_VIEW_METRIC_KEYS,
    SideViewEvaluator,
    SideViewScenario,
)
from railtune.metrics.tilt_evaluator import TILT_METRIC_KEYS, TiltEvaluator
from railtune.registry import Registry

__all__ = ["Evaluation", "Metric", "EVALUATIONS", "METRICS", "COMFORT_KEYS", "register_evaluation", "evaluation_of",
           "evaluator_for"]


@dataclass(frozen=True)
class Metric:
    """A metric's key, unit and meaning; ``better`` is ``"lower"`` or ``"higher"``."""

    key: str
    unit: str
    doc: str
    better: str = "lower"
    #: the smallest value the metric can take (``None``: any real, e.g. a margin in dB); a design goal's bound
    #: below it is a mistake the goal check names
    low: float | None = 0.0


@dataclass(frozen=True)
class Evaluation:
    """How vehicles of an evaluation kind are assessed (module docstring)."""

    name: str
    scenario: type
    make: Callable[[Any, Any], Any]
    metric_keys: tuple[str, ...]
    metrics: tuple[Metric, ...]
    description: str = ""


def _vertical(vehicle: Any, scenario: VerticalScenario) -> VerticalEvaluator:
    return VerticalEvaluator.from_scenario(vehicle, scenario)


def _tilt(vehicle: Any, scenario: TiltScenario) -> TiltEvaluator:
    from railtune.metrics.tilt_evaluator import evaluator

    return evaluator(vehicle, scenario.curve(vehicle.g), scenario.irregularity(), scenario.weighting, "auto",
                     scenario.dt, scenario.compensation, scenario.pct_transition)


#: EN 12299 comfort metrics: computed for single points when asked (``only``), never by default.
COMFORT_KEYS = frozenset({"n_mv", "n_mv_front", "n_mv_rear"})

METRICS: dict[str, tuple[Metric, ...]] = {
    "vertical": (
        Metric("ride_quality_pct_g", "%g", "r.m.s. body acceleration on the A_r/n^2 track (exact H2)"),
        Metric("max_deflection_mm", "mm", "largest suspension deflection on the gradient (exact response)"),
        Metric("min_damping_pct", "%", "smallest modal damping ratio of the closed loop", "higher"),
        Metric("sensitivity_peak", "-", "‖S‖∞ of the loop S = 1/(1 + K G)"),
        Metric("n_mv", "-", "EN 12299 mean comfort N_MV of the body vertical acceleration (W_b, Gaussian χ² P95; "
               "single points and designs, not sweeps)"),
        Metric("gain_margin_db", "dB", "gain margin of L = K G broken at the actuator (single points, designs)",
               "higher", None),
        Metric("phase_margin_deg", "deg", "|phase margin| of L = K G: the smallest lag or lead to instability",
               "higher"),
        Metric("disk_margin_alpha", "-", "balanced disk margin α = 1/‖S − 1/2‖∞ of L = K G", "higher"),
        Metric("complementary_sensitivity_peak", "-", "‖T‖∞, T = K G/(1 + K G)"),
        Metric("control_sensitivity_peak", "kN/unit", "‖K S‖∞: actuator force per unit noise on the measured signal "
               "[kN s/m for a velocity, kN s²/m for an acceleration]"),
    ),
    "side-view": (
        Metric("ride_quality_pct_g", "%g", "r.m.s. floor acceleration at the body centre (delays exact)"),
        Metric("ride_quality_front_pct_g", "%g", "r.m.s. floor acceleration above the front bogie"),
        Metric("ride_quality_rear_pct_g", "%g", "r.m.s. floor acceleration above the rear bogie"),
        Metric("max_deflection_front_mm", "mm", "largest front secondary deflection on the gradient entry"),
        Metric("max_deflection_rear_mm", "mm", "largest rear secondary deflection on the gradient entry"),
        Metric("min_damping_pct", "%", "smallest modal damping ratio of the closed loop", "higher"),
        Metric("sensitivity_peak", "-", "larger ‖S‖∞ of the two loops, each broken at its actuator"),
        Metric("actuator_force_rms_kn", "kN", "larger r.m.s. actuator force of the two bogies"),
        Metric("max_deflection_mm", "mm", "larger of the two max deflections"),
        Metric("ride_quality_bending_pct_g", "%g", "r.m.s. of the bending part φ(0) q̈ of the centre acceleration"),
        Metric("sensitivity_peak_front", "-", "‖S‖∞ of the front loop (rear closed)"),
        Metric("sensitivity_peak_rear", "-", "‖S‖∞ of the rear loop (front closed)"),
        Metric("gain_margin_db", "dB", "smaller gain margin of the two loops", "higher", None),
        Metric("phase_margin_deg", "deg", "smaller phase margin of the two loops", "higher", None),
        Metric("disk_margin_alpha", "-", "smaller disk margin alpha of the two loops", "higher"),
        Metric("disk_margin_multiloop_alpha", "-", "multiloop disk margin alpha, both loops broken at once (rational "
               "controllers)", "higher"),
        Metric("complementary_sensitivity_peak", "-", "larger ‖T‖∞ of the two loops, each broken at its actuator"),
        Metric("control_sensitivity_peak", "kN/unit", "‖K S‖∞ = sup σ̄ from noise on the measurements to the actuator "
               "forces, both loops closed [kN per unit measured signal]"),
        Metric("actuator_force_rms_front_kn", "kN", "r.m.s. front actuator force"),
        Metric("actuator_force_rms_rear_kn", "kN", "r.m.s. rear actuator force"),
        Metric("ride_quality_abs_error_pct_g", "%g", "quadrature error estimate of ride quality (0: exact form)"),
        Metric("max_deflection_abs_error_mm", "mm", "exact fractional loops: the approximant sequence's difference"),
        Metric("n_mv", "-", "EN 12299 N_MV (W_b, χ² P95) of the floor at the body centre (single points, designs)"),
        Metric("n_mv_front", "-", "EN 12299 N_MV of the floor above the front bogie"),
        Metric("n_mv_rear", "-", "EN 12299 N_MV of the floor above the rear bogie"),
    ),
    "tilt": (
        Metric("gain_margin_db", "dB", "gain margin of L = K G (loop plant)", "higher", None),
        Metric("phase_margin_deg", "deg", "phase margin of L = K G", "higher", None),
        Metric("bandwidth_rad_s", "rad/s", "omega_B: |S| first reaches 1/sqrt 2", "higher"),
        Metric("sensitivity_peak", "-", "‖S‖∞"),
        Metric("robust_stability_peak", "-", "‖W_δ T‖∞ (≤ 1: robustly stable, eq. (15))"),
        Metric("peak_lateral_accel_pct_g", "%g", "largest passenger lateral acceleration on the curve"),
        Metric("rms_lateral_deviation_pct_g", "%g", "r.m.s. of the passenger acceleration minus the ideal"),
        Metric("peak_roll_rate_rad_s", "rad/s", "largest absolute body roll rate (roll gyro)"),
        Metric("rms_roll_deviation_rad_s", "rad/s", "r.m.s. of the roll rate minus the ideal"),
        Metric("peak_jerk_pct_g_s", "%g/s", "P_CT jerk (EN 12299)"),
        Metric("pct_standing", "%", "P_CT standing passengers (EN 12299)"),
        Metric("pct_seated", "%", "P_CT seated passengers (EN 12299)"),
        Metric("ride_quality_pct_g", "%g", "weighted r.m.s. passenger acceleration on the lateral irregularity"),
        Metric("ride_quality_degradation_pct", "%", "ride quality against the non-tilting vehicle"),
        Metric("itae", "rad s^2", "integral of t |e| over the run, e = -y_ecd (eq. (11))"),
        Metric("iae", "rad s", "integral of |e| over the run (eq. (12))"),
        Metric("n_mv", "-", "EN 12299 N_MV of the passenger lateral acceleration (W_d, χ² P95; the stochastic part)"),
        Metric("disk_margin_alpha", "-", "balanced disk margin α = 1/‖S − 1/2‖∞ of L = K G", "higher"),
        Metric("complementary_sensitivity_peak", "-", "‖T‖∞, T = K G/(1 + K G)"),
        Metric("control_sensitivity_peak", "-", "‖K S‖∞: tilt command δ_ti per unit y_ecd disturbance"),
    ),
}


def _side_view(vehicle: Any, scenario: Any) -> Any:
    return SideViewEvaluator(vehicle, scenario)


def _builtin_evaluations() -> None:
    register_evaluation(Evaluation("vertical", VerticalScenario, _vertical, METRIC_KEYS, METRICS["vertical"],
                                   "vertical secondary suspension: fo-skyhook-2018 Tables 2-3"))
    register_evaluation(Evaluation("tilt", TiltScenario, _tilt, TILT_METRIC_KEYS, METRICS["tilt"],
                                   "tilt end view: tilt-pid-2017 Tables 5-6"))
    register_evaluation(Evaluation("side-view", SideViewScenario, _side_view,
                                   (*SIDE_VIEW_METRIC_KEYS, *SIDE_VIEW_EXTRA_KEYS), METRICS["side-view"],
                                   "side view: body bounce, pitch, bending on two bogies, wheelbase delays exact"))


#: Evaluations by name.
EVALUATIONS: Registry[Evaluation] = Registry("evaluation", _builtin_evaluations)


def register_evaluation(ev: Evaluation, replace: bool = False) -> Evaluation:
    return EVALUATIONS.register(ev.name, ev, replace=replace)


def evaluation_of(vehicle: Any) -> Evaluation:
    """The evaluation of a vehicle (instance or class)."""
    return EVALUATIONS.get(getattr(vehicle, "evaluation", "vertical"))


def evaluator_for(vehicle: Any, scenario: Any = None) -> Any:
    """The evaluator of ``vehicle`` on ``scenario`` (default: the evaluation's default scenario)."""
    ev = evaluation_of(vehicle)
    return ev.make(vehicle, ev.scenario() if scenario is None else scenario)
