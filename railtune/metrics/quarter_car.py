"""The four quarter-car design-point metrics of fo-skyhook-2018 Tables 2–3.

* ride quality [%g]: r.m.s. body acceleration for the A_r/n² track (single-sided spectrum), exact H2;
* max suspension deflection [mm]: max_t |z_r − z_m| for the gradient input, exact time response;
* min closed-loop damping [%]: smallest modal damping ratio of the closed loop;
* ‖S‖∞: peak of the sensitivity to plant variations S = 1/(1 + K G), G = s²/(m s² + k_s) (eq. (2));
  not defined for the passive vehicle.
"""

from __future__ import annotations

import numpy as np

from railtune.comfort import ride_quality
from railtune.comfort.en12299 import WINDOW_S, chi2_rms_percentile, n_mv
from railtune.comfort.weighting import weighting_filter
from railtune.errors import ParameterError
from railtune.lti import StateSpace, default_omega, min_damping, peak_abs_output, series
from railtune.lti.loop import RESPONSE_LOOP_KEYS
from railtune.lti.norms import window_mean_square_moments
from railtune.lti.peaks import response_peak, sensitivity_peak_of
from railtune.lti.shaping import shape_inputs
from railtune.metrics.fractional_exact import assess_exact
from railtune.metrics.quarter_car_metrics import (
    LOBES,
    METRIC_KEYS,
    UNSTABLE,
    QuarterCarMetrics,
    closed_loop_is_stable,
    vertical_loop_metrics,
)
from railtune.models import QuarterCar
from railtune.models.base import Vehicle, controller_response
from railtune.track import GradientProfile, VerticalIrregularity

__all__ = ["QuarterCarMetrics", "assess_quarter_car", "METRIC_KEYS", "LOBES", "UNSTABLE", "closed_loop_is_stable"]

def assess_quarter_car(vehicle: Vehicle, controller, gradient: GradientProfile | None = None,
                       irregularity: VerticalIrregularity | None = None,
                       band_hz: tuple[float, float] | None = None,
                       only: frozenset[str] | None = None) -> QuarterCarMetrics:
    """Evaluate one design point: closed loop → the four metrics (``controller=None`` is passive).

    ``vehicle``: the quarter car or any vertical vehicle (a :class:`~railtune.models.base.Vehicle` with the
    disturbance ``zr_dot`` and the outputs ``zm_ddot`` and ``deflection``); exact fractional evaluation is the
    quarter car's (its characteristic equation is written out), other vehicles take a rational approximant.

    ``only`` (a set of metric keys) skips the other metrics (left ``None``) — optimisers ask only for
    their objective and constraints.
    """
    gradient = gradient or GradientProfile()
    irregularity = irregularity or VerticalIrregularity()
    if isinstance(controller, str) and controller != "passive":
        raise ParameterError("controller", controller, "a controller object, None or 'passive' (build one with "
                             "railtune.controllers.registry.make_controller)")
    if controller is not None and controller != "passive" and not getattr(controller, "is_rational", True):
        if not isinstance(vehicle, QuarterCar):
            raise ParameterError("approx", "exact", f"a rational approximation on the {vehicle.kind} vehicle (exact "
                                 "fractional evaluation is written out for the quarter car)")
        if band_hz is not None:
            raise ParameterError("rq_band", band_hz, "no band in exact fractional mode (the quadrature is unbounded)")
        irregularity.require_white("exact fractional evaluation")
        return assess_exact(vehicle, controller, gradient, irregularity, only=only)[0]
    loop = vehicle.close(controller)
    if not closed_loop_is_stable(loop):
        return UNSTABLE
    # N_MV only when asked (railtune assess and designs ask; sweeps and the paper tables do not pay for it)
    want = only or frozenset(METRIC_KEYS)
    rq = defl = zeta = ms = nmv = None
    if "ride_quality_pct_g" in want:
        rq = float(ride_quality(loop, irregularity.velocity_psd_level, band_hz=band_hz,
                                shaping=irregularity.velocity_shaping).pct_g)
    lobes = None
    if "max_deflection_mm" in want or LOBES in want:
        t_knots, u_knots = gradient.velocity_knots()
        peak = peak_abs_output(loop.select(outputs="deflection"), t_knots, u_knots, 0)
        defl = peak.peak * 1e3
        lobes = tuple(v * 1e3 for v in peak.lobes)
    if "min_damping_pct" in want:
        zeta = 100.0 * min_damping(loop.poles())
    active = controller is not None and controller != "passive"
    loop_keys: dict[str, float] = {}
    if active and ("sensitivity_peak" in want or want & set(RESPONSE_LOOP_KEYS)):
        w = default_omega(loop.poles())
        if "sensitivity_peak" in want and isinstance(vehicle, QuarterCar):
            # |S| → 1 as ω → 0 and ω → ∞ (the loop K G rolls off at both ends for every skyhook family)
            ms = response_peak(vehicle.sensitivity(controller), w, limits=(1.0, 1.0))[0]
        elif "sensitivity_peak" in want:
            ms = _sensitivity_peak(vehicle, controller, w)
        loop_keys = vertical_loop_metrics(vehicle, controller, w, want)
    if "n_mv" in want:
        nmv = vertical_n_mv(loop, irregularity)
    return QuarterCarMetrics(rq, defl, zeta, ms, True, lobes, nmv, **loop_keys)


def vertical_n_mv(loop: StateSpace, irregularity: VerticalIrregularity, wb: str = "en12299_wb") -> float:
    """EN 12299 N_MV = 6 a_ZP95^Wb of the body vertical acceleration ``zm_ddot`` (no lateral or longitudinal
    motion in a vertical model), from its spectrum: the track's shaping filter, the loop and W_b in series, the
    5-s mean square's first two moments exact (:func:`railtune.lti.norms.window_mean_square_moments`) and its
    95th percentile by the χ² rule (:func:`railtune.comfort.en12299.chi2_rms_percentile`)."""
    sys = series(loop.select(inputs="zr_dot", outputs="zm_ddot"), weighting_filter(wb))
    A, B, C = shape_inputs(sys.A, sys.B, sys.C, irregularity.velocity_shaping)
    var, var_ms = window_mean_square_moments(A, B, C, WINDOW_S)
    half = irregularity.velocity_psd_level / 2.0          # one-sided level S₀ = two-sided intensity 2·(S₀/2)
    return n_mv(0.0, 0.0, chi2_rms_percentile(var * half, var_ms * half * half))


def _sensitivity_peak(vehicle: Vehicle, controller, w: np.ndarray) -> float:
    """‖S‖∞ of any vertical vehicle: S = 1/(1 + K G), G its loop plant actuator → measured signal (the limits
    ω → 0, ∞ taken six decades beyond the grid)."""
    G = vehicle.loop_plant(vehicle.measured_signal(controller))
    K = controller_response(controller, vehicle.legacy_sign_convention)
    return sensitivity_peak_of(lambda x: K(x) * G.response(x), w)[0]
