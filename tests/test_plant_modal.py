"""The modal (partial-fraction) response of a state-space loop plant against the LU-solved one it replaces, and
the loop-metrics memo that models sharing a loop plant use (issue 15: a 15-model tilt evaluation)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from railtune.controllers.pid import PID
from railtune.lti.loop import LOOP_MEMO
from railtune.lti.plant import SisoPlant
from railtune.lti.statespace import StateSpace
from railtune.metrics.tilt_evaluator import TiltEvaluator
from railtune.robustness.tilt import perturbed_vehicle


@given(st.integers(1, 8), st.integers(0, 2**31 - 1), st.floats(-1.0, 1.0))
def test_modal_response_equals_the_solved_response(n: int, seed: int, d: float) -> None:
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n)) - (abs(rng.standard_normal()) + 0.5) * np.eye(n) * n
    sys = StateSpace(A, rng.standard_normal((n, 1)), rng.standard_normal((1, n)), np.array([[d]]))
    plant = SisoPlant(sys)
    w = np.logspace(-3, 3, 200)
    exact = sys.freqresp(w)[:, 0, 0]
    got = plant.response(w)
    scale = np.maximum(np.abs(exact), 1e-6 * np.abs(exact).max())
    assert np.all(np.abs(got - exact) <= 1e-8 * scale)
    for x in (0.3, 7.0):
        assert abs(plant.point(x) - sys.freqresp(np.array([x]))[0, 0, 0]) <= 1e-8 * max(abs(exact).max(), 1e-12)


def test_a_defective_matrix_keeps_the_solves() -> None:
    A = np.array([[-1.0, 1.0], [0.0, -1.0]])                      # a Jordan block: no eigenbasis
    plant = SisoPlant(StateSpace(A, np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]), np.array([[0.0]])))
    assert plant.response(np.array([1.0]))[0] == StateSpace(A, np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]),
                                                            np.array([[0.0]])).freqresp(np.array([1.0]))[0, 0, 0]
    assert plant._modal() is False


def test_memoised_loop_metrics_equal_fresh_ones() -> None:
    pid = PID(kp=0.08, ti=0.09, td=0.3, N=1000.0)
    slow, fast = (TiltEvaluator(perturbed_vehicle("P2").with_speed(v)) for v in (45.0, 65.0))
    LOOP_MEMO.items.clear()
    a = slow.evaluate(pid, ("margins", "ms"))
    assert len(LOOP_MEMO.items) == 1
    b = fast.evaluate(pid, ("margins", "ms"))                      # the same loop plant: a memo hit
    assert len(LOOP_MEMO.items) == 1 and a == b
    LOOP_MEMO.items.clear()
    assert fast.evaluate(pid, ("margins", "ms")) == b


def test_tilt_disk_margin_and_closed_loop_peaks_against_python_control() -> None:
    """The goal library's loop metrics (issue 15) for CF7 on the design plant eq. (6): the balanced disk margin
    against ``control.disk_margins`` and ‖T‖∞, ‖K S‖∞ against a 200 000-point grid of python-control's responses."""
    import control

    from railtune.controllers.registry import make_controller
    from railtune.metrics.tilt_evaluator import evaluator
    from railtune.models import tilt_design_plant

    cf7 = make_controller("table4", {"row": "CF7"})
    ours = evaluator().evaluate(cf7, ("disk", "ts", "ks"))
    G = tilt_design_plant().to_control()
    K = control.tf(*cf7.transfer_function())
    w = np.logspace(-3, 5, 200_000)
    alpha = control.disk_margins(G * K, w)[0]
    assert ours["disk_margin_alpha"] == pytest.approx(alpha, rel=1e-6)
    T = control.frequency_response(control.feedback(G * K, 1), w).magnitude.ravel()
    KS = control.frequency_response(control.feedback(K, G), w).magnitude.ravel()
    assert ours["complementary_sensitivity_peak"] == pytest.approx(T.max(), rel=1e-6)
    # K S tends to K(j∞) = kp (1 + td N) as G rolls off: the supremum is that limit, above every grid point
    k_inf = abs(float(control.ss(K).D[0, 0]))
    assert KS.max() <= k_inf * (1 + 1e-9)
    assert ours["control_sensitivity_peak"] == pytest.approx(max(KS.max(), k_inf), rel=1e-6)
    # and they are what assess reports (the goal values of a robust design)
    d = evaluator().assess(cf7).as_dict()
    assert d["disk_margin_alpha"] == ours["disk_margin_alpha"] and d["control_sensitivity_peak"] == ours[
        "control_sensitivity_peak"]
