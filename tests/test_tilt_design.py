"""Tilt PID design by constrained optimisation (railtune.design.tilt; tilt-pid-2017 §4, Table 3)."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from railtune.controllers.pid import PID
from railtune.design.multistart import Constraint
from railtune.design.quarter_car import Variable
from railtune.design.tilt import (
    CF_PROBLEMS,
    DESIGN_METRICS,
    TiltDesignProblem,
    TiltEvaluator,
    as_loop_plant,
    cf_problem,
    itae_iae,
    zn_start,
)
from railtune.errors import ParameterError
from railtune.metrics.tilt import assess_tilt
from railtune.models.tilt import TiltEndView, tilt_design_plant, tilt_design_plant_zpk
from railtune.studies.papers.tilt_pid_2017.data import TABLE4_CONTROLLERS
from railtune.studies.papers.tilt_pid_2017.design import paper_pid
from railtune.studies.papers.tilt_pid_2017.independent import independent_constraint_metrics
from railtune.track.curve import CurveProfile
from railtune.track.lateral import LateralIrregularity


@pytest.fixture(scope="module")
def designs():
    """Every Table 3 problem solved in quick mode from two seeded starts."""
    return {name: pb.solve(n_starts=2, seed=1, quick=True) for name, pb in CF_PROBLEMS.items()}


def _independent(ctrl) -> dict[str, float]:
    """Constraint metrics by python-control + SciPy (not railtune's evaluator), P_CT by assess."""
    ind = independent_constraint_metrics(ctrl)
    assert ind["closed_loop_stable"]
    m = assess_tilt(ctrl)
    return {**ind, "pct_standing": m.pct_standing}


@pytest.mark.parametrize("name", ["CF1", "CF4", "CF7", "CF8"])
def test_independent_check_agrees_with_assess(name):
    """The scorecard's independent route (python-control margins and peaks, interconnect + Simpson ride
    quality) against railtune's evaluator at the paper's controllers: two implementations, one answer."""
    ctrl = paper_pid(name)
    ind = independent_constraint_metrics(ctrl)
    ours = assess_tilt(ctrl).as_dict()
    for key in ("gain_margin_db", "phase_margin_deg", "sensitivity_peak", "robust_stability_peak",
                "ride_quality_pct_g", "ride_quality_degradation_pct"):
        assert ind[key] == pytest.approx(ours[key], rel=1e-7), key


@pytest.mark.parametrize("name", list(CF_PROBLEMS))
def test_cf_design_satisfies_its_constraints(designs, name):
    res = designs[name]
    assert res.best is not None and res.best.feasible
    ind = _independent(res.controller)
    for c in res.problem.constraints:
        v = ind[c.metric]
        assert c.slack(v) >= -1e-4 * max(1.0, abs(v)), (name, c, v)
    if res.problem.objective == "pct_standing":     # the design objective is what assess reports
        assert res.best.objective == pytest.approx(ind["pct_standing"], rel=1e-9)


def test_cf_problems_are_table3():
    obj = {k: p.objective for k, p in CF_PROBLEMS.items()}
    assert obj == {"CF1": "itae", "CF2": "iae", "CF3": "itae", "CF4": "itae", "CF5": "itae",
                   "CF6": "pct_standing", "CF7": "pct_standing", "CF8": "pct_standing"}
    cons = {k: {(c.metric, c.lower, c.upper) for c in p.constraints} for k, p in CF_PROBLEMS.items()}
    rqd = ("ride_quality_degradation_pct", None, 7.5)
    assert cons["CF1"] == cons["CF2"] == {("gain_margin", 1.2, None), ("phase_margin_deg", 20.0, None)}
    assert cons["CF3"] == {rqd}
    assert cons["CF4"] == {("gain_margin", 1.45, None), ("phase_margin_deg", 45.0, None)}
    assert cons["CF5"] == cons["CF6"] == cons["CF4"] | {rqd}
    assert cons["CF7"] == {rqd, ("sensitivity_peak", None, 2.0)}
    assert cons["CF8"] == cons["CF7"] | {("robust_stability_peak", None, 1.0)}
    assert {(c.metric, c.upper) for c in cf_problem("CF7", rqd_limit=13.0).constraints} >= {
        ("ride_quality_degradation_pct", 13.0)}


@pytest.mark.parametrize("kwargs, name", [
    ({"objective": "ise"}, "objective"),
    ({"objective": "itae", "constraints": (Constraint("overshoot", upper=1.0),)}, "constraint[overshoot]"),
    ({"objective": "itae", "controller_family": "lead-lag"}, "controller_family"),
    ({"objective": "itae", "variables": (Variable("kp", 1e-3, 1.0), Variable("tau", 0.1, 1.0))}, "variable[tau]"),
    ({"objective": "itae", "variables": (Variable("kp", 0.0, 1.0), Variable("ti", 0.1, 1.0))}, "variable[kp].low"),
    ({"objective": "itae", "constraints": (Constraint("gain_margin", lower=2.0, upper=1.0),)},
     "constraint[gain_margin]"),
])
def test_bad_problems_raise_naming_the_item(kwargs, name):
    with pytest.raises(ParameterError) as err:
        TiltDesignProblem(**kwargs)
    assert err.value.name == name


def test_infeasible_bounds_raise():
    with pytest.raises(ParameterError, match="kp.bounds"):
        Variable("kp", 1.0, 0.5)


def test_unstable_candidate_is_infeasible_not_an_error():
    pb = CF_PROBLEMS["CF8"]
    assert pb.evaluate([0.9, 0.005, 0.001]) is None            # far above the ultimate gain
    assert pb.evaluate([np.nan, 0.1, 0.1]) is None
    m = pb.metrics([0.08, 0.09, 0.3])
    assert m is not None and set(m) == set(DESIGN_METRICS)


def test_starts_seeded_reproducible_and_in_the_paper_box():
    pb = CF_PROBLEMS["CF1"]
    x0 = pb.reference_x()
    zn = zn_start()
    assert x0 == pytest.approx([zn.kp, zn.ti, zn.td])
    assert zn.kp == pytest.approx(0.6 * 0.3243, rel=1e-3)
    a, b, c = pb.starts(5, seed=3), pb.starts(5, seed=3), pb.starts(5, seed=4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.all(a >= 0.01 * x0 - 1e-12) and np.all(a <= 2.0 * x0 + 1e-12)
    assert all(pb.evaluate(x) is not None for x in a)          # unstable draws are skipped
    r1 = pb.solve(starts=a[:1], quick=True)
    r2 = pb.solve(starts=a[:1], quick=True)
    np.testing.assert_array_equal(r1.x, r2.x)


def test_evaluator_agrees_with_assess_tilt():
    ev = CF_PROBLEMS["CF1"].evaluator()
    for name in ("Z-N PID (De-tuned)", "CF4", "CF8"):
        c = PID.from_transfer_function(*TABLE4_CONTROLLERS[name])
        m = ev.metrics(c)
        a = assess_tilt(c)
        assert m["ride_quality_degradation_pct"] == pytest.approx(a.ride_quality_degradation_pct, abs=1e-6)
        assert m["gain_margin_db"] == pytest.approx(a.gain_margin_db, abs=1e-6)
        assert m["phase_margin_deg"] == pytest.approx(a.phase_margin_deg, abs=1e-6)
        assert m["sensitivity_peak"] == pytest.approx(a.sensitivity_peak, rel=1e-6)
        assert m["robust_stability_peak"] == pytest.approx(a.robust_stability_peak, rel=1e-6)
        assert m["peak_lateral_accel_pct_g"] == pytest.approx(a.peak_lateral_accel_pct_g, rel=1e-4)
        assert m["pct_standing"] == pytest.approx(a.pct_standing, abs=0.1)


def test_itae_iae_exact_for_piecewise_linear():
    t = np.linspace(0.0, 2.0, 5)
    e = 1.0 - t                                       # crosses zero at t = 1 (a sample) — and between samples
    itae, iae = itae_iae(t, e)
    assert iae == pytest.approx(1.0)
    assert itae == pytest.approx(1.0)                # ∫0^2 t|1 − t| dt = 1/6 + 5/6
    t = np.array([0.0, 0.3, 1.7])
    e = np.array([1.0, 0.7, -0.7])
    assert itae_iae(t, e)[1] == pytest.approx(0.5 + 0.5 * 0.7 * 0.7)


def test_itae_converges_with_the_time_step():
    c = PID.from_transfer_function(*TABLE4_CONTROLLERS["CF7"])
    vals = [TiltEvaluator(TiltEndView(), CurveProfile(), LateralIrregularity(), dt=dt).metrics(c, ("curve",))
            for dt in (0.005, 0.00125)]
    assert vals[0]["itae"] == pytest.approx(vals[1]["itae"], rel=1e-5)
    assert vals[0]["iae"] == pytest.approx(vals[1]["iae"], rel=1e-5)
    assert vals[0]["pct_standing"] == pytest.approx(vals[1]["pct_standing"], abs=0.01)


def test_problem_is_picklable_and_pure():
    pb = CF_PROBLEMS["CF7"]
    x = [0.1, 0.15, 0.15]
    m = pb.evaluate(x)
    pb2 = pickle.loads(pickle.dumps(pb))
    assert pb2.evaluate(x) == m
    assert pb.evaluate(x) == m


def test_any_siso_plant_for_the_loop_metrics():
    control = pytest.importorskip("control")
    z, p, k = tilt_design_plant_zpk()
    x = [0.08, 0.09, 0.3]
    ref = TiltDesignProblem("pct_standing", (Constraint("sensitivity_peak", upper=2.0),)).metrics(x)
    for plant in ((z, p, k), tilt_design_plant(), tilt_design_plant().to_control()):
        m = TiltDesignProblem("pct_standing", (Constraint("sensitivity_peak", upper=2.0),), plant=plant).metrics(x)
        for key in ("gain_margin", "phase_margin_deg", "sensitivity_peak", "robust_stability_peak"):
            assert m[key] == pytest.approx(ref[key], rel=1e-6), (type(plant), key)
    assert as_loop_plant(control.tf([1.0], [1.0, 1.0])).ss.nstates == 1
    with pytest.raises(ParameterError):
        as_loop_plant(tilt_design_plant().to_control() * control.tf([[[1.0]], [[1.0]]], [[[1.0]], [[1.0]]]))


def test_quick_design_beats_or_matches_paper_where_paper_is_feasible(designs):
    # CF4: the paper's controller sits on the GM bound (1.449 < 1.45); our optimum is at least as good
    pb = CF_PROBLEMS["CF4"]
    p = PID.from_transfer_function(*TABLE4_CONTROLLERS["CF4"])
    paper = pb.metrics([p.kp, p.ti, p.td])
    assert designs["CF4"].best.objective <= paper["itae"] * 1.001
    assert math.isfinite(designs["CF4"].elapsed_s)


def test_design_evaluator_on_rounded_corners_with_theta0_ddot_equals_assess_tilt():
    """Table 5's scenario (θ̈0 kept, corners rounded) reaches the optimiser: its curve metrics are
    assess_tilt's on the same scenario (not the sharp trapezoid of the aligned fast path)."""
    from railtune.studies.papers.tilt_pid_2017.config import TABLE5_CORNER_ROUNDING_M
    from railtune.studies.papers.tilt_pid_2017.design import paper_pid

    veh, cur = TiltEndView(include_theta0_ddot=True), CurveProfile(corner_rounding_m=TABLE5_CORNER_ROUNDING_M)
    ev = TiltDesignProblem("pct_standing", vehicle=veh, curve=cur).evaluator()
    sharp = TiltDesignProblem("pct_standing").evaluator()
    for name in ("CF7", "Z-N PID (De-tuned)"):
        k = paper_pid(name)
        m, ref = ev.metrics(k), assess_tilt(k, veh, cur)
        for key in ("pct_standing", "peak_jerk_pct_g_s", "peak_lateral_accel_pct_g"):
            assert m[key] == pytest.approx(getattr(ref, key), rel=1e-4), (name, key)
        assert abs(sharp.metrics(k)["pct_standing"] - m["pct_standing"]) > 0.5     # the scenario matters
