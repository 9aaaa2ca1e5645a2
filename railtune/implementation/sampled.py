"""Sampled-data assessment of a vertical vehicle with its digital controller (issue 17, item 2: first step).

The loop as it runs on the train: the measurement y is sampled every T = 1/f_s (just before the update, so a
direct feedthrough of the actuator force into y reads the previous command), optionally delayed one sample
(the computation), filtered by K(z) (:func:`railtune.implementation.digital.digital_controller`), and the command
u_k = −(K y)_k is held over [t_k, t_{k+1}) (zero-order hold). Everything is exact, nothing is the
fundamental-harmonic approximation:

* **Stability and damping**: the closed loop at the sampling instants, ξ_{k+1} = 𝔸 ξ_k (ξ: plant state, held
  command, controller state, delayed sample), Φ = e^{AT} and Γ = ∫₀ᵀ e^{Aτ}dτ B_u from one matrix exponential;
  ``min_damping_pct`` from the poles mapped back, s = ln(z)/T.
* **Ride quality**: the time-averaged variance of the cyclostationary body acceleration for white track velocity
  (intensity S₀/2, the one-sided level of :attr:`VerticalIrregularity.velocity_psd_level`): the steady
  covariance Σ of ξ at the instants from a discrete Lyapunov equation with the exact per-step noise covariance
  Q_d = ∫₀ᵀ e^{Aτ} B_w W B_wᵀ e^{Aᵀτ} dτ (Van Loan), then (1/T)∫₀ᵀ [M(τ) Σ M(τ)ᵀ + C_z Q(τ) C_zᵀ] dτ over one
  interval by Gauss–Legendre in τ (the integrand is analytic), the error estimated from a rule with half the
  nodes (``ride_quality_abs_error_pct_g``).
* **Deflection on the gradient**: on a sub-grid of ``substeps`` points per sample, by superposition
  (:func:`held_loop_outputs`): the track's open-loop response exact at every point (every knot a stepping point,
  on the grid or not) plus the held commands' response stepped exactly (ZOH).
* **‖S‖∞**: S = 1/(1 + K_d P_d) on the unit circle, P_d the sampled plant u_k → y_k (ZOH, the sampling convention
  and the delay included), on 4 000 log-spaced frequencies up to Nyquist; the gain / phase / disk margins, ‖T‖∞ and
  ‖K S‖∞ of the same L = K_d P_d (``loop``: :data:`railtune.lti.loop.RESPONSE_LOOP_KEYS`, as the continuous
  evaluator's);
* **N_MV** (``n_mv``, when asked): :func:`railtune.implementation.harmonic.sampled_n_mv`.

An anti-aliasing filter (``aa_hz``, ``aa_order``: an analog Butterworth between the measurement and the sampler,
:func:`antialias_filter`) joins the plant as further states, so every metric above includes it exactly.

As f_s grows every metric tends to the continuous design's (tested); a zero controller gives the continuous
open-loop values exactly (tested).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from railtune._scipy_lazy import butter, expm, matrix_balance, solve_discrete_lyapunov, sos2zpk
from railtune.comfort.ride_quality import to_pct_g
from railtune.errors import ParameterError, check_int, check_positive
from railtune.implementation.digital import DigitalController, SampleRateWarning, digital_controller
from railtune.implementation.harmonic import HybridLoop, gauss_legendre_01, hold_gain, sampled_n_mv
from railtune.lti.c2d import C2D_METHODS, at_most_nyquist
from railtune.lti.loop import RESPONSE_LOOP_KEYS, response_loop_metrics
from railtune.lti.statespace import StateSpace
from railtune.lti.timeresp import pwl_response, zoh_matrices
from railtune.params import Param
from railtune.track import GradientProfile, VerticalIrregularity

__all__ = ["SampledLoop", "sampled_loop", "interval_gramian", "lifted_loop", "ride_variance", "white_track",
           "gauss_legendre_01",
           "antialias_filter", "with_antialias", "sampled_metrics", "descending_rates", "lowest_sample_rate",
           "SAMPLED_METRICS", "STANDARD_RATES_HZ", "IMPLEMENTATION_PARAMS", "SampledMetrics", "assess_sampled",
           "sampled_plant_response", "steady_covariance", "hold_average", "discrete_min_damping_pct", "hold_gain",
           "held_loop_outputs", "stepping_options"]


@dataclass(frozen=True, eq=False)
class SampledLoop:
    """The closed loop at the sampling instants and what the metrics need (module docstring)."""

    digital: DigitalController
    A: np.ndarray            # continuous plant
    Bw: np.ndarray
    Bu: np.ndarray
    Cz: np.ndarray           # rows: body acceleration, deflection
    Dzu: np.ndarray
    Abig: np.ndarray         # ξ_{k+1} = Abig ξ_k + E (plant noise / input increment)
    F: np.ndarray            # u_k = F ξ_k
    n: int                   # plant states (first in ξ)
    delay: int
    Cy: np.ndarray           # the measurement y = C_y x + D_yu u
    Dyu: float
    Phi: np.ndarray          # e^{AT}
    Gam: np.ndarray          # ∫₀ᵀ e^{Aτ}dτ B_u

    @property
    def T(self) -> float:
        return 1.0 / self.digital.fs

    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.Abig)

    def stable(self) -> bool:
        return bool(np.all(np.abs(self.poles()) < 1.0 - 1e-12))


def interval_gramian(A: np.ndarray, BWB: np.ndarray, tau: float) -> np.ndarray:
    """∫₀^τ e^{As} BWBᵀ e^{Aᵀs} ds by Van Loan's block exponential; on a stiff plant (‖A‖₁τ > 4, e.g. a fast
    anti-aliasing filter, where the block's e^{−Aτ} would overflow) over τ/2^k and doubled k times,
    Q(2h) = Q(h) + e^{Ah} Q(h) e^{Aᵀh}."""
    n = A.shape[0]
    norm = float(np.max(np.sum(np.abs(A), axis=0))) * tau if n else 0.0
    k = max(0, math.ceil(math.log2(norm / 4.0))) if norm > 4.0 else 0
    h = tau / 2.0 ** k
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n], M[:n, n:], M[n:, n:] = -A, BWB, A.T
    E = expm(M * h)
    Q = E[n:, n:].T @ E[:n, n:]
    Phi = E[n:, n:].T                                     # e^{Ah}
    for _ in range(k):
        Q = Q + Phi @ Q @ Phi.T
        Phi = Phi @ Phi
    return 0.5 * (Q + Q.T)


def antialias_filter(aa_hz: float, order: int = 2) -> StateSpace:
    """The analog anti-aliasing filter before the sampler: Butterworth of ``order`` (1–8) with its −3 dB cut-off at
    ``aa_hz`` [Hz] (:func:`scipy.signal.butter`, analog), unit DC gain."""
    aa_hz = check_positive("aa_hz", aa_hz, "Hz")
    order = check_int("aa_order", order, 1)
    if order > 8:
        raise ParameterError("aa_order", order, "an integer in [1, 8]")
    z, p, k = butter(order, 2.0 * math.pi * aa_hz, analog=True, output="zpk")
    return StateSpace.from_zpk(z, p, float(k))


def with_antialias(A: np.ndarray, Bu: np.ndarray, Bw: np.ndarray, Cy: np.ndarray, Dyu: Any, Dyw: np.ndarray,
                   F: StateSpace | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Any]:
    """(A, B_u, B_w, C_y, D_yu) of the plant with the filter ``F`` between its measurement and the sampler
    (states: the plant's, then the filter's); unchanged when ``F`` is None. The filter is strictly proper or not:
    its feedthrough D_f carries into C_y and D_yu. One measurement: ``Cy`` (n,), ``Dyu`` a number; p measurements:
    ``Cy`` (p, n), ``Dyu`` (p, m), ``Dyw`` (p, q), one copy of the filter on each (its states in that order)."""
    if F is None:
        return A, Bu, Bw, Cy, Dyu
    if np.ndim(Cy) == 2:
        return _antialias_each(A, Bu, Bw, np.asarray(Cy, float), np.asarray(Dyu, float), np.asarray(Dyw, float), F)
    n, nf = A.shape[0], F.nstates
    bf, cf, df = F.B[:, 0], F.C[0], float(F.D[0, 0])
    Aa = np.zeros((n + nf, n + nf))
    Aa[:n, :n], Aa[n:, :n], Aa[n:, n:] = A, np.outer(bf, Cy), F.A
    Bua = np.vstack([Bu.reshape(n, -1), (bf * Dyu).reshape(nf, -1)])
    Bwa = np.vstack([Bw.reshape(n, -1), np.outer(bf, np.atleast_1d(Dyw))])
    return Aa, Bua, Bwa, np.concatenate([df * Cy, cf]), df * Dyu


def _antialias_each(A: np.ndarray, Bu: np.ndarray, Bw: np.ndarray, Cy: np.ndarray, Dyu: np.ndarray,
                    Dyw: np.ndarray, F: StateSpace) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                                             np.ndarray]:
    """:func:`with_antialias` of p measurements, one filter on each."""
    n, nf, p = A.shape[0], F.nstates, Cy.shape[0]
    bf, cf, df = F.B[:, 0], F.C[0], float(F.D[0, 0])
    N = n + p * nf
    Aa = np.zeros((N, N))
    Aa[:n, :n] = A
    Bua = np.vstack([Bu, np.zeros((p * nf, Bu.shape[1]))])
    Bwa = np.vstack([Bw, np.zeros((p * nf, Bw.shape[1]))])
    Ca = np.zeros((p, N))
    for i in range(p):
        rows = slice(n + i * nf, n + (i + 1) * nf)
        Aa[rows, :n], Aa[rows, rows] = np.outer(bf, Cy[i]), F.A
        Bua[rows], Bwa[rows] = np.outer(bf, Dyu[i]), np.outer(bf, Dyw[i])
        Ca[i, :n], Ca[i, rows] = df * Cy[i], cf
    return Aa, Bua, Bwa, Ca, df * Dyu


def sampled_loop(vehicle: Any, controller: Any, fs: float, method: str = "tustin", delay: int = 0,
                 prewarp_hz: float | None = None, aa_hz: float = 0.0, aa_order: int = 2,
                 digital: DigitalController | None = None, realisation: StateSpace | None = None) -> SampledLoop:
    """The sampled-data loop of a vertical ``vehicle`` (one actuator, one disturbance) with ``controller`` run at
    ``fs`` [Hz] by ``method``, ``delay`` samples of computation delay (0 or 1), an anti-aliasing Butterworth of
    ``aa_order`` at ``aa_hz`` before the sampler (0: none, :func:`antialias_filter`); ``digital``: this digital
    controller instead of discretising ``controller`` (e.g. its quantised coefficients); ``realisation``: K(z) as
    this state space (e.g. the cascade of sections the fixed-point code runs, whose nodes take its rounding)
    instead of the zero-pole-gain cascade."""
    delay = check_int("delay", delay, 0)
    if delay > 1:
        raise ParameterError("delay", delay, "0 or 1 sample")
    dc = digital or digital_controller(controller, fs, method, prewarp_hz, legacy=vehicle.legacy_sign_convention)
    zd, pd, kd = dc.discrete if dc.discrete is not None else sos2zpk(dc.sos)
    K = StateSpace.from_zpk(zd, pd, kd) if realisation is None else realisation   # K(z), positive (u = −K y)
    P = vehicle.state_space()
    act, dist = vehicle.actuators[0].name, vehicle.disturbances[0].name
    meas = vehicle.measured_signal(controller)
    iu, iw = P.input_index(act), P.input_index(dist)
    iy = P.output_index(meas)
    if P.D[iy, iw] != 0.0:
        raise ParameterError("measured", meas, "a measurement without direct feedthrough from the track input")
    rows = [P.output_index("zm_ddot"), P.output_index("deflection")]
    aa = antialias_filter(aa_hz, aa_order) if aa_hz else None
    A, Bu, Bw, Cy, Dyu = with_antialias(P.A, P.B[:, [iu]], P.B[:, [iw]], P.C[iy], float(P.D[iy, iu]),
                                        P.D[iy, [iw]], aa)
    Cz = np.hstack([P.C[rows], np.zeros((len(rows), A.shape[0] - P.A.shape[0]))])
    Phi, Gam = zoh_matrices(A, Bu, 1.0 / dc.fs)
    Abig, F = lifted_loop(Phi, Gam, Cy, Dyu, K, delay)
    return SampledLoop(dc, A, Bw, Bu, Cz, P.D[rows][:, [iu]], Abig, F, A.shape[0], delay, Cy, Dyu, Phi, Gam)


def lifted_loop(Phi: np.ndarray, Gam: np.ndarray, Cy: np.ndarray, Dyu: Any, K: StateSpace,
                delay: int) -> tuple[np.ndarray, np.ndarray]:
    """(𝔸, F): the loop at the sampling instants, ξ_{k+1} = 𝔸 ξ_k with ξ = [x, u_{k−1}, x_c, y_{k−1} (delay)],
    and the command u_k = F ξ_k, for the plant x_{k+1} = Φ x_k + Γ u_k, y_k = C_y x_k + D_yu u_{k−1} (sampled just
    before the update) and the discrete controller K (u = −K ỹ, ỹ the sample or, with ``delay``, the last one).

    One measurement and actuator: ``Cy`` (n,), ``Dyu`` a number, F (N,); p measurements and m actuators: ``Cy``
    (p, n), ``Dyu`` (p, m), K p inputs → m outputs, F (m, N) (ξ's blocks m, n_c and p·delay long)."""
    siso = np.ndim(Cy) == 1
    Cy2, Dyu2 = np.atleast_2d(Cy), np.atleast_2d(np.asarray(Dyu, float))
    n, m, p, nc = Phi.shape[0], Gam.shape[1], Cy2.shape[0], K.nstates
    N = n + m + nc + p * delay
    iu_prev, ic, iyp = slice(n, n + m), slice(n + m, n + m + nc), slice(n + m + nc, N)
    y_rows = np.zeros((p, N))                            # y_k = C_y x_k + D_yu u_{k−1}
    y_rows[:, :n], y_rows[:, iu_prev] = Cy2, Dyu2
    if delay:
        yin = np.zeros((p, N))
        yin[:, iyp] = np.eye(p)
    else:
        yin = y_rows
    F = np.zeros((m, N))                                 # u_k = −(C_c x_c + D_c ỹ_k)
    F[:, ic] = -K.C
    F -= K.D @ yin
    Abig = np.zeros((N, N))
    Abig[:n, :n] = Phi
    Abig[:n] += Gam @ F
    Abig[iu_prev] = F
    Abig[ic] = K.B @ yin
    Abig[ic, ic] += K.A
    if delay:
        Abig[iyp] = y_rows
    return Abig, (F[0] if siso else F)


def discrete_min_damping_pct(z: np.ndarray, fs: float) -> float:
    """The smallest damping ratio [%] of the discrete poles ``z`` mapped back, s = ln(z) f_s (non-oscillatory
    and zero poles left out; 100 when none is left)."""
    s = np.log(z[np.abs(z) > 0]) * fs
    osc = s[np.abs(s) > 1e-9]
    return float(100.0 * np.min(-osc.real / np.abs(osc))) if osc.size else 100.0


def white_track(vehicle: Any, irregularity: VerticalIrregularity | None) -> VerticalIrregularity:
    """The track of a sampled-data ride quality: ``irregularity`` (default: the white track at the vehicle's
    speed), which must be white (the Lyapunov form takes white track velocity)."""
    irregularity = VerticalIrregularity(speed=getattr(vehicle, "speed", 55.0)) if irregularity is None \
        else irregularity
    irregularity.require_white("the sampled-data ride quality")
    return irregularity


def ride_variance(loop: SampledLoop, W: float, order: int) -> float:
    """The time-averaged variance of the body acceleration for white track velocity of intensity ``W`` (module
    docstring: Lyapunov at the instants, Gauss–Legendre of ``order`` over the hold interval)."""
    T, n = loop.T, loop.n
    BWB = W * (loop.Bw @ loop.Bw.T)
    N = loop.Abig.shape[0]
    G = np.zeros((N, N))
    G[:n, :n] = interval_gramian(loop.A, BWB, T)
    Sigma = steady_covariance(loop.Abig, G)
    cz = loop.Cz[0]
    return hold_average(loop, Sigma, loop.F, order, lambda tau, g: cz @ interval_gramian(loop.A, BWB, tau) @ cz)


def steady_covariance(Abig: np.ndarray, G: np.ndarray) -> np.ndarray:
    """Σ = 𝔸 Σ 𝔸ᵀ + G, the steady covariance at the instants, solved on the balanced 𝔸 (an exact diagonal
    similarity, powers of two: the entries span 1e-12 … 1e4)."""
    Ab, (t, _) = matrix_balance(Abig, permute=False, separate=True)
    return t[:, None] * solve_discrete_lyapunov(Ab, G / np.outer(t, t), method="bilinear") * t[None, :]


def hold_average(loop: SampledLoop, Sigma: np.ndarray, F: np.ndarray, order: int,
                 extra: Callable[[float, float], float]) -> float:
    """(1/T)∫₀ᵀ Var z(t_k + τ) dτ by Gauss–Legendre of ``order``, z the body acceleration: z(τ) = c_z (e^{Aτ} x_k +
    Γ(τ) u_k) + d_z u_k, u_k = F ξ_k with ξ_k of covariance ``Sigma`` (x_k its first n entries), plus
    ``extra(τ, g)``: the variance of what is independent of ξ_k (g = c_z Γ(τ) + d_z, the held command's gain)."""
    T, n = loop.T, loop.n
    cz, dz = loop.Cz[0], float(loop.Dzu[0, 0])
    x, w = gauss_legendre_01(order)
    total = 0.0
    for xi, wi in zip(x, w):
        tau = xi * T
        E, Gt = zoh_matrices(loop.A, loop.Bu, tau)
        g = float(cz @ Gt[:, 0] + dz)
        M = g * F
        M[:n] += cz @ E
        total += wi * (M @ Sigma @ M + extra(tau, g))
    return float(total)


def _deflection_peak(loop: SampledLoop, gradient: GradientProfile, substeps: int, t_end: float) -> float:
    """max |deflection| of the hybrid loop on the gradient (:func:`held_loop_outputs`, ``substeps`` per sample)."""
    steps = int(math.ceil(t_end / loop.T))
    y = held_loop_outputs(loop.A, loop.Bw, loop.Bu, loop.Cz[1:2], loop.Dzu[1:2], loop.Abig, loop.F[None],
                          loop.Phi, loop.Gam, loop.T, substeps, steps, *gradient.velocity_knots())
    return float(np.max(np.abs(y)))


def stepping_options(substeps: int, duration_s: float) -> tuple[int, float]:
    """The checked sub-grid points per sample (≥ 1) and run length [s] (finite, > 0) of the gradient's stepping."""
    return check_int("substeps", substeps, 1), check_positive("duration_s", duration_s, "s")


def held_loop_outputs(A: np.ndarray, Bw: np.ndarray, Bu: np.ndarray, Co: np.ndarray, Do: np.ndarray,
                      Abig: np.ndarray, F: np.ndarray, Phi: np.ndarray, Gam: np.ndarray, T: float, substeps: int,
                      steps: int, t_knots: np.ndarray, u_knots: np.ndarray) -> np.ndarray:
    """Outputs C_o x + D_o u (``steps`` · ``substeps``, p) of the sampled-data loop (𝔸, F: :func:`lifted_loop`
    on the plant A, B_u held over T; the plant's state first in ξ) at t = i T/substeps from rest, driven at B_w by
    the piecewise-linear input through (``t_knots``, ``u_knots``) (held after the last knot), by superposition:
    the open-loop response to the input exact on the sub-grid (:func:`railtune.lti.pwl_response`: every knot a
    stepping point, wherever it falls), plus the response to the held commands stepped exactly (ZOH), the
    controller updated from the total state at each instant."""
    n, h = A.shape[0], T / substeps
    grid = np.arange(steps * substeps) * h
    track_y, track_x = pwl_response(StateSpace(A, Bw, Co, np.zeros((Co.shape[0], Bw.shape[1]))), t_knots, u_knots,
                                    grid)
    Ph, Gh = zoh_matrices(A, Bu, h)
    m = Bu.shape[1]
    Ms, Ns = np.empty((substeps, Co.shape[0], n)), np.empty((substeps, Co.shape[0], m))
    P, G = np.eye(n), np.zeros((n, m))
    for i in range(substeps):                            # the outputs at t_k + i h from x_k and the held u_k
        Ms[i], Ns[i] = Co @ P, Co @ G + Do
        P, G = Ph @ P, Ph @ G + Gh
    out = track_y.copy()
    xi = np.zeros(Abig.shape[0])
    x = np.zeros(n)                                      # the held commands' part of the plant state
    for k in range(steps):
        j = k * substeps
        xi[:n] = x + track_x[j]                          # the instant's total state: what the controller samples
        u = F @ xi
        out[j:j + substeps] += Ms @ x + Ns @ u
        xi = Abig @ xi
        x = Phi @ x + Gam @ u
    return out


#: The metrics of :func:`sampled_metrics` (the vertical evaluation's keys).
SAMPLED_METRICS = ("ride_quality_pct_g", "max_deflection_mm", "min_damping_pct", "sensitivity_peak")
#: Sample rates :func:`lowest_sample_rate` tries [Hz] (the usual control-unit rates).
STANDARD_RATES_HZ = (25.0, 50.0, 100.0, 200.0, 250.0, 500.0, 1000.0, 2000.0, 5000.0)


def sampled_metrics(vehicle: Any, controller: Any, fs: float, method: str = "tustin", delay: int = 0,
                    irregularity: VerticalIrregularity | None = None, gradient: GradientProfile | None = None,
                    prewarp_hz: float | None = None, order: int = 24, substeps: int = 8,
                    duration_s: float = 10.0, only: tuple[str, ...] = SAMPLED_METRICS, aa_hz: float = 0.0,
                    aa_order: int = 2) -> dict[str, Any]:
    """Ride quality [%g] (with its quadrature error), max deflection on the gradient [mm], min damping [%],
    ‖S‖∞ and stability of the sampled-data loop (module docstring); ``None`` metrics when unstable; ``only``
    the metrics asked for."""
    substeps, duration_s = stepping_options(substeps, duration_s)
    order = check_int("order", order, 2)
    for key in only:
        if key not in (*SAMPLED_METRICS, "n_mv", "loop"):
            raise ParameterError("only", key, "names among " + ", ".join((*SAMPLED_METRICS, "n_mv", "loop")))
    irregularity = white_track(vehicle, irregularity)
    gradient = GradientProfile() if gradient is None else gradient
    loop = sampled_loop(vehicle, controller, fs, method, delay, prewarp_hz, aa_hz, aa_order)
    out: dict[str, Any] = {"stable": loop.stable(), "fs_hz": loop.digital.fs, "method": method, "delay": delay,
                           "aa_hz": aa_hz}
    if not out["stable"]:
        return {**out, "ride_quality_pct_g": None, "ride_quality_abs_error_pct_g": None, "max_deflection_mm": None,
                "min_damping_pct": None, "sensitivity_peak": None, "n_mv": None,
                **dict.fromkeys(RESPONSE_LOOP_KEYS)}
    if "ride_quality_pct_g" in only:
        W = irregularity.velocity_psd_level / 2.0
        rq = to_pct_g(math.sqrt(max(ride_variance(loop, W, order), 0.0)))
        out["ride_quality_pct_g"] = rq
        coarse = to_pct_g(math.sqrt(max(ride_variance(loop, W, order // 2), 0.0)))
        out["ride_quality_abs_error_pct_g"] = abs(rq - coarse)
    if "max_deflection_mm" in only:
        out["max_deflection_mm"] = 1e3 * _deflection_peak(loop, gradient, substeps, duration_s)
    if "min_damping_pct" in only:
        out["min_damping_pct"] = discrete_min_damping_pct(loop.poles(), loop.digital.fs)
    if "sensitivity_peak" in only:
        out["sensitivity_peak"] = _sensitivity_peak(loop)
    if "loop" in only:
        out.update(_loop_metrics(loop))
    if "n_mv" in only:                     # the body acceleration's N_MV (harmonic.sampled_n_mv)
        hybrid = HybridLoop(loop.A, loop.Bu, loop.Abig, loop.F[None], loop.Cz[:1], loop.Dzu[:1], loop.digital.fs)
        b = loop.Bw[:, 0].astype(complex)
        out["n_mv"] = sampled_n_mv(hybrid, lambda f: np.broadcast_to(b, (len(f), b.size)),
                                   irregularity.velocity_psd)[0]
    return out


def lowest_sample_rate(vehicle: Any, controller: Any, continuous: float, metric: str = "ride_quality_pct_g",
                       tolerance: float = 0.01, rates: tuple[float, ...] = STANDARD_RATES_HZ,
                       **options: Any) -> tuple[float | None, dict[float, float | None]]:
    """The lowest of ``rates`` [Hz] from which on (every higher rate too) the sampled-data ``metric`` is within
    ``tolerance`` (relative) of its ``continuous`` value, and the metric at every rate (``None``: unstable);
    ``(None, ...)`` when even the highest rate is not within it. ``options`` go to :func:`sampled_metrics`."""
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise ParameterError("tolerance", tolerance, "a finite number > 0")
    if metric not in SAMPLED_METRICS:
        raise ParameterError("metric", metric, "one of " + ", ".join(SAMPLED_METRICS))
    return descending_rates(rates, lambda fs: sampled_metrics(vehicle, controller, fs, only=(metric,),
                                                              **options).get(metric),
                            lambda v: v is not None and abs(v / continuous - 1.0) <= tolerance)


def descending_rates(rates: Any, evaluate: Any, within: Any) -> tuple[float | None, dict[float, Any]]:
    """The lowest of ``rates`` from which on every higher rate is ``within`` (a predicate on ``evaluate(fs)``),
    and the values at every rate tried, from the top down, stopping at the first miss: the one search of every
    lowest-rate finder (sample-rate warnings silenced: the search asks for low rates on purpose)."""
    values: dict[float, Any] = {}
    lowest = None
    for fs in sorted(rates, reverse=True):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SampleRateWarning)
            values[fs] = evaluate(fs)
        if not within(values[fs]):
            break
        lowest = fs
    return lowest, dict(sorted(values.items()))


def _sensitivity_peak(loop: SampledLoop) -> float:
    """max |1/(1 + K_d P̃_d)| on the unit circle: P̃_d = [C_y (zI − Φ)⁻¹ Γ + D_yu z⁻¹] z^{−delay}."""
    fs = loop.digital.fs
    w = np.geomspace(1e-3, math.pi * fs * 0.999, 4000)
    z = np.exp(1j * w / fs)
    Pd = sampled_plant_response(loop.Phi, loop.Gam, loop.Cy, loop.Dyu, z) * z ** (-loop.delay)
    return float(np.max(np.abs(1.0 / (1.0 + loop.digital.freqresp(w) * Pd))))


def _loop_metrics(loop: SampledLoop) -> dict[str, float]:
    """Gain / phase / disk margins, ‖T‖∞ and ‖K S‖∞ [kN per unit measured signal, as the continuous evaluator] of
    L = K(z) z^{−d} P_d(z) on the unit circle (:func:`railtune.lti.loop.response_loop_metrics`), 4 000 frequencies
    up to just below Nyquist; beyond it the value at Nyquist (the limit ω → ∞ of a discrete loop)."""
    fs = loop.digital.fs
    w = np.geomspace(1e-3, 0.9999 * math.pi * fs, 4000)

    def K(x: np.ndarray) -> np.ndarray:
        x = at_most_nyquist(x, fs)
        return loop.digital.freqresp(x) * np.exp(-1j * x / fs) ** loop.delay

    def L(x: np.ndarray) -> np.ndarray:
        x = at_most_nyquist(x, fs)
        return K(x) * sampled_plant_response(loop.Phi, loop.Gam, loop.Cy, loop.Dyu, np.exp(1j * x / fs))

    return response_loop_metrics(L, w, lambda x: K(x) / 1e3)


def sampled_plant_response(Phi: np.ndarray, Gam: np.ndarray, C: np.ndarray, D: Any, z: np.ndarray) -> np.ndarray:
    """P_d(z) = C (zI − Φ)⁻¹ Γ + D z⁻¹ of a ZOH-sampled plant (Φ = e^{AT}, Γ = ∫₀ᵀ e^{Aτ}dτ B) at the points ``z``:
    the measurement is taken just before the update, so a feedthrough reads the previous command — the convention
    of the loop at the instants (:func:`lifted_loop`). SISO: ``C`` (n,), ``D`` a number, (len(z),); MIMO: ``C``
    (p, n), ``D`` (p, m), ``Gam`` (n, m), (len(z), p, m)."""
    n = Phi.shape[0]
    R = z[:, None, None] * np.eye(n)[None] - Phi[None]
    if np.ndim(C) == 2:
        X = np.linalg.solve(R, np.broadcast_to(Gam.astype(complex), (len(z), *Gam.shape)))
        return np.einsum("pn,wnm->wpm", C, X) + np.asarray(D)[None] / z[:, None, None]
    X = np.linalg.solve(R, np.broadcast_to(Gam.astype(complex), (len(z), n, 1)))[:, :, 0]
    return X @ C + D / z


#: The implementation parameters ``railtune assess … --set fs=500 c2d=tustin delay=1`` takes (spec layer).
IMPLEMENTATION_PARAMS: tuple[Param, ...] = (
    Param("fs", 0.0, "Hz", "sample rate of the digital controller (0: the continuous design)", "issue 17", low=0.0),
    Param("c2d", "tustin", "-", "discretisation of the controller", "issue 17", kind="choice", choices=C2D_METHODS),
    Param("delay", 0, "-", "computation delay [samples]", "issue 17", low=0, high=1, kind="int"),
    Param("prewarp_hz", 0.0, "Hz", "Tustin prewarp frequency (0: none)", "issue 17", low=0.0),
    Param("aa_hz", 0.0, "Hz", "cut-off of the anti-aliasing Butterworth before the sampler (0: none)", "issue 17",
          low=0.0),
    Param("aa_order", 2, "-", "order of the anti-aliasing Butterworth", "issue 17", low=1, high=8, kind="int"),
)


@dataclass(frozen=True)
class SampledMetrics:
    """:func:`sampled_metrics` of one design point, in the vertical evaluation's JSON order."""

    values: dict[str, Any]

    def __getattr__(self, name: str) -> Any:
        try:
            return self.values[name]
        except KeyError as exc:
            raise AttributeError(name) from exc

    def as_dict(self) -> dict[str, Any]:
        """The contract keys of ``railtune assess`` (:data:`railtune.metrics.METRIC_KEYS`), then ``n_mv`` (``None``
        unless asked) and the loop metrics (:data:`railtune.lti.loop.RESPONSE_LOOP_KEYS`), the sample rate, method,
        delay and the quadrature error."""
        v = self.values
        keys = ("ride_quality_pct_g", "max_deflection_mm", "min_damping_pct", "sensitivity_peak", "stable")
        return {**{k: v.get(k) for k in keys}, "n_mv": v.get("n_mv"), **{k: v.get(k) for k in RESPONSE_LOOP_KEYS},
                "fs_hz": v["fs_hz"], "c2d": v["method"],
                "delay": v["delay"], "ride_quality_abs_error_pct_g": v.get("ride_quality_abs_error_pct_g"),
                "aa_hz": v.get("aa_hz", 0.0)}


def assess_sampled(evaluator: Any, controller: Any, fs: float, c2d: str = "tustin", delay: int = 0,
                   prewarp_hz: float = 0.0, aa_hz: float = 0.0, aa_order: int = 2,
                   comfort: bool = False) -> SampledMetrics:
    """The sampled-data metrics of ``controller`` on a vertical ``evaluator``'s vehicle, gradient and track; N_MV
    with ``comfort`` (``railtune assess`` asks; tables do not pay for it)."""
    if getattr(evaluator, "band_hz", None) is not None:
        raise ParameterError("rq_band", evaluator.band_hz, "no band for the sampled-data ride quality (exact H2)")
    if controller is None:
        raise ParameterError("fs", fs, "0 for the passive vehicle (it has no digital controller)")
    return SampledMetrics(sampled_metrics(evaluator.vehicle, controller, fs, c2d, delay, evaluator.irregularity,
                                          evaluator.gradient, prewarp_hz or None, aa_hz=aa_hz, aa_order=aa_order,
                                          only=(*SAMPLED_METRICS, "loop", *(("n_mv",) if comfort else ()))))
