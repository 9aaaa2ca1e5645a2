"""Tilt with precedence (issue 16): the command filter, the time budget, the closed loop and its metrics.

References: ``shared/reference/tilt-precedence.md`` §2 (the scheme and its delays), §5 (computed kinematic
brackets on the seed curve). Tolerances are stated per test.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railtune.cli.main import main
from railtune.controllers.precedence import PrecedenceTilt
from railtune.lti import StateSpace
from railtune.metrics.tilt_evaluator import TRACK_INPUTS, evaluator
from railtune.metrics.tilt_precedence import PrecedenceLoop, calibrated_kappa, servo_delay_s
from railtune.models.tilt import TiltEndView
from railtune.spec import assessment

G = 9.81


@pytest.fixture(scope="module")
def ev():
    return evaluator()


# ---------------------------------------------------------------------------------------------- the filter
@settings(max_examples=40, deadline=None)
@given(order=st.integers(1, 4), fc=st.floats(0.05, 20.0), kind=st.sampled_from(["butterworth", "critical"]))
def test_filter_unit_dc_gain_and_realisation(order, fc, kind):
    c = PrecedenceTilt(cutoff_hz=fc, filter_order=order, filter_type=kind)
    w = 2 * np.pi * np.array([0.0, 0.3 * fc, fc, 3 * fc])
    H = c.filter_response(w)
    assert abs(H[0] - 1.0) < 1e-9
    assert np.allclose(c.command_filter().freqresp(w)[:, 0, 0], H, rtol=1e-9, atol=1e-12)
    if kind == "butterworth":                                  # −3 dB at the cut-off
        assert abs(abs(H[2]) - 1 / math.sqrt(2)) < 1e-9
    # τ_f is the low-frequency group delay: −dArg/dω by a central difference at ω → 0
    dw = 1e-4 * c.cutoff_rad_s
    ph = np.unwrap(np.angle(c.filter_response(np.array([dw, 2 * dw]))))
    assert c.filter_delay_s == pytest.approx(-(ph[1] - ph[0]) / dw, rel=1e-6)


def test_filter_sizing_of_the_reference():
    """§2: τ_f = 0.40 s needs f_c = 0.40 Hz (1st order), 0.56 Hz (2nd-order Butterworth), 0.80 Hz (ζ = 1)."""
    for fc, order, kind in ((0.40, 1, "butterworth"), (0.56, 2, "butterworth"), (0.80, 2, "critical")):
        c = PrecedenceTilt(cutoff_hz=fc, filter_order=order, filter_type=kind)
        assert c.filter_delay_s == pytest.approx(0.40, abs=0.005)          # the reference's 2 digits
    assert PrecedenceTilt(filter_type="none").filter_delay_s == 0.0


def test_time_budget():
    """τ_a = 2ζ/ω = 0.045 s for eq. (A6); 25 m at 58 m/s is τ_p = 0.431 s; τ_d fills the rest of the preview."""
    v = TiltEndView()
    assert servo_delay_s(v) == pytest.approx(0.0455, abs=5e-5)
    c = PrecedenceTilt(cutoff_hz=2.0, filter_order=1)
    t = c.timing(58.0, servo_delay_s(v))
    assert t.preview_s == pytest.approx(25 / 58)
    assert t.command_delay_s == pytest.approx(25 / 58 - 1 / (2 * math.pi * 2.0) - servo_delay_s(v))
    assert t.advance_s == pytest.approx(t.filter_delay_s + t.servo_delay_s) and t.residual_lag_s == 0.0
    slow = PrecedenceTilt(cutoff_hz=0.2, filter_order=2).timing(58.0, 0.0455)
    assert slow.command_delay_s == 0.0 and slow.residual_lag_s == pytest.approx(slow.filter_delay_s + 0.0455 - 25 / 58)
    lead = dataclasses.replace(c, leading=True).timing(58.0, 0.0455)
    assert lead.preview_s == 0.0 and lead.advance_s == 0.0 and lead.residual_lag_s == pytest.approx(
        t.filter_delay_s + 0.0455)


# ---------------------------------------------------------------------------------------------- the loop
def test_kappa_gives_the_partial_tilt_target_on_a_steady_curve(ev):
    """κ calibrated so the steady-curve passenger acceleration is (1 − c) a_cd: exact at DC (every local loop),
    and in time on a long steady curve (the body's sway modes have settled: 1e-6 relative)."""
    for c in (PrecedenceTilt(), PrecedenceTilt(local_kp=1.0), PrecedenceTilt(local_kp=0.5, local_ki=5.0),
              PrecedenceTilt(tilt_ratio=0.7, filter_type="critical", filter_order=3)):
        loop = PrecedenceLoop(ev, c)
        A, B, C, D = loop.system()
        u = np.zeros(2 * len(TRACK_INPUTS))
        u[TRACK_INPUTS.index("inv_R")] = u[len(TRACK_INPUTS) + TRACK_INPUTS.index("inv_R")] = 1e-3
        acc = (D[1] - C[1] @ np.linalg.solve(A, B)) @ u
        assert acc == pytest.approx((1 - c.tilt_ratio) * 58.0 ** 2 * 1e-3, rel=1e-10)
    from railtune.track.curve import CurveProfile

    curve = CurveProfile(speed=58.0, steady_m=3000.0)
    long_ev = evaluator(curve=curve)
    loop = PrecedenceLoop(long_ev, PrecedenceTilt())
    y, _, _ = loop.curve_samples()
    k = int(round((curve.exit_start - 1.0) / long_ev.h))      # before the previewed exit
    assert y[k, 1] == pytest.approx(long_ev.ideal_accel[k], rel=1e-6)


def test_kappa_of_the_nominal_vehicle_is_kept_on_perturbed_plants():
    c = PrecedenceTilt()
    k0 = calibrated_kappa(c)
    assert 0.6 < k0 < 1.0                          # roll-out: κ > c (reference §2)
    p3 = TiltEndView().with_options(plant="P3")
    assert calibrated_kappa(c, p3) != pytest.approx(k0, rel=1e-3)
    fixed = evaluator(p3).assess(dataclasses.replace(c, kappa=k0))
    assert fixed.details["kappa"] == k0


def test_frequency_and_time_paths_are_one_system(ev):
    """The ride-quality response δ_ti/y0 (exact delay e^{jωτ_adv}) equals the time-domain system's response
    with the irregularity entering twice, at t and at t + τ_adv."""
    w = 2 * np.pi * np.array([0.1, 0.5, 1.0, 3.0, 10.0])
    for c in (PrecedenceTilt(), PrecedenceTilt(local_kp=0.5, local_ki=5.0), PrecedenceTilt(leading=True)):
        loop = PrecedenceLoop(ev, c)
        A, B, C, D = loop.system()
        iy = TRACK_INPUTS.index("y0")
        sys = StateSpace(A, B[:, [iy, len(TRACK_INPUTS) + iy]], C[[1, 3]], D[:, [iy, len(TRACK_INPUTS) + iy]][[1, 3]])
        H = sys.freqresp(w)
        shift = np.exp(1j * w * loop.timing.advance_s)
        u_time = H[:, 1, 0] + H[:, 1, 1] * shift
        assert np.allclose(loop.command_response(w), u_time, rtol=1e-9, atol=1e-12)
        P = ev.vehicle.state_space(tilting=True).select(inputs=["y0", "delta_ti"], outputs=["accel_passenger"])
        Pw = P.freqresp(w)
        assert np.allclose(Pw[:, 0, 0] + Pw[:, 0, 1] * u_time, H[:, 0, 0] + H[:, 0, 1] * shift, rtol=1e-9)


def test_ideal_preview_without_filter_lag_converges_to_ideal_tilt(ev):
    """Issue 16, done when 1: precedence with the preview covering every lag and a cut-off → ∞ converges to the
    ideal zero-lag partial tilt — the same vehicle driven by the perfect command κψ(t), no filter: P_CT within
    0.5 points, and closer as the cut-off rises. The ideal tilt here is the model's: the sharp-cornered
    command excites the body's 1.5 Hz sway (P_CT 51.4 %), so it is *not* the kinematic 33.1 % of §5, which no
    command reaches on this model; a 0.5 Hz filter (36 %) does better than the perfect command."""
    ideal = ev.assess(PrecedenceTilt(filter_type="none"))
    gaps = []
    for fc in (2.0, 5.0, 20.0):
        m = ev.assess(PrecedenceTilt(cutoff_hz=fc, filter_order=1))
        gaps.append(abs(m.pct_standing - ideal.pct_standing))
        assert m.details["residual_lag_s"] == 0.0
    assert gaps[-1] < 0.5 and abs(ev.assess(PrecedenceTilt(cutoff_hz=20.0, filter_order=1)).pct_seated
                                  - ideal.pct_seated) < 0.5
    assert gaps == sorted(gaps, reverse=True)
    # the kinematic ideal of the reference is what P_CT gives on the ideal signals (§5: 33.1 / 8.1)
    pk = ev.windows["entry"].peaks(ev.ideal_accel, ev.ideal_roll)
    assert pk.pct("standing") == pytest.approx(33.1, abs=0.05) and pk.pct("seated") == pytest.approx(8.1, abs=0.05)


def test_perfect_command_and_ideal_local_loop_give_the_target():
    """Issue 16, done when 2: a perfect zero-delay command with an ideal local loop (servo at 100 Hz) gives the
    ideal partial-tilt passenger acceleration (1 − c) a_cd: on a long steady curve to 1e-6; over the
    transitions the body's own sway response remains (measured ≤ 2.8 %g at any instant, 0.8 %g r.m.s.)."""
    from railtune.track.curve import CurveProfile

    w = 2 * np.pi * 100.0
    fast = TiltEndView(actuator_c1=2 * 0.7 * w, actuator_c0=w * w)
    curve = CurveProfile(speed=58.0, steady_m=3000.0)
    e = evaluator(fast, curve)
    loop = PrecedenceLoop(e, PrecedenceTilt(filter_type="none"))
    y, _, _ = loop.curve_samples()
    dev = (y[:, 1] - e.ideal_accel) / G * 100
    k = int(round((curve.exit_start - 1.0) / e.h))
    assert abs(dev[k]) < 1e-6 * 9.53
    run = slice(0, e.run_end + 1)
    assert np.abs(dev[run]).max() < 2.8 and math.sqrt(np.mean(dev[run] ** 2)) < 0.8


def test_leading_vehicle_not_better_than_following(ev):
    """Issue 16, done when 2: on the study's curve the leading vehicle (no preview) is not better on P_CT."""
    for c in (PrecedenceTilt(), PrecedenceTilt(cutoff_hz=0.4, filter_order=1),
              PrecedenceTilt(cutoff_hz=0.8, filter_type="critical")):
        follow = ev.assess(c)
        lead = ev.assess(dataclasses.replace(c, leading=True))
        assert lead.pct_standing >= follow.pct_standing and lead.pct_seated >= follow.pct_seated
        assert lead.peak_jerk_pct_g_s >= follow.peak_jerk_pct_g_s


def test_non_tilting_reference_at_reduced_speed():
    """The non-tilting vehicle at 45 m/s is the reference (seed §1); as the seed says, 60 % tilt at 58 m/s does
    not bring P_CT down to it, even with precedence (reference §5: 33 % ideal vs 24.6 % kinematic)."""
    nt45 = assessment("tilt", "non-tilting", {"speed": 45.0}).assess()
    nt58 = assessment("tilt", "non-tilting", {}).assess()
    prec = assessment("tilt", "precedence", {}).assess()
    assert nt45.ride_quality_degradation_pct == 0.0 and nt45.gain_margin_db is None
    assert nt45.pct_standing < prec.pct_standing < nt58.pct_standing
    assert prec.peak_lateral_accel_pct_g < nt45.peak_lateral_accel_pct_g


def test_unstable_local_loop_is_infeasible(ev):
    m = ev.assess(PrecedenceTilt(local_kp=100.0, local_ki=1000.0))
    assert m.stable is False and m.pct_standing is None
    assert ev.evaluate(PrecedenceTilt(local_kp=100.0, local_ki=1000.0), ("curve",)) is None


def test_cli_assess_precedence(capsys):
    assert main(["assess", "tilt", "--controller", "precedence", "--set", "cutoff_hz=0.5", "preview_m=25",
                 "--json"]) == 0
    import json

    out = json.loads(capsys.readouterr().out)
    direct = evaluator().assess(PrecedenceTilt(cutoff_hz=0.5, preview_m=25.0)).as_dict()
    assert out == pytest.approx(direct)
    assert out["robust_stability_peak"] is None and out["phase_margin_deg"] == pytest.approx(51.84, abs=0.01)


def test_design_tunes_the_cutoff_under_the_rqd_bound(ev):
    """Issue 16, deliver 3: the cut-off tuned by the tilt design machinery (min P_CT s.t. rqd ≤ 7.5 %) for each
    order; the best design meets the bound, beats the default 0.5 Hz filter, and is what `assess` reports."""
    from railtune.design.tilt_precedence import design_precedence

    d = design_precedence(orders=(1, 2), n_starts=2, seed=0)
    assert d.best_order == 2
    c = d.controller
    m = ev.assess(c)
    assert m.ride_quality_degradation_pct <= 7.5 + 1e-6
    assert m.pct_standing < ev.assess(PrecedenceTilt()).pct_standing
    assert 0.3 < c.cutoff_hz < 1.0
    assert d.rows()[1]["pct_standing"] == pytest.approx(m.pct_standing, rel=1e-9)
    one = d.results[1]
    assert one.best is not None and one.problem.metrics(one.x)["ride_quality_degradation_pct"] <= 7.5 + 1e-6


def test_study_file_runs_precedence(tmp_path):
    """examples/studies/tilt-precedence.toml: given and designed precedence controllers, the leading vehicle,
    CF8 and the non-tilting vehicle, on P0–P4 with the command gain fixed on the nominal vehicle."""
    from pathlib import Path

    import pandas as pd

    path = Path(__file__).resolve().parents[1] / "examples" / "studies" / "tilt-precedence.toml"
    assert main(["run", str(path), "--out", str(tmp_path), "--quick"]) == 0
    out = tmp_path / "tilt-precedence" / "tables"
    a = pd.read_csv(out / "assessment.csv").set_index("controller")
    assert set(a.index) == {"following", "leading", "cf8", "non_tilting", "design"}
    assert a.loc["leading", "pct_standing"] > a.loc["following", "pct_standing"]
    assert a.loc["non_tilting", "ride_quality_degradation_pct"] == 0.0
    r = pd.read_csv(out / "robustness.csv")
    assert len(r) == 25 and r["stable"].all()
    kappa = calibrated_kappa(PrecedenceTilt(cutoff_hz=0.5))
    p3 = r[(r["plant"] == "P3") & (r["controller"] == "following")].iloc[0]
    fixed = evaluator(TiltEndView().with_options(plant="P3")).assess(PrecedenceTilt(cutoff_hz=0.5, kappa=kappa))
    assert p3["pct_standing"] == pytest.approx(fixed.pct_standing, rel=1e-9)


# ------------------------------------------------------------------ the reference's kinematic brackets (§5)
def _kinematic(speed: float, tilt: str, lag_s: float = 0.0, controller: PrecedenceTilt | None = None):
    """P_CT peaks of the reference's kinematic model (§5): small angles, no roll-out, no irregularity; the body
    tilt θ_v is the command through the servo (A6) (precedence) or the ideal tilt c ψ delayed (lag rows); the
    passenger feels a_cd − g θ_v, the gyro reads θ̇0 + θ̇_v. Built from the controller's own filter and timing."""
    from railtune.comfort.pct import PctWindows
    from railtune.lti import pwl_response
    from railtune.track.curve import CurveProfile

    v = TiltEndView(speed=speed)
    curve = CurveProfile(speed=speed)
    h = 0.001
    t = np.arange(int(np.ceil((curve.exit_end + 2.0) / h)) + 1) * h
    acd = curve.cant_deficiency(t)
    psi_knots_t, values = curve.knots()
    th0_dot = np.interp(t, psi_knots_t, values["theta0_dot"])
    psi_knots = curve.cant_deficiency(psi_knots_t) / G
    if tilt == "none":
        theta, theta_dot = np.zeros_like(t), np.zeros_like(t)
    elif tilt == "lag":
        theta = 0.6 * np.interp(t - lag_s, psi_knots_t, psi_knots, left=0.0)
        theta_dot = np.gradient(theta, h)
    else:
        tm = controller.timing(speed, servo_delay_s(v))
        _, p_f, k_f = controller.filter_zpk()
        chain = StateSpace.from_zpk([], np.concatenate([p_f, np.roots([1.0, v.actuator_c1, v.actuator_c0])]),
                                    k_f * v.actuator_c0)             # F(s) then the servo (A6)
        deriv = StateSpace(chain.A, chain.B, chain.C @ chain.A, chain.C @ chain.B)
        tk = psi_knots_t - tm.advance_s                              # ψ(t + τ_p − τ_d)
        keep = tk > 0.0
        tk, psi_knots = np.concatenate([[0.0], tk[keep]]), np.concatenate([[0.0], psi_knots[keep]])
        y = pwl_response(chain, tk, psi_knots[:, None], t)[0][:, 0]
        yd = pwl_response(deriv, tk, psi_knots[:, None], t)[0][:, 0]
        theta, theta_dot = 0.6 * y, 0.6 * yd
    accel = acd - G * theta
    roll = th0_dot + theta_dot
    pk = PctWindows(t, *curve.transition_window("entry"), g=G).peaks(accel, roll)
    run = t <= curve.duration
    return 100 * np.abs(accel[run]).max() / G, pk


@pytest.mark.parametrize("case, speed, tilt, lag, ctrl, expected", [
    ("non-tilting 45", 45.0, "none", 0.0, None, (10.17, 3.16, 1.86, 24.6, 6.4)),
    ("non-tilting 58", 58.0, "none", 0.0, None, (23.82, 9.53, 2.40, 76.3, 24.6)),
    ("ideal", 58.0, "lag", 0.0, None, (9.53, 3.81, 5.68, 33.1, 8.1)),
    ("lag 0.4", 58.0, "lag", 0.4, None, (11.81, 6.10, 5.68, 44.1, 12.3)),
    ("lag 1.0", 58.0, "lag", 1.0, None, (15.24, 9.53, 5.68, 60.7, 18.6)),
    ("1st 0.4 Hz", 58.0, "prec", 0.0, PrecedenceTilt(cutoff_hz=0.4, filter_order=1), (10.38, 4.62, 5.67, 37.1, 9.6)),
    ("bw 0.3 Hz", 58.0, "prec", 0.0, PrecedenceTilt(cutoff_hz=0.3), (11.83, 6.23, 5.82, 45.0, 12.5)),
    ("bw 0.5 Hz", 58.0, "prec", 0.0, PrecedenceTilt(cutoff_hz=0.5), (10.23, 4.64, 5.82, 37.3, 9.6)),
    ("bw 0.8 Hz", 58.0, "prec", 0.0, PrecedenceTilt(cutoff_hz=0.8), (9.83, 4.12, 5.82, 35.1, 8.8)),
])
def test_kinematic_brackets_of_the_reference(case, speed, tilt, lag, ctrl, expected):
    """tilt-precedence.md §5 (computed by the reference, not published) from our filter, timing rules and P_CT:
    the printed digits ±1 in the last place (their own rounding), roll rate ±0.02 deg/s."""
    peak, pk = _kinematic(speed, tilt, lag, ctrl)
    a, j, r, stand, seat = expected
    assert peak == pytest.approx(a, abs=0.011)
    assert pk.jerk_pct_g_s == pytest.approx(j, abs=0.011)
    assert pk.roll_rate_deg_s == pytest.approx(r, abs=0.02)
    assert pk.pct("standing") == pytest.approx(stand, abs=0.11)
    assert pk.pct("seated") == pytest.approx(seat, abs=0.11)


def test_time_run_comfort_agrees_with_the_spectrum(capsys):
    """`railtune comfort --model tilt --controller precedence`: one 600 s realisation, the command reading the
    same track τ_adv ahead; its EN 12299 N_MV within 5 % of the exact spectral value (measured 1.000 vs 0.998;
    a command fed independent noise, or none, gives 1.64)."""
    from railtune.metrics.simulated_comfort import simulated_comfort

    result, spectral = simulated_comfort(evaluator(), PrecedenceTilt(), 1, 600.0, 0.005)["passenger"]
    assert result.n_mv == pytest.approx(spectral, rel=0.05)
    # the same seed is the same track for every scheme: the ahead channel wraps the T-periodic realisation
    from railtune.metrics.tilt_comfort import lateral_run

    ev = evaluator()
    a = lateral_run(ev.vehicle, PrecedenceTilt(), ev.irregularity, 3, 60.0, 0.005)
    b = lateral_run(ev.vehicle, None, ev.irregularity, 3, 60.0, 0.005)
    assert np.array_equal(a["t"], b["t"]) and a["dt"] == pytest.approx(0.005, rel=1e-12)
