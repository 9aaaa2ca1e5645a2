"""EN 12299:2009 comfort indices from weighted r.m.s. values (``shared/reference/en12299.md`` §2–6).

Notation: a_{XP95}^{Wd} is the 95th percentile of the consecutive 5-s r.m.s. values of the floor (P)
acceleration in x weighted by W_d within one 5-min zone; A is the seat pan, D the seat back.

* mean comfort, standard method (§3):  N_MV = 6 √[(a_XP95^Wd)² + (a_YP95^Wd)² + (a_ZP95^Wb)²];
* complete method, seated (§4):        N_VA = 4 a_ZP95^Wb + 2 √[(a_YA95^Wd)² + (a_ZA95^Wb)²] + 4 a_XD95^Wc;
* complete method, standing (§4):      N_VD = 3 √[16 (a_XP50^Wd)² + 4 (a_YP50^Wd)² + (a_ZP50^Wb)²] + 5 a_YP95^Wd;
* continuous comfort (§2):             C_C(t) = √[(1/τ) ∫_{t−τ}^{t} a_w² du], τ = 5 s (C_Cx, C_Cy on W_d, C_Cz on W_b);
* P_DE, discomfort on discrete events (§6, standing; constants recalled, low confidence, hence an explicit
  argument): P_DE = max(a ÿ_p + b ÿ_pp − c, 0) %, ÿ_p the event's peak lateral acceleration and ÿ_pp its
  largest peak-to-peak within 2 s [m/s²].

The comfort scale (§3, each band includes its lower boundary): N < 1 very comfortable, 1–2 comfortable, 2–4
medium, 4–5 uncomfortable, ≥ 5 very uncomfortable.

Percentile rule (the standard's exact rule is unconfirmed, so it is named): the p-th percentile of the n window
values by linear interpolation between order statistics (``numpy.percentile(method="linear")``, Hyndman–Fan
type 7); ``"higher"`` and ``"nearest"`` are the alternatives offered. Windows are consecutive and
non-overlapping, without detrending; a zone is 60 windows (300 s); a trailing part-window is dropped.

From spectra (Gaussian assumption, :func:`gaussian_rms_percentile`): for a stationary Gaussian weighted
acceleration of variance σ² and one-sided PSD G(f), the 5-s mean square is approximated by a scaled χ² of ν
degrees of freedom with the exact mean σ² and the exact variance (2/T) ∫_{−T}^{T} (1 − |τ|/T) R(τ)² dτ
(Satterthwaite), so its 95th percentile is σ √(χ²_ν(0.95)/ν); ``rule="rms"`` uses σ itself.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from railtune._scipy_lazy import chdtri
from railtune.errors import ParameterError, check_choice, check_nonnegative, check_positive

__all__ = ["WINDOW_S", "ZONE_WINDOWS", "COMFORT_SCALE", "PDE_CONSTANTS", "PERCENTILE_METHODS", "comfort_class",
           "n_mv", "n_va", "n_vd", "p_de", "window_percentile", "gaussian_rms_percentile",
           "autocorrelation_from_psd", "chi2_rms_percentile", "N_MV_GRID_HZ", "n_mv_from_psd"]

#: Length of one r.m.s. window [s] (EN 12299 standard method).
WINDOW_S = 5.0
#: Windows per evaluation zone (5 min / 5 s).
ZONE_WINDOWS = 60

#: (upper bound, verbal class) of the comfort scale; each band includes its lower boundary.
COMFORT_SCALE: tuple[tuple[float, str], ...] = (
    (1.0, "very comfortable"), (2.0, "comfortable"), (4.0, "medium"), (5.0, "uncomfortable"),
    (float("inf"), "very uncomfortable"))

#: (a, b, c) of P_DE = max(a ÿ_p + b ÿ_pp − c, 0), ÿ in m/s² — recalled, low confidence (en12299.md §6).
PDE_CONSTANTS = (16.62, 27.01, 37.0)

PERCENTILE_METHODS = ("linear", "higher", "nearest")


def comfort_class(n: float) -> str:
    """The comfort scale's verbal class of a comfort index N (N_MV, N_VA or N_VD)."""
    n = check_nonnegative("N", n)
    return next(label for upper, label in COMFORT_SCALE if n < upper)


def n_mv(ax_p95: float, ay_p95: float, az_p95: float) -> float:
    """N_MV = 6 √(a_XP95² + a_YP95² + a_ZP95²) [-] from the W_d/W_d/W_b 95th percentiles [m/s²] (§3)."""
    return 6.0 * float(np.sqrt(ax_p95 ** 2 + ay_p95 ** 2 + az_p95 ** 2))


def n_va(az_p95: float, ay_a95: float, az_a95: float, ax_d95: float) -> float:
    """N_VA (seated) = 4 a_ZP95 + 2 √(a_YA95² + a_ZA95²) + 4 a_XD95 [-]; floor z (W_b), seat pan y (W_d) and
    z (W_b), seat back x (W_c) 95th percentiles [m/s²] (§4)."""
    return float(4.0 * az_p95 + 2.0 * np.sqrt(ay_a95 ** 2 + az_a95 ** 2) + 4.0 * ax_d95)


def n_vd(ax_p50: float, ay_p50: float, az_p50: float, ay_p95: float) -> float:
    """N_VD (standing) = 3 √(16 a_XP50² + 4 a_YP50² + a_ZP50²) + 5 a_YP95 [-]; floor medians and the lateral
    95th percentile [m/s²] (§4)."""
    return float(3.0 * np.sqrt(16.0 * ax_p50 ** 2 + 4.0 * ay_p50 ** 2 + az_p50 ** 2) + 5.0 * ay_p95)


def p_de(peak_m_s2, peak_to_peak_m_s2, constants: Sequence[float] = PDE_CONSTANTS):
    """P_DE = max(a ÿ_p + b ÿ_pp − c, 0) [%] (§6; ``constants`` = (a, b, c), default recalled); scalars give a
    float, arrays an array."""
    a, b, c = (float(v) for v in constants)
    out = np.maximum(a * np.asarray(peak_m_s2, float) + b * np.asarray(peak_to_peak_m_s2, float) - c, 0.0)
    return float(out) if out.ndim == 0 else out


def window_percentile(values: np.ndarray, q: float, method: str = "linear") -> float:
    """The ``q``-th percentile (0–100) of window values by the named rule (module docstring)."""
    method = check_choice("percentile_method", method, PERCENTILE_METHODS)
    v = np.asarray(values, float)
    if v.size == 0:
        raise ParameterError("windows", 0, f"at least one complete {WINDOW_S:g}-s window")
    return float(np.percentile(v, q, method=method))


def chi2_rms_percentile(variance: float, mean_square_variance: float, q: float = 95.0) -> float:
    """The ``q``-th percentile of window r.m.s. values when the window mean square is a scaled χ²_ν with mean
    ``variance`` (σ²) and variance ``mean_square_variance`` (Satterthwaite: ν = 2σ⁴/Var): σ √(χ²_ν(q)/ν)."""
    if variance <= 0.0:
        return 0.0
    if mean_square_variance <= 0.0:
        return float(np.sqrt(variance))
    nu = 2.0 * variance ** 2 / mean_square_variance
    return float(np.sqrt(variance) * np.sqrt(chdtri(nu, 1.0 - q / 100.0) / nu))   # χ²_ν quantile q


def autocorrelation_from_psd(f_hz: np.ndarray, psd: np.ndarray, lags_s: np.ndarray) -> np.ndarray:
    """R(τ) = ∫₀^∞ G(f) cos(2πfτ) df for a one-sided PSD G sampled at ``f_hz`` (trapezoidal rule on the given
    grid; the grid must resolve G and reach where it has decayed)."""
    f = np.asarray(f_hz, float)
    G = np.asarray(psd, float)
    w = np.zeros_like(f)
    df = np.diff(f)
    w[:-1] += df / 2.0
    w[1:] += df / 2.0
    return np.cos(2.0 * np.pi * np.outer(np.asarray(lags_s, float), f)) @ (w * G)


def _uniform_from_zero(f: np.ndarray) -> bool:
    d = np.diff(f)
    return f.size > 2 and f[0] == 0.0 and bool(np.all(np.abs(d - d[0]) <= 1e-9 * d[0]))


def gaussian_rms_percentile(f_hz: np.ndarray, psd: np.ndarray, q: float = 95.0, window_s: float = WINDOW_S,
                            rule: str = "chi2") -> float:
    """Expected ``q``-th percentile [unit of √G·√Hz] of the ``window_s`` r.m.s. values of a stationary Gaussian
    signal with one-sided PSD G(f) (module docstring). ``rule="rms"``: σ = √∫G df.

    On a uniform grid from f = 0 (spacing Δf < 1/(2T)) R(τ) comes from one real FFT of the trapezoid weights (the
    same trapezoidal rule, R periodic in 1/Δf); on any other grid from the direct cosine sum at 401 lags."""
    rule = check_choice("rule", rule, ("chi2", "rms"))
    T = check_positive("window_s", window_s, "s")
    f = np.asarray(f_hz, float)
    G = np.asarray(psd, float)
    if _uniform_from_zero(f) and (f[1] - f[0]) < 1.0 / (2.0 * T):
        df = f[1] - f[0]
        w = G * df
        w[0] /= 2.0
        w[-1] /= 2.0
        M = 1 << int(np.ceil(np.log2(2 * f.size)))
        X = np.zeros(M // 2 + 1)
        X[:f.size] = w
        X[0] *= 2.0
        # R(k/(M Δf)) = w_0 + Σ_i w_i cos(2π i k/M), of which the lags up to T: a prefix of the M lags (about a
        # fortieth), so only it is formed and scaled — the same values as masking all M, a quarter less time a call
        # (2.2 -> 1.6 ms paired on the N_MV grid; the FFT is the rest)
        spacing = M * df
        n = min(int((T + 1e-12) * spacing) + 2, M)
        while n > 0 and not (n - 1) / spacing <= T + 1e-12:
            n -= 1
        lags = np.arange(n) / spacing
        R = np.fft.irfft(X, n=M)[:n] * (M / 2.0)
    else:
        lags = np.linspace(0.0, T, 401)
        R = autocorrelation_from_psd(f, G, lags)
    var = float(R[0])
    if var <= 0.0:
        return 0.0
    if rule == "rms":
        return float(np.sqrt(var))
    # Var[mean square over T] = (2/T) ∫_{−T}^{T} (1 − |τ|/T) R² dτ = (4/T) ∫_0^T (1 − τ/T) R² dτ
    integrand = (1.0 - lags / T) * R ** 2
    var_ms = 4.0 / T * float(np.sum((integrand[1:] + integrand[:-1]) / 2.0 * np.diff(lags)))
    return chi2_rms_percentile(var, var_ms, q)


#: The uniform frequency grid [Hz] of spectral N_MV: 0–100 Hz (the weightings' band limit), Δf = 0.005 Hz
#: (R(τ) periodic in 200 s ≫ 5 s; resonances down to 2ζf = 0.05 Hz resolved by ten points).
N_MV_GRID_HZ = np.linspace(0.0, 100.0, 20001)


def n_mv_from_psd(f_hz: np.ndarray, x: np.ndarray | None = None, y: np.ndarray | None = None,
                  z: np.ndarray | None = None, rule: str = "chi2") -> float:
    """N_MV from the one-sided PSDs [(m/s²)²/Hz] of the *weighted* floor accelerations on ``f_hz`` (x, y with
    W_d, z with W_b; a missing axis counts as zero): each axis's 5-s P95 by :func:`gaussian_rms_percentile`."""
    p95 = [0.0 if G is None else gaussian_rms_percentile(f_hz, G, rule=rule) for G in (x, y, z)]
    return n_mv(*p95)
