"""Allocation-free scalar searches for the hot loops of the design-point metrics.

:func:`fminbound` is SciPy's bounded Brent minimiser (``minimize_scalar(method="bounded")``, itself
Forsythe–Malcolm–Moler ``fmin``) transcribed to plain Python floats: the same arithmetic in the same order,
so the same iterates and the same result for the same function values, without NumPy scalar operations or
the ``OptimizeResult`` machinery (≈ 10× less overhead per iteration). The ‖·‖∞ search built on it is
:func:`railtune.lti.peaks.grid_peak`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

__all__ = ["fminbound"]

_SQRT_EPS = math.sqrt(2.2e-16)
_GOLDEN = 0.5 * (3.0 - math.sqrt(5.0))


def fminbound(func: Callable[[float], float], x1: float, x2: float, xatol: float = 1e-5,
              maxiter: int = 500) -> tuple[float, float]:
    """(x, f(x)) minimising ``func`` on [x1, x2]: SciPy's ``_minimize_scalar_bounded``, step for step.

    ``func`` takes and returns a Python float. Requires finite x1 <= x2 (not checked: hot path).
    """
    a, b = float(x1), float(x2)
    fulc = a + _GOLDEN * (b - a)
    nfc, xf = fulc, fulc
    rat = e = 0.0
    x = xf
    fx = func(x)
    num = 1
    ffulc = fnfc = fx
    xm = 0.5 * (a + b)
    tol1 = _SQRT_EPS * abs(xf) + xatol / 3.0
    tol2 = 2.0 * tol1
    while abs(xf - xm) > (tol2 - 0.5 * (b - a)):
        golden = True
        if abs(e) > tol1:                                   # parabolic fit
            golden = False
            r = (xf - nfc) * (fx - ffulc)
            q = (xf - fulc) * (fx - fnfc)
            p = (xf - fulc) * q - (xf - nfc) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            q = abs(q)
            r = e
            e = rat
            if abs(p) < abs(0.5 * q * r) and p > q * (a - xf) and p < q * (b - xf):
                rat = (p + 0.0) / q
                x = xf + rat
                if (x - a) < tol2 or (b - x) < tol2:
                    d = xm - xf
                    rat = tol1 * ((d > 0.0) - (d < 0.0) + (d == 0.0))
            else:
                golden = True
        if golden:                                          # golden-section step
            e = (a - xf) if xf >= xm else (b - xf)
            rat = _GOLDEN * e
        si = (rat > 0.0) - (rat < 0.0) + (rat == 0.0)
        x = xf + si * max(abs(rat), tol1)
        fu = func(x)
        num += 1
        if fu <= fx:
            if x >= xf:
                a = xf
            else:
                b = xf
            fulc, ffulc = nfc, fnfc
            nfc, fnfc = xf, fx
            xf, fx = x, fu
        else:
            if x < xf:
                a = x
            else:
                b = x
            if (fu <= fnfc) or (nfc == xf):
                fulc, ffulc = nfc, fnfc
                nfc, fnfc = x, fu
            elif (fu <= ffulc) or (fulc == xf) or (fulc == nfc):
                fulc, ffulc = x, fu
        xm = 0.5 * (a + b)
        tol1 = _SQRT_EPS * abs(xf) + xatol / 3.0
        tol2 = 2.0 * tol1
        if num >= maxiter:
            break
    return xf, fx
