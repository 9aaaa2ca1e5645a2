"""Integer-order skyhook damping controllers for the quarter car (fo-skyhook-2018 §4, Figs 1–2).

Every controller is K(s) from its measured signal to the actuator force: the vehicle applies the feedback
f_a = −K(s)·y (:meth:`railtune.models.base.Vehicle.close`). ``state_space`` realises K and ``freqresp`` returns
K(jω), so the loop transfer is L = K·G with G of eq. (2) and the sensitivity to plant variations is
S = 1/(1 + L).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railtune.errors import check_in_range, check_positive
from railtune.lti import StateSpace

__all__ = ["PureSkyhook", "SelfZeroSkyhook", "routh_hurwitz_wfc_max", "high_pass_2nd_order", "W_FC_MAX"]

#: Largest high-pass cut-off accepted [rad/s]: ω_fc² must be a finite float (no physical meaning).
W_FC_MAX = 1e150


def high_pass_2nd_order(s: np.ndarray, w_fc: float, zeta: float) -> np.ndarray:
    """L_HP(s) = s²/(s² + 2ζω_fc s + ω_fc²), paper eq. (A1); ``s`` complex [rad/s]."""
    return s ** 2 / (s ** 2 + 2.0 * zeta * w_fc * s + w_fc ** 2)


def routh_hurwitz_wfc_max(c_t: float, m: float, k_s: float, zeta: float) -> float:
    """Largest stable HPF cut-off of self-zero skyhook on the quarter car [rad/s], paper eq. (4).

    ω_fc ∈ (0, (−c_t + sqrt(c_t² + 16 k_s m ζ²)) / (4 m ζ)), from the s¹ row of the Routh array (A2):
    2 m ζ ω_fc² + c_t ω_fc − 2 k_s ζ > 0 is violated above this root. (The paper prints 0.95π for its
    parameters; the formula gives 3.0848 rad/s = 0.982π, which closed-loop eigenvalues confirm.)
    """
    c_t = check_positive("c_t", c_t, "N s/m")
    m = check_positive("m", m, "kg")
    k_s = check_positive("k_s", k_s, "N/m")
    zeta = check_positive("zeta", zeta)
    return float((-c_t + np.sqrt(c_t ** 2 + 16.0 * k_s * m * zeta ** 2)) / (4.0 * m * zeta))


@dataclass(frozen=True)
class PureSkyhook:
    """Pure (basic) skyhook, f_a = −c_t ż_m, paper eq. (1) (pCsky): needs the absolute body velocity.

    Parameters
    ----------
    c_t : float
        Skyhook damping coefficient [N s/m], > 0.
    """

    c_t: float
    measured = "zm_dot"
    is_rational = True
    name = "skyhook"
    sign_convention = "K"

    def __post_init__(self) -> None:
        object.__setattr__(self, "c_t", check_positive("c_t", self.c_t, "N s/m"))

    def freqresp(self, omega: np.ndarray) -> np.ndarray:
        """K(jω) = c_t (from ż_m)."""
        return np.full(np.shape(omega), self.c_t, dtype=complex)

    def state_space(self) -> StateSpace:
        """K = c_t as a static gain, input ``zm_dot``, output ``f_a`` (the vehicle applies f_a = −K ż_m)."""
        return StateSpace.gain(self.c_t, inputs=("zm_dot",), outputs=("f_a",))


@dataclass(frozen=True)
class SelfZeroSkyhook:
    """Practical skyhook with a self-zero integrator (iCsky), Fig. 2 with L_i = 1/s and eq. (A1).

    K(s) = c_t · (1/s) · L_HP(s) = c_t s/(s² + 2ζω_fc s + ω_fc²) from the measured body acceleration z̈_m.

    Parameters
    ----------
    c_t : float
        Controller gain [N s/m], > 0.
    w_fc : float
        High-pass filter cut-off frequency [rad/s], in (0, 1e150] (its square must be finite).
    zeta : float
        High-pass filter damping ratio [-], > 0.
    """

    c_t: float
    w_fc: float
    zeta: float = 0.707
    measured = "zm_ddot"
    is_rational = True
    name = "self-zero-skyhook"
    sign_convention = "K"

    def __post_init__(self) -> None:
        object.__setattr__(self, "c_t", check_positive("c_t", self.c_t, "N s/m"))
        object.__setattr__(self, "w_fc", check_in_range("w_fc", self.w_fc, 0.0, W_FC_MAX, low_open=True,
                                                        unit="rad/s"))
        object.__setattr__(self, "zeta", check_positive("zeta", self.zeta, "(damping ratio)"))

    def freqresp(self, omega: np.ndarray) -> np.ndarray:
        s = 1j * np.asarray(omega, float)
        return self.c_t * s / (s ** 2 + 2.0 * self.zeta * self.w_fc * s + self.w_fc ** 2)

    def state_space(self) -> StateSpace:
        """Controllable-canonical realisation of K = c_t s/(s² + 2ζω s + ω²), input ``zm_ddot``."""
        w, z = self.w_fc, self.zeta
        A = np.array([[-2.0 * z * w, -w ** 2], [1.0, 0.0]])
        B = np.array([[1.0], [0.0]])
        C = np.array([[self.c_t, 0.0]])
        return StateSpace(A, B, C, np.zeros((1, 1)), ("zm_ddot",), ("f_a",), ("hpf.x1", "hpf.x2"))
