"""Sampled-data assessment of the tilt vehicle with its digital controller (issue 17, item 2).

The loop as it runs: y_ecd sampled every T = 1/f_s (it has no feedthrough from δ_ti, so the sample is
unambiguous), optionally one sample of computation delay, K(z), the command δ_ti held over the interval (ZOH).
Every tilt metric of :class:`~railtune.metrics.tilt_evaluator.TiltEvaluator` is computed for that loop, exactly:

* **stability**: the loop at the sampling instants (:func:`railtune.implementation.sampled.lifted_loop`);
* **curve** (P_CT, peaks, r.m.s. deviations, ITAE/IAE): by superposition — the open-loop response of the full
  model to the curve's piecewise-linear inputs, exact on the grid (:func:`railtune.lti.pwl_response`), plus the
  response to the held command, stepped exactly (ZOH) on a grid of m = ⌈T/dt⌉ points per sample; the same curve
  metrics on that grid (the evaluator's, :meth:`TiltEvaluator._curve_metrics`, on a grid of step T/m);
* **ride quality**: for a stationary lateral irregularity the sampled loop's passenger acceleration is
  cyclostationary; its time-averaged weighted variance is, per input frequency ω (the uniform-sampling lemma:
  u_k = U e^{jωkT} held gives the components H₀(jν_l)/T · U e^{jν_l t} at ν_l = ω + l ω_s),

      |W(jω)|² |P_ay + P_au H₀(jω)/T · U|² + Σ_{l≠0} |W(jν_l) P_au(jν_l) H₀(jν_l)/T|² |U|²,
      U = −K(z) z^{−d} P_ey / (1 + K(z) z^{−d} P_d(z)),  z = e^{jωT},  H₀(s) = (1 − e^{−sT})/s,

  P_d the ZOH-sampled channel δ_ti → y_ecd; the same quadrature nodes as the continuous ride quality, aliases
  |l| ≤ ``aliases``, the error the sum of the two quadrature rules' difference and the change from half the
  aliases (``ride_quality_abs_error_pct_g``);
* **margins, ‖S‖∞, bandwidth**: on the unit circle, L = K(z) z^{−d} P_d(z) with P_d the ZOH-sampled loop plant
  (the design plant eq. (6) or the model's channel, as the continuous evaluator), on 4 000 frequencies up to
  Nyquist (a phase crossover at Nyquist itself, where L is real, is the limit ω → ∞ of the margins); ‖W_δ T‖∞
  (a continuous-time multiplicative-uncertainty weight) is not defined here (null);
* **N_MV** (when asked): W_d on the passenger lateral acceleration's time-averaged spectrum per output frequency,
  the same lemma read by output frequency (:func:`_n_mv`).

An anti-aliasing Butterworth (``aa_hz``, ``aa_order``, :func:`railtune.implementation.sampled.antialias_filter`)
between y_ecd and the sampler joins the model as further states, in every metric above.

As f_s grows every metric tends to the continuous design's (tested).
"""

from __future__ import annotations

import copy
import dataclasses
import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from railtune._scipy_lazy import sos2zpk
from railtune.comfort.en12299 import N_MV_GRID_HZ, n_mv_from_psd
from railtune.comfort.ride_quality import to_pct_g
from railtune.comfort.weighting import weighting_filter
from railtune.errors import ParameterError, check_int
from railtune.implementation.digital import DigitalController, SampleRateWarning, digital_controller
from railtune.implementation.fixedpoint import quantisations
from railtune.implementation.sampled import (
    STANDARD_RATES_HZ,
    antialias_filter,
    descending_rates,
    hold_gain,
    lifted_loop,
    sampled_plant_response,
    with_antialias,
)
from railtune.lti import StateSpace, pwl_response
from railtune.lti.margins import bandwidth_from_sensitivity, loop_margins, sensitivity_peak
from railtune.lti.statespace import series
from railtune.lti.timeresp import zoh_matrices
from railtune.metrics.tilt_evaluator import TILT_EXTRA_KEYS, TILT_METRIC_KEYS, TiltEvaluator
from railtune.metrics.tilt_precedence import is_command_driven

__all__ = ["sampled_tilt_metrics", "SampledTiltMetrics", "on_grid", "aliased_power", "assess_sampled_tilt",
           "lowest_tilt_rate", "smallest_tilt_word", "TILT_IMPLEMENTATION_METRICS"]

#: The metrics the implementation search holds within tolerance (P_CT standing and ride quality).
TILT_IMPLEMENTATION_METRICS = ("pct_standing", "ride_quality_pct_g")


def on_grid(evaluator: TiltEvaluator, step: float) -> TiltEvaluator:
    """A copy of ``evaluator`` whose curve grid has exactly the step ``step`` [s] (the curve's knots stepped, not
    aligned): the sampled loop's grid, m points per sample period."""
    ev = copy.copy(evaluator)
    ev.dt = step
    ev._forced_step = step
    ev._curve_grid()
    return ev


@dataclass(frozen=True, eq=False)
class _Channel:
    """The full model with the anti-aliasing filter (if any) between y_ecd and the sampler: states the model's
    then the filter's; outputs y_ecd, ÿ_vm, roll gyro (the evaluator's) and the sampled measurement (row 3)."""

    A: np.ndarray
    Bu: np.ndarray
    Bw: np.ndarray
    C: np.ndarray
    Du: np.ndarray
    Dw: np.ndarray
    filter: StateSpace | None


def _channel(ev: TiltEvaluator, aa_hz: float, aa_order: int) -> _Channel:
    F = antialias_filter(aa_hz, aa_order) if aa_hz else None
    ie = ev.ie
    A, Bu, Bw, Cy, Dyu = with_antialias(ev.A, ev.Bu.reshape(-1, 1), ev.Bw, ev.Cc[ie], float(ev.Duc[ie]),
                                        ev.Dwc[ie], F)
    nf = A.shape[0] - ev.A.shape[0]
    df = 1.0 if F is None else float(F.D[0, 0])
    C = np.vstack([np.hstack([ev.Cc, np.zeros((ev.Cc.shape[0], nf))]), Cy[None, :]])
    return _Channel(A, Bu[:, 0], Bw, C, np.append(ev.Duc, Dyu), np.vstack([ev.Dwc, df * ev.Dwc[ie][None, :]]), F)


def _discrete_plant(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: float, T: float, z: np.ndarray) -> np.ndarray:
    """:func:`railtune.implementation.sampled.sampled_plant_response` of the SISO plant (A, B, C, D) held over T."""
    Phi, Gam = zoh_matrices(A, B.reshape(-1, 1), T)
    return sampled_plant_response(Phi, Gam, C, D, z)


def _loop_plant_ss(ev: TiltEvaluator) -> StateSpace:
    lp = ev.loop_plant
    if lp.ss is not None:
        return lp.ss
    if lp.zpk is not None:
        return StateSpace.from_zpk(lp.zpk.zeros, lp.zpk.poles, lp.zpk.gain.real)
    raise ParameterError("loop_plant", lp.label, "a loop plant with a state-space or zero-pole-gain form (the "
                         "sampled-data margins discretise it)")


def aliased_power(w: np.ndarray, P_aw: np.ndarray, P_au: Any, P_ew: np.ndarray, Pd: np.ndarray, Kz: np.ndarray,
                  fs: float, aliases: int, weight: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """Time-averaged power of the output a of a sampled-data loop per unit input component at each ω of ``w``
    (module docstring, the uniform-sampling lemma), with |l| ≤ ``aliases`` and with half as many (the truncation
    estimate): ``P_aw``, ``P_ew`` the continuous responses input → output and → measurement at ``w``; ``P_au`` a
    function ν ↦ response actuator → output; ``Pd`` the ZOH-sampled plant and ``Kz`` K(z) z^{−d} at z = e^{jωT};
    ``weight`` a function ν ↦ |W(jν)|² of the output weighting (default 1)."""
    T = 1.0 / fs
    weight = weight or (lambda nu: np.ones(np.shape(nu)))
    h0 = hold_gain(fs)
    U = -Kz * P_ew / (1.0 + Kz * Pd)
    direct = np.abs(P_aw + P_au(w) * h0(w) * U) ** 2 * weight(w)
    out = []
    for L in (aliases, aliases // 2):
        ls = np.array([k for k in range(-L, L + 1) if k != 0], float)
        nu = np.abs(w[:, None] + ls[None, :] * 2.0 * math.pi / T)     # |response| at −ν is that at ν
        resp = P_au(nu.ravel()).reshape(nu.shape)
        out.append(direct + np.sum(np.abs(resp * h0(nu)) ** 2 * weight(nu.ravel()).reshape(nu.shape), axis=1)
                   * np.abs(U) ** 2)
    return out[0], out[1]


def _ride_quality(ev: TiltEvaluator, ch: _Channel, dc: Any, delay: int, aliases: int) -> tuple[float, float, float]:
    T = 1.0 / dc.fs
    w = ev.rq_w
    W = weighting_filter(ev.weighting) if isinstance(ev.weighting, str) else ev.weighting

    def weight(nu: np.ndarray) -> np.ndarray:
        return np.abs(W.freqresp(np.asarray(nu, float).ravel())[:, 0, 0]) ** 2

    base = ev.rq_weight / weight(w)
    z = np.exp(1j * w * T)
    Pd = _discrete_plant(ch.A, ch.Bu, ch.C[3], float(ch.Du[3]), T, z)
    Kz = dc.freqresp(w) * z ** (-delay)
    P_au = ev.vehicle.state_space(tilting=True).select(inputs="delta_ti", outputs="accel_passenger")
    P_ey = ev.P_ey if ch.filter is None else ev.P_ey * ch.filter.freqresp(w)[:, 0, 0]
    power, half = aliased_power(w, ev.P_ay, lambda nu: P_au.freqresp(nu)[:, 0, 0], P_ey, Pd, Kz, dc.fs, aliases,
                                weight)
    k = ev.rq_split

    def rq(p: np.ndarray, part: slice) -> float:
        return to_pct_g(math.sqrt(max(float(np.sum(base[part] * p[part])), 0.0)))

    fine, coarse, trunc = rq(power, slice(k, None)), rq(power, slice(0, k)), rq(half, slice(k, None))
    return fine, abs(fine - coarse) + abs(fine - trunc), 100.0 * (fine / ev.rq0 - 1.0)


def _n_mv(ev: TiltEvaluator, ch: _Channel, dc: Any, delay: int, aliases: int) -> float:
    """EN 12299 N_MV of the passenger lateral acceleration of the sampled loop: W_d on its time-averaged spectrum
    per output frequency ν (:class:`~railtune.metrics.tilt_comfort.LateralNmv`'s grid and χ² rule),

        |P_ay + P_au H₀/T · U|² S(ν) + |P_au H₀/T|² Σ_{0<|l|≤aliases} |U(ν − l ω_s)|² S(|ν − l ω_s|),

    U(ω) = −K(z) z^{−d} P_ey / (1 + K(z) z^{−d} P_d(z)) the held command per unit track component at the input
    frequency ω (|U(−ω)| = |U(ω)|), S the lateral irregularity's displacement PSD (module docstring's lemma);
    ``aliases``: 1 + ⌈200 Hz / f_s⌉ (every input below 200 Hz beyond the band, as
    :func:`railtune.implementation.harmonic.sampled_n_mv`)."""
    nm = ev.lateral_nmv()
    T = 1.0 / dc.fs
    P = ev.vehicle.state_space(tilting=True)
    P_ey = P.select(inputs="y0", outputs="y_ecd")
    if ch.filter is not None:
        P_ey = series(P_ey, ch.filter)

    def command(w: np.ndarray) -> np.ndarray:
        z = np.exp(1j * w * T)
        Kz = dc.freqresp(w) * z ** (-delay)
        Pd = _discrete_plant(ch.A, ch.Bu, ch.C[3], float(ch.Du[3]), T, z)
        return -Kz * P_ey.freqresp(w)[:, 0, 0] / (1.0 + Kz * Pd)

    w = nm.w
    gain = nm.P[3] * hold_gain(dc.fs)(w)                 # P_au H₀/T at the output frequency
    S = ev.irregularity.displacement_psd
    power = np.abs(nm.P[2] + gain * command(w)) ** 2 * S(w / (2 * math.pi))
    for l in [k for k in range(-aliases, aliases + 1) if k != 0]:
        wi = np.abs(w - l * 2 * math.pi * dc.fs)
        ok = wi > 0.0                                    # an input at DC carries nothing (S ~ f⁻³ but U ~ ω²)
        power[ok] += np.abs(gain[ok]) ** 2 * np.abs(command(wi[ok])) ** 2 * S(wi[ok] / (2 * math.pi))
    Wd2 = np.abs(weighting_filter("en12299_wd").freqresp(w)[:, 0, 0]) ** 2
    return n_mv_from_psd(N_MV_GRID_HZ, y=np.concatenate([[0.0], power * Wd2]))


def _curve(ev: TiltEvaluator, ch: _Channel, K: StateSpace, fs: float, delay: int) -> tuple[dict[str, float], int]:
    T = 1.0 / fs
    m = max(1, int(math.ceil(T / ev.dt - 1e-9)))
    grid = on_grid(ev, T / m)
    A, Bu, Cc, Duc = ch.A, ch.Bu.reshape(-1, 1), ch.C, ch.Du
    y = pwl_response(StateSpace(A, ch.Bw, Cc, ch.Dw), grid.tk, grid.uk, grid.t)[0]   # the track, δ_ti = 0
    Ph, Gh = zoh_matrices(A, Bu, T / m)
    n = A.shape[0]
    Ms, Ns = np.empty((m, 4, n)), np.empty((m, 4))
    P, G = np.eye(n), np.zeros(n)
    for i in range(m):
        Ms[i], Ns[i] = Cc @ P, Cc @ G + Duc
        P, G = Ph @ P, Ph @ G + Gh[:, 0]
    PhiT, GamT = P, G                                   # e^{AT} and ∫₀ᵀ e^{Aτ}dτ B_u
    x, xc, y_prev = np.zeros(n), np.zeros(K.nstates), 0.0
    Ka, Kb, Kc, Kd = K.A, K.B[:, 0], K.C[0], float(K.D[0, 0])
    ce, de = Cc[3], float(Duc[3])
    u = 0.0
    for k in range(int(math.ceil(grid.n / m))):
        j = k * m
        y_k = float(y[j, 3] + ce @ x + de * u)         # sampled just before the update (u: the previous command)
        y_in = y_prev if delay else y_k
        u = -(float(Kc @ xc) + Kd * y_in)
        xc = Ka @ xc + Kb * y_in
        y_prev = y_k
        rows = min(m, grid.n - j)
        y[j:j + rows] += Ms[:rows] @ x + Ns[:rows] * u
        x = PhiT @ x + GamT * u
    return grid._curve_metrics(y[:, :3], {})[0], m


@dataclass(frozen=True)
class SampledTiltMetrics:
    """:func:`sampled_tilt_metrics` of one design point, in the tilt JSON order."""

    values: dict[str, Any]

    def as_dict(self) -> dict[str, Any]:
        """The tilt contract keys (:data:`TILT_METRIC_KEYS`), ``n_mv`` (null unless asked), then the sample rate,
        method, delay, the grid's points per sample, the ride quality's error bound, the anti-aliasing corner and
        whether the sampled loop around the loop plant (eq. (6)) is stable (null when unstable or the loop was not
        asked)."""
        v = self.values
        return {**{k: v.get(k) for k in (*TILT_METRIC_KEYS, *TILT_EXTRA_KEYS)}, "fs_hz": v["fs_hz"],
                "c2d": v["method"], "delay": v["delay"], "substeps": v.get("substeps"),
                "ride_quality_abs_error_pct_g": v.get("ride_quality_abs_error_pct_g"), "aa_hz": v.get("aa_hz", 0.0),
                "design_plant_closed_loop_stable": v.get("design_plant_closed_loop_stable")}


def sampled_tilt_metrics(evaluator: TiltEvaluator, controller: Any, fs: float, method: str = "tustin",
                         delay: int = 0, prewarp_hz: float | None = None, aliases: int = 40,
                         only: tuple[str, ...] = ("curve", "rq", "loop"),
                         digital: DigitalController | None = None, aa_hz: float = 0.0,
                         aa_order: int = 2) -> dict[str, Any]:
    """The tilt metrics of ``controller`` run at ``fs`` [Hz] on ``evaluator``'s vehicle, curve and track (module
    docstring); ``None`` metrics when the sampled loop is unstable; ``only`` the groups asked for (``comfort``:
    N_MV, :func:`_n_mv`). ``digital``:
    this digital controller instead of discretising ``controller`` (e.g. quantised coefficients)."""
    if controller is None or is_command_driven(controller):
        raise ParameterError("fs", fs, "0 for the non-tilting vehicle and tilt with precedence (the sampled-data "
                             "assessment covers the feedback controllers K(s))")
    delay = check_int("delay", delay, 0)
    if delay > 1:
        raise ParameterError("delay", delay, "0 or 1 sample")
    aliases = check_int("aliases", aliases, 2)
    dc = digital or digital_controller(controller, fs, method, prewarp_hz, legacy="K")
    K = StateSpace.from_zpk(*(dc.discrete if dc.discrete is not None else sos2zpk(dc.sos)))
    T = 1.0 / dc.fs
    ch = _channel(evaluator, aa_hz, aa_order)
    PhiT, GamT = zoh_matrices(ch.A, ch.Bu.reshape(-1, 1), T)
    Abig, _ = lifted_loop(PhiT, GamT, ch.C[3], float(ch.Du[3]), K, delay)
    out: dict[str, Any] = {"fs_hz": dc.fs, "method": method, "delay": delay, "aa_hz": aa_hz,
                           "stable": bool(np.all(np.abs(np.linalg.eigvals(Abig)) < 1.0 - 1e-12))}
    if not out["stable"]:
        return out
    if "curve" in only:
        curve, out["substeps"] = _curve(evaluator, ch, K, dc.fs, delay)
        out.update(curve)
    if "rq" in only:
        rq, err, deg = _ride_quality(evaluator, ch, dc, delay, aliases)
        out.update(ride_quality_pct_g=rq, ride_quality_abs_error_pct_g=err, ride_quality_degradation_pct=deg)
    if "comfort" in only:
        out["n_mv"] = _n_mv(evaluator, ch, dc, delay, 1 + int(math.ceil(200.0 / dc.fs)))
    if "loop" in only:
        G = _loop_plant_ss(evaluator) if ch.filter is None else series(_loop_plant_ss(evaluator), ch.filter)
        # the margins are the loop plant's (eq. (6) for the paper's vehicle): whether the sampled loop closed
        # around it is stable, as the continuous assessment reports it (a margin of an unstable loop misleads)
        PhiG, GamG = zoh_matrices(G.A, G.B[:, :1], T)
        AG, _ = lifted_loop(PhiG, GamG, G.C[0], float(G.D[0, 0]), K, delay)
        out["design_plant_closed_loop_stable"] = bool(np.all(np.abs(np.linalg.eigvals(AG)) < 1.0 - 1e-12))
        # up to just below Nyquist, where L is real (z = −1): rounding decides the sign of Im L exactly there
        w = np.geomspace(1e-3, 0.9999 * math.pi * dc.fs, 4000)

        def L(x: np.ndarray) -> np.ndarray:            # beyond the grid: its value at Nyquist (the limit ω → ∞)
            x = np.asarray(x, float)
            x = np.where(x > w[-1], math.pi * dc.fs, x)
            zz = np.exp(1j * x * T)                       # G held once above, not once per evaluation
            return dc.freqresp(x) * zz ** (-delay) * sampled_plant_response(PhiG, GamG, G.C[0], float(G.D[0, 0]), zz)

        mg = loop_margins(L, w)
        out.update(gain_margin_db=mg.gain_margin_db, phase_margin_deg=mg.phase_margin_deg,
                   sensitivity_peak=sensitivity_peak(L, w)[0], bandwidth_rad_s=bandwidth_from_sensitivity(L, w))
    return out


def assess_sampled_tilt(evaluator: TiltEvaluator, controller: Any, fs: float, c2d: str = "tustin", delay: int = 0,
                        prewarp_hz: float = 0.0, aa_hz: float = 0.0, aa_order: int = 2,
                        comfort: bool = False) -> SampledTiltMetrics:
    """Every sampled-data tilt metric of ``controller`` (``railtune assess tilt … --set fs=500``), N_MV with
    ``comfort`` (the command asks; tables do not pay for it)."""
    groups = ("curve", "rq", "loop", *(("comfort",) if comfort else ()))
    return SampledTiltMetrics(sampled_tilt_metrics(evaluator, controller, fs, c2d, delay, prewarp_hz or None,
                                                   aa_hz=aa_hz, aa_order=aa_order, only=groups))


def _within(values: dict[str, Any], continuous: dict[str, float], metrics: tuple[str, ...], tolerance: float) -> bool:
    return bool(values.get("stable")) and all(
        values.get(k) is not None and abs(values[k] / continuous[k] - 1.0) <= tolerance for k in metrics)


def lowest_tilt_rate(evaluator: TiltEvaluator, controller: Any, continuous: dict[str, float],
                     metrics: tuple[str, ...] = TILT_IMPLEMENTATION_METRICS, tolerance: float = 0.01,
                     rates: tuple[float, ...] | None = None, method: str = "tustin", delay: int = 0,
                     aa_hz: float = 0.0, aa_order: int = 2) -> tuple[float | None, dict[float, dict[str, Any]]]:
    """The lowest of ``rates`` [Hz] (default the standard rates) from which on (every higher rate too) each of
    ``metrics`` of the sampled loop is within ``tolerance`` (relative) of ``continuous``, and the metrics at every
    rate tried (from the top down, stopping at the first miss)."""
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise ParameterError("tolerance", tolerance, "a finite number > 0")
    only = tuple(g for g, keys in (("curve", ("pct_standing", "pct_seated", "peak_lateral_accel_pct_g")),
                                   ("rq", ("ride_quality_pct_g", "ride_quality_degradation_pct")))
                 if set(keys) & set(metrics)) or ("curve", "rq")
    return descending_rates(rates or STANDARD_RATES_HZ,
                            lambda fs: sampled_tilt_metrics(evaluator, controller, fs, method, delay, only=only,
                                                            aa_hz=aa_hz, aa_order=aa_order),
                            lambda v: _within(v, continuous, metrics, tolerance))


def smallest_tilt_word(evaluator: TiltEvaluator, controller: Any, fs: float, continuous: dict[str, float],
                       metrics: tuple[str, ...] = TILT_IMPLEMENTATION_METRICS, tolerance: float = 0.01,
                       method: str = "tustin", delay: int = 0, aa_hz: float = 0.0, aa_order: int = 2
                       ) -> tuple[int | None, dict[str, Any] | None]:
    """The smallest coefficient word [bits] (per-section Q formats,
    :func:`~railtune.implementation.fixedpoint.quantise`) at ``fs`` whose sampled loop keeps each of ``metrics``
    within ``tolerance`` of ``continuous``, and its metrics; words are tried upwards (quantisation is not monotone
    in general: the first that passes is the answer)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SampleRateWarning)
        dc = digital_controller(controller, fs, method, legacy="K")
    for w, q in quantisations(dc):
        if not q.stable:
            continue
        dq = dataclasses.replace(dc, sos=q.sos, discrete=None)
        values = sampled_tilt_metrics(evaluator, controller, fs, method, delay, only=("curve", "rq"), digital=dq,
                                      aa_hz=aa_hz, aa_order=aa_order)
        if _within(values, continuous, metrics, tolerance):
            return w, values
    return None, None
