"""The fast paths of the tilt design point against the general routes they replace.

The tilt evaluator (railtune.metrics.tilt_evaluator; assess_tilt and the design problems both use it)
prepares everything controller-independent once (cached per vehicle/track/weighting/grid) and then works
from one eigendecomposition of the closed loop, algebraic frequency responses and scalar searches. Each is
checked here against the general state-space route of the package (or SciPy) it stands in for.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import railtune.metrics.tilt_evaluator as tev
from railtune.comfort.pct import PctWindows, pct_peaks
from railtune.controllers.pid import PID
from railtune.design.tilt import CF_PROBLEMS
from railtune.lti import StateSpace, default_omega, feedback, hinf_peak, modal_form, pwl_response, series
from railtune.lti.loop import loop_metrics
from railtune.lti.margins import bandwidth_from_sensitivity, loop_margins, sensitivity_peak
from railtune.lti.peaks import grid_peak
from railtune.lti.pwl_uniform import real_modes, refined_peak
from railtune.lti.scalar_search import fminbound
from railtune.lti.zpk import SortedZpk, zpk_freqresp
from railtune.metrics.tilt import (
    assess_tilt,
    curve_response,
    spectral_ride_quality,
    tilt_closed_loop,
    uniform_pwl_response,
)
from railtune.models.tilt import TiltEndView, tilt_design_plant, tilt_design_plant_zpk, tilt_loop_metrics, w_delta
from railtune.studies.papers.tilt_pid_2017.data import TABLE4_CONTROLLERS
from railtune.track import CurveProfile, LateralIrregularity

CF8 = PID.from_transfer_function(*TABLE4_CONTROLLERS["CF8"])
CF3 = PID.from_transfer_function(*TABLE4_CONTROLLERS["CF3"])


def _similar(K: StateSpace) -> StateSpace:
    """The same controller in non-diagonal coordinates (takes the general, non-PID path)."""
    T = np.array([[1.0, 0.3], [-0.2, 1.0]])
    Ti = np.linalg.inv(T)
    return StateSpace(T @ K.A @ Ti, T @ K.B, K.C @ Ti, K.D)


def _reference_loop_metrics(K: StateSpace, G: StateSpace, g_resp, w: np.ndarray) -> dict[str, float]:
    """Table 6 metrics by the general route: lti margin functions and hinf_peak on series(T, W_δ)."""
    def L(x):
        return g_resp(np.asarray(x, float)) * K.freqresp(np.asarray(x, float))[:, 0, 0]

    m = loop_margins(L, w)
    T = feedback(series(K, G), StateSpace.gain(1.0))
    return {"gain_margin_db": m.gain_margin_db, "phase_margin_deg": m.phase_margin_deg,
            "bandwidth_rad_s": bandwidth_from_sensitivity(L, w), "sensitivity_peak": sensitivity_peak(L, w)[0],
            "robust_stability_peak": hinf_peak(series(T, w_delta()), w)[0]}


@pytest.mark.parametrize("controller", [CF8, CF3, PID(0.05, 0.1, 0.0), _similar(CF8.state_space())],
                         ids=["CF8", "CF3", "PI", "non-diagonal"])
def test_loop_metrics_equal_the_state_space_route(controller):
    K = controller if isinstance(controller, StateSpace) else controller.state_space()
    z, p, k = tilt_design_plant_zpk()
    w = np.logspace(-3, 5, 641)
    ours = tilt_loop_metrics(controller, omega=w)
    ref = _reference_loop_metrics(K, tilt_design_plant(), lambda x: zpk_freqresp(z, p, k, 1j * x), w)
    for key, value in ref.items():
        assert ours[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key


def test_loop_metrics_on_a_state_space_plant():
    veh = TiltEndView().perturbed(body_mass_factor=1.2)
    G = veh.state_space().select(inputs="delta_ti", outputs="y_ecd")
    w = np.logspace(-3, 5, 641)
    ours = tilt_loop_metrics(CF8, plant=G, omega=w)
    ref = _reference_loop_metrics(CF8.state_space(), G, lambda x: G.freqresp(x)[:, 0, 0], w)
    for key, value in ref.items():
        assert ours[key] == pytest.approx(value, rel=1e-9), key
    assert ours["closed_loop_stable"] == feedback(series(CF8.state_space(), G), StateSpace.gain(1.0)).is_stable()


@pytest.mark.parametrize("kw", [{}, {"transition": "worst"}, {"weighting": "en12299_wd"}, {"dt": 0.01},
                                {"compensation": 0.5}], ids=["default", "worst", "wd", "dt", "compensation"])
def test_design_point_equals_the_general_routes(kw):
    """Curve metrics from FOH stepping of the connect()-built loop on the evaluator's grid (transition corners on
    samples), ride quality from its state-space frequency response, loop metrics from tilt_loop_metrics."""
    m = assess_tilt(CF8, **kw)
    curve = CurveProfile()
    loop = tilt_closed_loop(CF8)
    dt, c = kw.get("dt", 0.005), kw.get("compensation", 0.6)
    h, aligned = tev.aligned_step(curve, dt)
    assert aligned
    n_run = int(round(curve.duration / h))
    t = np.arange(n_run + 1) * h
    tk, uk = curve.input_knots(loop.inputs)
    y = pwl_response(loop, tk, uk, t)[0]
    acc, roll = y[:, loop.output_index("accel_passenger")], y[:, loop.output_index("roll_gyro")]
    ideal = (1 - c) * curve.cant_deficiency(t)
    rms = np.sqrt(np.trapezoid((acc - ideal) ** 2, t) / t[-1])
    assert m.rms_lateral_deviation_pct_g == pytest.approx(100 * rms / 9.81, rel=1e-8)
    # no parabola across an input knot: the roll gyro (θ̇0 + θ̇_v) jumps at the transitions' corners, where the
    # left limits count too (just before each corner, where the knots' 1 µs rate ramps have not started)
    assert m.peak_lateral_accel_pct_g == pytest.approx(100 * refined_peak(acc, h, tk)[0] / 9.81, rel=1e-8)
    corners = np.array([curve.entry_start, curve.entry_end, curve.exit_start, curve.exit_end])
    left = pwl_response(loop, tk, uk, corners - 2e-6)[0][:, loop.output_index("roll_gyro")]
    assert m.peak_roll_rate_rad_s == pytest.approx(max(refined_peak(roll, h, tk)[0], np.abs(left).max()), rel=1e-6)
    rq, _ = spectral_ride_quality(loop.select(inputs="y0", outputs="accel_passenger"), LateralIrregularity(),
                                  kw.get("weighting", "sperling"))
    assert m.ride_quality_pct_g == pytest.approx(rq, rel=1e-11)
    lm = tilt_loop_metrics(CF8, omega=default_omega(np.concatenate(
        [CF8.state_space().poles(), tilt_design_plant_zpk()[1]]), points_per_decade=80))
    for key in ("gain_margin_db", "phase_margin_deg", "bandwidth_rad_s", "sensitivity_peak", "robust_stability_peak"):
        assert getattr(m, key) == lm[key]


def test_curve_signals_equal_curve_response():
    m = assess_tilt(CF3, transition="exit")
    cr = curve_response(tilt_closed_loop(CF3), CurveProfile())
    pk = pct_peaks(cr.t, cr.accel, cr.roll_rate, *CurveProfile().transition_window("exit"))
    assert m.pct_standing == pytest.approx(pk.pct("standing"), rel=1e-11)
    assert m.peak_jerk_pct_g_s == pytest.approx(pk.jerk_pct_g_s, rel=1e-10)
    assert m.details["time_method"] == "modal-aligned" and cr.method == "modal"
    # Table 5's scenario (rounded corners, theta0_ddot kept: 180 knots superposed): the two routes differ by
    # rounding in the cancellation of the knots' ramp responses, 9.6e-10 relative on P_CT — as before the
    # redesign (72c92ee gives the same two numbers), hence 1e-8 here
    curve, vehicle = CurveProfile(corner_rounding_m=29.0), TiltEndView(include_theta0_ddot=True)
    m = assess_tilt(CF3, vehicle, curve, transition="exit")
    cr = curve_response(tilt_closed_loop(CF3, vehicle), curve)
    pk = pct_peaks(cr.t, cr.accel, cr.roll_rate, *curve.transition_window("exit"))
    assert m.pct_standing == pytest.approx(pk.pct("standing"), rel=1e-8)
    assert m.details["time_method"] == cr.method == "modal"


def test_foh_fallback_agrees_with_the_modal_path(monkeypatch):
    modal = assess_tilt(CF8)
    import railtune.lti.timeresp as timeresp

    monkeypatch.setattr(timeresp, "EIGVEC_COND_LIMIT", 0.0)      # every eigenbasis "ill-conditioned"
    foh = assess_tilt(CF8)
    assert foh.details["time_method"] == "foh" and modal.details["time_method"] == "modal-aligned"
    for key in ("peak_lateral_accel_pct_g", "rms_lateral_deviation_pct_g", "peak_roll_rate_rad_s",
                "pct_standing", "peak_jerk_pct_g_s"):
        assert getattr(foh, key) == pytest.approx(getattr(modal, key), rel=1e-8), key


def test_cached_preparation_is_keyed_on_the_inputs():
    """Warm (cached) results equal cold ones, for every vehicle / track / option that changes the answer."""
    variants = [((CF8,), {}), ((CF8, TiltEndView().perturbed(1.2)), {}), ((CF8, TiltEndView(speed=45.0)), {}),
                ((CF8, None, CurveProfile(radius_m=1500.0)), {}),
                ((CF8, None, None, LateralIrregularity(omega_l=1e-8)), {}),
                ((CF8,), {"weighting": "sperling_bz"}), ((CF8,), {"dt": 0.004}), ((CF8,), {"compensation": 0.7}),
                ((CF8,), {"loop_plant": "model"})]
    warm = [assess_tilt(*a, **k).as_dict() for a, k in variants]
    assert len({tuple(d.values()) for d in warm}) == len(variants)          # every variant differs
    for (a, k), w in zip(variants, warm):
        tev._EVALUATORS.clear()
        assert assess_tilt(*a, **k).as_dict() == w
    # equal-valued inputs built separately share the preparation
    tev._EVALUATORS.clear()
    assess_tilt(CF8, TiltEndView(speed=45.0))
    assess_tilt(CF3, dataclasses.replace(TiltEndView(), speed=45.0))
    assert len(tev._EVALUATORS) == 1


def test_uniform_response_pairs_conjugate_modes_and_keeps_complex_forms():
    loop = tilt_closed_loop(CF8)
    mf = modal_form(loop)
    curve = CurveProfile()
    tk, uk = curve.input_knots(loop.inputs)
    rows = [loop.output_index("accel_passenger"), loop.output_index("delta_ti")]
    lam, _, _ = real_modes(mf.lam, mf.Bt, mf.Ct[rows])
    assert lam.size < mf.lam.size and np.all(lam.imag >= 0)
    y = uniform_pwl_response(mf, tk, uk, 0.01, 2100, rows)
    ref = pwl_response(loop, tk, uk, np.arange(0, 2100, 50) * 0.01)[0][:, rows]
    assert np.allclose(y[::50], ref, rtol=0, atol=1e-10 * np.abs(ref).max(axis=0))
    # a modal form that is not the conjugate-symmetric one of a real system is used as it is
    broken = dataclasses.replace(mf, Ct=mf.Ct * np.exp(1j * np.arange(mf.lam.size)))
    lam2, _, Ct2 = real_modes(broken.lam, broken.Bt, broken.Ct[rows])
    assert lam2.size == mf.lam.size and np.array_equal(Ct2, broken.Ct[rows])


def test_fminbound_is_scipy_bounded_step_for_step():
    rng = np.random.default_rng(3)
    for _ in range(200):
        c = rng.normal(size=4)

        def f(x, c=c):
            return float(np.cos(c[0] * x + c[1]) + c[2] * x * x + abs(x - c[3]) ** 1.5)

        a, b = sorted(rng.normal(size=2) * 3)
        for xatol in (1e-5, 1e-12):
            res = minimize_scalar(f, bounds=(a, b), method="bounded", options={"xatol": xatol})
            assert fminbound(f, a, b, xatol) == (res.x, res.fun)


def test_brentq_is_scipy_brentq_bit_for_bit():
    """The transcription of SciPy's brentq (kept so a one-point command need not import scipy.optimize, 0.2-0.35 s):
    the same root to the last bit on random bracketed functions and tolerances, the same errors."""
    from scipy.optimize import brentq as scipy_brentq

    from railtune.lti.scalar_search import RootNotBracketedError, brentq

    rng = np.random.default_rng(11)
    compared = 0
    for _ in range(400):
        c = rng.normal(size=4)

        def f(x, c=c):
            return float(np.tanh(c[0] * (x - c[1])) + 0.3 * c[2] * np.sin(3 * x) + 0.1 * c[3] * x ** 3)

        a, b = sorted(rng.normal(size=2) * 3)
        if np.sign(f(a)) == np.sign(f(b)):
            continue
        for xtol, rtol in ((2e-12, 8.881784197001252e-16), (1e-14, 1e-14), (1e-6, 1e-10)):
            assert brentq(f, a, b, xtol=xtol, rtol=rtol, maxiter=200) == scipy_brentq(f, a, b, xtol=xtol, rtol=rtol,
                                                                                      maxiter=200)
            compared += 1
    assert compared > 500
    with pytest.raises(RootNotBracketedError):
        brentq(lambda x: x * x + 1.0, -1.0, 1.0)
    with pytest.raises(RuntimeError, match="converge"):
        brentq(lambda x: x ** 5 - 0.3, 0.0, 1.0, xtol=1e-300, rtol=1e-15, maxiter=3)
    assert brentq(lambda x: x ** 5 - 0.3, 0.0, 1.0, xtol=1e-300, rtol=1e-15, maxiter=2, disp=False) == scipy_brentq(
        lambda x: x ** 5 - 0.3, 0.0, 1.0, xtol=1e-300, rtol=1e-15, maxiter=2, disp=False)
    from railtune.errors import ParameterError

    for kwargs, name in (({"xtol": 0.0}, "xtol"), ({"rtol": 1e-16}, "rtol"), ({"maxiter": 0}, "maxiter")):
        with pytest.raises(ParameterError, match=name):                 # SciPy refuses these too (ValueError)
            brentq(lambda x: x - 0.3, 0.0, 1.0, **kwargs)


def test_grid_peak_finds_the_resonance_peak_in_closed_form():
    # |1/(s² + 2ζω_n s + ω_n²)| peaks at ω_r = ω_n √(1 − 2ζ²) with 1/(2ζ √(1 − ζ²) ω_n²) (ζ < 1/√2)
    for zeta, wn in ((0.02, 3.0), (0.1, 40.0), (0.5, 0.7)):
        def mag(x, zeta=zeta, wn=wn):
            return np.abs(1.0 / (wn ** 2 - x ** 2 + 2j * zeta * wn * x))

        w = np.logspace(-3, 4, 141)                          # 20 points per decade: the grid misses the peak
        for space, xatol in (("ln", 1e-12), ("log10", 1e-10)):
            peak, w_peak = grid_peak(mag(w), w, lambda x, f=mag: float(f(x)), space=space, xatol=xatol)
            assert peak == pytest.approx(1.0 / (2 * zeta * np.sqrt(1 - zeta ** 2) * wn ** 2), rel=1e-12)
            assert w_peak == pytest.approx(wn * np.sqrt(1 - 2 * zeta ** 2), rel=1e-5)


def test_grid_peak_limits_and_axis_poles():
    w = np.logspace(-2, 2, 41)
    rising = np.linspace(0.5, 0.9, w.size)
    assert grid_peak(rising, w, lambda x: 0.9, hf=1.0) == (1.0, float("inf"))
    assert grid_peak(rising[::-1], w, lambda x: 0.9, dc=1.0) == (1.0, 0.0)
    spiky = rising.copy()
    spiky[7] = np.inf
    spiky[3] = np.nan
    assert grid_peak(spiky, w, lambda x: 0.0)[0] == np.inf


def test_hinf_peak_never_below_a_dense_grid():
    sys = series(feedback(series(CF3.state_space(), tilt_design_plant()), StateSpace.gain(1.0)), w_delta())
    w = np.logspace(-2, 4, 700)
    ours, w_peak = hinf_peak(sys, w)
    coarse = np.abs(sys.freqresp(np.logspace(-2, 4, 6001))[:, 0, 0]).max()
    dense = np.abs(sys.freqresp(w_peak * np.linspace(0.99, 1.01, 20001))[:, 0, 0]).max()   # around the peak
    assert coarse <= ours and dense <= ours <= dense * (1 + 1e-9)


def test_pct_windows_equal_pct_peaks():
    rng = np.random.default_rng(5)
    t = np.linspace(0.0, 12.0, 2401)
    a, r = np.cumsum(rng.normal(size=(2, t.size)), axis=1) * 1e-2
    win = PctWindows(t, 3.0, 5.5, g=9.8)
    assert win.peaks(a, r) == pct_peaks(t, a, r, 3.0, 5.5, g=9.8)


def test_design_kernels_equal_the_general_ones():
    z, p, k = tilt_design_plant_zpk()
    s = 1j * np.logspace(-2, 4, 300)
    assert np.array_equal(SortedZpk(z, p, k).response(s), zpk_freqresp(z, p, k, s))
    ev = CF_PROBLEMS["CF8"].evaluator()
    G = ev.loop_plant
    for ctrl in (CF8, CF3, PID(2.0, 0.1, 0.1), PID(0.01, 3.0, 0.0)):
        K = ctrl.state_space()
        w = ev.loop_grid(K.poles())
        stable = loop_metrics(K, G, w, want={"stability"})["closed_loop_stable"]
        assert stable == feedback(series(K, G.ss), StateSpace.gain(1.0)).is_stable()

        def L(x, ctrl=ctrl):
            return G.response(x) * ctrl.freqresp(x)

        dense = np.logspace(np.log10(w[w > 0][0]), np.log10(w[-1]), 200001)
        ref = np.abs(1.0 / (1.0 + L(dense))).max()
        ms = loop_metrics(K, G, w, want={"ms"})["sensitivity_peak"]
        assert ms == pytest.approx(sensitivity_peak(L, w)[0], rel=1e-12)    # fast loop response vs general
        assert ref <= ms <= ref * (1 + 1e-6)       # never below a 33 000-per-decade grid
