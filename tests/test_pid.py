"""PID with derivative filter (tilt-pid-2017 eq. (10)), Table 4 and the Ziegler–Nichols rules (§4.1)."""

from __future__ import annotations

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railtune.controllers.pid import PID, ziegler_nichols
from railtune.controllers.ultimate import closed_loop_poles, ultimate_gain
from railtune.errors import ParameterError, ParameterTypeError
from railtune.lti import StateSpace
from railtune.lti.zpk import zpk_freqresp
from railtune.models.tilt import TiltEndView, minimal_zpk, tilt_design_plant, tilt_design_plant_zpk
from railtune.studies.papers.tilt_pid_2017.data import TABLE4_CONTROLLERS, ZN_ULTIMATE

W = np.logspace(-3, 5, 200)


def _formula(kp, ti, td, N, w):
    s = 1j * w
    return kp * (1 + 1 / (ti * s) + td * s / (s / N + 1))


@pytest.mark.parametrize("pid", [PID(0.2, 0.4, 0.1), PID(-1.5, 2.0, 0.0), PID(3.0, 0.05, 0.5, N=50.0)])
def test_representations_agree_with_eq10(pid):
    ref = _formula(pid.kp, pid.ti, pid.td, pid.N, W)
    np.testing.assert_allclose(pid.freqresp(W), ref, rtol=1e-10)
    np.testing.assert_allclose(pid.state_space().freqresp(W)[:, 0, 0], ref, rtol=1e-9)
    z, p, k = pid.zpk()
    np.testing.assert_allclose(zpk_freqresp(z, p, k, 1j * W), ref, rtol=1e-9)
    num, den = pid.transfer_function()
    tf = control.tf(num, den)
    np.testing.assert_allclose(tf(1j * W), ref, rtol=1e-8)
    ss = pid.state_space()
    assert ss.inputs == ("e",) and ss.outputs == ("u",)


def test_printed_normalisation():
    kp, ti, td, N = 0.2, 0.4, 0.1, 1000.0
    num, den = PID(kp, ti, td, N).transfer_function()
    np.testing.assert_allclose(num, [kp * ti * (1 + N * td), kp * (N * ti + 1), kp * N])
    np.testing.assert_allclose(den, [ti, N * ti, 0.0])


def test_pi_limit_has_no_filter_pole():
    pid = PID(2.0, 0.5)
    z, p, k = pid.zpk()
    assert z == pytest.approx([-2.0]) and p == pytest.approx([0.0]) and k == 2.0
    assert pid.state_space().nstates == 1 and pid.ki == 4.0 and pid.kd == 0.0


@pytest.mark.parametrize("kwargs, name", [
    ({"kp": float("nan"), "ti": 1.0}, "kp"), ({"kp": 1.0, "ti": 0.0}, "ti"), ({"kp": 1.0, "ti": -2.0}, "ti"),
    ({"kp": 1.0, "ti": 1.0, "td": -0.1}, "td"), ({"kp": 1.0, "ti": 1.0, "N": 0.0}, "N"),
    ({"kp": 1.0, "ti": float("inf")}, "ti"),
])
def test_validation(kwargs, name):
    with pytest.raises(ParameterError, match=rf"^{name}="):
        PID(**kwargs)


def test_validation_types_and_bad_coefficients():
    with pytest.raises(ParameterTypeError, match="kp"):
        PID("1", 1.0)
    with pytest.raises(ParameterError, match="den"):
        PID.from_transfer_function([1.0, 2.0, 3.0], [1.0, 2.0, 1.0])
    with pytest.raises(ParameterError, match="num"):
        PID.from_transfer_function([1.0, 2.0], [1.0, 2.0, 0.0])


@settings(max_examples=40, deadline=None)
@given(kp=st.floats(0.01, 10.0), ti=st.floats(0.01, 10.0), td=st.floats(0.0, 2.0), N=st.floats(10.0, 1e4))
def test_from_transfer_function_round_trip(kp, ti, td, N):
    fit = PID.from_transfer_function(*PID(kp, ti, td, N).transfer_function())
    assert fit.kp == pytest.approx(kp, rel=1e-7) and fit.ti == pytest.approx(ti, rel=1e-7)
    assert fit.N == pytest.approx(N, rel=1e-7) and fit.td == pytest.approx(td, rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("name", list(TABLE4_CONTROLLERS))
def test_table4_controllers_fit_the_filtered_pid(name):
    """Every printed controller is eq. (10) with N ≈ 1000 rad/s, reproduced to ±1 unit of its last digit."""
    num, den = TABLE4_CONTROLLERS[name]
    pid = PID.from_transfer_function(num, den)
    assert pid.N == pytest.approx(1000.0, rel=5e-4)
    n2, d2 = pid.transfer_function()
    for printed, fitted in zip(list(num) + list(den[:2]), list(n2) + list(d2[:2])):
        unit = 10.0 ** (np.floor(np.log10(abs(printed))) - 3)        # all printed to 4 significant figures
        assert abs(fitted - printed) <= unit, (name, printed, fitted)
    held = PID.from_transfer_function(num, den, N=1000.0)
    assert held.N == 1000.0 and held.kp == pytest.approx(pid.kp, rel=1e-3)


def test_ultimate_gain_of_eq6():
    """§4.1: k_u = 0.3243, T_u = 0.8255 s (paper, rounded: 0.325, 0.825 s), checked on closed-loop poles."""
    k_u, T_u = ultimate_gain(tilt_design_plant_zpk())
    assert k_u == pytest.approx(0.3243, abs=5e-5) and T_u == pytest.approx(0.8255, abs=5e-5)
    assert k_u == pytest.approx(ZN_ULTIMATE["k_u"], rel=3e-3) and T_u == pytest.approx(ZN_ULTIMATE["T_u"], rel=1e-3)
    G = tilt_design_plant()
    assert ultimate_gain(G) == pytest.approx((k_u, T_u), rel=1e-9)
    poles = closed_loop_poles(G, k_u)
    crit = poles[np.argmax(poles.real)]
    assert abs(crit.real) < 1e-6 and abs(crit.imag) == pytest.approx(2 * np.pi / T_u, rel=1e-8)
    assert closed_loop_poles(G, 0.99 * k_u).real.max() < 0 < closed_loop_poles(G, 1.01 * k_u).real.max()
    gm, _, _, wpc, _, _ = control.stability_margins(G.to_control())   # python-control cross-check
    assert gm == pytest.approx(k_u, rel=1e-5) and wpc == pytest.approx(2 * np.pi / T_u, rel=1e-5)


def test_ultimate_gain_textbook_cases():
    k_u, T_u = ultimate_gain(([], [-1.0, -1.0, -1.0], 1.0))               # 1/(s+1)³: k_u 8, ω_u √3
    assert k_u == pytest.approx(8.0, rel=1e-9) and T_u == pytest.approx(2 * np.pi / np.sqrt(3), rel=1e-9)
    k_u, T_u = ultimate_gain(([], [-1.0], -2.0))                           # −2/(s+1): root through s = 0
    assert k_u == pytest.approx(0.5) and T_u == float("inf")
    assert ultimate_gain(([], [-1.0], 1.0)).k_u == float("inf")             # never unstable
    with pytest.raises(ParameterError, match="plant"):
        ultimate_gain(([], [1.0], 1.0))
    with pytest.raises(ParameterError, match="plant"):
        ultimate_gain("G")


def test_ziegler_nichols_rules():
    pid = ziegler_nichols(0.4, 2.0)
    assert (pid.kp, pid.ti, pid.td, pid.N) == pytest.approx((0.24, 1.0, 0.25, 1000.0))
    det = ziegler_nichols(0.4, 2.0, variant="detuned")
    assert (det.kp, det.ti, det.td) == pytest.approx((0.24, 0.5, 0.25))
    with pytest.raises(ParameterError, match="variant"):
        ziegler_nichols(0.4, 2.0, variant="tyreus")
    with pytest.raises(ParameterError, match="k_u"):
        ziegler_nichols(-0.4, 2.0)


def _coefficients(pid: PID) -> np.ndarray:
    num, den = pid.transfer_function()
    return np.concatenate([num, den[:2]])


@pytest.mark.parametrize("variant, name", [("original", "Z-N PID (Original)"), ("detuned", "Z-N PID (De-tuned)")])
def test_ziegler_nichols_reproduces_table4(variant, name):
    """Z-N from eq. (6) gives Table 4's Z-N rows within 0.15 %, not to the printed digits (≤ 0.03 %).

    The printed rows imply k_u ≈ 0.3245, T_u ≈ 0.8258 s, i.e. an ultimate point computed on the unrounded
    plant: the identified full model (k_u 0.32441, T_u 0.82572 s) reproduces them within 0.03 %
    (≤ 2 units of the last printed digit).
    """
    num, den = TABLE4_CONTROLLERS[name]
    printed = np.concatenate([num, den[:2]])
    from_eq6 = _coefficients(ziegler_nichols(*ultimate_gain(tilt_design_plant_zpk()), variant=variant))
    err6 = np.abs(from_eq6 / printed - 1)
    assert err6.max() < 1.5e-3
    assert err6.max() > 5e-4                        # eq. (6) is not precise enough for the printed digits
    full = minimal_zpk(TiltEndView().state_space(), "delta_ti", "y_ecd")
    from_full = _coefficients(ziegler_nichols(*ultimate_gain(full), variant=variant))
    assert np.abs(from_full / printed - 1).max() < 3e-4


def test_closed_loop_matches_python_control():
    """Unity feedback of PID × eq. (6) with railtune.lti and with python-control: same poles."""
    from railtune.lti import feedback, series

    pid = PID.from_transfer_function(*TABLE4_CONTROLLERS["CF8"])
    G = tilt_design_plant()
    ours = np.sort_complex(feedback(series(pid.state_space(), G), StateSpace.gain(1.0)).poles())
    ref = control.feedback(G.to_control() * control.tf(*pid.transfer_function()), 1)
    theirs = np.sort_complex(control.poles(control.ss(ref)))
    assert len(ours) == 13
    for p in ours:
        assert np.min(np.abs(theirs - p)) < 1e-6 * max(abs(p), 1.0)
    assert np.all(ours.real < 0)
