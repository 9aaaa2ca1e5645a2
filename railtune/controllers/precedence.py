"""Tilt with precedence: the command-driven industrial baseline (``shared/reference/tilt-precedence.md``).

The scheme (tilt-pid-2017 §1; Persson, Goodall & Sasaki 2009): a non-tilting measurement of the lateral
acceleration one vehicle ahead is low-pass filtered to remove the track irregularity, scaled to the tilt
wanted, and handed one vehicle back, where a local tilt-angle loop follows it. One vehicle length of preview
pays for the filter's lag. In the reference's notation (§2)::

    ψ(t)      = a_m(t) / g                            cant-deficiency angle measured ahead [rad]
    δ_ref(t)  = κ F(s) ψ(t + τ_p − τ_d)               tilt command of the vehicle behind
    τ_p       = L_p / v                               preview (0 for the leading vehicle)
    τ_d       = max(0, τ_p − τ_f − τ_a)               command delay that lines the command up with the curve
    τ_f       = −dArg F(jω)/dω at ω = 0               filter delay (1st order ω_c: 1/ω_c; Butterworth 2nd: √2/ω_c)
    τ_a       = c1 / c0 of the servo eq. (A6)          servo delay (0.0455 s for the seed's 3.5 Hz, ζ 0.5;
                                                      kept with a local PI, which moves the tilt path's
                                                      low-frequency delay to 0.03–0.08 s: set preview_m
                                                      or lag_compensation accordingly)

so the command is applied with the net time advance τ_p − τ_d = min(τ_p, τ_f + τ_a) on the signal measured
ahead; what the preview cannot cover remains as residual lag τ_r = max(0, τ_f + τ_a − τ_p). κ is the tilt
ratio c (0.6) corrected for the body's roll-out; ``kappa = 0`` (default) calibrates it on the vehicle so the
steady-curve passenger acceleration is exactly (1 − c) a_cd (reference §2). The tilt ratio c is the
controller's; the evaluator's ``compensation`` only sets the ideal its r.m.s. deviations are measured from.

The local loop is the ARB actuator's position servo of eq. (A6), optionally wrapped in a PI loop on the
secondary roll θ_2sr (a tilt-angle transducer between body and bogie): δ_ti = δ_ref + K_l(s)(δ_ref − θ_2sr),
K_l = local_kp + local_ki/s. This module holds the controller's parameters and its filter; the closed loop and
its metrics are :mod:`railtune.metrics.tilt_precedence`'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from railtune.errors import ParameterError, check_positive
from railtune.lti.statespace import StateSpace
from railtune.params import param, validate_fields

__all__ = ["PrecedenceTilt", "PrecedenceTiming", "FILTER_TYPES", "filter_poles"]

SRC = "tilt-precedence.md §2"
#: Low-pass filter shapes: Butterworth, n coincident real poles (critically damped), or none (F = 1: the
#: perfect, unfiltered command — a reference, not a design).
FILTER_TYPES = ("butterworth", "critical", "none")


def filter_poles(order: int, cutoff_rad_s: float, kind: str = "butterworth") -> np.ndarray:
    """Poles [rad/s] of the unit-DC-gain low pass: Butterworth (ω_c e^{jπ(2k+n−1)/(2n)}, −3 dB at ω_c) or
    ``order`` coincident poles at −ω_c (critically damped; ω_c is then the poles' corner, not the −3 dB point)."""
    if kind == "none":
        return np.zeros(0, complex)
    if kind == "critical":
        return np.full(order, -cutoff_rad_s, complex)
    k = np.arange(1, order + 1)
    return cutoff_rad_s * np.exp(1j * np.pi * (2 * k + order - 1) / (2 * order))


@dataclass(frozen=True)
class PrecedenceTiming:
    """The time budget of a precedence command at one speed [s] (module docstring)."""

    preview_s: float
    filter_delay_s: float
    servo_delay_s: float
    command_delay_s: float
    residual_lag_s: float

    @property
    def advance_s(self) -> float:
        """Net time advance of the command on the signal measured ahead: τ_p − τ_d [s]."""
        return self.preview_s - self.command_delay_s


@dataclass(frozen=True)
class PrecedenceTilt:
    """Command-driven tilt with precedence (module docstring).

    Parameters
    ----------
    cutoff_hz : low-pass corner f_c [Hz], > 0.
    filter_order : order of the low pass [-], 1–4.
    filter_type : ``"butterworth"``, ``"critical"`` (coincident real poles) or ``"none"`` (F = 1, τ_f = 0).
    tilt_ratio : compensation c of the cant-deficiency acceleration [-], in (0, 1]; 0.6 as the paper's.
    preview_m : distance between the measuring point and the vehicle [m] (one vehicle spacing), ≥ 0.
    leading : the leading vehicle (no preview, the same filter delay) [bool].
    lag_compensation : delay the command by τ_d so that the filter and servo lags do not exceed the preview
        [bool]; without it the previewed command arrives τ_p early less the lags.
    kappa : command gain δ_ref/ψ̂ [-], ≥ 0; 0 calibrates it on the vehicle (steady curve exactly (1 − c) a_cd).
    local_kp, local_ki : PI on the secondary roll θ_2sr around the servo [-], [1/s], ≥ 0 (both 0: the
        servo of eq. (A6) alone is the local loop).
    """

    cutoff_hz: float = param(0.5, "Hz", "low-pass corner of the command filter", source=SRC, low=1e-3,
                             high=100.0, aliases=("fc", "f_c"))    # 1e-30 Hz overflowed the filter's lag
    filter_order: int = param(2, "-", "order of the command filter", source=SRC, low=1, high=4, kind="int",
                              aliases=("order",))
    filter_type: str = param("butterworth", "-", "command filter shape", source=SRC, kind="choice",
                             choices=FILTER_TYPES)
    tilt_ratio: float = param(0.6, "-", "tilt compensation c of the cant deficiency", source="tilt-pid-2017 §3",
                              low=0.0, low_open=True, high=1.0)
    preview_m: float = param(25.0, "m", "measuring point ahead of the vehicle (one vehicle spacing)", source=SRC,
                             low=0.0, high=1000.0, aliases=("vehicle_spacing_m", "spacing_m"))
    leading: bool = param(False, "-", "leading vehicle: no preview", source="tilt-pid-2017 §1", kind="bool")
    lag_compensation: bool = param(True, "-", "delay the command by max(0, tau_p - tau_f - tau_a)", source=SRC,
                                   kind="bool")
    kappa: float = param(0.0, "-", "command gain (0: calibrated to (1 - c) a_cd on the steady curve)",
                         source=SRC, low=0.0, high=10.0)
    local_kp: float = param(0.0, "-", "local PI on theta_2sr: proportional gain", source="assumed", low=0.0,
                            high=100.0)
    local_ki: float = param(0.0, "1/s", "local PI on theta_2sr: integral gain", source="assumed", low=0.0,
                            high=1000.0)

    #: evaluated as a command-driven scheme, not as a feedback K(s) on y_ecd
    command_driven = True

    def __post_init__(self) -> None:
        validate_fields(self)
        for name in ("local_kp", "local_ki"):       # 1e-300 made the local loop's balancing overflow
            v = getattr(self, name)
            if 0.0 < v < 1e-9:
                raise ParameterError(name, v, "0 (no local PI) or at least 1e-09")

    # ------------------------------------------------------------------ the filter
    @property
    def cutoff_rad_s(self) -> float:
        return 2.0 * math.pi * self.cutoff_hz

    def filter_zpk(self) -> tuple[np.ndarray, np.ndarray, float]:
        """(zeros, poles, gain) [rad/s] of F(s), unit gain at DC."""
        p = filter_poles(self.filter_order, self.cutoff_rad_s, self.filter_type)
        return np.zeros(0, complex), p, float(np.real(np.prod(-p))) if p.size else 1.0

    def command_filter(self) -> StateSpace:
        """F(s) as a cascade state-space realisation (input ``psi``, output ``psi_hat``)."""
        z, p, k = self.filter_zpk()
        return StateSpace.from_zpk(z, p, k, input="psi", output="psi_hat")

    def filter_response(self, w: np.ndarray) -> np.ndarray:
        """F(jω) on ``w`` [rad/s]."""
        _, p, k = self.filter_zpk()
        s = 1j * np.asarray(w, float)
        return k / np.prod(s[:, None] - p[None, :], axis=1)

    @property
    def filter_delay_s(self) -> float:
        """τ_f = −dArg F(jω)/dω at 0 = Σ −Re p/|p|² [s] (1st order: 1/ω_c; Butterworth 2nd: √2/ω_c)."""
        _, p, _ = self.filter_zpk()
        return float(np.sum(-p.real / np.abs(p) ** 2))

    def timing(self, speed: float, servo_delay_s: float) -> PrecedenceTiming:
        """The time budget at ``speed`` [m/s] (> 0) with the local loop's delay ``servo_delay_s`` [s]."""
        speed = check_positive("speed", speed, "m/s")
        if not (math.isfinite(servo_delay_s) and servo_delay_s >= 0.0):
            raise ParameterError("servo_delay_s", servo_delay_s, ">= 0 s")
        tau_p = 0.0 if self.leading else self.preview_m / speed
        tau_f = self.filter_delay_s
        lag = tau_f + servo_delay_s
        tau_d = max(0.0, tau_p - lag) if self.lag_compensation else 0.0
        return PrecedenceTiming(tau_p, tau_f, servo_delay_s, tau_d, max(0.0, lag - tau_p))

    @property
    def has_local_pi(self) -> bool:
        return self.local_kp > 0.0 or self.local_ki > 0.0
