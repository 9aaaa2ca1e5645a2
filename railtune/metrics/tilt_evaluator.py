"""The one evaluator of the tilt vehicle: every tilt metric, for assessment, design, sweeps and robustness.

:class:`TiltEvaluator` holds everything of a tilt design point that does not depend on the controller —
the end-view model matrices, the curve's time grid, knots, ideal signals and P_CT windows, the
ride-quality quadrature nodes with the open-loop responses there and the non-tilting reference, the loop
plant and W_δ — and gives, for any controller K (u = δ_ti = −K y_ecd, :mod:`railtune.models.base`):

* :meth:`TiltEvaluator.evaluate` — the metrics of the groups asked for (``None`` when a closed loop is
  unstable: an infeasible candidate for an optimiser), the design objective;
* :meth:`TiltEvaluator.assess` — every metric as :class:`railtune.metrics.tilt.TiltMetrics` (``assess``,
  the JSON of ``railtune assess tilt``) — the same computation, so a design objective is what ``assess`` reports.

Command-driven schemes (tilt with precedence) and the non-tilting vehicle (``controller=None``) are evaluated by
:mod:`railtune.metrics.tilt_precedence` on the same grid and nodes: the same groups, the local loop for the loop's.

Groups and metrics (definitions in :mod:`railtune.metrics.tilt`):

* ``curve`` — the closed loop around the full model, excited by the curve's piecewise-linear inputs and
  sampled *exactly* on a uniform grid: ``peak_lateral_accel_pct_g``, ``rms_lateral_deviation_pct_g``,
  ``peak_roll_rate_rad_s``, ``rms_roll_deviation_rad_s``, ``peak_jerk_pct_g_s``, ``pct_standing``,
  ``pct_seated`` (EN 12299 P_CT on ``pct_transition``) and ``itae`` = ∫ t|e| dt [rad s²], ``iae`` = ∫ |e| dt
  [rad s] of e = −y_ecd over the run (eqs. (11), (12));
* ``rq`` — ``ride_quality_pct_g``, ``ride_quality_degradation_pct`` (exact spectral quadrature);
* ``margins`` (``gain_margin`` absolute, ``gain_margin_db``, ``phase_margin_deg``), ``ms``
  (``sensitivity_peak``), ``rs`` (``robust_stability_peak``, ‖W_δ T‖∞), ``bw`` (``bandwidth_rad_s``) — on the
  loop plant (:meth:`railtune.models.tilt.TiltEndView.loop_plant`) by :func:`railtune.lti.loop.loop_metrics`.

The time grid: when the corners are sharp and the track lengths have a common divisor, the largest step
≤ ``dt`` that puts every transition start and end on a sample (:func:`CurveProfile.aligned_step`); the response is then
one unit-ramp response superposed at four index shifts, and the rates' left limits at the corners (the
cant rate jumps there) enter the roll-rate peaks. Otherwise the run divided into ceil(L/(v dt)) equal steps
and the modal superposition of :func:`railtune.lti.pwl_uniform.uniform_pwl_response` on the curve's knots
(exact FOH stepping when the modes are ill-conditioned).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from railtune.comfort.pct import PctPeaks, PctWindows, _prefilter
from railtune.comfort.ride_quality import G, to_pct_g
from railtune.comfort.weighting import weighting_filter
from railtune.errors import ParameterError, check_choice
from railtune.lti import StateSpace, default_omega, pwl_response, timeresp
from railtune.lti.loop import LOOP_MEMO, loop_metrics
from railtune.lti.plant import as_siso_plant, plant_key
from railtune.lti.powers import powers
from railtune.lti.pwl_uniform import itae_iae, refined_peak, uniform_pwl_response
from railtune.lti.timeresp import ModalForm
from railtune.metrics.scenario import TiltScenario
from railtune.metrics.tilt_comfort import (
    RQ_RTOL,
    LateralNmv,
    _gl_panels,
    consistent_inputs,
    nontilting_ride_quality,
    refined_ride_quality,
)
from railtune.metrics.tilt_metrics import TILT_EXTRA_KEYS, TILT_METRIC_KEYS, TiltMetrics, unstable_metrics
from railtune.metrics.tilt_precedence import PrecedenceLoop, is_command_driven, precedence_metrics
from railtune.models.base import controller_realisation, controller_response
from railtune.models.tilt import TILT_OUTPUTS, TRACK_INPUTS, TiltEndView, w_delta_zpk
from railtune.params import parameters_of
from railtune.track.curve import CurveProfile
from railtune.track.lateral import LateralIrregularity

__all__ = ["TiltEvaluator", "TiltMetrics", "TILT_METRIC_KEYS", "GROUPS", "DESIGN_METRICS", "TRACK_INPUTS", "itae_iae",
           "aligned_step", "evaluator", "consistent_inputs"]


def aligned_step(curve: CurveProfile, dt: float) -> tuple[float, bool]:
    """The evaluator's time grid on ``curve`` (:meth:`railtune.track.CurveProfile.aligned_step`)."""
    return curve.aligned_step(dt)

#: Metric groups of one evaluation and the metrics each provides.
GROUPS: dict[str, tuple[str, ...]] = {
    "curve": ("itae", "iae", "pct_standing", "pct_seated", "peak_lateral_accel_pct_g", "rms_lateral_deviation_pct_g",
              "peak_jerk_pct_g_s", "peak_roll_rate_rad_s", "rms_roll_deviation_rad_s"),
    "rq": ("ride_quality_pct_g", "ride_quality_degradation_pct"),
    "margins": ("gain_margin", "gain_margin_db", "phase_margin_deg"),
    "ms": ("sensitivity_peak",),
    "rs": ("robust_stability_peak",),
    "bw": ("bandwidth_rad_s",),
    "comfort": ("n_mv",),
    "disk": ("disk_margin_alpha",),
    "ts": ("complementary_sensitivity_peak",),
    "ks": ("control_sensitivity_peak",),
}
#: Every metric an evaluation gives (objective or constraint names of a tilt design).
DESIGN_METRICS: tuple[str, ...] = tuple(m for ms in GROUPS.values() for m in ms)
GROUP_OF = {m: g for g, ms in GROUPS.items() for m in ms}
_LOOP_PART = {"margins": "margins", "ms": "ms", "rs": "rs", "bw": "bw", "disk": "disk", "ts": "ts", "ks": "ks"}


def _check_dt(dt: Any) -> float:
    return next(p for p in parameters_of(TiltScenario) if p.name == "dt").check(dt)


def _nulling_passenger(P_ey: np.ndarray, P_eu: np.ndarray, P_ay: np.ndarray, P_au: np.ndarray, K: np.ndarray
                       ) -> np.ndarray:
    """ÿ_vm/y0 of the nulling loop δ_ti = −K y_ecd: P_a,y0 − P_a,δ K P_e,y0 / (1 + K P_e,δ) (e: y_ecd, a: ÿ_vm)."""
    return P_ay - P_au * K * P_ey / (1.0 + K * P_eu)


class TiltEvaluator:
    """Everything of a tilt design point that does not depend on the controller (module docstring).

    Parameters
    ----------
    vehicle : TiltEndView
    curve, irregularity : track inputs at the vehicle's speed (defaults: the paper's).
    weighting : weighting of the passenger acceleration for ride quality (a name or a SISO StateSpace).
    loop_plant : ``"auto"``, ``"design"``, ``"model"`` (:meth:`TiltEndView.loop_plant`) or any SISO plant
        (:func:`railtune.lti.plant.as_siso_plant`) for the loop metrics.
    dt : time step of the curving response [s], in [1e-4, 0.05].
    compensation : tilt compensation c of the ideal response [-], in [0, 1].
    pct_transition : ``"entry"``, ``"exit"`` or ``"worst"`` (larger standing P_CT).
    pct_prefilter : filter applied to the lateral acceleration before the P_CT peaks (:mod:`railtune.comfort.pct`).
    """

    _forced_step: float | None = None

    def __init__(self, vehicle: TiltEndView | None = None, curve: CurveProfile | None = None,
                 irregularity: LateralIrregularity | None = None, weighting: str | StateSpace = "sperling",
                 loop_plant: Any = "auto", dt: float = 0.005, compensation: float = 0.6,
                 pct_transition: str = "entry", pct_prefilter: Any = None) -> None:
        vehicle = TiltEndView() if vehicle is None else vehicle
        if not isinstance(vehicle, TiltEndView):
            raise ParameterError("vehicle", type(vehicle).__name__, "a TiltEndView")
        curve, irregularity = consistent_inputs(vehicle, curve, irregularity)
        if vehicle.include_theta0_ddot and curve.corner_rounding_m == 0:
            raise ParameterError("theta0_ddot", 1, "0 on sharp-cornered transitions (their theta0_ddot is "
                                 "impulsive); set corner_rounding_m > 0 to keep it (Table 5's scenario: "
                                 "corner_rounding_m=29)")
        self.pct_transition = check_choice("pct_transition", pct_transition, ("entry", "exit", "worst"))
        self.compensation = next(p for p in parameters_of(TiltScenario) if p.name == "compensation").check(
            compensation)
        self.dt = _check_dt(dt)
        W = weighting_filter(weighting) if isinstance(weighting, str) else weighting
        if not isinstance(W, StateSpace) or W.ninputs != 1 or W.noutputs != 1:
            raise ParameterError("weighting", repr(weighting), "a weighting name or a SISO StateSpace")
        self.vehicle, self.curve, self.irregularity, self.weighting = vehicle, curve, irregularity, weighting
        self.pct_prefilter = pct_prefilter
        ch = vehicle.loop_channels()
        self.A, self.Bu, self.Bw, self.C, self.Du, self.Dw = ch.A, ch.Bu, ch.Bw, ch.C, ch.Du, ch.Dw
        self.Cc, self.Duc, self.Dwc, self.ie = ch.Cc, ch.Duc, ch.Dwc, TILT_OUTPUTS.index("y_ecd")
        if self.Duc[0] != 0.0:
            raise ParameterError("vehicle", "y_ecd with direct feedthrough from delta_ti", "a strictly proper channel")
        self._curve_grid()
        self._ride_quality_data(W)
        self._loop_plant_data(loop_plant)

    # ------------------------------------------------------------------ preparation
    def _curve_grid(self) -> None:
        curve, vehicle = self.curve, self.vehicle
        # a forced step (the sampled-data loop's grid, implementation.sampled_tilt.on_grid) steps the knots
        h, self.aligned = (self._forced_step, False) if self._forced_step else curve.aligned_step(self.dt)
        self.run_end = int(round(curve.duration / h))
        t_need = max(curve.duration, curve.exit_end + 1.6, curve.entry_end + 1.6)
        n = int(np.ceil(t_need / h - 1e-9)) + 1
        self.h, self.n = h, n
        self.t = t = np.arange(n) * h
        tk, uk = curve.input_knots(TRACK_INPUTS)
        self.tk, self.uk = tk, uk
        c, g = self.compensation, vehicle.g
        th0d = np.interp(t, tk, uk[:, TRACK_INPUTS.index("theta0_dot")])
        irdd = np.interp(t, tk, uk[:, TRACK_INPUTS.index("inv_R_dot")])
        self.ideal_accel = (1.0 - c) * curve.cant_deficiency(t)
        self.ideal_roll = th0d + c * (curve.speed ** 2 * irdd - g * th0d) / g
        self.windows = {w: PctWindows(t, *curve.transition_window(w), g=g) for w in ("entry", "exit")}
        if self.aligned:
            # the curve inputs are u_w(t) = beta s(t) + gamma s'(t) with the trapezoidal shape s (0 → 1 → 0):
            # s = sum_j sigma_j ramp(t − tau_j) (slope changes sigma_j at the transition starts/ends)
            beta = np.zeros(len(TRACK_INPUTS))
            gamma = np.zeros(len(TRACK_INPUTS))
            beta[TRACK_INPUTS.index("theta0")] = curve.max_cant
            beta[TRACK_INPUTS.index("inv_R")] = curve.curvature
            gamma[TRACK_INPUTS.index("theta0_dot")] = curve.max_cant
            gamma[TRACK_INPUTS.index("inv_R_dot")] = curve.curvature
            self.beta, self.gamma = beta, gamma
            T = curve.transition_time
            taus = (curve.entry_start, curve.entry_end, curve.exit_start, curve.exit_end)
            self.shape_shifts = [int(round(tau / h)) for tau in taus]
            self.shape_slopes = (1.0 / T, -1.0 / T, -1.0 / T, 1.0 / T)

    def _ride_quality_data(self, W: StateSpace) -> None:
        P = self.vehicle.state_space(tilting=True)
        lo, hi = self.irregularity.band_hz
        rules = [_gl_panels(lo, hi, k * 8, 12) for k in (1, 2)]
        f = np.concatenate([r[0] for r in rules])
        self.rq_w = 2.0 * np.pi * f
        self.rq_split = len(rules[0][0])
        wt = np.concatenate([r[1] for r in rules])
        self.rq_weight = wt * f * self.irregularity.displacement_psd(f) * np.abs(W.freqresp(self.rq_w)[:, 0, 0]) ** 2
        k = self.rq_split
        # the fine rule's nodes (in the order a rule alone has them: the value is that of the rule alone)
        self._rq_plant = P.select(inputs=["y0", "delta_ti"], outputs=["y_ecd", "accel_passenger"])
        self._rq_weighting = W
        H = self._rq_plant.freqresp(self.rq_w[k:])
        Hc = self._rq_plant.freqresp(self.rq_w[:k])
        H = np.concatenate([Hc, H])
        self.P_ey, self.P_eu, self.P_ay, self.P_au = H[:, 0, 0], H[:, 0, 1], H[:, 1, 0], H[:, 1, 1]
        # the non-tilting reference on the same nodes (the path with δ_ti = 0), and its quadrature error
        self.rq0 = to_pct_g(math.sqrt(float(np.sum(self.rq_weight[k:] * np.abs(self.P_ay[k:]) ** 2))))
        self.rq0_err = nontilting_ride_quality(self.vehicle, self.irregularity, self.weighting)[1]

    def _loop_plant_data(self, loop_plant: Any) -> None:
        if isinstance(loop_plant, str):
            self.loop_plant = self.vehicle.loop_plant(which=loop_plant)
        else:
            self.loop_plant = as_siso_plant(loop_plant)
        self._plant_fp = plant_key(self.loop_plant)
        self.plant_name = ("design plant eq. (6)" if self.loop_plant.label == "design plant eq. (6)"
                           else ("model delta_ti -> y_ecd" if self.loop_plant.label.startswith("tilt ")
                                 else self.loop_plant.label))
        #: poles of the loop plant: where its frequency grid must look (as the first wave's assess)
        self.grid_roots = self.loop_plant.poles() if self.loop_plant.ss is not None or self.loop_plant.zpk \
            else self.loop_plant.roots()
        self.is_model_plant = self.loop_plant.label.startswith("tilt ")

    # ------------------------------------------------------------------ pieces
    def closed_loop(self, K: StateSpace) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D) of the closed loop δ_ti = −K y_ecd around the full model (states: model then
        controller; inputs :data:`TRACK_INPUTS`; outputs y_ecd, ÿ_vm, roll gyro). y_ecd has no feedthrough
        from δ_ti (checked when the evaluator is built), so the loop is always well posed."""
        Ak, Bk, Ck, Dk = K.A, K.B[:, 0], K.C[0], float(K.D[0, 0])
        Ce, Dew = self.Cc[0], self.Dwc[0]
        n, nk = self.A.shape[0], Ak.shape[0]
        A = np.empty((n + nk, n + nk))
        A[:n, :n] = self.A - Dk * np.outer(self.Bu, Ce)
        A[:n, n:] = np.outer(self.Bu, Ck)
        A[n:, :n] = -np.outer(Bk, Ce)
        A[n:, n:] = Ak
        B = np.vstack([self.Bw - Dk * np.outer(self.Bu, Dew), -np.outer(Bk, Dew)])
        C = np.hstack([self.Cc - Dk * np.outer(self.Duc, Ce), np.outer(self.Duc, Ck)])
        D = self.Dwc - Dk * np.outer(self.Duc, Dew)
        return A, B, C, D

    def _curve_samples(self, A, B, C, D, lam, V) -> tuple[np.ndarray, dict[int, np.ndarray], str]:
        """Exact samples (n, 3) of y_ecd, ÿ_vm, roll gyro on the grid, their left limits at the corners
        (aligned grid: the rate inputs jump there and the samples hold the right limits) and the method."""
        cond = float(np.linalg.cond(V))
        if not (np.isfinite(cond) and cond < timeresp.EIGVEC_COND_LIMIT):     # read at call time (tests patch it)
            y = pwl_response(StateSpace(A, B, C, D), self.tk, self.uk, self.t)[0]
            method = "foh"
        elif not self.aligned:
            Vi = np.linalg.inv(V)
            mf = ModalForm(lam, Vi @ B.astype(complex), C @ V, D, cond)
            y = uniform_pwl_response(mf, self.tk, self.uk, self.h, self.n, [0, 1, 2])
            method = "modal"
        else:
            # y_r(t) = Re[E(t) @ (α ⊙ C̃ᵀ)] − Re[C̃ α] − t Re[C̃ (b̃_β/λ)] + D(β t + γ),  E_i(t) = e^{λ_i t},
            # α = b̃_β/λ² + b̃_γ/λ; E = (e^{λh})^k by doubling (relative error ~ k·eps, as the running product it
            # replaced at five times the cost: 12 % of the tilt reproduction's CPU); the response to the curve is
            # the unit-ramp response y_r superposed at the four corners (index shifts)
            Vb = np.linalg.solve(V, B @ np.column_stack([self.beta, self.gamma]).astype(complex))
            Ct = C @ V
            alpha = Vb[:, 0] / lam ** 2 + Vb[:, 1] / lam
            E = powers(np.exp(lam * self.h), self.n)                                    # (samples, modes)
            M = alpha[:, None] * Ct.T
            yr = (E @ M).real
            yr -= (Ct @ alpha).real[None, :]
            yr += np.outer(self.t, D @ self.beta - (Ct @ (Vb[:, 0] / lam)).real) + (D @ self.gamma)[None, :]
            y = np.zeros_like(yr)
            for k0, sl in zip(self.shape_shifts, self.shape_slopes):
                if k0 < self.n:
                    y[k0:] += sl * yr[:self.n - k0]
            method = "modal-aligned"
        left: dict[int, np.ndarray] = {}
        if self.aligned:
            # the outputs jump with the rate inputs through D: left limit = sample − slope × D γ
            jump = D @ self.gamma
            left = {k0: y[k0] - sl * jump for k0, sl in zip(self.shape_shifts, self.shape_slopes) if k0 < self.n}
        return y, left, method

    def _curve_metrics(self, y: np.ndarray, left: dict[int, np.ndarray]) -> tuple[dict[str, float], dict]:
        h, t = self.h, self.t
        run = slice(0, self.run_end + 1)
        e, accel, roll = -y[:, 0], y[:, 1], y[:, 2]
        if not (np.all(np.isfinite(accel)) and np.all(np.isfinite(roll))):
            raise ParameterError("lateral_accel/roll_rate", f"shapes {accel.shape}/{roll.shape}",
                                 f"finite arrays of the same length as t ({self.n})")
        itae, iae = itae_iae(t[run], e[run])
        pk_acc, k_acc = refined_peak(accel[run], h, self.tk)
        pk_roll, k_roll = refined_peak(roll[run], h, self.tk)
        run_left = [abs(v[2]) for k, v in left.items() if k <= self.run_end]
        if run_left and max(run_left) > pk_roll:
            pk_roll = max(run_left)

        def rms(x: np.ndarray) -> float:
            return float(np.sqrt(np.trapezoid(x ** 2, dx=h) / (h * (len(x) - 1))))

        rms_acc = rms(accel[run] - self.ideal_accel[run])
        rms_roll = rms(roll[run] - self.ideal_roll[run])
        accel_pct = accel if self.pct_prefilter is None else _prefilter(self.pct_prefilter, t, accel)
        names = {"entry": ("entry",), "exit": ("exit",), "worst": ("entry", "exit")}[self.pct_transition]
        peaks = []
        for w in names:
            pk = self.windows[w].peaks(accel_pct, roll)
            ts, te = self.curve.transition_window(w)
            # the roll rate jumps at the corners with the cant rate: its left limits in (ts, te] count too
            lims = [abs(v[2]) for k, v in left.items() if ts + 1e-9 < t[k] <= te + 1e-9]
            if lims and math.degrees(max(lims)) > pk.roll_rate_deg_s:
                pk = PctPeaks(pk.accel_pct_g, pk.jerk_pct_g_s, math.degrees(max(lims)))
            peaks.append(pk)
        pk = max(peaks, key=lambda p: p.pct("standing"))
        gscale = G / self.vehicle.g
        out = {"itae": itae, "iae": iae, "peak_lateral_accel_pct_g": to_pct_g(pk_acc) * gscale,
               "rms_lateral_deviation_pct_g": to_pct_g(rms_acc) * gscale, "peak_roll_rate_rad_s": pk_roll,
               "rms_roll_deviation_rad_s": rms_roll, "peak_jerk_pct_g_s": pk.jerk_pct_g_s,
               "pct_standing": pk.pct("standing"), "pct_seated": pk.pct("seated")}
        details = {"peak_lateral_accel_time_s": float(t[k_acc]), "peak_roll_rate_time_s": float(t[k_roll]),
                   "pct_inputs": dataclasses.asdict(pk)}
        return out, details

    def ride_quality(self, k_resp: Any) -> tuple[float, float, float]:
        """(RQ [%g], its quadrature error [%g], degradation [%]) of the closed loop (assumed stable), for the
        controller response ω ↦ K(jω) ``k_resp``: H = P_a,y0 − P_a,δ K P_e,y0 / (1 + K P_e,δ) on the nodes
        (:meth:`ride_quality_from`)."""
        Ha = _nulling_passenger(self.P_ey, self.P_eu, self.P_ay, self.P_au, k_resp(self.rq_w))

        def response(w: np.ndarray) -> np.ndarray:
            P = self._rq_plant.freqresp(w)
            return _nulling_passenger(P[:, 0, 0], P[:, 0, 1], P[:, 1, 0], P[:, 1, 1], k_resp(w))

        return self.ride_quality_from(Ha, response)

    def ride_quality_from(self, Ha: np.ndarray, response: Any) -> tuple[float, float, float]:
        """(RQ, error, degradation) of the passenger-acceleration response ``Ha`` = ÿ_vm/y0 on :attr:`rq_w`, which
        ``response(ω)`` [rad/s] gives at any frequency: where the two rules differ by more than ``RQ_RTOL`` (a
        lightly damped closed-loop resonance narrower than a panel: up to 18 % seen on optimisers' trial points)
        the panels that differ are refined adaptively (:func:`~railtune.metrics.tilt_comfort.refined_ride_quality`)."""
        rq, err, rqd = self.ride_quality_of(Ha)
        if err <= RQ_RTOL * rq:
            return rq, err, rqd
        rq, err = refined_ride_quality(self.rq_weight, self.rq_split, self.irregularity.band_hz, Ha,
                                       lambda f: self._rq_integrand(response, f), RQ_RTOL)
        return rq, err, 100.0 * (rq / self.rq0 - 1.0)

    def _rq_integrand(self, response: Any, f: np.ndarray) -> np.ndarray:
        """S_y0(f) |W(j2πf) H(j2πf)|² [(m/s²)²/Hz] at arbitrary f [Hz] (the refinement's nodes), H = ``response``."""
        w = 2.0 * np.pi * f
        weighted = self._rq_weighting.freqresp(w)[:, 0, 0] * response(w)
        return self.irregularity.displacement_psd(f) * np.abs(weighted) ** 2

    def passenger_response(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(P_a,y0, P_a,δ) of the tilting vehicle at ``w`` [rad/s] (a command-driven scheme's refinement nodes)."""
        P = self._rq_plant.freqresp(w)
        return P[:, 1, 0], P[:, 1, 1]

    def ride_quality_of(self, Ha: np.ndarray) -> tuple[float, float, float]:
        """(RQ, error, degradation) of the passenger-acceleration response ``Ha`` = ÿ_vm/y0 on :attr:`rq_w`."""
        k = self.rq_split
        rq = to_pct_g(math.sqrt(float(np.sum(self.rq_weight[k:] * np.abs(Ha[k:]) ** 2))))
        coarse = to_pct_g(math.sqrt(max(float(np.sum(self.rq_weight[:k] * np.abs(Ha[:k]) ** 2)), 0.0)))
        return rq, abs(rq - coarse), 100.0 * (rq / self.rq0 - 1.0)

    def lateral_nmv(self) -> LateralNmv:
        """The N_MV kernel of this vehicle and irregularity (its plant responses computed once)."""
        self._nmv = self.__dict__.get("_nmv") or LateralNmv(self.vehicle, self.irregularity)
        return self._nmv

    def n_mv(self, k_resp: Any) -> float:
        """EN 12299 N_MV of the passenger lateral acceleration (:class:`~railtune.metrics.tilt_comfort.LateralNmv`)."""
        return self.lateral_nmv()(k_resp)

    def curve_signals(self, controller: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t [s], ÿ_vm [m/s²], roll gyro [rad/s]) on the curve for any tilt scheme (figures; stable loops)."""
        if controller is None or is_command_driven(controller):
            y = PrecedenceLoop(self, controller).curve_samples()[0]
        else:
            A, B, C, D = self.closed_loop(controller_realisation(controller, "K"))
            y = self._curve_samples(A, B, C, D, *np.linalg.eig(A))[0]
        return self.t, y[:, 1], y[:, 2]

    def loop_grid(self, K_poles: np.ndarray) -> np.ndarray:
        return default_omega(np.concatenate([K_poles, self.grid_roots]), points_per_decade=80)

    # ------------------------------------------------------------------ the evaluation
    def _run(self, controller: Any, groups: Sequence[str], details: dict | None) -> dict[str, Any] | None:
        """The metrics of ``groups``; ``None`` when the closed loop around the full model is unstable."""
        if controller is None or is_command_driven(controller):   # non-tilting, or tilt with precedence
            return precedence_metrics(self, controller, groups, details)
        K = controller_realisation(controller, "K")
        k_resp = controller_response(controller, "K")
        A, B, C, D = self.closed_loop(K)
        if "curve" in groups:
            lam, V = np.linalg.eig(A)
        else:
            lam, V = np.linalg.eigvals(A), None
        if not np.all(lam.real < 0.0):
            if details is not None:
                details["closed_loop_poles_max_real"] = float(lam.real.max())
            return None
        out: dict[str, Any] = {}
        want = {g for g in groups if g in _LOOP_PART} | {"stability"}
        lm = LOOP_MEMO.get((self._plant_fp, controller, frozenset(want)), lambda: loop_metrics(
            K, self.loop_plant, self.loop_grid(K.poles()), w_delta_zpk(), want=want, k_resp=k_resp))
        out["_loop_plant_stable"] = lm["closed_loop_stable"]
        for g in groups:
            if g in _LOOP_PART:
                out.update({k: lm[k] for k in GROUPS[g]})
        if "curve" in groups:
            y, left, method = self._curve_samples(A, B, C, D, lam, V)
            cm, cd = self._curve_metrics(y, left)
            out.update(cm)
            if details is not None:
                details.update(cd)
                details["time_method"] = method
        if "comfort" in groups:
            out["n_mv"] = self.n_mv(k_resp)
        if "rq" in groups:
            rq, rq_err, rqd = self.ride_quality(k_resp)
            out["ride_quality_pct_g"], out["ride_quality_degradation_pct"] = rq, rqd
            if details is not None:
                details["ride_quality_abs_error_pct_g"] = rq_err
        return out

    def evaluate(self, controller: Any, groups: Sequence[str] | None = None,
                 only: frozenset[str] | None = None) -> dict[str, float] | None:
        """The metrics of ``groups`` (default all of :data:`GROUPS`), or of the groups holding the metric keys
        ``only`` (the vertical and side-view evaluators' argument); ``None`` when a closed loop is unstable
        (around the full model, or around the loop plant when that is not the model's own channel)."""
        if only is not None:
            groups = tuple(g for g in GROUPS if set(GROUPS[g]) & set(only))
        groups = tuple(GROUPS) if groups is None else tuple(groups)
        for g in groups:
            check_choice("group", g, tuple(GROUPS))
        out = self._run(controller, groups, None)
        if out is None or (not self.is_model_plant and out.pop("_loop_plant_stable") is False):
            return None
        out.pop("_loop_plant_stable", None)
        return out

    def metrics(self, controller: Any, groups: Sequence[str] | None = None) -> dict[str, float] | None:
        """:meth:`evaluate` (the first wave's name)."""
        return self.evaluate(controller, groups)

    def assess(self, controller: Any, only: frozenset[str] | None = None):
        """Every metric as :class:`railtune.metrics.tilt.TiltMetrics` (``stable=False``, all ``None``, when the
        closed loop around the full model is unstable); ``only`` is accepted as the other evaluators' ``assess``
        takes it, and every group is computed regardless (N_MV included: it is cheap here)."""
        details: dict[str, Any] = {"loop_plant": self.plant_name,
                                   "weighting": self.weighting if isinstance(self.weighting, str)
                                   else repr(self.weighting), "band_hz": self.irregularity.band_hz}
        out = self._run(controller, tuple(GROUPS), details)
        if out is None:
            return unstable_metrics(details)
        details.update({"ride_quality_nontilting_pct_g": self.rq0,
                        "ride_quality_nontilting_abs_error_pct_g": self.rq0_err, "dt": self.h,
                        "design_plant_closed_loop_stable": out.pop("_loop_plant_stable"),
                        "itae": out["itae"], "iae": out["iae"]})
        keys = [k for k in (*TILT_METRIC_KEYS, *TILT_EXTRA_KEYS) if k != "stable"]
        return TiltMetrics(**{k: out.get(k) for k in keys}, stable=True, details=details)


_EVALUATORS: dict[tuple, TiltEvaluator] = {}


@functools.lru_cache(maxsize=1)
def _default_vehicle() -> TiltEndView:
    return TiltEndView()                       # immutable: one shared instance


def evaluator(vehicle: TiltEndView | None = None, curve: CurveProfile | None = None,
              irregularity: LateralIrregularity | None = None, weighting: str | StateSpace = "sperling",
              loop_plant: Any = "auto", dt: float = 0.005, compensation: float = 0.6,
              pct_transition: str = "entry", pct_prefilter: Any = None) -> TiltEvaluator:
    """A :class:`TiltEvaluator`, shared per process for equal arguments (everything it holds is immutable)."""
    vehicle = _default_vehicle() if vehicle is None else vehicle
    if not isinstance(vehicle, TiltEndView):
        raise ParameterError("vehicle", type(vehicle).__name__, "a TiltEndView")
    curve, irregularity = consistent_inputs(vehicle, curve, irregularity)
    try:
        key = (vehicle, curve, irregularity, weighting, plant_key(loop_plant), float(dt), float(compensation),
               pct_transition, pct_prefilter)
        hash(key)
    except (TypeError, ValueError):
        return TiltEvaluator(vehicle, curve, irregularity, weighting, loop_plant, dt, compensation, pct_transition,
                             pct_prefilter)
    ev = _EVALUATORS.get(key)
    if ev is None:
        if len(_EVALUATORS) > 32:
            _EVALUATORS.clear()
        ev = _EVALUATORS[key] = TiltEvaluator(vehicle, curve, irregularity, weighting, loop_plant, dt, compensation,
                                              pct_transition, pct_prefilter)
    return ev
