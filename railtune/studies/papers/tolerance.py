"""Tolerances for comparing computed values with printed ones, derived from what the paper prints.

A published number carries two kinds of rounding: its own last digit, and the rounding of the printed
inputs it was computed from. We compare against

    tolerance = half a unit in the output's last printed digit
              + max over the 2^k corners of the printed inputs' rounding boxes of |f(corner) − f(nominal)|

so a value is a ``match`` exactly when it is consistent with the printed digits of both. For a
re-optimised design variable the optimum itself is only determined up to the *indifference interval*:
the range of the variable over which the constrained optimum of the objective stays within half a unit
of the objective's last printed digit (:func:`indifference_halfwidth`).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping

import numpy as np

from railtune._scipy_lazy import brentq
from railtune.report.scorecard import printed_tolerance

__all__ = ["printed_tolerance", "propagated_rounding", "indifference_halfwidth"]


def propagated_rounding(fn: Callable[[dict[str, float]], Mapping[str, float | None]],
                        nominal: Mapping[str, float], half_units: Mapping[str, float]) -> dict[str, float]:
    """max |fn(corner)[q] − fn(nominal)[q]| over the corners of the inputs' rounding box, per output q.

    ``half_units`` maps the printed inputs to half a unit of their last printed digit; other inputs are
    held at ``nominal``. Outputs that are ``None`` anywhere are left out.
    """
    base = fn(dict(nominal))
    spread: dict[str, float] = {q: 0.0 for q, v in base.items() if v is not None}
    names = list(half_units)
    for signs in itertools.product((-1.0, 1.0), repeat=len(names)):
        p = dict(nominal)
        for name, sgn in zip(names, signs):
            p[name] = nominal[name] + sgn * half_units[name]
        out = fn(p)
        for q in list(spread):
            v = out.get(q)
            if v is None:
                spread.pop(q)
                continue
            spread[q] = max(spread[q], abs(float(v) - float(base[q])))
    return spread


def indifference_halfwidth(profile: Callable[[float], float], x_opt: float, f_opt: float, delta: float,
                           low: float, high: float) -> float:
    """Half-width of {x : profile(x) ≤ f_opt + delta} around ``x_opt`` (the smaller side).

    ``profile(x)`` is the optimum of the objective with the variable fixed at x (other variables
    re-optimised). Each side is bracketed by doubling steps from 1 % of the range, then solved by Brent.
    """
    def g(x: float) -> float:
        return profile(x) - (f_opt + delta)

    widths: list[float] = []
    for direction, limit in ((1.0, high), (-1.0, low)):
        step = 0.01 * (high - low)
        inner = x_opt
        outer = x_opt + direction * step
        found = False
        while (outer - limit) * direction <= 0:
            if g(outer) > 0:
                found = True
                break
            inner, outer = outer, x_opt + direction * 2.0 * abs(outer - x_opt)
        if not found:
            if abs(limit - x_opt) > 1e-9 * (high - low):   # a side at an active bound says nothing
                widths.append(abs(limit - x_opt))
            continue
        root = brentq(g, min(inner, outer), max(inner, outer), xtol=1e-6 * (high - low))
        widths.append(abs(root - x_opt))
    return float(np.min(widths)) if widths else 0.0
