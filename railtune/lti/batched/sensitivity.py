"""‖S‖∞ = sup_ω |1/(1 + L(jω))| of a stack of loops given as one vectorised loop response."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from railtune.errors import ParameterError, check_int
from railtune.lti.peaks import LIMIT_DECADES

__all__ = ["LoopResponse", "SensitivitySquared", "SensitivityBatch", "sensitivity_peak_batch"]


#: L(ω, idx): loop response K(jω)G(jω) at frequencies ω (M, W) [rad/s] of the points ``idx`` (M,) → (M, W).
LoopResponse = Callable[[np.ndarray, np.ndarray], np.ndarray]
#: |S(jω)|²(ω, idx) in closed form, same layout as :data:`LoopResponse` (real (M, W)).
SensitivitySquared = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class SensitivityBatch:
    """‖S‖∞ per point and the frequency [rad/s] where it is attained (0 or inf: a limit)."""

    peak: np.ndarray
    omega: np.ndarray


def _log_grid_size(w_lo: np.ndarray, w_hi: np.ndarray, points_per_decade: int) -> int:
    """Points of the common log grid: ``points_per_decade`` over the widest range [w_lo, w_hi]."""
    return int(np.ceil(np.max(np.log(w_hi) - np.log(w_lo)) / np.log(10.0) * points_per_decade)) + 1


def sensitivity_peak_batch(L: LoopResponse, w_lo: np.ndarray, w_hi: np.ndarray, w_extra: np.ndarray | None = None,
                           limits: tuple[np.ndarray, np.ndarray] | None = None, points_per_decade: int = 10,
                           rel_candidates: float = 0.25, xtol: float = 1e-8, max_iter: int = 80,
                           zoom_points: int = 8, zoom_width: float = 1e-3, parabolic_steps: int = 3,
                           parabolic_shrink: float = 1e-2, parabolic_walk: int = 16,
                           sensitivity_sq: SensitivitySquared | None = None, block: int = 1024,
                           sharp_drop: float = 1e-3, _grid_points: int | None = None) -> SensitivityBatch:
    """sup_{ω ≥ 0} |S(jω)|, S = 1/(1 + L), for N loops given as one vectorised response ``L(ω, idx)``.

    Per point a log grid from ``w_lo`` to ``w_hi`` [rad/s] with ``points_per_decade`` points, merged with
    ``w_extra`` (N, E) (e.g. the closed-loop natural and damped frequencies |p|, |Im p|, where the peaks of
    |S| sit: 1 + L vanishes at the closed-loop poles; repeated values are fine). Every grid local maximum
    within ``rel_candidates`` of the grid maximum is refined in ln ω between the nearest strictly lower
    and higher grid frequencies: a vectorised zoom search (``zoom_points`` samples per step, the bracket
    shrinking to the best sample's neighbours) down to width ``zoom_width``, then ``parabolic_steps``
    three-point parabolic steps (spacing h, h·``parabolic_shrink``, …, not below ``xtol``; a step without its
    best sample at its centre moves to the best one and doubles its spacing, up to ``parabolic_walk`` times); a lobe
    narrower than the bracket (|S| at a bracket end more than ``sharp_drop`` below the best value: a lightly
    damped resonance) keeps zooming until it is resolved, so the parabola sees a smooth peak; when no new
    sample beats the best so far, the bracket closes around that best point. The result
    is the largest |S| evaluated, so it never exceeds the true supremum. The limits ω → 0 and ω → ∞ are
    included: ``limits = (L(0), L(∞))`` (N,) when known exactly, otherwise L at ``w_lo``·1e-6 and
    ``w_hi``·1e6 stands in for them.

    ``sensitivity_sq(ω, idx)``, when given, is |S(jω)|² in closed form (e.g. |D|²/|D + N|² for L = N/D in
    real arithmetic, exact zeros of S included); the search then evaluates it instead of 1/|1 + L|
    (``L`` is still used for the limits when ``limits`` is None). Same result to rounding, ~3× cheaper.

    Assumption: the peak lies inside [w_lo, w_hi] or is one of the limits (|S| monotone outside), and the
    grid resolves the lobes of |S| (the extra frequencies cover resonances narrower than the grid).
    """
    w_lo = np.asarray(w_lo, float).ravel()
    w_hi = np.asarray(w_hi, float).ravel()
    N = w_lo.size
    if N == 0:
        return SensitivityBatch(np.zeros(0), np.zeros(0))
    if np.any(~(w_lo > 0)) or np.any(~(w_hi > w_lo)):
        raise ParameterError("w_lo/w_hi", "the frequency range", "0 < w_lo < w_hi (rad/s) for every point")
    ppd = check_int("points_per_decade", points_per_decade, 2)
    block = check_int("block", block, 1)
    if N > block:
        # blocks of points keep the (points × frequencies) temporaries in cache (measured ~2× at 10⁴ points)
        peak = np.empty(N)
        omega = np.empty(N)
        # one grid size for all blocks (from the widest range of all points): a point's result must not
        # depend on which points share its block
        opts = dict(points_per_decade=ppd, rel_candidates=rel_candidates, xtol=xtol, max_iter=max_iter,
                    zoom_points=zoom_points, zoom_width=zoom_width, parabolic_steps=parabolic_steps,
                    parabolic_shrink=parabolic_shrink, parabolic_walk=parabolic_walk, block=block,
                    sharp_drop=sharp_drop,
                    _grid_points=_log_grid_size(w_lo, w_hi, ppd))
        ex_all = None if w_extra is None else np.asarray(w_extra, float).reshape(N, -1)
        lim_all = None if limits is None else tuple(
            np.broadcast_to(np.asarray(v, complex).reshape(-1), (N,)) for v in limits)
        for s0 in range(0, N, block):
            sl = slice(s0, min(s0 + block, N))

            def L_blk(w: np.ndarray, rows: np.ndarray, _o: int = s0) -> np.ndarray:
                return L(w, rows + _o)

            S2_blk = None
            if sensitivity_sq is not None:
                def S2_blk(w: np.ndarray, rows: np.ndarray, _o: int = s0) -> np.ndarray:
                    return sensitivity_sq(w, rows + _o)

            lim = None if lim_all is None else (lim_all[0][sl], lim_all[1][sl])
            res = sensitivity_peak_batch(L_blk, w_lo[sl], w_hi[sl], None if ex_all is None else ex_all[sl],
                                         lim, sensitivity_sq=S2_blk, **opts)
            peak[sl], omega[sl] = res.peak, res.omega
        return SensitivityBatch(peak, omega)
    idx = np.arange(N)
    llo, lhi = np.log(w_lo), np.log(w_hi)
    W = _log_grid_size(w_lo, w_hi, ppd) if _grid_points is None else int(_grid_points)
    lw = llo[:, None] + (lhi - llo)[:, None] * np.linspace(0.0, 1.0, W)[None, :]
    if w_extra is not None:
        ex = np.asarray(w_extra, float).reshape(N, -1)
        ex = np.where(np.isfinite(ex) & (ex > w_lo[:, None]) & (ex < w_hi[:, None]), ex, w_lo[:, None])
        lw = np.sort(np.concatenate([lw, np.log(ex)], axis=1), axis=1)
        # frequencies closer than the search's resolution ``xtol`` are one: a conjugate pair's |λ| computed a few
        # ulp apart would otherwise be two grid points that pinch the refinement bracket shut (measured: extra
        # frequencies perturbed by 1e-15 relative left 208 of a 10⁴-point grid up to 1 % low). Exact repeats
        # (LAPACK's conjugates) are unchanged.
        keep = np.concatenate([np.ones((N, 1), bool), np.diff(lw, axis=1) >= xtol], axis=1)
        if not np.all(keep):
            src = np.maximum.accumulate(np.where(keep, np.arange(lw.shape[1])[None, :], 0), axis=1)
            lw = np.take_along_axis(lw, src, axis=1)
    w = np.exp(lw)

    def S_of(wv: np.ndarray, rows: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            if sensitivity_sq is not None:
                s = np.sqrt(sensitivity_sq(wv, rows))
            else:
                Lv = L(wv, rows)
                re = 1.0 + Lv.real
                s = 1.0 / np.sqrt(re * re + Lv.imag * Lv.imag)
        s[np.isnan(s)] = np.inf
        return s

    S = S_of(w, idx)
    kmax = np.argmax(S, axis=1)
    best = S[idx, kmax]
    wbest = w[idx, kmax]
    left = np.concatenate([np.full((N, 1), -np.inf), S[:, :-1]], axis=1)
    right = np.concatenate([S[:, 1:], np.full((N, 1), -np.inf)], axis=1)
    is_max = (S >= left) & (S >= right) & (S >= (1.0 - rel_candidates) * best[:, None]) & np.isfinite(S)
    is_max[:, 1:] &= lw[:, 1:] > lw[:, :-1]          # a repeated frequency counts once
    ci, ck = np.nonzero(is_max)
    if ci.size:
        # zoom search in ln ω: K interior samples per call, bracket → neighbours of the best (×2/(K+1)),
        # down to ``zoom_width``; then parabolic steps on 3 samples (h, h/100) around the best point
        # bracket: the nearest strictly lower and higher grid frequencies (the merged grid repeats values)
        Wt = lw.shape[1]
        xk = lw[ci, ck]
        kl = np.maximum(np.sum(lw[ci] < xk[:, None], axis=1) - 1, 0)
        kr = np.minimum(np.sum(lw[ci] <= xk[:, None], axis=1), Wt - 1)
        a = lw[ci, kl]
        b = lw[ci, kr]
        a0, b0 = a.copy(), b.copy()                # the lobe's grid bracket: the walk below starts inside it
        Sa, Sb = S[ci, kl], S[ci, kr]              # |S| at the bracket ends
        K = check_int("zoom_points", zoom_points, 2)
        frac = np.arange(1, K + 1) / (K + 1.0)
        fr = S[ci, ck].copy()
        xr = lw[ci, ck].copy()
        live = np.arange(ci.size)
        zoom_width = max(zoom_width, xtol)
        for _ in range(max_iter):
            width = b[live] - a[live]
            sharp = np.minimum(Sa[live], Sb[live]) < (1.0 - sharp_drop) * fr[live]
            live = live[(width > zoom_width) | (sharp & (width > xtol))]
            if live.size == 0:
                break
            al_, bl = a[live], b[live]
            xs = al_[:, None] + (bl - al_)[:, None] * frac[None, :]
            Sx = S_of(np.exp(xs), ci[live])
            k = np.argmax(Sx, axis=1)
            rows = np.arange(live.size)
            v = Sx[rows, k]
            up = v > fr[live]
            fr[live[up]] = v[up]
            xr[live[up]] = xs[rows, k][up]
            # new bracket: the samples (or old ends) next to the best point so far — a new sample, or the
            # earlier best when every sample is lower (a lobe narrower than the sample spacing)
            j = np.sum(xs < xr[live][:, None], axis=1)                       # xs[j-1] < xr <= xs[j]
            lo_i = np.where(up, k - 1, j - 1)
            hi_i = np.where(up, k + 1, j)
            # (np.minimum/np.maximum, not np.clip: on the few points of a robust design's models its per-call checks
            # were a twentieth of the whole search; same indices)
            lo_c = np.minimum(np.maximum(lo_i, 0), K - 1)
            hi_c = np.minimum(np.maximum(hi_i, 0), K - 1)
            a[live] = np.where(lo_i >= 0, xs[rows, lo_c], al_)
            b[live] = np.where(hi_i <= K - 1, xs[rows, hi_c], bl)
            Sa[live] = np.where(lo_i >= 0, Sx[rows, lo_c], Sa[live])
            Sb[live] = np.where(hi_i <= K - 1, Sx[rows, hi_c], Sb[live])
        h = np.maximum(b - a, xtol) / 4.0
        # a step whose centre is not its best sample (the peak further away: a lobe narrower than the zoom's last
        # bracket, or a shallow one) moves to its best sample and doubles its spacing rather than shrinking it (a
        # shrunk spacing cannot walk to the peak), at most ``parabolic_walk`` times
        steps = np.zeros(ci.size, int)
        walks = np.zeros(ci.size, int)
        live = np.arange(ci.size)
        while live.size:
            xl, hl, rows = xr[live], h[live], np.arange(live.size)
            x3 = np.minimum(np.maximum(xl[:, None] + hl[:, None] * np.array([-1.0, 0.0, 1.0])[None, :],
                                       lw[ci[live], :1]), lw[ci[live], -1:])
            S3 = S_of(np.exp(x3), ci[live])
            with np.errstate(divide="ignore", invalid="ignore"):
                d1 = S3[:, 2] - S3[:, 0]
                d2 = S3[:, 2] - 2.0 * S3[:, 1] + S3[:, 0]
                xv = np.where(d2 < 0, xl - 0.5 * hl * d1 / d2, xl)
            # an end sample above the centre (beyond rounding): the peak lies further out
            walk = ((np.maximum(S3[:, 0], S3[:, 2]) > S3[:, 1] * (1.0 + 1e-12)) & (walks[live] < parabolic_walk)
                    & (xl > a0[live]) & (xl < b0[live]))
            xv = np.minimum(np.maximum(xv, xl - hl), xl + hl)
            Sv = S_of(np.exp(xv)[:, None], ci[live])[:, 0]
            cand_x = np.concatenate([x3, xv[:, None]], axis=1)
            cand_S = np.concatenate([S3, Sv[:, None]], axis=1)
            k = np.argmax(cand_S, axis=1)
            v = cand_S[rows, k]
            up = v > fr[live]
            fr[live[up]] = v[up]
            xr[live[up]] = cand_x[rows, k][up]
            walks[live[walk]] += 1
            h[live[walk]] = 2.0 * hl[walk]
            steps[live[~walk]] += 1
            h[live[~walk]] = np.maximum(hl[~walk] * parabolic_shrink, xtol)
            live = live[steps[live] < parabolic_steps]
        better = fr > best[ci]
        order = np.argsort(-np.where(better, fr, -np.inf), kind="stable")
        first = np.unique(ci[order], return_index=True)[1]
        sel = order[first]
        upd = better[sel]
        best[ci[sel][upd]] = fr[sel][upd]
        wbest[ci[sel][upd]] = np.exp(xr[sel][upd])
    if limits is not None:
        L0 = np.broadcast_to(np.asarray(limits[0], complex).reshape(-1), (N,))
        Linf = np.broadcast_to(np.asarray(limits[1], complex).reshape(-1), (N,))
    else:
        Lends = L(np.stack([w_lo * 10.0 ** -LIMIT_DECADES, w_hi * 10.0 ** LIMIT_DECADES], axis=1), idx)
        L0, Linf = Lends[:, 0], Lends[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        S0 = 1.0 / np.abs(1.0 + L0)
        Sinf = 1.0 / np.abs(1.0 + Linf)
    S0 = np.where(np.isnan(S0), np.inf, S0)
    Sinf = np.where(np.isnan(Sinf), np.inf, Sinf)
    for lim_val, lim_w in ((S0, 0.0), (Sinf, np.inf)):
        upd = lim_val > best
        best[upd] = lim_val[upd]
        wbest[upd] = lim_w
    return SensitivityBatch(best, wbest)
