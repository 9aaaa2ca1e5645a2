"""System norms: H2 by the Lyapunov equation, H∞ peak by grid search with local refinement; the first two moments
of a white-noise-driven output's mean square over a window (EN 12299's 5-s r.m.s. values)."""

from __future__ import annotations

import numpy as np

from railtune._scipy_lazy import expm, matrix_balance, solve_continuous_lyapunov
from railtune.errors import ParameterError, ParameterTypeError, check_positive
from railtune.lti.freqresp import default_omega, freqresp
from railtune.lti.peaks import grid_peak
from railtune.lti.statespace import StateSpace

__all__ = ["h2_norm", "hinf_peak", "controllability_gramian", "h2_squared_lyapunov", "window_mean_square_moments"]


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


def window_mean_square_moments(A: np.ndarray, B: np.ndarray, C: np.ndarray, window_s: float) -> tuple[float, float]:
    """(σ², Var[m̂_T]) of the output y = C x of ẋ = A x + B w driven by unit-intensity white noise w (E w(t)w(s)ᵀ
    = I δ(t − s)), m̂_T = (1/T) ∫_0^T y² dt the mean square over one window of T = ``window_s`` [s]:

        σ² = R(0),   Var[m̂_T] = (4/T) ∫_0^T (1 − τ/T) R(τ)² dτ    (Gaussian y: Cov(y²(t), y²(s)) = 2R(t − s)²)

    with R(τ) = C e^{Aτ} P Cᵀ, A P + P Aᵀ + B Bᵀ = 0. Modal form (distinct poles λ_i, residues r_i = (C v_i)(w_iᵀ B)):
    R(τ) = Σ_i ρ_i e^{λ_i τ}, ρ_i = Σ_j r_i r_jᵀ/(−(λ_i + λ_j)), and the window integral is
    Σ_ik ρ_i ρ_k φ(λ_i + λ_k), φ(μ) = (e^{μT} − 1 − μT)/(μ² T) — exact, O(n²). When the eigenvectors are
    ill-conditioned (cond > 1e8, after balancing) R is evaluated at 2 001 lags by exact stepping (e^{AΔτ}) on the
    Lyapunov P and integrated by Simpson's rule (relative error < 1e-8 for poles slower than 200/T). SISO output.
    """
    A, B, C = (np.asarray(x, float) for x in (A, B, C))
    T = check_positive("window_s", window_s, "s")
    C = C.reshape(1, -1)
    B = B.reshape(A.shape[0], -1)
    # balanced realisation first (an exact similarity, as in h2_squared_lyapunov): approximant loops spread
    # their modes over decades and their raw eigenvectors lose digits
    A, (scale, _) = matrix_balance(A, permute=False, separate=True)
    B, C = B / scale[:, None], C * scale[None, :]
    lam, V = np.linalg.eig(A)
    if np.all(lam.real < 0) and np.linalg.cond(V) < 1e8:
        Bt = np.linalg.solve(V, B.astype(complex))                  # (n, m)
        Ct = (C @ V)[0]                                             # (n,)
        r = Ct[:, None] * Bt                                        # residues per input (n, m)
        den = -(lam[:, None] + lam[None, :])
        rho = np.einsum("im,jm,ij->i", r, r, 1.0 / den)
        var = float(np.sum(rho).real)
        mu = lam[:, None] + lam[None, :]
        x = mu * T
        small = np.abs(x) < 1e-4
        phi = np.where(small, T * (0.5 + x / 6.0 + x * x / 24.0),
                       (np.expm1(np.where(small, 0, x)) - np.where(small, 0, x)) / np.where(small, 1, mu * mu * T))
        integral = float(np.einsum("i,k,ik->", rho, rho, phi).real)
        return var, 4.0 / T * integral
    P = solve_continuous_lyapunov(A, -B @ B.T)
    n_lags = 2001
    step = expm(A * (T / (n_lags - 1)))
    v = P @ C[0]
    R = np.empty(n_lags)
    for k in range(n_lags):
        R[k] = C[0] @ v
        v = step @ v
    tau = np.linspace(0.0, T, n_lags)
    f = (1.0 - tau / T) * R ** 2
    h = T / (n_lags - 1)
    simpson = h / 3.0 * (f[0] + f[-1] + 4.0 * f[1:-1:2].sum() + 2.0 * f[2:-1:2].sum())
    return float(R[0]), 4.0 / T * float(simpson)
