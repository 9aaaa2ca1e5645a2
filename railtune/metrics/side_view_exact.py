"""Exact evaluation of side-view loops with irrational (fractional-order) local controllers.

One K(s) per bogie on the body acceleration above it, u = −K(s) y, y = P_yu u + P_yw w (the active plant,
:meth:`railtune.models.side_view.SideView.state_space`). Nothing here is rational, so (the quarter car's
method, :mod:`railtune.metrics.fractional_exact`, on the whole vehicle):

* stability — argument principle on χ(s) = det(sI − A) · det(I + K(s) P_yu(s)), analytic in Re s > 0 (K's branch
  cut in Re s ≤ 0) and ~ s^n at infinity (K → 0): the right-half-plane zeros are Z = n/2 − Δarg χ(jω)|₀^∞/π. The
  phase of det(jωI − A) is the sum of arg(jω − λ_i) over the open-loop poles (exact), that of the 2 × 2
  determinant is unwrapped on a grid refined until every step of either is below π/8;
* the closed-loop responses H = P_zw − P_zu K (I + K P_yu)⁻¹ P_yw (floor accelerations, actuator forces);
  ride quality and actuator r.m.s. by composite Gauss–Legendre quadrature of |Σ_j H_j e^{−jωτ_j}|² S₀ on
  [1e-4, 200] Hz (panels as the rational band quadrature's) plus the tail above 200 Hz from its f⁻⁴ asymptote,
  the error estimate being the 10-node rule's difference plus the whole tail;
* the loops, broken at each actuator: L_i = Q_ii − Q_ij Q_ji/(1 + Q_jj), Q = K P_yu — ‖S‖∞ and the margins of
  the exact L;
* max deflections — from the family's converged approximant sequence
  (:data:`railtune.metrics.fractional_exact.DEFLECTION_SEQUENCES`): the finer value with the difference to the
  coarser one as its error estimate;
* min damping — the zeros of χ on the principal sheet found by Newton's method from the finer approximant
  loop's oscillatory poles (approximant poles that only picture the branch cut do not converge: discarded).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from railtune.comfort.ride_quality import to_pct_g
from railtune.comfort.weighting import weighting_filter
from railtune.errors import ParameterError
from railtune.lti.delayed import delayed_freqresp
from railtune.lti.loop import closed_loop_peak, response_loop_metrics
from railtune.lti.margins import multiloop_disk_margin
from railtune.lti.peaks import sensitivity_peak_of
from railtune.lti.quadrature import gauss_legendre_panels
from railtune.metrics.batch_side_view import loop_deflections_mm
from railtune.metrics.fractional_exact import (
    DEFLECTION_SEQUENCES,
    deflection_error_estimate,
    grows_without_bound,
    newton_zeros,
)

__all__ = ["ExactSideView", "EXACT_BAND_HZ", "loop_set_metrics", "panel_edges", "band_variances"]

#: Quadrature band of the exact ride quality [Hz]; the tail above is bounded, the part below is < 1e-12.
EXACT_BAND_HZ = (1e-4, 200.0)


def panel_edges(lo: float, hi: float, poles: np.ndarray, delays: np.ndarray) -> np.ndarray:
    """Edges [Hz] of the Gauss–Legendre panels of a delayed-spectrum integral over [lo, hi]: eight per decade,
    and none wider than a quarter period of the longest delay, 0.25 Hz, or twice the narrowest resonance
    half-width ζ f of the ``poles`` in the band (at most 50 000 panels)."""
    fp = np.abs(poles) / (2 * np.pi)
    zeta = -poles.real / np.maximum(np.abs(poles), 1e-300)
    inband = (fp >= lo) & (fp <= hi) & (zeta < 0.5)
    width = min(0.25, 1.0 / (4.0 * max(float(np.max(delays)), 1e-9)))
    if np.any(inband):
        width = min(width, 2.0 * float(np.min(zeta[inband] * fp[inband])))
    width = max(width, (hi - lo) / 50_000)
    return np.unique(np.concatenate([np.geomspace(lo, hi, int(np.ceil(8 * np.log10(hi / lo))) + 1),
                                     np.arange(lo, hi, width), [hi]]))


def band_variances(edges: np.ndarray, response: Any, delays: np.ndarray, psd_level: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """(20-node, 10-node) Gauss–Legendre values of ∫ S₀ |Σ_j H_j(j2πf) e^{−j2πfτ_j}|² df per output over the
    panels ``edges`` [Hz]; ``response(ω)`` gives H (len(ω), outputs, inputs). Evaluated in chunks of 4000
    frequencies."""
    out = []
    for nodes in (20, 10):
        f, wq = gauss_legendre_panels(edges, nodes)
        total = 0.0
        for part in np.array_split(np.arange(f.size), max(1, f.size // 4000)):
            w = 2 * np.pi * f[part]
            Y = delayed_freqresp(response(w), w, delays)
            total = total + np.sum(wq[part, None] * np.abs(Y) ** 2, axis=0)
        out.append(total * psd_level)
    return out[0], out[1]


def loop_set_metrics(loops: dict[str, Any], w: np.ndarray, want: frozenset[str] | None = None) -> dict[str, float]:
    """‖S‖∞ per loop (``{side: L(ω)}``), the larger as ``sensitivity_peak``, the smaller gain margin [dB],
    |phase margin| [deg] and disk margin α of the loops, and the larger ‖T‖∞
    (:func:`railtune.lti.loop.response_loop_metrics`, loop at a time); ``want`` (keys) skips the rest."""
    out: dict[str, float] = {}
    keys = ("gain_margin_db", "phase_margin_deg", "disk_margin_alpha", "complementary_sensitivity_peak")
    if want is not None:
        keys = tuple(k for k in keys if k in want)
    peaks = want is None or bool(want & {"sensitivity_peak", *(f"sensitivity_peak_{side}" for side in loops)})
    each = []
    for side, L in loops.items():
        if peaks:
            out[f"sensitivity_peak_{side}"] = sensitivity_peak_of(L, w)[0]
        if keys:
            each.append(response_loop_metrics(L, w, want=frozenset(keys)))
    if peaks:
        out["sensitivity_peak"] = max(out[f"sensitivity_peak_{side}"] for side in loops)
    for k in keys:
        pick = max if k == "complementary_sensitivity_peak" else min
        out[k] = pick(m[k] for m in each)
    return out


class ExactSideView:
    """The exact loop of one fractional controller on a side-view vehicle (module docstring)."""

    def __init__(self, evaluator: Any, controller: Any) -> None:
        self.ev = evaluator
        self.vehicle = evaluator.vehicle
        self.controller = controller
        sig = self.vehicle.measured_signal(controller)
        P = self.vehicle.state_space()
        self.n = P.nstates
        w_idx = [P.input_index(x) for x in self.vehicle.signal_names("disturbances")]
        u_idx = [P.input_index(x) for x in self.vehicle.signal_names("actuators")]
        y_idx = [P.output_index(f"{sig}_{s}") for s in ("front", "rear")]
        z_names = ["accel_centre", "accel_front", "accel_rear", "accel_centre_bending"]
        z_idx = [P.output_index(x) for x in z_names]
        self.lam, V = np.linalg.eig(P.A)
        Vi = np.linalg.inv(V)
        C = P.C @ V
        B = Vi @ P.B
        self._modal = (C, B, P.D)
        self._idx = (w_idx, u_idx, y_idx, z_idx)

    # ------------------------------------------------------------------ responses
    def _plant(self, s: np.ndarray) -> np.ndarray:
        """P(s) (len(s), outputs, inputs) by the modal form of the active plant."""
        C, B, D = self._modal
        den = 1.0 / (s[:, None] - self.lam[None, :])
        return np.einsum("pn,sn,nm->spm", C, den, B) + D[None]

    def _K(self, s: np.ndarray) -> np.ndarray:
        return np.asarray(self.controller.exact_response_s(np.asarray(s, complex)), complex)

    def closed_loop(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(H_zw (len(s), 4, 4) floor accelerations, H_uw (len(s), 2, 4) actuator forces) at the points s."""
        w_idx, u_idx, y_idx, z_idx = self._idx
        P = self._plant(s)
        k = self._K(s)[:, None, None]
        Pyu = P[:, y_idx][:, :, u_idx]
        Pyw = P[:, y_idx][:, :, w_idx]
        M = np.eye(2)[None] + k * Pyu
        u = -k * np.linalg.solve(M, Pyw)                                   # u = −K (I + K P_yu)⁻¹ P_yw w
        Hz = P[:, z_idx][:, :, w_idx] + P[:, z_idx][:, :, u_idx] @ u
        return Hz, u

    def loops(self, w: np.ndarray) -> tuple[Any, Any]:
        """L_front(ω), L_rear(ω) of the loops broken at each actuator (the other closed)."""
        _, u_idx, y_idx, _ = self._idx

        def make(i: int) -> Any:
            j = 1 - i

            def L(x: np.ndarray) -> np.ndarray:
                s = 1j * np.asarray(x, float)
                P = self._plant(s)[:, y_idx][:, :, u_idx]
                Q = self._K(s)[:, None, None] * P
                return Q[:, i, i] - Q[:, i, j] * Q[:, j, i] / (1.0 + Q[:, j, j])

            return L

        return make(0), make(1)

    # ------------------------------------------------------------------ stability
    def chi(self, s: np.ndarray) -> np.ndarray:
        """χ(s) = det(sI − A) det(I + K P_yu) (module docstring), at complex points."""
        _, u_idx, y_idx, _ = self._idx
        s = np.asarray(s, complex)
        Q = self._K(s)[:, None, None] * self._plant(s)[:, y_idx][:, :, u_idx]
        d = (1 + Q[:, 0, 0]) * (1 + Q[:, 1, 1]) - Q[:, 0, 1] * Q[:, 1, 0]
        return np.prod(s[:, None] - self.lam[None, :], axis=1) * d

    def rhp_zeros(self, w_lo: float = 1e-6, w_hi: float = 1e6) -> int:
        """Zeros of χ in Re s > 0 (argument principle; −1: a zero on the imaginary axis)."""
        _, u_idx, y_idx, _ = self._idx
        w = np.logspace(math.log10(w_lo), math.log10(w_hi), 3201)
        for _ in range(14):
            s = 1j * w
            Q = self._K(s)[:, None, None] * self._plant(s)[:, y_idx][:, :, u_idx]
            d = (1 + Q[:, 0, 0]) * (1 + Q[:, 1, 1]) - Q[:, 0, 1] * Q[:, 1, 0]
            arg_poles = np.angle(s[:, None] - self.lam[None, :])               # (W, n), each in (−π, π]
            step_p = np.abs(np.diff(np.unwrap(arg_poles, axis=0), axis=0)).max(axis=1)
            ph_d = np.unwrap(np.angle(d))
            step = np.maximum(step_p, np.abs(np.diff(ph_d)))
            big = np.nonzero(step > np.pi / 8)[0]
            if big.size == 0:
                break
            w = np.sort(np.concatenate([w, np.sqrt(w[big] * w[big + 1])]))
        if np.min(np.abs(d)) < 1e-12:
            return -1
        ph = np.unwrap(arg_poles, axis=0).sum(axis=1) + ph_d
        return int(round(self.n / 2 - (ph[-1] - ph[0]) / np.pi))

    def poles(self, guesses: np.ndarray, tol: float = 1e-10) -> np.ndarray:
        """Zeros of χ in the left half plane reached by Newton's method from ``guesses`` (conjugates added)."""
        return newton_zeros(self.chi, guesses, tol, keep=lambda s: s.real < 0)

    # ------------------------------------------------------------------ metrics
    def _weighted(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        Hz, Hu = self.closed_loop(s)
        if self.ev.scenario.weighting != "none":
            Hz = Hz * weighting_filter(self.ev.scenario.weighting).freqresp(s.imag)[:, 0, 0][:, None, None]
        return Hz, Hu

    def rms(self, approx_poles: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """(floor-acceleration σ (4,) [m/s²], actuator σ (2,) [N], error bound of the accelerations' σ), over
        :data:`EXACT_BAND_HZ` and the bounded tail, or over the scenario's ``rq_band`` (no tail)."""
        band = self.ev.scenario.rq_band
        lo, hi = band if band is not None else EXACT_BAND_HZ
        edges = panel_edges(lo, hi, approx_poles, self.ev.delays)
        v20, v10 = band_variances(edges, lambda w: np.concatenate(self._weighted(1j * w), axis=1), self.ev.delays,
                                  self.ev.psd_level)
        # the tail above hi: |Y|² ~ f⁻⁴ → ∫_hi^∞ = |Y(hi)|² hi/3
        Hz, Hu = self._weighted(np.array([2j * np.pi * hi]))
        phase = np.exp(-2j * np.pi * hi * self.ev.delays)
        tail = np.abs(np.concatenate([Hz[0] @ phase, Hu[0] @ phase])) ** 2 * self.ev.psd_level * hi / 3.0
        if band is not None:
            tail = np.zeros(6)
        # the tail is added (its f⁻⁴ asymptote), and counted in full in the error bound
        sigma = np.sqrt(v20 + tail)
        err = (np.abs(v20 - v10) + tail) / np.maximum(2.0 * sigma, 1e-300)
        return sigma[:4], sigma[4:], float(np.max(err[:3]))

    def deflections(self) -> tuple[dict[str, float], float, Any]:
        """({side: max deflection [mm]}, error estimate [mm], the finer approximant's closed loop); ``inf`` (no
        estimate) where the deflection grows without bound (:func:`~railtune.metrics.fractional_exact.
        grows_without_bound`: tpCsky with n < 1)."""
        sequence = DEFLECTION_SEQUENCES[self.controller.name]
        if grows_without_bound(self.controller.low_frequency_exponent):
            # no peak to find; the first member's loop only gives the poles the other metrics start from
            loop = self.vehicle.close(dataclasses.replace(self.controller, approx=sequence[0]))
            return {"front": float("inf"), "rear": float("inf")}, float("nan"), loop
        vals, loop = [], None
        for approx in sequence:
            loop = self.vehicle.close(dataclasses.replace(self.controller, approx=approx))
            if not loop.is_stable():
                raise ParameterError("approximant", approx, "a stable approximant of a stable exact loop")
            vals.append(loop_deflections_mm(loop, self.ev.scenario, self.ev.delays))
        err = float(np.max(deflection_error_estimate(vals[-2], vals[-1])))
        return {"front": float(vals[-1][0]), "rear": float(vals[-1][1])}, err, loop

    def _loop_at_actuators(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(L = K P_yu, K) at ω = ``x``: the 2 × 2 loop broken at both actuators (u = −L v) and K(jω)."""
        _, u_idx, y_idx, _ = self._idx
        s = 1j * np.asarray(x, float)
        k = self._K(s)
        return k[:, None, None] * self._plant(s)[:, y_idx][:, :, u_idx], k

    def loop_metrics(self) -> dict[str, float]:
        """Loop at a time (:func:`loop_set_metrics`), the multiloop disk margin and ‖K S‖∞ = sup σ̄(K (I + L)⁻¹)
        [kN per unit measured signal] of the exact loop."""
        w = np.logspace(-4, 4, 4001)
        out = loop_set_metrics(dict(zip(("front", "rear"), self.loops(w))), w)
        out["disk_margin_multiloop_alpha"] = multiloop_disk_margin(lambda x: self._loop_at_actuators(x)[0], w)[0]

        def ks(x: np.ndarray) -> np.ndarray:
            L, k = self._loop_at_actuators(x)
            return np.linalg.svd(k[:, None, None] * np.linalg.inv(np.eye(2)[None] + L), compute_uv=False)[:, 0] / 1e3

        out["control_sensitivity_peak"] = closed_loop_peak(ks, w)
        return out

    def assess(self, want: set[str]) -> dict[str, float] | None:
        """The metrics ``want`` (side-view keys), or ``None`` when the exact loop is unstable."""
        if getattr(self.controller, "alpha", 0.0) >= 2.0:
            raise ParameterError("n", self.controller.n, "n > 0.5 (integration order 1/n < 2) for exact evaluation")
        if self.rhp_zeros() != 0:
            return None
        values: dict[str, float] = {}
        defl, defl_err, loop = self.deflections()
        values["max_deflection_front_mm"], values["max_deflection_rear_mm"] = defl["front"], defl["rear"]
        values["max_deflection_mm"] = max(defl.values())
        values["max_deflection_abs_error_mm"] = defl_err
        approx_poles = loop.poles()
        acc, force, err = self.rms(approx_poles)
        keys = ("ride_quality_pct_g", "ride_quality_front_pct_g", "ride_quality_rear_pct_g",
                "ride_quality_bending_pct_g")
        values.update({k: to_pct_g(float(a)) for k, a in zip(keys, acc)})
        values["ride_quality_abs_error_pct_g"] = to_pct_g(err)
        values["actuator_force_rms_front_kn"], values["actuator_force_rms_rear_kn"] = (float(x) / 1e3 for x in force)
        values["actuator_force_rms_kn"] = float(np.max(force)) / 1e3
        if "min_damping_pct" in want:
            cands = approx_poles[np.abs(approx_poles.imag) > 1e-3 * np.abs(approx_poles)]
            exact = self.poles(cands)
            if exact.size:
                values["min_damping_pct"] = 100.0 * float(np.min(-exact.real / np.abs(exact)))
        values.update(self.loop_metrics())
        return values
