"""railtune.lti frequency-domain tools vs python-control / SciPy on random systems."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
import scipy.signal as sig
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import solve_continuous_lyapunov

from railtune.errors import ParameterError
from railtune.lti import (
    StateSpace,
    bandwidth_from_sensitivity,
    damping_ratios,
    default_omega,
    freqresp,
    freqresp_batch,
    h2_norm,
    hinf_peak,
    loop_margins,
    min_damping,
    sensitivity_peak,
    zpk_freqresp,
)


def random_stable(rng, n, m=1, p=1, wlo=0.3, whi=30.0, zeta=(0.05, 0.9), feedthrough=True):
    A = np.zeros((n, n))
    k = 0
    while k < n:
        w = np.exp(rng.uniform(np.log(wlo), np.log(whi)))
        if k + 1 < n and rng.random() < 0.7:
            z = rng.uniform(*zeta)
            sg, wd = -z * w, w * np.sqrt(1 - z * z)
            A[k:k + 2, k:k + 2] = [[sg, wd], [-wd, sg]]
            k += 2
        else:
            A[k, k] = -w
            k += 1
    Q1, _ = np.linalg.qr(rng.standard_normal((n, n)))
    Q2, _ = np.linalg.qr(rng.standard_normal((n, n)))
    T = Q1 @ np.diag(np.exp(rng.uniform(-0.7, 0.7, n))) @ Q2
    A = T @ A @ np.linalg.inv(T)
    D = rng.standard_normal((p, m)) if feedthrough else np.zeros((p, m))
    return StateSpace(A, rng.standard_normal((n, m)), rng.standard_normal((p, n)), D)


# ---------------------------------------------------------------------------------------------- freqresp
@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(1, 7), m=st.integers(1, 3), p=st.integers(1, 3))
def test_freqresp_vs_control(seed, n, m, p):
    rng = np.random.default_rng(seed)
    s = random_stable(rng, n, m, p)
    w = np.concatenate([[0.0], np.logspace(-2, 3, 40)])
    G = freqresp(s.A, s.B, s.C, s.D, w)
    assert G.shape == (len(w), p, m)
    mag, phase, _ = ct.frequency_response(s.to_control(), w, squeeze=False)
    ref = np.moveaxis(mag * np.exp(1j * phase), -1, 0)
    np.testing.assert_allclose(G, ref, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(s.freqresp(w), G, rtol=0, atol=0)


@pytest.mark.parametrize("seed", range(4))
def test_freqresp_siso_vs_scipy_and_batch(seed):
    rng = np.random.default_rng(seed)
    systems = [random_stable(rng, 5) for _ in range(6)]
    w = np.logspace(-2, 2.5, 50)
    batch = freqresp_batch(np.stack([s.A for s in systems]), np.stack([s.B[:, 0] for s in systems]),
                           np.stack([s.C[0] for s in systems]), np.array([s.D[0, 0] for s in systems]), w)
    assert batch.shape == (6, len(w))
    for k, s in enumerate(systems):
        _, H = sig.freqresp((s.A, s.B, s.C, s.D), w)
        np.testing.assert_allclose(freqresp(s.A, s.B, s.C, s.D, w)[:, 0, 0], H, rtol=1e-9)
        np.testing.assert_allclose(batch[k], H, rtol=1e-9)


def test_freqresp_edge_cases():
    g = np.array([[2.0, -1.0]])
    G = freqresp(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), g, [0.0, 1.0, 5.0])
    assert G.shape == (3, 1, 2) and np.all(G == g)
    # a pole on the axis gives a non-finite value at that frequency only (no exception)
    G = freqresp(np.zeros((1, 1)), [[1.0]], [[1.0]], [[0.0]], [0.0, 2.0])
    assert np.isnan(G[0, 0, 0]) and G[1, 0, 0] == pytest.approx(1 / 2j)
    b = freqresp_batch(np.zeros((2, 0, 0)), np.zeros((2, 0)), np.zeros((2, 0)), np.array([1.0, 3.0]), [1.0, 2.0])
    np.testing.assert_array_equal(b, [[1, 1], [3, 3]])
    w = default_omega(np.array([-1.0, -100.0]))
    assert w[0] == pytest.approx(1e-2) and w[-1] == pytest.approx(1e4)
    with pytest.raises(ParameterError):
        default_omega(np.array([-1.0]), points_per_decade=0)


# ---------------------------------------------------------------------------------------------- norms
@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(1, 8), m=st.integers(1, 3), p=st.integers(1, 3))
def test_h2_vs_control_and_lyapunov(seed, n, m, p):
    rng = np.random.default_rng(seed)
    s = random_stable(rng, n, m, p, feedthrough=False)
    h = h2_norm(s)
    assert h == pytest.approx(ct.norm(s.to_control(), p=2), rel=1e-8)
    Q = solve_continuous_lyapunov(s.A.T, -s.C.T @ s.C)              # observability Gramian
    assert h == pytest.approx(np.sqrt(np.trace(s.B.T @ Q @ s.B)), rel=1e-8)


@pytest.mark.parametrize("seed", range(3))
def test_h2_vs_frequency_integral(seed):
    rng = np.random.default_rng(seed)
    s = random_stable(rng, 4, 2, 2, wlo=0.5, whi=5.0, zeta=(0.2, 0.9), feedthrough=False)
    from scipy.integrate import quad

    # ‖G‖₂² = (1/π) ∫₀^∞ ‖G(jω)‖_F² dω (the integrand is even), adaptive quadrature
    def f(w):
        return float(np.sum(np.abs(freqresp(s.A, s.B, s.C, s.D, [w])) ** 2))

    val = sum(quad(f, a, b, limit=200, epsabs=0, epsrel=1e-10)[0] for a, b in [(0, 1), (1, 10), (10, np.inf)]) / np.pi
    assert h2_norm(s) == pytest.approx(np.sqrt(val), rel=1e-8)


def test_h2_vs_white_noise_covariance():
    """E[y²] under unit-intensity white noise is ‖G‖₂²: exact discretisation of a long simulation."""
    from scipy.linalg import expm

    rng = np.random.default_rng(5)
    s = random_stable(rng, 3, 1, 1, wlo=1.0, whi=4.0, zeta=(0.3, 0.9), feedthrough=False)
    h = 0.05
    n = s.nstates
    # exact sampled process: x_{k+1} = Φ x_k + w_k, cov(w) = ∫₀ʰ e^{As} B Bᵀ e^{Aᵀs} ds (Van Loan)
    M = np.block([[-s.A, s.B @ s.B.T], [np.zeros((n, n)), s.A.T]]) * h
    E = expm(M)
    Phi = E[n:, n:].T
    Qd = Phi @ E[:n, n:]
    L = np.linalg.cholesky((Qd + Qd.T) / 2)
    N = 200_000
    noise = rng.standard_normal((N, n)) @ L.T
    x = np.zeros(n)
    # block recursion via scipy.signal.lfilter is not MIMO: run the state recursion in chunks
    xs = np.empty((N, n))
    for k in range(N):
        x = Phi @ x + noise[k]
        xs[k] = x
    y = xs[2000:] @ s.C[0]
    assert np.var(y) == pytest.approx(h2_norm(s) ** 2, rel=0.08)


def test_h2_special_cases():
    assert h2_norm(StateSpace([[0.5]], [[1.0]], [[1.0]], [[0.0]])) == np.inf
    assert h2_norm(StateSpace([[-0.5]], [[1.0]], [[1.0]], [[0.1]])) == np.inf
    assert h2_norm(StateSpace.gain(0.0)) == 0.0
    # 1/(s+a): ‖G‖₂² = 1/(2a)
    assert h2_norm(StateSpace([[-2.0]], [[1.0]], [[1.0]], [[0.0]])) == pytest.approx(0.5)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(1, 7), m=st.integers(1, 2), p=st.integers(1, 2),
       light=st.booleans())
def test_hinf_vs_control_norm(seed, n, m, p, light):
    rng = np.random.default_rng(seed)
    s = random_stable(rng, n, m, p, zeta=(0.002, 0.02) if light else (0.05, 0.9))
    peak, wpk = hinf_peak(s)
    # python-control 0.10.2's Hamiltonian bisection fails for non-square D: pad to square with zeros
    k = max(m, p)
    sq = StateSpace(s.A, np.hstack([s.B, np.zeros((n, k - m))]), np.vstack([s.C, np.zeros((k - p, n))]),
                    np.pad(s.D, ((0, k - p), (0, k - m))))
    ref = ct.norm(sq.to_control(), p="inf", tol=1e-10)
    assert peak == pytest.approx(ref, rel=1e-6)
    # the reported frequency attains the peak
    if np.isfinite(wpk):
        G = freqresp(s.A, s.B, s.C, s.D, [wpk])[0]
        assert np.linalg.norm(G, 2) == pytest.approx(peak, rel=1e-9)


def test_hinf_two_sharp_resonances_vs_dense_grid():
    # two resonances with ζ = 1e-3: the lower, taller one must win; a coarse grid alone would miss it
    poles = np.array([-1e-3 * 3 + 3j, -1e-3 * 3 - 3j, -1e-3 * 40 + 40j, -1e-3 * 40 - 40j])
    s = StateSpace.from_zpk([-5.0], poles, 200.0)
    peak, wpk = hinf_peak(s)
    w = np.linspace(2.9, 3.1, 400001)
    dense = np.max(np.abs(zpk_freqresp([-5.0], poles, 200.0, 1j * w)))
    assert peak == pytest.approx(dense, rel=1e-7) and wpk == pytest.approx(3.0, rel=1e-3)
    assert hinf_peak(StateSpace([[0.1]], [[1.0]], [[1.0]], [[0.0]]))[0] == np.inf
    # high-frequency limit: D dominates
    hp = StateSpace([[-1.0]], [[1.0]], [[-1.0]], [[2.0]])            # (2s + 1)/(s + 1)
    assert hinf_peak(hp) == (2.0, np.inf)
    with pytest.raises(ParameterError):
        hinf_peak(hp, omega=[-1.0, 2.0])


# ---------------------------------------------------------------------------------------------- margins
def random_loop(rng):
    """A loop k·G with lightly damped modes (several gain and phase crossovers), closed-loop stable or not."""
    wn = np.sort(np.exp(rng.uniform(np.log(0.5), np.log(50), 3)))
    zeta = rng.uniform(0.02, 0.3, 3)
    poles = np.concatenate([(-zeta + 1j * np.sqrt(1 - zeta**2)) * wn, (-zeta - 1j * np.sqrt(1 - zeta**2)) * wn,
                            [-rng.uniform(0.05, 0.5)]])
    zeros = np.concatenate([-np.exp(rng.uniform(np.log(0.3), np.log(30), 2)), [rng.uniform(-60, 60)]])
    G = ct.zpk(zeros, poles, 1.0)
    k = float(np.exp(rng.uniform(-1, 2))) / max(abs(G(0)), 1e-6)
    return ct.zpk(zeros, poles, k), zeros, poles, k


@pytest.mark.parametrize("seed", range(25))
def test_margins_vs_control_all_crossovers(seed):
    rng = np.random.default_rng(seed)
    Lc, zeros, poles, k = random_loop(rng)

    def L(w):
        return zpk_freqresp(zeros, poles, k, 1j * np.asarray(w))

    w = np.logspace(-3, 4, 7000)
    m = loop_margins(L, w)
    gm, pm, _, wpc, wgc, _ = ct.stability_margins(Lc, returnall=True)
    # ω = 0 is a phase crossover when L(0) is real and negative (python-control lists it too)
    at_zero = wpc == 0.0
    assert (0.0 in m.phase_crossovers) == bool(np.any(at_zero))
    if np.any(at_zero):
        assert m.gain_margins[m.phase_crossovers.index(0.0)] == pytest.approx(gm[at_zero][0], rel=1e-9)
    inband = (wpc > w[0]) & (wpc < w[-1])
    gm, wpc = gm[inband | at_zero], wpc[inband | at_zero]
    np.testing.assert_allclose(m.phase_crossovers, wpc, rtol=1e-7)
    np.testing.assert_allclose(m.gain_margins, gm, rtol=1e-6)
    np.testing.assert_allclose(m.gain_crossovers, wgc, rtol=1e-7)
    np.testing.assert_allclose(m.phase_margins_deg, pm, atol=1e-5)
    # selection rules of tilt-design-plant.md applied to python-control's lists
    if len(gm):
        j = int(np.argmin(np.abs(np.log(gm))))
        assert m.gain_margin == pytest.approx(gm[j], rel=1e-6) and m.w_phase_crossover == pytest.approx(wpc[j])
    else:
        assert m.gain_margin == np.inf and np.isnan(m.w_phase_crossover)
    if len(pm):
        j = int(np.argmin(np.abs(pm)))                  # the gain crossover nearest instability
        assert m.phase_margin_deg == pytest.approx(pm[j], abs=1e-5)
        assert m.w_gain_crossover == pytest.approx(wgc[j], rel=1e-7)
    # ‖S‖∞ and ω_B against a dense evaluation of python-control's response
    S = 1.0 / (1.0 + Lc(1j * w))
    Ms, wMs = sensitivity_peak(L, w)
    assert Ms >= np.max(np.abs(S)) * (1 - 1e-12)
    if 0.0 < wMs < np.inf:
        wd = np.linspace(max(wMs * 0.99, w[0]), min(wMs * 1.01, w[-1]), 20001)
        assert Ms == pytest.approx(np.max(np.abs(1.0 / (1.0 + Lc(1j * wd)))), rel=1e-7)
    else:                            # the supremum is a limit ω → 0 or ω → ∞ (the grid edge is not the answer)
        w_end = w[0] * 1e-6 if wMs == 0.0 else w[-1] * 1e6
        assert Ms == pytest.approx(abs(1.0 / (1.0 + Lc(1j * w_end))), rel=1e-9)
    wb = bandwidth_from_sensitivity(L, w)
    first = int(np.argmax(np.abs(S) >= 1 / np.sqrt(2)))
    if first == 0:                                                  # already above the level at w[0]
        assert wb == 0.0
    else:
        assert w[first - 1] <= wb <= w[first]
        assert abs(1.0 / (1.0 + Lc(1j * wb))) == pytest.approx(1 / np.sqrt(2), rel=1e-9)


def test_margins_simple_known_loop():
    # L = 4/(s+1)^3: phase crossover at √3, GM = 8/4 = 2; single gain crossover
    def L(w):
        return 4.0 / (1j * np.asarray(w) + 1.0) ** 3

    w = np.concatenate([[0.0], np.logspace(-3, 3, 2000)])           # a grid starting at 0 is fine
    m = loop_margins(L, w)
    assert m.w_phase_crossover == pytest.approx(np.sqrt(3.0), rel=1e-10)
    assert m.gain_margin == pytest.approx(2.0, rel=1e-10) and m.gain_margin_db == pytest.approx(6.0206, abs=1e-4)
    wc = np.sqrt(4.0 ** (2 / 3) - 1.0)
    assert m.w_gain_crossover == pytest.approx(wc, rel=1e-10)
    assert m.phase_margin_deg == pytest.approx(180 - 3 * np.degrees(np.arctan(wc)), rel=1e-9)
    assert bandwidth_from_sensitivity(L, w) < wc
    assert sensitivity_peak(L, w)[0] > 1
    # no crossovers at all
    m0 = loop_margins(lambda w: 0.1 / (1j * np.asarray(w) + 1.0), w)
    assert m0.gain_margin == np.inf and m0.phase_margin_deg == np.inf and np.isnan(m0.w_gain_crossover)
    # |S| above the level from the start: ω_B = 0
    assert bandwidth_from_sensitivity(lambda w: -0.5 + 0 * np.asarray(w), w) == 0.0
    assert bandwidth_from_sensitivity(lambda w: 1e6 / (1j * np.asarray(w) + 1e-3) ** 0 * 0 + 1e6, w) == np.inf
    with pytest.raises(ParameterError):
        loop_margins(L, w[::-1])
    with pytest.raises(ParameterError):
        bandwidth_from_sensitivity(L, w, level=0.0)


# ---------------------------------------------------------------------------------------------- damping
@pytest.mark.parametrize("seed", range(5))
def test_damping_vs_control_damp(seed):
    rng = np.random.default_rng(seed)
    s = random_stable(rng, 7)
    wn, zeta, poles = ct.damp(s.to_control(), doprint=False)
    ours = damping_ratios(s.poles())
    np.testing.assert_allclose(np.sort(ours), np.sort(zeta), rtol=1e-9)
    assert min_damping(s.poles()) == pytest.approx(np.min(zeta), rel=1e-9)
    assert min_damping([]) == 1.0
    assert min_damping([0.0, -1.0, 0.5]) == -1.0                       # origin ignored, unstable pole < 0
