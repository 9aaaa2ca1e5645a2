"""Rational approximants of fractional powers of rational functions, (N(s)/D(s))^α.

Needed for the tifCsky controller of Zolotas & Goodall 2018, k_t (s/(s² + 2ξω_fc s + ω_fc²))^{1/n}
(eq. (20), with the s that the printed equation lacks).

Method — Oustaloup's filter in a shifted variable
-------------------------------------------------
Write N/D = k s^m Π(s − z_i)/Π(s − p_i) with every nonzero root in the open left half-plane and k > 0.
On Re s ≥ 0 each factor s − r has positive real part, so with principal branches

    (N/D)^α = k^α · s^{mα} · Π (s − z_i)^α · Π (s − p_i)^{−α}                           (1)

(exactly the branch of :func:`railtune.fractional.operators.zpk_power_response`, as (−r)^α(−r̄)^α =
|r|^{2α} and (−r)^α = |r|^α for real r). Each factor (s − r)^a, a = ±α, is the operator p^a in the shifted
variable p = s − r. Oustaloup's filter for p^a on a band [ρ_b, ρ_h] (:func:`~railtune.fractional.oustaloup.
oustaloup`) is accurate not only on the imaginary p-axis but in the whole sector |arg p| ≤ π/2 with
ρ_b ≪ |p| ≪ ρ_h: its poles and zeros lie on the negative real p-axis, along the branch cut of p^a, and
its ripple is largest nearest the cut, on the imaginary axis (measured, N = 3 on six decades: 0.053 on
the real axis, 0.086 at 45°, 0.23 on the imaginary axis; a test checks this ordering). On s = jω, p = jω − r has
Re p = −Re r > 0, so substituting back gives

    (s − r)^a ≈ ρ_h^a Π_k (s − r + ω'_k)/(s − r + ω_k):   zeros r − ω'_k, poles r − ω_k  (Re < Re r).

* Real roots r = −c: the poles/zeros −c − ω_k are real; the approximant is flat (≈ c^a) below the corner
  c and follows (s/c)^a above it — Oustaloup applied around the factor's corner.
* Complex pairs r, r̄ (the quadratic s² + 2ζω_n s + ω_n² with ζ < 1): both factors are approximated on
  the *same* band, so their poles and zeros r − ω_k, r̄ − ω_k are conjugate pairs and the product is a
  real-coefficient, stable, minimum-phase filter. This is justified by the exact factorisation (1), not
  by a fit: no frequency data, no iteration, no polynomial.
* Roots at s = 0 form the single operator s^{mα}, approximated by Oustaloup on the requested band.

Bands: for each root, |jω − r| over ω ∈ [ω_b, ω_h] (and over the conjugate root) spans [ρ_min, ρ_max];
the filter band is [ρ_min, ρ_max] widened by ``margin_decades`` on each side (for s^{mα}: [ω_b, ω_h]
widened the same way). Oustaloup's filter converges, as its order grows, to the band-limited operator
ρ_h^a ((p + ρ_b)/(p + ρ_h))^a, whose error at the band edge is of order |a|·10^(−margin) in log units;
the margin (default 2 decades) makes that ≈ 1 % at the edges of [ω_b, ω_h].
A lightly damped pair (small ζ) has a small ρ_min ≈ ζω_n, and its band extends accordingly.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from railtune.errors import ParameterError, check_positive, check_real
from railtune.fractional.oustaloup import _check_band, check_order, oustaloup
from railtune.fractional.zpk import Zpk
from railtune.params import Param

__all__ = ["zpk_power_oustaloup", "tf_power_oustaloup", "BandMargins", "MARGIN_PARAM"]


#: One band margin [decades]: its range, declared once (tifCsky's ``approx_margin`` setting is this parameter).
MARGIN_PARAM = Param("margin_decades", 2.0, "decades", "Oustaloup band margin beyond the range each factor must cover",
                     "railtune (shifted Oustaloup factors: error ≈ α·10^-margin at the factor's corner)",
                     low=0.0, high=10.0)


@dataclass(frozen=True)
class BandMargins:
    """How far [decades] the Oustaloup bands of :func:`zpk_power_oustaloup` extend beyond the ranges they must
    cover, each in [0, 10]: ``power_low``/``power_high`` below ω_b and above ω_h for the s^{mα} factor,
    ``factor_low``/``factor_high`` below ρ_min and above ρ_max for each shifted factor (s − r)^a.

    A factor's relative error at the edge of its range is about |a|·10^(−margin) whatever the order (the
    module docstring), so an approximant converges only when the margins grow with the order. Where they
    matter differs: a shifted factor's ρ_min ≈ |Re r| lies where the loop responds, the s^{mα} factor's
    lower edge below it.
    """

    power_low: float = 2.0
    power_high: float = 2.0
    factor_low: float = 2.0
    factor_high: float = 2.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, MARGIN_PARAM.check(getattr(self, f.name)))

    @classmethod
    def of(cls, margin_decades: float | BandMargins) -> BandMargins:
        """``margin_decades`` as margins: one number for all four, or the margins themselves."""
        if isinstance(margin_decades, BandMargins):
            return margin_decades
        return cls(margin_decades, margin_decades, margin_decades, margin_decades)


def _distance_range(r: complex, omega_b: float, omega_h: float) -> tuple[float, float]:
    """min and max of |jω − r| and |jω − r̄| for ω ∈ [ω_b, ω_h]."""
    lo, hi = np.inf, 0.0
    for root in (r, np.conj(r)):
        nearest = min(max(root.imag, omega_b), omega_h)
        lo = min(lo, abs(1j * nearest - root))
        hi = max(hi, abs(1j * omega_b - root), abs(1j * omega_h - root))
    return float(lo), float(hi)


def _shifted_factor(r: complex, a: float, omega_b: float, omega_h: float, order: int,
                    margins: BandMargins) -> Zpk:
    """(s − r)^a (for a complex r: (s − r)^a (s − r̄)^a) by Oustaloup in p = s − r."""
    lo, hi = _distance_range(r, omega_b, omega_h)
    base = oustaloup(a, lo / 10.0 ** margins.factor_low, hi * 10.0 ** margins.factor_high, order)
    if abs(r.imag) == 0.0:
        return Zpk(base.zeros + r.real, base.poles + r.real, base.gain)
    zeros = np.concatenate([base.zeros + r, base.zeros + np.conj(r)])
    poles = np.concatenate([base.poles + r, base.poles + np.conj(r)])
    return Zpk(zeros, poles, base.gain ** 2)


def _upper_roots(name: str, roots: np.ndarray) -> tuple[int, list[complex]]:
    """Count roots at 0; return one representative per real root / conjugate pair (Im ≥ 0)."""
    origin = int(np.sum(roots == 0))
    rest = roots[roots != 0]
    bad = rest[rest.real >= 0]
    if bad.size:
        raise ParameterError(name, bad, "roots with negative real part (or exactly 0)",
                             "(s − r)^α with Re r ≥ 0 has no stable, causal rational approximation")
    tol = 1e-9
    reals = [complex(x.real, 0.0) for x in rest if abs(x.imag) <= tol * abs(x)]
    upper = [complex(x) for x in rest if x.imag > tol * abs(x)]
    lower = [x for x in rest if x.imag < -tol * abs(x)]
    if len(upper) != len(lower):
        raise ParameterError(name, rest, "complex roots in conjugate pairs")
    return origin, reals + upper


def zpk_power_oustaloup(zeros: Sequence[complex] | np.ndarray, poles: Sequence[complex] | np.ndarray,
                        gain: float, alpha: float, omega_b: float, omega_h: float, order: int = 9, *,
                        margin_decades: float | BandMargins = 2.0) -> Zpk:
    """Rational approximant of (k Π(s − z)/Π(s − p))^α on [ω_b, ω_h] (method in the module docstring).

    Parameters
    ----------
    zeros, poles : array_like of complex
        Roots of N/D [rad/s]: exactly 0 or with negative real part; complex ones in conjugate pairs.
    gain : float
        Leading coefficient k > 0.
    alpha : float
        Exponent α (finite, nonzero) [-].
    omega_b, omega_h : float
        Band on which the approximant must follow the exact response, 0 < ω_b < ω_h [rad/s].
    order : int
        Oustaloup pole/zero pairs per factor (per real root, per conjugate pair — which then contributes
        2·order pairs — and for the s^{mα} term).
    margin_decades : float or BandMargins
        How far [decades] each factor's Oustaloup band extends beyond the range it must cover (one number
        for every factor and side, or :class:`BandMargins`).

    Returns
    -------
    Zpk
        Stable, minimum-phase approximant; its order is ``order`` × (number of nonzero roots + [m ≠ 0]).
    """
    alpha = check_real("alpha", alpha)
    if alpha == 0.0:
        raise ParameterError("alpha", alpha, "a nonzero exponent")
    gain = check_positive("gain", gain)
    omega_b, omega_h = _check_band(omega_b, omega_h)
    order = check_order("order", order)
    margins = BandMargins.of(margin_decades)
    z = np.asarray(zeros, dtype=complex).ravel()
    p = np.asarray(poles, dtype=complex).ravel()
    mz, z_rep = _upper_roots("zeros", z)
    mp, p_rep = _upper_roots("poles", p)
    result = Zpk(np.zeros(0), np.zeros(0), gain ** alpha)
    m = mz - mp
    if m != 0:
        result = result * oustaloup(m * alpha, omega_b / 10.0 ** margins.power_low,
                                    omega_h * 10.0 ** margins.power_high, order)
    for r in z_rep:
        result = result * _shifted_factor(r, alpha, omega_b, omega_h, order, margins)
    for r in p_rep:
        result = result * _shifted_factor(r, -alpha, omega_b, omega_h, order, margins)
    return result


def tf_power_oustaloup(num: Sequence[float], den: Sequence[float], alpha: float, omega_b: float,
                       omega_h: float, order: int = 9, *, margin_decades: float | BandMargins = 2.0) -> Zpk:
    """:func:`zpk_power_oustaloup` for N/D given by polynomial coefficients (highest power first).

    Example (tifCsky, eq. (20) corrected): ``tf_power_oustaloup([1, 0], [1, 2*xi*w_fc, w_fc**2], 1/n,
    1e-2, 1e2)``.
    """
    sys = Zpk.from_tf(num, den)
    return zpk_power_oustaloup(sys.zeros, sys.poles, sys.gain, alpha, omega_b, omega_h, order,
                               margin_decades=margin_decades)
