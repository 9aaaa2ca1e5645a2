"""One evaluator per vehicle: a design objective is exactly what ``assess`` reports for the same point.

Before issue 12 the tilt design evaluator and ``assess_tilt`` were two implementations whose P_CT differed
by up to 0.1 points; now both are :class:`railtune.metrics.tilt_evaluator.TiltEvaluator`. The design
evaluation keeps the first wave's numbers (the loop-metric searches and the grid are the design
evaluator's), checked against values written by commit 72c92ee.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from railtune.controllers.pid import PID
from railtune.controllers.published import TABLE4_CONTROLLERS
from railtune.controllers.registry import make_controller
from railtune.design.quarter_car import QuarterCarProblem, Variable
from railtune.design.tilt import CF_PROBLEMS
from railtune.metrics import assess_quarter_car, assess_tilt
from railtune.track import CurveProfile, LateralIrregularity

FIRST_WAVE = json.loads((Path(__file__).parent / "data" / "first-wave-tilt-design-metrics.json").read_text())


def _table4(cf: str) -> PID:
    return PID.from_transfer_function(*TABLE4_CONTROLLERS[cf])


@pytest.mark.parametrize("cf", list(CF_PROBLEMS))
def test_tilt_design_objective_and_constraints_equal_assess(cf):
    """At the printed Table 4 controller and at a perturbed point: the problem's objective and every
    constraint metric equal assess_tilt's number on the same scenario to 1e-9 relative."""
    pb = CF_PROBLEMS[cf]
    base = _table4(cf)
    for x in ([base.kp, base.ti, base.td], [0.9 * base.kp, 1.1 * base.ti, 0.95 * base.td]):
        got = pb.evaluate(np.array(x))
        assert got is not None
        ctrl = pb.controller(np.array(x))
        v = pb.vehicle
        m = assess_tilt(ctrl, v, CurveProfile(speed=v.speed), LateralIrregularity(speed=v.speed), pb.weighting,
                        dt=pb.dt).as_dict()
        m["gain_margin"] = 10.0 ** (m["gain_margin_db"] / 20.0)
        for key in [pb.objective, *(c.metric for c in pb.constraints)]:
            assert got[key] == pytest.approx(m[key], rel=1e-9), (cf, key)


@pytest.mark.parametrize("cf", list(CF_PROBLEMS))
def test_tilt_design_evaluation_is_the_first_waves(cf):
    """The redesign kept the design evaluation's numbers (so the re-optimised Table 4 gains stay put): every
    metric the first wave's design evaluator gave at the printed controller — the ITAE, IAE, P_CT, ride
    quality and margins the objectives and most constraints use are bitwise the same on the machine the
    reference was recorded on (an Intel x86-64). On another CPU NumPy's SIMD reductions sum the ~10⁴ samples of
    the time-domain integrals in another order: measured up to 7.4e-13 relative on an AMD EPYC (IAE of CF8),
    hence 2e-12. The peak searches (‖S‖∞, ‖W_δ T‖∞, ω_B) now refine in plain complex arithmetic, as the first
    wave's assess did, and ‖W_δ T‖∞ also refines the second and third grid maxima and checks ω → 0, ∞: equal
    to 1e-11."""
    ref = FIRST_WAVE[cf]
    got = CF_PROBLEMS[cf].metrics(np.array(ref["x"]))
    for key, value in ref["metrics"].items():
        rel = 1e-11 if key in ("sensitivity_peak", "robust_stability_peak", "bandwidth_rad_s") else 2e-12
        assert got[key] == pytest.approx(value, rel=rel, abs=0.0), (cf, key)


SKYHOOK_OPTIMA = [
    ("self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59, "zeta": 0.707}),
    ("skyhook", {"c_t": 190e3}),
    ("fo-skyhook", {"k_t": 42286.7, "n": 1.14}),
    ("fo-integrator-skyhook", {"k_t": 190e3, "n": 0.8, "w_fc": 1.5, "zeta": 0.707}),
    ("fo-self-zero-skyhook", {"k_t": 190e3, "n": 0.71, "w_fc": 2.02, "zeta": 0.62}),
    ("fo-self-zero-skyhook", {"k_t": 190e3, "n": 0.71, "w_fc": 2.02, "zeta": 0.62, "approx": "oustaloup"}),
]


@pytest.mark.parametrize("family, params", SKYHOOK_OPTIMA, ids=[f"{f}-{i}" for i, (f, _) in enumerate(SKYHOOK_OPTIMA)])
def test_quarter_car_design_objective_equals_assess(family, params):
    names = [k for k in params if k not in ("approx",)][:2]
    fixed = {k: v for k, v in params.items() if k not in names}
    problem = QuarterCarProblem(family, tuple(Variable(n, 0.5 * params[n], 2.0 * params[n]) for n in names), fixed,
                                routh_hurwitz=False)
    x = np.array([params[n] for n in names])
    got = problem.evaluate(x)
    ctrl = make_controller(family, params)
    m = assess_quarter_car(problem.vehicle, ctrl).as_dict()
    assert got is not None
    assert got["ride_quality_pct_g"] == pytest.approx(m["ride_quality_pct_g"], rel=1e-9)       # the objective
    lobes = got.get("deflection_lobes_mm")
    assert lobes is not None and math.isfinite(m["max_deflection_mm"])
    if getattr(ctrl, "is_rational", True):
        assert max(lobes) == pytest.approx(m["max_deflection_mm"], rel=1e-9)
    else:
        # exact fractional: the optimiser's constraint uses the first (cheaper) member of the converged
        # approximant sequence and assess the finer one; they differ by exactly assess's stated error estimate
        from railtune.metrics.fractional_exact import assess_exact

        _, diag = assess_exact(problem.vehicle, ctrl, problem.gradient, problem.irregularity)
        assert abs(max(lobes) - m["max_deflection_mm"]) <= diag.deflection_abs_error_mm * (1 + 1e-9) + 1e-12
