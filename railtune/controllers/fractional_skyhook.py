"""Fractional-order skyhook controllers (fo-skyhook-2018 §6, Figs 7 and 12).

All three feed back the measured body acceleration z̈_m through a "tilted" integrator (L_i = s^(−1/n)):

* ``FractionalSkyhook`` (tpCsky): K(s) = k_t s^(−1/n), eq. (10);
* ``FractionalIntegratorSkyhook`` (tiCsky): K(s) = k_t s^(−1/n) L_HP(s), L_HP of eq. (A1);
* ``FractionalSelfZeroSkyhook`` (tifCsky): K(s) = k_t (s/(s² + 2ζω_fc s + ω_fc²))^(1/n), eq. (20) with the
  missing s of the middle term restored.

Each is evaluated ``exact`` (the irrational frequency response itself, no state space) or through a
rational approximant — ``oustaloup`` or ``refined-oustaloup`` of explicit order and band [rad/s] — realised
as a cascade of first/second-order sections (never expanded polynomials). The approximant conventions that
reproduce the paper (``shared/reference/comfort-and-track.md``): tpCsky approximates s^(−1/n) directly;
tiCsky keeps s^(−1) exact and approximates s^(1−1/n) only (``keep_integer_part``); tifCsky approximates
every first-order factor of the self-zero integrator's power (shifted Oustaloup, railtune.fractional).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from railtune.controllers.skyhook import hpf_cutoff, hpf_damping
from railtune.errors import ParameterError, ParameterTypeError, check_choice, check_positive
from railtune.fractional import Zpk, oustaloup, refined_oustaloup, zpk_power_oustaloup, zpk_power_response
from railtune.fractional.oustaloup import MAX_BAND_DECADES, check_order
from railtune.fractional.rational import MARGIN_PARAM, BandMargins
from railtune.lti import StateSpace
from railtune.lti.zpk_batch import Section, SectionedZpkBatch, StackedZpkBatch
from railtune.models.quarter_car_batch import ClosedLoopBatch, close_active_loop_batch, loop_from_controller
from railtune.params import Param, param, parameters_of, validate_fields

__all__ = ["APPROXIMATIONS", "APPROXIMATION_PARAMS", "APPROX_MARGIN_PARAM", "Approximation", "parse_band",
           "FractionalSkyhook", "FractionalIntegratorSkyhook", "FractionalSelfZeroSkyhook", "FRACTIONAL_CLASSES",
           "approximant_batch", "stacked_approximants", "vectorised_points", "low_frequency_exponent",
           "fractional_quarter_car_batch", "exact_response_batch"]

APPROXIMATIONS = ("exact", "oustaloup", "refined-oustaloup")


def low_frequency_exponent(family: str, n: float | np.ndarray) -> float | np.ndarray:
    """β with K(s) ∝ s^β as s → 0 for the fractional family at integration order 1/n: tpCsky k_t s^(−1/n) (eq. (10))
    −1/n; tiCsky k_t s^(−1/n) s²/(s² + 2ζω s + ω²) 2 − 1/n; tifCsky k_t (s/(s² + 2ζω s + ω²))^(1/n) 1/n."""
    alpha = 1.0 / np.asarray(n, float)
    exponents = {"fo-skyhook": -alpha, "fo-integrator-skyhook": 2.0 - alpha, "fo-self-zero-skyhook": alpha}
    if family not in exponents:
        raise ParameterError("family", family, "fo-skyhook, fo-integrator-skyhook or fo-self-zero-skyhook")
    return exponents[family]


def parse_band(value: Any) -> tuple[float, float]:
    """``"LO:HI"`` (or a pair) → (LO, HI) floats [rad/s]; the range is checked by :class:`Approximation`."""
    if isinstance(value, str):
        lo, sep, hi = value.partition(":")
        try:
            if not sep:
                raise ValueError
            return float(lo), float(hi)
        except ValueError:
            raise ParameterError("band", value, "LO:HI in rad/s with 0 < LO < HI") from None
    try:
        lo, hi = value
        return float(lo), float(hi)
    except (TypeError, ValueError):
        raise ParameterError("band", value, "LO:HI in rad/s with 0 < LO < HI") from None


#: The settings every fractional family takes (how its operator is evaluated), declared once.
APPROXIMATION_PARAMS: tuple[Param, ...] = (
    Param("approx", "exact", "-", "evaluation: exact, or a rational approximant", "fo-skyhook-2018 §6",
          kind="choice", choices=APPROXIMATIONS),
    Param("approx_order", 3, "-", "approximant pole/zero pairs per operator", "fo-skyhook-2018 §6 (3rd order)",
          low=1, high=1000, kind="int"),
    Param("band", "0.01:100", "rad/s", "approximation band LO:HI", "fo-skyhook-2018 §6 (1e-2 to 1e2 rad/s)",
          kind="text"),
)

#: tifCsky's further setting: its Oustaloup factors' band margin (:class:`railtune.fractional.rational.BandMargins`,
#: one number for every factor and side). 2 decades leave about α·1 % where |s − r| ≈ |Re r|, whatever the order.
APPROX_MARGIN_PARAM = dataclasses.replace(MARGIN_PARAM, name="approx_margin")


@dataclass(frozen=True)
class Approximation:
    """How a fractional operator is evaluated.

    Parameters
    ----------
    method : {"exact", "oustaloup", "refined-oustaloup"}
    order : int
        Number of pole/zero pairs per approximated operator (paper's "3rd order" = 3), in [1, 1000].
    band : (float, float)
        Band of the approximation [rad/s], 0 < LO < HI (paper: 1e-2 to 1e2), inside [1e-150, 1e150] and at
        most 100 decades wide.
    realisation : {"cascade", "parallel"}
        State-space form of an Oustaloup approximant (:meth:`railtune.lti.zpk_batch.SectionedZpkBatch.to_ss`):
        the cascade of sections (default; most accurate K(jω)) or the partial fraction form (better
        conditioned closed loops for high orders, used by the exact deflection sequences; points whose
        partial fractions cancel keep the cascade). Same transfer function either way.
    margins : BandMargins
        fo-self-zero-skyhook only: how far [decades] its Oustaloup bands extend beyond the ranges they must
        cover (:class:`railtune.fractional.rational.BandMargins`; default 2 decades everywhere). A factor's
        relative error where the loop responds is about α·10^(−margin) whatever the order, so a converged
        approximant grows the margins with the order (the exact deflection sequences do).
    """

    method: str = "exact"
    order: int = 3
    band: tuple[float, float] = (1e-2, 1e2)
    realisation: str = "cascade"
    margins: BandMargins = BandMargins()

    def __post_init__(self) -> None:
        check_choice("approx", self.method, APPROXIMATIONS)
        check_choice("realisation", self.realisation, ("cascade", "parallel"))
        object.__setattr__(self, "order", check_order("approx_order", self.order))
        try:
            lo, hi = (float(self.band[0]), float(self.band[1]))
        except (TypeError, ValueError, IndexError):
            raise ParameterError("band", self.band, "LO:HI in rad/s with 0 < LO < HI") from None
        check_positive("band LO", lo, "rad/s")
        check_positive("band HI", hi, "rad/s")
        if hi <= lo:
            raise ParameterError("band", f"{lo:g}:{hi:g}", "LO:HI in rad/s with 0 < LO < HI")
        if lo < 1e-150 or hi > 1e150 or np.log10(hi) - np.log10(lo) > MAX_BAND_DECADES:
            raise ParameterError("band", f"{lo:g}:{hi:g}", f"LO:HI in rad/s with 1e-150 <= LO < HI <= 1e150 and at "
                                 f"most {MAX_BAND_DECADES:g} decades between them")
        object.__setattr__(self, "band", (lo, hi))
        if not isinstance(self.margins, BandMargins):
            raise ParameterError("margins", self.margins, "a BandMargins")

    @property
    def is_exact(self) -> bool:
        return self.method == "exact"

    @classmethod
    def from_settings(cls, approx: Any = "exact", approx_order: Any = 3, band: Any = "0.01:100",
                      approx_margin: Any = 2.0) -> Approximation:
        """From the family settings of :data:`APPROXIMATION_PARAMS` (``band`` as ``"LO:HI"`` or a pair) and
        tifCsky's :data:`APPROX_MARGIN_PARAM`."""
        if not isinstance(approx, str):
            raise ParameterTypeError("approx", approx, "one of " + ", ".join(APPROXIMATIONS))
        margin = APPROX_MARGIN_PARAM.check(approx_margin)
        return cls(approx, approx_order, parse_band(band), margins=BandMargins.of(margin))

    def power(self, nu: float) -> Zpk:
        """Approximant of s^ν."""
        lo, hi = self.band
        if self.method == "refined-oustaloup":
            return refined_oustaloup(nu, lo, hi, self.order)
        return oustaloup(nu, lo, hi, self.order)


def _gain() -> float:
    """The k_t field: tilted-integrator gain, > 0."""
    return param(unit="-", doc="controller gain of the tilted integrator", source="fo-skyhook-2018 §6", low=0.0,
                 low_open=True, note="(controller gain)")


def _order() -> float:
    """The n field: integration order 1/n. Between 1e-3 and 1e3: outside that the "fractional integrator" is a
    constant or a differentiator of absurd order, and the approximants' roots leave floating point."""
    return param(unit="-", doc="tilted integrator: integration order 1/n", source="fo-skyhook-2018 eq. (10)",
                 low=1e-3, high=1e3, note="(integration order 1/n)")


class _Fractional:
    """Shared behaviour: validation, exact vs rational evaluation."""

    measured = "zm_ddot"
    sign_convention = "K"
    k_t: float
    n: float
    approx: Approximation

    def __post_init__(self) -> None:
        validate_fields(self)
        if not isinstance(self.approx, Approximation):
            raise ParameterError("approx", self.approx, "an Approximation")

    @property
    def is_rational(self) -> bool:
        return not self.approx.is_exact

    @property
    def low_frequency_exponent(self) -> float:
        """β with K(s) ∝ s^β as s → 0 (:func:`low_frequency_exponent`)."""
        return float(low_frequency_exponent(self.name, self.n))

    @property
    def alpha(self) -> float:
        """Integration order 1/n of the tilted integrator."""
        return 1.0 / self.n

    def zpk(self) -> Zpk:
        """The rational approximant of K(s) (positive convention)."""
        if self.approx.is_exact:
            raise ParameterError("approx", "exact", "a rational approximation (oustaloup or refined-oustaloup) "
                                 "for a state-space realisation")
        return self._approximant() * self.k_t

    def state_space(self) -> StateSpace:
        """Realisation of the approximant of K(s), input ``zm_ddot``, output ``f_a`` (the vehicle applies
        f_a = −K z̈_m).

        Oustaloup approximants use the section layout of :func:`approximant_batch` (so a design point
        gives the same realisation alone or in a sweep); others the generic cascade of ``Zpk.to_ss``.
        """
        states = None
        if self.approx.method == "oustaloup" and not (self.name == "fo-integrator-skyhook" and self.alpha == 1.0):
            params = {k: np.array([float(getattr(self, k))]) for k in ("k_t", "n", "w_fc", "zeta") if hasattr(self, k)}
            A, B, C, D = approximant_batch(self.name, params, self.approx).to_ss(self.approx.realisation)
            states = (A[0], B[0][:, None], C[0][None, :], np.array([[D[0]]]))
        else:
            ss = self.zpk().to_ss()
            states = (ss.A, ss.B, ss.C, ss.D)
        A, B, C, D = states
        return StateSpace(A, B, C, D, ("zm_ddot",), ("f_a",), tuple(f"K.x[{i}]" for i in range(A.shape[0])))

    def freqresp(self, omega: np.ndarray) -> np.ndarray:
        """K(jω): exact fractional response, or the approximant's, per ``approx``."""
        omega = np.asarray(omega, float)
        if self.approx.is_exact:
            return self.k_t * self._exact(omega)
        return self.zpk().freqresp(omega)

    def exact_freqresp(self, omega: np.ndarray) -> np.ndarray:
        """K(jω) of the fractional controller itself, whatever ``approx`` says."""
        return self.k_t * self._exact(np.asarray(omega, float))

    def exact_response_s(self, s: np.ndarray) -> np.ndarray:
        """K(s) at complex points on the principal sheet (products of principal powers, cuts in Re s ≤ 0)."""
        return self.k_t * self._exact_s(np.asarray(s, complex))


@dataclass(frozen=True)
class FractionalSkyhook(_Fractional):
    """tpCsky: K(s) = k_t s^(−1/n) on z̈_m (eq. (10)); the gain multiplies s^(−1/n) directly (App. C)."""

    k_t: float = _gain()
    n: float = _order()
    approx: Approximation = Approximation()
    name = "fo-skyhook"

    def _exact(self, w: np.ndarray) -> np.ndarray:
        from railtune.fractional import fractional_power_response

        return fractional_power_response(-self.alpha, w)

    def _exact_s(self, s: np.ndarray) -> np.ndarray:
        return np.power(s, -self.alpha)

    def _approximant(self) -> Zpk:
        return self.approx.power(-self.alpha)


def _hpf_poles(w_fc: float, zeta: float) -> np.ndarray:
    """Roots of s² + 2ζω s + ω² (closed form)."""
    disc = np.sqrt(complex(zeta * zeta - 1.0))
    return np.array([w_fc * (-zeta + disc), w_fc * (-zeta - disc)], complex)


@dataclass(frozen=True)
class FractionalIntegratorSkyhook(_Fractional):
    """tiCsky: K(s) = k_t s^(−1/n) s²/(s² + 2ζω_fc s + ω_fc²) on z̈_m (Fig. 7, eq. (17))."""

    k_t: float = _gain()
    n: float = _order()
    w_fc: float = hpf_cutoff()
    zeta: float = hpf_damping()
    approx: Approximation = Approximation()
    name = "fo-integrator-skyhook"

    def _exact(self, w: np.ndarray) -> np.ndarray:
        from railtune.fractional import fractional_power_response

        s = 1j * w
        return fractional_power_response(-self.alpha, w) * s ** 2 / (s ** 2 + 2 * self.zeta * self.w_fc * s
                                                                       + self.w_fc ** 2)

    def _exact_s(self, s: np.ndarray) -> np.ndarray:
        return np.power(s, -self.alpha) * s ** 2 / (s ** 2 + 2 * self.zeta * self.w_fc * s + self.w_fc ** 2)

    def _approximant(self) -> Zpk:
        # s^(−1/n) = s^(−1)·s^(1−1/n): the integrator is exact and cancels one HPF zero at the origin
        hpf_int = Zpk(np.zeros(1), _hpf_poles(self.w_fc, self.zeta), 1.0)   # s^-1 · s²/(...) = s/(...)
        frac = 1.0 - self.alpha
        if frac == 0.0:
            return hpf_int
        return self.approx.power(frac) * hpf_int


@dataclass(frozen=True)
class FractionalSelfZeroSkyhook(_Fractional):
    """tifCsky: K(s) = k_t (s/(s² + 2ζω_fc s + ω_fc²))^(1/n) on z̈_m (eq. (20), Fig. 12)."""

    k_t: float = _gain()
    n: float = _order()
    w_fc: float = hpf_cutoff()
    zeta: float = hpf_damping()
    approx: Approximation = Approximation()
    name = "fo-self-zero-skyhook"

    def _exact(self, w: np.ndarray) -> np.ndarray:
        return zpk_power_response(np.zeros(1), _hpf_poles(self.w_fc, self.zeta), 1.0, self.alpha, w)

    def _exact_s(self, s: np.ndarray) -> np.ndarray:
        # s^α Π(s − p)^(−α) with principal powers: equal to the phase-continuous jω response on Re s ≥ 0
        out = np.power(s, self.alpha)
        for p in _hpf_poles(self.w_fc, self.zeta):
            out = out * np.power(s - p, -self.alpha)
        return out

    def _approximant(self) -> Zpk:
        lo, hi = self.approx.band
        if self.approx.method == "refined-oustaloup":
            raise ParameterError("approx", self.approx.method,
                                 "exact or oustaloup for fo-self-zero-skyhook (the refined filter approximates "
                                 "s^nu only)")
        return zpk_power_oustaloup(np.zeros(1), _hpf_poles(self.w_fc, self.zeta), 1.0, self.alpha, lo, hi,
                                   self.approx.order, margin_decades=self.approx.margins)


#: Family name → class.
FRACTIONAL_CLASSES: dict[str, type] = {"fo-skyhook": FractionalSkyhook,
                                       "fo-integrator-skyhook": FractionalIntegratorSkyhook,
                                       "fo-self-zero-skyhook": FractionalSelfZeroSkyhook}


# ---------------------------------------------------------------------------------------------- batches
def _oustaloup_corners(nu: np.ndarray, omega_b: np.ndarray, omega_h: np.ndarray, order: int
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Oustaloup corner frequencies (N, order) for stacks of ν and bands (railtune.fractional.oustaloup)."""
    k = np.arange(1, order + 1, dtype=float)
    nu = np.asarray(nu, float)[:, None]
    log_b = np.log(np.asarray(omega_b, float))[..., None]
    log_ratio = np.log(np.asarray(omega_h, float))[..., None] - log_b
    zeros = np.exp(log_b + log_ratio * (2.0 * k - 1.0 - nu) / (2.0 * order))
    poles = np.exp(log_b + log_ratio * (2.0 * k - 1.0 + nu) / (2.0 * order))
    return zeros, poles


def _hpf_poles_batch(w_fc: np.ndarray, zeta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Roots of s² + 2ζω s + ω² per point, as :func:`_hpf_poles` (upper member first)."""
    disc = np.sqrt((zeta * zeta - 1.0).astype(complex))
    return w_fc * (-zeta + disc), w_fc * (-zeta - disc)


def _distance_range_batch(r: np.ndarray, omega_b: float, omega_h: float) -> tuple[np.ndarray, np.ndarray]:
    """min and max of |jω − r|, |jω − r̄| over ω ∈ [ω_b, ω_h] (railtune.fractional.rational)."""
    lo = np.full(r.shape, np.inf)
    hi = np.zeros(r.shape)
    for root in (r, np.conj(r)):
        nearest = np.clip(root.imag, omega_b, omega_h)
        lo = np.minimum(lo, np.abs(1j * nearest - root))
        hi = np.maximum(hi, np.maximum(np.abs(1j * omega_b - root), np.abs(1j * omega_h - root)))
    return lo, hi


def _first_order_sections(zeros: np.ndarray, poles: np.ndarray) -> list[Section]:
    return [Section(zeros[:, j:j + 1], poles[:, j:j + 1]) for j in range(poles.shape[1])]


def _batch_params(cls, params: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The numeric parameters as flat arrays, each checked as one point would be (same first error)."""
    return {p.name: p.check_array(params[p.name]).ravel() for p in parameters_of(cls)}


def approximant_batch(family: str, params: dict[str, np.ndarray], approx: Approximation) -> SectionedZpkBatch:
    """The Oustaloup approximants K(s) (positive convention) of many design points at once.

    ``family``: ``"fo-skyhook"``, ``"fo-integrator-skyhook"`` or ``"fo-self-zero-skyhook"``; ``params``:
    equal-length arrays of the family's numeric parameters. Same roots and gain as each point's
    ``zpk()`` (a test checks it), laid out as first-order sections (zero k with pole k of every
    Oustaloup factor) and, for the high-pass/self-zero part, second-order sections holding the
    conjugate (or, for ζ ≥ 1, real) images of one Oustaloup corner. Only ``approx.method == "oustaloup"``;
    tiCsky points with n = 1 (no fractional part) must be built one by one (their order differs).
    """
    if approx.method != "oustaloup":
        raise ParameterError("approx", approx.method, "oustaloup for a vectorised approximant batch")
    cls = FRACTIONAL_CLASSES.get(family)
    if cls is None:
        raise ParameterError("family", family, "fo-skyhook, fo-integrator-skyhook or fo-self-zero-skyhook")
    p = _batch_params(cls, params)
    alpha = 1.0 / p["n"]
    lo, hi = approx.band
    N, order = alpha.size, approx.order
    ones = np.ones(N)
    if cls is FractionalSkyhook:                     # s^(−1/n) directly (tpCsky, App. C)
        cz, cp = _oustaloup_corners(-alpha, lo * ones, hi * ones, order)
        return SectionedZpkBatch(p["k_t"] * hi ** -alpha, tuple(_first_order_sections(-cz, -cp)))
    r_up, r_lo = _hpf_poles_batch(p["w_fc"], p["zeta"])
    if cls is FractionalIntegratorSkyhook:           # s^(1−1/n) · s/(s² + 2ζω s + ω²)
        frac = 1.0 - alpha
        if np.any(frac == 0.0):
            raise ParameterError("n", 1.0, "n != 1 in a vectorised tiCsky batch (no fractional part at n = 1)")
        cz, cp = _oustaloup_corners(frac, lo * ones, hi * ones, order)
        hpf = Section(np.zeros((N, 1), complex), np.stack([r_up, r_lo], axis=1))
        return SectionedZpkBatch(p["k_t"] * hi ** frac, (*_first_order_sections(-cz, -cp), hpf))
    # tifCsky, (s/(s² + 2ζω s + ω²))^α by shifted Oustaloup factors (railtune.fractional.rational)
    margins = approx.margins
    widen_low, widen_high = 10.0 ** margins.factor_low, 10.0 ** margins.factor_high
    top = hi * 10.0 ** margins.power_high
    cz0, cp0 = _oustaloup_corners(alpha, lo / 10.0 ** margins.power_low * ones, top * ones, order)
    gain = p["k_t"] * top ** alpha
    sections = _first_order_sections(-cz0, -cp0)
    real = np.abs(r_up.imag) <= 1e-9 * np.abs(r_up)
    roots = [np.where(real, r_up.real, r_up), np.where(real, r_lo.real, np.conj(r_up))]
    shifted = []
    for j, r in enumerate(roots):
        lo_r, hi_r = _distance_range_batch(r, lo, hi)
        if j == 1:     # a conjugate pair shares the upper member's band
            lo_up, hi_up = _distance_range_batch(roots[0], lo, hi)
            lo_r, hi_r = np.where(real, lo_r, lo_up), np.where(real, hi_r, hi_up)
        cz, cp = _oustaloup_corners(-alpha, lo_r / widen_low, hi_r * widen_high, order)
        shifted.append((r[:, None] - cz, r[:, None] - cp))
        gain = gain * (hi_r * widen_high) ** -alpha
    # cascade order: from the highest corners down, the k-th section of the (s − r)^(−α) factors (gain
    # rising with ω) next to the k-th of s^α (gain falling), so the running product stays O(1). Measured
    # (min damping vs closed-loop poles in 60-digit arithmetic, 40 points, N = 3: median / worst error;
    # converged deflection, N = 18: rms second difference over steps of 1.5e-8 in ω_fc or n, relative):
    # this order 1.0e-12 / 1.4e-10 and 3e-11; interleaved upwards 1.4e-12 / 4e-11 but 5e-9 (noise as
    # large as a finite-difference step's change); all s^α sections first 1.2e-10 / 1.7e-7 and 4e-9.
    cascade = []
    for k in reversed(range(order)):
        cascade.append(Section(np.stack([shifted[0][0][:, k], shifted[1][0][:, k]], axis=1),
                               np.stack([shifted[0][1][:, k], shifted[1][1][:, k]], axis=1)))
        cascade.append(sections[k])
    return SectionedZpkBatch(gain, tuple(cascade))


def vectorised_points(family: str, approx: Approximation, params: Mapping[str, np.ndarray]) -> np.ndarray:
    """Points whose approximant :func:`approximant_batch` builds (else: one by one)."""
    size = len(next(iter(params.values())))
    if approx.method != "oustaloup":
        return np.zeros(size, bool)
    if family == "fo-integrator-skyhook":      # n = 1: no fractional part, an approximant of lower order
        return np.asarray(params["n"]) != 1.0
    return np.ones(size, bool)


def stacked_approximants(family: str, approx: Approximation, params: Mapping[str, np.ndarray]
                         ) -> SectionedZpkBatch | StackedZpkBatch:
    """Every point's approximant K(s) as one stacked batch (vectorised where the layout allows)."""
    if np.all(vectorised_points(family, approx, params)):
        return approximant_batch(family, dict(params), approx)
    size = len(next(iter(params.values())))
    cls = FRACTIONAL_CLASSES[family]
    zpks = [cls(**{k: float(v[i]) for k, v in params.items()}, approx=approx).zpk() for i in range(size)]
    if any(z.poles.size != zpks[0].poles.size for z in zpks):
        raise ParameterError("approx", approx, "approximants of equal order across the batch")
    return StackedZpkBatch(zpks)


def fractional_quarter_car_batch(family: str, m: np.ndarray, k_s: np.ndarray, c_s: np.ndarray, k_d: np.ndarray,
                                 params: Mapping[str, np.ndarray], settings: Mapping[str, Any]) -> ClosedLoopBatch:
    """The quarter car closed by the rational approximants (``settings``: approx, approx_order, band) of the
    fractional ``family`` at every design point: the batched builder of the quarter-car evaluator."""
    approx = Approximation.from_settings(**settings)
    if approx.is_exact:
        raise ParameterError("approx", "exact", "a rational approximation for batched evaluation")
    zpk = stacked_approximants(family, approx, params)
    Ak, Bk, Ck, Dk = zpk.to_ss()
    A, B, C_acc, C_defl = close_active_loop_batch(m, k_s, Ak, Bk, Ck, Dk, measured="zm_ddot")

    def K(w: np.ndarray, idx: np.ndarray) -> np.ndarray:
        return zpk.evaluate(1j * w, idx)

    loop = loop_from_controller(K, m, k_s, "zm_ddot")
    zero = np.zeros(m.size, complex)
    return ClosedLoopBatch(A, B, C_acc, C_defl, loop, (zero, zero), None)


def exact_response_batch(family: str, p: Mapping[str, np.ndarray], s: np.ndarray) -> np.ndarray:
    """K(s) (positive convention) at complex points ``s`` (M, W) for the M design points ``p`` (principal
    powers: the phase-continuous response on Re s ≥ 0, as the controllers' ``exact_response_s``)."""
    s = np.asarray(s, complex)
    k_t = np.asarray(p["k_t"], float)[:, None]
    alpha = 1.0 / np.asarray(p["n"], float)[:, None]
    if family == "fo-skyhook":
        return k_t * np.power(s, -alpha)
    w, z = np.asarray(p["w_fc"], float)[:, None], np.asarray(p["zeta"], float)[:, None]
    if family == "fo-integrator-skyhook":
        return k_t * np.power(s, -alpha) * s ** 2 / (s ** 2 + 2 * z * w * s + w ** 2)
    disc = np.sqrt((z * z - 1.0).astype(complex))
    out = k_t * np.power(s, alpha)
    for r in (w * (-z + disc), w * (-z - disc)):
        out = out * np.power(s - r, -alpha)
    return out
