"""The one ‖·‖∞ search of railtune: sup over ω ≥ 0 of a magnitude, grid plus bounded refinement.

:func:`grid_peak` is the kernel: the highest grid maxima of a magnitude sampled on an increasing grid are
refined by a bounded Brent search (:func:`railtune.lti.scalar_search.fminbound`, SciPy's algorithm step for
step) between their grid neighbours, in ln ω or log10 ω, and the values at ω = 0 and ω → ∞ are candidates
too, so a supremum approached only asymptotically is found. Everything else is a front to it:

* :func:`response_peak` — a response given as a vectorised function F(ω) (rational or fractional);
* :func:`sensitivity_peak_of` — ‖S‖∞, S = 1/(1 + L), for a loop response L(ω), the limits ω → 0, ∞ included
  (exactly when L(0), L(∞) are known, otherwise L six decades beyond the grid ends);
* :func:`railtune.lti.norms.hinf_peak` (σ_max of a state-space system), the loop metrics of
  :mod:`railtune.lti.loop` (‖S‖∞, ‖W_δ T‖∞) and :func:`railtune.lti.margins.sensitivity_peak` call it.

The batched kernel :func:`railtune.lti.batched.sensitivity_peak_batch` is the same search vectorised over
many loops (a zoom search instead of Brent, same limits rule).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from railtune.lti.scalar_search import fminbound

__all__ = ["grid_peak", "response_peak", "sensitivity_peak_of", "LIMIT_DECADES"]

#: Where a limit ω → 0 or ω → ∞ is not known exactly, the response this many decades beyond the grid ends
#: stands in for it (also in the batched search).
LIMIT_DECADES = 6.0

_SPACES: dict[str, tuple[Callable[[float], float], Callable[[float], float]]] = {
    # (to the search variable, back to ω); the NumPy and math forms as each caller had them, so that the
    # iterates and hence the results stay bitwise what they were before the searches were merged
    "ln": (lambda w: float(np.log(w)), lambda x: float(np.exp(x))),
    "log10": (math.log10, lambda x: 10.0 ** x),
}


def grid_peak(mags: np.ndarray, w: np.ndarray, point: Callable[[float], float], n_refine: int = 1,
              space: str = "ln", xatol: float = 1e-12, dc: float | None = None,
              hf: float | None = None) -> tuple[float, float]:
    """(peak, ω [rad/s]) of a magnitude sampled as ``mags`` on the increasing grid ``w``, refined.

    The ``n_refine`` highest grid maxima (the global one first, then the interior local maxima by height)
    are refined by a bounded search in ``space`` ("ln" or "log10" ω, tolerance ``xatol`` in that variable)
    between their neighbours, using ``point(ω)`` (the magnitude at one frequency, a Python float); then
    the values at ω = 0 (``dc``) and ω → ∞ (``hf``), when given, are candidates (returned ω: 0 or inf).
    NaN samples are ignored; an infinite sample (a pole on the axis) is the peak.
    """
    to_x, to_w = _SPACES[space]
    mags = np.where(np.isnan(mags), -np.inf, mags)
    k0 = int(np.argmax(mags))
    best, wbest = float(mags[k0]), float(w[k0])
    interior = np.nonzero((mags[1:-1] >= mags[:-2]) & (mags[1:-1] >= mags[2:]))[0] + 1
    cand = [k0] + [int(k) for k in interior[np.argsort(-mags[interior])] if k != k0]
    last = len(w) - 1
    for k in cand[:max(int(n_refine), 1)]:
        lo = float(w[max(k - 1, 0)])
        hi = float(w[min(k + 1, last)])
        if not (0.0 < lo < hi) or not math.isfinite(best):
            continue
        x, f = fminbound(lambda v: -point(to_w(v)), to_x(lo), to_x(hi), xatol)
        if -f > best:
            best, wbest = -f, to_w(x)
    if dc is not None and dc > best:
        best, wbest = float(dc), 0.0
    if hf is not None and hf > best:
        best, wbest = float(hf), float("inf")
    return best, wbest


def response_peak(F: Callable[[np.ndarray], np.ndarray], w: np.ndarray,
                  limits: tuple[complex | None, complex | None] = (None, None),
                  n_refine: int = 1) -> tuple[float, float]:
    """(max |F(jω)|, argmax ω [rad/s]) over ω ≥ 0: grid ``w`` (log-spaced) refined by :func:`grid_peak`.

    ``limits`` are the known values F(0) and F(j∞) (e.g. |S| → 1 at both ends for a loop that rolls off at
    both ends); where given they are candidates too.
    """
    w = np.asarray(w, float)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        mags = np.abs(F(w))

    def point(x: float) -> float:
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            v = float(np.abs(F(np.array([x])))[0])
        return v if not math.isnan(v) else -math.inf

    dc, hf = (None if v is None else abs(v) for v in limits)
    return grid_peak(mags, w, point, n_refine=n_refine, dc=dc, hf=hf)


def sensitivity_peak_of(L: Callable[[np.ndarray], np.ndarray], w: np.ndarray,
                        limits: tuple[complex | None, complex | None] | None = None,
                        n_refine: int = 1, shift: float = 0.0) -> tuple[float, float]:
    """(‖S + shift‖∞, ω [rad/s]) with S = 1/(1 + L(jω)) for a loop response ``L(ω)`` on the grid ``w`` (ω > 0
    used); ``shift`` = 0 gives ‖S‖∞, (σ − 1)/2 the disk margin's ‖S + (σ − 1)/2‖∞.

    ``limits = (L(0), L(∞))`` when known (``inf`` for an integrator); by default L at ``LIMIT_DECADES``
    decades below and above the grid ends stands in for them, so |S| → 1 of a loop that rolls off is found
    even when the grid stops short.
    """
    w = np.asarray(w, float)
    w = w[w > 0]
    if limits is None:
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            ends = L(np.array([w[0] * 10.0 ** -LIMIT_DECADES, w[-1] * 10.0 ** LIMIT_DECADES]))
        limits = (complex(ends[0]), complex(ends[1]))

    def s_limit(v: complex | None) -> complex | None:
        if v is None:
            return None
        return shift if not np.isfinite(v) else (np.inf if v == -1.0 else 1.0 / (1.0 + v) + shift)

    def S(x: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            return 1.0 / (1.0 + L(x)) + shift

    return response_peak(S, w, limits=(s_limit(limits[0]), s_limit(limits[1])), n_refine=n_refine)
