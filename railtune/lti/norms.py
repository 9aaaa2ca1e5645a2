"""System norms: H2 by the Lyapunov equation, H∞ peak by grid search with local refinement."""

from __future__ import annotations

import numpy as np

from railtune._scipy_lazy import matrix_balance, solve_continuous_lyapunov
from railtune.errors import ParameterError, ParameterTypeError
from railtune.lti.freqresp import default_omega, freqresp
from railtune.lti.peaks import grid_peak
from railtune.lti.statespace import StateSpace

__all__ = ["h2_norm", "hinf_peak", "controllability_gramian", "h2_squared_lyapunov"]


def _check_system(sys: object) -> None:
    if not isinstance(sys, StateSpace):
        raise ParameterTypeError("sys", sys, "a railtune StateSpace")


def controllability_gramian(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """P solving A P + P Aᵀ + B Bᵀ = 0 (A Hurwitz)."""
    return solve_continuous_lyapunov(A, -B @ B.T)


def h2_squared_lyapunov(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> float:
    """trace(C P Cᵀ), P the controllability Gramian, solved on the *balanced* realisation.

    Closed loops of cascaded approximants mix modes from 1e-3 to 1e6 rad/s; unbalanced, their Gramian
    loses every digit (measured: a tifCsky loop with cond(A) ≈ 1e14 gave ‖G‖₂² = 308.7 instead of 469.32,
    the value of adaptive quadrature of |G(jω)|² to 1e-11). A diagonal similarity T (powers of two, exact
    in floating point; ``scipy.linalg.matrix_balance``) makes row and column norms comparable:
    Â = T⁻¹AT, B̂ = T⁻¹B, Ĉ = CT give the same norm (469.318 on that loop).
    """
    A = np.asarray(A, float)
    B = np.asarray(B, float).reshape(A.shape[0], -1)
    C = np.asarray(C, float).reshape(-1, A.shape[0])
    if A.shape[0] == 0:
        return 0.0
    Ab, (scale, _) = matrix_balance(A, permute=False, separate=True)
    Bb = B / scale[:, None]
    Cb = C * scale[None, :]
    P = solve_continuous_lyapunov(Ab, -Bb @ Bb.T)
    return float(np.trace(Cb @ P @ Cb.T))


def h2_norm(sys: StateSpace) -> float:
    """‖G‖₂ = sqrt(trace(C P Cᵀ)) with P the controllability Gramian.

    ‖G‖₂² = (1/2π) ∫_{−∞}^{∞} trace(G(jω)ᴴ G(jω)) dω. Returns ``inf`` for an unstable system or one with
    a direct feedthrough (D ≠ 0), whose H2 norm is unbounded.
    """
    _check_system(sys)
    if not sys.is_stable():
        return float("inf")
    if np.any(sys.D != 0.0):
        return float("inf")
    if sys.nstates == 0:
        return 0.0
    val = h2_squared_lyapunov(sys.A, sys.B, sys.C)
    return float(np.sqrt(max(val, 0.0)))


def _sigma_max(sys: StateSpace, w: np.ndarray) -> np.ndarray:
    G = freqresp(sys.A, sys.B, sys.C, sys.D, w)
    if G.shape[1] == 1 and G.shape[2] == 1:
        return np.abs(G[:, 0, 0])
    return np.linalg.svd(G, compute_uv=False)[:, 0]


def hinf_peak(sys: StateSpace, omega: np.ndarray | None = None, n_refine: int = 3) -> tuple[float, float]:
    """(peak gain, frequency [rad/s]) of ‖G(jω)‖ over ω ≥ 0: dense log grid then bounded refinement.

    The default grid spans the pole magnitudes by two decades either side (200 points per decade) and
    also contains every pole's natural and damped frequencies (|p| and |Im p|), so a sharp resonance
    is never stepped over. The ``n_refine`` highest local maxima of the grid are refined by a bounded
    scalar search between their neighbours; ω = 0 and the high-frequency limit ‖D‖ are also checked.
    Returns ``(inf, nan)`` for an unstable system.
    """
    _check_system(sys)
    if not sys.is_stable():
        return float("inf"), float("nan")
    poles = sys.poles()
    if omega is None:
        extra = np.concatenate([np.abs(poles), np.abs(poles.imag)])
        w = np.union1d(default_omega(poles), extra[extra > 0])
        w = w[np.concatenate([[True], np.diff(w) > 1e-9 * w[1:]])]      # drop near-duplicates
    else:
        w = np.unique(np.asarray(omega, float).ravel())
        if w.size == 0 or not np.all(np.isfinite(w)) or w[0] < 0:
            raise ParameterError("omega", omega, "a non-empty grid of finite frequencies >= 0 rad/s")
    mags = _sigma_max(sys, w)
    dc = float(_sigma_max(sys, np.array([0.0]))[0])
    hf = float(np.linalg.norm(sys.D, 2)) if sys.D.size else 0.0
    return grid_peak(mags, w, lambda x: float(_sigma_max(sys, np.array([x]))[0]), n_refine=n_refine,
                     space="log10", xatol=1e-10, dc=dc, hf=hf)
