"""Composite Gauss–Legendre quadrature on frequency panels (ride quality over a band, exact fractional loops).

:func:`gauss_legendre_panels` gives nodes and weights for ∫ g(f) df over panels with the given edges;
:func:`gauss_legendre_log` the same on panels equally spaced in log f. A caller estimates its error by the
difference to a lower-order rule on the same panels; :func:`refine_log_panels` halves the panels where that
error is too large until it is not (a lightly damped resonance narrower than a panel).
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

__all__ = ["gauss_legendre_panels", "gauss_legendre_log", "log_panel_edges", "refine_log_panels"]


@functools.lru_cache(maxsize=8)
def _legendre(nodes: int) -> tuple[np.ndarray, np.ndarray]:
    return np.polynomial.legendre.leggauss(nodes)


def gauss_legendre_panels(edges: np.ndarray, nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes f and weights for ∫ g(f) df as ``nodes``-point Gauss–Legendre rules on the panels between the
    increasing ``edges`` (linear in f)."""
    x, wq = _legendre(int(nodes))
    e = np.asarray(edges, float)
    a, b = e[:-1, None], e[1:, None]
    f = 0.5 * (b - a) * x[None, :] + 0.5 * (a + b)
    return f.ravel(), (0.5 * (b - a) * wq[None, :]).ravel()


def log_panel_edges(f_lo: float, f_hi: float, panels_per_decade: int) -> np.ndarray:
    """Edges in u = ln f of the panels of :func:`gauss_legendre_log` (node block k lies on panel k)."""
    return np.linspace(np.log(f_lo), np.log(f_hi), int(np.ceil(np.log10(f_hi / f_lo) * panels_per_decade)) + 1)


@functools.lru_cache(maxsize=16)
def gauss_legendre_log(f_lo: float, f_hi: float, nodes: int, panels_per_decade: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes f [Hz] and weights for ∫ g(f) df as Gauss–Legendre panels in log f."""
    x, wq = _legendre(int(nodes))
    edges = log_panel_edges(f_lo, f_hi, panels_per_decade)
    a, b = edges[:-1, None], edges[1:, None]
    u = 0.5 * (b - a) * x[None, :] + 0.5 * (a + b)
    f = np.exp(u)
    return f.ravel(), (0.5 * (b - a) * wq[None, :] * f).ravel()


def refine_log_panels(g: Callable[[np.ndarray], np.ndarray], a: np.ndarray, b: np.ndarray, values: np.ndarray,
                      tol: float, nodes: int = 12, max_depth: int = 40, max_panels: int = 4096
                      ) -> tuple[float, float]:
    """Adaptive ∫ g(f) df over panels [a_i, b_i] in u = ln f (f [Hz]; g vectorised over f), each given with its
    ``nodes``-point Gauss–Legendre value: every panel is halved and both halves integrated; the halves are accepted
    when they agree with the whole to tol · (b − a)/Σ(b − a), else refined in turn, at most ``max_depth`` times and
    while at most ``max_panels`` are live (what is left then counts with its last difference); ``tol`` is
    never taken below rounding (64 ε Σ|values|). Returns (integral, error estimate: the sum of the accepted
    differences, conservative for the halves' sum)."""
    x, wq = _legendre(int(nodes))
    a, b, values = (np.asarray(v, float).ravel() for v in (a, b, values))
    width = float(np.sum(b - a))
    tol = max(float(tol), 64.0 * np.finfo(float).eps * float(np.sum(np.abs(values))))
    total = err = 0.0
    diff = np.zeros(0)
    for _ in range(max_depth):
        if a.size == 0 or a.size > max_panels:
            break
        m = 0.5 * (a + b)
        lo, hi = np.concatenate([a, m]), np.concatenate([m, b])
        half = 0.5 * (hi - lo)[:, None]
        f = np.exp(half * x[None, :] + 0.5 * (lo + hi)[:, None])
        parts = (g(f.ravel()).reshape(f.shape) * f * half * wq[None, :]).sum(axis=1)
        n = a.size
        halves = parts[:n] + parts[n:]
        diff = np.abs(halves - values)
        ok = diff <= tol * (b - a) / width
        total += float(halves[ok].sum())
        err += float(diff[ok].sum())
        keep = np.nonzero(~ok)[0]
        a, b = np.concatenate([lo[keep], lo[n + keep]]), np.concatenate([hi[keep], hi[n + keep]])
        values, diff = np.concatenate([parts[keep], parts[n + keep]]), np.concatenate([diff[keep], diff[keep]]) / 2
    return total + float(values.sum()), err + float(diff.sum())
