"""The quarter car closed around many design points at once: stacked matrices for the batched kernels.

The vehicle side of the batched evaluation (:mod:`railtune.metrics.batch_quarter_car`): a controller
family's batched builder realises K for N design points as a stack (A_K, B_K, C_K, D_K) and calls
:func:`close_active_loop_batch`; :func:`loop_from_controller` gives the loop response L = K G with G of
paper eq. (2); :func:`passive_batch` is the passive vehicle. The result is a :class:`ClosedLoopBatch`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from railtune.errors import ParameterError
from railtune.lti.batched import LoopResponse, SensitivitySquared

__all__ = ["ClosedLoopBatch", "close_active_loop_batch", "plant_response_batch", "loop_from_controller",
           "passive_batch"]


@dataclass(frozen=True)
class ClosedLoopBatch:
    """Stacked closed loops of N design points (input ż_r [m/s]).

    Attributes
    ----------
    A : (N, n, n)
        Closed-loop state matrices.
    B : (N, n)
        Input vectors of ż_r.
    C_acc : (N, n)
        Output row of z̈_m [m/s²] (strictly proper in ż_r).
    C_defl : (N, n)
        Output row of the deflection z_r − z_m [m] (strictly proper in ż_r).
    loop : LoopResponse or None
        L(ω, idx) = K(jω) G(jω) at ω (M, W) [rad/s] of points ``idx`` (M,); None: no loop (passive).
    loop_limits : (L(0), L(∞)) arrays (N,) or None
        Exact limits of L when known; otherwise :func:`sensitivity_peak_batch` probes far outside the grid.
    loop_extra_omega : (N, E) or None
        Frequencies [rad/s] added to the ‖S‖∞ grid (e.g. controller pole/zero magnitudes).
    sensitivity_sq : SensitivitySquared or None
        |S(jω)|²(ω, idx) in closed form (real arithmetic), used by the ‖S‖∞ search instead of ``loop``.
    """

    A: np.ndarray
    B: np.ndarray
    C_acc: np.ndarray
    C_defl: np.ndarray
    loop: LoopResponse | None = None
    loop_limits: tuple[np.ndarray, np.ndarray] | None = None
    loop_extra_omega: np.ndarray | None = None
    sensitivity_sq: SensitivitySquared | None = None




def close_active_loop_batch(m: np.ndarray, k_s: np.ndarray, Ak: np.ndarray, Bk: np.ndarray, Ck: np.ndarray,
                            Dk: np.ndarray, measured: str = "zm_ddot"
                            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Closed loop of the active quarter car with f_a = −K(s)·y, K a stacked SISO realisation.

    Plant (states d = z_m − z_r, v = ż_m): ḋ = v − ż_r, m v̇ = −k_s d + f_a. Controller (states x_K, nk of
    them): ẋ_K = A_K x_K + B_K y, K y = C_K x_K + D_K y with y = z̈_m (``"zm_ddot"``) or ż_m (``"zm_dot"``).
    For y = z̈_m the algebraic loop z̈_m = (−k_s d − C_K x_K − D_K z̈_m)/m is solved exactly:
    z̈_m = (−k_s d − C_K x_K)/(m + D_K) (requires m + D_K ≠ 0).

    Ak (N, nk, nk), Bk (N, nk), Ck (N, nk), Dk (N,); returns (A, B, C_acc, C_defl) with n = 2 + nk states
    ordered [d, v, x_K].
    """
    m = np.asarray(m, float).ravel()
    k_s = np.asarray(k_s, float).ravel()
    Ak = np.asarray(Ak, float)
    N, nk = m.size, Ak.shape[-1] if Ak.ndim == 3 else 0
    Ak = Ak.reshape(N, nk, nk)
    Bk = np.asarray(Bk, float).reshape(N, nk)
    Ck = np.asarray(Ck, float).reshape(N, nk)
    Dk = np.broadcast_to(np.asarray(Dk, float).reshape(-1), (N,))
    n = 2 + nk
    acc = np.zeros((N, n))       # z̈_m as a row over the states
    if measured == "zm_ddot":
        den = m + Dk
        if np.any(den == 0):
            raise ParameterError("D_K", "a feedthrough with m + D_K = 0", "an algebraic loop that is well posed")
        acc[:, 0] = -k_s / den
        acc[:, 2:] = -Ck / den[:, None]
        y = acc
    elif measured == "zm_dot":
        acc[:, 0] = -k_s / m
        acc[:, 1] = -Dk / m
        acc[:, 2:] = -Ck / m[:, None]
        y = np.zeros((N, n))
        y[:, 1] = 1.0
    else:
        raise ParameterError("measured", measured, "'zm_ddot' or 'zm_dot'")
    A = np.zeros((N, n, n))
    A[:, 0, 1] = 1.0
    A[:, 1, :] = acc
    A[:, 2:, 2:] = Ak
    A[:, 2:, :] += Bk[:, :, None] * y[:, None, :]
    B = np.zeros((N, n))
    B[:, 0] = -1.0
    C_defl = np.zeros((N, n))
    C_defl[:, 0] = -1.0
    return A, B, acc, C_defl


def plant_response_batch(w: np.ndarray, m: np.ndarray, k_s: np.ndarray, measured: str) -> np.ndarray:
    """G(jω) from f_a to the measured signal: s²/(m s² + k_s) or s/(m s² + k_s) (paper eq. (2)).

    With s = jω the denominator k_s − m ω² is real: G = −ω²/(k_s − m ω²) or jω/(k_s − m ω²).
    """
    den = k_s[:, None] - m[:, None] * (w * w)
    if measured == "zm_ddot":
        return (-(w * w) / den).astype(complex)
    return 1j * (w / den)


def loop_from_controller(K: Callable[[np.ndarray, np.ndarray], np.ndarray], m: np.ndarray, k_s: np.ndarray,
                         measured: str = "zm_ddot") -> LoopResponse:
    """L(ω, idx) = K(jω, idx) · G(jω) for a family that knows its controller response K(ω (M, W), idx (M,))."""
    if measured not in ("zm_ddot", "zm_dot"):
        raise ParameterError("measured", measured, "'zm_ddot' or 'zm_dot'")

    def L(w: np.ndarray, idx: np.ndarray) -> np.ndarray:
        return K(w, idx) * plant_response_batch(w, m[idx], k_s[idx], measured)

    return L


def passive_batch(m, k_s, c_s, k_d, params) -> ClosedLoopBatch:
    """Fig. 1(a): k_s ∥ (c_s in series with k_d); states [d, ż_m, e] as in ``QuarterCar.passive``."""
    N = m.size
    A = np.zeros((N, 3, 3))
    A[:, 0, 1] = 1.0
    A[:, 1, 0] = -k_s / m
    A[:, 1, 2] = -k_d / m
    A[:, 2, 1] = 1.0
    A[:, 2, 2] = -k_d / c_s
    B = np.zeros((N, 3))
    B[:, 0] = -1.0
    B[:, 2] = -1.0
    C_acc = np.zeros((N, 3))
    C_acc[:, 0] = -k_s / m
    C_acc[:, 2] = -k_d / m
    C_defl = np.zeros((N, 3))
    C_defl[:, 0] = -1.0
    return ClosedLoopBatch(A, B, C_acc, C_defl)
