"""Batched kernels (railtune.lti.batched) and the batched quarter-car metrics vs the single-point path."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import solve_continuous_lyapunov

from railtune.controllers.skyhook import PureSkyhook, SelfZeroSkyhook
from railtune.lti import StateSpace, freqresp_batch, min_damping, peak_abs_output, pwl_response, sensitivity_peak
from railtune.lti.batched import (
    METHOD_FALLBACK,
    METHOD_MODAL,
    METHOD_UNSTABLE,
    freqresp_siso_batch,
    h2_squared_batch,
    min_damping_batch,
    modal_batch,
    peak_abs_output_batch,
    pwl_response_modal_batch,
    residues_batch,
    sensitivity_peak_batch,
)
from railtune.metrics import METRIC_KEYS, assess_quarter_car
from railtune.metrics.batch_quarter_car import (
    BATCH_FAMILIES,
    ClosedLoopBatch,
    assess_quarter_car_batch,
    batch_to_records,
    close_active_loop_batch,
    loop_from_controller,
    register_batch_family,
)
from railtune.models import QuarterCar
from railtune.track import GradientProfile

RTOL = 1e-9


@pytest.fixture
def registered():
    """register_batch_family for one test, removed from the global registry afterwards."""
    names: list[str] = []

    def add(name, build, parameters):
        register_batch_family(name, build, parameters)
        names.append(name)

    yield add
    for name in names:
        BATCH_FAMILIES.pop(name, None)
T_KNOTS = np.array([0.0, 1.1])
U_KNOTS = np.array([0.0, 0.55])


# --------------------------------------------------------------------------------------------- helpers
def random_stable(rng: np.random.Generator, n: int, wlo: float = 0.3, whi: float = 30.0,
                  zeta: tuple[float, float] = (0.05, 0.9)) -> np.ndarray:
    """A random real stable A (n, n) with well-separated poles, in a random real basis."""
    J = np.zeros((n, n))
    k = 0
    while k < n:
        w = np.exp(rng.uniform(np.log(wlo), np.log(whi)))
        if k + 1 < n and rng.random() < 0.7:
            z = rng.uniform(*zeta)
            sg, wd = -z * w, w * np.sqrt(1 - z * z)
            J[k:k + 2, k:k + 2] = [[sg, wd], [-wd, sg]]
            k += 2
        else:
            J[k, k] = -w
            k += 1
    T = rng.standard_normal((n, n)) + 2.0 * np.eye(n)
    return T @ J @ np.linalg.inv(T)


def near_defective(rng: np.random.Generator, delta: float) -> np.ndarray:
    """4 states: two complex pairs δ apart (relative), coupled (non-normal) → κ(V) ~ 1/δ."""
    w0, z0 = rng.uniform(1.0, 5.0), rng.uniform(0.05, 0.5)
    p1 = complex(-z0 * w0, w0 * np.sqrt(1 - z0 ** 2))
    p2 = p1 * (1 + delta * (1 + 1j))
    J = np.zeros((4, 4))
    for k, p in enumerate((p1, p2)):
        J[2 * k:2 * k + 2, 2 * k:2 * k + 2] = [[p.real, p.imag], [-p.imag, p.real]]
    J[0:2, 2:4] = rng.standard_normal((2, 2))
    T = rng.standard_normal((4, 4)) + 2.0 * np.eye(4)
    return T @ J @ np.linalg.inv(T)


def lyap_h2sq(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> float:
    P = solve_continuous_lyapunov(A, -np.outer(B, B))
    return float(C @ P @ C)


def rel(a: float, b: float) -> float:
    return abs(a - b) / max(abs(b), 1e-300)


# ------------------------------------------------------------------------------------------ modal / H2
def test_modal_batch_poles_and_residues():
    rng = np.random.default_rng(0)
    A = np.stack([random_stable(rng, 5) for _ in range(20)])
    B, C = rng.standard_normal((20, 5)), rng.standard_normal((20, 5))
    mb = modal_batch(A)
    assert mb.ok.all() and mb.stable.all()
    r = residues_batch(mb, B, C)
    w = np.array([0.1, 1.0, 7.0])
    G = np.sum(r[:, None, :] / (1j * w[None, :, None] - mb.lam[:, None, :]), axis=2)
    np.testing.assert_allclose(G, freqresp_batch(A, B, C, np.zeros(20), w), rtol=1e-11)


def test_h2_modal_matches_lyapunov_random():
    rng = np.random.default_rng(1)
    for n in (1, 2, 3, 4, 7, 15):
        A = np.stack([random_stable(rng, n) for _ in range(30)])
        B, C = rng.standard_normal((30, n)), rng.standard_normal((30, n))
        res = h2_squared_batch(A, B, C)
        ref = np.array([lyap_h2sq(A[i], B[i], C[i]) for i in range(30)])
        assert np.mean(res.fallback) < 0.2
        np.testing.assert_allclose(res.h2sq, ref, rtol=RTOL)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), n=st.integers(1, 10), wlo=st.floats(0.01, 1.0),
       spread=st.floats(1.0, 1e3), zmin=st.floats(0.005, 0.5))
def test_h2_modal_formula_property(seed, n, wlo, spread, zmin):
    """Σ_ij r_i r_j*/−(λ_i + λ_j*) (or its flagged fallback) equals trace(C P Cᵀ) for any stable system.

    With spread = 1 the generator can draw repeated real poles (e.g. seed 56667700, n = 10: a double pole at −1
    in a basis with ‖A‖ = 2e4, κ_F = 7.5e4). H2 is then itself ill-conditioned: rounding A's entries moves it by
    ~ε κ_F² relative, and two exact methods (the balanced and the unbalanced Lyapunov solution) differ by 1.6e-8
    while frequency-domain quadrature sides with neither to better than 3e-11. The kernel flags such points
    (``fallback``); there the comparison allows that conditioning bound, elsewhere 1e-9."""
    rng = np.random.default_rng(seed)
    A = random_stable(rng, n, wlo=wlo, whi=wlo * spread, zeta=(zmin, 0.95))[None]
    B, C = rng.standard_normal((1, n)), rng.standard_normal((1, n))
    res = h2_squared_batch(A, B, C)
    cond = float(modal_batch(A).cond[0])
    tol = RTOL if not res.fallback[0] else max(RTOL, 10.0 * np.finfo(float).eps * cond ** 2)
    assert rel(res.h2sq[0], lyap_h2sq(A[0], B[0], C[0])) < tol


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), log_delta=st.floats(-12.0, -1.0))
def test_h2_near_repeated_poles_property(seed, log_delta):
    """Near-defective systems: the error estimate sends every inaccurate point to the Lyapunov fallback."""
    rng = np.random.default_rng(seed)
    A = near_defective(rng, 10.0 ** log_delta)[None]
    B, C = rng.standard_normal((1, 4)), rng.standard_normal((1, 4))
    res = h2_squared_batch(A, B, C)
    assert rel(res.h2sq[0], lyap_h2sq(A[0], B[0], C[0])) < RTOL


def test_h2_fallback_used_for_repeated_poles_and_nan_for_unstable():
    rng = np.random.default_rng(2)
    A = np.stack([near_defective(rng, 1e-9), random_stable(rng, 4), np.diag([-1.0, -2.0, 0.5, -3.0]),
                  np.array([[-1.0, 1.0, 0, 0], [0, -1.0, 1.0, 0], [0, 0, -1.0, 0], [0, 0, 0, -2.0]])])
    B, C = rng.standard_normal((4, 4)), rng.standard_normal((4, 4))
    res = h2_squared_batch(A, B, C)
    assert res.fallback.tolist() == [True, False, False, True]
    assert math.isnan(res.h2sq[2])
    for i in (0, 1, 3):
        assert rel(res.h2sq[i], lyap_h2sq(A[i], B[i], C[i])) < RTOL


def _h2sq_exact(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> float:
    """trace(C P Cᵀ) for the float matrices taken as exact rationals: the Kronecker system solved in Fractions."""
    from fractions import Fraction

    n = A.shape[0]
    a = [[Fraction(float(x)) for x in row] for row in A]
    b, c = [Fraction(float(x)) for x in B], [Fraction(float(x)) for x in C]
    m = n * n
    K = [[Fraction(0)] * m for _ in range(m)]
    for i in range(n):
        for k in range(n):
            for j in range(n):
                K[i * n + k][j * n + k] += a[i][j]
                K[i * n + k][i * n + j] += a[k][j]
    rhs = [-b[i] * b[k] for i in range(n) for k in range(n)]
    for col in range(m):                                   # Gaussian elimination, exact
        piv = next(r for r in range(col, m) if K[r][col] != 0)
        K[col], K[piv], rhs[col], rhs[piv] = K[piv], K[col], rhs[piv], rhs[col]
        for r in range(col + 1, m):
            if K[r][col]:
                f = K[r][col] / K[col][col]
                K[r] = [x - f * y for x, y in zip(K[r], K[col])]
                rhs[r] -= f * rhs[col]
    x = [Fraction(0)] * m
    for r in range(m - 1, -1, -1):
        x[r] = (rhs[r] - sum(K[r][q] * x[q] for q in range(r + 1, m))) / K[r][r]
    return float(sum(c[i] * x[i * n + k] * c[k] for i in range(n) for k in range(n)))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), n=st.integers(1, 4), log_delta=st.floats(-10.0, -1.0),
       spread=st.floats(0.0, 3.0))
def test_h2_kronecker_fallback_against_exact_rational_arithmetic(seed, n, log_delta, spread):
    """The stacked Lyapunov fallback (Kronecker form, balanced, LU) on near-defective systems whose modes span
    up to 6 decades: within 5e-11 of the Gramian solved exactly in rational arithmetic, and no worse than SciPy's
    Bartels–Stewart solver by more than that (measured worst 8e-12 and 1.1e-12 on 75 such systems)."""
    from railtune.lti.batched.h2 import h2_squared_kron_batch

    rng = np.random.default_rng(seed)
    lam = -np.exp(rng.uniform(-spread, spread, n))
    if n > 1:
        lam[1] = lam[0] * (1.0 + 10.0 ** log_delta)
    V = rng.standard_normal((n, n)) + 2.0 * np.eye(n)
    A = V @ np.diag(lam) @ np.linalg.inv(V)
    B, C = rng.standard_normal(n), rng.standard_normal(n)
    exact = _h2sq_exact(A, B, C)
    got = h2_squared_kron_batch(A[None], B[None], C[None])[0]
    assert rel(got, exact) < 5e-11
    assert rel(lyap_h2sq(A, B, C), exact) < 5e-11


def test_h2_kronecker_chunks_give_the_same_numbers():
    """More points than one Kronecker chunk: solved in chunks, each point's value as when solved alone."""
    from railtune.lti.batched.h2 import _KRON_CHUNK, h2_squared_kron_batch

    rng = np.random.default_rng(9)
    N = _KRON_CHUNK + 7
    A = np.stack([near_defective(rng, 1e-8) for _ in range(N)])
    B, C = rng.standard_normal((N, 4)), rng.standard_normal((N, 4))
    whole = h2_squared_kron_batch(A, B, C)
    for i in (0, _KRON_CHUNK - 1, _KRON_CHUNK, N - 1):
        assert whole[i] == h2_squared_kron_batch(A[i:i + 1], B[i:i + 1], C[i:i + 1])[0]


def test_h2_fallback_is_stacked_up_to_its_size_limit_and_scipy_beyond(monkeypatch):
    """Fallback points of up to KRON_MAX_STATES states are solved stacked without SciPy; larger ones by SciPy."""
    import railtune.lti.batched.h2 as h2mod

    rng = np.random.default_rng(5)
    calls = []
    real = h2mod.h2_squared_lyapunov
    monkeypatch.setattr(h2mod, "h2_squared_lyapunov", lambda *a: calls.append(1) or real(*a))
    for n, expect_scipy in ((4, False), (h2mod.KRON_MAX_STATES, False), (h2mod.KRON_MAX_STATES + 1, True)):
        calls.clear()
        A = np.zeros((3, n, n))
        for k in range(3):
            A[k, :4, :4] = near_defective(rng, 1e-9)
            A[k, 4:, 4:] = random_stable(rng, n - 4) if n > 4 else A[k, 4:, 4:]
            T = rng.standard_normal((n, n)) + 3.0 * np.eye(n)
            A[k] = T @ A[k] @ np.linalg.inv(T)
        B, C = rng.standard_normal((3, n)), rng.standard_normal((3, n))
        res = h2_squared_batch(A, B, C)
        assert res.fallback.all() and bool(calls) == expect_scipy
        for i in range(3):
            assert rel(res.h2sq[i], lyap_h2sq(A[i], B[i], C[i])) < RTOL


def test_min_damping_batch():
    rng = np.random.default_rng(3)
    A = np.stack([random_stable(rng, 6) for _ in range(10)] + [np.diag([0.0, -1.0, -2.0, -3.0, -4.0, -5.0])])
    lam = np.linalg.eigvals(A)
    np.testing.assert_allclose(min_damping_batch(lam), [min_damping(p) for p in lam], rtol=1e-14)
    assert min_damping_batch(np.zeros((1, 0), complex))[0] == 1.0


def test_freqresp_siso_batch_modal_and_fallback():
    rng = np.random.default_rng(4)
    jordan = np.array([[-1.0, 1.0, 0, 0], [0, -1.0, 1.0, 0], [0, 0, -1.0, 0], [0, 0, 0, -2.0]])
    A = np.stack([random_stable(rng, 4) for _ in range(5)] + [jordan])
    B, C, D = rng.standard_normal((6, 4)), rng.standard_normal((6, 4)), rng.standard_normal(6)
    w = np.logspace(-2, 2, 50)
    mb = modal_batch(A)
    assert not mb.ok[-1] and mb.ok[:-1].all()
    np.testing.assert_allclose(freqresp_siso_batch(A, B, C, D, w, modal=mb), freqresp_batch(A, B, C, D, w),
                               rtol=1e-10)
    w2 = np.exp(rng.uniform(-3, 3, (6, 7)))
    G2 = freqresp_siso_batch(A, B, C, D, w2)
    for i in range(6):
        np.testing.assert_allclose(G2[i], freqresp_batch(A[i:i + 1], B[i:i + 1], C[i:i + 1], D[i:i + 1], w2[i])[0],
                                   rtol=1e-10)


# -------------------------------------------------------------------------------------- time response
def test_pwl_response_modal_batch_matches_foh():
    rng = np.random.default_rng(5)
    tk, uk = np.array([0.3, 1.0, 2.5]), np.array([0.2, 1.0, -0.4])
    A = np.stack([random_stable(rng, 5) for _ in range(6)])
    B, C, D = rng.standard_normal((6, 5)), rng.standard_normal((6, 5)), rng.standard_normal(6)
    mb = modal_batch(A)
    r = residues_batch(mb, B, C)
    t = np.linspace(0.0, 8.0, 161)
    y = pwl_response_modal_batch(mb.lam, r, D, tk, uk, t)
    for i in range(6):
        sys = StateSpace(A[i], B[i][:, None], C[i][None, :], np.array([[D[i]]]))
        yf = pwl_response(sys, tk, uk.reshape(-1, 1), t)[0][:, 0]
        np.testing.assert_allclose(y[i], yf, rtol=1e-9, atol=1e-11 * np.max(np.abs(yf)))


def _single_peak(A, B, C, D, tk, uk, ppp=400):
    sys = StateSpace(A, B[:, None], C[None, :], np.array([[D]]))
    return peak_abs_output(sys, tk, np.asarray(uk, float).reshape(-1, 1), 0, points_per_period=ppp).peak


@pytest.mark.parametrize("n", [2, 4, 6, 15])
def test_peak_batch_matches_single_point(n):
    rng = np.random.default_rng(10 + n)
    N = 12
    A = np.stack([random_stable(rng, n, wlo=0.5, whi=20.0) for _ in range(N)])
    B, C = rng.standard_normal((N, n)), rng.standard_normal((N, n))
    D = np.where(rng.random(N) < 0.3, rng.standard_normal(N), 0.0)
    tk, uk = np.array([0.0, 0.7, 1.5]), np.array([0.0, 0.5, 0.2])
    pb = peak_abs_output_batch(A, B, C, D, tk, uk)
    assert (pb.method == METHOD_MODAL).all()
    for i in range(N):
        ref = _single_peak(A[i], B[i], C[i], D[i], tk, uk)
        # both are max |y| over exactly evaluated times: the batched one refines every candidate lobe,
        # so it is never below the single-point value
        assert pb.peak[i] >= ref * (1 - 1e-12)
        assert rel(pb.peak[i], ref) < RTOL


def test_peak_batch_fallbacks_and_unstable():
    rng = np.random.default_rng(6)
    A = np.stack([random_stable(rng, 4), near_defective(rng, 1e-8), np.diag([-1.0, -2.0, 0.1, -3.0]),
                  np.array([[-1.0, 1.0, 0, 0], [0, -1.0, 1.0, 0], [0, 0, -1.0, 0], [0, 0, 0, -2.0]])])
    B, C = rng.standard_normal((4, 4)), rng.standard_normal((4, 4))
    pb = peak_abs_output_batch(A, B, C, None, T_KNOTS, U_KNOTS)
    assert pb.method.tolist() == [METHOD_MODAL, METHOD_FALLBACK, METHOD_UNSTABLE, METHOD_FALLBACK]
    assert math.isnan(pb.peak[2])
    for i in (0, 1, 3):
        assert rel(pb.peak[i], _single_peak(A[i], B[i], C[i], 0.0, T_KNOTS, U_KNOTS)) < RTOL
    # fallback=False leaves the flagged points NaN
    pb2 = peak_abs_output_batch(A, B, C, None, T_KNOTS, U_KNOTS, fallback=False)
    assert np.isnan(pb2.peak[[1, 2, 3]]).all() and pb2.peak[0] == pb.peak[0]


def test_peak_batch_sample_cap_falls_back():
    """A point needing more samples than ``max_samples`` on a segment goes to the single-point path."""
    rng = np.random.default_rng(7)
    A = np.stack([random_stable(rng, 4, wlo=50.0, whi=200.0, zeta=(0.01, 0.02)), random_stable(rng, 4)])
    B, C = rng.standard_normal((2, 4)), rng.standard_normal((2, 4))
    pb = peak_abs_output_batch(A, B, C, None, T_KNOTS, U_KNOTS, max_samples=100)
    assert pb.method.tolist() == [METHOD_FALLBACK, METHOD_MODAL]
    ref = peak_abs_output_batch(A, B, C, None, T_KNOTS, U_KNOTS)
    assert (ref.method == METHOD_MODAL).all()
    np.testing.assert_allclose(pb.peak, ref.peak, rtol=RTOL)


def test_peak_batch_random_knots_never_below_reference():
    """Random orders, feedthroughs and knot sets (regression: a Newton step landing exactly on the root of
    y' used to be replaced by a bisection midpoint, under-reporting the peak by ~2e-5)."""
    rng = np.random.default_rng(123)
    for _ in range(5):
        n, N = int(rng.integers(2, 9)), 10
        A = np.stack([random_stable(rng, n, wlo=0.2, whi=40, zeta=(0.02, 0.9)) for _ in range(N)])
        B, C = rng.standard_normal((N, n)), rng.standard_normal((N, n))
        D = np.where(rng.random(N) < 0.3, rng.standard_normal(N), 0.0)
        tk = np.sort(rng.uniform(0, 3, int(rng.integers(1, 5))))
        tk[0] = 0.0 if rng.random() < 0.5 else tk[0]
        tk = np.unique(tk)
        uk = rng.standard_normal(tk.size)
        pb = peak_abs_output_batch(A, B, C, D, tk, uk)
        for i in range(N):
            ref = _single_peak(A[i], B[i], C[i], D[i], tk, uk, ppp=400)
            assert pb.peak[i] >= ref * (1 - RTOL)
            assert rel(pb.peak[i], ref) < 1e-7       # the reference may itself settle on a lower lobe


def test_peak_batch_stiff_system_stays_modal():
    """Poles over four decades (as in a rational approximant): the tail step follows the modes still
    significant, so the modal path needs few samples and agrees with the single-point value."""
    rng = np.random.default_rng(9)
    A = np.stack([random_stable(rng, 12, wlo=0.05, whi=500.0) for _ in range(4)])
    B, C = rng.standard_normal((4, 12)), rng.standard_normal((4, 12))
    pb = peak_abs_output_batch(A, B, C, None, T_KNOTS, U_KNOTS, max_samples=2000)
    assert (pb.method == METHOD_MODAL).all()
    for i in range(4):
        ref = _single_peak(A[i], B[i], C[i], 0.0, T_KNOTS, U_KNOTS, ppp=100)
        assert pb.peak[i] >= ref * (1 - 1e-12)
        assert rel(pb.peak[i], ref) < RTOL


def test_peak_batch_final_value_is_supremum():
    """Monotone approach to y(∞): the peak is |y(∞)| at t = inf (as in the single-point path)."""
    A = np.array([[[-1.0, 0.0], [0.0, -3.0]]])
    B, C = np.array([[1.0, 1.0]]), np.array([[1.0, 1.0]])
    pb = peak_abs_output_batch(A, B, C, None, T_KNOTS, U_KNOTS)
    assert rel(pb.peak[0], 0.55 * (1 + 1 / 3)) < 1e-12 and pb.time[0] == np.inf


# ----------------------------------------------------------------------------------------- sensitivity
def _resonant_type1_loops(rng: np.random.Generator, N: int):
    """L(s) = k ω_n² / (s (s² + 2ζω_n s + ω_n²)): resonant type-1 loops (S → 0 at 0, → 1 at ∞)."""
    k = rng.uniform(0.2, 3.0, N)
    wn = np.exp(rng.uniform(-1, 2, N))
    z = rng.uniform(0.05, 0.8, N)

    def L(w: np.ndarray, idx: np.ndarray) -> np.ndarray:
        s = 1j * w
        return k[idx, None] * wn[idx, None] ** 2 / (s * (s * s + 2 * z[idx, None] * wn[idx, None] * s
                                                         + wn[idx, None] ** 2))

    return L, k, wn, z


def test_sensitivity_peak_batch_matches_single_point():
    N = 25
    L, k, wn, z = _resonant_type1_loops(np.random.default_rng(8), N)

    # extras as the metric passes them: closed-loop |p| and |Im p| (conjugate pairs give repeated values)
    cl_poles = np.array([np.roots([1.0, 2 * z[i] * wn[i], wn[i] ** 2, k[i] * wn[i] ** 2]) for i in range(N)])
    extra = np.concatenate([np.abs(cl_poles), np.abs(cl_poles.imag), wn[:, None]], axis=1)
    res = sensitivity_peak_batch(L, wn / 100, wn * 100, extra, (np.full(N, np.inf), np.zeros(N)))
    for i in range(N):
        w = np.logspace(np.log10(wn[i] / 100), np.log10(wn[i] * 100), 4001)
        ref = max(sensitivity_peak(lambda x, i=i: L(np.atleast_2d(x), np.array([i]))[0], w)[0], 1.0)
        assert rel(res.peak[i], ref) < RTOL


def test_sensitivity_peak_batch_limits():
    """A monotone |S| has its supremum at a limit: exact limits, or probed far outside the grid."""
    def L(w: np.ndarray, idx: np.ndarray) -> np.ndarray:      # L = 1/(s + 1): |S| ↑ 1 as ω → ∞
        return 1.0 / (1j * w + 1.0)

    exact = sensitivity_peak_batch(L, np.array([0.01]), np.array([100.0]), limits=(np.array([1.0]), np.array([0.0])))
    assert exact.peak[0] == 1.0 and exact.omega[0] == np.inf
    probed = sensitivity_peak_batch(L, np.array([0.01]), np.array([100.0]))
    assert rel(probed.peak[0], 1.0) < 1e-12


@pytest.mark.parametrize("family, params", [
    ("skyhook", {"c_t": np.array([5e4, 1.9e5, 4e5])}),
    ("self-zero-skyhook", {"c_t": np.array([5e4, 1.9e5, 4e5]), "w_fc": np.array([0.1, 1.0, 4.0]),
                           "zeta": np.array([0.3, 0.707, 1.5])}),
])
def test_closed_form_sensitivity_squared_equals_loop(family, params):
    """The families' closed-form |S|² is 1/|1 + L|² of their own loop response (and ~0 at the body mode,
    where L is infinite and 1/|1 + L|² is a 0·∞ form)."""
    n = 3
    m, k_s = np.full(n, 30e3), np.full(n, 700e3)
    cl = BATCH_FAMILIES[family].build(m, k_s, np.full(n, 1.0), np.full(n, 1.0), params)
    w = np.logspace(-3, 3, 601)[None, :].repeat(n, axis=0)
    idx = np.arange(n)
    with np.errstate(divide="ignore", invalid="ignore"):
        ref = 1.0 / np.abs(1.0 + cl.loop(w, idx)) ** 2
    np.testing.assert_allclose(cl.sensitivity_sq(w, idx), ref, rtol=1e-12, atol=1e-300)
    body = np.sqrt(k_s / m)[:, None]
    assert np.all(cl.sensitivity_sq(body, idx) < 1e-20)


def test_sensitivity_peak_batch_blocks_equal_one_block():
    """Blocking over points (cache-sized) gives the same peaks as one block."""
    N = 37
    L, _, wn, _ = _resonant_type1_loops(np.random.default_rng(3), N)

    lim = (np.full(N, np.inf), np.zeros(N))
    lo = wn / np.exp(np.random.default_rng(4).uniform(1, 6, N))           # ranges of different widths
    one = sensitivity_peak_batch(L, lo, wn * 100, wn[:, None], lim, block=N)
    many = sensitivity_peak_batch(L, lo, wn * 100, wn[:, None], lim, block=5)
    # one grid size for all blocks: a point's result does not depend on the points sharing its block
    np.testing.assert_array_equal(many.peak, one.peak)


def test_sensitivity_peak_of_lightly_damped_resonances():
    """Self-zero-skyhook loops with closed-loop damping down to ~1e-4 (|S| lobes far narrower than the grid
    spacing, a zero of S right next to the peak): the peak agrees with a dense frequency sweep."""
    rng = np.random.default_rng(5)
    N = 4000
    vp = {"m": rng.uniform(1e3, 5e4, N), "k_s": rng.uniform(1e5, 2e6, N)}
    params = {"c_t": np.exp(rng.uniform(np.log(1e3), np.log(1e6), N)), "w_fc": np.exp(rng.uniform(-3, 2, N)),
              "zeta": rng.uniform(0.05, 2, N)}
    res = assess_quarter_car_batch(vp, "self-zero-skyhook", params)
    damping = np.where(np.isfinite(res["min_damping_pct"]), res["min_damping_pct"], np.inf)
    light = np.argsort(damping)[:25]
    assert damping[light[0]] < 0.01                                      # % : ζ below 1e-4
    for i in light:
        cl = BATCH_FAMILIES["self-zero-skyhook"].build(vp["m"][[i]], vp["k_s"][[i]], np.ones(1), np.ones(1),
                                                       {k: v[[i]] for k, v in params.items()})
        mag = np.abs(np.linalg.eigvals(cl.A[0]))
        w = np.logspace(np.log10(mag.min() / 100), np.log10(mag.max() * 100), 200_001)[None, :]
        s = np.sqrt(cl.sensitivity_sq(w, np.array([0])))[0]
        j = int(np.nanargmax(s))
        fine = np.linspace(w[0, max(j - 1, 0)], w[0, min(j + 1, w.shape[1] - 1)], 20_001)[None, :]
        ref = max(float(np.nanmax(np.sqrt(cl.sensitivity_sq(fine, np.array([0]))))), 1.0)
        assert rel(res["sensitivity_peak"][i], ref) < 1e-8, (i, damping[i])    # ref: a lower bound itself


# -------------------------------------------------------------------------------- quarter-car metrics
def _compare_point(batch: dict, i: tuple, single: dict, loop: StateSpace | None) -> None:
    assert bool(batch["stable"][i]) == single["stable"]
    if not single["stable"]:
        for k in METRIC_KEYS[:-1]:
            assert math.isnan(batch[k][i])
        return
    for k in ("ride_quality_pct_g", "min_damping_pct"):
        assert rel(batch[k][i], single[k]) < RTOL, k
    # max deflection: never below the single-point value; equal to the single-point method on a fine grid
    # (at its default 40 points per period the single-point search can settle on a neighbouring lobe)
    d = batch["max_deflection_mm"][i]
    assert d >= single["max_deflection_mm"] * (1 - 1e-12)
    ref = 1e3 * peak_abs_output(loop.select(outputs="deflection"), *GradientProfile().velocity_knots(), 0,
                                points_per_period=400).peak
    assert rel(d, ref) < RTOL
    if single["sensitivity_peak"] is None:
        assert math.isnan(batch["sensitivity_peak"][i])
    else:
        # sup |S| includes the limits ω → 0, ∞ (|S| = 1 there for these loops); the single-point grid stops
        # two decades beyond the poles
        assert rel(batch["sensitivity_peak"][i], max(single["sensitivity_peak"], 1.0)) < RTOL


def test_batch_self_zero_skyhook_matches_single_point():
    rng = np.random.default_rng(11)
    n = 40
    c_t = rng.uniform(50e3, 400e3, n)
    w_fc = rng.uniform(0.1, 4.0, n)
    zeta = rng.uniform(0.3, 1.5, n)
    m = rng.uniform(25e3, 35e3, n)
    k_s = rng.uniform(500e3, 900e3, n)
    res = assess_quarter_car_batch({"m": m, "k_s": k_s}, "self-zero-skyhook",
                                   {"c_t": c_t, "w_fc": w_fc, "zeta": zeta})
    assert 0 < res["stable"].sum() < n          # both stable and unstable points are exercised
    for i in range(n):
        v = QuarterCar(m=m[i], k_s=k_s[i])
        ctrl = SelfZeroSkyhook(c_t[i], w_fc[i], zeta[i])
        _compare_point(res, (i,), assess_quarter_car(v, ctrl).as_dict(), v.close(ctrl))


def test_batch_skyhook_and_passive_match_single_point():
    rng = np.random.default_rng(12)
    c_t = rng.uniform(20e3, 400e3, 8)
    res = assess_quarter_car_batch(None, "skyhook", {"c_t": c_t})
    v = QuarterCar()
    for i in range(8):
        ctrl = PureSkyhook(c_t[i])
        _compare_point(res, (i,), assess_quarter_car(v, ctrl).as_dict(), v.close(ctrl))
        assert res["sensitivity_peak"][i] == 1.0      # |S| < 1 inside, → 1 at ω → 0 and ∞
    c_s = rng.uniform(10e3, 100e3, 6)
    k_d = rng.uniform(1e6, 1e7, 6)
    res = assess_quarter_car_batch({"c_s": c_s, "k_d": k_d}, "passive")
    for i in range(6):
        vi = QuarterCar(c_s=c_s[i], k_d=k_d[i])
        _compare_point(res, (i,), assess_quarter_car(vi, None).as_dict(), vi.close(None))


def test_batch_grid_broadcasting_and_records():
    ct_, wf_, z_ = np.meshgrid(np.linspace(50e3, 400e3, 3), np.linspace(0.5, 6.0, 4), [0.5, 1.0], indexing="ij")
    res = assess_quarter_car_batch({"m": 30e3}, "self-zero-skyhook", {"c_t": ct_, "w_fc": wf_, "zeta": z_})
    assert res["ride_quality_pct_g"].shape == (3, 4, 2) and res["stable"].dtype == bool
    assert not res["stable"].all() and res["stable"].any()
    recs = batch_to_records(res)
    v = QuarterCar()
    for rec, i in zip(recs, np.ndindex(3, 4, 2)):
        single = assess_quarter_car(v, SelfZeroSkyhook(ct_[i], wf_[i], z_[i])).as_dict()
        assert set(rec) == set(METRIC_KEYS) and rec["stable"] == single["stable"]
        for k in ("ride_quality_pct_g", "min_damping_pct"):
            assert (rec[k] is None) == (single[k] is None)
            if rec[k] is not None:
                assert rel(rec[k], single[k]) < RTOL


def test_unknown_family_and_parameters_rejected():
    from railtune.errors import ParameterError
    with pytest.raises(ParameterError):
        assess_quarter_car_batch(None, "nope", {})
    with pytest.raises(ParameterError):
        assess_quarter_car_batch(None, "skyhook", {"w_fc": 1.0})
    with pytest.raises(ParameterError):
        assess_quarter_car_batch(None, "self-zero-skyhook", {"c_t": 1e5})      # w_fc required
    with pytest.raises(ParameterError):
        assess_quarter_car_batch({"mass": 1.0}, "skyhook", {})


# --------------------------------------------------------------------- a plug-in high-order family
class _RationalController:
    """Single-point twin of the plug-in family: K = C_K (sI − A_K)⁻¹ B_K + D_K on z̈_m, f_a = −K z̈_m."""

    is_rational = True
    measured = "zm_ddot"

    def __init__(self, Ak, Bk, Ck, Dk):
        self.Ak, self.Bk, self.Ck, self.Dk = Ak, Bk, Ck, Dk

    def state_space(self) -> StateSpace:
        return StateSpace(self.Ak, self.Bk[:, None], -self.Ck[None, :], np.array([[-self.Dk]]),
                          ("zm_ddot",), ("f_a",))

    def freqresp(self, w: np.ndarray) -> np.ndarray:
        return freqresp_batch(self.Ak[None], self.Bk[None], self.Ck[None], np.array([self.Dk]), w)[0]


def _approximant_stack(rng: np.random.Generator, N: int, nk_lead: int = 11):
    """K = c_t s/(s² + 2ζω s + ω²) · Π_j (s − z_j)/(s − p_j) + d₀ (2 + nk_lead states, like a rational
    approximant of a fractional skyhook), as a stacked realisation (A_K, B_K, C_K, D_K)."""
    nk = 2 + nk_lead
    Ak = np.zeros((N, nk, nk))
    Bk = np.zeros((N, nk))
    Ck = np.zeros((N, nk))
    Dk = np.zeros(N)
    for i in range(N):
        c_t, w, z = rng.uniform(1e5, 2.5e5), rng.uniform(0.3, 1.5), rng.uniform(0.5, 1.0)
        A1 = np.array([[-2 * z * w, -w * w], [1.0, 0.0]])
        B1 = np.array([1.0, 0.0])
        C1 = np.array([1.0, 0.0])          # the gain c_t goes to the output (keeps ‖A_K‖ small)
        # lead part Π (s − z_j)/(s − p_j) = 1 + Σ_j ρ_j/(s − p_j) in parallel (diagonal) form
        zs = -np.exp(np.linspace(np.log(0.05), np.log(50.0), nk_lead)) * rng.uniform(0.8, 1.2)
        ps = zs * rng.uniform(1.1, 1.4)
        rho = np.array([np.prod(pj - zs) / np.prod(np.delete(pj - ps, j)) for j, pj in enumerate(ps)])
        A2, B2, C2 = np.diag(ps), np.ones(nk_lead), rho
        # series K1 → K2 (D1 = 0, D2 = 1), then a parallel feedthrough d0
        Ak[i, :2, :2] = A1
        Ak[i, 2:, :2] = np.outer(B2, C1)
        Ak[i, 2:, 2:] = A2
        Bk[i, :2] = B1
        Ck[i, :2] = c_t * C1
        Ck[i, 2:] = c_t * C2
        Dk[i] = rng.uniform(1e3, 5e3)
    return Ak, Bk, Ck, Dk


def test_plugin_high_order_family_matches_single_point(registered):
    """A 15-state closed loop (13-state controller with feedthrough on z̈_m) added as a plug-in family."""
    rng = np.random.default_rng(13)
    N = 8
    Ak, Bk, Ck, Dk = _approximant_stack(rng, N)

    def build(m, k_s, c_s, k_d, params):
        idx = params["index"].astype(int) - 1
        A, B, C_acc, C_defl = close_active_loop_batch(m, k_s, Ak[idx], Bk[idx], Ck[idx], Dk[idx], "zm_ddot")

        def K(w, rows):
            r = idx[rows]
            return np.stack([freqresp_batch(Ak[j:j + 1], Bk[j:j + 1], Ck[j:j + 1], Dk[j:j + 1], wr)[0]
                             for j, wr in zip(r, w)])

        limits = (np.zeros(idx.size, complex), (Dk[idx] / m).astype(complex))     # K(0)G(0) = 0, D_K/m
        return ClosedLoopBatch(A, B, C_acc, C_defl, loop_from_controller(K, m, k_s, "zm_ddot"), limits)

    registered("test-rational", build, {"index": None})
    res = assess_quarter_car_batch(None, "test-rational", {"index": np.arange(1.0, N + 1)})
    v = QuarterCar()
    assert res["stable"].sum() >= N // 2
    for i in range(N):
        ctrl = _RationalController(Ak[i], Bk[i], Ck[i], Dk[i])
        _compare_point(res, (i,), assess_quarter_car(v, ctrl).as_dict(), v.close(ctrl))


def test_metrics_defective_closed_loop_use_fallbacks(registered):
    """Self-zero skyhook plus an unexcited Jordan block (repeated closed-loop pole at −1): the modal forms
    are flagged, the exact per-point fallbacks are used, and the metrics still equal the single-point ones."""
    c_t = np.array([150e3, 190e3, 250e3])
    w_fc = np.array([0.8, 1.2, 2.0])
    zeta = np.array([0.7, 0.9, 1.1])
    N = c_t.size
    Ak = np.zeros((N, 4, 4))
    Ak[:, 0, 0], Ak[:, 0, 1], Ak[:, 1, 0] = -2 * zeta * w_fc, -w_fc ** 2, 1.0
    Ak[:, 2:, 2:] = [[-1.0, 1.0], [0.0, -1.0]]
    Bk = np.zeros((N, 4))
    Bk[:, 0] = 1.0
    Ck = np.zeros((N, 4))
    Ck[:, 0] = c_t
    Dk = np.zeros(N)

    def build(m, k_s, c_s, k_d, params):
        idx = params["index"].astype(int) - 1
        A, B, C_acc, C_defl = close_active_loop_batch(m, k_s, Ak[idx], Bk[idx], Ck[idx], Dk[idx], "zm_ddot")

        def K(w, rows):
            s = 1j * w
            r = idx[rows]
            return c_t[r, None] * s / (s * s + 2 * zeta[r, None] * w_fc[r, None] * s + w_fc[r, None] ** 2)

        zero = np.zeros(idx.size, complex)
        return ClosedLoopBatch(A, B, C_acc, C_defl, loop_from_controller(K, m, k_s, "zm_ddot"), (zero, zero))

    registered("test-defective", build, {"index": None})
    res = assess_quarter_car_batch(None, "test-defective", {"index": np.arange(1.0, N + 1)})
    assert res["_fallback_h2"].all() and res["_fallback_peak"].all() and res["stable"].all()
    v = QuarterCar()
    for i in range(N):
        single = assess_quarter_car(v, SelfZeroSkyhook(c_t[i], w_fc[i], zeta[i])).as_dict()
        ctrl = _RationalController(Ak[i], Bk[i], Ck[i], Dk[i])
        _compare_point(res, (i,), single, v.close(ctrl))
