"""Tilt design-point metrics of tilt-pid-2017 Tables 5–6 on the full end-view model.

The loop (paper §3, Figure 3, eq. (6)): the controller K(s) acts on the error e = 0 − y_ecd with ordinary
negative feedback, δ_ti = K(s)(−y_ecd). Sign check: the design plant has G(0) = +0.84 (tilting the body
inwards, δ_ti > 0, raises y_ecd = −λ1 ÿ_vm/g + λ2 θ_2sr); entering a curve ÿ_vm > 0 so y_ecd < 0 and
δ_ti = −K y_ecd > 0 tilts the body inwards, reducing the passenger acceleration (tested).

Every number comes from the one tilt evaluator, :class:`railtune.metrics.tilt_evaluator.TiltEvaluator`
(the design objectives are the same numbers). Deterministic metrics (curve of
:class:`railtune.track.CurveProfile`, exact response on a uniform grid):

* ``peak_lateral_accel_pct_g``: max |ÿ_vm| (eq. (8)) over the run [%g], refined by parabolic interpolation
  through the largest sample (not across the input's kinks);
* ``rms_lateral_deviation_pct_g``: r.m.s. over the run of ÿ_vm − ÿ_ideal, with the ideal 60 % response
  ÿ_ideal = (1 − c) a_cd(t), c = 0.6, a_cd = v²/R − g θ0 (the residual 40 % of the cant-deficiency
  acceleration *profile*, ramps included; 9.53 %g on the steady curve at 58 m/s) [%g];
* ``peak_roll_rate_rad_s``: max |θ̇0 + θ̇_v| (roll gyro, absolute body roll rate) [rad/s];
* ``rms_roll_deviation_rad_s``: r.m.s. of the roll gyro minus the ideal θ̇0 + c ȧ_cd/g [rad/s];
* ``peak_jerk_pct_g_s``, ``pct_standing``, ``pct_seated``: EN 12299 P_CT (:mod:`railtune.comfort.pct`)
  on the entry transition (``pct_transition="exit"`` or ``"worst"`` to change);
* ``itae``, ``iae`` of e = −y_ecd over the run (eqs. (11), (12); in ``details`` of :func:`assess_tilt`).

Stochastic ride quality: r.m.s. of the weighted passenger acceleration for the lateral irregularity
entering through y0 (and the bogie kinematics filter (A7)), computed exactly from the spectrum,
σ² = ∫_band S_y0(f) |W(j2πf) H(j2πf)|² df, by composite Gauss–Legendre quadrature in ln f
(:func:`spectral_ride_quality`, error estimate from a halved-panel rerun). Default weighting: Sperling
B_y at the body c.o.g. (``comfort-and-track.md``: the convention the paper describes and the best fit to
its table). ``ride_quality_degradation_pct`` = 100 (RQ_tilting / RQ_non-tilting − 1), the non-tilting
vehicle at the same speed with the same weighting and band (paper §4, Table 5; bound 7.5 %).

The paper's stochastic cells came from one 1200 m time realisation (``comfort-and-track.md``): the exact
spectral values are 1.5–2× its degradations but rank the controllers alike.
:func:`ride_quality_realisations` gives the single-run statistics (mean ± s.d. over seeds).

Loop metrics (Table 6): :func:`railtune.lti.loop.loop_metrics` on the design plant eq. (6) for the
nominal vehicle (any speed: v does not enter δ_ti → y_ecd), otherwise on the vehicle's own δ_ti → y_ecd
channel (:meth:`railtune.models.tilt.TiltEndView.loop_plant`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from railtune.comfort.ride_quality import G
from railtune.errors import ParameterError, check_in_range, check_positive
from railtune.lti import StateSpace, modal_form
from railtune.lti.pwl_uniform import uniform_pwl_response
from railtune.metrics.tilt_comfort import (
    RealisationRideQuality,
    nontilting_ride_quality,
    ride_quality_realisations,
    spectral_ride_quality,
)
from railtune.metrics.tilt_evaluator import (
    TILT_METRIC_KEYS,
    TRACK_INPUTS,
    TiltEvaluator,
    TiltMetrics,
    aligned_step,
    evaluator,
)
from railtune.models.tilt import TiltEndView
from railtune.track.curve import CurveProfile
from railtune.track.lateral import LateralIrregularity

__all__ = ["TILT_METRIC_KEYS", "TiltMetrics", "assess_tilt", "tilt_closed_loop", "uniform_pwl_response",
           "spectral_ride_quality", "CurveResponse", "curve_response", "RealisationRideQuality",
           "ride_quality_realisations", "nontilting_ride_quality", "TiltEvaluator", "TRACK_INPUTS"]


def tilt_closed_loop(controller: Any, vehicle: TiltEndView | None = None) -> StateSpace:
    """Closed loop δ_ti = K(s)(−y_ecd) around the full end-view model (:meth:`TiltEndView.close`).

    Inputs: the track inputs ``inv_R, inv_R_dot, theta0, theta0_dot, theta0_ddot, y0, y0_dot`` (eq. (4));
    outputs: every model output (eqs. (7)–(9)) plus ``delta_ti``. ``controller=None`` gives the non-tilting
    vehicle (δ_ti ≡ 0) with the same inputs and outputs.
    """
    vehicle = TiltEndView() if vehicle is None else vehicle
    if not isinstance(vehicle, TiltEndView):
        raise ParameterError("vehicle", type(vehicle).__name__, "a TiltEndView")
    return vehicle.close(controller)


@dataclass(frozen=True)
class CurveResponse:
    """Closed-loop curving signals on the uniform grid ``t`` [s] (exact at every sample)."""

    t: np.ndarray
    accel: np.ndarray            # passenger lateral acceleration ÿ_vm [m/s²]
    roll_rate: np.ndarray        # absolute body roll rate (roll gyro) [rad/s]
    ideal_accel: np.ndarray      # (1 − c) a_cd(t) [m/s²]
    ideal_roll_rate: np.ndarray  # θ̇0 + c ȧ_cd/g [rad/s]
    delta_ti: np.ndarray         # tilt command [rad]
    run_end_index: int           # last sample of the run [0, L/v]
    method: str


def curve_response(loop: StateSpace, curve: CurveProfile, dt: float = 0.005, compensation: float = 0.6,
                   g: float = G) -> CurveResponse:
    """Curving response of a stable closed loop from :func:`tilt_closed_loop` over the run [0, L/v].

    The grid is the tilt evaluator's (:func:`railtune.metrics.tilt_evaluator.aligned_step`: corners on
    samples when they are sharp, else L/v in ceil(L/(v dt)) equal steps), extended past the run end when a
    P_CT window (1.6 s after the exit transition) needs it. Modal superposition when the closed loop is safely
    diagonalisable, otherwise exact FOH stepping (:func:`railtune.lti.pwl_response`).
    """
    dt = check_positive("dt", dt, "s")
    c = check_in_range("compensation", compensation, 0.0, 1.0)
    h, _ = aligned_step(curve, dt)                 # the grid of the tilt evaluator
    n_run = int(round(curve.duration / h))
    t_need = max(curve.duration, curve.exit_end + 1.6, curve.entry_end + 1.6)
    n = int(np.ceil(t_need / h - 1e-9)) + 1
    t = np.arange(n) * h
    tk, uk = curve.input_knots(loop.inputs)
    rows = [loop.output_index(o) for o in ("accel_passenger", "roll_gyro", "delta_ti")]
    mf = modal_form(loop)
    if mf is not None:
        y = uniform_pwl_response(mf, tk, uk, h, n, rows)
        method = "modal"
    else:
        from railtune.lti import pwl_response

        y = pwl_response(loop, tk, uk, t)[0][:, rows]
        method = "foh"
    # ideal responses from the same knots (rates identical to the model inputs)
    names = list(loop.inputs)
    th0d = np.interp(t, tk, uk[:, names.index("theta0_dot")])
    irdd = np.interp(t, tk, uk[:, names.index("inv_R_dot")])
    acd = curve.cant_deficiency(t)
    ideal_roll = th0d + c * (curve.speed ** 2 * irdd - g * th0d) / g
    return CurveResponse(t, y[:, 0], y[:, 1], (1.0 - c) * acd, ideal_roll, y[:, 2], n_run, method)




def assess_tilt(controller: Any, vehicle: TiltEndView | None = None, curve: CurveProfile | None = None,
                irregularity: LateralIrregularity | None = None, weighting: str | StateSpace = "sperling", *,
                compensation: float = 0.6, dt: float = 0.005, pct_transition: str = "entry",
                pct_prefilter: str | StateSpace | None = None, loop_plant: Any = "auto",
                transition: str | None = None) -> TiltMetrics:
    """Evaluate one tilt design point (module docstring): Table 5 and Table 6 metrics.

    ``controller``: a PID, a SISO StateSpace or any object with ``state_space()`` (K from e = −y_ecd to
    δ_ti). ``vehicle`` defaults to :class:`TiltEndView` (58 m/s); ``curve`` and ``irregularity`` default to
    the paper's at the vehicle speed (must match it). ``weighting`` applies to the passenger acceleration
    for ride quality. ``pct_transition`` (``"entry"``, ``"exit"``, ``"worst"``; ``transition`` is its old
    name) selects the transition for the jerk and P_CT (worst = larger standing P_CT). ``pct_prefilter`` is
    passed to :func:`railtune.comfort.pct.pct_peaks`. ``loop_plant``: ``"design"`` (eq. (6)), ``"model"``
    (the vehicle's δ_ti → y_ecd), ``"auto"`` (eq. (6) for the nominal vehicle, else the model) or any SISO
    plant. An unstable closed loop returns ``stable=False`` with every metric ``None``.

    What does not depend on the controller is prepared once per scenario and reused
    (:func:`railtune.metrics.tilt_evaluator.evaluator`).
    """
    if transition is not None:
        pct_transition = transition
    if isinstance(controller, str):
        raise ParameterError("controller", controller, "a SISO StateSpace or an object with .state_space()")
    ev = evaluator(vehicle, curve, irregularity, weighting, loop_plant, dt, compensation, pct_transition,
                   pct_prefilter)
    return ev.assess(controller)
