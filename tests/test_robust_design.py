"""Goal-based robust design (issue 15): goals, model sets, the robust problem and its solve.

The goal values are checked against what ``assess`` reports on each model (the spec layer's own point, built
independently of the model set), and the robust tilt design of issue 15 (P0–P4 × 45/58/65 m/s) is re-assessed
model by model: stable everywhere and every hard goal met.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

from railtune.design.goals import Goal, aggregate, check_goals, goal_metrics
from railtune.design.pareto import knee_index, non_dominated, pareto_front
from railtune.errors import ParameterError
from railtune.spec import assessment
from railtune.spec.robust import model_set, robust_problem
from railtune.studies.files import StudyFileError, parse_study, run_study
from railtune.studies.papers.tilt_pid_2017.robust import GOALS, MODELS, PID_BOX

TILT_GOALS, PID_VARIABLES, ISSUE_MODELS = list(GOALS), list(PID_BOX), MODELS


def _assessed(kind: str, family: str, values: dict) -> dict:
    d = assessment(kind, family, values).assess().as_dict()
    d["gain_margin"] = None if d.get("gain_margin_db") is None else 10.0 ** (d["gain_margin_db"] / 20.0)
    return d


# ---------------------------------------------------------------------------------------------- goals
def test_goal_library_lists_assessed_and_derived_metrics() -> None:
    tilt = goal_metrics("tilt")
    assert {"pct_standing", "gain_margin", "gain_margin_db", "robust_stability_peak", "n_mv", "disk_margin_alpha",
            "complementary_sensitivity_peak", "control_sensitivity_peak"} <= set(tilt)
    assert tilt["gain_margin"].better == "higher" and tilt["pct_standing"].unit == "%"
    assert {"ride_quality_pct_g", "max_deflection_mm", "sensitivity_peak"} <= set(goal_metrics("vertical"))
    assert "disk_margin_alpha" in goal_metrics("side-view") and "gain_margin" in goal_metrics("side-view")
    # every vertical vehicle's loop broken at its actuator (issue 15: the goal library on every vehicle)
    assert {"gain_margin", "phase_margin_deg", "disk_margin_alpha", "complementary_sensitivity_peak",
            "control_sensitivity_peak"} <= set(goal_metrics("vertical"))
    assert {"complementary_sensitivity_peak", "control_sensitivity_peak"} <= set(goal_metrics("side-view"))


@pytest.mark.parametrize(("goal", "path", "words"), [
    ({"metric": "pct_standin", "kind": "soft"}, "goals[1].metric", "pct_standing"),
    ({"metric": "sensitivity_peak", "upper": -1.0}, "goals[1].upper", "never below 0"),
    ({"metric": "pct_standing", "kind": "soft", "upper": 3.0}, "goals[1].upper", "no bound on a soft goal"),
    ({"metric": "pct_standing", "kind": "firm"}, "goals[1].kind", "hard"),
    ({"metric": "pct_standing", "aggregate": "median", "upper": 9.0}, "goals[1].aggregate", "worst"),
    ({"metric": "pct_standing", "kind": "soft", "weight": 0.0}, "goals[1].weight", "> 0"),
    ({"metric": "gain_margin"}, "goals[1].upper", "upper and/or lower"),
    ({"metric": "gain_margin", "lower": 2.0, "upper": 1.0}, "goals[1].lower", "<= upper"),
    ({"metric": "gain_margin", "lowr": 2.0}, "goals[1].lowr", "a goal key"),
])
def test_bad_goal_is_a_clear_error_naming_its_path(goal: dict, path: str, words: str) -> None:
    with pytest.raises(ParameterError) as e:
        check_goals([{"metric": "itae", "kind": "soft"}, goal], "tilt")
    assert str(e.value).startswith(path) and words in str(e.value)


def test_goals_need_an_objective_and_one_hard_goal_per_metric() -> None:
    with pytest.raises(ParameterError, match="at least one soft goal"):
        check_goals([{"metric": "gain_margin", "lower": 1.2}], "tilt")
    with pytest.raises(ParameterError, match="one hard goal per metric"):
        check_goals([{"metric": "itae", "kind": "soft"}, {"metric": "gain_margin", "lower": 1.2},
                     {"metric": "gain_margin", "lower": 1.4}], "tilt")
    with pytest.raises(ParameterError, match="non-empty list"):
        check_goals([], "tilt")


values_lists = st.lists(st.floats(0.0, 1e3, allow_nan=False), min_size=1, max_size=12)


@given(values_lists, st.floats(0.0, 1e3))
def test_worst_case_and_mean_aggregates(values: list[float], bound: float) -> None:
    low_better = Goal("sensitivity_peak", upper=bound).check("tilt")
    high_better = Goal("phase_margin_deg", lower=bound).check("tilt")
    assert low_better.combine(values) == max(values) and high_better.combine(values) == min(values)
    mean = Goal("sensitivity_peak", upper=bound, aggregate="mean").check("tilt")
    assert mean.combine(values) == pytest.approx(float(np.mean(values)))
    # the worst model has the smallest slack, and the aggregate goal is met exactly when every model meets it
    i = low_better.worst_index(values)
    assert low_better.slacks(np.array(values))[i] == min(low_better.slacks(np.array(values)))
    assert (low_better.slack(low_better.combine(values)) >= 0) == all(v <= bound for v in values)
    # an unstable model (NaN) is the worst, and the aggregate is undefined
    assert math.isnan(low_better.combine([*values, math.nan]))
    assert low_better.worst_index([*values, math.nan]) == len(values)


def test_soft_costs_sum_with_weights_and_signs() -> None:
    goals = check_goals([{"metric": "pct_standing", "kind": "soft", "weight": 2.0},
                         {"metric": "phase_margin_deg", "kind": "soft", "weight": 0.5, "aggregate": "mean"}], "tilt")
    out = aggregate(goals, [{"pct_standing": 10.0, "phase_margin_deg": 40.0},
                            {"pct_standing": 30.0, "phase_margin_deg": 60.0}])
    assert out["objective"] == pytest.approx(2.0 * 30.0 - 0.5 * 50.0)
    assert math.isinf(aggregate(goals, [{"pct_standing": 10.0, "phase_margin_deg": 40.0}, None])["objective"])


# ---------------------------------------------------------------------------------------------- model sets
def test_model_grid_factors_cases_and_seeded_draws() -> None:
    models = model_set("quarter-car", "skyhook", {"speed": 50.0}, {
        "speed": [50.0, 60.0], "factors": {"m": [0.8, 1.2]}, "cases": {"laden": {"m": 40e3}},
        "sample": {"n": 3, "seed": 7, "spread": {"k_s": 0.2}}})
    assert [m.name for m in models] == ["speed=50 m=x0.8", "speed=50 m=x1.2", "speed=60 m=x0.8", "speed=60 m=x1.2",
                                        "laden", "draw1", "draw2", "draw3"]
    base_m = assessment("quarter-car", "skyhook", {}).vehicle.m
    assert models[0].vehicle.m == pytest.approx(0.8 * base_m) and models[2].scenario.speed == 60.0
    assert models[4].vehicle.m == 40e3
    base_k = assessment("quarter-car", "skyhook", {}).vehicle.k_s
    draws = [m.vehicle.k_s for m in models[5:]]
    assert all(0.8 * base_k <= k <= 1.2 * base_k for k in draws) and len(set(draws)) == 3
    again = model_set("quarter-car", "skyhook", {"speed": 50.0},
                      {"sample": {"n": 3, "seed": 7, "spread": {"k_s": 0.2}}})
    assert [m.vehicle.k_s for m in again] == draws                       # the seed reproduces the draws
    other = model_set("quarter-car", "skyhook", {}, {"sample": {"n": 3, "seed": 8, "spread": {"k_s": 0.2}}})
    assert [m.vehicle.k_s for m in other] != draws
    assert [m.name for m in model_set("tilt", "pid", {}, None)] == ["nominal"]


@pytest.mark.parametrize(("models", "words"), [
    ({"speed": []}, "models.speed"),
    ({"speed": [45.0, -3.0]}, "models.speed"),
    ({"plant": ["P9"]}, "models.plant"),
    ({"kp": [0.1, 0.2]}, "models.kp"),
    ({"factors": {"m_v": [0.0]}}, "models.factors.m_v"),
    ({"sample": {"n": 4, "spread": {"m_v": 0.2}}}, "models.sample.seed"),
    ({"sample": {"n": 4, "seed": 1, "spread": {"m_v": 1.5}}}, "models.sample.spread.m_v"),
    ({"sample": {"n": 0, "seed": 1, "spread": {"m_v": 0.1}}}, "models.sample.n"),
])
def test_bad_model_set_is_a_clear_error(models: dict, words: str) -> None:
    with pytest.raises(ParameterError) as e:
        model_set("tilt", "pid", {}, models)
    assert str(e.value).startswith(words)


# ---------------------------------------------------------------------------------------------- the problem
def test_goal_values_equal_assess_on_every_model() -> None:
    models = {"plant": ["P0", "P2", "P3"], "speed": [45.0, 65.0]}
    pb = robust_problem("tilt", "pid", PID_VARIABLES, TILT_GOALS, models, fixed={"N": 1000.0})
    x = np.array([0.19, 0.21, 0.10])                  # a PID unstable on P3
    per_model, per_goal = pb.goal_table(x)
    for row in per_model.itertuples(index=False):
        values = {"kp": 0.19, "ti": 0.21, "td": 0.10, "N": 1000.0, "plant": row.plant, "speed": row.speed}
        ref = _assessed("tilt", "pid", values)
        assert row.stable == ref["stable"]
        for g in pb.goals:
            got = getattr(row, g.metric)
            assert (math.isnan(got) and ref[g.metric] is None) or got == pytest.approx(ref[g.metric], rel=1e-12)
    assert not per_model.set_index("model").loc["plant=P3 speed=45", "stable"]
    assert pb.evaluate(x) is None                      # unstable somewhere: infeasible, not an error
    assert set(per_goal["worst_model"]) == {"plant=P3 speed=45"} and not per_goal["met"].fillna(False).any()


def test_unbuildable_or_destabilising_points_are_infeasible() -> None:
    pb = robust_problem("tilt", "pid", PID_VARIABLES, TILT_GOALS, {"plant": ["P0", "P3"]}, fixed={"N": 1000.0})
    assert pb.evaluate([np.nan, 0.2, 0.1]) is None and pb.evaluate([0.1, 0.2]) is None
    assert pb.evaluate([2.0, 0.02, 0.005]) is None
    res = pb.solve(starts=np.array([[2.0, 0.02, 0.005]]), maxiter=3)   # an unstable start: no crash
    assert len(res.multistart.optima) == 1


def test_robust_problem_refuses_an_empty_set_and_a_foreign_variable() -> None:
    pb = robust_problem("tilt", "pid", PID_VARIABLES, TILT_GOALS, None)
    with pytest.raises(ParameterError, match="at least one model"):
        type(pb)(pb.family, pb.variables, pb.goals, ())
    with pytest.raises(ParameterError, match="variables.m_v"):
        robust_problem("tilt", "pid", [{"name": "m_v", "low": 1.0, "high": 2.0}], TILT_GOALS, None)


def test_robust_tilt_design_meets_every_goal_on_all_15_models() -> None:
    """Issue 15's demonstration problem, one start: the design is re-assessed on each model independently."""
    pb = robust_problem("tilt", "pid", PID_VARIABLES, TILT_GOALS, ISSUE_MODELS, fixed={"N": 1000.0})
    assert len(pb.models) == 15
    res = pb.solve(n_starts=1, seed=0)
    assert res.best is not None and res.best.feasible
    params = res.params
    worst = -math.inf
    for m in pb.models:
        ref = _assessed("tilt", "pid", {**params, **m.values})
        assert ref["stable"], m.name
        for g in pb.hard_goals:
            assert g.slack(ref[g.metric]) >= -1e-6 * max(1.0, abs(ref[g.metric])), (m.name, g.label, ref[g.metric])
        worst = max(worst, ref["pct_standing"])
    assert res.best.objective == pytest.approx(worst, rel=1e-9)
    _, per_goal = res.goal_table()
    assert per_goal.loc[per_goal["kind"] == "hard", "met"].all()


# ---------------------------------------------------------------------------------------------- study files
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "studies" / "tilt-robust-pid.toml"


def _study(design: str) -> str:
    return f"""[study]
name = "robust"
kind = "tilt"

[design]
family = "pid"
{design}

[design.variables.kp]
low = 0.02
high = 2.0
"""


@pytest.mark.parametrize(("design", "path", "words"), [
    ('[[design.goals]]\nmetric = "pct_standin"\nkind = "soft"', "design.goals[0].metric", "pct_standing"),
    ('[[design.goals]]\nmetric = "itae"\nkind = "soft"\n[[design.goals]]\nmetric = "sensitivity_peak"\nupper = -2.0',
     "design.goals[1].upper", "never below 0"),
    ('objective = "itae"\n[[design.goals]]\nmetric = "itae"\nkind = "soft"', "design.objective", "no objective"),
    ('objective = "itae"\n[design.models]\nspeed = [45.0]', "design.goals", "[[design.goals]] with"),
    ('[[design.goals]]\nmetric = "itae"\nkind = "soft"\n[design.models]\nspeed = []', "design.models.speed",
     "non-empty list"),
    ('[[design.goals]]\nmetric = "itae"\nkind = "soft"\n[design.models]\nplant = ["P7"]', "design.models.plant", "P0"),
])
def test_bad_goal_or_model_in_a_study_file_names_its_key_path(design: str, path: str, words: str) -> None:
    with pytest.raises(StudyFileError) as e:
        parse_study(_study(design), "robust.toml")
    problem = next(p for p in e.value.problems if p.path == path)
    assert words in str(problem) and problem.line is not None, str(e.value)


def test_robust_study_file_writes_design_goals_models_and_verdicts(tmp_path) -> None:
    files = run_study(parse_study(EXAMPLE.read_text(encoding="utf-8"), EXAMPLE.name), tmp_path, quick=True)
    names = {f.name for f in files}
    assert {"design.csv", "goals.csv", "models.csv", "verdicts.csv", "optima.csv", "robustness.csv"} <= names
    goals = pd.read_csv(next(f for f in files if f.name == "goals.csv"))
    assert goals.loc[goals["kind"] == "hard", "met"].all()
    models = pd.read_csv(next(f for f in files if f.name == "models.csv"))
    assert len(models) == 15 and models["stable"].all() and models["met"].all()
    verdicts = pd.read_csv(next(f for f in files if f.name == "verdicts.csv"))
    assert set(verdicts["controller"]) == {"cf7", "cf8", "design"}
    design = pd.read_csv(next(f for f in files if f.name == "design.csv")).set_index("parameter")["value"]
    # the design row of the verdicts is the goal table of the design: the same numbers
    mine = verdicts[verdicts["controller"] == "design"].reset_index(drop=True)
    assert np.allclose(mine["pct_standing"], models["pct_standing"], rtol=1e-9)
    ref = _assessed("tilt", "pid", {**design.to_dict(), "plant": "P4", "speed": 65.0})
    assert models.iloc[-1]["pct_standing"] == pytest.approx(ref["pct_standing"], rel=1e-8)


# ---------------------------------------------------------------------------------------------- Pareto fronts
SKYHOOK = [{"name": "c_t", "low": 2e3, "high": 4e5}, {"name": "w_fc", "low": 0.1, "high": 5.0},
           {"name": "zeta", "low": 0.3, "high": 1.0}]
FRONT_GOALS = [{"metric": "ride_quality_pct_g", "kind": "soft"}, {"metric": "ride_quality_pct_g", "upper": 5.0},
               {"metric": "max_deflection_mm", "upper": 100.0}]


@given(st.lists(st.tuples(st.floats(0, 10), st.floats(0, 10)), min_size=1, max_size=30))
def test_non_dominated_mask(points: list[tuple[float, float]]) -> None:
    v = np.array(points, float)
    keep = non_dominated(v)
    for i in range(len(v)):
        dominated = any(np.all(v[j] <= v[i]) and np.any(v[j] < v[i]) for j in range(len(v)))
        assert keep[i] == (not dominated)


def test_knee_of_an_l_shaped_front_is_its_corner() -> None:
    front = np.array([[0.0, 10.0], [0.2, 2.0], [1.0, 1.0], [5.0, 0.5], [10.0, 0.0]])
    assert knee_index(front) == 2 and knee_index(front[:2]) is None


def test_batched_models_equal_single_points() -> None:
    pb = robust_problem("quarter-car", "self-zero-skyhook", SKYHOOK, FRONT_GOALS,
                        {"factors": {"m": [0.8, 1.2], "k_s": [0.8, 1.0]}})
    assert pb._batch_columns() is not None
    x = [79.61e3, 1.59, 0.707]
    for model, got in zip(pb.models, pb.model_metrics(x)):
        ref = _assessed("quarter-car", "self-zero-skyhook", {"c_t": x[0], "w_fc": x[1], "zeta": x[2], **model.values})
        for k in ("ride_quality_pct_g", "max_deflection_mm"):
            assert got[k] == pytest.approx(ref[k], rel=1e-9), (model.name, k)


def test_pareto_front_is_reproducible_feasible_and_non_dominated() -> None:
    pb = robust_problem("quarter-car", "self-zero-skyhook", SKYHOOK, FRONT_GOALS, None)
    objectives = [{"metric": "ride_quality_pct_g"}, {"metric": "max_deflection_mm"}]
    a = pareto_front(pb, objectives, n_points=5, seed=3, quick=True)
    b = pareto_front(pb, objectives, n_points=5, seed=3, quick=True)
    assert a.points.to_csv(index=False) == b.points.to_csv(index=False)          # byte-identical with the seed
    front = a.front
    assert len(front) >= 5 and front["knee"].sum() == 1
    rq, d = front["worst:ride_quality_pct_g"].to_numpy(), front["worst:max_deflection_mm"].to_numpy()
    assert np.all(np.diff(rq) > 0) and np.all(np.diff(d) < 0)                       # a trade-off: sorted both ways
    assert np.all(rq <= 5.0 + 1e-6) and np.all(d <= 100.0 + 1e-6)                   # the hard goals hold
    for _, p in a.points.dropna(subset=["epsilon:worst:max_deflection_mm"]).iterrows():
        if p["solve_feasible"]:
            assert p["worst:max_deflection_mm"] <= p["epsilon:worst:max_deflection_mm"] * (1 + 1e-6)


def test_bad_front_objectives_are_clear_errors() -> None:
    pb = robust_problem("quarter-car", "self-zero-skyhook", SKYHOOK, FRONT_GOALS, None)
    with pytest.raises(ParameterError, match="two or three objectives"):
        pareto_front(pb, [{"metric": "ride_quality_pct_g"}])
    with pytest.raises(ParameterError, match="objectives\\[1\\].metric"):
        pareto_front(pb, [{"metric": "ride_quality_pct_g"}, {"metric": "deflection"}])
    with pytest.raises(ParameterError, match="distinct"):
        pareto_front(pb, [{"metric": "ride_quality_pct_g"}, {"metric": "ride_quality_pct_g"}])


def test_robust_front_study_file_quick(tmp_path) -> None:
    path = EXAMPLE.parent / "skyhook-robust-front.toml"
    files = run_study(parse_study(path.read_text(encoding="utf-8"), path.name), tmp_path, quick=True)
    names = {f.name for f in files}
    assert {"front.csv", "front.png", "goals.csv", "models.csv", "design.csv"} <= names
    front = pd.read_csv(next(f for f in files if f.name == "front.csv"))
    assert front["knee"].sum() == 1 and (front["feasible"] & ~front["dominated"]).sum() >= 3
    models = pd.read_csv(next(f for f in files if f.name == "models.csv"))
    assert len(models) == 9 and models["met"].all()


def test_side_view_goals_include_the_multiloop_disk_margin_and_equal_assess() -> None:
    goals = [{"metric": "ride_quality_pct_g", "kind": "soft"}, {"metric": "disk_margin_multiloop_alpha", "lower": 0.3},
             {"metric": "gain_margin", "lower": 1.5}]
    pb = robust_problem("side-view", "self-zero-skyhook", [{"name": "c_t", "low": 1e4, "high": 3e5}], goals,
                        {"factors": {"m_c": [0.9, 1.1]}}, fixed={"w_fc": 1.5})
    per_model, _ = pb.goal_table([60e3])
    for row in per_model.itertuples(index=False):
        ref = _assessed("side-view", "self-zero-skyhook", {"c_t": 60e3, "w_fc": 1.5, "m_c": row.m_c})
        assert row.disk_margin_multiloop_alpha == pytest.approx(ref["disk_margin_multiloop_alpha"], rel=1e-12)
        assert row.ride_quality_pct_g == pytest.approx(ref["ride_quality_pct_g"], rel=1e-12)
        assert row.disk_margin_multiloop_alpha <= ref["disk_margin_alpha"] * (1 + 1e-9)


def test_three_objective_front_on_a_grid() -> None:
    pb = robust_problem("quarter-car", "self-zero-skyhook", SKYHOOK, FRONT_GOALS, None)
    fr = pareto_front(pb, [{"metric": "ride_quality_pct_g"}, {"metric": "max_deflection_mm"},
                           {"metric": "min_damping_pct"}], n_points=3, seed=0, quick=True)
    eps = fr.points.dropna(subset=["epsilon:worst:max_deflection_mm"])
    assert len(fr.objectives) == 3 and fr.objectives[2].better == "higher"
    assert len(eps) >= 1 and eps["epsilon:worst:min_damping_pct"].notna().all()
    for _, p in eps[eps["solve_feasible"]].iterrows():    # every ε-bound held, damping's as a lower bound
        assert p["worst:max_deflection_mm"] <= p["epsilon:worst:max_deflection_mm"] * (1 + 1e-6)
        assert p["worst:min_damping_pct"] >= p["epsilon:worst:min_damping_pct"] * (1 - 1e-6)
    f = fr.front
    assert fr.points["knee"].sum() <= 1 and len(f) >= 3
    values = np.column_stack([f["worst:ride_quality_pct_g"], f["worst:max_deflection_mm"], -f["worst:min_damping_pct"]])
    assert non_dominated(values).all()
