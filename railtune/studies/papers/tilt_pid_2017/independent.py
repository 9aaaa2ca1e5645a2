"""An independent check of the CF designs' constraints: python-control and SciPy only, no railtune evaluator.

The design and ``assess`` share one evaluator (issue 12), so checking a design with ``assess`` would check the
evaluator against itself. Here every constraint metric is recomputed by another route:

* loop metrics (gain/phase margins, ‖S‖∞, ‖W_δ T‖∞, closed-loop stability) on eq. (6) built by
  ``control.zpk`` and W_δ of eq. (15) by ``control.tf`` from the printed polynomials:
  :func:`railtune.interop.control_loop_metrics`;
* ride-quality degradation: the tilting closed loop assembled by ``control.interconnect`` (u = −K y_ecd) from
  the end-view model, |W H|² weighted by the track spectrum and integrated by Simpson's rule on a dense
  log-frequency grid (``scipy.integrate.simpson``), against the non-tilting path the same way.

Only the inputs are shared with the evaluator: the vehicle's equations of motion, the track spectrum and
the comfort weighting filter (the model, not the method).
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

from railtune.comfort.ride_quality import to_pct_g
from railtune.comfort.weighting import weighting_filter
from railtune.interop import control_loop_metrics, to_control
from railtune.metrics.tilt_comfort import consistent_inputs
from railtune.models.tilt import W_DELTA_EQ15, TiltEndView, tilt_design_plant_zpk

__all__ = ["independent_constraint_metrics", "RQ_GRID_POINTS"]

#: Simpson nodes over the ride-quality band (log-spaced): doubling them changes RQ by < 1e-9 relative
#: (measured on CF1–CF8), far below the check's 1e-4 allowance.
RQ_GRID_POINTS = 2001


def _ride_quality_pct_g(path: Any, vehicle: TiltEndView, weighting: str) -> float:
    """RQ [%g] of the SISO python-control ``path`` y0 → accel_passenger (weighted, over the track band)."""
    import control
    from scipy.integrate import simpson

    _, irregularity = consistent_inputs(vehicle, None, None)
    lo, hi = irregularity.band_hz
    f = np.logspace(math.log10(lo), math.log10(hi), RQ_GRID_POINTS)
    w = 2.0 * np.pi * f
    W = to_control(weighting_filter(weighting))
    H = np.asarray(control.frequency_response(control.series(path, W), w).complex).ravel()
    integrand = f * irregularity.displacement_psd(f) * np.abs(H) ** 2          # d(ln f) = df / f
    return to_pct_g(math.sqrt(float(simpson(integrand, x=np.log(f)))))


def independent_constraint_metrics(controller: Any, vehicle: TiltEndView | None = None,
                                   weighting: str = "sperling") -> dict[str, float | bool]:
    """Constraint metrics of the Table 3 design problems for ``controller`` (module docstring)."""
    import control

    vehicle = TiltEndView() if vehicle is None else vehicle
    z, p, k = tilt_design_plant_zpk()
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        # python-control's margins expand the loop into polynomials (overflow warnings at high frequency)
        warnings.simplefilter("ignore", RuntimeWarning)
        out = control_loop_metrics(controller, control.zpk(z, p, k), control.tf(*W_DELTA_EQ15))
        P = vehicle.state_space(tilting=True).select(inputs=["y0", "delta_ti"],
                                                      outputs=["y_ecd", "accel_passenger"]).to_control()
        K = to_control(controller)
        negK = control.ss(K.A, K.B, -K.C, -K.D, inputs=["y_ecd"], outputs=["delta_ti"])     # u = −K y_ecd
        closed = control.interconnect([control.ss(P, name="P"), control.ss(negK, name="K")],
                                      inplist=["y0"], outlist=["accel_passenger"])
        passive = vehicle.state_space(tilting=False).select(inputs="y0", outputs="accel_passenger").to_control()
        rq_t = _ride_quality_pct_g(closed, vehicle, weighting)
        rq_n = _ride_quality_pct_g(passive, vehicle, weighting)
    out["ride_quality_pct_g"] = rq_t
    out["ride_quality_degradation_pct"] = 100.0 * (rq_t / rq_n - 1.0)
    return out
