"""Sampled-data assessment of the side-view vehicle with its digital controller (issue 17, item 2, on issue 13's
vehicle).

The loop as it runs on the train: both measurements (the body motion above each bogie, ``zm_ddot`` or ``zm_dot``)
are sampled every T = 1/f_s just before the update (optionally through an analog anti-aliasing Butterworth each,
optionally one sample of computation delay), the digital controller K(z) — one copy of a SISO family's
discretised K per bogie (:func:`railtune.implementation.digital.digital_controller`), or modal skyhook's static
2 × 2 gain, exact at any rate — computes both actuator forces, each held over [t_k, t_{k+1}) (ZOH). The wheelset
delays are exact everywhere (no rational delay model):

* **stability, min damping**: the MIMO loop at the instants (:func:`railtune.implementation.sampled.lifted_loop`);
* **ride quality** (centre, front, rear, the bending part; weighted like the continuous evaluator: the weighting
  filters join the plant as further states) **and actuator force r.m.s.**: for a stationary track the floor
  acceleration is cyclostationary; per input frequency ω its time-averaged power is, by Parseval over one hold
  interval, Σ_l |H_l(ω)|² = (1/T)∫₀ᵀ |r(τ)|² dτ, r the loop's steady response over [t_k, t_k + T) to the harmonic
  b(ω) e^{jωt} (b = Σ_j B_j e^{−jωτ_j}: the four wheelsets at their exact delays; :mod:`railtune.implementation.
  harmonic`: every factor the closed loop's or entire, no open-loop resonance divided out, no alias truncated),
  (1/T)∫₀ᵀ by Gauss–Legendre in τ (the integrand is entire; its nodes grow with ωT). The integral over ω:
  Gauss–Legendre panels from 0 to the top of :data:`~railtune.metrics.side_view_exact.EXACT_BAND_HZ`
  (:func:`~railtune.metrics.side_view_exact.panel_edges` with the loop's discrete poles mapped back and their
  aliases, a local cluster of panels around each narrow one), the f⁻⁴ tail above it added, the error the 20- and
  10-node rules' difference plus the tail (``ride_quality_abs_error_pct_g``). The held force's variance is that of
  its samples, ∫ S₀ |U|² df;
* **deflection at each bogie on the gradient entry**: by superposition, the open-loop response to the four delayed
  piecewise-linear wheelset velocities exact on a sub-grid of ``substeps`` points per sample
  (:func:`railtune.lti.pwl_response`: the delayed knots are stepping points), plus the response to the held
  commands stepped exactly (ZOH); the peak over the sub-grid;
* **‖S‖∞, ‖T‖∞ and gain / phase / disk margins loop at a time** (each actuator's loop broken with the other
  closed, the worst of the two), **the multiloop disk margin** and **‖K S‖∞**: on the unit circle, L = K̃ P_d,
  on 4 000 frequencies up to Nyquist (beyond it: the value at Nyquist, the limit ω → ∞ of a discrete loop).

* **N_MV** at the centre and over each bogie (when asked): W_b on the outputs' time-averaged spectrum per output
  frequency, every alias from below 200 Hz beyond the band (:func:`railtune.implementation.harmonic.sampled_n_mv`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from railtune._scipy_lazy import sos2zpk
from railtune.comfort.ride_quality import to_pct_g
from railtune.comfort.weighting import weighting_filter
from railtune.errors import ParameterError, check_int, check_positive
from railtune.implementation.digital import DigitalController, SampleRateWarning, digital_controller
from railtune.implementation.harmonic import HoldRule, HybridLoop, harmonic_power, hold_rule, sampled_n_mv, tau_nodes
from railtune.implementation.sampled import (
    STANDARD_RATES_HZ,
    antialias_filter,
    descending_rates,
    discrete_min_damping_pct,
    held_loop_outputs,
    lifted_loop,
    sampled_plant_response,
    stepping_options,
    with_antialias,
)
from railtune.lti import StateSpace
from railtune.lti.c2d import at_most_nyquist
from railtune.lti.delayed import delayed_knots
from railtune.lti.loop import closed_loop_peak
from railtune.lti.margins import multiloop_disk_margin
from railtune.lti.quadrature import gauss_legendre_panels
from railtune.lti.statespace import block_diag
from railtune.lti.timeresp import zoh_matrices
from railtune.metrics.side_view import (
    SIDE_VIEW_COMFORT_KEYS,
    SIDE_VIEW_EXTRA_KEYS,
    SIDE_VIEW_METRIC_KEYS,
    SideViewEvaluator,
)
from railtune.metrics.side_view_exact import EXACT_BAND_HZ, loop_set_metrics, panel_edges
from railtune.models.base import controller_matrix

__all__ = ["SampledSideView", "sampled_side_view_loop", "sampled_side_view_metrics", "assess_sampled_side_view",
           "SampledSideViewMetrics", "lowest_side_view_rate", "floor_rms",
           "SIDE_VIEW_SAMPLED_KEYS"]

_Z_OUTPUTS = ("accel_centre", "accel_front", "accel_rear", "accel_centre_bending")
_RQ_KEYS = ("ride_quality_pct_g", "ride_quality_front_pct_g", "ride_quality_rear_pct_g",
            "ride_quality_bending_pct_g")
#: The groups of metrics :func:`sampled_side_view_metrics` computes (``only``).
_GROUPS = ("rq", "deflection", "loop", "comfort")
#: The metrics of the key ride-quality search (:func:`lowest_side_view_rate`).
SIDE_VIEW_SAMPLED_KEYS = _RQ_KEYS[:3]


@dataclass(frozen=True, eq=False)
class SampledSideView:
    """The sampled-data side-view loop and what its metrics need (module docstring)."""

    fs: float
    delay: int
    K: StateSpace              # K(z), 2 measurements → 2 actuator forces, u = −K ỹ
    digital: DigitalController | None     # the SISO family's digital controller (None: a static modal gain)
    A: np.ndarray              # the plant, then the weighting filters (outputs' side), then the anti-aliasing ones
    Bw: np.ndarray             # (n, 4): the wheelset velocities
    Bu: np.ndarray             # (n, 2)
    Cy: np.ndarray             # (2, n)
    Dyu: np.ndarray            # (2, 2)
    Cd: np.ndarray             # (2, n): the secondary deflections, front and rear
    Cz: np.ndarray             # (4, n): the (weighted) floor accelerations _Z_OUTPUTS
    Dz: np.ndarray             # (4, 2)
    Phi: np.ndarray
    Gam: np.ndarray
    Abig: np.ndarray
    F: np.ndarray              # u_k = F ξ_k (2, N)
    delays: np.ndarray

    @property
    def T(self) -> float:
        return 1.0 / self.fs

    @property
    def hybrid(self) -> HybridLoop:
        """The loop as :mod:`railtune.implementation.harmonic` reads it, the floor accelerations its outputs."""
        return HybridLoop(self.A, self.Bu, self.Abig, self.F, self.Cz, self.Dz, self.fs)

    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.Abig)

    def stable(self) -> bool:
        return bool(np.all(np.abs(self.poles()) < 1.0 - 1e-12))

    # ------------------------------------------------------------------ responses on the unit circle
    def plant_d(self, z: np.ndarray) -> np.ndarray:
        """P_d(z) (len(z), 2, 2) = C_y (zI − Φ)⁻¹ Γ + D_yu z⁻¹ (the before-update convention of the instants)."""
        return sampled_plant_response(self.Phi, self.Gam, self.Cy, self.Dyu, z)

    def controller_d(self, w: np.ndarray) -> np.ndarray:
        """K̃(e^{jωT}) = K(z) z^{−d} (len(ω), 2, 2)."""
        z = np.exp(1j * np.asarray(w, float) * self.T)
        K = self.K
        Kz = np.broadcast_to(K.D.astype(complex), (len(z), *K.D.shape)).copy()
        if K.nstates:
            Kz += np.einsum("pn,wnm->wpm", K.C, _resolvent(K.A, K.B, z))
        return Kz * (z ** (-self.delay))[:, None, None]

    def loop_d(self, w: np.ndarray) -> np.ndarray:
        """L(e^{jωT}) = K̃ P_d (len(ω), 2, 2), broken at both actuators (u = −L v); ω beyond Nyquist reads the value
        at Nyquist (the limit ω → ∞ of the margins' searches)."""
        w = at_most_nyquist(w, self.fs)
        return self.controller_d(w) @ self.plant_d(np.exp(1j * w * self.T))


def _resolvent(A: np.ndarray, B: np.ndarray, z: np.ndarray) -> np.ndarray:
    """(zI − A)⁻¹ B at the points ``z`` (len(z), n, m)."""
    n = A.shape[0]
    R = z[:, None, None] * np.eye(n)[None] - A[None]
    return np.linalg.solve(R, np.broadcast_to(B.astype(complex), (len(z), *B.shape)))


def _digital_pair(vehicle: Any, controller: Any, fs: float, method: str, prewarp_hz: float | None,
                  digital: DigitalController | None = None, realisation: StateSpace | None = None
                  ) -> tuple[StateSpace, DigitalController | None, list[str]]:
    """(K(z) 2 → 2, the SISO digital controller or None, the two measurement names); ``digital``: this SISO
    digital controller instead of discretising ``controller``, ``realisation``: its K(z) as this state space — one
    copy per bogie when SISO, else the whole 2 × 2 K(z) (e.g. the fixed-point cascades of a controller matrix's
    entries, :func:`railtune.implementation.roundoff.matrix_cascade`)."""
    Km = controller_matrix(controller)
    if Km is not None:
        fs = check_positive("fs", fs, "Hz")             # a SISO family's rate is checked by digital_controller
        if Km.nstates:
            raise ParameterError("controller", type(controller).__name__, "a static two-input controller (modal "
                                 "skyhook) or a SISO family at each bogie for the sampled-data side view")
        if realisation is not None:
            if realisation.D.shape != Km.D.shape:
                raise ParameterError("realisation", f"{realisation.noutputs} x {realisation.ninputs}",
                                     f"a {Km.noutputs} x {Km.ninputs} K(z) for {type(controller).__name__}")
            return realisation, None, list(Km.inputs)
        return StateSpace.gain(Km.D), None, list(Km.inputs)
    measured = list(vehicle.local_measurements(controller))
    if realisation is not None and realisation.ninputs == 2:     # both bogies' K(z) given whole
        return realisation, digital, measured
    dc = digital or digital_controller(controller, fs, method, prewarp_hz, legacy=vehicle.legacy_sign_convention)
    k1 = realisation or StateSpace.from_zpk(*(dc.discrete if dc.discrete is not None else sos2zpk(dc.sos)))
    pair = (block_diag(m, m) for m in (k1.A, k1.B, k1.C, k1.D))   # one copy per bogie
    return StateSpace(*pair), dc, measured


def sampled_side_view_loop(evaluator: SideViewEvaluator, controller: Any, fs: float, method: str = "tustin",
                           delay: int = 0, prewarp_hz: float | None = None, aa_hz: float = 0.0,
                           aa_order: int = 2, weighting: str | None = None,
                           digital: DigitalController | None = None,
                           realisation: StateSpace | None = None) -> SampledSideView:
    """The sampled-data loop of ``controller`` on ``evaluator``'s side view at ``fs`` [Hz] (module docstring);
    ``weighting`` of the floor accelerations (default: the scenario's); ``digital``: this (SISO) digital controller
    at each bogie instead of discretising ``controller`` (e.g. its quantised coefficients), ``realisation``: its
    K(z) as this state space (e.g. the cascade of sections the fixed-point code runs)."""
    delay = check_int("delay", delay, 0)
    if delay > 1:
        raise ParameterError("delay", delay, "0 or 1 sample")
    vehicle = evaluator.vehicle
    K, dc, meas = _digital_pair(vehicle, controller, fs, method, prewarp_hz, digital, realisation)
    fs = dc.fs if dc is not None else check_positive("fs", fs, "Hz")
    P = vehicle.state_space()
    iw = [P.input_index(x) for x in vehicle.signal_names("disturbances")]
    iu = [P.input_index(x) for x in vehicle.signal_names("actuators")]
    iy = [P.output_index(x) for x in meas]
    if np.any(P.D[np.ix_(iy, iw)] != 0.0):
        raise ParameterError("measured", meas, "measurements without direct feedthrough from the track input")
    iz0 = [P.output_index(x) for x in _Z_OUTPUTS]
    if np.any(P.D[np.ix_(iz0, iw)] != 0.0):             # white track velocity straight into z: infinite variance
        raise ParameterError("vehicle", vehicle.title, "floor accelerations without direct feedthrough from the "
                             "track input (the sampled-data ride quality takes a white track velocity)")
    iz = [P.output_index(x) for x in _Z_OUTPUTS]
    weighting = evaluator.scenario.weighting if weighting is None else weighting
    W = None if weighting == "none" else weighting_filter(weighting)
    # the weighting filters on the floor accelerations (each output its own copy), then the anti-aliasing filters
    # on the measurements: [plant, weighting, anti-aliasing] states
    A, Bu, Bw, Cz, Dz = with_antialias(P.A, P.B[:, iu], P.B[:, iw], P.C[iz], P.D[np.ix_(iz, iu)],
                                       P.D[np.ix_(iz, iw)], W)
    n1 = A.shape[0]
    Cy1 = np.hstack([P.C[iy], np.zeros((len(iy), n1 - P.A.shape[0]))])
    aa = antialias_filter(aa_hz, aa_order) if aa_hz else None
    A, Bu, Bw, Cy, Dyu = with_antialias(A, Bu, Bw, Cy1, P.D[np.ix_(iy, iu)], P.D[np.ix_(iy, iw)], aa)
    rows = [P.output_index(f"deflection_{side}") for side in ("front", "rear")]
    Cd = np.hstack([P.C[rows], np.zeros((2, A.shape[0] - P.A.shape[0]))])
    Cz = np.hstack([Cz, np.zeros((len(iz), A.shape[0] - n1))])
    Phi, Gam = zoh_matrices(A, Bu, 1.0 / fs)
    Abig, F = lifted_loop(Phi, Gam, Cy, Dyu, K, delay)
    return SampledSideView(fs, delay, K, dc, A, Bw, Bu, Cy, Dyu, Cd, Cz, np.asarray(Dz, float), Phi, Gam, Abig, F,
                           np.asarray(evaluator.delays, float))


def _integrand_poles(loop: SampledSideView, hi_hz: float) -> np.ndarray:
    """The discrete loop's poles mapped back, s = ln(z) f_s, with their aliases s + j l ω_s up to ``hi_hz``: where
    the integrand peaks (every other factor of the harmonic response is entire; the filters' poles are among 𝔸's)."""
    z = loop.poles().astype(complex)
    sd = np.log(z[np.abs(z) > 1e-12]) * loop.fs
    k = np.arange(0, int(math.ceil(hi_hz / loop.fs)) + 1)
    return (sd[:, None] + 2j * math.pi * loop.fs * np.concatenate([k, -k[1:]])[None, :]).ravel()


def _powers(loop: SampledSideView, shaping: Any, f_hz: np.ndarray, rule: HoldRule) -> np.ndarray:
    """The integrand per output and actuator (len(f), 6): Σ_l |H_l|² of the four floor accelerations, |U|² of the
    two forces, per unit white track velocity (times |H_track|² for a coloured track)."""
    w = 2 * np.pi * f_hz
    b = np.exp(-1j * w[:, None] * loop.delays[None, :]) @ loop.Bw.T          # the four wheelsets, delays exact
    pz, pu = harmonic_power(loop.hybrid, w, b, 0, rule)
    out = np.concatenate([pz, pu], axis=1)
    if shaping is not None:
        out = out * np.abs(shaping.freqresp(w)[:, 0, 0])[:, None] ** 2
    return out


def _edges(lo: float, hi: float, poles: np.ndarray, delays: np.ndarray) -> np.ndarray:
    """Panel edges [Hz]: :func:`~railtune.metrics.side_view_exact.panel_edges` for the poles whose half-width
    |Re s|/2π is at least :data:`_NARROW_HZ`, and around each narrower one (a slow controller pole's aliases at
    l f_s: track content there aliases to near DC, where an integrator's gain is large) its own cluster
    f_p ± w 2^j, j = −2 … 14: a Lorentzian of half-width w resolved where it is, not by a fine grid everywhere."""
    f = np.abs(poles.imag) / (2 * np.pi)
    width = np.abs(poles.real) / (2 * np.pi)
    narrow = (width < _NARROW_HZ) & (f >= lo) & (f <= hi)
    base = panel_edges(lo, hi, poles[~narrow], delays)
    steps = 2.0 ** np.arange(-2, 15)
    clusters = [fp + sign * w * steps for fp, w in zip(f[narrow], np.maximum(width[narrow], 1e-12))
                for sign in (-1.0, 1.0)]
    local = np.concatenate([f[narrow], *clusters]) if clusters else np.zeros(0)
    return np.unique(np.concatenate([base, local[(local > lo) & (local < hi)]]))


#: Poles narrower than this [Hz] get a local cluster of panels (:func:`_edges`) instead of a global panel width.
_NARROW_HZ = 0.02


def floor_rms(loop: SampledSideView, evaluator: SideViewEvaluator) -> tuple[np.ndarray, float]:
    """(σ of the four floor accelerations [m/s²] and of the two forces [N], the accelerations' error bound)."""
    lo, hi = EXACT_BAND_HZ
    # from 0: a force read from a velocity is not zero at DC (the body follows the track), unlike an acceleration
    edges = np.concatenate([[0.0], _edges(lo, hi, _integrand_poles(loop, hi), loop.delays)])
    rule = hold_rule(loop.hybrid, tau_nodes(loop.fs, hi, loop.A))
    S0 = evaluator.psd_level
    totals = []
    for order in (20, 10):
        f, wq = gauss_legendre_panels(edges, order)
        total = 0.0
        for part in np.array_split(np.arange(f.size), max(1, f.size // 4000)):
            total = total + np.sum(wq[part, None] * _powers(loop, evaluator.shaping, f[part], rule), axis=0)
        totals.append(total * S0)
    tail = _tail(loop, evaluator, hi, rule) * S0
    sigma = np.sqrt(np.maximum(totals[0] + tail, 0.0))
    err = (np.abs(totals[0] - totals[1]) + tail) / np.maximum(2.0 * sigma, 1e-300)
    return sigma, float(np.max(err[:3]))


def _tail(loop: SampledSideView, evaluator: SideViewEvaluator, hi: float, rule: HoldRule) -> np.ndarray:
    """∫_hi^∞ of the integrand by its f⁻⁴ asymptote, P(hi) hi/3, P(hi) read as the median of (f/hi)⁴ P(f) over
    one alias period [hi, hi + min(f_s, hi)) (16 points): an alias of a slow controller pole (a narrow peak at
    l f_s, e.g. hi itself when f_s divides it) is not taken for the envelope."""
    f = hi + min(loop.fs, hi) * np.arange(16) / 16.0
    P = _powers(loop, evaluator.shaping, f, rule) * (f / hi)[:, None] ** 4
    return np.median(P, axis=0) * hi / 3.0


def _deflection_peaks(loop: SampledSideView, evaluator: SideViewEvaluator, substeps: int,
                      duration_s: float) -> np.ndarray:
    """max |deflection| [m] (front, rear) on the gradient entry, the four wheelset velocities delayed exactly
    (:func:`railtune.implementation.sampled.held_loop_outputs`: superposition, the delayed knots stepping points)."""
    tk, uk = delayed_knots(*evaluator.scenario.gradient_profile().velocity_knots(), loop.delays)
    steps = int(math.ceil((duration_s + float(np.max(loop.delays))) / loop.T))
    y = held_loop_outputs(loop.A, loop.Bw, loop.Bu, loop.Cd, np.zeros((2, 2)), loop.Abig, loop.F, loop.Phi,
                          loop.Gam, loop.T, substeps, steps, tk, uk)
    return np.max(np.abs(y), axis=0)


def _loop_metrics(loop: SampledSideView) -> dict[str, float]:
    w = np.geomspace(1e-3, 0.9999 * math.pi * loop.fs, 4000)

    def at_a_time(i: int) -> Any:
        j = 1 - i

        def L(x: np.ndarray) -> np.ndarray:
            Q = loop.loop_d(np.atleast_1d(x))
            return Q[:, i, i] - Q[:, i, j] * Q[:, j, i] / (1.0 + Q[:, j, j])

        return L

    out = loop_set_metrics({"front": at_a_time(0), "rear": at_a_time(1)}, w)
    out["disk_margin_multiloop_alpha"] = multiloop_disk_margin(loop.loop_d, w)[0]

    def ks(x: np.ndarray) -> np.ndarray:                 # K̃ (I + P_d K̃)⁻¹, both loops closed [kN per unit]
        x = np.minimum(np.atleast_1d(np.asarray(x, float)), math.pi * loop.fs)
        Kz = loop.controller_d(x)
        Pd = loop.plant_d(np.exp(1j * x * loop.T))
        return np.linalg.svd(Kz @ np.linalg.inv(np.eye(2)[None] + Pd @ Kz), compute_uv=False)[:, 0] / 1e3

    out["control_sensitivity_peak"] = closed_loop_peak(ks, w)
    return out


def sampled_side_view_metrics(evaluator: SideViewEvaluator, controller: Any, fs: float, method: str = "tustin",
                              delay: int = 0, prewarp_hz: float | None = None, aa_hz: float = 0.0,
                              aa_order: int = 2, substeps: int = 8, duration_s: float = 10.0,
                              only: tuple[str, ...] = ("rq", "deflection", "loop")) -> dict[str, Any]:
    """The side-view metrics of ``controller`` run at ``fs`` [Hz] (module docstring) by side-view key, with
    ``stable``, ``fs_hz``, ``method``, ``delay``, ``aa_hz``; none but those when the sampled loop is unstable;
    ``only`` the groups asked for (``rq``: ride quality and forces, ``deflection``, ``loop``, ``comfort``: N_MV at
    the centre and over each bogie, :func:`railtune.implementation.harmonic.sampled_n_mv`)."""
    if controller is None or controller == "passive":
        raise ParameterError("fs", fs, "0 for the passive vehicle (it has no digital controller)")
    if evaluator.scenario.rq_band is not None:
        raise ParameterError("rq_band", evaluator.scenario.rq_band, "no band for the sampled-data ride quality "
                             "(the alias sum is per input frequency)")
    substeps, duration_s = stepping_options(substeps, duration_s)
    for group in only:
        if group not in _GROUPS:
            raise ParameterError("only", group, "groups among " + ", ".join(_GROUPS))
    loop = sampled_side_view_loop(evaluator, controller, fs, method, delay, prewarp_hz, aa_hz, aa_order)
    out: dict[str, Any] = {"stable": loop.stable(), "fs_hz": loop.fs, "method": method, "delay": delay,
                           "aa_hz": aa_hz}
    if not out["stable"]:
        return out
    out["min_damping_pct"] = discrete_min_damping_pct(loop.poles(), loop.fs)
    if "rq" in only:
        sigma, err = floor_rms(loop, evaluator)
        out.update({k: to_pct_g(float(s)) for k, s in zip(_RQ_KEYS, sigma[:4])})
        out["ride_quality_abs_error_pct_g"] = to_pct_g(err)
        out["actuator_force_rms_front_kn"], out["actuator_force_rms_rear_kn"] = (float(s) / 1e3 for s in sigma[4:])
        out["actuator_force_rms_kn"] = float(np.max(sigma[4:])) / 1e3
    if "deflection" in only:
        front, rear = 1e3 * _deflection_peaks(loop, evaluator, substeps, duration_s)
        out.update(max_deflection_front_mm=float(front), max_deflection_rear_mm=float(rear),
                   max_deflection_mm=float(max(front, rear)))
    if "loop" in only:
        out.update(_loop_metrics(loop))
    if "comfort" in only:
        plain = loop if evaluator.scenario.weighting == "none" else sampled_side_view_loop(
            evaluator, controller, fs, method, delay, prewarp_hz, aa_hz, aa_order, weighting="none")
        nmv = sampled_n_mv(HybridLoop(plain.A, plain.Bu, plain.Abig, plain.F, plain.Cz[:3], plain.Dz[:3], plain.fs),
                           lambda f: np.exp(-2j * np.pi * f[:, None] * plain.delays[None, :]) @ plain.Bw.T,
                           evaluator.irregularity.velocity_psd)
        out.update(zip(SIDE_VIEW_COMFORT_KEYS, nmv))
    return out


@dataclass(frozen=True)
class SampledSideViewMetrics:
    """:func:`sampled_side_view_metrics` of one design point, in the side-view JSON order."""

    values: dict[str, Any]

    def as_dict(self) -> dict[str, Any]:
        """The side-view contract keys and extras of ``railtune assess side-view`` (null when unstable, not asked
        (N_MV) or not defined for the sampled loop (the deflection's approximant error)), then the sample rate,
        method, delay and anti-aliasing corner."""
        v = self.values
        out = {k: v.get(k) for k in (*SIDE_VIEW_METRIC_KEYS, *SIDE_VIEW_EXTRA_KEYS, *SIDE_VIEW_COMFORT_KEYS)}
        return {**out, "fs_hz": v["fs_hz"], "c2d": v["method"], "delay": v["delay"], "aa_hz": v.get("aa_hz", 0.0)}


def assess_sampled_side_view(evaluator: SideViewEvaluator, controller: Any, fs: float, c2d: str = "tustin",
                             delay: int = 0, prewarp_hz: float = 0.0, aa_hz: float = 0.0, aa_order: int = 2,
                             comfort: bool = False) -> SampledSideViewMetrics:
    """Every sampled-data side-view metric of ``controller`` (``railtune assess side-view … --set fs=500``), N_MV
    with ``comfort`` (the command asks; tables do not pay for it)."""
    groups = ("rq", "deflection", "loop", *(("comfort",) if comfort else ()))
    return SampledSideViewMetrics(sampled_side_view_metrics(evaluator, controller, fs, c2d, delay,
                                                            prewarp_hz or None, aa_hz, aa_order, only=groups))


def lowest_side_view_rate(evaluator: SideViewEvaluator, controller: Any, continuous: dict[str, float],
                          tolerance: float = 0.01, rates: tuple[float, ...] = STANDARD_RATES_HZ,
                          **options: Any) -> tuple[float | None, dict[float, Any]]:
    """The lowest of ``rates`` [Hz] from which on the ride quality at the centre and over both bogies is within
    ``tolerance`` (relative) of ``continuous`` (side-view keys), and the sampled values at every rate tried."""
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise ParameterError("tolerance", tolerance, "a finite number > 0")

    def within(values: dict[str, Any]) -> bool:
        return values["stable"] and all(abs(values[k] / continuous[k] - 1.0) <= tolerance
                                        for k in SIDE_VIEW_SAMPLED_KEYS)

    def evaluate(fs: float) -> dict[str, Any]:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SampleRateWarning)
            return sampled_side_view_metrics(evaluator, controller, fs, only=("rq",), **options)

    return descending_rates(rates, evaluate, within)
