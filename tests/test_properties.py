"""Property-based tests of the kernels on the package's own closed loops (hypothesis, derandomised).

Extends the generic kernel tests (tests/test_lti_*.py, tests/test_fractional_*.py) to the objects the
studies evaluate:

* ride quality (H2, batched kernel) of random self-zero-skyhook quarter cars vs the variance of a long
  exactly-sampled response to white track velocity of the one-sided PSD 4π² A_r v (units included);
* tilt loop margins (PID × design plant eq. (6)) vs python-control's ``stability_margins``;
* Oustaloup with ``keep_integer_part``: the error against the band-limited target shrinks with order and
  the realisation matches the zero-pole-gain evaluation;
* max deflection (exact modal/FOH peak) vs ``scipy.signal.lsim`` on a fine grid;
* the w = s^(1/v) stability test of the tiCsky characteristic pseudo-polynomial vs the argument-principle
  verdict of the exact path and vs the poles of a wide-band order-40 Oustaloup closed loop.
"""

from __future__ import annotations

from fractions import Fraction

import control as ct
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.linalg import expm
from scipy.signal import lfilter, lsim

from railtune.comfort.ride_quality import G as GRAVITY
from railtune.controllers import PID, FractionalIntegratorSkyhook, SelfZeroSkyhook, routh_hurwitz_wfc_max
from railtune.controllers.fractional_skyhook import Approximation
from railtune.fractional import commensurate_stability, fractional_power_response, oustaloup
from railtune.metrics import assess_quarter_car
from railtune.metrics.batch_quarter_car import assess_quarter_car_batch
from railtune.metrics.fractional_exact import rhp_zero_count
from railtune.models import QuarterCar, tilt_design_plant_zpk, tilt_loop_metrics
from railtune.track import GradientProfile, VerticalIrregularity


def props(max_examples: int) -> settings:
    """Bounded, derandomised (deterministic) settings without a deadline."""
    return settings(max_examples=max_examples, deadline=None, derandomize=True, database=None)


# ------------------------------------------------------------------------------ H2 vs simulated variance
@props(4)
@given(w_ig=st.floats(0.3, 1.5), frac=st.floats(0.1, 0.8), zeta=st.floats(0.55, 1.0), seed=st.integers(0, 2**31))
def test_ride_quality_vs_variance_of_simulated_response(w_ig, frac, zeta, seed):
    c_t = 190e3 * w_ig
    veh = QuarterCar()
    w_fc = frac * routh_hurwitz_wfc_max(c_t, veh.m, veh.k_s, zeta)
    irr = VerticalIrregularity()
    rq = float(assess_quarter_car_batch(veh, "self-zero-skyhook", {"c_t": c_t, "w_fc": w_fc, "zeta": zeta},
                                        irregularity=irr)["ride_quality_pct_g"])
    loop = veh.close(SelfZeroSkyhook(c_t, w_fc, zeta)).select(outputs="zm_ddot")
    A, B, C = loop.A, loop.B, loop.C[0]
    n = A.shape[0]
    # white noise of one-sided PSD S0 [(m/s)²/Hz] has intensity S0/2: sample the process exactly (Van Loan)
    q = irr.velocity_psd_level / 2.0
    h = 0.02
    M = np.block([[-A, q * B @ B.T], [np.zeros((n, n)), A.T]]) * h
    E = expm(M)
    Phi = E[n:, n:].T
    Qd = Phi @ E[:n, n:]
    L = np.linalg.cholesky((Qd + Qd.T) / 2.0)
    N = 300_000
    e = np.random.default_rng(seed).standard_normal((N, n))
    # y_k = C x_k, x_{k+1} = Φ x_k + L e_k: one SISO filter per noise channel (z⁻¹ C (I − Φ z⁻¹)⁻¹ L_j)
    y = np.zeros(N)
    char = np.real(np.poly(np.linalg.eigvals(Phi)))
    for j in range(n):
        num = np.zeros(n + 1)
        Pk = np.eye(n)
        # numerator of C adj(zI − Φ) L_j z⁻¹ via the Faddeev–LeVerrier recursion
        coeffs = []
        for k in range(1, n + 1):
            coeffs.append(C @ Pk @ L[:, j])
            Pk = Phi @ Pk + char[k] * np.eye(n)
        num[1:] = coeffs
        y += lfilter(num, char, e[:, j])
    var = float(np.var(y[5000:]))
    # correlation time ≲ 1/(ζ_min ω) ≈ 2 s → relative s.d. of the variance ≈ sqrt(2·2/6000) ≈ 3 %
    assert 100.0 / GRAVITY * np.sqrt(var) == pytest.approx(rq, rel=0.12)


# ------------------------------------------------------------------------------ margins vs python-control
@props(10)
@given(kp=st.floats(0.02, 0.6), ti=st.floats(0.05, 3.0), td=st.floats(0.0, 0.3))
def test_tilt_loop_margins_vs_python_control(kp, ti, td):
    pid = PID(kp, ti, td)
    ours = tilt_loop_metrics(pid)
    z, p, k = tilt_design_plant_zpk()
    num, den = pid.transfer_function()
    Lc = ct.zpk(z, p, k) * ct.tf(num, den)
    gm, pm, _, wpc, wgc, _ = ct.stability_margins(Lc, returnall=True)
    wpc = np.atleast_1d(wpc)
    gm = np.atleast_1d(gm)[(wpc > 1e-6) & (wpc < 1e5) & np.isfinite(np.atleast_1d(gm))]
    pm = np.atleast_1d(pm)
    if gm.size:
        j = int(np.argmin(np.abs(np.log(gm))))              # the crossover nearest 0 dB (tilt-design-plant.md)
        assert ours["gain_margin_db"] == pytest.approx(20 * np.log10(gm[j]), abs=1e-6)
    else:
        assert ours["gain_margin_db"] == float("inf")
    if pm.size:
        # the gain crossover nearest instability: smallest |PM| (docs/conventions.md; python-control, MATLAB)
        assert ours["phase_margin_deg"] == pytest.approx(float(pm[np.argmin(np.abs(pm))]), abs=1e-5)
    # closed-loop stability verdict vs python-control's feedback poles
    cl = ct.feedback(Lc, 1)
    assert ours["closed_loop_stable"] == bool(np.all(np.real(cl.poles()) < 0))


# ------------------------------------------------------------------------------ Oustaloup with integer part
@props(12)
@given(nu=st.floats(-2.9, 2.9).filter(lambda x: abs(x - round(x)) > 0.05), log_wb=st.floats(-3, 0),
       decades=st.floats(2.0, 7.0), rule=st.sampled_from(["floor", "round"]))
def test_oustaloup_integer_part_error_shrinks_and_realisation_matches(nu, log_wb, decades, rule):
    wb, wh = 10.0 ** log_wb, 10.0 ** (log_wb + decades)
    w = np.logspace(log_wb, log_wb + decades, 300)
    n_int = int(np.floor(nu)) if rule == "floor" else int(round(nu))
    f = nu - n_int
    target = (1j * w) ** n_int * wh ** f * ((1j * w + wb) / (1j * w + wh)) ** f
    errs = []
    for order in (1, 3, 7, 13):
        G = oustaloup(nu, wb, wh, order, keep_integer_part=True, integer_part=rule)
        assert G.zeros.size - G.poles.size == n_int
        errs.append(float(np.max(np.abs(np.log(G.freqresp(w) / target)))))
        if G.is_proper:
            Hs = G.to_ss().freqresp(w)[:, 0, 0]
            assert np.max(np.abs(Hs / G.freqresp(w) - 1.0)) < 1e-9
    assert all(b < a for a, b in zip(errs, errs[1:])), errs
    # the band-limitation error only involves the fractional part f (s^n is exact): at most
    # |f|·|log((1 + ω_b/jω)(1 + jω/ω_h))| ≤ |f|·(|log(1 − j)| + 0.02) in the band (≥ 2 decades wide)
    band = np.abs(np.log(target / fractional_power_response(nu, w)))
    assert np.max(band) <= abs(f) * (abs(np.log(1 - 1j)) + 0.02)
    G = oustaloup(nu, wb, wh, 13, keep_integer_part=True, integer_part=rule)
    assert np.all(np.abs(np.log(G.freqresp(w) / fractional_power_response(nu, w))) <= band + errs[-1] + 1e-12)


# ------------------------------------------------------------------------------ exact peak vs lsim
@props(8)
@given(w_ig=st.floats(0.1, 2.0), frac=st.floats(0.05, 0.95), zeta=st.floats(0.55, 1.0),
       accel=st.floats(0.2, 1.0))
def test_max_deflection_vs_lsim(w_ig, frac, zeta, accel):
    veh = QuarterCar()
    c_t = 190e3 * w_ig
    w_fc = frac * routh_hurwitz_wfc_max(c_t, veh.m, veh.k_s, zeta)
    grad = GradientProfile(accel_limit=accel)
    ctrl = SelfZeroSkyhook(c_t, w_fc, zeta)
    ours = assess_quarter_car(veh, ctrl, gradient=grad).max_deflection_mm
    loop = veh.close(ctrl).select(outputs="deflection")
    slow = float(np.min(-loop.poles().real))
    t = np.linspace(0.0, grad.transition_time + 12.0 / slow, 60_001)
    _, y, _ = lsim((loop.A, loop.B, loop.C, loop.D), grad.velocity(t), t)
    ref = 1e3 * float(np.max(np.abs(y)))
    assert ours >= ref * (1 - 1e-9)                     # ours is the supremum over all t ≥ 0
    assert ours == pytest.approx(ref, rel=2e-4)


# ------------------------------------------------------------------------------ fractional stability
@props(15)
@given(q=st.integers(2, 6), pfrac=st.floats(0.05, 0.95), w_fc=st.floats(0.5, 9.0), zeta=st.floats(0.55, 1.0),
       gain=st.floats(0.3, 2.0))
def test_tiCsky_stability_three_ways(q, pfrac, w_fc, zeta, gain):
    """χ(s)(s² + 2ζω s + ω²) = (m s² + k_s)(s² + 2ζω s + ω²) + k_t s^(4 − α), α = 1/n = p/q."""
    p = max(1, min(q - 1, round(pfrac * q)))
    alpha = Fraction(p, q)                             # α ∈ (0, 1): n ∈ (1, ∞)
    veh = QuarterCar()
    k_t = 190e3 * gain
    a1, a0 = 2 * zeta * w_fc, w_fc ** 2
    coeffs = [veh.m, veh.m * a1, veh.m * a0 + veh.k_s, veh.k_s * a1, veh.k_s * a0, k_t]
    orders = [Fraction(4), Fraction(3), Fraction(2), Fraction(1), Fraction(0), 4 - alpha]
    verdict = commensurate_stability(coeffs, orders)
    assume(abs(verdict.margin) > 0.02 / verdict.v)     # clear of the boundary
    ctrl = FractionalIntegratorSkyhook(k_t, 1.0 / float(alpha), w_fc, zeta)
    assert (rhp_zero_count(veh, ctrl) == 0) == verdict.stable
    approx = FractionalIntegratorSkyhook(k_t, 1.0 / float(alpha), w_fc, zeta,
                                         Approximation("oustaloup", 40, (1e-5, 1e5)))
    poles = veh.close(approx).poles()
    assert bool(np.all(poles.real < 0)) == verdict.stable
    if not verdict.stable:   # the unstable approximant poles are the first-sheet roots s = w^v
        for s in verdict.s_roots[verdict.s_roots.real > 0]:
            assert np.min(np.abs(poles - s)) < 0.02 * abs(s)
