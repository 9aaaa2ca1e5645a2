"""The steady response of a sampled-data loop to a harmonic input, and the output's power and spectrum from it
(issue 17, item 2): the one kernel of the sampled side view's ride quality and of every sampled loop's N_MV.

The loop: a continuous plant ẋ = A x + B_u u + b e^{jωt} (``b``: the input direction, a wheelbase's delays
included), its measurement sampled every T = 1/f_s, the command held (ZOH), the loop at the instants
ξ_{k+1} = 𝔸 ξ_k (:func:`railtune.implementation.sampled.lifted_loop`, u_k = F ξ_k), outputs z = C_z x + D_z u.
In steady state ξ_k = Ξ z^k (z = e^{jωT}) and over [t_k, t_k + T) the output is z^k r(τ):

    W(τ) = ∫₀^τ e^{A(τ−s)} b e^{jωs} ds,   Ξ = (zI − 𝔸)⁻¹ [W(T); 0],   X = Ξ_x,   U = F Ξ,
    r(τ) = C_z [e^{Aτ} X + W(τ) + Γ(τ) U] + D_z U.

Every factor is the closed loop's (𝔸) or entire in ω. W is evaluated as e^{jωτ} ρ − e^{Aτ} ρ with
ρ = (jωI − A)⁻¹ b, which cancels near an undamped open-loop pole (the active quarter car's at ±4.83j); within
1e-6 (relative) of a pole of A, W comes from the block exponential of [[A, b], [0, jω]] instead (rounding there
≲ 1e-9). The output is e^{jωt} p(t) with p T-periodic; its components at ν = ω + l ω_s are the Fourier
coefficients H_l(ω) = (1/T)∫₀ᵀ r(τ) e^{−jντ} dτ (the e^{jωτ} ρ part integrates to δ_{l0} C_z ρ in closed form, so
the rest oscillates only as e^{−jντ}), and by Parseval Σ_l |H_l|² = (1/T)∫₀ᵀ |r|² dτ — every alias, none
truncated. Both integrals by Gauss–Legendre in τ (entire integrands; :func:`tau_nodes`), the node matrices
e^{Aτ_q}, Γ(τ_q) computed once per loop and rule.

For a stationary input of one-sided PSD S the output is cyclostationary; its time-averaged one-sided PSD is
G_z(ν) = Σ_l |H_l(ν − l ω_s)|² S(|ν − l ω_s|) (:func:`output_psd`; a negative input frequency read by the
symmetry H_l(−ω) = conj H_{−l}(ω) of a real loop), whose integral is the time-averaged variance.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from railtune._scipy_lazy import expm
from railtune.comfort.en12299 import N_MV_GRID_HZ, n_mv_from_psd
from railtune.comfort.weighting import weighting_filter
from railtune.lti.freqresp import freqresp
from railtune.lti.timeresp import zoh_matrices

__all__ = ["HybridLoop", "HoldRule", "hold_rule", "gauss_legendre_01", "hold_gain", "harmonic_power",
           "harmonic_coefficients", "output_psd", "tau_nodes", "sampled_n_mv", "NEAR_POLE"]


@dataclass(frozen=True, eq=False)
class HybridLoop:
    """A sampled-data loop as :func:`harmonic_response` reads it (module docstring)."""

    A: np.ndarray          # (n, n) the plant (with every filter)
    Bu: np.ndarray         # (n, m) the held commands
    Abig: np.ndarray       # (N, N) the loop at the instants, the plant's state first in ξ
    F: np.ndarray          # (m, N) u_k = F ξ_k
    Cz: np.ndarray         # (p, n) the outputs
    Dz: np.ndarray         # (p, m)
    fs: float              # [Hz]


def gauss_legendre_01(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes and weights of ``order`` points on [0, 1] (the hold interval in units of T)."""
    x, w = np.polynomial.legendre.leggauss(order)
    return 0.5 * (x + 1.0), 0.5 * w


def hold_gain(fs: float) -> Callable[[np.ndarray], np.ndarray]:
    """ν ↦ H₀(jν)/T = (1 − e^{−jνT})/(jνT) [-], the zero-order hold's response over T = 1/``fs`` (its limit 1 at
    ν = 0): u_k = U e^{jωkT} held has the components H₀(jν_l)/T · U e^{jν_l t} at ν_l = ω + l ω_s."""
    T = 1.0 / fs

    def h0(nu: np.ndarray) -> np.ndarray:
        x = 1j * np.asarray(nu, float) * T
        out = np.ones_like(x)
        nz = np.abs(x) > 1e-12
        out[nz] = (1.0 - np.exp(-x[nz])) / x[nz]
        return out

    return h0


def tau_nodes(fs: float, hi_hz: float, A: np.ndarray | None = None) -> int:
    """Gauss–Legendre nodes over the hold interval for oscillations up to ``hi_hz`` [Hz] in it and the plant's
    modes (``A``: its spectral radius |λ|_max joins ω): e^{jωτ} spans ωT radians (12 nodes beyond ¾ ωT: exact to
    rounding, tested against twice as many)."""
    radius = float(np.max(np.abs(np.linalg.eigvals(A)))) if A is not None and A.size else 0.0
    return 12 + int(math.ceil(0.75 * (2 * math.pi * hi_hz + radius) / fs))


#: Frequencies within this (relative) distance of a pole of A take W(τ) from the block exponential.
NEAR_POLE = 1e-6


@dataclass(frozen=True, eq=False)
class HoldRule:
    """The Gauss–Legendre rule over the hold interval and its matrices C_z e^{Aτ_q}, C_z Γ(τ_q) + D_z
    (:func:`hold_rule`: made once per loop and rule, used for every frequency)."""

    x: np.ndarray
    w: np.ndarray
    CE: np.ndarray         # (nodes, p, n)
    CG: np.ndarray         # (nodes, p, m)


def hold_rule(loop: HybridLoop, nodes: int) -> HoldRule:
    x, wq = gauss_legendre_01(nodes)
    CE, CG = [], []
    for xq in x:
        E, G = zoh_matrices(loop.A, loop.Bu, xq / loop.fs)
        CE.append(loop.Cz @ E)
        CG.append(loop.Cz @ G + loop.Dz)
    return HoldRule(x, wq, np.array(CE), np.array(CG))


def _block_W(A: np.ndarray, b: np.ndarray, w: float, taus: np.ndarray) -> np.ndarray:
    """W(τ) = ∫₀^τ e^{A(τ−s)} b e^{jωs} ds at each τ of ``taus`` (len, n), from the exponential of
    [[A, b], [0, jω]] τ (exact at an undamped pole, where jω − A is singular)."""
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1), complex)
    M[:n, :n], M[:n, n], M[n, n] = A, b, 1j * w
    return np.array([expm(M * t)[:n, n] for t in taus])


def _steady(loop: HybridLoop, w: np.ndarray, b: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(X, U, ρ, near): the steady state at the instants per unit harmonic input (module docstring); ``near``
    marks the frequencies within :data:`NEAR_POLE` of a pole of A, where ρ is not used (zeros)."""
    T = 1.0 / loop.fs
    A, n, N = loop.A, loop.A.shape[0], loop.Abig.shape[0]
    lam = np.linalg.eigvals(A)
    gap = np.abs(1j * w[:, None] - lam[None, :]) / np.maximum(1.0, np.abs(lam))[None, :]
    near = np.min(gap, axis=1) < NEAR_POLE if n else np.zeros(len(w), bool)
    z = np.exp(1j * w * T)
    rho = np.zeros((len(w), n), complex)
    far = ~near
    rho[far] = np.linalg.solve(1j * w[far, None, None] * np.eye(n)[None] - A[None], b[far, :, None])[:, :, 0]
    Phi = zoh_matrices(A, loop.Bu, T)[0]
    rhs = np.zeros((len(w), N), complex)
    rhs[:, :n] = z[:, None] * rho - rho @ Phi.T                     # W(T) = (zI − Φ) ρ
    for k in np.nonzero(near)[0]:
        rhs[k, :n] = _block_W(A, b[k], float(w[k]), np.array([T]))[0]
    Xi = np.linalg.solve(z[:, None, None] * np.eye(N)[None] - loop.Abig[None], rhs[:, :, None])[:, :, 0]
    return Xi[:, :n], Xi @ loop.F.T, rho, near


def _near_r(loop: HybridLoop, nd: HoldRule, w: float, b: np.ndarray, X: np.ndarray, U: np.ndarray) -> np.ndarray:
    """r(τ_q) (nodes, p) at one frequency near a pole of A, W(τ) by the block exponential."""
    W = _block_W(loop.A, b, w, nd.x / loop.fs)
    return nd.CE @ X + W @ loop.Cz.T + nd.CG @ U


def harmonic_power(loop: HybridLoop, w: np.ndarray, b: np.ndarray, nodes: int,
                   rule: HoldRule | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(Σ_l |H_l(ω)|² per output (len(ω), p), |U(ω)|² per actuator (len(ω), m)): the time-averaged power of the
    outputs per unit harmonic input b(ω) e^{jωt} (``b`` (len(ω), n)) at ω [rad/s] (module docstring: Parseval
    over the hold interval, ``nodes`` Gauss–Legendre points; ``rule``: :func:`hold_rule` of them, made once)."""
    nd = rule or hold_rule(loop, nodes)
    X, U, rho, near = _steady(loop, w, b)
    d = X - rho
    czr = rho @ loop.Cz.T
    power = np.zeros((len(w), loop.Cz.shape[0]))
    for q, xq in enumerate(nd.x):
        r = d @ nd.CE[q].T + np.exp(1j * w * xq / loop.fs)[:, None] * czr + U @ nd.CG[q].T
        power += nd.w[q] * np.abs(r) ** 2
    for k in np.nonzero(near)[0]:
        power[k] = nd.w @ np.abs(_near_r(loop, nd, float(w[k]), b[k], X[k], U[k])) ** 2
    return power, np.abs(U) ** 2


def harmonic_coefficients(loop: HybridLoop, w: np.ndarray, b: np.ndarray, harmonic: np.ndarray,
                          nodes: int, rule: HoldRule | None = None) -> np.ndarray:
    """H_{l_i}(ω_i) (len(ω), p): the outputs' component at ν_i = ω_i + l_i ω_s per unit harmonic input at ω_i
    (module docstring; ``harmonic`` one index per frequency; ``nodes`` need resolve e^{−jντ} only)."""
    nd = rule or hold_rule(loop, nodes)
    X, U, rho, near = _steady(loop, w, b)
    d = X - rho
    nu = w + 2.0 * math.pi * loop.fs * np.asarray(harmonic, float)
    phase = np.exp(-1j * nu[None, :] * (nd.x / loop.fs)[:, None]) * nd.w[:, None]      # (nodes, len(ω))
    H = np.einsum("qw,qpn,wn->wp", phase, nd.CE, d) + np.einsum("qw,qpm,wm->wp", phase, nd.CG, U)
    H[np.asarray(harmonic) == 0] += rho[np.asarray(harmonic) == 0] @ loop.Cz.T       # δ_{l0} C_z ρ
    for k in np.nonzero(near)[0]:
        # W(τ) oscillates as e^{jωτ} here: a rule for ω + ν, not ν alone
        fine = hold_rule(loop, tau_nodes(loop.fs, (abs(float(w[k])) + abs(float(nu[k]))) / (2 * math.pi), loop.A))
        ph = np.exp(-1j * nu[k] * fine.x / loop.fs) * fine.w
        H[k] = ph @ _near_r(loop, fine, float(w[k]), b[k], X[k], U[k])
    return H


def output_psd(loop: HybridLoop, f_hz: np.ndarray, direction: Callable[[np.ndarray], np.ndarray],
               input_psd: Callable[[np.ndarray], np.ndarray], aliases: int, chunk: int = 4000) -> np.ndarray:
    """The outputs' time-averaged one-sided PSD G_z(ν) (len(f), p) at the output frequencies ``f_hz`` ≥ 0 [Hz]:
    Σ_{|l| ≤ aliases} |H_l(ν − l f_s)|² S(|ν − l f_s|) (module docstring), ``direction(f)`` the input direction b
    (len(f), n) and ``input_psd(f)`` its one-sided PSD at input frequencies f ≥ 0 [Hz].

    H_0 by :func:`harmonic_coefficients`; for l ≠ 0 the output's component at ν is the held command's alias
    through the plant, H_l(ω) = (C_z (jνI − A)⁻¹ B_u + D_z) H₀(jν)/T · U(ω) (the uniform-sampling lemma; U from
    the loop at the instants, U(−ω) = conj U(ω)), so each alias costs one steady state, not a τ rule — except
    within :data:`NEAR_POLE` of a pole of A, where that product is ∞ · 0 and :func:`harmonic_coefficients` is used.
    An input at exactly 0 Hz (ν = l f_s) is left out: a constant track velocity moves no floor acceleration, and a
    coloured spectrum's S(0) may be infinite."""
    f = np.asarray(f_hz, float)
    fs, n = loop.fs, loop.A.shape[0]
    rule = hold_rule(loop, tau_nodes(fs, float(np.max(f)), loop.A))
    out = np.zeros((f.size, loop.Cz.shape[0]))
    nu = 2 * np.pi * f
    lam = np.linalg.eigvals(loop.A)
    gap = np.abs(1j * nu[:, None] - lam[None, :]) / np.maximum(1.0, np.abs(lam))[None, :]
    near = np.min(gap, axis=1) < NEAR_POLE if n else np.zeros(f.size, bool)
    gain = np.zeros((f.size, *loop.Dz.shape), complex)                # C_z (jνI − A)⁻¹ B_u + D_z, times H₀/T
    far = np.nonzero(~near)[0]
    for part in np.array_split(far, max(1, far.size // chunk)):
        if part.size:
            gain[part] = freqresp(loop.A, loop.Bu, loop.Cz, loop.Dz, nu[part]) * hold_gain(fs)(nu[part])[:, None, None]
    for l in range(-aliases, aliases + 1):
        fin = f - l * fs
        src = np.abs(fin)
        keep = np.nonzero(src > 0.0)[0]
        for part in np.array_split(keep, max(1, keep.size // chunk)):
            if part.size == 0:
                continue
            fi, w_in = src[part], 2 * np.pi * src[part]
            if l == 0:
                H = harmonic_coefficients(loop, w_in, direction(fi), np.zeros(part.size), 0, rule)
            else:
                U = _steady(loop, w_in, direction(fi))[1]
                U = np.where((fin[part] < 0)[:, None], U.conj(), U)
                H = np.einsum("wpm,wm->wp", gain[part], U)
                close = near[part]
                if np.any(close):                     # ∞ · 0 there: the lifted coefficient instead
                    index = np.where(fin[part][close] < 0, -l, l).astype(float)
                    H[close] = harmonic_coefficients(loop, w_in[close], direction(fi[close]), index, 0, rule)
            out[part] += np.abs(H) ** 2 * input_psd(fi)[:, None]
    return out


def sampled_n_mv(loop: HybridLoop, direction: Callable[[np.ndarray], np.ndarray],
                 input_psd: Callable[[np.ndarray], np.ndarray], aliases: int | None = None,
                 wb: str = "en12299_wb") -> list[float]:
    """EN 12299 N_MV = 6 a_ZP95^Wb of each output of ``loop`` (unweighted vertical floor accelerations; vertical
    only, as the continuous evaluators): W_b applied at the output frequency to the time-averaged PSD
    (:func:`output_psd`, ``aliases`` default 1 + ⌈200 Hz / f_s⌉: inputs up to 200 Hz beyond l f_s; the next two
    aliases move N_MV by < 1e-6, tested) on
    :data:`~railtune.comfort.en12299.N_MV_GRID_HZ`, the 5-s P95 by the χ² rule
    (:func:`~railtune.comfort.en12299.n_mv_from_psd`; the cyclostationary output read as stationary with that
    PSD, as an accelerometer's spectrum would be)."""
    f = N_MV_GRID_HZ[1:]                   # f = 0 carries nothing (W_b(0) = 0)
    count = 1 + int(math.ceil(200.0 / loop.fs)) if aliases is None else int(aliases)
    G = output_psd(loop, f, direction, input_psd, count)
    W2 = np.abs(weighting_filter(wb).freqresp(2 * np.pi * f)[:, 0, 0]) ** 2
    return [n_mv_from_psd(N_MV_GRID_HZ, z=np.concatenate([[0.0], G[:, r] * W2])) for r in range(G.shape[1])]
