"""The steady response of a sampled-data loop to a harmonic input, and the output's power and spectrum from it
(issue 17, item 2): the one kernel of the sampled side view's ride quality and of every sampled loop's N_MV.

The loop: a continuous plant ẋ = A x + B_u u + b e^{jωt} (``b``: the input direction, a wheelbase's delays
included), its measurement sampled every T = 1/f_s, the command held (ZOH), the loop at the instants
ξ_{k+1} = 𝔸 ξ_k (:func:`railtune.implementation.sampled.lifted_loop`, u_k = F ξ_k), outputs z = C_z x + D_z u.
In steady state ξ_k = Ξ z^k (z = e^{jωT}) and over [t_k, t_k + T) the output is z^k r(τ):

    ρ = (jωI − A)⁻¹ b,   Ξ = (zI − 𝔸)⁻¹ [(zI − Φ) ρ; 0],   X = Ξ_x,   U = F Ξ,
    r(τ) = C_z [e^{Aτ}(X − ρ) + e^{jωτ} ρ + Γ(τ) U] + D_z U

((zI − Φ)ρ = ∫₀ᵀ e^{A(T−s)} b e^{jωs} ds: every factor is the closed loop's or entire — no open-loop resonance is
divided out). The output is e^{jωt} p(t) with p T-periodic; its components at ω + l ω_s are the Fourier
coefficients H_l(ω) = (1/T)∫₀ᵀ r(τ) e^{−j(ω + lω_s)τ} dτ, and by Parseval Σ_l |H_l|² = (1/T)∫₀ᵀ |r|² dτ — every
alias, none truncated. Both integrals by Gauss–Legendre in τ (entire integrands; :func:`tau_nodes`).

For a stationary input of one-sided PSD S the output is cyclostationary; its time-averaged one-sided PSD is
G_z(ν) = Σ_l |H_l(ν − l ω_s)|² S(|ν − l ω_s|) (:func:`output_psd`; a negative input frequency read by the
symmetry H_l(−ω) = conj H_{−l}(ω) of a real loop), whose integral is the time-averaged variance.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from railtune.comfort.en12299 import N_MV_GRID_HZ, n_mv_from_psd
from railtune.comfort.weighting import weighting_filter
from railtune.lti.timeresp import zoh_matrices

__all__ = ["HybridLoop", "gauss_legendre_01", "harmonic_response", "harmonic_power", "harmonic_coefficients",
           "output_psd", "tau_nodes", "sampled_n_mv"]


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


def tau_nodes(fs: float, hi_hz: float) -> int:
    """Gauss–Legendre nodes over the hold interval for oscillations up to ``hi_hz`` [Hz] in it: e^{jωτ} spans
    ωT radians (12 nodes beyond ¾ ωT: exact to rounding, tested against twice as many)."""
    return 12 + int(math.ceil(0.75 * 2 * math.pi * hi_hz / fs))


def harmonic_response(loop: HybridLoop, w: np.ndarray, b: np.ndarray, nodes: int
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(r(τ_q) (nodes, len(ω), p), U (len(ω), m), the nodes τ_q/T and weights on [0, 1]) per unit harmonic input
    b(ω) e^{jωt} (``b`` (len(ω), n)) at ω [rad/s] (module docstring)."""
    T = 1.0 / loop.fs
    A, n, N = loop.A, loop.A.shape[0], loop.Abig.shape[0]
    z = np.exp(1j * w * T)
    rho = np.linalg.solve(1j * w[:, None, None] * np.eye(n)[None] - A[None], b[:, :, None])[:, :, 0]
    Phi = zoh_matrices(A, loop.Bu, T)[0]
    rhs = np.zeros((len(w), N), complex)
    rhs[:, :n] = z[:, None] * rho - rho @ Phi.T                     # ∫₀ᵀ e^{A(T−s)} b e^{jωs} ds, entire in ω
    Xi = np.linalg.solve(z[:, None, None] * np.eye(N)[None] - loop.Abig[None], rhs[:, :, None])[:, :, 0]
    U = Xi @ loop.F.T
    d = Xi[:, :n] - rho
    czr = rho @ loop.Cz.T
    x, wq = gauss_legendre_01(nodes)
    r = np.empty((nodes, len(w), loop.Cz.shape[0]), complex)
    for q, xq in enumerate(x):
        E, G = zoh_matrices(A, loop.Bu, xq * T)
        r[q] = d @ (loop.Cz @ E).T + np.exp(1j * w * xq * T)[:, None] * czr + U @ (loop.Cz @ G + loop.Dz).T
    return r, U, x, wq


def harmonic_power(loop: HybridLoop, w: np.ndarray, b: np.ndarray, nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """(Σ_l |H_l(ω)|² per output (len(ω), p), |U(ω)|² per actuator (len(ω), m)): the time-averaged power of the
    outputs per unit harmonic input (module docstring: Parseval over the hold interval)."""
    r, U, _, wq = harmonic_response(loop, w, b, nodes)
    return np.einsum("q,qwp->wp", wq, np.abs(r) ** 2), np.abs(U) ** 2


def harmonic_coefficients(loop: HybridLoop, w: np.ndarray, b: np.ndarray, harmonics: np.ndarray,
                          nodes: int) -> np.ndarray:
    """H_l(ω) (len(ω), len(harmonics), p): the outputs' components at ω + l ω_s per unit harmonic input at ω
    (module docstring)."""
    r, _, x, wq = harmonic_response(loop, w, b, nodes)
    T = 1.0 / loop.fs
    nu = w[:, None] + 2.0 * math.pi * loop.fs * np.asarray(harmonics, float)[None, :]      # (len(ω), L)
    phase = np.exp(-1j * nu[None, :, :] * (x * T)[:, None, None]) * wq[:, None, None]      # (nodes, len(ω), L)
    return np.einsum("qwl,qwp->wlp", phase, r)


def output_psd(loop: HybridLoop, f_hz: np.ndarray, direction: Callable[[np.ndarray], np.ndarray],
               input_psd: Callable[[np.ndarray], np.ndarray], aliases: int, chunk: int = 4000) -> np.ndarray:
    """The outputs' time-averaged one-sided PSD G_z(ν) (len(f), p) at the output frequencies ``f_hz`` ≥ 0 [Hz]:
    Σ_{|l| ≤ aliases} |H_l(ν − l f_s)|² S(|ν − l f_s|) (module docstring), ``direction(f)`` the input direction b
    (len(f), n) and ``input_psd(f)`` its one-sided PSD at input frequencies f ≥ 0 [Hz]."""
    f = np.asarray(f_hz, float)
    fs = loop.fs
    nodes = tau_nodes(fs, float(np.max(f)) + aliases * fs)
    out = np.zeros((f.size, loop.Cz.shape[0]))
    for l in range(-aliases, aliases + 1):
        fin = f - l * fs
        src = np.abs(fin)
        index = np.where(fin < 0, -l, l).astype(float)   # H_l(ν − l f_s), or H_{−l}(l f_s − ν) conjugated
        for part in np.array_split(np.arange(f.size), max(1, f.size // chunk)):
            fi = src[part]
            H = _coefficients_each(loop, 2 * np.pi * fi, direction(fi), index[part], nodes)
            out[part] += np.abs(H) ** 2 * input_psd(fi)[:, None]
    return out


def _coefficients_each(loop: HybridLoop, w: np.ndarray, b: np.ndarray, harmonic: np.ndarray,
                       nodes: int) -> np.ndarray:
    """H_{l_i}(ω_i) (len(ω), p): one harmonic index per frequency."""
    r, _, x, wq = harmonic_response(loop, w, b, nodes)
    nu = w + 2.0 * math.pi * loop.fs * harmonic
    phase = np.exp(-1j * nu[None, :] * (x / loop.fs)[:, None]) * wq[:, None]
    return np.einsum("qw,qwp->wp", phase, r)


def sampled_n_mv(loop: HybridLoop, direction: Callable[[np.ndarray], np.ndarray],
                 input_psd: Callable[[np.ndarray], np.ndarray], aliases: int | None = None,
                 wb: str = "en12299_wb") -> list[float]:
    """EN 12299 N_MV = 6 a_ZP95^Wb of each output of ``loop`` (unweighted vertical floor accelerations; vertical
    only, as the continuous evaluators): W_b applied at the output frequency to the time-averaged PSD
    (:func:`output_psd`, ``aliases`` default 1 + ⌈200 Hz / f_s⌉: every input below 200 Hz beyond the band) on
    :data:`~railtune.comfort.en12299.N_MV_GRID_HZ`, the 5-s P95 by the χ² rule
    (:func:`~railtune.comfort.en12299.n_mv_from_psd`; the cyclostationary output read as stationary with that
    PSD, as an accelerometer's spectrum would be)."""
    f = N_MV_GRID_HZ[1:]                   # f = 0 carries nothing (W_b(0) = 0)
    count = 1 + int(math.ceil(200.0 / loop.fs)) if aliases is None else int(aliases)
    G = output_psd(loop, f, direction, input_psd, count)
    W2 = np.abs(weighting_filter(wb).freqresp(2 * np.pi * f)[:, 0, 0]) ** 2
    return [n_mv_from_psd(N_MV_GRID_HZ, z=np.concatenate([[0.0], G[:, r] * W2])) for r in range(G.shape[1])]
