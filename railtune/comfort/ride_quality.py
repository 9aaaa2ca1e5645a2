"""Ride quality: r.m.s. body acceleration under a stochastic track input, in %g.

Two exact routes (fo-skyhook-2018 Tables 2–3 footnote: "single-sided spectrum"):

* white track-velocity spectrum (A_r/n² track) and a strictly proper stable loop: by the H2 norm,
  σ² = S₀ ‖H‖₂² / 2 with S₀ the one-sided PSD level [(m/s)²/Hz] and ‖H‖₂² = trace(C P Cᵀ), P the
  controllability Gramian (Lyapunov) — no frequency cut-off;
* any spectrum, or an explicit frequency band: σ² = ∫_{f₁}^{f₂} S(f) |H(j2πf)|² df by adaptive
  Gauss–Kronrod quadrature in log f, returning SciPy's absolute error estimate with the value.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from railtune.errors import ParameterError, check_positive
from railtune.lti import StateSpace, h2_norm
from railtune.lti.shaping import shape_system

__all__ = ["G", "RideQuality", "rms_white_h2", "rms_band_quadrature", "to_pct_g", "ride_quality"]

#: Acceleration due to gravity used for %g [m/s²] (both papers).
G = 9.81


def to_pct_g(accel_m_s2: float) -> float:
    """Acceleration [m/s²] → percent of g."""
    return 100.0 * accel_m_s2 / G


@dataclass(frozen=True)
class RideQuality:
    """Ride quality value [%g] with how it was computed."""

    pct_g: float
    method: str                       # "h2" or "quadrature"
    band_hz: tuple[float, float] | None
    abs_error_pct_g: float            # 0 for the exact H2 route (round-off only)


def rms_white_h2(sys: StateSpace, psd_level_one_sided: float) -> float:
    """r.m.s. of a SISO output driven by white noise of one-sided PSD S₀: sqrt(S₀ ‖H‖₂² / 2)."""
    return float(np.sqrt(psd_level_one_sided / 2.0) * h2_norm(sys))


def rms_band_quadrature(H: Callable[[np.ndarray], np.ndarray], psd: Callable[[np.ndarray], np.ndarray],
                        f_lo: float, f_hi: float, rel_tol: float = 1e-10) -> tuple[float, float]:
    """(σ, error estimate of σ) for σ² = ∫_{f_lo}^{f_hi} S(f)|H(j2πf)|² df, H a function of ω [rad/s]."""
    from scipy.integrate import quad  # imported here: scipy.integrate costs ~0.2 s at start-up

    f_lo = check_positive("band_lo", f_lo, "Hz")
    f_hi = check_positive("band_hi", f_hi, "Hz")
    if f_hi <= f_lo:
        raise ParameterError("band", (f_lo, f_hi), "LO < HI (Hz)")

    def integrand(u: float) -> float:
        f = np.exp(u)
        h = H(np.array([2.0 * np.pi * f]))[0]
        return float(psd(np.array([f]))[0] * abs(h) ** 2 * f)

    # split per decade so the adaptive rule sees every resonance
    edges = np.unique(np.concatenate([[np.log(f_lo)], np.log(np.logspace(np.ceil(np.log10(f_lo)),
                                                                        np.floor(np.log10(f_hi)), 1 + max(
        0, int(np.floor(np.log10(f_hi)) - np.ceil(np.log10(f_lo)))))), [np.log(f_hi)]]))
    total = err = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        if b <= a:
            continue
        val, e = quad(integrand, a, b, epsabs=0.0, epsrel=rel_tol, limit=200)
        total += val
        err += e
    sigma = float(np.sqrt(max(total, 0.0)))
    return sigma, float(err / (2.0 * sigma)) if sigma > 0 else float(np.sqrt(err))


def ride_quality(loop: StateSpace, velocity_psd_level: float, output: str = "zm_ddot",
                 input: str = "zr_dot", band_hz: tuple[float, float] | None = None,
                 shaping: StateSpace | None = None) -> RideQuality:
    """Ride quality [%g] of ``output`` for a white one-sided track-velocity PSD on ``input``, or for white noise
    of that level through the SISO filter ``shaping`` (a coloured track, exact: the filter is put in series).

    ``band_hz=None`` gives the exact, unbounded H2 value; a band (LO, HI) [Hz] integrates only there.
    """
    sys = loop.select(inputs=input, outputs=output)
    sys = shape_system(sys, shaping)
    if band_hz is None:
        return RideQuality(to_pct_g(rms_white_h2(sys, velocity_psd_level)), "h2", None, 0.0)
    lo, hi = band_hz

    def H(w: np.ndarray) -> np.ndarray:
        return sys.freqresp(w)[:, 0, 0]

    sigma, err = rms_band_quadrature(H, lambda f: np.full(np.shape(f), velocity_psd_level), lo, hi)
    return RideQuality(to_pct_g(sigma), "quadrature", (float(lo), float(hi)), to_pct_g(err))
