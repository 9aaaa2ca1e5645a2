"""Rounded curve transitions (CurveProfile.corner_rounding_m): a moving average of the linear profile."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railtune.errors import ParameterError
from railtune.track import CurveProfile


def _moving_average(curve: CurveProfile, t: np.ndarray) -> np.ndarray:
    """θ0 of the sharp profile averaged over τ by brute-force quadrature (independent of the formula)."""
    sharp = CurveProfile(**{**curve.__dict__, "corner_rounding_m": 0.0})
    tau = curve.corner_rounding_s
    u = np.linspace(-0.5, 0.5, 2001)
    vals = sharp.theta0(t[:, None] + tau * u[None, :])
    return np.trapezoid(vals, u, axis=1)


@settings(max_examples=20, deadline=None)
@given(ell=st.floats(1.0, 100.0), speed=st.floats(30.0, 70.0))
def test_rounded_profile_is_the_moving_average_of_the_linear_one(ell, speed):
    curve = CurveProfile(corner_rounding_m=ell, speed=speed)
    t = np.linspace(0.0, curve.duration, 777)
    np.testing.assert_allclose(curve.theta0(t), _moving_average(curve, t), atol=1e-6 * curve.max_cant)
    # rates integrate to the signal: θ̇0 = d θ0/dt, θ̈0 = d θ̇0/dt (central differences away from blend edges)
    h = 1e-5
    corners = np.array([curve.entry_start, curve.entry_end, curve.exit_start, curve.exit_end])
    # θ̈0 jumps at the blend edges (corner ± τ/2): a central difference straddling one is off by O(h) there
    # (found by hypothesis: ell = 100, speed = 44 put a sample 1e-6 s from an edge)
    edges = np.concatenate([corners - 0.5 * curve.corner_rounding_s, corners + 0.5 * curve.corner_rounding_s])
    away = np.all(np.abs(t[:, None] - edges[None, :]) > 2 * h, axis=1)
    np.testing.assert_allclose(curve.theta0_dot(t)[away],
                               ((curve.theta0(t + h) - curve.theta0(t - h)) / (2 * h))[away],
                               atol=1e-6 * curve.cant_rate)
    np.testing.assert_allclose(curve.theta0_ddot(corners), np.array([1, -1, -1, 1]) * curve.cant_rate
                               / curve.corner_rounding_s, rtol=1e-12)
    # same transition windows and the same steady values
    assert curve.theta0(np.array([curve.entry_end + 0.5 * curve.corner_rounding_s + 1e-9]))[0] == \
        pytest.approx(curve.max_cant)


def test_knots_reproduce_the_rounded_signals():
    curve = CurveProfile(corner_rounding_m=29.0)        # τ = 0.5 s at 58 m/s, the tilt study's value
    t, vals = curve.knots()
    tt = np.linspace(0.0, curve.duration, 100_001)
    for name, fn, tol in (("theta0", curve.theta0, 2e-4), ("theta0_dot", curve.theta0_dot, 1e-12)):
        ref = fn(tt)
        err = np.max(np.abs(np.interp(tt, t, vals[name]) - ref)) / np.max(np.abs(ref))
        assert err <= tol, (name, err)
    acc = np.interp(tt, t, vals["theta0_ddot"])
    assert np.mean(np.abs(acc - curve.theta0_ddot(tt)) > 1e-9) < 1e-4       # only inside the 1 µs jump ramps
    # the sharp profile is unchanged: piecewise-linear cant, no cant acceleration
    t0, v0 = CurveProfile().knots()
    assert len(t0) == 10 and not np.any(v0["theta0_ddot"])


def test_rounding_longer_than_a_segment_is_refused():
    with pytest.raises(ParameterError, match=r"corner_rounding_m=150.0 is invalid: expected a number in \[0, 100\] m"):
        CurveProfile(corner_rounding_m=150.0)
    with pytest.raises(ParameterError, match="corner_rounding_m=-1.0"):
        CurveProfile(corner_rounding_m=-1.0)
