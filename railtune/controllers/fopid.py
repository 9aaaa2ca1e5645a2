"""Fractional-order PID (PI^λ D^μ) tilt controller — beyond tilt-pid-2017.

    K(s) = kp [1 + s^(−λ)/ti + td s^μ · N/(s + N)],

the PID of eq. (10) with the integrator and differentiator orders λ, μ free (λ = μ = 1 gives eq. (10)
exactly, derivative filter corner N = 1000 rad/s). Both operators are realised with Oustaloup's recursive
approximation (:func:`railtune.fractional.oustaloup`) of explicit ``order`` (pole/zero pairs) on an
explicit band [``omega_b``, ``omega_h``] rad/s:

* s^(−λ) = s^(−1) · s^(1−λ): the integer integrator is kept exact (``keep_integer_part``) so that the
  steady-curve effective cant deficiency is still driven to zero (the integral action of §4), and only
  the fractional remainder s^(1−λ) is approximated;
* s^μ = s^⌊μ⌋ · s^(μ−⌊μ⌋), the remainder approximated, then the first-order filter N/(s + N).

Its design lives in :mod:`railtune.design.fopid`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from railtune.errors import ParameterError
from railtune.fractional.oustaloup import oustaloup
from railtune.fractional.zpk import Zpk
from railtune.lti.statespace import StateSpace, parallel
from railtune.params import param, validate_fields

__all__ = ["FOPID"]

_SRC = "railtune (beyond tilt-pid-2017)"


@functools.lru_cache(maxsize=64)
def _operators(lam: float, mu: float, N: float, omega_b: float, omega_h: float, order: int) -> tuple[Zpk, Zpk]:
    """(approximant of s^(−λ), approximant of s^μ times N/(s + N)): frozen, so shared by every FOPID of the same
    orders and band (an optimiser's finite differences in kp, ti, td rebuild them otherwise)."""
    integ = oustaloup(-lam, omega_b, omega_h, order, keep_integer_part=True)
    deriv = oustaloup(mu, omega_b, omega_h, order, keep_integer_part=True)
    return integ, deriv * Zpk(np.zeros(0), np.array([-N]), N)


@dataclass(frozen=True)
class FOPID:
    """K(s) = kp [1 + s^(−λ)/ti + td s^μ N/(s + N)] with Oustaloup approximants (module docstring).

    Parameters
    ----------
    kp : proportional gain, finite.
    ti : integral "time" [s^λ], > 0.
    td : derivative "time" [s^μ], >= 0.
    lam : integrator order λ, in (0, 2).
    mu : differentiator order μ, in [0, 2).
    N : derivative filter corner [rad/s], > 0 (1000 as eq. (10)).
    omega_b, omega_h : Oustaloup band [rad/s], 0 < ω_b < ω_h (default 1e-3 … 1e3, centred on the tilt
        crossover region 0.5–5 rad/s with three decades either side).
    order : Oustaloup pole/zero pairs per operator, >= 1 (default 7: about one pair per 0.86 decade).
    """

    kp: float = param(unit="-", doc="proportional gain", source=_SRC)
    ti: float = param(unit="-", doc="integral 'time' [s^lam]", source=_SRC, low=0.0, low_open=True)
    td: float = param(unit="-", doc="derivative 'time' [s^mu]", source=_SRC, low=0.0)
    lam: float = param(1.0, "-", "integrator order lambda", source=_SRC, low=0.0, high=2.0, low_open=True,
                       high_open=True)
    mu: float = param(1.0, "-", "differentiator order mu", source=_SRC, low=0.0, high=2.0, high_open=True)
    N: float = param(1000.0, "rad/s", "derivative filter corner", source="tilt-pid-2017 §4", low=0.0, low_open=True)
    omega_b: float = param(1e-3, "rad/s", "Oustaloup band, lower edge", source=_SRC, low=0.0, low_open=True)
    omega_h: float = param(1e3, "rad/s", "Oustaloup band, upper edge (> omega_b)", source=_SRC)
    order: int = param(7, "-", "Oustaloup pole/zero pairs per operator", source=_SRC, low=1, kind="int")
    _parts: tuple[Zpk, Zpk] = field(init=False, repr=False, compare=False)
    sign_convention = "K"

    def __post_init__(self) -> None:
        validate_fields(self)
        if not self.omega_h > self.omega_b:
            raise ParameterError("omega_h", self.omega_h, f"a number > omega_b = {self.omega_b:g} rad/s")
        integ, deriv = _operators(self.lam, self.mu, self.N, self.omega_b, self.omega_h, self.order)
        if deriv.zeros.size > deriv.poles.size:
            raise ParameterError("mu", self.mu, "an order < 2 (the filtered differentiator must be proper)")
        object.__setattr__(self, "_parts", (integ, deriv))

    # ------------------------------------------------------------------ representations
    @property
    def integrator(self) -> Zpk:
        """Approximant of s^(−λ) (exact s^(−1) times Oustaloup of s^(1−λ))."""
        return self._parts[0]

    @property
    def differentiator(self) -> Zpk:
        """Approximant of s^μ times the filter N/(s + N)."""
        return self._parts[1]

    def freqresp(self, omega: np.ndarray) -> np.ndarray:
        """K(jω) of the rational approximant [1-D complex]."""
        w = np.asarray(omega, float)
        integ, deriv = self._parts
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.kp * (1.0 + integ.freqresp(w) / self.ti + self.td * deriv.freqresp(w))

    def exact_freqresp(self, omega: np.ndarray) -> np.ndarray:
        """K(jω) of the exact fractional operators (for checking the approximation)."""
        s = 1j * np.asarray(omega, float)
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.kp * (1.0 + s ** (-self.lam) / self.ti + self.td * s ** self.mu * self.N / (s + self.N))

    def state_space(self) -> StateSpace:
        """Parallel realisation kp + (kp/ti) I(s) + kp td D(s), input ``e``, output ``u`` (built once per
        instance and shared: a StateSpace is read-only, and a robust design assesses one controller on many
        models)."""
        return self._realisation

    @functools.cached_property
    def _realisation(self) -> StateSpace:
        integ, deriv = self._parts
        parts = [StateSpace.gain(self.kp, inputs=("e",), outputs=("u",)),
                 (integ * (self.kp / self.ti)).to_ss(input="e", output="u")]
        if self.td > 0.0:
            parts.append((deriv * (self.kp * self.td)).to_ss(input="e", output="u"))
        out = parts[0]
        for p in parts[1:]:
            out = parallel(out, p)
        return out
