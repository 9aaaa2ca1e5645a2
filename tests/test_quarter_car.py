"""Quarter-car assessment vs an independent python-control/SciPy computation on random designs.

The reference derives the closed-loop transfer functions by hand from the equations of motion
(m s² Z = −k_eff(s)(Z − Z_r) − K_acc(s) s² Z), evaluates the H2 norm with python-control, the deflection
peak with ``control.forced_response`` on a fine grid, damping from the transfer-function poles and ‖S‖∞
on a dense frequency grid — none of railtune's LTI code is used.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from railtune.controllers import PureSkyhook, SelfZeroSkyhook, routh_hurwitz_wfc_max
from railtune.metrics import assess_quarter_car
from railtune.metrics.quarter_car_metrics import VERTICAL_EXTRA_KEYS
from railtune.models import QuarterCar
from railtune.track import GradientProfile, VerticalIrregularity

s = control.tf("s")


def reference_metrics(m, k, controller, speed=55.0, A_r=2.5e-7, gradient=0.01, accel=0.5, c_s=50e3, k_d=7e6):
    if controller is None:
        k_eff = k + c_s * k_d * s / (c_s * s + k_d)
        H_acc = s * k_eff / (m * s**2 + k_eff)
        H_def = m * s / (m * s**2 + k_eff)
        L = None
    else:
        if isinstance(controller, PureSkyhook):
            K_acc = controller.c_t / s                        # c_t ż_m = (c_t/s) z̈_m
        else:
            K_acc = controller.c_t * s / (s**2 + 2 * controller.zeta * controller.w_fc * s + controller.w_fc**2)
        H_acc = control.minreal(s * k / ((m + K_acc) * s**2 + k), verbose=False)
        H_def = control.minreal((m + K_acc) * s / ((m + K_acc) * s**2 + k), verbose=False)
        L = K_acc * s**2 / (m * s**2 + k)
    poles = control.poles(H_def)
    if np.any(poles.real >= 0):
        return None
    S0 = 4 * np.pi**2 * A_r * speed
    h2 = control.norm(control.ss(H_acc), p=2)
    rq = np.sqrt(S0 / 2) * h2 / 9.81 * 100
    T1 = gradient * speed / accel
    t = np.arange(0.0, 80.0, 2e-4)
    u = np.clip(t, 0, T1) * accel
    y = control.forced_response(control.ss(H_def), t, u).outputs
    defl = np.max(np.abs(y)) * 1e3
    zeta = 100 * np.min(-poles.real / np.abs(poles))
    ms = None
    if L is not None:
        w = np.logspace(-4, 4, 200001)
        Lw = L(1j * w)
        ms = float(np.max(np.abs(1 / (1 + Lw))))
        ms = max(ms, 1.0)  # |S| → 1 at ω → 0 and ω → ∞ for these loops
    return rq, defl, zeta, ms


def random_design(rng):
    m = rng.uniform(15e3, 50e3)
    k = rng.uniform(3e5, 1.5e6)
    kind = rng.integers(3)
    if kind == 0:
        return m, k, None
    if kind == 1:
        return m, k, PureSkyhook(rng.uniform(2e4, 3e5))
    c = rng.uniform(2e4, 3e5)
    z = rng.uniform(0.4, 1.0)
    w = rng.uniform(0.1, 0.95) * routh_hurwitz_wfc_max(c, m, k, z)
    return m, k, SelfZeroSkyhook(c, w, z)


@pytest.mark.parametrize("seed", range(8))
def test_assess_matches_independent_python_control(seed):
    rng = np.random.default_rng(seed)
    m, k, ctrl = random_design(rng)
    speed = rng.uniform(30, 80)
    ours = assess_quarter_car(QuarterCar(m=m, k_s=k), ctrl, GradientProfile(speed=speed),
                              VerticalIrregularity(speed=speed))
    ref = reference_metrics(m, k, ctrl, speed=speed)
    assert ours.stable and ref is not None
    assert ours.ride_quality_pct_g == pytest.approx(ref[0], rel=1e-7)
    assert ours.max_deflection_mm == pytest.approx(ref[1], rel=2e-4)   # reference grid 0.2 ms
    assert ours.max_deflection_mm >= ref[1] * (1 - 1e-9)                 # our peak is refined, never below a sample
    assert ours.min_damping_pct == pytest.approx(ref[2], rel=1e-6)
    if ctrl is None:
        assert ours.sensitivity_peak is None
    else:
        assert ours.sensitivity_peak == pytest.approx(ref[3], rel=1e-4)


def test_unstable_self_zero_above_routh_hurwitz_bound():
    car = QuarterCar()
    wmax = routh_hurwitz_wfc_max(190e3, car.m, car.k_s, 0.707)
    assert wmax == pytest.approx(3.0848, abs=1e-4)
    below = assess_quarter_car(car, SelfZeroSkyhook(190e3, 0.99 * wmax, 0.707))
    above = assess_quarter_car(car, SelfZeroSkyhook(190e3, 1.01 * wmax, 0.707))
    assert below.stable and not above.stable
    assert above.as_dict() == {"ride_quality_pct_g": None, "max_deflection_mm": None, "min_damping_pct": None,
                               "sensitivity_peak": None, "stable": False, "n_mv": None,
                               **dict.fromkeys(VERTICAL_EXTRA_KEYS)}


def test_pure_skyhook_steady_deflection_and_damping_closed_form():
    car = QuarterCar()
    for c in (51.1e3, 190e3):
        loop = car.close(PureSkyhook(c)).select(outputs="deflection")
        # steady deflection c_t ż_final / k_s (comfort-and-track.md)
        assert loop.dcgain()[0, 0] * 0.55 == pytest.approx(c * 0.55 / car.k_s, rel=1e-12)
        zeta = assess_quarter_car(car, PureSkyhook(c)).min_damping_pct / 100
        assert zeta == pytest.approx(c / (2 * np.sqrt(car.k_s * car.m)), rel=1e-12)


def test_band_limited_ride_quality_converges_to_h2():
    car = QuarterCar()
    ctrl = SelfZeroSkyhook(79.61e3, 1.59, 0.707)
    full = assess_quarter_car(car, ctrl).ride_quality_pct_g
    wide = assess_quarter_car(car, ctrl, band_hz=(1e-4, 1e6)).ride_quality_pct_g
    narrow = assess_quarter_car(car, ctrl, band_hz=(0.1, 100.0)).ride_quality_pct_g
    assert wide == pytest.approx(full, rel=1e-6)
    assert narrow < full
    # passive: the end-stiffness path makes the band matter (comfort-and-track.md: 3.31 %g to 100 Hz)
    p100 = assess_quarter_car(car, None, band_hz=(1e-3, 100.0)).ride_quality_pct_g
    assert p100 == pytest.approx(3.31, abs=0.01)
