"""Exact responses of stable LTI systems to piecewise-linear inputs on a uniform time grid.

:func:`uniform_pwl_response` samples y(t_k), t_k = k h, of a system in modal form for an input that is a
step at t = 0 plus ramps starting at its knots (held constant outside them), *exactly* at every sample:
between consecutive ramp starts each mode's response is X e^{λ (t − t_a)} + α + β (t − t_a), and the samples
of a segment come from one matrix product with two small tables of exponentials (:func:`_modal_pwl`).
:func:`ramp_plan` prepares the input-dependent part once for many systems (the tilt evaluator's hot path);
:func:`real_modes` keeps one mode of each conjugate pair (their contributions to a real output are
conjugates). :func:`refined_peak` is max |y| of such samples with parabolic refinement away from the
input's kinks; :func:`itae_iae` integrates t|e| and |e| of samples exactly for their interpolant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railtune.lti.timeresp import ModalForm, slope_changes

__all__ = ["RampPlan", "ramp_plan", "slope_changes", "real_modes", "modal_pwl", "uniform_pwl_response",
           "refined_peak", "itae_iae"]


def real_modes(lam: np.ndarray, Bt: np.ndarray, Ct: np.ndarray,
                check: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For a real system, (λ, B̃, 2C̃) of one mode of each conjugate pair plus (λ, B̃, C̃) of the real modes:
    the pair's two contributions to y are conjugates, so Re y is the same. The pairs must be as LAPACK
    returns them for a real matrix (λ_{i+1} = conj λ_i, adjacent) and, with ``check``, have conjugate B̃
    rows and C̃ columns (to 1e-12); otherwise the modes are returned unchanged."""
    up = np.flatnonzero(lam.imag > 0.0)
    lo = up + 1
    if up.size == 0 or lo[-1] >= lam.size or np.count_nonzero(lam.imag < 0.0) != up.size \
            or not np.array_equal(lam[lo], np.conj(lam[up])):
        return lam, Bt, Ct
    if check:
        for M, a, b in ((Bt, Bt[up], Bt[lo]), (Ct, Ct[:, up], Ct[:, lo])):
            if not np.all(np.abs(a - np.conj(b)) <= 1e-12 * max(float(np.max(np.abs(M))), 1e-300)):
                return lam, Bt, Ct
    keep = np.flatnonzero(lam.imag >= 0.0)
    return lam[keep], Bt[keep], Ct[:, keep] * np.where(lam[keep].imag > 0.0, 2.0, 1.0)


@dataclass(frozen=True)
class RampPlan:
    """The ramps of a piecewise-linear input that act on the grid t_k = k h, k < n, and the segments they
    cut it into (:func:`uniform_pwl_response`): everything that depends on the input and grid only."""

    u0: np.ndarray               # input held from t = 0 (m,)
    changes: np.ndarray          # slope changes of the ramps used (J, m)
    starts: np.ndarray           # first sample of each segment (S,), starts[0] = 0
    ends: np.ndarray             # one past its last sample (S,)
    active: np.ndarray           # ramp j started at or before segment s (S, J) as 0/1
    offset: np.ndarray           # t_a − τ_j where active, else 0 (S, J)


def ramp_plan(t_knots: np.ndarray, u_knots: np.ndarray, h: float, n: int, use: np.ndarray) -> RampPlan:
    """Plan of the ramps at the knots flagged in ``use`` (the others must not move the modes)."""
    changes = slope_changes(t_knots, u_knots)
    k0s, taus, rows = [], [], []
    for j, tau in enumerate(t_knots):
        if not use[j]:
            continue
        k0 = int(np.ceil(tau / h - 1e-12))           # first sample at/after τ
        if k0 >= n:
            continue
        k0s.append(max(k0, 0))
        taus.append(float(tau))
        rows.append(j)
    K0 = np.array(k0s, dtype=int)
    starts = np.unique(np.concatenate([[0], K0])).astype(int)
    ends = np.append(starts[1:], n)
    active = (K0[None, :] <= starts[:, None]).astype(float)
    offset = (starts[:, None] * h - np.array(taus, float)[None, :]) * active
    return RampPlan(u_knots[0], changes[rows], starts, ends, active, offset)


_BLOCK = 64


def modal_pwl(plan: RampPlan, lam: np.ndarray, Bt: np.ndarray, Ct: np.ndarray, h: float, n: int) -> np.ndarray:
    """Re C̃ z(t_k) (n, outputs): the modal part of :func:`uniform_pwl_response` (no feedthrough).

    In segment [k_a, k_b) sample k_a + m, m = qB + b (B = 64), has e^{λ h m} = e^{λ h qB} e^{λ h b}, so
    the segment's samples are Re[(Q ⊙ M) Rᵀ] with the small tables Q = e^{λ h qB}, R = e^{λ h b} (a few
    ulp from e^{λ h m} itself): one matrix product per segment and no (samples × modes) table. The
    polynomial part α + β (t − t_a) rides along as three extra columns, Q = [1, qBh, 1], R = [1, 1, bh].
    """
    k, p, B = lam.size, Ct.shape[0], _BLOCK
    nq = -(-n // B)
    b0l = (Bt @ plan.u0) / lam
    Cl = plan.changes @ Bt.T / lam                                     # B̃ s_j / λ   (J, modes)
    ld = lam[None, None, :] * plan.offset[:, :, None]                  # λ (t_a − τ_j)   (S, J, modes)
    act = plan.active[:, :, None]
    Q = np.empty((nq, k + 3), complex)
    Q[:, :k] = np.exp(np.outer((np.arange(nq) * B) * h, lam))
    Q[:, k], Q[:, k + 1], Q[:, k + 2] = 1.0, (np.arange(nq) * B) * h, 1.0
    R = np.empty((B, k + 3), complex)
    R[:, :k] = np.exp(np.outer(np.arange(B) * h, lam))
    R[:, k], R[:, k + 1], R[:, k + 2] = 1.0, 1.0, np.arange(B) * h
    Rr, Ri = np.ascontiguousarray(R.real.T), np.ascontiguousarray(R.imag.T)
    # per segment and mode: X e^{λ(t − t_a)} + α + β (t − t_a), with X, α, β at t_a from the active ramps
    ea = np.exp(lam[None, :] * (plan.starts * h)[:, None])
    X = ea * b0l + np.einsum("sjm,jm->sm", np.exp(ld) * act, Cl / lam)
    alpha = -b0l + np.einsum("sjm,jm->sm", (-1.0 - ld) * act, Cl / lam)
    beta = -(plan.active @ Cl)
    M = np.empty((len(plan.starts), p, k + 3), complex)
    M[:, :, :k] = Ct[None, :, :] * X[:, None, :]
    M[:, :, k] = (alpha @ Ct.T).real
    M[:, :, k + 1] = M[:, :, k + 2] = (beta @ Ct.T).real
    y = np.empty((n, p))
    for i, (ka, kb) in enumerate(zip(plan.starts, plan.ends)):
        m = -(-(kb - ka) // B)
        W = (Q[:m, None, :] * M[i][None, :, :]).reshape(m * p, k + 3)
        Y = W.real @ Rr - W.imag @ Ri                                  # (m·p, B): rows (q, output)
        y[ka:kb] = Y.reshape(m, p, B).transpose(0, 2, 1).reshape(m * B, p)[:kb - ka]
    return y


def uniform_pwl_response(mf: ModalForm, t_knots: np.ndarray, u_knots: np.ndarray, h: float, n: int,
                         rows: list[int]) -> np.ndarray:
    """Outputs ``rows`` (n, len(rows)) at t_k = k h, k = 0 … n−1, from rest at t = 0 — exact.

    Same decomposition as :func:`railtune.lti.timeresp.pwl_response_modal` (a step at 0 and ramps from each
    knot; each mode's ramp response (e^{λτ} − 1 − λτ)/λ²). Between consecutive grid indices at which a
    ramp starts (a *segment* [k_a, k_b)) the set of active ramps is fixed, so each mode's response is
    X_i e^{λ_i h (k − k_a)} + α_i + β_i (t_k − t_a) with X, α, β formed at t_a from the active knots
    (their offsets t_a − τ_j enter exactly). One table e^{λ h m} serves every segment, and only the
    requested outputs are formed, by one (samples × modes) @ (modes × outputs) product per segment; of a
    conjugate pair of modes only one is evaluated (their contributions are conjugates). Inputs are held
    at their first value before the first knot and at their last after the last knot.
    """
    t_knots = np.asarray(t_knots, float).ravel()
    u_knots = np.asarray(u_knots, float).reshape(len(t_knots), -1)
    lam, Bt, Ct = real_modes(mf.lam, mf.Bt, mf.Ct[rows])
    use = np.any(slope_changes(t_knots, u_knots) @ Bt.T != 0.0, axis=1)
    y = modal_pwl(ramp_plan(t_knots, u_knots, h, n, use), lam, Bt, Ct, h, n)
    D = mf.D[rows]
    t = np.arange(n) * h
    for j in np.flatnonzero(np.any(D != 0.0, axis=0)):
        y += np.outer(np.interp(t, t_knots, u_knots[:, j]), D[:, j])
    return y


def refined_peak(y: np.ndarray, h: float, kinks: np.ndarray | None = None) -> tuple[float, int]:
    """max |y| with parabolic interpolation through the largest sample and its neighbours.

    ``kinks``: times [s] (from t = 0, samples every ``h``) where y may jump or break (input knots). A
    parabola through samples straddling one would invent an overshoot (measured: +0.005 rad/s on the roll
    gyro peak at a sharp transition corner), so there the largest sample is the answer.
    """
    a = np.abs(y)
    k = int(np.argmax(a))
    peak = float(a[k])
    if kinks is not None and 0 < k < len(a) - 1 and np.any((kinks > (k - 1) * h) & (kinks < (k + 1) * h)):
        return peak, k
    if 0 < k < len(a) - 1:
        y0, y1, y2 = a[k - 1], a[k], a[k + 1]
        den = y0 - 2.0 * y1 + y2
        if den < 0.0:
            peak = float(y1 - 0.125 * (y2 - y0) ** 2 / den)
    return peak, k


def itae_iae(t: np.ndarray, e: np.ndarray) -> tuple[float, float]:
    """(∫ t|e| dt, ∫ |e| dt) of the piecewise-linear interpolant of samples e(t) — eqs. (11), (12).

    Exact for the interpolant: on an interval without a sign change |e| is linear; with one, it is split
    at the interpolated zero into two triangles. Error O(h²) with respect to the smooth signal.
    """
    t = np.asarray(t, float)
    e = np.asarray(e, float)
    t0, h = t[:-1], np.diff(t)
    a, b = np.abs(e[:-1]), np.abs(e[1:])
    cross = (e[:-1] * e[1:]) < 0.0
    # same sign: ∫|e| = h(a+b)/2; ∫ t|e| = t0 h (a+b)/2 + h²(a/6 + b/3)
    iae = h * (a + b) / 2.0
    itae = t0 * iae + h * h * (a / 6.0 + b / 3.0)
    if np.any(cross):
        ac, bc, hc, tc = a[cross], b[cross], h[cross], t0[cross]
        s = hc * ac / (ac + bc)                    # zero at t0 + s
        r = hc - s
        iae[cross] = (ac * s + bc * r) / 2.0
        itae[cross] = ac * (tc * s / 2.0 + s * s / 6.0) + bc * ((tc + s) * r / 2.0 + r * r / 3.0)
    return float(np.sum(itae)), float(np.sum(iae))
