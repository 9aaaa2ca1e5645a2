"""Exact response of a stack of SISO systems to a piecewise-linear input, and max_t |y(t)| (the peak search).

:func:`pwl_response_modal_batch` superposes modal ramp responses segment by segment;
:func:`peak_abs_output_batch` searches the maximum with the rigorous modal decay bound for the horizon and a
vectorised safeguarded Newton refinement, falling back to :func:`railtune.lti.timeresp.peak_abs_output`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from railtune.errors import ParameterError, check_int
from railtune.lti.batched.modal import (
    METHOD_FALLBACK,
    METHOD_MODAL,
    METHOD_UNSTABLE,
    ModalBatch,
    _as_stack,
    _as_stack_mimo,
    _residues_mimo,
    modal_batch,
    residues_batch,
)
from railtune.lti.batched.peak_refine import (
    REACH,
    Candidates,
    gathered_coefficients,
    raise_best,
    refine_extrema,
    split_hidden,
)
from railtune.lti.powers import powers
from railtune.lti.statespace import StateSpace
from railtune.lti.timeresp import peak_abs_output

__all__ = ["pwl_response_modal_batch", "PeakBatch", "peak_abs_output_batch", "PEAK_COND_LIMIT",
           "PEAK_CANCEL_LIMIT"]

#: κ_F above which the modal time response is not used for the peak (its error grew like ~0.1 ε κ_F on
#: near-defective test systems: ≲ 1e-10 relative at this limit) → single-point ``peak_abs_output``.
PEAK_COND_LIMIT = 1e6
#: Samples per block sharing one bound of |y″| and |y‴| (decayed to the block's first sample).
BOUND_STRIDE = 4
#: Largest ratio (Σ|g_i| + |α|)/peak of the modal time response (rounding error ≈ ε × ratio ≤ 2e-11);
#: measured: ≤ 9 for 3rd-order approximant loops, ≤ 4e4 for the 40/50-pair exact-deflection approximants.
PEAK_CANCEL_LIMIT = 1e5


# ------------------------------------------------------------------------------------------ time response
def _segments(t_knots, u_knots, inputs: int = 0) -> tuple[np.ndarray, list[tuple[float, float, Any, Any]]]:
    """Knots and the input segments (start τ, length L (inf for the last), u(τ), slope v) from t = 0; with
    ``inputs`` = m > 0 the knots' values are rows of m inputs and u, v are vectors."""
    t_knots = np.asarray(t_knots, float).ravel()
    if inputs:
        return _segments_mimo(t_knots, np.asarray(u_knots, float), inputs)
    u_knots = np.asarray(u_knots, float).ravel()
    if t_knots.size < 1 or u_knots.size != t_knots.size:
        raise ParameterError("u_knots", f"{u_knots.size} values", f"one value per knot ({t_knots.size}), SISO")
    if not np.all(np.isfinite(t_knots)) or np.any(np.diff(t_knots) <= 0) or t_knots[0] < 0:
        raise ParameterError("t_knots", t_knots, "finite, strictly increasing times >= 0 s")
    if not np.all(np.isfinite(u_knots)):
        raise ParameterError("u_knots", u_knots, "finite values")
    segs: list[tuple[float, float, float, float]] = []
    if t_knots[0] > 0:
        segs.append((0.0, float(t_knots[0]), float(u_knots[0]), 0.0))
    for j in range(len(t_knots) - 1):
        L = float(t_knots[j + 1] - t_knots[j])
        segs.append((float(t_knots[j]), L, float(u_knots[j]), float((u_knots[j + 1] - u_knots[j]) / L)))
    segs.append((float(t_knots[-1]), np.inf, float(u_knots[-1]), 0.0))
    return t_knots, segs


def _segments_mimo(t_knots: np.ndarray, u_knots: np.ndarray, m: int
                   ) -> tuple[np.ndarray, list[tuple[float, float, Any, Any]]]:
    if u_knots.shape != (t_knots.size, m) or t_knots.size < 1:
        raise ParameterError("u_knots", f"an array of shape {u_knots.shape}", f"one row of {m} inputs per knot "
                             f"({t_knots.size})")
    if not np.all(np.isfinite(t_knots)) or np.any(np.diff(t_knots) <= 0) or t_knots[0] < 0:
        raise ParameterError("t_knots", t_knots, "finite, strictly increasing times >= 0 s")
    if not np.all(np.isfinite(u_knots)):
        raise ParameterError("u_knots", u_knots, "finite values")
    zero = np.zeros(m)
    segs: list[tuple[float, float, Any, Any]] = []
    if t_knots[0] > 0:
        segs.append((0.0, float(t_knots[0]), u_knots[0], zero))
    for j in range(len(t_knots) - 1):
        L = float(t_knots[j + 1] - t_knots[j])
        segs.append((float(t_knots[j]), L, u_knots[j], (u_knots[j + 1] - u_knots[j]) / L))
    segs.append((float(t_knots[-1]), np.inf, u_knots[-1], zero))
    return t_knots, segs


def _segment_coefficients(q: np.ndarray, r: np.ndarray, lam: np.ndarray, D: np.ndarray, u: Any, v: Any
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """On a segment with input u + v x (x = t − τ) and modal output parts q_i = c̃_i z_i(τ):

    y(τ + x) = Re Σ_i g_i e^{λ_i x} + α + β x,  g_i = q_i + r_i (u/λ_i + v/λ_i²),
    α = −Re Σ_i r_i (u/λ_i + v/λ_i²) + D u,  β = −Re Σ_i r_i v/λ_i + D v.
    """
    if r.ndim == 3:                      # several inputs: residues r_ij per mode and input, u and v vectors
        ru, rv = r @ u, r @ v
        p = ru / lam + rv / lam ** 2
        return q + p, -p.sum(axis=1).real + D @ u, -(rv / lam).sum(axis=1).real + D @ v
    p = r * (u / lam + v / lam ** 2)
    g = q + p
    alpha = -p.sum(axis=1).real + D * u
    beta = -(r * (v / lam)).sum(axis=1).real + D * v
    return g, alpha, beta


def _propagate(g: np.ndarray, r: np.ndarray, lam: np.ndarray, u: float, v: float, L: float) -> np.ndarray:
    """q(τ + L) = g e^{λL} − r (u/λ + v/λ²) − r v L/λ (modal output parts at the segment's end)."""
    if r.ndim == 3:
        ru, rv = r @ u, r @ v
        return g * np.exp(lam * L) - (ru / lam + rv / lam ** 2) - rv * (L / lam)
    return g * np.exp(lam * L) - r * (u / lam + v / lam ** 2) - r * (v * L / lam)


def pwl_response_modal_batch(lam: np.ndarray, r: np.ndarray, D: np.ndarray | None, t_knots, u_knots,
                             t: np.ndarray) -> np.ndarray:
    """y (N, T) at times ``t`` (T,) [s] from rest at t = 0 for the PWL input through the knots, held at
    u_knots[0] before the first knot and at u_knots[-1] after the last (modal ramp superposition, exact for
    distinct poles λ ≠ 0): on every segment y = Re Σ g_i e^{λ_i (t−τ)} + α + β (t−τ)."""
    lam = np.asarray(lam, complex)
    r = np.asarray(r, complex)
    N = lam.shape[0]
    D = np.zeros(N) if D is None else np.broadcast_to(np.asarray(D, float).reshape(-1), (N,))
    t = np.asarray(t, float).ravel()
    _, segs = _segments(t_knots, u_knots)
    q = np.zeros_like(lam)
    y = np.full((N, t.size), np.nan)
    for tau, L, u, v in segs:
        g, al, be = _segment_coefficients(q, r, lam, D, u, v)
        sel = (t >= tau) & (t <= tau + L) if np.isfinite(L) else t >= tau
        x = t[sel] - tau
        if x.size:
            y[:, sel] = (np.exp(lam[:, None, :] * x[None, :, None]) @ g[:, :, None])[..., 0].real \
                + al[:, None] + be[:, None] * x[None, :]
        if np.isfinite(L):
            q = _propagate(g, r, lam, u, v, L)
    return y


@dataclass(frozen=True)
class PeakBatch:
    """max_t |y(t)| per point: value, time (inf: the final value is the supremum), final value y(∞),
    search horizon [s] and method code (0 modal, 1 single-point fallback, −1 unstable: NaN)."""

    peak: np.ndarray
    time: np.ndarray
    final_value: np.ndarray
    horizon: np.ndarray
    method: np.ndarray

    @property
    def fallback(self) -> np.ndarray:
        return self.method == METHOD_FALLBACK


def _sample_f_fp(P: np.ndarray, g: np.ndarray, lam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(M, T, 2): Re Σ_i g_i P_ki and Re Σ_i λ_i g_i P_ki (P (T, M, n) from :func:`powers`); and (M, T, 2): the
    bounds Σ_i |λ_i² g_i| |P_ki| and Σ_i |λ_i³ g_i| |P_ki| of |y″| and |y‴| from sample k on (|P_ki| = e^{Re λ_i x_k}
    and the modes only decay: a fast mode that has died out no longer inflates the bounds).

    One real batched matmul on the interleaved (re, im) view: Re(p g) = p_r g_r − p_i g_i.
    """
    M, n = g.shape
    Pm = P.view(float).transpose(1, 0, 2)                               # (M, T, 2n), strided view
    W = np.empty((M, 2 * n, 2))
    h = lam * g
    W[:, 0::2, 0], W[:, 1::2, 0] = g.real, -g.imag
    W[:, 0::2, 1], W[:, 1::2, 1] = h.real, -h.imag
    mag = np.abs(lam)
    w2 = np.abs(g) * mag * mag
    # the decay read every BOUND_STRIDE samples (each bound holds from its block's first sample on): |P| of every
    # sample would cost as much as the sampling itself
    T = P.shape[0]
    sub = P[::BOUND_STRIDE]
    decay = np.sqrt(sub.real ** 2 + sub.imag ** 2).transpose(1, 0, 2) @ np.stack([w2, w2 * mag], axis=2)
    return Pm @ W, np.repeat(decay, BOUND_STRIDE, axis=1)[:, :T]


def _step(lam: np.ndarray, g: np.ndarray, scale: np.ndarray, ppp: int, eps_sig: float) -> np.ndarray:
    """Sampling step [s]: ``ppp`` samples per period 2π/|λ| of the fastest *significant* mode
    (|g_i| ≥ eps_sig · scale); modes below that level cannot move the peak by more than 2 eps_sig·scale."""
    sig = np.abs(g) >= eps_sig * scale[:, None]
    fast = np.max(np.where(sig, np.abs(lam), 0.0), axis=1)
    with np.errstate(divide="ignore"):
        return np.where(fast > 0, 2.0 * np.pi / (ppp * np.where(fast > 0, fast, 1.0)), np.inf)


def _horizon(g: np.ndarray, sigma: np.ndarray, target: np.ndarray, iters: int = 8) -> np.ndarray:
    """An X ≥ 0 with B(X) = Σ_i |g_i| e^{σ_i X} ≤ target (σ < 0), close to the smallest such X.

    φ(X) = ln B(X) − ln target is convex and decreasing, so Newton from X₀ = max_i (crossing of the
    largest single term) (a lower bound of the root) stays on the left of the root; then, since
    φ' ≤ max_i σ_i =: −σ_min, X = x_K + max(φ(x_K), 0)/σ_min satisfies φ(X) ≤ 0 rigorously.
    """
    ag = np.abs(g)
    tgt = target[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        each = np.where(ag > tgt, np.log(ag / tgt) / -sigma, 0.0)
    x = np.max(each, axis=1)
    slow = np.min(-sigma, axis=1)
    lt = np.log(target)
    for _ in range(iters):
        e = ag * np.exp(sigma * x[:, None])
        Bx = e.sum(axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            phi = np.log(Bx) - lt
            dphi = (e * sigma).sum(axis=1) / Bx
            step = np.where((phi > 0) & (Bx > 0), -phi / dphi, 0.0)
        x = x + np.where(np.isfinite(step), step, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        phi = np.log(np.sum(ag * np.exp(sigma * x[:, None]), axis=1)) - lt
    phi = np.where(np.isfinite(phi), phi, 0.0)
    return np.maximum(x + np.maximum(phi, 0.0) / slow * (1.0 + 1e-12), 0.0)


def peak_abs_output_batch(A, B, C, D, t_knots, u_knots, modal: ModalBatch | None = None,
                          points_per_period: int = 10, chunk: int = 32, max_samples: int = 20_000,
                          eps_significant: float = 1e-12, block: int | None = None,
                          cond_limit: float = PEAK_COND_LIMIT, fallback: bool = True) -> PeakBatch:
    """max over t ≥ 0 of |y(t)| from rest, for the SISO PWL input through ``(t_knots, u_knots)`` held at its
    last value after the last knot, for every system of the stack (NaN where unstable).

    Method (modal points, all points at once):

    1. Per input segment [τ, τ + L) with u = u_τ + v x: y(τ + x) = Re Σ g_i e^{λ_i x} + α + β x (exact; see
       :func:`pwl_response_modal_batch`). y and y' are sampled at ``points_per_period`` (10) samples per period
       2π/|λ| of the fastest significant mode (complex powers by doubling, no per-sample exp).
    2. Last segment: decay bound |y(τ + x) − y(∞)| ≤ Σ_i |g_i| e^{Re λ_i x}. Sampling proceeds in chunks of
       ``chunk`` samples, each with the step of the modes still significant at its start
       (|g_i| e^{Re λ_i x₀} ≥ ``eps_significant``·scale), so stiff systems need few samples. The horizon X
       is the smallest x at which the bound is ≤ max(best − |y(∞)|, 1e-13·best) (best: largest |y| so
       far), so no later value can exceed the result (rigorous).
    3. Every sample interval where y' changes sign and whose curvature bound
       max(|y_k|, |y_{k+1}|) + h²/8 · Σ|g_i λ_i²| e^{Re λ_i x₀} (x₀ ≤ x_k) reaches the best sample is refined by
       safeguarded Newton on y' = 0. An interval where y' has one sign at both ends can still hold a maximum (y' dipping
       through zero and back between two samples: found on a pure skyhook's gradient entry, 1.3e-4 low): where its
       bound reaches the best sample and min(|y'_k|, |y'_{k+1}|) ≤ h²/8 · Σ|g_i λ_i³| e^{Re λ_i x₀} (the most y' can
       leave its chord), it is split eightfold until each part either brackets a sign change or cannot hide one.
       The peak is the largest |y| among samples, refined extrema and |y(∞)|.

    Assumption: distinct poles (κ_F ≤ ``cond_limit``; the modal response error grows like ε κ_F). Points that are
    not safely diagonalisable, or that need more than ``max_samples`` samples on a segment, use
    :func:`railtune.lti.timeresp.peak_abs_output` per point (method code 1) unless ``fallback=False``
    (then NaN with code 1).
    """
    mimo = np.ndim(B) == 3
    A, B, C, D = _as_stack_mimo(A, B, C, D) if mimo else _as_stack(A, B, C, D)
    ppp = check_int("points_per_period", points_per_period, 2)
    chunk = check_int("chunk", chunk, 2)
    t_knots, segs = _segments(t_knots, u_knots, B.shape[2] if mimo else 0)
    N = A.shape[0]
    modal = modal_batch(A) if modal is None else modal
    peak = np.full(N, np.nan)
    tpk = np.full(N, np.nan)
    yss = np.full(N, np.nan)
    hor = np.full(N, np.nan)
    method = np.full(N, METHOD_UNSTABLE, dtype=np.int8)
    use = modal.stable & modal.ok & (modal.cond <= cond_limit)
    idx_all = np.nonzero(use)[0]
    too_long = np.zeros(N, bool)
    block = _block_rows(A.shape[1]) if block is None else check_int("block", block, 1)
    for start in range(0, idx_all.size, block):
        idx = idx_all[start:start + block]
        r = _residues_mimo(modal.take(idx), B[idx], C[idx]) if mimo else residues_batch(modal.take(idx), B[idx],
                                                                                                C[idx])
        res = _peak_modal(modal.lam[idx], r, D[idx], segs, ppp, chunk, max_samples, eps_significant)
        p, tp, ys, X, long_, mass = res
        peak[idx], tpk[idx], yss[idx], hor[idx] = p, tp, ys, X
        # the samples are sums of terms of size `mass`: their rounding error relative to the peak is
        # ≈ ε·mass/peak; beyond PEAK_CANCEL_LIMIT (slow modes with large, cancelling g_i) → per-point method
        with np.errstate(divide="ignore", invalid="ignore"):
            cancel = ~(mass <= PEAK_CANCEL_LIMIT * p)
        too_long[idx[cancel]] = True
        method[idx] = METHOD_MODAL
        too_long[idx[long_]] = True
    fb = modal.stable & (~use | too_long)
    for i in np.nonzero(fb)[0]:
        method[i] = METHOD_FALLBACK
        if not fallback:
            peak[i] = tpk[i] = yss[i] = hor[i] = np.nan
            continue
        if mimo:
            sys = StateSpace(A[i], B[i], C[i][None, :], D[i][None, :])
            pr = peak_abs_output(sys, t_knots, np.asarray(u_knots, float), 0)
        else:
            sys = StateSpace(A[i], B[i][:, None], C[i][None, :], np.array([[D[i]]]))
            pr = peak_abs_output(sys, t_knots, np.asarray(u_knots, float).reshape(-1, 1), 0)
        peak[i], tpk[i], yss[i], hor[i] = pr.peak, pr.time, pr.final_value, pr.horizon
    return PeakBatch(peak, tpk, yss, hor, method)


@dataclass(frozen=True)
class _Group:
    """Points ``rows`` of finite segment ``seg`` (start τ, length L) sampled at T common times, with their
    segment coefficients g, α, β."""

    seg: int
    tau: float
    L: float
    rows: np.ndarray
    T: int
    g: np.ndarray
    al: np.ndarray
    be: np.ndarray


#: Points searched together (``peak_abs_output_batch``'s ``block``): about this many (points × states), from 512
#: to 2 048 points (measured on 10⁴-point grids: the 4-state quarter car 26 % faster at 2 048 than at 512 points,
#: the 18-state side view the same from 256 to 2 048).
BLOCK_STATES = 8192


def _block_rows(n_states: int) -> int:
    return max(512, min(2048, BLOCK_STATES // max(n_states, 1)))


#: Largest (rows × samples × modes) sampled as one stack: one point's many delayed segments (the side view's
#: eight wheelset knots) cost NumPy calls, not arithmetic; bigger blocks go group by group (padding costs there).
STACK_BUDGET = 500_000


def _sampled_groups(groups: list[_Group], lam: np.ndarray, budget: int):
    """(group, f, f', x, b2, b3) per group, in order: y and y' at T samples 0 … L of every point of the group, and the
    bounds of |y″| and |y‴| from each sample on (:func:`_sample_f_fp`). All groups
    at once when they fit ``budget`` (padded to the longest; the powers λ^k do not depend on the count, so the
    values are those of group-by-group sampling, tested), else one by one."""
    if not groups:
        return
    R = np.concatenate([grp.rows for grp in groups])
    Tmax = max(grp.T for grp in groups)
    if R.size * Tmax * lam.shape[1] > budget:
        for grp in groups:
            yield (grp, *_sample_group(lam[grp.rows], grp.g, grp.al, grp.be, [grp.L], [grp.T], [grp.rows.size]))
        return
    parts = _sample_group(lam[R], np.concatenate([grp.g for grp in groups]), np.concatenate([grp.al for grp in groups]),
                          np.concatenate([grp.be for grp in groups]), [grp.L for grp in groups],
                          [grp.T for grp in groups], [grp.rows.size for grp in groups])
    at = 0
    for grp in groups:
        sl = slice(at, at + grp.rows.size)
        at += grp.rows.size
        yield (grp, *(a[sl, :grp.T] for a in parts))


def _sample_group(lam: np.ndarray, g: np.ndarray, al: np.ndarray, be: np.ndarray, Ls: list[float], Ts: list[int],
                  counts: list[int]) -> tuple[np.ndarray, ...]:
    """f, f', x, b2, b3 (rows, max T) of consecutive row blocks (``counts``), block k on T_k samples of [0, L_k]."""
    Tmax = max(Ts)
    step = np.repeat([L / (T - 1) for L, T in zip(Ls, Ts)], counts)
    x = np.zeros((lam.shape[0], Tmax))
    at = 0
    for L, T, c in zip(Ls, Ts, counts):
        x[at:at + c, :T] = np.linspace(0.0, L, T)
        at += c
    P = powers(np.exp(lam * step[:, None]), Tmax)
    last = np.repeat(np.asarray(Ts) - 1, counts)
    P[last, np.arange(lam.shape[0])] = np.exp(lam * np.repeat(Ls, counts)[:, None])
    F, bounds = _sample_f_fp(P, g, lam)
    return F[..., 0] + al[:, None] + be[:, None] * x, F[..., 1] + be[:, None], x, bounds[..., 0], bounds[..., 1]


def _peak_modal(lam: np.ndarray, r: np.ndarray, D: np.ndarray, segs, ppp: int, chunk: int, max_samples: int,
                eps_sig: float):
    """The modal peak search of :func:`peak_abs_output_batch` on M points that are all stable and modal."""
    M, n = lam.shape
    pts = np.arange(M)
    q = np.zeros((M, n), complex)
    best = np.zeros(M)
    best_t = np.zeros(M)
    cands = Candidates()
    coefs: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    too_long = np.zeros(M, bool)
    mass = np.zeros(M)          # largest Σ|g_i| + |α| of a segment: the size of what the samples sum
    sigma = lam.real

    def take_best(f: np.ndarray, t: np.ndarray, rows: np.ndarray) -> None:
        k = np.argmax(np.abs(f), axis=1)
        v = np.abs(f[np.arange(len(rows)), k])
        better = v > best[rows]
        best[rows[better]] = v[better]
        best_t[rows[better]] = t[better, k[better]] if t.ndim == 2 else t[k[better]]

    # finite segments: common sample times for all points (the state at each start first, then the samples)
    groups: list[_Group] = []
    for j, (tau, L, u, v) in enumerate(segs[:-1]):
        g, al, be = _segment_coefficients(q, r, lam, D, u, v)
        coefs.append((g, al, be))
        mass = np.maximum(mass, np.abs(g).sum(axis=1) + np.abs(al))
        scale = np.abs(g).sum(axis=1) + np.abs(al) + np.abs(be) * L + 1e-300
        h = _step(lam, g, scale, ppp, eps_sig)
        need = np.ceil(L / h)
        too_long |= need > max_samples
        need = np.clip(np.where(too_long, 0, need), 2, max_samples)
        # points sampled in groups of similar need (geometric levels of 1.5), each with its own uniform grid:
        # a few stiff points no longer set the sample count of the whole block
        level = np.ceil(np.log(need) / np.log(1.5))
        for lv in np.unique(level):
            rows = pts[level == lv]
            groups.append(_Group(j, tau, L, rows, int(np.max(need[rows])) + 1, g[rows], al[rows], be[rows]))
        q = _propagate(g, r, lam, *segs[j][2:], L)
    for grp, f, fp, x, b2, b3 in _sampled_groups(groups, lam, STACK_BUDGET):
        take_best(f, x + grp.tau, grp.rows)
        cands.add(grp.rows, grp.seg, x, f, fp, np.full(grp.rows.size, grp.L / (grp.T - 1)), b2, b3, best[grp.rows])
    # last segment: chunks until the decay-bound horizon
    jl = len(segs) - 1
    tau, _, u, _ = segs[-1]
    g, al, be = _segment_coefficients(q, r, lam, D, u, 0.0 * u)
    coefs.append((g, al, be))
    mass = np.maximum(mass, np.abs(g).sum(axis=1) + np.abs(al))
    y_ss = al
    y_tau = np.abs(g.sum(axis=1).real + al)
    upd = y_tau > best
    best[upd], best_t[upd] = y_tau[upd], tau
    scale = np.abs(g).sum(axis=1) + np.abs(al) + 1e-300
    h = _step(lam, g, scale, ppp, eps_sig)

    def target_of(rows: np.ndarray) -> np.ndarray:
        b = best[rows]
        return np.maximum(np.maximum(b - np.abs(y_ss[rows]), 1e-13 * b), 1e-300)

    X = _horizon(g, sigma, target_of(pts))
    best_at_X = best.copy()             # the horizon only moves (earlier) when the best value grows
    h = np.where(np.isfinite(h), h, np.maximum(X, 1e-300) / chunk)
    s0 = np.zeros(M)
    n_done = np.zeros(M)
    active = pts[X > 0]
    while active.size:
        ga = g[active] * np.exp(lam[active] * s0[active, None])
        # the step follows the modes still significant at the chunk start (fast modes die out first)
        ha = _step(lam[active], ga, scale[active], ppp, eps_sig)
        ha = np.where(np.isfinite(ha), ha, h[active])
        P = powers(np.exp(lam[active] * ha[:, None]), chunk + 1)
        xs = s0[active, None] + ha[:, None] * np.arange(chunk + 1)[None, :]
        F, bounds = _sample_f_fp(P, ga, lam[active])
        f = F[..., 0] + al[active, None]
        fp = F[..., 1]
        take_best(f, xs + tau, active)
        cands.add(active, jl, xs, f, fp, ha, bounds[..., 0], bounds[..., 1], best[active])
        s0[active] += chunk * ha
        n_done[active] += chunk
        grew = active[best[active] > best_at_X[active]]
        if grew.size:
            X[grew] = np.minimum(X[grew], _horizon(g[grew], sigma[grew], target_of(grew)))
            best_at_X[grew] = best[grew]
        long_ = n_done[active] > max_samples
        too_long[active[long_]] = True
        active = active[(s0[active] < X[active]) & ~long_]
    starts = np.array([s[0] for s in segs])
    # intervals whose samples keep y' of one sign but may hide an extremum between them: split until resolved
    hp, hs, ha_, hb_, hub, hm2, hm3 = cands.hidden_arrays()
    keep = hub >= best[hp] * (1.0 - REACH)
    if np.any(keep):
        hp, hs, ha_, hb_, hm2, hm3 = hp[keep], hs[keep], ha_[keep], hb_[keep], hm2[keep], hm3[keep]
        G, AL, BE = gathered_coefficients(coefs, hp, hs, n)
        (tx, tv), (row, a, b, ub, fa, fb) = split_hidden(lam[hp], G, AL, BE, ha_, hb_, hm2, hm3, best[hp])
        raise_best(best, best_t, hp, tv, tx + starts[hs])
        cands.extend(hp[row], hs[row], a, b, ub, fa, fb)
    # refinement of the candidate brackets that may hold the maximum
    cp, cs, ca, cb, cub, cfa, cfb = cands.arrays()
    keep = cub >= best[cp] * (1.0 - REACH)
    cp, cs, ca, cb, cfa, cfb = cp[keep], cs[keep], ca[keep], cb[keep], cfa[keep], cfb[keep]
    if cp.size:
        G, AL, BE = gathered_coefficients(coefs, cp, cs, n)
        xr, fr = refine_extrema(lam[cp], G, AL, BE, ca, cb, cfa, cfb)
        raise_best(best, best_t, cp, np.abs(fr), xr + starts[cs])
    lim = np.abs(y_ss) > best
    best[lim], best_t[lim] = np.abs(y_ss[lim]), np.inf
    return best, best_t, y_ss, X + tau, too_long, mass

