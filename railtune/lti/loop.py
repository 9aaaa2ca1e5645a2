"""Loop metrics of any SISO loop L = K(s) G(s) with ordinary negative feedback (u = −K y).

:func:`loop_metrics` gives, for a controller realisation K and a :class:`~railtune.lti.plant.SisoPlant` G
on a frequency grid: the gain and phase margins (:func:`railtune.lti.margins.loop_margins`; the grid is
extended downwards while a low-gain integrating loop still crosses 0 dB below it), the bandwidth ω_B
(|S| first reaches 1/√2), ‖S‖∞ and, given a weight W, ‖W T‖∞ (the robust-stability peak of a
multiplicative uncertainty bound), ‖T‖∞, ‖K S‖∞, the balanced disk margin α = 1/‖S − 1/2‖∞ (Seiler, Packard &
Gahinet 2020), and the closed-loop stability from the poles of T = KG/(1 + KG).
Every vehicle's loop metrics come from here (tilt-pid-2017 Table 6 is the tilt vehicle's use).

The responses are evaluated directly from the plant's zeros/poles (or state space, or FRF) and the
controller's own K(jω) (or its state space): on arrays for the grid and the margins' crossovers, at single
points in plain complex arithmetic (:class:`ControllerResponse`, :meth:`SisoPlant.point`) for the bounded
scalar searches of the peaks and the bandwidth.
"""

from __future__ import annotations

import collections
import math
import threading
from collections.abc import Callable
from typing import Any

import numpy as np

from railtune.errors import ParameterError
from railtune.lti.margins import bandwidth_from_sensitivity, disk_margins, loop_margins
from railtune.lti.peaks import LIMIT_DECADES, grid_peak, response_peak, sensitivity_peak_of
from railtune.lti.plant import SisoPlant
from railtune.lti.statespace import StateSpace
from railtune.lti.zpk import SortedZpk

__all__ = ["LoopMemo", "LOOP_MEMO", "ControllerResponse", "loop_metrics", "extend_below_gain_crossover",
           "closed_loop_T", "closed_loop_peak", "response_loop_metrics", "RESPONSE_LOOP_KEYS"]


class ControllerResponse:
    """K(jω) of a small SISO state-space controller, on arrays and at single frequencies.

    A diagonal A (a PID's integrator and derivative filter, or no states) is summed term by term,
    Σ cᵢ bᵢ/(jω − aᵢ) + d — what the LU solve of (jωI − A) gives for a diagonal matrix; any other A uses
    the stacked solve of :meth:`StateSpace.freqresp` (arrays) or one dense solve (single frequencies).
    """

    def __init__(self, K: StateSpace) -> None:
        self.K = K
        A = K.A
        self.d = float(K.D[0, 0])
        self.diagonal = not np.any(A - np.diag(np.diag(A)))
        if self.diagonal:
            self._terms = [(float(a), float(b), float(c)) for a, b, c in zip(np.diag(A), K.B[:, 0], K.C[0])]

    def poles(self) -> np.ndarray:
        """Eigenvalues of A (the diagonal itself when A is diagonal, as LAPACK returns it)."""
        if self.diagonal:
            return np.diag(self.K.A).astype(complex)
        return self.K.poles()

    def resp(self, w: np.ndarray) -> np.ndarray:
        w = np.asarray(w, float)
        if not self.diagonal:
            return self.K.freqresp(w)[:, 0, 0]
        s = 1j * w
        if not self._terms:
            return np.full(w.shape, complex(self.d))
        with np.errstate(divide="ignore", invalid="ignore"):
            a, b, c = self._terms[0]
            out = c * (b / (s - a))
            for a, b, c in self._terms[1:]:
                out = out + c * (b / (s - a))
        return out + self.d

    def point(self, w: float) -> complex:
        s = 1j * w
        if self.diagonal:
            out = 0j
            for a, b, c in self._terms:
                out = out + c * (b / (s - a))
            return out + self.d
        K = self.K
        x = np.linalg.solve(s * np.eye(K.nstates) - K.A, K.B[:, 0])
        return complex(K.C[0] @ x + self.d)


def extend_below_gain_crossover(L: Callable[[np.ndarray], np.ndarray], w: np.ndarray,
                                 floor: float = 1e-9) -> np.ndarray:
    """``w`` extended downwards, a decade at a time (same density), while a gain crossover lies below it.

    With integral action |L| → ∞ as ω → 0, so the gain crossover of a low-gain PI/PID sits at ω ≈ k_i G(0),
    below a grid built from the pole magnitudes; without the extension it would be missed (phase margin
    reported as inf, i.e. "no crossover"). The grid is extended while |L| < 1 at its first point and still
    rising towards lower frequencies (|L(ω₀/10)| > 1.01 |L(ω₀)|), down to ``floor`` rad/s.
    """
    w = np.asarray(w, float).ravel()
    if w.size < 2 or not w[0] > 0.0:
        return w
    per_decade = max(10, int(round((w.size - 1) / max(np.log10(w[-1] / w[0]), 1e-12))))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        while w[0] > floor:
            here, below = np.abs(L(np.array([w[0], w[0] / 10.0])))
            if not (here < 1.0 and below > 1.01 * here):
                break
            lo = np.log10(w[0])
            w = np.concatenate([np.logspace(lo - 1.0, lo, per_decade + 1)[:-1], w])
    return w


def closed_loop_T(K: StateSpace, G: StateSpace) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(A, B, C, D) of T = KG/(1 + KG) (negative unity feedback around ``series(K, G)``)."""
    nk, ng = K.nstates, G.nstates
    A = np.zeros((nk + ng, nk + ng))
    A[:nk, :nk] = K.A
    A[nk:, :nk] = G.B @ K.C
    A[nk:, nk:] = G.A
    B = np.vstack([K.B, G.B @ K.D])
    C = np.hstack([G.D @ K.C, G.C])
    D = float((G.D @ K.D)[0, 0])
    if 1.0 + D == 0.0:
        raise ParameterError("controller", repr(K), "a well-posed loop (1 + K(inf) G(inf) != 0)")
    C, D = C / (1.0 + D), D / (1.0 + D)
    return A - B @ C, B * (1.0 - D), C, D


#: The parts :func:`loop_metrics` can compute.
LOOP_PARTS = ("margins", "ms", "rs", "bw", "stability", "disk", "ts", "ks")


def loop_metrics(K: StateSpace, G: SisoPlant, w: np.ndarray, weight: SortedZpk | None = None,
                 Kr: ControllerResponse | None = None, want: set[str] | frozenset[str] | None = None,
                 k_resp: Callable[[np.ndarray], np.ndarray] | None = None) -> dict[str, float | bool | None]:
    """Loop metrics of L = K G with ordinary negative feedback on the grid ``w`` [rad/s] (module docstring).

    ``K``: the controller's SISO realisation (positive convention), ``G``: the plant, ``weight``: W of
    ‖W T‖∞ (``robust_stability_peak``; NaN without one). ``closed_loop_stable`` comes from the poles of
    T = KG/(1 + KG); ``None`` for a plant known only by its frequency response. ``want`` (a subset of
    :data:`LOOP_PARTS`, default all) skips the parts not asked for (their keys are then absent). ``k_resp``:
    ω ↦ K(jω) when the controller has its own (e.g. a PID's eq. (10)); default K's realisation.
    """
    want = frozenset(LOOP_PARTS) if want is None else frozenset(want)
    Kr = ControllerResponse(K) if Kr is None else Kr
    kr = Kr.resp if k_resp is None else k_resp
    w0 = np.asarray(w, float)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        Lw0 = G.response(w0) * kr(w0)
    grid = {"w": w0, "L": Lw0}

    def L(x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, float)
        if x.shape == grid["w"].shape and np.array_equal(x, grid["w"]):
            return grid["L"]
        return G.response(x) * kr(x)

    def Lp(x: np.ndarray) -> np.ndarray:
        """L for the peak and bandwidth searches: single points in plain complex arithmetic (G.point ×
        K.point: ~20× cheaper than NumPy's one-element arrays), arrays as :func:`L`."""
        x = np.asarray(x, float)
        if x.ndim == 1 and x.size <= 4:
            try:
                return np.array([G.point(v) * Kr.point(v) for v in x.tolist()])
            except ZeroDivisionError:          # a pole of G or K exactly at x: NumPy's inf/nan
                pass
        return L(x)

    w = extend_below_gain_crossover(L, w0)
    if w.size != w0.size:
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            grid["w"], grid["L"] = w, G.response(w) * kr(w)
    out: dict[str, float | bool | None] = {}
    if "margins" in want:
        m = loop_margins(L, w)
        out.update(gain_margin=m.gain_margin, gain_margin_db=m.gain_margin_db, phase_margin_deg=m.phase_margin_deg)
    if "ms" in want:
        out["sensitivity_peak"] = sensitivity_peak_of(Lp, w)[0]
    if "bw" in want:
        out["bandwidth_rad_s"] = bandwidth_from_sensitivity(Lp, w)
    if want & {"rs", "stability"}:
        out.update(_robust_part(K, G, w, weight, Lp, "rs" in want))
    if "disk" in want:             # balanced disk margin (skew 0): alpha = 1/||S - 1/2||inf (Seiler et al. 2020)
        peak = sensitivity_peak_of(Lp, w, shift=-0.5)[0]
        out["disk_margin_alpha"] = 1.0 / peak if peak > 0 else float("inf")
    if "ts" in want:
        out["complementary_sensitivity_peak"] = closed_loop_peak(lambda x: (lambda v: v / (1.0 + v))(Lp(x)), w)
    if "ks" in want:
        def KS(x: np.ndarray) -> np.ndarray:
            x = np.asarray(x, float)
            k = np.array([Kr.point(v) for v in x.tolist()]) if k_resp is None and x.size <= 4 else kr(x)
            return k / (1.0 + Lp(x))

        out["control_sensitivity_peak"] = closed_loop_peak(KS, w)
    return out


def closed_loop_peak(F: Callable[[np.ndarray], np.ndarray], w: np.ndarray) -> float:
    """sup over ω ≥ 0 of |F(jω)| for a closed-loop response F (T, K S): the grid refined by
    :func:`railtune.lti.peaks.response_peak`, F at ``LIMIT_DECADES`` beyond the grid's ends standing in for
    ω → 0 and ω → ∞ (as :func:`~railtune.lti.peaks.sensitivity_peak_of` does for S). A limit that is the
    supremum and still rises by more than 1 % from half as many decades out is unbounded (``inf``): an exact
    fractional integrator of order above the plant's zeros makes ‖K S‖∞ infinite at ω → 0, where a rational F
    has long settled. (Half the decades: a plant evaluated numerically reaches its round-off floor further
    out.)"""
    w = np.asarray(w, float)
    w = w[w > 0]
    half = 0.5 * LIMIT_DECADES
    far = np.array([w[0] * 10.0 ** -LIMIT_DECADES, w[-1] * 10.0 ** LIMIT_DECADES,
                    w[0] * 10.0 ** -half, w[-1] * 10.0 ** half])
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        ends = F(far)
        mags = np.abs(ends)
    peak = response_peak(F, w, limits=(complex(ends[0]), complex(ends[1])))[0]
    # rising at a limit that is the supremum (round-off of a vanishing limit, 1e-17 against 1e-16, is not)
    if np.any((mags[:2] > 1.01 * mags[2:]) & (mags[:2] >= peak)):
        return float("inf")
    return peak


#: The keys of :func:`response_loop_metrics`.
RESPONSE_LOOP_KEYS = ("gain_margin_db", "phase_margin_deg", "disk_margin_alpha", "complementary_sensitivity_peak",
                      "control_sensitivity_peak")


def response_loop_metrics(L: Callable[[np.ndarray], np.ndarray], w: np.ndarray,
                          K: Callable[[np.ndarray], np.ndarray] | None = None,
                          S: Callable[[np.ndarray], np.ndarray] | None = None,
                          want: frozenset[str] | set[str] | None = None) -> dict[str, float]:
    """The goal-library loop metrics of a SISO loop known by its responses (exact fractional controllers
    included), on the grid ``w`` [rad/s]: ``L(ω)`` = K G (negative feedback), ``K(ω)`` the controller (for
    ‖K S‖∞), ``S(ω)`` = 1/(1 + L) when the caller has a better-conditioned form (a plant pole on the axis: the
    quarter car's G = s²/(m s² + k_s)); ``want`` a subset of :data:`RESPONSE_LOOP_KEYS` (default all).

    * ``gain_margin_db`` — 20 log10 of :func:`~railtune.lti.margins.loop_margins`' GM (−inf when it is 0);
    * ``phase_margin_deg`` — |PM|: the smallest phase change, lag or lead, that reaches −1 (a skyhook loop
      crosses 0 dB with phase lead, where 180° + ∠L wraps to a negative number for a stable loop);
    * ``disk_margin_alpha`` — the balanced disk margin α = 1/‖S − 1/2‖∞;
    * ``complementary_sensitivity_peak`` — ‖T‖∞, T = L/(1 + L) (1 − S from ``S``);
    * ``control_sensitivity_peak`` — ‖K S‖∞: the controller's output per unit noise on its measurement.

    Every supremum includes ω → 0 and ω → ∞ (the response ``LIMIT_DECADES`` beyond the grid).
    """
    want = frozenset(RESPONSE_LOOP_KEYS) if want is None else frozenset(want)
    w = np.asarray(w, float)
    out: dict[str, float] = {}
    if want & {"gain_margin_db", "phase_margin_deg"}:
        m = loop_margins(L, w)
        gm = m.gain_margin
        out["gain_margin_db"] = 20.0 * math.log10(gm) if gm > 0 else -math.inf
        out["phase_margin_deg"] = abs(m.phase_margin_deg)
    if "disk_margin_alpha" in want:
        out["disk_margin_alpha"] = disk_margins(L, w).alpha
    if S is None:
        def S(x: np.ndarray) -> np.ndarray:
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                return 1.0 / (1.0 + L(x))
    if "complementary_sensitivity_peak" in want:
        out["complementary_sensitivity_peak"] = closed_loop_peak(lambda x: 1.0 - S(x), w)
    if "control_sensitivity_peak" in want and K is not None:
        out["control_sensitivity_peak"] = closed_loop_peak(lambda x: K(x) * S(x), w)
    return out


def _robust_part(K: StateSpace, G: SisoPlant, w: np.ndarray, weight: SortedZpk | None,
                 L: Callable[[np.ndarray], np.ndarray], peak: bool) -> dict[str, float | bool | None]:
    """Closed-loop stability on the plant and (``peak``) ‖W T‖∞."""
    # closed loop on the loop plant and ‖W T‖∞ (as hinf_peak on series(T, W), from the loop response)
    if G.ss is not None:
        A_T, B_T, C_T, D_T = closed_loop_T(K, G.ss)
        stable: bool | None = bool(np.all(np.linalg.eigvals(A_T).real < 0.0)) if A_T.size else True
    else:
        stable = None
    if not peak:
        return {"closed_loop_stable": stable}
    if weight is None:
        rs = float("nan")
    elif stable or (stable is None and G.ss is None):
        wu = np.unique(w)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            Lu = L(wu)
            mags = np.abs(weight.response(1j * wu) * (Lu / (1.0 + Lu)))

        def point(x: float) -> float:
            v = complex(L(np.array([x]))[0])
            try:
                return abs(weight.point(1j * x) * (v / (1.0 + v)))
            except ZeroDivisionError:          # 1 + L = 0 on the axis: not for a stable loop
                return float("inf")

        if G.ss is not None:
            t0 = float(C_T[0] @ np.linalg.solve(-A_T, B_T[:, 0]) + D_T) if A_T.size else D_T
            dc = abs(complex(weight.response(np.array([0j]))[0])) * abs(t0)
            w_inf = abs(weight.gain) if len(weight.zeros) == len(weight.poles) else 0.0
            rs = grid_peak(mags, wu, point, n_refine=3, space="log10", xatol=1e-10, dc=dc, hf=w_inf * abs(D_T))[0]
        else:
            rs = grid_peak(mags, wu, point, n_refine=3, space="log10", xatol=1e-10)[0]
    else:
        rs = float("inf")
    return {"robust_stability_peak": rs, "closed_loop_stable": stable}


class LoopMemo:
    """The last few loop metrics by a key (loop-plant numbers, controller, parts): evaluators of one loop plant
    (a robust design's models at several speeds share the tilt plant's δ_ti → y_ecd channel, which the speed does
    not enter) compute the same margins and peaks once per controller. Unhashable keys are not memoised; the
    values are shared, read them only."""

    def __init__(self, size: int = 16) -> None:
        self.size, self.items = size, collections.OrderedDict()
        self.lock = threading.Lock()

    def get(self, key: tuple, compute: Any) -> dict[str, Any]:
        try:
            hash(key)
        except TypeError:
            return compute()
        with self.lock:
            hit = self.items.get(key)
            if hit is not None:
                self.items.move_to_end(key)
                return hit
        value = compute()
        with self.lock:
            self.items[key] = value
            while len(self.items) > self.size:
                self.items.popitem(last=False)
        return value


#: The process's loop-metrics memo (:class:`LoopMemo`).
LOOP_MEMO = LoopMemo()
