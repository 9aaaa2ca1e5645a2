"""The example vehicle of examples/own_vehicle_model.py, a model railtune has never seen, through the whole
public pipeline: its physics against closed-form results, and assess, sweep, design and Monte Carlo on it."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from railtune.controllers.registry import make_controller
from railtune.design.multistart import Constraint
from railtune.design.quarter_car import QuarterCarProblem, Variable
from railtune.errors import ParameterError
from railtune.metrics.quarter_car_evaluator import VerticalEvaluator
from railtune.models import QuarterCar
from railtune.robustness.quarter_car import perturbed_vehicles, plant_monte_carlo

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
from own_vehicle_model import BodyBogie  # noqa: E402

KEYS = ("ride_quality_pct_g", "max_deflection_mm", "min_damping_pct", "sensitivity_peak")
_FO = {"k_t": 42286.7, "n": 1.14, "approx": "oustaloup", "approx_order": 3, "band": (0.01, 100.0)}
POINTS = [("skyhook", {"c_t": 79.61e3}), ("self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59}), ("fo-skyhook", _FO)]


def test_undamped_frequencies_are_the_two_mass_formula():
    """c_s = c_p = 0: ω² are the roots of m_b m_g ω⁴ − (m_b (k_s + k_p) + m_g k_s) ω² + k_s k_p = 0."""
    v = BodyBogie(c_s=0.0, c_p=0.0)
    w = np.sort(np.abs(np.linalg.eigvals(v.state_space().A).imag))[::2]
    a, b, c = v.m_b * v.m_g, -(v.m_b * (v.k_s + v.k_p) + v.m_g * v.k_s), v.k_s * v.k_p
    expected = np.sort(np.sqrt(np.roots([a, b, c]).real))
    np.testing.assert_allclose(w, expected, rtol=1e-12)


def test_static_deflection_under_a_body_force():
    """A constant actuator force F: the secondary deflects by F/k_s (z_g − z_b = −F/k_s), the body is still."""
    P = BodyBogie().state_space().select(inputs="f_a", outputs=["deflection", "zm_ddot"])
    dc = P.C @ np.linalg.solve(-P.A, P.B) + P.D
    assert dc[0, 0] == pytest.approx(-1.0 / BodyBogie().k_s, rel=1e-12)
    assert abs(dc[1, 0]) < 1e-12


@pytest.mark.parametrize("family,params", POINTS, ids=[p[0] for p in POINTS])
def test_stiff_light_bogie_tends_to_the_quarter_car(family, params):
    """A bogie of mass m_g on a primary of stiffness k_p: the metrics tend to the quarter car's (fo-skyhook-2018
    eq. (1)) as m_g → 0, k_p → ∞, the error falling ~10× per decade (first order in m_g and 1/k_p)."""
    c = make_controller(family, params)
    ref = VerticalEvaluator(QuarterCar()).assess(c).as_dict()
    errors = []
    for scale in (1.0, 10.0):
        v = BodyBogie(m_b=30e3, m_g=10.0 / scale, k_s=700e3, c_s=0.0, k_p=1e9 * scale, c_p=2e5)
        got = VerticalEvaluator(v).assess(c).as_dict()
        errors.append(max(abs(got[k] / ref[k] - 1.0) for k in KEYS if ref[k]))
    assert errors[1] < 1e-4
    assert errors[1] < errors[0] / 5.0


def test_exact_fractional_is_refused_with_a_clear_error():
    with pytest.raises(ParameterError, match="approx='exact' is invalid: expected a rational approximation on the "
                                             "body-bogie vehicle"):
        VerticalEvaluator(BodyBogie()).assess(make_controller("fo-skyhook", {"k_t": 4e4, "n": 1.1}))


def test_sweep_design_and_monte_carlo_through_the_public_api():
    v = BodyBogie()
    ev = VerticalEvaluator(v)
    c_t = np.array([60e3, 120e3, 240e3])
    sweep = ev.assess_points("self-zero-skyhook", {"c_t": c_t, "w_fc": np.full(3, 1.2)}, {"zeta": 0.707})
    for i, ct in enumerate(c_t):
        one = ev.assess(make_controller("self-zero-skyhook", {"c_t": ct, "w_fc": 1.2})).as_dict()
        for k in KEYS:
            assert sweep[k][i] == pytest.approx(one[k], rel=1e-12)
    problem = QuarterCarProblem("self-zero-skyhook", (Variable("c_t", 50e3, 400e3), Variable("w_fc", 0.3, 3.0)),
                                {"zeta": 0.707}, objective="ride_quality_pct_g",
                                constraints=(Constraint("max_deflection_mm", upper=60.0),), vehicle=v)
    result = problem.solve(n_starts=2, seed=1)
    assert result.best is not None
    at_best = ev.assess(problem.controller(result.best.x)).as_dict()
    assert result.best.objective == pytest.approx(at_best["ride_quality_pct_g"], rel=1e-9)
    assert at_best["max_deflection_mm"] <= 60.0 * (1 + 1e-6)
    # the optimum is better than every feasible sweep point of the same family
    feasible = sweep["max_deflection_mm"] <= 60.0
    assert np.all(result.best.objective <= sweep["ride_quality_pct_g"][feasible] + 1e-9)
    vehicles = perturbed_vehicles(v, ("m_b", "k_s"), 4, 0.2, seed=3)
    frame = plant_monte_carlo({"designed": problem.controller(result.best.x)}, vehicles, columns=("m_b", "k_s"))
    assert list(frame["m_b"])[0] == v.m_b and frame.shape[0] == 5
    assert frame["ride_quality_pct_g"].iloc[0] == pytest.approx(at_best["ride_quality_pct_g"], rel=1e-12)
    assert len(set(np.round(frame["m_b"] / v.m_b, 12))) == 5 and all(0.8 <= f <= 1.2 for f in frame["k_s"] / v.k_s)


def test_perturbed_vehicles_names_the_valid_parameters():
    with pytest.raises(ParameterError, match="two distinct parameters of the vehicle: m_b, m_g, k_s"):
        perturbed_vehicles(BodyBogie(), ("m", "k_s"), 4)


def test_body_bogie_passive_is_a_damped_two_mass_system():
    ev = VerticalEvaluator(BodyBogie())
    m = ev.assess(None).as_dict()
    assert m["stable"] and math.isfinite(m["ride_quality_pct_g"]) and m["sensitivity_peak"] is None
