"""The tilt design point's metrics as one record: the public JSON keys of ``railtune assess tilt`` (a contract)
and :class:`TiltMetrics`, what :meth:`railtune.metrics.tilt_evaluator.TiltEvaluator.assess` returns."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

__all__ = ["TILT_METRIC_KEYS", "TILT_EXTRA_KEYS", "TiltMetrics", "unstable_metrics"]

#: Public JSON keys of the tilt design-point metrics (a contract).
TILT_METRIC_KEYS = (
    "gain_margin_db", "phase_margin_deg", "bandwidth_rad_s", "sensitivity_peak", "robust_stability_peak",
    "peak_lateral_accel_pct_g", "rms_lateral_deviation_pct_g", "peak_roll_rate_rad_s",
    "rms_roll_deviation_rad_s", "peak_jerk_pct_g_s", "pct_standing", "pct_seated", "ride_quality_pct_g",
    "ride_quality_degradation_pct", "itae", "iae", "stable",
)
#: Further keys of ``railtune assess tilt --json`` (issue 14), after the contract's.
TILT_EXTRA_KEYS = ("n_mv", "disk_margin_alpha", "complementary_sensitivity_peak", "control_sensitivity_peak")

@dataclass(frozen=True)
class TiltMetrics:
    """One tilt design point; ``None`` where a metric does not apply or the closed loop is unstable.

    ``details`` (not part of the JSON contract) records how the values were obtained: non-tilting ride
    quality, quadrature error, band, weighting, time step, peak times, P_CT inputs.
    """

    gain_margin_db: float | None
    phase_margin_deg: float | None
    bandwidth_rad_s: float | None
    sensitivity_peak: float | None
    robust_stability_peak: float | None
    peak_lateral_accel_pct_g: float | None
    rms_lateral_deviation_pct_g: float | None
    peak_roll_rate_rad_s: float | None
    rms_roll_deviation_rad_s: float | None
    peak_jerk_pct_g_s: float | None
    pct_standing: float | None
    pct_seated: float | None
    ride_quality_pct_g: float | None
    ride_quality_degradation_pct: float | None
    stable: bool
    #: ∫ t|e| dt [rad s²] and ∫ |e| dt [rad s] of e = −y_ecd over the run (eqs. (11), (12))
    itae: float | None = None
    iae: float | None = None
    details: dict[str, Any] = field(default_factory=dict, compare=False)
    #: EN 12299 N_MV of the passenger lateral acceleration (W_d, Gaussian χ² P95; the stochastic part)
    n_mv: float | None = None
    #: balanced disk margin α, ‖T‖∞ and ‖K S‖∞ of the loop (issue 15's goal library)
    disk_margin_alpha: float | None = None
    complementary_sensitivity_peak: float | None = None
    control_sensitivity_peak: float | None = None

    def as_dict(self) -> dict[str, float | bool | None]:
        """:data:`TILT_METRIC_KEYS` then :data:`TILT_EXTRA_KEYS`; non-finite numbers become ``None``."""
        return {k: (None if isinstance(v := getattr(self, k), float) and not math.isfinite(v) else v)
                for k in (*TILT_METRIC_KEYS, *TILT_EXTRA_KEYS)}


def unstable_metrics(details: dict[str, Any]) -> TiltMetrics:
    return TiltMetrics(**{k: None for k in TILT_METRIC_KEYS if k != "stable"}, stable=False, details=details)


