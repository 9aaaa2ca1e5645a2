"""Table 5 (tilt-pid-2017) on the full end-view model: sign convention, exactness, agreement, ranking.

Two curving scenarios (per cell 100 (ours/paper − 1), columns peak accel / roll-gyro peak / jerk /
P_CT standing / seated):

* ``assess_tilt`` defaults — sharp linear transitions, θ̈0 terms left out: Z-N rows +1.1/−7.5/−5.4/−2.0/−2.2
  and +0.7/−0.7/+3.4/+1.4/+2.0 %; CF rows accel −6.8 … +11.0, roll −12.6 … +3.5, jerk −9.7 … +23.8,
  P_CT standing −13.3 … +14.4, seated −12.0 … +18.1 %: fast and slow controllers err in opposite directions.
  (The roll peak is the largest sample: a parabola through samples straddling the jump of θ̇0 at a corner
  used to add ~0.005 rad/s.)
* the study's scenario (``StudyConfig``: θ̈0 kept, corners rounded over 29 m = 0.5 s) — Z-N rows
  +1.9/+7.5/−2.8/+2.1/+1.0 and +3.6/+2.6/−1.8/+2.9/+2.2 %; CF rows accel +3.6 … +5.3, roll −0.2 … +7.0,
  jerk −8.8 … +0.8, P_CT standing +1.2 … +5.1, seated −0.3 … +4.7 %.

r.m.s. deviations (run window, 100+145+710+145+100 m) are 13–21 % (accel) and 15–38 % (roll) below the
paper: layout/window dependent (not printed).
"""

import time

import numpy as np
import pytest
from scipy.stats import spearmanr

from railtune.controllers.pid import PID
from railtune.errors import ParameterError
from railtune.lti import pwl_response
from railtune.lti.timeresp import modal_form
from railtune.metrics.tilt import (
    TILT_METRIC_KEYS,
    assess_tilt,
    ride_quality_realisations,
    tilt_closed_loop,
    uniform_pwl_response,
)
from railtune.models.tilt import TiltEndView, tilt_loop_metrics
from railtune.studies.papers.tilt_pid_2017.data import TABLE4_CONTROLLERS, TABLE5, TABLE5_NONTILTING_RQ_PCT_G
from railtune.track.curve import CurveProfile
from railtune.track.lateral import LateralIrregularity

PIDS = {name: PID.from_transfer_function(num, den) for name, (num, den) in TABLE4_CONTROLLERS.items()}
ZN = ("Z-N PID (Original)", "Z-N PID (De-tuned)")
CF = tuple(n for n in PIDS if n not in ZN)


@pytest.fixture(scope="module")
def metrics():
    return {name: assess_tilt(pid) for name, pid in PIDS.items()}


def dev(ours, paper):
    return ours / paper - 1.0


def test_sign_convention_tilts_inwards():
    curve = CurveProfile(steady_m=20_000.0)               # long steady curve: settled
    loop = tilt_closed_loop(PIDS["CF6"])
    passive = tilt_closed_loop(None)
    tk, uk = curve.input_knots(loop.inputs)
    t_steady = np.array([0.5 * (curve.entry_end + curve.exit_start)])
    y = pwl_response(loop, tk, uk, t_steady)[0][0]
    y0 = pwl_response(passive, tk, uk, t_steady)[0][0]
    acc = loop.output_index("accel_passenger")
    a_cd = curve.cant_deficiency_accel
    assert y[loop.output_index("delta_ti")] > 0.0 and y[loop.output_index("theta_v")] > 0.0
    # 60 % compensation incl. suspension roll-out: 40.07 % (the reference file says 40.4 %)
    assert y[acc] / a_cd == pytest.approx(0.4007, abs=0.001)
    assert y0[acc] > a_cd                                           # non-tilting: full deficiency + roll-out
    assert abs(y[loop.output_index("y_ecd")]) < 1e-6                 # integral action nulls y_ecd


def test_uniform_modal_response_equals_foh():
    curve = CurveProfile()
    loop = tilt_closed_loop(PIDS["Z-N PID (De-tuned)"])
    tk, uk = curve.input_knots(loop.inputs)
    h, n = 0.01, 2100
    rows = [loop.output_index("accel_passenger"), loop.output_index("roll_gyro")]
    fast = uniform_pwl_response(modal_form(loop), tk, uk, h, n, rows)
    t = np.arange(n) * h
    ref = pwl_response(loop, tk, uk, t[::37])[0][:, rows]
    assert np.allclose(fast[::37], ref, rtol=0, atol=1e-9 * np.abs(ref).max(axis=0))


def test_contract_keys_and_loop_metrics(metrics):
    m = metrics["CF6"]
    # n_mv: issue 14, the loop goals: issue 15, after the contract
    assert tuple(m.as_dict()) == (*TILT_METRIC_KEYS, "n_mv", "disk_margin_alpha", "complementary_sensitivity_peak",
                                  "control_sensitivity_peak") and m.stable
    lm = tilt_loop_metrics(PIDS["CF6"])
    for k in ("gain_margin_db", "phase_margin_deg", "bandwidth_rad_s", "sensitivity_peak", "robust_stability_peak"):
        assert m.as_dict()[k] == pytest.approx(lm[k], rel=1e-6)


@pytest.mark.parametrize("name", ZN)
def test_zn_rows_within_a_few_per_cent(metrics, name):
    d, p = metrics[name].as_dict(), TABLE5[name]
    for key in ("peak_lateral_accel_pct_g", "pct_standing", "pct_seated"):
        assert abs(dev(d[key], p[key])) < 0.03, key
    assert abs(dev(d["peak_roll_rate_rad_s"], p["peak_roll_rate_rad_s"])) < 0.08     # sharp corners: −7.5 %
    assert abs(dev(d["peak_jerk_pct_g_s"], p["peak_jerk_pct_g_s"])) < 0.06


@pytest.mark.parametrize("name", CF)
def test_cf_rows_within_reconstruction_tolerance(metrics, name):
    d, p = metrics[name].as_dict(), TABLE5[name]
    assert abs(dev(d["peak_lateral_accel_pct_g"], p["peak_lateral_accel_pct_g"])) < 0.12
    assert abs(dev(d["peak_roll_rate_rad_s"], p["peak_roll_rate_rad_s"])) < 0.13
    assert abs(dev(d["pct_standing"], p["pct_standing"])) < 0.15
    assert abs(dev(d["pct_seated"], p["pct_seated"])) < 0.19
    assert abs(dev(d["peak_jerk_pct_g_s"], p["peak_jerk_pct_g_s"])) < 0.25


@pytest.fixture(scope="module")
def study_metrics():
    from railtune.studies.papers.tilt_pid_2017.config import StudyConfig

    cfg = StudyConfig()
    return {name: assess_tilt(pid, cfg.vehicle, cfg.curve) for name, pid in PIDS.items()}


@pytest.mark.parametrize("name", list(PIDS))
def test_study_scenario_reproduces_every_row(study_metrics, name):
    """θ̈0 kept and corners rounded (the study's scenario): peak accel, jerk and P_CT of every row within 10 %
    (Z-N rows within 4 %), roll-gyro peaks within 8 % (Z-N original +7.5 %: a scorecard mismatch at 5 %)."""
    d, p = study_metrics[name].as_dict(), TABLE5[name]
    lim = 0.04 if name in ZN else 0.10
    for key in ("peak_lateral_accel_pct_g", "peak_jerk_pct_g_s", "pct_standing", "pct_seated"):
        assert abs(dev(d[key], p[key])) < lim, key
    assert abs(dev(d["peak_roll_rate_rad_s"], p["peak_roll_rate_rad_s"])) < 0.08


def test_study_scenario_removes_the_fast_slow_split(metrics, study_metrics):
    """Sharp corners: CF1/CF3 (slow) too low and CF4–CF8 (fast) too high; rounded with θ̈0: one sign."""
    jerk = {n: dev(metrics[n].peak_jerk_pct_g_s, TABLE5[n]["peak_jerk_pct_g_s"]) for n in CF}
    pct = {n: dev(study_metrics[n].pct_standing, TABLE5[n]["pct_standing"]) for n in CF}
    assert min(jerk.values()) < -0.09 and max(jerk.values()) > 0.2
    assert all(v > 0 for v in pct.values())


def test_rms_deviations_below_paper_by_layout_dependent_factor(metrics):
    """Run-window r.m.s. values are 0.79–0.87 (accel) and 0.6–0.85 (roll) of the paper's (layout unknown)."""
    for name in PIDS:
        d, p = metrics[name].as_dict(), TABLE5[name]
        assert 0.75 < d["rms_lateral_deviation_pct_g"] / p["rms_lateral_deviation_pct_g"] < 0.9
        assert 0.55 < d["rms_roll_deviation_rad_s"] / p["rms_roll_deviation_rad_s"] < 0.9
    # the ordering of the best deterministic controllers agrees: CF1/CF2 track best, Z-N original worst
    acc = {n: metrics[n].rms_lateral_deviation_pct_g for n in PIDS}
    assert min(acc, key=acc.get) in ("CF1", "CF2") and max(acc, key=acc.get) == "Z-N PID (Original)"


def test_nontilting_ride_quality_against_footnote(metrics):
    rq0 = metrics["CF6"].details["ride_quality_nontilting_pct_g"]
    assert rq0 == pytest.approx(1.917, abs=5e-4)                   # exact, B_y at c.o.g.
    assert rq0 / TABLE5_NONTILTING_RQ_PCT_G == pytest.approx(0.673, abs=0.002)   # paper 2.848: unreproducible


def test_degradation_ranking_matches_paper(metrics):
    ours = [metrics[n].ride_quality_degradation_pct for n in PIDS]
    paper = [TABLE5[n]["ride_quality_degradation_pct"] for n in PIDS]
    rho = spearmanr(ours, paper).statistic
    assert rho >= 0.9
    rqd = dict(zip(PIDS, ours))
    assert rqd["Z-N PID (Original)"] < 0 < rqd["Z-N PID (De-tuned)"] == sorted(ours)[1]
    assert {max(rqd, key=rqd.get), sorted(rqd, key=rqd.get)[-2]} == {"CF1", "CF2"}
    assert sorted(rqd, key=rqd.get)[-3] == "CF4"
    assert min(("CF3", "CF4", "CF5", "CF6", "CF7", "CF8"), key=rqd.get) == "CF8"
    # exact spectral degradations are 1.3–2.6× the paper's single-run values where those are > 5 %
    for n in PIDS:
        if TABLE5[n]["ride_quality_degradation_pct"] > 5.0:
            assert 1.3 < rqd[n] / TABLE5[n]["ride_quality_degradation_pct"] < 2.6


def test_single_run_statistics_cover_the_paper():
    r = ride_quality_realisations(PIDS["CF1"], seeds=range(12))
    assert r.std_degradation_pct > 3.0
    # the paper's single-run value is a plausible draw (within 2 s.d. of the single-run mean)
    assert abs(TABLE5["CF1"]["ride_quality_degradation_pct"] - r.mean_degradation_pct) < 2 * r.std_degradation_pct
    exact = assess_tilt(PIDS["CF1"]).ride_quality_degradation_pct
    assert abs(r.mean_degradation_pct - exact) < 3 * r.std_degradation_pct / np.sqrt(len(r.seeds)) + 2.0
    assert ride_quality_realisations(PIDS["CF1"], seeds=[5]).degradation_pct[0] == pytest.approx(
        ride_quality_realisations(PIDS["CF1"], seeds=[5, 6]).degradation_pct[0])


def test_unstable_loop_gives_none_not_exception():
    m = assess_tilt(PID(kp=2.0, ti=0.2, td=0.1))
    assert m.stable is False
    d = m.as_dict()
    assert all(d[k] is None for k in TILT_METRIC_KEYS if k != "stable")


def test_inconsistent_inputs_raise():
    with pytest.raises(ParameterError, match="curve.speed"):
        assess_tilt(PIDS["CF6"], curve=CurveProfile(speed=45.0))
    with pytest.raises(ParameterError, match="irregularity.speed"):
        assess_tilt(PIDS["CF6"], irregularity=LateralIrregularity(speed=45.0))
    with pytest.raises(ParameterError, match="transition"):
        assess_tilt(PIDS["CF6"], transition="middle")
    with pytest.raises(ParameterError, match="controller"):
        assess_tilt("pid")


def test_other_speed_and_perturbed_plant_run():
    slow = assess_tilt(PIDS["CF6"], vehicle=TiltEndView(speed=45.0))
    assert slow.stable and slow.peak_lateral_accel_pct_g < assess_tilt(PIDS["CF6"]).peak_lateral_accel_pct_g
    p1 = assess_tilt(PIDS["CF6"], vehicle=TiltEndView().perturbed(body_mass_factor=1.2))
    assert p1.stable and p1.details["loop_plant"].startswith("model")


def test_design_point_under_100_ms():
    pid = PIDS["CF7"]
    assess_tilt(pid)                                  # warm the non-tilting cache
    best = min(_timed(lambda: assess_tilt(pid)) for _ in range(3))
    assert best < 0.1


def _timed(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def test_peak_refinement_skips_samples_straddling_a_kink():
    """A parabola through samples around a jump invents an overshoot; with the knot given, the sample max."""
    from railtune.lti.pwl_uniform import refined_peak as _refined_peak

    h = 0.005
    t = np.arange(200) * h
    y = np.where(t < 0.5025, 0.08 * t / 0.5025, 0.06)       # ramps up, then drops at t = 0.5025 s
    assert _refined_peak(y, h)[0] > 0.08 + 1e-4                # the artefact
    assert _refined_peak(y, h, np.array([0.5025]))[0] == pytest.approx(np.max(y), rel=1e-15)
    smooth = np.sin(t * 3.0)
    assert _refined_peak(smooth, h, np.array([5.0]))[0] == pytest.approx(1.0, abs=1e-7)   # refined elsewhere
