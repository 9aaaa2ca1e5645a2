"""Bad-input catalogue: every rejected input raises a railtune error that names the parameter, the value
received and the valid range; on the CLI it gives exit status 2 and exactly one line on stderr.

The cases are data (``API_CASES``, ``CLI_CASES``): (id, call, error class, parameter name, value as shown,
fragment of the valid range). ``ParameterError`` messages read "NAME=VALUE is invalid: expected RANGE",
``ParameterTypeError`` messages "NAME=VALUE has type T: expected RANGE".
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import control
import numpy as np
import pytest
from scipy import signal

from railtune.cli.main import main
from railtune.comfort.en12299 import comfort_class
from railtune.comfort.time_history import ComfortAccumulator
from railtune.comfort.weighting import weighting_sos
from railtune.controllers import (
    PID,
    Approximation,
    FractionalIntegratorSkyhook,
    FractionalSelfZeroSkyhook,
    FractionalSkyhook,
    PureSkyhook,
    SelfZeroSkyhook,
    routh_hurwitz_wfc_max,
    ziegler_nichols,
)
from railtune.controllers.precedence import PrecedenceTilt
from railtune.controllers.registry import make_controller
from railtune.design import Constraint, multistart_minimize
from railtune.design.goals import Goal
from railtune.design.quarter_car import QuarterCarProblem, Variable
from railtune.design.sweep import check_grid_memory, check_sweep_memory, parse_grid
from railtune.errors import ParameterError, ParameterTypeError
from railtune.fractional import (
    Zpk,
    commensurate_stability,
    gl_simulate,
    oustaloup,
    refined_oustaloup,
    zpk_power_oustaloup,
)
from railtune.interop import plant_from
from railtune.lti import (
    StateSpace,
    bandwidth_from_sensitivity,
    connect,
    disk_margins,
    h2_norm,
    hinf_peak,
    loop_margins,
    peak_abs_output,
    pwl_response,
    sensitivity_peak,
)
from railtune.lti.plant import as_siso_plant, as_statespace
from railtune.metrics import assess_quarter_car, assess_tilt
from railtune.metrics.batch_quarter_car import assess_quarter_car_batch
from railtune.metrics.side_view import SideViewEvaluator
from railtune.models import QuarterCar, TiltEndView
from railtune.models.side_view import SideView
from railtune.parallel import engine, get_executor
from railtune.report import atomic_output_dir, build_manifest, printed_tolerance, write_text_atomic
from railtune.studies.files import parse_study, run_study
from railtune.track import CurveProfile, GradientProfile, LateralIrregularity, TrackSpectrum, VerticalIrregularity

NAN, INF = float("nan"), float("inf")
PE, PTE = ParameterError, ParameterTypeError


def _first_order() -> StateSpace:
    return StateSpace([[-1.0]], [[1.0]], [[1.0]], [[0.0]])


def _ms(**kw: Any):
    return multistart_minimize(lambda x: {"f": float(x[0])}, "f", [], kw.pop("bounds", [(0.0, 1.0)]), **kw)


# (id, call, error class, name, value as shown in the message, fragment of the valid range)
API_CASES: list[tuple[str, Callable[[], Any], type, str, str, str]] = [
    # ---- vehicle models: zero / negative / NaN / inf / wrong type
    ("qc-mass-zero", lambda: QuarterCar(m=0), PE, "m", "0.0", "a number in [1, 1e+06] kg"),
    ("qc-mass-negative", lambda: QuarterCar(m=-3e4), PE, "m", "-30000.0", "[1, 1e+06] kg"),
    ("qc-mass-nan", lambda: QuarterCar(m=NAN), PE, "m", "nan", "a finite real number"),
    ("qc-stiffness-inf", lambda: QuarterCar(k_s=INF), PE, "k_s", "inf", "a finite real number"),
    ("qc-damping-negative", lambda: QuarterCar(c_s=-5e3), PE, "c_s", "-5000.0", "(0, 1e+09] N s/m"),
    ("qc-end-stiffness-zero", lambda: QuarterCar(k_d=0.0), PE, "k_d", "0.0", "(0, 1e+11] N/m"),
    ("qc-mass-string", lambda: QuarterCar(k_d="7e6"), PTE, "k_d", "'7e6'", "a real number"),
    ("qc-mass-none", lambda: QuarterCar(m=None), PTE, "m", "None", "a real number"),
    ("qc-mass-bool", lambda: QuarterCar(m=True), PTE, "m", "True", "a real number"),
    ("qc-mass-complex", lambda: QuarterCar(m=1 + 2j), PTE, "m", "(1+2j)", "a real number"),
    ("qc-mass-array", lambda: QuarterCar(m=np.array([1.0, 2.0])), PTE, "m", "[1. 2.]", "a real number"),
    ("qc-replace-unknown", lambda: QuarterCar().replace(mass=3.0), PE, "mass", "3.0", "a parameter of QuarterCar"),
    ("tilt-mass-zero", lambda: TiltEndView(m_v=0), PE, "m_v", "0.0", "[0.019, 1.9e+10] kg"),
    ("tilt-speed-negative", lambda: TiltEndView(speed=-1.0), PE, "speed", "-1.0", "[0, 1000] m/s"),
    ("tilt-damping-nan", lambda: TiltEndView(c_sy=NAN), PE, "c_sy", "nan", "a finite real number"),
    ("tilt-height-inf", lambda: TiltEndView(h1=INF), PE, "h1", "inf", "a finite real number"),
    ("tilt-flag-int", lambda: TiltEndView(include_theta0_ddot=1), PTE, "include_theta0_ddot", "1", "a bool"),
    ("tilt-speed-overflow", lambda: TiltEndView(speed=1e300).state_space(), PE, "speed", "1e+300",
     "[0, 1000] m/s"),
    ("tilt-perturbation-zero", lambda: TiltEndView().perturbed(body_mass_factor=0), PE, "body_mass_factor", "0.0",
     "> 0"),
    # ---- track
    ("sv-body-mass-negative", lambda: SideView(m_c=-32e3), PE, "m_c", "-32000.0", "[0.032, 3.2e+10] kg"),
    ("sv-bogie-mass-zero", lambda: SideView(m_b=0.0), PE, "m_b", "0.0", "[0.002615, 2.615e+09] kg"),
    ("sv-bogies-beyond-body", lambda: SideView(l_c=14.0), PE, "l_c", "14.0", "under the body, L/2 = 12.5 m"),
    ("sv-wheelbase-zero", lambda: SideView(l_w=0.0), PE, "l_w", "0.0", "[1.28e-06, 1.28e+06] m"),
    ("sv-wheelbase-overlap", lambda: SideView(l_c=2.0, l_w=3.0, L=30.0), PE, "l_w", "3.0", "less than l_c"),
    ("sv-bending-damping-above-one", lambda: SideView(zeta_b=1.5), PE, "zeta_b", "1.5", "[0, 1]"),
    ("sv-speed-zero", lambda: SideView().wheelset_delays(0.0), PE, "speed", "0.0", "> 0 m/s"),
    ("sv-unknown-position", lambda: SideViewEvaluator().psd(None, [1.0], "middle"), PE, "position", "'middle'",
     "one of centre, front, rear"),
    ("sv-position-off-body", lambda: SideView().position_x(20.0), PE, "position", "20.0", "[-12.5, 12.5] m"),
    ("sv-unknown-preset", lambda: SideView.preset("manchester-2"), PE, "parameter_set", "'manchester-2'",
     "manchester-1"),
    ("sv-simulate-duration-zero", lambda: SideViewEvaluator().simulate(None, 1, 0.0), PE, "duration_s", "0.0",
     "> 0 s"),
    ("sv-simulate-exact-fractional", lambda: SideViewEvaluator().simulate(
        make_controller("fo-skyhook", {"k_t": 42286.7, "n": 1.14}), 1, 10.0), PE, "approx", "'exact'",
     "a rational approximant"),
    ("gradient-zero", lambda: GradientProfile(gradient=0), PE, "gradient", "0.0", "[1e-06, 1]"),
    ("gradient-accel-negative", lambda: GradientProfile(accel_limit=-0.5), PE, "accel_limit", "-0.5",
     "[0.001, 100] m/s^2"),
    ("gradient-speed-nan", lambda: GradientProfile(speed=NAN), PE, "speed", "nan", "a finite real number"),
    ("roughness-zero", lambda: VerticalIrregularity(A_r=0), PE, "A_r", "0.0", "(0, 1] m"),
    ("roughness-negative", lambda: VerticalIrregularity(A_r=-2.5e-7), PE, "A_r", "-2.5e-07", "(0, 1] m"),
    ("irregularity-speed-inf", lambda: VerticalIrregularity(speed=INF), PE, "speed", "inf", "a finite real number"),
    ("curve-cant-too-large", lambda: CurveProfile(max_cant_deg=20), PE, "max_cant_deg", "20.0", "[0, 15] deg"),
    ("curve-radius-zero", lambda: CurveProfile(radius_m=0), PE, "radius_m", "0.0", "[1, 1e+06] m"),
    ("curve-steady-negative", lambda: CurveProfile(steady_m=-1), PE, "steady_m", "-1.0", ">= 0 m"),
    ("curve-unknown-window", lambda: CurveProfile().transition_window("middle"), PE, "which", "'middle'",
     "one of entry, exit"),
    ("curve-unknown-input", lambda: CurveProfile().input_knots(["bogus"]), PE, "inputs", "'bogus'", "names among"),
    ("lateral-roughness-zero", lambda: LateralIrregularity(omega_l=0), PE, "omega_l", "0.0", "(0, 0.01] m"),
    ("lateral-band-inverted", lambda: LateralIrregularity(band_hz=(20.0, 0.1)), PE, "band_hz", "(20.0, 0.1)",
     "f_lo < f_hi"),
    ("lateral-band-empty", lambda: LateralIrregularity(band_hz=(1.0, 1.0)), PE, "band_hz", "(1.0, 1.0)",
     "f_lo < f_hi"),
    ("lateral-band-lo-zero", lambda: LateralIrregularity(band_hz=(0.0, 20.0)), PE, "band_hz[0]", "0.0", "> 0 Hz"),
    ("lateral-band-malformed", lambda: LateralIrregularity(band_hz="0.1:20"), PTE, "band_hz", "'0.1:20'",
     "a pair (f_lo, f_hi)"),
    ("lateral-seed-negative", lambda: LateralIrregularity().realisation(-1), PE, "seed", "-1", "an integer >= 0"),
    ("lateral-seed-float", lambda: LateralIrregularity().realisation(1.5), PTE, "seed", "1.5", "an integer >= 0"),
    ("lateral-dt-nyquist", lambda: LateralIrregularity().realisation(0, dt=1.0), PE, "dt", "1.0", "(Nyquist)"),
    # ---- controllers
    ("skyhook-gain-zero", lambda: PureSkyhook(0), PE, "c_t", "0.0", "> 0 N s/m"),
    ("skyhook-gain-nan", lambda: PureSkyhook(NAN), PE, "c_t", "nan", "a finite real number"),
    ("skyhook-gain-string", lambda: PureSkyhook("1e5"), PTE, "c_t", "'1e5'", "a real number"),
    ("self-zero-cutoff-zero", lambda: SelfZeroSkyhook(1e5, 0), PE, "w_fc", "0.0", "(0, 1e+150] rad/s"),
    ("self-zero-cutoff-overflow", lambda: SelfZeroSkyhook(1e5, 1e300), PE, "w_fc", "1e+300", "(0, 1e+150] rad/s"),
    ("self-zero-damping-zero", lambda: SelfZeroSkyhook(1e5, 1.0, 0.0), PE, "zeta", "0.0", "> 0"),
    ("self-zero-damping-negative", lambda: SelfZeroSkyhook(1e5, 1.0, -0.7), PE, "zeta", "-0.7", "> 0"),
    ("routh-gain-zero", lambda: routh_hurwitz_wfc_max(0, 3e4, 7e5, 0.7), PE, "c_t", "0.0", "> 0 N s/m"),
    ("fo-order-zero", lambda: FractionalSkyhook(4e4, 0), PE, "n", "0.0",
     "a number in [0.001, 1000] (integration order 1/n)"),
    ("fo-order-negative", lambda: FractionalSkyhook(4e4, -1.14), PE, "n", "-1.14", "a number in [0.001, 1000]"),
    ("fo-order-nan", lambda: FractionalSkyhook(4e4, NAN), PE, "n", "nan", "a finite real number"),
    ("fo-gain-negative", lambda: FractionalSkyhook(-4e4, 1.14), PE, "k_t", "-40000.0", "> 0"),
    ("fo-approx-not-object", lambda: FractionalSkyhook(4e4, 1.14, approx="oustaloup"), PE, "approx", "'oustaloup'",
     "an Approximation"),
    ("fo-integrator-cutoff-negative", lambda: FractionalIntegratorSkyhook(1.9e5, 0.7, -2.0), PE, "w_fc", "-2.0",
     "(0, 1e+150] rad/s"),
    ("fo-self-zero-damping-nan", lambda: FractionalSelfZeroSkyhook(1.9e5, 0.7, 2.0, NAN), PE, "zeta", "nan",
     "a finite real number"),
    ("fo-exact-has-no-state-space", lambda: FractionalSkyhook(4e4, 1.14).state_space(), PE, "approx", "'exact'",
     "a rational approximation"),
    ("approx-unknown-method", lambda: Approximation("pade"), PE, "approx", "'pade'",
     "one of exact, oustaloup, refined-oustaloup"),
    ("approx-order-zero", lambda: Approximation("oustaloup", 0), PE, "approx_order", "0", "an integer >= 1"),
    ("approx-order-huge", lambda: Approximation("oustaloup", 10 ** 9), PE, "approx_order", "1000000000",
     "an integer in [1, 1000]"),
    ("approx-order-fraction", lambda: Approximation("oustaloup", 2.5), PTE, "approx_order", "2.5", "an integer"),
    ("approx-band-inverted", lambda: Approximation("oustaloup", 3, (100.0, 0.01)), PE, "band", "'100:0.01'",
     "0 < LO < HI"),
    ("approx-band-empty", lambda: Approximation("oustaloup", 3, (1.0, 1.0)), PE, "band", "'1:1'", "0 < LO < HI"),
    ("approx-band-lo-zero", lambda: Approximation("oustaloup", 3, (0.0, 100.0)), PE, "band LO", "0.0", "> 0 rad/s"),
    ("approx-band-lo-negative", lambda: Approximation("oustaloup", 3, (-1.0, 100.0)), PE, "band LO", "-1.0",
     "> 0 rad/s"),
    ("approx-band-hi-inf", lambda: Approximation("oustaloup", 3, (0.01, INF)), PE, "band HI", "inf",
     "a finite real number"),
    ("approx-band-too-wide", lambda: Approximation("oustaloup", 3, (1e-300, 1e300)), PE, "band", "'1e-300:1e+300'",
     "at most 100 decades"),
    ("approx-band-malformed", lambda: Approximation("oustaloup", 3, (0.01,)), PE, "band", "(0.01,)", "LO:HI"),
    ("pid-ti-zero", lambda: PID(0.2, 0.0), PE, "ti", "0.0", "> 0 s"),
    ("pid-ti-negative", lambda: PID(0.2, -0.2), PE, "ti", "-0.2", "> 0 s"),
    ("pid-td-negative", lambda: PID(0.2, 0.2, -0.1), PE, "td", "-0.1", ">= 0 s"),
    ("pid-filter-zero", lambda: PID(0.2, 0.2, 0.1, 0.0), PE, "N", "0.0", ">= 0.001 rad/s"),
    ("pid-kp-nan", lambda: PID(NAN, 0.2), PE, "kp", "nan", "a finite real number"),
    ("pid-kp-string", lambda: PID("0.2", 0.2), PTE, "kp", "'0.2'", "a real number"),
    ("pid-printed-denominator", lambda: PID.from_transfer_function([1, 2, 3], [1, 2, 1]), PE, "den",
     "[1.0, 2.0, 1.0]", "[ti, N ti, 0]"),
    ("zn-ultimate-gain-zero", lambda: ziegler_nichols(0, 1.0), PE, "k_u", "0.0", "> 0"),
    ("zn-unknown-rule", lambda: ziegler_nichols(1.0, 1.0, "modern"), PE, "variant", "'modern'",
     "one of original, detuned"),
    ("registry-unknown-family", lambda: make_controller("lqr", {}), PE, "controller", "'lqr'", "one of passive"),
    ("registry-unknown-parameter", lambda: make_controller("skyhook", {"k_t": 1.0}), PE, "k_t", "1.0",
     "a parameter of skyhook (c_t)"),
    ("registry-missing-parameter", lambda: make_controller("self-zero-skyhook", {}), PE, "w_fc", "None",
     "w_fc is required"),
    ("registry-band-words", lambda: make_controller("fo-skyhook", {"approx": "oustaloup", "band": "a:b"}), PE, "band",
     "'a:b'", "LO:HI in rad/s"),
    ("registry-approx-number", lambda: make_controller("fo-skyhook", {"approx": 3.0}), PTE, "approx", "3.0",
     "one of exact"),
    # ---- fractional kernels
    ("oustaloup-nu-nan", lambda: oustaloup(NAN, 0.01, 100, 3), PE, "nu", "nan", "a finite real number"),
    ("oustaloup-band-lo-zero", lambda: oustaloup(0.5, 0.0, 100, 3), PE, "omega_b", "0.0", "> 0 rad/s"),
    ("oustaloup-band-inverted", lambda: oustaloup(0.5, 100.0, 0.01, 3), PE, "omega_h", "0.01", "> omega_b = 100"),
    ("oustaloup-order-zero", lambda: oustaloup(0.5, 0.01, 100, 0), PE, "order", "0", "an integer >= 1"),
    ("oustaloup-order-huge", lambda: oustaloup(0.5, 0.01, 100, 10 ** 7), PE, "order", "10000000", "[1, 1000]"),
    ("refined-weight-zero", lambda: refined_oustaloup(0.5, 0.01, 100, 3, b=0), PE, "b", "0.0", "> 0"),
    ("power-oustaloup-rhp-pole", lambda: zpk_power_oustaloup([0], [1, -2], 1.0, 0.5, 0.01, 100, 3), PE, "poles",
     "[1.+0.j]", "negative real part"),
    ("power-oustaloup-margin-huge",
     lambda: zpk_power_oustaloup([0], [-1, -2], 1.0, 0.5, 0.01, 100, 3, margin_decades=400), PE, "margin_decades",
     "400.0", "[0, 10] decades"),
    ("stability-orders-mismatch", lambda: commensurate_stability([1, 2], [1]), PE, "orders", "1", "2 orders"),
    ("stability-order-inf", lambda: commensurate_stability([1, 1], [INF, 0]), PE, "orders[0]", "inf",
     "a finite real number"),
    ("gl-step-zero", lambda: gl_simulate([(1, 0.5), (1, 0)], [(1, 0)], np.ones_like, 1.0, 0.0), PE, "h", "0.0",
     "> 0 s"),
    ("gl-no-terms", lambda: gl_simulate([], [(1, 0)], np.ones_like, 1.0, 0.01), PE, "den", "[]",
     "at least one (coefficient, order) pair"),
    ("zpk-non-conjugate", lambda: Zpk([], [-1 + 1j], 1.0), PE, "poles", "[-1.+1.j]", "conjugate pairs"),
    ("zpk-gain-inf", lambda: Zpk([], [-1], INF), PE, "gain", "inf", "a finite real number"),
    # ---- LTI kernels
    ("ss-not-square", lambda: StateSpace(np.zeros((2, 3)), np.zeros((2, 1)), np.zeros((1, 2)), 0), PE, "A",
     "'array of shape (2, 3)'", "a square (n, n) matrix"),
    ("ss-nan-entry", lambda: StateSpace([[NAN]], [[1]], [[1]], [[0]]), PE, "A", "'a matrix with non-finite entries'",
     "finite entries"),
    ("ss-duplicate-names", lambda: StateSpace(np.eye(2), np.zeros((2, 2)), np.eye(2), np.zeros((2, 2)),
                                             inputs=("u", "u")), PE, "inputs", "('u', 'u')", "unique names"),
    ("connect-unknown-output", lambda: connect([StateSpace.gain(1.0)], ["u"], ["nope"]), PE, "outputs", "'nope'",
     "a subsystem output"),
    ("h2-not-a-system", lambda: h2_norm("abc"), PTE, "sys", "'abc'", "a railtune StateSpace"),
    ("hinf-empty-grid", lambda: hinf_peak(_first_order(), omega=[]), PE, "omega", "[]", "a non-empty grid"),
    ("margins-inverted-grid", lambda: loop_margins(lambda w: 1 / (1j * w), [2.0, 1.0]), PE, "w",
     "'2 then 1 at index 1'", "strictly increasing"),
    ("pwl-knots-decreasing", lambda: pwl_response(_first_order(), [1.0, 0.5], [0, 1], [0, 1]), PE, "t_knots",
     "[1.  0.5]", "strictly increasing"),
    ("pwl-negative-time", lambda: pwl_response(_first_order(), [0, 1], [0, 1], [-1, 1]), PE, "t",
     "'times in [-1, 1]'", "finite times >= 0 s"),
    ("peak-unstable-system", lambda: peak_abs_output(StateSpace([[1.0]], [[1.0]], [[1.0]], [[0.0]]), [0, 1], [0, 1]),
     PE, "sys", "'an unstable system'", "a stable system"),
    # ---- metrics
    ("assess-band-in-exact-mode", lambda: assess_quarter_car(QuarterCar(), FractionalSkyhook(4e4, 1.14),
                                                             band_hz=(0.1, 10)), PE, "rq_band", "(0.1, 10)",
     "no band in exact fractional mode"),
    ("batch-unknown-family", lambda: assess_quarter_car_batch(None, "lqg"), PE, "controller", "'lqg'",
     "one of passive"),
    ("batch-negative-gain", lambda: assess_quarter_car_batch(None, "skyhook", {"c_t": -1.0}), PE, "c_t", "-1.0",
     "finite values > 0"),
    ("batch-nan-in-grid", lambda: assess_quarter_car_batch(None, "skyhook", {"c_t": [1e5, NAN]}), PE, "c_t",
     "[100000.0, nan]", "finite values > 0"),
    ("batch-zero-mass", lambda: assess_quarter_car_batch({"m": 0.0}, "passive"), PE, "m", "0.0", "finite values > 0"),
    # the dt range rule lives in the library since issue 12 (it was the CLI's and the study files' own check)
    ("tilt-assess-step-zero", lambda: assess_tilt(PID(0.2, 0.2), dt=0.0), PE, "dt", "0.0", "[0.0001, 0.05] s"),
    ("tilt-assess-compensation", lambda: assess_tilt(PID(0.2, 0.2), compensation=1.5), PE, "compensation", "1.5",
     "[0, 1]"),
    ("tilt-assess-curve-speed", lambda: assess_tilt(PID(0.2, 0.2), curve=CurveProfile(speed=45)), PE, "curve.speed",
     "45.0", "the vehicle speed 58 m/s"),
    ("tilt-assess-weighting", lambda: assess_tilt(PID(0.2, 0.2), weighting="iso"), PE, "weighting", "'iso'",
     "one of none, sperling"),
    # ---- design
    ("multistart-method", lambda: _ms(method="BFGS"), PE, "method", "'BFGS'", "one of SLSQP, trust-constr"),
    ("multistart-starts-zero", lambda: _ms(n_starts=0), PE, "n_starts", "0", "an integer >= 1"),
    ("multistart-inverted-bounds", lambda: _ms(bounds=[(1.0, 0.0)]), PE, "bounds", "[(1.0, 0.0)]", "low < high"),
    ("multistart-nan-bounds", lambda: _ms(bounds=[(0.0, NAN)]), PE, "bounds", "[(0.0, nan)]", "low < high"),
    ("constraint-without-bound", lambda: Constraint("x"), PE, "constraint[x]", "None", "an upper and/or lower bound"),
    ("variable-inverted-bounds", lambda: Variable("w", 1.0, 0.5), PE, "w.bounds", "(1.0, 0.5)", "low < high"),
    ("problem-unknown-metric", lambda: QuarterCarProblem("skyhook", (Variable("c_t", 1e4, 1e5),), objective="comfort"),
     PE, "metric", "'comfort'", "one of complementary_sensitivity_peak"),
    # ---- reports
    ("tolerance-not-a-number", lambda: printed_tolerance("abc"), PE, "printed", "'abc'", "a decimal number"),
    ("manifest-negative-seed", lambda: build_manifest("x", {}, -1), PE, "seed", "-1", "an integer >= 0"),
    ("output-root", lambda: atomic_output_dir("/").__enter__(), PE, "final", "'/'", "a path naming a file"),
    ("output-wrong-type", lambda: atomic_output_dir(3).__enter__(), PTE, "final", "3", "a path"),
    ("output-parent-is-a-file", lambda: atomic_output_dir("/dev/null/x").__enter__(), PE, "final", "'/dev/null/x'",
     "a path whose parent directory exists or can be created"),
    ("output-file-parent-is-a-file", lambda: write_text_atomic("/dev/null/x/y.txt", "a"), PE, "path",
     "'/dev/null/x/y.txt'", "a path whose parent directory exists or can be created"),
]


def _lead_fix(reason: str) -> tuple:
    """A case found by the reliability review outside the kernels (``reason``: what was wrong); now fixed.

    Kept as data with its reason so the history of the catalogue stays readable; no longer an xfail.
    """
    return ()


#: Cases that exposed bugs in metrics/, design/, studies/ or cli/ (the reliability review); fixed since.
def _L(w):
    return 1.0 / (1j * np.asarray(w) + 1.0)


W50 = np.logspace(-2, 2, 50)
_IMPROPER_PID = ([0.024, 0.08, 0.889], [1.0, 0.0])              # kp(1 + 1/(ti s) + td s): no derivative filter

# ---- issue 19: margins' grids, disk margins, systems from python-control / scipy.signal, the executor
API_CASES += [
    ("margins-grid-one-point", lambda: loop_margins(_L, [1.0]), PE, "w", "'grid of 1 point'", "at least 2"),
    ("margins-grid-nan", lambda: loop_margins(_L, [0.1, NAN, 1.0]), PE, "w", "'nan at index 1'", "finite"),
    ("margins-grid-negative", lambda: loop_margins(_L, [-1.0, 1.0, 2.0]), PE, "w", "'-1 at index 0'", ">= 0 rad/s"),
    ("margins-grid-repeated", lambda: loop_margins(_L, [0.1, 1.0, 1.0, 2.0]), PE, "w", "'1 then 1 at index 2'",
     "strictly increasing"),
    ("ms-grid-one-point", lambda: sensitivity_peak(_L, [1.0]), PE, "w", "'grid of 1 point'", "at least 2"),
    ("bandwidth-grid-inf", lambda: bandwidth_from_sensitivity(_L, [0.1, INF]), PE, "w", "'inf at index 1'",
     "finite"),
    ("disk-skew-nan", lambda: disk_margins(_L, W50, skew=NAN), PE, "skew", "nan", "a finite real number"),
    ("disk-skew-inf", lambda: disk_margins(_L, W50, skew=INF), PE, "skew", "inf", "a finite real number"),
    ("disk-grid-one-point", lambda: disk_margins(_L, [1.0]), PE, "w", "'grid of 1 point'", "at least 2"),
    ("system-not-a-system", lambda: as_statespace(42, "controller"), PTE, "controller", "42",
     "a railtune StateSpace, a python-control system or a scipy.signal.lti system"),
    ("tilt-controller-improper-control", lambda: assess_tilt(control.tf(*_IMPROPER_PID)), PE, "controller",
     "'2 zeros, 1 poles'", "a proper system"),
    ("tilt-controller-improper-scipy", lambda: assess_tilt(signal.lti(*_IMPROPER_PID)), PE, "controller",
     "'2 zeros, 1 poles'", "a proper system"),
    ("tilt-controller-discrete", lambda: assess_tilt(control.tf([1.0], [1.0, 0.5], 0.01)), PE, "controller.dt",
     "0.01", "0 (a continuous-time system)"),
    ("qc-controller-improper-control", lambda: assess_quarter_car(QuarterCar(), control.tf(*_IMPROPER_PID)), PE,
     "controller", "'2 zeros, 1 poles'", "a proper system"),
    ("plant-scipy-discrete", lambda: as_siso_plant(signal.dlti([1.0], [1.0, 0.5], dt=0.1)), PE, "plant.dt", "0.1",
     "None (a continuous-time"),
    ("plant-scipy-improper", lambda: as_siso_plant(signal.lti([1.0, 2.0, 1.0], [1.0, 1.0])), PE, "plant",
     "'2 zeros, 1 poles'", "a proper system"),
    ("plant-scipy-mimo", lambda: as_siso_plant(signal.StateSpace(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2)))),
     PE, "plant", "'2 inputs, 2 outputs'", "a SISO scipy system"),
    ("plant-control-improper", lambda: as_siso_plant(control.tf([1.0, 2.0, 1.0], [1.0, 1.0])), PE, "plant",
     "'2 zeros, 1 poles'", "a proper system"),
    ("plant-control-discrete", lambda: as_siso_plant(control.tf([1.0], [1.0, 0.5], 0.1)), PE, "plant.dt", "0.1",
     "0 (a continuous-time system)"),
    ("plant-from-improper-zpk", lambda: plant_from(([-1.0, -2.0], [-3.0], 1.0)), PE, "plant", "'2 zeros, 1 poles'",
     "a proper plant"),
    ("dask-address-without-scheme", lambda: get_executor("localhost:8786"), PE, "dask", "'localhost:8786'",
     "a scheduler address such as tcp://HOST:PORT"),
    ("sweep-grid-exhausts-memory", lambda: check_grid_memory([parse_grid("c_t=1e4:1e6:100000"),
                                                              parse_grid("m=2e4:4e4:100000")], 8, 16 * 10**9),
     PE, "--grid", "'10,000,000,000 points (~2.64e+03 GB)'", "a grid within 50% of the 16 GB available"),
    ("study-sweep-exhausts-memory", lambda: check_sweep_memory(10**10, 2, 8, "sweep", 16 * 10**9),
     PE, "sweep", "'10,000,000,000 points (~2.64e+03 GB)'", "a grid within 50% of the 16 GB available"),
]

KNOWN_BUG_CASES = [
    pytest.param(("tilt-assess-not-controller", lambda: assess_tilt("pid"), PE, "controller", "'pid'",
                  "a SISO StateSpace"), marks=_lead_fix("metrics/tilt.py _controller_ss passes repr(controller)"),
                 id="tilt-assess-not-controller"),
    pytest.param(("assess-controller-is-a-name", lambda: assess_quarter_car(QuarterCar(), "skyhook"), PE, "controller",
                  "'skyhook'", "a controller object"),
                 marks=_lead_fix("metrics/quarter_car.py: a str other than 'passive' gives AttributeError"),
                 id="assess-controller-is-a-name"),
    pytest.param(("batch-shapes-do-not-broadcast",
                  lambda: assess_quarter_car_batch({"m": [3e4, 3e4, 3e4]}, "skyhook", {"c_t": [1e5, 2e5]}), PE,
                  "params", "{'m': (3,), 'k_s': (), 'c_s': (), 'k_d': (), 'c_t': (2,)}", "arrays that broadcast"),
                 marks=_lead_fix("metrics/batch_quarter_car.py: np.broadcast_shapes ValueError escapes"),
                 id="batch-shapes-do-not-broadcast"),
    pytest.param(("batch-parameter-string", lambda: assess_quarter_car_batch(None, "skyhook", {"c_t": "abc"}), PTE,
                  "c_t", "'abc'", "numbers"),
                 marks=_lead_fix("metrics/batch_quarter_car.py: np.asarray(v, float) ValueError escapes"),
                 id="batch-parameter-string"),
    pytest.param(("problem-unknown-family", lambda: QuarterCarProblem("lqr", (Variable("c_t", 1e4, 1e5),)), PE,
                  "controller", "'lqr'", "one of passive"),
                 marks=_lead_fix("design/quarter_car.py: unknown family accepted, every point then 'infeasible'"),
                 id="problem-unknown-family"),
]


def _check_message(exc: BaseException, cls: type, name: str, value: str, valid: str) -> None:
    assert isinstance(exc, cls), f"{type(exc).__name__}: {exc}"
    assert isinstance(exc, ValueError if cls is PE else TypeError)
    msg = str(exc)
    assert "\n" not in msg
    assert msg.startswith(f"{name}={value} "), msg
    assert ("is invalid: expected " if cls is PE else " has type ") in msg
    assert f"expected {valid}" in msg or valid in msg.partition("expected ")[2], msg
    assert exc.name == name


# ---- issue 14: track catalogue, EN 12299 weightings and indices
_MINIMAL_STUDY = '[study]\nname = "minimal"\nkind = "quarter-car"\n\n[controller]\nfamily = "skyhook"\nc_t = 1e5\n'

API_CASES += [
    ("track-unknown", lambda: VerticalIrregularity(track="ore-b176-medium"), PE, "track", "'ore-b176-medium'",
     "one of ar-n2, ore-b176-low"),
    ("track-sidedness-unknown", lambda: VerticalIrregularity(track_sidedness="both"), PE, "track_sidedness",
     "'both'", "one of one, two"),
    ("lateral-track-vertical-only", lambda: LateralIrregularity(track="ar-n2"), PE, "track", "'ar-n2'",
     "one of omega-l-n3"),
    ("track-realisation-coarse", lambda: TrackSpectrum("ore-b176-low").realisation(1, 1000.0, 0.6, 1.0, 100.0), PE,
     "ds_m", "0.6", "< lambda_min_m/2"),
    ("track-realisation-short", lambda: TrackSpectrum().realisation(1, 50.0, 0.1, 1.0, 100.0), PE, "lambda_max_m",
     "100.0", "<= length_m"),
    ("track-band-inverted", lambda: TrackSpectrum().band_variance(100.0, 1.0), PE, "lambda_max_m", "1.0",
     "> lambda_min_m"),
    ("held-sequence-coloured-track", lambda: VerticalIrregularity(track="fra-class-2").velocity_sequence(1, 10, 0.01),
     PE, "track", "'fra-class-2'", "ar-n2 for held white velocity sequences"),
    ("weighting-sos-unknown", lambda: weighting_sos("wb", 1000.0), PE, "weighting", "'wb'", "one of none"),
    ("weighting-sos-method", lambda: weighting_sos("en12299_wb", 1000.0, "tustin"), PE, "method", "'tustin'",
     "one of matched, bilinear"),
    ("weighting-sos-fs-zero", lambda: weighting_sos("en12299_wd", 0.0), PE, "fs", "0.0", "> 0 Hz"),
    ("comfort-fs-low", lambda: ComfortAccumulator(20, ["zp"]), PE, "fs", "20", ">= 40"),
    ("comfort-channel-unknown", lambda: ComfortAccumulator(200, ["zz"]), PE, "channel", "'zz'", "one of xp"),
    ("comfort-percentile-rule", lambda: ComfortAccumulator(200, ["zp"], percentile_method="median"), PE,
     "percentile_method", "'median'", "one of linear"),
    ("comfort-transition-inverted", lambda: ComfortAccumulator(200, ["yp"], transitions=[(5.0, 2.0)]), PE,
     "transition", "'5:2'", "END > START"),
    ("comfort-class-negative", lambda: comfort_class(-0.5), PE, "N", "-0.5", ">= 0"),
    ("precedence-preview-negative", lambda: PrecedenceTilt(preview_m=-5.0), PE, "preview_m", "-5.0", "[0, 1000] m"),
    ("precedence-cutoff-zero", lambda: PrecedenceTilt(cutoff_hz=0.0), PE, "cutoff_hz", "0.0", "[0.001, 100] Hz"),
    ("precedence-ratio-zero", lambda: PrecedenceTilt(tilt_ratio=0.0), PE, "tilt_ratio", "0.0", "(0, 1]"),
    ("precedence-ratio-above-one", lambda: PrecedenceTilt(tilt_ratio=1.01), PE, "tilt_ratio", "1.01", "(0, 1]"),
    ("precedence-order-five", lambda: PrecedenceTilt(filter_order=5), PE, "filter_order", "5", "[1, 4]"),
    ("precedence-speed-zero", lambda: PrecedenceTilt().timing(0.0, 0.05), PE, "speed", "0.0", "> 0 m/s"),
    ("precedence-has-no-feedback-k", lambda: TiltEndView().close(PrecedenceTilt()), PE, "controller",
     "'PrecedenceTilt'", "a feedback controller K(s)"),
    # ---- goals on every vehicle's loop and the run's engine (issue 15, issue 19)
    ("goal-metric-not-a-name", lambda: Goal(["ride_quality_pct_g"], "soft").check("vertical"), PE, "goal.metric",
     "['ride_quality_pct_g']", "a metric of the vertical evaluation"),
    ("goal-ks-bound-negative", lambda: Goal("control_sensitivity_peak", upper=-1.0).check("vertical"), PE,
     "goal.upper", "-1.0", "a bound >= 0 kN/unit"),
    ("goal-pm-bound-negative", lambda: Goal("phase_margin_deg", lower=-5.0).check("vertical"), PE, "goal.lower",
     "-5.0", "a bound >= 0 deg"),
    ("goal-t-unknown-on-tilt-typo", lambda: Goal("complementary_sensitivity", upper=1.2).check("tilt"), PE,
     "goal.metric", "'complementary_sensitivity'", "a metric of the tilt evaluation"),
    ("engine-workers-zero", lambda: engine(workers=0).__enter__(), PE, "workers", "0", "an integer >= 1"),
    ("engine-dask-not-an-address", lambda: engine("scheduler").__enter__(), PE, "dask", "'scheduler'",
     "a scheduler address such as tcp://HOST:PORT"),
    ("run-study-workers-negative", lambda: run_study(parse_study(_MINIMAL_STUDY), "never-written", workers=-2), PE,
     "workers", "-2", "an integer >= 1"),
]


@pytest.mark.parametrize("case", [pytest.param(c, id=c[0]) for c in API_CASES] + KNOWN_BUG_CASES)
def test_api_bad_input(case):
    _, call, cls, name, value, valid = case
    with pytest.raises((ParameterError, ParameterTypeError)) as info:
        call()
    _check_message(info.value, cls, name, value, valid)


# ---------------------------------------------------------------------------------------------------- CLI
QC = ["assess", "quarter-car", "--controller"]
FRONT_STUDY = str(Path(__file__).parents[1] / "examples" / "studies" / "skyhook-robust-front.toml")
TILT = ["assess", "tilt", "--controller", "pid", "--set", "kp=0.2", "ti=0.2"]

# (id, argv, fragment that must appear in the one stderr line: NAME=VALUE ... expected RANGE)
CLI_CASES: list[tuple[str, list[str], str]] = [
    ("sweep-grid-exhausts-memory", ["sweep", "quarter-car", "--controller", "skyhook", "--grid", "c_t=1e4:1e6:100000",
                                    "--grid", "m=2e4:4e4:1000000", "--out", "never-written"],
     "--grid='100,000,000,000 points"),
    ("sweep-with-a-sample-rate", ["sweep", "side-view", "--controller", "skyhook", "--grid", "c_t=1e5:3e5:3", "--set",
                                  "fs=200", "--out", "never-written"],
     "fs=200.0 is invalid: expected no implementation values in a sweep"),
    ("fo-order-zero", QC + ["fo-skyhook", "--set", "n=0"], "n=0.0 is invalid: expected a number in [0.001, 1000]"),
    ("fo-order-negative", QC + ["fo-skyhook", "--set", "n=-1"], "n=-1.0 is invalid: expected"),
    ("approx-order-zero", QC + ["fo-skyhook", "--set", "approx=oustaloup", "approx_order=0"],
     "approx_order=0 is invalid: expected an integer >= 1"),
    ("approx-order-huge", QC + ["fo-skyhook", "--set", "approx=oustaloup", "approx_order=1e9"],
     "approx_order=1000000000 is invalid: expected an integer in [1, 1000]"),
    ("approx-order-fraction", QC + ["fo-skyhook", "--set", "approx=oustaloup", "approx_order=2.5"],
     "approx_order=2.5 has type float: expected an integer"),
    ("band-inverted", QC + ["fo-skyhook", "--set", "approx=oustaloup", "band=100:0.01"],
     "band='100:0.01' is invalid: expected LO:HI in rad/s with 0 < LO < HI"),
    ("band-lo-zero", QC + ["fo-skyhook", "--set", "approx=oustaloup", "band=0:100"],
     "band LO=0.0 is invalid: expected a finite number > 0 rad/s"),
    ("band-single-number", QC + ["fo-skyhook", "--set", "approx=oustaloup", "band=0.01"],
     "band=0.01 is invalid: expected LO:HI"),
    ("band-too-wide", QC + ["fo-skyhook", "--set", "approx=oustaloup", "band=1e-300:1e300"],
     "band='1e-300:1e+300' is invalid: expected LO:HI"),
    ("approx-unknown", QC + ["fo-skyhook", "--set", "approx=pade"],
     "approx='pade' is invalid: expected one of exact, oustaloup, refined-oustaloup"),
    ("refined-self-zero", QC + ["fo-self-zero-skyhook", "--set", "n=0.7", "w_fc=2", "approx=refined-oustaloup"],
     "approx='refined-oustaloup' is invalid: expected exact or oustaloup"),
    ("zeta-negative", QC + ["fo-integrator-skyhook", "--set", "n=0.7", "w_fc=2", "zeta=-1"],
     "zeta=-1.0 is invalid: expected a finite number > 0"),
    ("cutoff-overflow", QC + ["self-zero-skyhook", "--set", "w_fc=1e300"],
     "w_fc=1e+300 is invalid: expected a number in (0, 1e+150] rad/s"),
    ("mass-negative", QC + ["skyhook", "--set", "m=-3e4"], "m=-30000.0 is invalid: expected a number in [1, 1e+06] kg"),
    ("mass-empty", QC + ["skyhook", "--set", "m="], "m='' has type str: expected a number"),
    ("assignment-no-name", QC + ["skyhook", "--set", "=5"], "--set='=5' is invalid: expected NAME=VALUE"),
    ("assignment-no-value", QC + ["skyhook", "--set", "m"], "--set='m' is invalid: expected NAME=VALUE"),
    ("gain-overflow", QC + ["skyhook", "--set", "c_t=1e400"], "c_t=inf is invalid: expected a finite real number"),
    ("gradient-zero", QC + ["skyhook", "--set", "gradient=0"],
     "gradient=0.0 is invalid: expected a number in [1e-06, 1]"),
    ("accel-limit-negative", QC + ["skyhook", "--set", "accel_limit=-1"], "accel_limit=-1.0 is invalid: expected"),
    ("passive-damping-zero", QC + ["passive", "--set", "c_s=0"], "c_s=0.0 is invalid: expected a number in (0, 1e+09]"),
    ("rq-band-lo-zero", QC + ["passive", "--set", "rq_band=0:10"], "rq_band LO=0.0 is invalid: expected"),
    ("rq-band-malformed", QC + ["passive", "--set", "rq_band=abc"], "rq_band='abc' is invalid: expected LO:HI in Hz"),
    ("rq-band-empty", QC + ["passive", "--set", "rq_band=1:1"], "rq_band='1:1' is invalid: expected LO:HI in Hz"),
    ("rq-band-exact-fractional", QC + ["fo-skyhook", "--set", "rq_band=0.1:10"],
     "rq_band=(0.1, 10.0) is invalid: expected no band in exact fractional mode"),
    ("unknown-model", ["assess", "bogus", "--controller", "skyhook"],
     "model='bogus' is invalid: expected one of quarter-car, tilt, side-view"),
    ("tilt-filter-negative", TILT + ["N=-5"], "N=-5.0 is invalid: expected a finite number >= 0.001 rad/s"),
    ("tilt-radius-zero", TILT + ["radius_m=0"], "radius_m=0.0 is invalid: expected a number in [1, 1e+06] m"),
    ("tilt-factor-zero", TILT + ["body_mass_factor=0"], "body_mass_factor=0.0 is invalid: expected"),
    ("tilt-speed-overflow", TILT + ["speed=1e300"], "speed=1e+300 is invalid: expected"),
    ("tilt-row-number", ["assess", "tilt", "--controller", "table4", "--set", "row=3"],
     "row=3.0 has type float: expected a word"),
    ("zn-filter-zero", ["assess", "tilt", "--controller", "zn-original", "--set", "N=0"],
     "N=0.0 is invalid: expected a finite number >= 0.001 rad/s"),
    ("sv-speed-zero-cli", ["assess", "side-view", "--controller", "skyhook", "--set", "speed=0"],
     "speed=0.0 is invalid: expected a number in [0.01, 1000] m/s"),
    ("sv-bogies-beyond-body-cli", ["assess", "side-view", "--controller", "skyhook", "--set", "l_c=12"],
     "l_c=12.0 is invalid: expected a number in (0, 11.22] m"),
    ("sv-negative-mass-cli", ["assess", "side-view", "--controller", "passive", "--set", "m_c=-1"],
     "m_c=-1.0 is invalid: expected a number in [0.032, 3.2e+10] kg"),
    ("sv-tilt-family", ["assess", "side-view", "--controller", "pid"], "--controller='pid' is invalid: expected a "
     "controller family of the side-view vehicle"),
    ("sv-exact-fractional-order", ["assess", "side-view", "--controller", "fo-skyhook", "--set", "n=0.4"],
     "n=0.4 is invalid: expected n > 0.5 (integration order 1/n < 2) for exact evaluation"),
    ("sv-unknown-parameter-set", ["assess", "side-view", "--controller", "skyhook", "--set", "parameter_set=x"],
     "parameter_set='x' is invalid: expected one of manchester-1"),
    ("sv-unknown-weighting", ["assess", "side-view", "--controller", "skyhook", "--set", "weighting=wz"],
     "weighting='wz' is invalid: expected one of none"),
    ("unknown-study", ["reproduce", "nope"], "study='nope' is invalid: expected one of all, fo-skyhook-2018"),
    ("seed-not-integer", ["reproduce", "fo-skyhook-2018", "--seed", "abc"], "--seed: invalid int value: 'abc'"),
    ("track-unknown-cli", QC + ["skyhook", "--set", "c_t=190e3", "track=fra-class-9"],
     "track='fra-class-9' is invalid: expected one of ar-n2"),
    ("track-exact-fractional", QC + ["fo-skyhook", "--set", "k_t=42286.7", "n=1.14", "spectrum=ore-b176-low"],
     "track='ore-b176-low' is invalid: expected ar-n2 for exact fractional evaluation"),
    ("tilt-track-unknown", TILT + ["td=0.1", "track=fra-class-0"], "track='fra-class-0' is invalid"),
    ("precedence-preview-negative-cli", ["assess", "tilt", "--controller", "precedence", "--set", "preview_m=-1"],
     "preview_m=-1.0 is invalid: expected a number in [0, 1000] m"),
    ("precedence-cutoff-zero-cli", ["assess", "tilt", "--controller", "precedence", "--set", "cutoff_hz=0"],
     "cutoff_hz=0.0 is invalid: expected a number in [0.001, 100] Hz"),
    ("precedence-ratio-cli", ["assess", "tilt", "--controller", "precedence", "--set", "tilt_ratio=1.5"],
     "tilt_ratio=1.5 is invalid: expected a number in (0, 1]"),
    ("precedence-filter-type-cli", ["assess", "tilt", "--controller", "precedence", "--set", "filter_type=bessel"],
     "filter_type='bessel' is invalid: expected one of butterworth, critical, none"),
    ("precedence-preview-beyond-lead-in-cli", ["assess", "tilt", "--controller", "precedence", "--set",
                                               "preview_m=150", "lag_compensation=false"],
     "preview_m=150.0 is invalid: expected at most 100 m on this curve at 58 m/s"),
    ("tilt-track-too-long", TILT + ["transition_m=1e30"],
     "transition_m=1e+30 is invalid: expected a track of at most 5.8e+05 m in all at 58 m/s"),
    ("roughness-overflow", QC + ["skyhook", "--set", "A_r=1e300"],
     "A_r=1e+300 is invalid: expected a number in (0, 1] m"),
    ("accel-limit-huge", QC + ["skyhook", "--set", "accel_limit=1e300"],
     "accel_limit=1e+300 is invalid: expected a number in [0.001, 100] m/s^2"),
    ("assess-fs-negative", QC + ["skyhook", "--set", "fs=-100"],
     "fs=-100.0 is invalid: expected a finite number >= 0 Hz"),
    ("assess-c2d-unknown", QC + ["skyhook", "--set", "fs=100", "c2d=euler"],
     "c2d='euler' is invalid: expected one of tustin, zoh, matched"),
    ("assess-delay-two", QC + ["skyhook", "--set", "fs=100", "delay=2"],
     "delay=2 is invalid: expected an integer in [0, 1]"),
    ("export-fs-zero", ["export", "c", "--model", "tilt", "--controller", "table4", "--fs", "0", "--out",
                        "never-written"], "fs=0.0 is invalid: expected a finite number > 0 Hz"),
    ("export-target-unknown", ["export", "fmu2", "--controller", "skyhook", "--fs", "100", "--out", "never-written"],
     "target='fmu2' is invalid: expected one of c"),
    ("export-gain-below-the-word", ["export", "c", "--controller", "skyhook", "--set", "c_t=1e-300", "--fs", "200",
                                    "--fixed", "24", "--out", "never-written"],
     "word_bits=24 is invalid: expected a word that resolves section 0's numerator"),
    ("export-zoh-prewarped", ["export", "c", "--controller", "skyhook", "--fs", "200", "--method", "zoh",
                              "--prewarp-hz", "5", "--out", "never-written"],
     "prewarp_hz=5.0 is invalid: expected no prewarp frequency unless method='tustin'"),
    ("precedence-tilt-speed-zero-cli", ["assess", "tilt", "--controller", "precedence", "--set", "speed=0"],
     "speed=0.0 is invalid: expected"),
    ("comfort-missing-file", ["comfort", "no-such-file.csv", "--time", "t", "--z", "az"],
     "file='no-such-file.csv' is invalid: expected an existing CSV file"),
    ("comfort-no-axis", ["comfort", "no-such-file.csv", "--time", "t"], "channels='none' is invalid"),
    ("comfort-wb-variant", ["comfort", "x.csv", "--time", "t", "--z", "az", "--wb", "bs6841"],
     "--wb='bs6841' is invalid: expected en or iso"),
    ("run-workers-zero", ["run", FRONT_STUDY, "--workers", "0", "--out", "never-written"],
     "workers=0 is invalid: expected an integer >= 1"),
    ("run-dask-not-an-address", ["run", FRONT_STUDY, "--dask", "localhost", "--out", "never-written"],
     "dask='localhost' is invalid: expected a scheduler address such as tcp://HOST:PORT"),
    ("reproduce-workers-zero", ["reproduce", "tilt-pid-2017", "--workers", "0", "--out", "never-written"],
     "workers=0 is invalid: expected an integer >= 1"),
    ("reproduce-dask-not-an-address", ["reproduce", "tilt-pid-2017", "--dask", "8786", "--out", "never-written"],
     "dask='8786' is invalid: expected a scheduler address"),
    ("run-missing-study-file", ["run", "no-such-study.toml", "--out", "never-written"], "no-such-study.toml"),
]
KNOWN_BUG_CLI_CASES = [
    pytest.param(("seed-negative", ["reproduce", "fo-skyhook-2018", "--seed", "-1", "--quick", "--out",
                                    "/nonexistent/railtune-out"],
                  "seed=-1 is invalid: expected an integer >= 0"),
                 marks=_lead_fix("cli/studies: numpy's ValueError for a negative seed escapes main() after the "
                                 "optimisation starts (traceback)"), id="seed-negative"),
]


@pytest.mark.parametrize("case", [pytest.param(c, id=c[0]) for c in CLI_CASES] + KNOWN_BUG_CLI_CASES)
def test_cli_bad_input_exits_2_with_one_line(capsys, case):
    _, argv, fragment = case
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("railtune: error: ")
    assert fragment in lines[0], lines[0]
    assert "Traceback" not in err


@pytest.mark.parametrize("argv, fragment", [
    (["assess", "quarter-car", "--controller", "fo-skyhook", "--set", "approx=oustaloup", "approx_order=1e9"],
     "approx_order=1000000000 is invalid: expected an integer in [1, 1000]"),
    (["assess", "tilt", "--controller", "pid", "--set", "kp=0.2", "ti=-1"], "ti=-1.0 is invalid: expected"),
], ids=["huge-approximant-order", "tilt-negative-ti"])
def test_console_no_traceback(argv, fragment):
    proc = subprocess.run([sys.executable, "-m", "railtune", *argv], capture_output=True, text=True, timeout=120,
                          cwd=Path(__file__).parent)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], proc.stderr


def test_catalogue_size():
    assert len(API_CASES) + len(CLI_CASES) >= 60


def test_a_large_array_is_named_by_shape_and_range_not_dumped():
    """A bad grid of 10⁴ values: the message names the parameter, the array's shape, range and non-finite count
    (issue 20's sweep of 10⁴ points printed every element before)."""
    from railtune.metrics.batch_quarter_car import assess_quarter_car_batch

    grid = np.full((25, 25, 16), 190e3)
    with pytest.raises(ParameterError) as info:
        assess_quarter_car_batch(None, "skyhook", {"c_sky": grid})
    assert str(info.value) == ("c_sky=<array of shape (25, 25, 16), from 190000 to 190000> is invalid: expected a "
                               "parameter of skyhook (c_t)")
    grid[0, 0, 0], grid[1, 2, 3] = -1.0, np.nan
    with pytest.raises(ParameterError, match=r"c_t=<array of shape \(25, 25, 16\), from -1 to 190000, 1 not finite>"):
        assess_quarter_car_batch(None, "skyhook", {"c_t": grid})
    assert len(str(info.value)) < 200
