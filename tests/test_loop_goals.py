"""The goal library's loop metrics on the vertical vehicles (issue 15): gain / phase / disk margins, ‖T‖∞ and
‖K S‖∞ of the quarter car's loop and of the side view's two loops, against python-control.

Provenance of the references: python-control 0.10 (``stability_margins``, ``disk_margins``, ``feedback`` and
dense ``frequency_response`` grids; its FRD model for the exact fractional loop), built here from the
vehicle's own plant and the controller's realisation, independently of :mod:`railtune.lti.loop`. python-control
reports the signed phase margin 180° + ∠L; railtune reports |PM| (a skyhook loop crosses 0 dB with phase lead,
where the signed value of a stable loop is negative) — docs/conventions.md.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from railtune.controllers.registry import make_controller
from railtune.lti.loop import closed_loop_peak
from railtune.metrics.quarter_car import assess_quarter_car
from railtune.metrics.quarter_car_metrics import METRIC_KEYS, VERTICAL_EXTRA_KEYS
from railtune.metrics.side_view import SideViewEvaluator
from railtune.models import QuarterCar
from railtune.models.base import controller_realisation
from railtune.spec import assessment
from railtune.spec.robust import robust_problem

ALL = frozenset((*METRIC_KEYS, *VERTICAL_EXTRA_KEYS))
#: iCsky optim.-A of fo-skyhook-2018 eq. (6): c_t = 190e3 · 0.419 N s/m, ω_fc = 1.59 rad/s, ζ = 0.707
OPTIM_A = {"c_t": 190e3 * 0.419, "w_fc": 1.59, "zeta": 0.707}


def _ss(sys) -> control.StateSpace:
    return control.ss(sys.A, sys.B, sys.C, sys.D)


def test_quarter_car_loop_goals_against_python_control() -> None:
    car = QuarterCar()
    ctrl = make_controller("self-zero-skyhook", OPTIM_A)
    ours = assess_quarter_car(car, ctrl, only=ALL)
    K = _ss(controller_realisation(ctrl, car.legacy_sign_convention))
    G = control.tf([1.0, 0.0, 0.0], [car.m, 0.0, car.k_s])          # eq. (2): f_a → body acceleration
    L = G * K
    gm, pm, _, wpc, wgc, _ = control.stability_margins(L, returnall=True)
    assert ours.gain_margin_db == pytest.approx(20 * math.log10(min(gm)), rel=1e-9)
    k = int(np.argmin(np.abs(pm)))                                   # both pick the crossover nearest instability
    assert pm[k] < 0 and ours.phase_margin_deg == pytest.approx(abs(pm[k]), rel=1e-9)
    w = np.logspace(-3, 4, 200_000)
    assert ours.disk_margin_alpha == pytest.approx(control.disk_margins(L, w)[0], rel=1e-6)
    T = control.frequency_response(control.feedback(L, 1), w).magnitude.ravel()
    KS = control.frequency_response(control.feedback(K, G), w).magnitude.ravel() / 1e3
    assert ours.complementary_sensitivity_peak == pytest.approx(T.max(), rel=1e-6)
    assert ours.control_sensitivity_peak == pytest.approx(KS.max(), rel=1e-6)
    # the JSON of railtune assess (the goal values' source) carries the same numbers
    d = assessment("quarter-car", "self-zero-skyhook", OPTIM_A).assess().as_dict()
    assert d["complementary_sensitivity_peak"] == ours.complementary_sensitivity_peak
    assert d["control_sensitivity_peak"] == ours.control_sensitivity_peak


def test_pure_skyhook_has_no_phase_crossover_and_ks_tends_to_its_gain() -> None:
    """f_a = −c_t ż_m: L = c_t s/(m s² + k_s) stays at ±90°, so GM = ∞ (JSON null, a goal meets any lower bound),
    |S| ≤ 1 (α = 2) and K S → c_t as ω → ∞ (the supremum is that limit)."""
    ours = assess_quarter_car(QuarterCar(), make_controller("skyhook", {"c_t": 80e3}), only=ALL)
    assert ours.gain_margin_db == math.inf and ours.as_dict()["gain_margin_db"] is None
    assert ours.phase_margin_deg == pytest.approx(90.0, rel=1e-12)
    assert ours.disk_margin_alpha == pytest.approx(2.0, rel=1e-9)
    assert ours.control_sensitivity_peak == pytest.approx(80.0, rel=1e-9)


def test_exact_fractional_loop_goals_against_a_dense_grid() -> None:
    """The exact fractional loop is known only by its response: the same K(jω) G(jω) on a dense grid, its phase
    and gain crossovers interpolated between grid points, gives the margins and the closed-loop peaks.
    (python-control's FRD margins interpolate too coarsely here: 5.42 dB against the grid's 5.669 dB.)"""
    car = QuarterCar()
    ctrl = make_controller("fo-integrator-skyhook", {"n": 1.2, "w_fc": 1.5})
    ours = assess_quarter_car(car, ctrl, only=ALL)
    w = np.logspace(-3, 3, 600_001)
    s = 1j * w
    Lw = ctrl.freqresp(w) * s ** 2 / (car.m * s ** 2 + car.k_s)

    def crossings(f: np.ndarray) -> np.ndarray:
        i = np.nonzero((np.sign(f[1:]) != np.sign(f[:-1])) & (np.abs(Lw[:-1]) < 1e3))[0]  # not through the pole
        t = f[i] / (f[i] - f[i + 1])
        return Lw[i] + t * (Lw[i + 1] - Lw[i])

    pc = [v for v in crossings(Lw.imag) if v.real < 0]
    gc = crossings(np.abs(Lw) - 1.0)
    gm_db = [20 * math.log10(1 / abs(v)) for v in pc]
    pm = [abs(180.0 + math.degrees(np.angle(v)) - (360.0 if np.angle(v) > 0 else 0.0)) for v in gc]
    assert ours.gain_margin_db == pytest.approx(min(gm_db, key=abs), rel=1e-5)
    assert ours.phase_margin_deg == pytest.approx(min(pm), rel=1e-5)
    assert ours.complementary_sensitivity_peak == pytest.approx(np.abs(Lw / (1 + Lw)).max(), rel=1e-6)
    assert ours.control_sensitivity_peak == pytest.approx(np.abs(ctrl.freqresp(w) / (1 + Lw)).max() / 1e3, rel=1e-6)


def test_fractional_integrator_of_acceleration_has_unbounded_ks() -> None:
    """tpCsky's k_t/s^n on the body acceleration, n = 1.14 > 1: |K| grows like ω^−1.14 as ω → 0 while S → 1, so
    ‖K S‖∞ is infinite exactly; each Oustaloup approximant is finite and grows as its band reaches lower."""
    exact = assess_quarter_car(QuarterCar(), make_controller("fo-skyhook", {"n": 1.14}), only=ALL)
    assert exact.control_sensitivity_peak == math.inf
    peaks = [assess_quarter_car(QuarterCar(), make_controller("fo-skyhook", {"n": 1.14, "approx": "oustaloup",
                                                                             "band": f"{lo}:100"}), only=ALL)
             .control_sensitivity_peak for lo in (1e-1, 1e-2, 1e-3)]
    assert all(math.isfinite(p) for p in peaks) and peaks[0] < peaks[1] < peaks[2]


def test_closed_loop_peak_ignores_round_off_of_a_vanishing_limit() -> None:
    w = np.logspace(-2, 2, 401)
    noise = np.array([1e-17, 3e-17])

    def F(x: np.ndarray) -> np.ndarray:          # a bump at 1 rad/s whose far limits are round-off
        x = np.asarray(x, float)
        return 1.0 / (1.0 + (np.log10(x)) ** 2 * 50) + np.where(x < 1e-5, noise[x.size % 2], 0.0)

    assert closed_loop_peak(F, w) == pytest.approx(1.0, rel=1e-9)
    assert closed_loop_peak(lambda x: 1.0 / np.asarray(x, float) ** 0.1, w) == math.inf


@pytest.mark.parametrize(("family", "params"), [("self-zero-skyhook", {"w_fc": 1.59, "c_t": 40e3, "zeta": 0.707}),
                                                ("modal-skyhook", {})])
def test_side_view_t_and_ks_against_python_control(family: str, params: dict) -> None:
    """‖T‖∞ loop at a time (each actuator's loop broken, the other closed) and ‖K S‖∞ = sup σ̄ of K (I + P K)⁻¹
    from noise on the measurements to the actuator forces, every loop closed."""
    ev = SideViewEvaluator()
    veh = ev.vehicle
    ctrl = make_controller(family, params, vehicle=veh)
    ours = ev.assess(ctrl).as_dict()
    w = np.logspace(-3, 4, 100_000)
    T = [control.frequency_response(control.feedback(_ss(veh.loop_at_a_time(ctrl, side)), 1), w).magnitude.max()
         for side in ("front", "rear")]
    assert ours["complementary_sensitivity_peak"] == pytest.approx(max(T), rel=1e-6)
    mimo = getattr(ctrl, "mimo_state_space", None)
    if callable(mimo):
        Km = mimo()
        K, meas = _ss(Km), list(Km.inputs)
    else:
        sig = veh.measured_signal(ctrl)
        k = _ss(controller_realisation(ctrl, veh.legacy_sign_convention))
        K, meas = control.append(k, k), [f"{sig}_front", f"{sig}_rear"]
    P = _ss(veh.state_space().select(inputs=["f_a_front", "f_a_rear"], outputs=meas))
    fr = control.frequency_response(control.feedback(K, P), w[::5]).complex
    sv = np.linalg.svd(np.moveaxis(fr, -1, 0), compute_uv=False)[:, 0] / 1e3
    d_inf = np.linalg.norm(K.D, 2) / 1e3                             # K S → K(j∞) as the plant rolls off
    assert ours["control_sensitivity_peak"] == pytest.approx(max(sv.max(), d_inf), rel=1e-5)
    assert ours["control_sensitivity_peak"] >= sv.max() * (1 - 1e-9)


def test_exact_fractional_side_view_has_the_multiloop_disk_margin_and_t() -> None:
    """The exact fractional side view's loop set: the multiloop disk margin (both loops broken at once) is below
    the loop-at-a-time one, and ‖T‖∞ is close to a fine Oustaloup approximant's."""
    ev = SideViewEvaluator()
    exact = ev.assess(make_controller("fo-skyhook", {"k_t": 30e3})).as_dict()
    approx = ev.assess(make_controller("fo-skyhook", {"k_t": 30e3, "approx": "oustaloup", "approx_order": 7,
                                                      "band": "1e-4:1e4"})).as_dict()
    assert 0 < exact["disk_margin_multiloop_alpha"] <= exact["disk_margin_alpha"] * (1 + 1e-9)
    assert exact["disk_margin_multiloop_alpha"] == pytest.approx(approx["disk_margin_multiloop_alpha"], rel=2e-2)
    assert exact["complementary_sensitivity_peak"] == pytest.approx(approx["complementary_sensitivity_peak"],
                                                                    rel=2e-2)


def test_vertical_loop_goals_equal_assess_and_a_robust_design_meets_them() -> None:
    """Goals on ‖T‖∞, ‖K S‖∞ and the gain / disk margins over ±20 % body mass: each goal value is what assess
    reports on that model, and the robust design's hard goals hold when re-assessed independently."""
    goals = [{"metric": "ride_quality_pct_g", "kind": "soft"},
             {"metric": "max_deflection_mm", "upper": 60.0},
             {"metric": "complementary_sensitivity_peak", "upper": 1.15},
             {"metric": "gain_margin", "lower": 3.0},
             {"metric": "disk_margin_alpha", "lower": 0.8},
             {"metric": "control_sensitivity_peak", "upper": 60.0}]
    variables = [{"name": "c_t", "low": 2e4, "high": 3e5}, {"name": "w_fc", "low": 0.5, "high": 5.0}]
    pb = robust_problem("quarter-car", "self-zero-skyhook", variables, goals, {"factors": {"m": [0.8, 1.0, 1.2]}},
                        fixed={"zeta": 0.707})
    per_model, _ = pb.goal_table([OPTIM_A["c_t"], OPTIM_A["w_fc"]])
    for row in per_model.itertuples(index=False):
        ref = assessment("quarter-car", "self-zero-skyhook", {**OPTIM_A, "m": row.m}).assess().as_dict()
        for key in ("complementary_sensitivity_peak", "control_sensitivity_peak", "disk_margin_alpha"):
            assert getattr(row, key) == pytest.approx(ref[key], rel=1e-12)
        assert row.gain_margin == pytest.approx(10 ** (ref["gain_margin_db"] / 20), rel=1e-12)
    result = pb.solve(n_starts=2, seed=0, quick=True)
    assert result.best is not None and result.best.feasible
    for m in (0.8, 1.0, 1.2):
        ref = assessment("quarter-car", "self-zero-skyhook", {**result.params, "m": 30e3 * m}).assess().as_dict()
        assert ref["stable"] and ref["max_deflection_mm"] <= 60.0 * (1 + 1e-6)
        assert ref["complementary_sensitivity_peak"] <= 1.15 * (1 + 1e-6)
        assert 10 ** (ref["gain_margin_db"] / 20) >= 3.0 * (1 - 1e-6) and ref["disk_margin_alpha"] >= 0.8 * (1 - 1e-6)
        assert ref["control_sensitivity_peak"] <= 60.0 * (1 + 1e-6)
