"""PID controller with a filtered derivative, and the Ziegler–Nichols ultimate-gain rules.

The controller of tilt-pid-2017 eq. (10), with the derivative filter the text describes ("derivative
cutoff at 1000 rad/s"; the printed ``τd s/(s + 1)`` is garbled, ``shared/reference/tilt-design-plant.md``):

    K(s) = kp (1 + 1/(ti s) + td s/(s/N + 1)),                     N = 1000 rad/s by default
         = [kp ti (1 + N td) s² + kp (N ti + 1) s + kp N] / [ti s² + N ti s],

the second line being the normalisation in which the paper prints its controllers (Table 4).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from railtune._scipy_lazy import least_squares
from railtune.errors import (
    ParameterError,
    check_choice,
    check_positive,
)
from railtune.lti.statespace import StateSpace
from railtune.params import param, validate_fields

__all__ = ["PID", "ziegler_nichols", "ZN_RULES"]

ZN_RULES: dict[str, tuple[float, float, float]] = {
    "original": (0.6, 0.5, 0.125),   # kp/k_u, ti/T_u, td/T_u — paper §4.1 (classic ultimate-gain rule)
    "detuned": (0.6, 0.25, 0.125),   # paper §4.1: integral time halved ("emphasising integral action")
}
"""Ziegler–Nichols ultimate-gain rules as (kp/k_u, ti/T_u, td/T_u)."""


@dataclass(frozen=True)
class PID:
    """K(s) = kp (1 + 1/(ti s) + td s/(s/N + 1)) — paper eq. (10) with the derivative filter corrected.

    Parameters
    ----------
    kp : proportional gain [controller output unit / input unit], finite.
    ti : integral time constant [s], > 0.
    td : derivative time constant [s], >= 0 (0 gives a PI controller).
    N : derivative filter corner [rad/s], > 0; 1000 rad/s in the paper (§4).
    """

    kp: float = param(unit="-", doc="proportional gain", source="tilt-pid-2017 eq. (10)")
    ti: float = param(unit="s", doc="integral time constant", source="tilt-pid-2017 eq. (10)", low=0.0,
                      low_open=True)
    td: float = param(0.0, "s", "derivative time constant (0: PI)", source="tilt-pid-2017 eq. (10)", low=0.0)
    # validity: N = 1e-300 rad/s overflowed the realisation
    N: float = param(1000.0, "rad/s", "derivative filter corner", source="tilt-pid-2017 §4", low=1e-3)
    sign_convention = "K"

    def __post_init__(self) -> None:
        validate_fields(self)

    # ------------------------------------------------------------------ derived gains
    @property
    def ki(self) -> float:
        """Integral gain kp/ti [1/s]."""
        return self.kp / self.ti

    @property
    def kd(self) -> float:
        """Derivative gain kp td [s]."""
        return self.kp * self.td

    # ------------------------------------------------------------------ representations
    def transfer_function(self) -> tuple[np.ndarray, np.ndarray]:
        """(num, den) in descending powers, normalised as printed in Table 4:
        num = [kp ti (1 + N td), kp (N ti + 1), kp N], den = [ti, N ti, 0]."""
        kp, ti, td, N = self.kp, self.ti, self.td, self.N
        return (np.array([kp * ti * (1.0 + N * td), kp * (N * ti + 1.0), kp * N]),
                np.array([ti, N * ti, 0.0]))

    def zpk(self) -> tuple[np.ndarray, np.ndarray, float]:
        """(zeros, poles, gain) [rad/s]. With td = 0 the filter pole cancels and the PI form is returned."""
        if self.td == 0.0:
            return np.array([-1.0 / self.ti], complex), np.array([0.0], complex), self.kp
        num, den = self.transfer_function()
        return np.roots(num).astype(complex), np.array([0.0, -self.N], complex), num[0] / den[0]

    def state_space(self) -> StateSpace:
        """Parallel realisation, input ``e``, output ``u``, states integrator and derivative filter:

        ẋ_i = e,  ẋ_f = −N x_f + e,  u = (kp/ti) x_i − kp td N² x_f + kp (1 + td N) e.
        """
        kp, ti, td, N = self.kp, self.ti, self.td, self.N
        if td == 0.0:
            return StateSpace([[0.0]], [[1.0]], [[kp / ti]], [[kp]], ("e",), ("u",), ("pid.integral",))
        return StateSpace(np.diag([0.0, -N]), [[1.0], [1.0]], [[kp / ti, -kp * td * N * N]],
                          [[kp * (1.0 + td * N)]], ("e",), ("u",), ("pid.integral", "pid.derivative"))

    def freqresp(self, omega: Sequence[float] | np.ndarray) -> np.ndarray:
        """K(jω) for every ω [rad/s] (1-D complex array), straight from eq. (10)."""
        s = 1j * np.asarray(omega, float)
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.kp * (1.0 + 1.0 / (self.ti * s) + self.td * s / (s / self.N + 1.0))

    # ------------------------------------------------------------------ reading printed controllers
    @classmethod
    def from_transfer_function(cls, num: Sequence[float], den: Sequence[float],
                               N: float | None = None) -> PID:
        """Fit (kp, ti, td, N) to printed coefficients ``num = [a2, a1, a0]``, ``den = [b2, b1, 0]``.

        The printed form (Table 4) has five non-zero coefficients for four parameters, and the printed
        digits are rounded, so the parameters are the least-squares fit of the relative coefficient errors,
        started from the closed-form reading ti = b2, N = b1/b2, kp = a0/N, td = (a2/(kp ti) − 1)/N.
        Pass ``N`` to hold the filter corner fixed. Check the fit with :meth:`transfer_function`.
        """
        a = np.asarray(num, float).ravel()
        b = np.asarray(den, float).ravel()
        if a.shape != (3,) or not np.all(np.isfinite(a)) or a[2] == 0.0:
            raise ParameterError("num", a.tolist(), "three finite coefficients [a2, a1, a0] with a0 != 0")
        if b.shape != (3,) or not np.all(np.isfinite(b)) or b[2] != 0.0 or b[0] <= 0.0 or b[1] <= 0.0:
            raise ParameterError("den", b.tolist(), "[ti, N ti, 0] with ti > 0 and N > 0")
        n_fixed = None if N is None else check_positive("N", N, "rad/s")
        N0 = b[1] / b[0] if n_fixed is None else n_fixed
        kp0 = a[2] / N0
        ti0 = b[0]
        td0 = max((a[0] / (kp0 * ti0) - 1.0) / N0, 0.0)
        target = np.concatenate([a, b[:2]])

        def coeffs(x: np.ndarray) -> np.ndarray:
            kp, ti, td = x[:3]
            n = x[3] if n_fixed is None else n_fixed
            return np.array([kp * ti * (1.0 + n * td), kp * (n * ti + 1.0), kp * n, ti, n * ti])

        x0 = np.array([kp0, ti0, td0] + ([N0] if n_fixed is None else []))
        scale = np.maximum(np.abs(x0), 1e-6)
        res = least_squares(lambda x: (coeffs(x * scale) - target) / np.abs(target), np.ones_like(x0),
                            xtol=1e-15, ftol=1e-15, gtol=1e-15)
        x = res.x * scale
        return cls(kp=float(x[0]), ti=float(x[1]), td=max(float(x[2]), 0.0),
                   N=float(x[3]) if n_fixed is None else n_fixed)


def ziegler_nichols(k_u: float, T_u: float, variant: str = "original", N: float = 1000.0) -> PID:
    """Ziegler–Nichols ultimate-gain PID (paper §4.1): kp = 0.6 k_u, ti = 0.5 T_u (``"detuned"``:
    0.25 T_u), td = 0.125 T_u, with the derivative filter corner ``N`` [rad/s].

    ``k_u`` is the ultimate gain (> 0) and ``T_u`` [s] the period of the sustained oscillation (> 0), e.g.
    from :func:`railtune.controllers.ultimate.ultimate_gain`.
    """
    k_u = check_positive("k_u", k_u)
    T_u = check_positive("T_u", T_u, "s")
    fk, fi, fd = ZN_RULES[check_choice("variant", variant, tuple(ZN_RULES))]
    return PID(kp=fk * k_u, ti=fi * T_u, td=fd * T_u, N=N)
