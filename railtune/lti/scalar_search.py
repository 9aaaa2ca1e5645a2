"""Allocation-free scalar searches for the hot loops of the design-point metrics.

:func:`fminbound` is SciPy's bounded Brent minimiser (``minimize_scalar(method="bounded")``, itself
Forsythe–Malcolm–Moler ``fmin``) transcribed to plain Python floats: the same arithmetic in the same order,
so the same iterates and the same result for the same function values, without NumPy scalar operations or
the ``OptimizeResult`` machinery (≈ 10× less overhead per iteration). The ‖·‖∞ search built on it is
:func:`railtune.lti.peaks.grid_peak`.

:func:`brentq` is SciPy's ``optimize.brentq`` (Brent 1973, ``zeroin``; SciPy's C ``brentq.c``) transcribed the
same way. Both exist for one more reason than overhead: ``import scipy.optimize`` costs 0.2–0.35 s (it loads
``linprog``, ``scipy.sparse`` and more), which a one-point command (``railtune assess``) would otherwise pay
for two scalar searches. Tests check both against SciPy's result, bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from railtune.errors import ParameterError

__all__ = ["fminbound", "brentq", "RootNotBracketedError"]

_SQRT_EPS = math.sqrt(2.2e-16)
_RTOL_MIN = 4.0 * 2.220446049250313e-16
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


class RootNotBracketedError(ValueError):
    """f(a) and f(b) have the same sign (the message SciPy's brentq gives for it)."""


def brentq(func: Callable[[float], float], a: float, b: float, xtol: float = 2e-12,
           rtol: float = 8.881784197001252e-16, maxiter: int = 100, disp: bool = True) -> float:
    """A root of ``func`` in [a, b] (f(a), f(b) of opposite signs): SciPy's ``optimize.brentq``, step for step.

    The same defaults and convergence test |x − x*| ≤ (xtol + rtol |x|)/2 as SciPy; after ``maxiter`` iterations
    a ``RuntimeError`` as in SciPy (``disp=False``: the last iterate). ``func`` takes and returns a float; a NaN
    value raises :class:`ValueError` (SciPy ≥ 1.11 does the same).
    """
    if not xtol > 0:                                     # SciPy's own argument checks
        raise ParameterError("xtol", xtol, "a tolerance > 0")
    if not rtol >= _RTOL_MIN:
        raise ParameterError("rtol", rtol, f"a relative tolerance >= 4 eps = {_RTOL_MIN:g}")
    if not (isinstance(maxiter, int) and maxiter >= 1):
        raise ParameterError("maxiter", maxiter, "an integer >= 1")
    xpre, xcur = float(a), float(b)
    xblk = fblk = spre = scur = 0.0
    fpre, fcur = _value(func, xpre), _value(func, xcur)
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    if math.copysign(1.0, fpre) == math.copysign(1.0, fcur):
        raise RootNotBracketedError("f(a) and f(b) must have different signs")
    for _ in range(maxiter):
        if fpre != 0.0 and fcur != 0.0 and math.copysign(1.0, fpre) != math.copysign(1.0, fcur):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2.0
        sbis = (xblk - xcur) / 2.0
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:                                   # interpolate (secant)
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:                                              # extrapolate (inverse quadratic)
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre, scur = scur, stry                        # good short step
            else:
                spre = scur = sbis                             # bisect
        else:
            spre = scur = sbis                                 # bisect
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > delta else (delta if sbis > 0 else -delta)
        fcur = _value(func, xcur)
    if disp:
        raise RuntimeError(f"Failed to converge after {maxiter} iterations, value is {xcur}.")
    return xcur


def _value(func: Callable[[float], float], x: float) -> float:
    v = float(func(x))
    if math.isnan(v):
        raise ValueError(f"The function value at x={x} is NaN; solver cannot continue.")
    return v
