"""Deterministic track features as time signals (fo-skyhook-2018 §3.2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railtune.params import param, validate_fields
from railtune.track.limits import MAX_SPEED_M_S, MIN_SPEED_M_S

__all__ = ["GradientProfile"]


@dataclass(frozen=True)
class GradientProfile:
    """A change of vertical gradient entered with a limited vertical acceleration (fo-skyhook-2018 §3.2).

    The track vertical velocity rises linearly from 0 to ż_final = gradient·speed at the acceleration
    limit, i.e. z̈_r = accel_limit for 0 ≤ t ≤ T = ż_final/accel_limit, then stays at ż_final. Paper:
    1 % at 55 m/s with 0.5 m/s² → T = 1.1 s, ż_final = 0.55 m/s.

    Parameters
    ----------
    gradient : float
        Gradient [-] (0.01 = 1 %), > 0.
    accel_limit : float
        Vertical acceleration limit of the transition [m/s²], > 0.
    speed : float
        Vehicle speed [m/s], > 0.
    """

    # validity: a gradient of 1e-30 or a limit of 1e-300 m/s^2 made the transition a step of 1e-32 s (a peak search
    # without end) or overflowed its duration; 100 % is a 45 degree slope
    gradient: float = param(0.01, "-", "change of vertical gradient (0.01 = 1 %)", source="fo-skyhook-2018 §3.2",
                            low=1e-6, high=1.0)
    accel_limit: float = param(0.5, "m/s^2", "vertical acceleration limit of the transition",
                               source="fo-skyhook-2018 §3.2", low=1e-3, high=100.0,
                               note="above 100 m/s^2 (10 g) the transition is a step and its grid would not fit")
    speed: float = param(55.0, "m/s", "vehicle speed", source="fo-skyhook-2018 §3.2",
                         low=MIN_SPEED_M_S, high=MAX_SPEED_M_S)

    def __post_init__(self) -> None:
        validate_fields(self)

    @property
    def final_velocity(self) -> float:
        """ż_r after the transition [m/s]."""
        return self.gradient * self.speed

    @property
    def transition_time(self) -> float:
        """Duration of the constant-acceleration transition [s]."""
        return self.final_velocity / self.accel_limit

    def velocity_knots(self) -> tuple[np.ndarray, np.ndarray]:
        """(t [s], ż_r [m/s]) knots of the piecewise-linear track velocity, held after the last knot."""
        return np.array([0.0, self.transition_time]), np.array([[0.0], [self.final_velocity]])

    def velocity(self, t: np.ndarray) -> np.ndarray:
        """ż_r(t) [m/s]."""
        t = np.asarray(t, float)
        return np.clip(t, 0.0, self.transition_time) * self.accel_limit

    def displacement(self, t: np.ndarray) -> np.ndarray:
        """z_r(t) [m]."""
        t = np.asarray(t, float)
        T = self.transition_time
        tc = np.clip(t, 0.0, T)
        return 0.5 * self.accel_limit * tc ** 2 + np.clip(t - T, 0.0, None) * self.final_velocity
