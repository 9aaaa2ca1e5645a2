"""railtune.interop: python-control systems in and out, DataFrames of results."""

from __future__ import annotations

import control
import numpy as np
import pandas as pd
import pytest

from railtune.controllers import PID, SelfZeroSkyhook
from railtune.controllers.registry import make_controller
from railtune.design.multistart import Constraint
from railtune.design.quarter_car import QuarterCarProblem, Variable
from railtune.errors import ParameterError, ParameterTypeError
from railtune.fractional import Zpk
from railtune.interop import plant_from, results_frame, to_control
from railtune.lti import StateSpace
from railtune.metrics import assess_quarter_car
from railtune.metrics.batch_quarter_car import assess_quarter_car_batch
from railtune.models import QuarterCar

W = np.logspace(-2, 2, 41)


def _fr(sys, w):
    """python-control's response as (outputs, len(w)) for a single-input system."""
    return np.asarray(control.frequency_response(sys, w).complex).reshape(-1, w.size)


def test_closed_loop_to_control_keeps_names_and_response():
    loop = QuarterCar().close(SelfZeroSkyhook(c_t=79.61e3, w_fc=1.59, zeta=0.707))
    sys = to_control(loop)
    assert isinstance(sys, control.StateSpace)
    assert list(sys.input_labels) == ["zr_dot"]
    assert list(sys.output_labels) == list(loop.outputs)
    ours = loop.freqresp(W)[:, :, 0].T                     # (len(w), p, m) -> (p, len(w))
    np.testing.assert_allclose(_fr(sys, W), ours, rtol=1e-10, atol=1e-14)


def test_controllers_to_control():
    pid = PID(kp=0.2, ti=0.4, td=0.1)
    np.testing.assert_allclose(_fr(to_control(pid), W)[0], pid.freqresp(W), rtol=1e-9)
    fo = make_controller("fo-self-zero-skyhook", {"k_t": 190e3, "n": 0.71, "w_fc": 2.02, "approx": "oustaloup"})
    # the realisation is K itself; the vehicle applies the feedback sign, f_a = -K z''_m (issue 12)
    np.testing.assert_allclose(_fr(to_control(fo), W)[0], fo.freqresp(W), rtol=1e-8)
    z = Zpk([-1.0], [-2.0, -3.0], 4.0)
    np.testing.assert_allclose(_fr(to_control(z), W)[0], z.freqresp(W), rtol=1e-10)
    exact = make_controller("fo-skyhook", {"k_t": 4e4, "n": 1.14})
    with pytest.raises(ParameterError):
        to_control(exact)                         # no rational realisation of the exact fractional operator
    with pytest.raises(ParameterTypeError):
        to_control("not a system")


def test_plant_from_control_and_zpk_agree():
    zeros, poles, gain = [-1.0, -40.0], [-0.5 + 2j, -0.5 - 2j, -10.0], 3.0
    ref = control.zpk(zeros, poles, gain)
    for obj in (ref, (zeros, poles, gain), {"zeros": zeros, "poles": poles, "gain": gain}, Zpk(zeros, poles, gain),
                control.ss(ref)):
        ss = plant_from(obj)
        assert isinstance(ss, StateSpace)
        np.testing.assert_allclose(ss.freqresp(W)[:, 0, 0], _fr(ref, W)[0], rtol=1e-9)
    tf = plant_from({"num": [1.0, 2.0], "den": [1.0, 3.0, 5.0]}, input="e", output="y_ecd")
    assert tf.inputs == ("e",) and tf.outputs == ("y_ecd",)
    with pytest.raises(ParameterError):
        plant_from({"zeros": [1.0]})
    with pytest.raises(ParameterTypeError):
        plant_from(42)
    with pytest.raises(ParameterError):
        plant_from(([], [-1.0], float("nan")))


def test_results_frame_from_multistart_sweep_and_metrics():
    problem = QuarterCarProblem("self-zero-skyhook", (Variable("w_fc", 0.5, 3.0),), {"c_t": 79.61e3, "zeta": 0.707},
                                constraints=(Constraint("max_deflection_mm", upper=60.0),))
    res = problem.solve(n_starts=2, seed=0)
    f = results_frame(res, study="t")
    assert list(f["start"]) == [0, 1]
    assert {"start_w_fc", "w_fc", "objective", "feasible", "best", "nit", "nfev", "study"} <= set(f.columns)
    assert any(c.startswith("slack_") for c in f.columns)           # one column per solver constraint
    assert f["best"].sum() == 1
    c_t = np.array([60e3, 80e3])[:, None]
    w_fc = np.array([1.0, 1.5, 2.0])[None, :]
    out = assess_quarter_car_batch(None, "self-zero-skyhook", {"c_t": c_t, "w_fc": w_fc})
    sweep = results_frame({"c_t": c_t, "w_fc": w_fc, **out})
    assert sweep.shape[0] == 6 and not any(c.startswith("_") for c in sweep.columns)
    assert sweep.loc[1, "w_fc"] == 1.5 and sweep.loc[1, "c_t"] == 60e3
    m = assess_quarter_car(QuarterCar(), SelfZeroSkyhook(c_t=80e3, w_fc=1.5))
    one = results_frame(m)
    # the five first-wave keys, n_mv and the loop's five goal metrics (issue 15)
    assert isinstance(one, pd.DataFrame) and one.shape == (1, 11)
    assert results_frame([m, m]).shape == (2, 11)
    with pytest.raises(ParameterTypeError):
        results_frame(3.0)
