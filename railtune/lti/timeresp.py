"""Exact time responses of LTI systems to piecewise-linear inputs.

Two exact methods:

* :func:`pwl_response` — first-order-hold (FOH) discretisation: over a step h with linear input,
  x⁺ = Φ x + Γ₁ u + Γ₂ (u⁺ − u), with Φ, Γ₁, Γ₂ read off one block matrix exponential (exact for
  piecewise-linear inputs, any A). Sequential in time; the general reference.
* :func:`pwl_response_modal` — the input is a sum of a step and ramps; in modal coordinates each mode's
  ramp response is b (e^{λt} − 1 − λt)/λ², evaluated at all times at once. Needs a diagonalisable A with
  a well-conditioned eigenvector matrix and no pole at 0; callers fall back to FOH otherwise.

:func:`peak_abs_output` finds max_t |y(t)| over t ≥ 0 for an input that is constant after its last
knot: a grid search to a horizon fixed by a rigorous modal decay bound, then local refinement.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from railtune._scipy_lazy import expm, lfilter, matrix_balance
from railtune.errors import ParameterError, check_int
from railtune.lti.scalar_search import fminbound
from railtune.lti.statespace import StateSpace

__all__ = ["siso_response", "foh_matrices", "zoh_matrices", "pwl_response", "pwl_response_modal", "peak_abs_output",
           "PeakResult", "ModalForm", "modal_form", "held_input_response"]

EIGVEC_COND_LIMIT = 1e7   # Frobenius estimate; modal round-off ~ cond·eps stays below 1e-9
#: lobes of |y| refined (and reported) when their sampled value is within this fraction of the peak
LOBE_FRACTION = 0.9


def foh_matrices(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Φ = e^{Ah}, Γ₁ = ∫₀ʰ e^{Aσ}dσ B, Γ₂ = ∫₀ʰ e^{Aσ}(h−σ)/h dσ B (first-order hold)."""
    n, m = B.shape
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n] = A * h
    M[:n, n:n + m] = B * h
    M[n:n + m, n + m:] = np.eye(m)
    E = expm(M)
    return E[:n, :n], E[:n, n:n + m], E[:n, n + m:]


def zoh_matrices(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """(Φ, Γ) = (e^{Ah}, ∫₀ʰ e^{Aσ}dσ B): the zero-order hold over ``h`` [s] (the first two blocks of
    :func:`foh_matrices`' exponential: exact, and the same numbers)."""
    Phi, Gam, _ = foh_matrices(A, B, h)
    return Phi, Gam


def _input_at(t: np.ndarray, t_knots: np.ndarray, u_knots: np.ndarray) -> np.ndarray:
    return np.stack([np.interp(t, t_knots, u_knots[:, j]) for j in range(u_knots.shape[1])], axis=1)


def _check_knots(t_knots, u_knots, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Knot times (K,) and values (K, m); a 1-D ``u_knots`` of length K is accepted when m == 1."""
    t_knots = np.asarray(t_knots, float).ravel()
    u_knots = np.asarray(u_knots, float)
    K = len(t_knots)
    if K < 1:
        raise ParameterError("t_knots", "an empty array", "at least one knot time")
    if not np.all(np.isfinite(t_knots)) or np.any(np.diff(t_knots) <= 0) or t_knots[0] < 0:
        raise ParameterError("t_knots", t_knots, "finite, strictly increasing times >= 0 s")
    if u_knots.ndim <= 1 and m == 1 and u_knots.size == K:
        u_knots = u_knots.reshape(K, 1)
    if u_knots.shape != (K, m):
        raise ParameterError("u_knots", f"array of shape {u_knots.shape}",
                             f"shape (len(t_knots), ninputs) = ({K}, {m})")
    if not np.all(np.isfinite(u_knots)):
        raise ParameterError("u_knots", "values with non-finite entries", "finite values")
    return t_knots, u_knots


def pwl_response(sys: StateSpace, t_knots, u_knots, t: np.ndarray,
                 x0: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Outputs and states at times ``t`` for the piecewise-linear input through ``(t_knots, u_knots)``.

    The input is linear between knots, held at its first value from t = 0 to the first knot and at its
    last value after the last knot; ``x0`` (default 0) is the state at t = 0, whatever times ``t`` asks
    for (any order, t >= 0). Exact (FOH) at every time in ``t``; the knots are added to the stepping grid
    so each step sees a linear input. Returns ``(y, x)`` with shapes (len(t), p), (len(t), n).
    """
    t = np.asarray(t, float).ravel()
    t_knots, u_knots = _check_knots(t_knots, u_knots, sys.ninputs)
    n = sys.nstates
    if len(t) == 0:
        return np.zeros((0, sys.noutputs)), np.zeros((0, n))
    if not np.all(np.isfinite(t)) or t.min() < 0:
        raise ParameterError("t", f"times in [{t.min():g}, {t.max():g}]",
                             "finite times >= 0 s (x0 is the state at t = 0)")
    x = np.zeros(n) if x0 is None else np.asarray(x0, float).ravel().copy()
    if x.shape != (n,) or not np.all(np.isfinite(x)):
        raise ParameterError("x0", f"array of shape {np.shape(x0)}", f"{n} finite initial states")
    grid = np.union1d(t, t_knots[(t_knots > t.min()) & (t_knots < t.max())])
    u = _input_at(grid, t_knots, u_knots)
    xs = np.zeros((len(grid), n))
    cache: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    if len(grid) and grid[0] > 0:
        # propagate from 0 to the first requested time through the knots before it
        pre = np.union1d([0.0], t_knots[t_knots < grid[0]])
        pre = np.append(pre, grid[0])
        up = _input_at(pre, t_knots, u_knots)
        for k in range(len(pre) - 1):
            Phi, G1, G2 = foh_matrices(sys.A, sys.B, pre[k + 1] - pre[k])
            x = Phi @ x + G1 @ up[k] + G2 @ (up[k + 1] - up[k])
    xs[0] = x
    for k in range(len(grid) - 1):
        h = float(grid[k + 1] - grid[k])
        key = round(h, 12)
        if key not in cache:
            cache[key] = foh_matrices(sys.A, sys.B, h)
        Phi, G1, G2 = cache[key]
        x = Phi @ x + G1 @ u[k] + G2 @ (u[k + 1] - u[k])
        xs[k + 1] = x
    keep = np.searchsorted(grid, t)
    xs = xs[keep]
    y = xs @ sys.C.T + u[keep] @ sys.D.T
    return y, xs


@dataclass(frozen=True)
class ModalForm:
    """A = V diag(λ) V⁻¹ with B̃ = V⁻¹B, C̃ = C V (complex)."""

    lam: np.ndarray
    Bt: np.ndarray
    Ct: np.ndarray
    D: np.ndarray
    cond: float


def modal_form(sys: StateSpace) -> ModalForm | None:
    """The modal form, or ``None`` when A is (nearly) defective or has a pole at the origin."""
    if sys.nstates == 0:
        return None
    # eigenvectors of the balanced Â = T⁻¹AT (T diagonal, powers of two: exact), V = T V̂: the condition
    # number that matters is that of V̂, often orders of magnitude below that of A's own eigenvectors
    Ab, (t, _) = matrix_balance(sys.A, permute=False, separate=True)
    lam, V = np.linalg.eig(Ab)
    return modal_form_from_eig(sys.B / t[:, None], sys.C * t[None, :], sys.D, lam, V)


def modal_form_from_eig(B: np.ndarray, C: np.ndarray, D: np.ndarray, lam: np.ndarray, V: np.ndarray
                        ) -> ModalForm | None:
    """The :class:`ModalForm` from an eigendecomposition (λ, V) at hand — of A or of a balanced T⁻¹AT, with
    B, C then given as T⁻¹B, CT — or ``None`` when a pole is at the origin or ‖V‖_F ‖V⁻¹‖_F exceeds
    :data:`EIGVEC_COND_LIMIT` (the acceptance rules of :func:`modal_form`)."""
    if np.min(np.abs(lam)) < 1e-13 * max(1.0, np.max(np.abs(lam))):
        return None
    try:
        Vi = np.linalg.inv(V)
    except np.linalg.LinAlgError:
        return None
    # ‖V‖_F ‖V⁻¹‖_F bounds the 2-norm condition number from above at the cost of the inverse we need anyway
    cond = float(np.linalg.norm(V) * np.linalg.norm(Vi))
    if not np.isfinite(cond) or cond > EIGVEC_COND_LIMIT:
        return None
    return ModalForm(lam, Vi @ B.astype(complex), C @ V, D, cond)


def held_input_response(mf: ModalForm, u: np.ndarray, dt: float) -> np.ndarray:
    """Outputs (n, p) at t_k = k Δt of the system in modal form ``mf`` from rest, its inputs ``u`` (n, m) held
    constant over each step (zero-order hold): the exact recursion z_{k+1} = e^{λΔt} z_k + (e^{λΔt} − 1)/λ b u_k
    per mode, run by ``scipy.signal.lfilter`` (y_k = Re Σ c z_k + D u_k; y_0 from rest)."""
    u = np.asarray(u, float).reshape(len(u), -1)
    e = np.exp(mf.lam * dt)
    gain = (e - 1.0) / mf.lam
    y = u @ np.asarray(mf.D, float).T
    for j in range(u.shape[1]):
        for i in range(len(mf.lam)):
            z = lfilter([0.0, gain[i] * mf.Bt[i, j]], [1.0, -e[i]], u[:, j])
            y += np.real(np.outer(z, mf.Ct[:, i]))
    return y


def slope_changes(t_knots: np.ndarray, u_knots: np.ndarray) -> np.ndarray:
    """Slope change of the piecewise-linear input at each knot (K, m) (held constant outside the knots): the
    one input decomposition of the exact PWL responses (here and :mod:`railtune.lti.pwl_uniform`)."""
    m = u_knots.shape[1]
    slopes = np.diff(u_knots, axis=0) / np.diff(t_knots)[:, None] if len(t_knots) > 1 else np.zeros((0, m))
    slopes = np.vstack([np.zeros((1, m)), slopes, np.zeros((1, m))])
    return np.diff(slopes, axis=0)


def _ramp_decomposition(t_knots: np.ndarray, u_knots: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """u(t) = u0·1(t) + Σ_j s_j (t − τ_j)·1(t − τ_j) for an input held constant after the last knot."""
    # the input is held at u_knots[0] from t = 0 to the first knot: a step at 0, ramps from the knots on
    return u_knots[0], t_knots, slope_changes(t_knots, u_knots)


def pwl_response_modal(mf: ModalForm, t_knots, u_knots, t: np.ndarray) -> np.ndarray:
    """Outputs (len(t), p) from rest at t = 0, by superposing modal step and ramp responses.

    No input validation (hot path): ``u_knots`` must be (len(t_knots), m) and ``t_knots`` increasing.
    """
    t_knots = np.asarray(t_knots, float).ravel()
    u_knots = np.asarray(u_knots, float).reshape(len(t_knots), -1)
    return _pwl_modal(mf, t_knots, u_knots, _ramp_decomposition(t_knots, u_knots), np.asarray(t, float).ravel())


def _pwl_modal(mf: ModalForm, t_knots: np.ndarray, u_knots: np.ndarray, ramps: tuple, t: np.ndarray) -> np.ndarray:
    """:func:`pwl_response_modal` with the input's ramp decomposition at hand (a peak search evaluates the same
    input at many single times)."""
    y = (_modal_states(mf, ramps, t) @ mf.Ct.T).real
    u = _input_at(t, t_knots, u_knots) if len(t_knots) > 1 else np.repeat(u_knots[:1], len(t), axis=0)
    u = np.where((t < 0)[:, None], 0.0, u)
    return y + u @ mf.D.T


def _modal_states(mf: ModalForm, ramps: tuple[np.ndarray, np.ndarray, np.ndarray], t: np.ndarray) -> np.ndarray:
    """Modal states z (len(t), n) from rest at t = 0 (x = V z) for the input ``ramps`` =
    :func:`_ramp_decomposition` (u0, τ_j, s_j)."""
    u0, taus, s = ramps
    lam = mf.lam[None, :]
    # the complex expm1 of (samples × modes) is the hot path's cost (an approximant loop: 92 modes): a term
    # that is exactly zero — no step (u0 = 0, as the gradient entry from rest), samples before a ramp's knot
    # — is not computed, which changes no bit of the sum
    b0 = mf.Bt @ u0
    if np.any(b0):
        # step response of each mode (per unit of each input): (e^{λt} − 1)/λ; at rest before t = 0
        modal = np.expm1(lam * np.clip(t, 0.0, None)[:, None]) / lam * b0[None, :]      # (T, n)
    else:
        modal = np.zeros((t.size, lam.size), complex)
    for tau, sj in zip(taus, s):
        if not np.any(sj):
            continue
        after = t > tau
        dt = (t[after] - tau)[:, None]
        r = (np.expm1(lam * dt) - lam * dt) / lam ** 2            # (T_after, n)
        modal[after] += r * (mf.Bt @ sj)[None, :]
    return modal


@dataclass(frozen=True)
class PeakResult:
    """max_t |y(t)|, where it occurs, and how it was found."""

    peak: float
    time: float
    final_value: float
    horizon: float
    method: str
    #: refined values of every lobe of |y| within 10 % of the peak (largest first): the peak is their max,
    #: and each is smooth in the system's parameters, which lets an optimiser treat "peak ≤ limit" as a
    #: few smooth constraints instead of one with kinks where the largest lobe changes
    lobes: tuple[float, ...] = ()


def _foh_point_response(sys: StateSpace, t_knots: np.ndarray, u_knots: np.ndarray):
    """A function y(times) (FOH, exact) that restarts from the stored state at the last knot before each time.

    One matrix exponential per requested time instead of one per knot: used for the scalar refinement.
    """
    anchors = np.union1d([0.0], t_knots)
    _, x_anchor = pwl_response(sys, t_knots, u_knots, anchors)
    u_anchor = _input_at(anchors, t_knots, u_knots)

    def response(times: np.ndarray) -> np.ndarray:
        times = np.asarray(times, float).ravel()
        u_t = _input_at(times, t_knots, u_knots)
        out = np.empty((len(times), sys.noutputs))
        for i, (ti, ui) in enumerate(zip(times, u_t)):
            j = int(np.searchsorted(anchors, ti, side="right")) - 1
            h = ti - anchors[j]
            x = x_anchor[j]
            if h > 0:
                Phi, G1, G2 = foh_matrices(sys.A, sys.B, h)
                x = Phi @ x + G1 @ u_anchor[j] + G2 @ (ui - u_anchor[j])
            out[i] = sys.C @ x + sys.D @ ui
        return out

    return response


def peak_abs_output(sys: StateSpace, t_knots, u_knots, output: int | str = 0,
                    points_per_period: int = 20, max_points: int = 200_000) -> PeakResult:
    """max over t ≥ 0 of |y_output(t)| for the PWL input held constant after its last knot (from rest).

    The system must be stable. The search grid runs to a horizon T after the last knot τ at which the
    modal bound |y(t) − y_ss| ≤ Σ_i |c̃_i z_i| e^{Re λ_i (t−τ)} (z = modal state deviation at τ) falls
    below the best peak found minus |y_ss|, so no later peak can exceed it; then the best grid point is
    refined by a bounded scalar search on the exact response. Grid spacing: ``points_per_period`` points
    per period of the fastest mode (and per time constant of the fastest real mode), at least 400 points
    over the span of the knots, plus the knots themselves (where a feedthrough makes |y| kink). Falls
    back to FOH stepping (same grid, ``method="foh"``) when A is not safely diagonalisable (defective or
    nearly so, or a pole at the origin); a system without states gives ``method="static"``.
    """
    points_per_period = check_int("points_per_period", points_per_period, 2)
    max_points = check_int("max_points", max_points, 10)
    t_knots, u_knots = _check_knots(t_knots, u_knots, sys.ninputs)
    if isinstance(output, str):
        oi = sys.output_index(output)
    else:
        oi = check_int("output", output, 0)
        if oi >= sys.noutputs:
            raise ParameterError("output", oi, f"an output index in [0, {sys.noutputs - 1}] or an output name")
    tau = float(t_knots[-1])
    uN = u_knots[-1]
    if sys.nstates == 0:
        # y = D u is piecewise linear: its extreme values are at the knots (held from t = 0)
        vals = np.abs(u_knots @ sys.D[oi])
        k = int(np.argmax(vals))
        y_ss = float(sys.D[oi] @ uN)
        return PeakResult(float(vals[k]), 0.0 if k == 0 else float(t_knots[k]), y_ss, tau, "static")
    # the poles from the modal form's eigendecomposition when there is one (an approximant loop's 92 states: a
    # second eigendecomposition was ~8 % of an exact deflection); they decide stability and bound the search
    mf = modal_form(sys)
    lam = mf.lam if mf is not None else sys.poles()
    if not np.all(lam.real < 0):
        raise ParameterError("sys", "an unstable system", "a stable system (the peak would be unbounded)")
    x_ss = -np.linalg.solve(sys.A, sys.B @ uN)
    y_ss = float(sys.C[oi] @ x_ss + sys.D[oi] @ uN)
    fastest = float(np.max(np.abs(lam)))
    # Only modes whose oscillating part can be seen in y need resolving: mode i's transient in the
    # step/ramp responses has amplitude |c̃_i b̃_i·u0|/|λ_i| + Σ_j |c̃_i b̃_i·s_j|/|λ_i|²; modes below
    # 1e-10 of the largest (e.g. an approximant's far band-edge poles) cannot move the peak. Without a
    # trustworthy modal form (FOH fallback) the same estimate from a plain eigendecomposition still picks
    # the grid step — the response itself then comes from exact FOH stepping.
    ramps = _ramp_decomposition(t_knots, u_knots)
    if mf is not None:
        lam_a, Bt, Ct = mf.lam, mf.Bt, mf.Ct
    else:
        lam_a, V_a = np.linalg.eig(sys.A)
        try:
            Bt = np.linalg.solve(V_a, sys.B.astype(complex))
            Ct = sys.C @ V_a
        except np.linalg.LinAlgError:
            Bt = Ct = None
    if Bt is not None and np.all(np.isfinite(Bt)):
        u0, _, slopes = ramps
        amp = np.abs(Ct[oi] * (Bt @ u0)) / np.abs(lam_a)
        amp = amp + np.abs(Ct[oi][:, None] * (Bt @ slopes.T)).sum(axis=1) / np.abs(lam_a) ** 2
        seen = amp > 1e-10 * max(float(amp.max()), abs(float(sys.C[oi] @ x_ss)), 1e-300)
        fastest = float(np.max(np.abs(lam_a[seen]))) if np.any(seen) else fastest
    # the FOH fallback (defective or nearly defective A) samples twice as densely: no modal picture there
    dt = 2.0 * np.pi / fastest / (points_per_period if mf is not None else 2 * points_per_period)
    span = tau - float(t_knots[0])
    if span > 0:
        dt = min(dt, span / 400.0)
    if mf is not None:
        def response(times: np.ndarray) -> np.ndarray:
            return _pwl_modal(mf, t_knots, u_knots, ramps, np.asarray(times, float).ravel())[:, oi]
        point_response = response
    else:
        def response(times: np.ndarray) -> np.ndarray:
            return pwl_response(sys, t_knots, u_knots, times)[0][:, oi]
        _point = _foh_point_response(sys, t_knots, u_knots)

        def point_response(times: np.ndarray) -> np.ndarray:
            return _point(times)[:, oi]
    if mf is not None:
        # modal deviation from the final state at the last knot: z(τ) − z_ss, z_ss = −B̃ u_N / λ
        lam_e = mf.lam
        z_tau = _modal_states(mf, ramps, np.array([tau]))[0]
        coeff = np.abs(mf.Ct[oi] * (z_tau + (mf.Bt @ uN) / lam_e))
        bound_ok = True
    else:
        _, x_tau = pwl_response(sys, t_knots, u_knots, np.array([tau]))
        dev = x_tau[0] - x_ss
        lam_e, V = np.linalg.eig(sys.A)
        try:
            bound_ok = bool(np.linalg.cond(V) < 1e12)
            zc = np.linalg.solve(V, dev.astype(complex))
            coeff = np.abs((sys.C[oi] @ V) * zc)
        except np.linalg.LinAlgError:
            bound_ok = False
    # Windows [t0, t1] of doubling length after the last knot. Each window's step resolves the modes that
    # can still matter there: a mode whose bound |c̃_i z_i| e^{Re λ_i (t0 − τ)} is below 1e-9 of the
    # current peak cannot change the peak, so slow approximant poles (band edges) do not force a fine
    # grid over their long time constants.
    horizon = tau + 10.0 * points_per_period * dt          # ten periods of the fastest mode
    best = 0.0
    t0 = 0.0
    times_all = []
    vals_all = []
    first = True
    while True:
        step = dt
        if bound_ok and not first and best > 0:
            active = coeff * np.exp(lam_e.real * (t0 - tau)) > 1e-9 * best
            if np.any(active):
                step = max(dt, 2.0 * np.pi / float(np.max(np.abs(lam_e[active]))) / points_per_period)
        npts = int(np.ceil((horizon - t0) / step)) + 1
        if npts > max_points:
            npts = max_points + 1
        times = np.linspace(t0, horizon, npts)
        if first:
            times = np.union1d(times, t_knots)
            first = False
        vals = response(times)
        times_all.append(times)
        vals_all.append(vals)
        best = max(best, float(np.max(np.abs(vals))))
        if not bound_ok:
            if horizon - tau >= 10.0 / float(np.min(-lam.real)) or horizon - tau > 1e6 * (tau + dt):
                break
            t0, horizon = horizon, tau + 2.0 * (horizon - tau)
            continue
        tail = abs(y_ss) + float(np.sum(coeff * np.exp(lam_e.real * (horizon - tau))))
        # (within 1e-12 relative of max(best, |y_ss|): a final value approached from below ends the search too)
        if tail <= max(best, abs(y_ss)) * (1.0 + 1e-12) or horizon - tau > 1e4 / max(float(np.min(-lam.real)), 1e-12):
            break
        t0, horizon = horizon, tau + 2.0 * (horizon - tau)
    times = np.concatenate(times_all)
    vals = np.abs(np.concatenate(vals_all))
    order = np.argsort(times, kind="stable")
    times, vals = times[order], vals[order]
    k = int(np.argmax(vals))
    peak, tpk = float(vals[k]), float(times[k])
    # Refine every sampled local maximum that could hide the true peak (two lobes can be within the
    # sampling error of each other): all local maxima within 1 % of the best sample.
    interior = np.nonzero((vals[1:-1] >= vals[:-2]) & (vals[1:-1] >= vals[2:]))[0] + 1
    cands = [i for i in interior if vals[i] >= LOBE_FRACTION * peak] or [k]
    # After the last knot |y(t) − y_ss| <= Σ|c̃_i z_i| e^{Re λ_i (t − τ)}. Where that bound is below 1e-12 of
    # max(best sample, |y_ss|) the response has settled (its lobes are rounding noise around y_ss, thousands of
    # them for a slowly settling response): such a lobe keeps its sampled value instead of being refined,
    # which changes nothing above 1e-12 relative.
    scale = max(peak, abs(y_ss))

    def settled(i: int) -> bool:
        t_lo = times[max(i - 1, 0)]
        return bound_ok and t_lo > tau and float(np.sum(coeff * np.exp(lam_e.real * (t_lo - tau)))) <= 1e-12 * scale

    lobes = []
    for i in cands:
        lo, hi = times[max(i - 1, 0)], times[min(i + 1, len(times) - 1)]
        value = float(vals[i])
        if hi > lo and not (i != k and settled(i)):
            # SciPy's bounded Brent, step for step, without importing scipy.optimize (scalar_search)
            x_best, f_best = fminbound(lambda x: -abs(float(point_response(np.array([x]))[0])), lo, hi, 1e-10)
            if -f_best > value:
                value = float(-f_best)
                if value > peak:
                    peak, tpk = value, float(x_best)
        lobes.append(value)
    if abs(y_ss) > peak:
        peak, tpk = abs(y_ss), float("inf")
        lobes.append(peak)
    return PeakResult(peak, tpk, y_ss, float(horizon), "modal" if mf is not None else "foh",
                      tuple(sorted(lobes, reverse=True)))


def siso_response(sys) -> Callable[[np.ndarray], np.ndarray]:
    """ω ↦ H(jω) of a SISO :class:`~railtune.lti.StateSpace` for repeated evaluation: by its modal form,
    H = Σ_i c̃_i b̃_i/(jω − λ_i) + D (O(n) per frequency), when A is safely diagonalisable
    (:func:`railtune.lti.timeresp.modal_form`), else by :func:`freqresp`."""
    mf = modal_form(sys)
    if mf is None:
        return lambda w: sys.freqresp(np.asarray(w, float))[:, 0, 0]
    r = mf.Ct[0] * mf.Bt[:, 0]
    d = complex(mf.D[0, 0])
    lam = mf.lam

    def H(w: np.ndarray) -> np.ndarray:
        s = 1j * np.asarray(w, float)
        return (r[None, :] / (s[..., None] - lam[None, :])).sum(axis=-1) + d

    return H
