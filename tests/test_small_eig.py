"""The closed-form eigendecompositions of small matrices (railtune.lti.batched.small_eig) against LAPACK.

* random real matrices of orders 2–4 with known, separated spectra (hypothesis): every verified row has the
  eigenvalues LAPACK finds (as sets, to 1e-12 of the spectral radius times the eigenvalue's condition number) and
  unit eigenvectors with a residual ‖Av − λv‖ at rounding level;
* verified rows come as LAPACK gives real matrices' eigenvalues: real ones exactly real, complex ones in adjacent
  exactly conjugate pairs (positive imaginary part first) with exactly conjugate eigenvectors;
* repeated eigenvalues (a Jordan block, a multiple of I) are not verified, and ``modal_batch`` then has LAPACK's
  own decomposition for those rows, bit for bit;
* the quarter-car grid: ``modal_batch`` with the closed form gives the residues LAPACK's gives to 1e-13 κ_F.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import railtune.lti.batched.modal as modal_module
from railtune.controllers.skyhook import self_zero_quarter_car_batch
from railtune.lti.batched import modal_batch, residues_batch
from railtune.lti.batched.small_eig import poly_roots_small, small_eig


def _lapack_modal(A: np.ndarray):
    """modal_batch with LAPACK for every row (the closed form's threshold out of reach)."""
    old = modal_module._SMALL_EIG_MIN_ROWS
    try:
        modal_module._SMALL_EIG_MIN_ROWS = 10 ** 9
        return modal_batch(A)
    finally:
        modal_module._SMALL_EIG_MIN_ROWS = old


def _random_matrix(rng: np.random.Generator, n: int, n_pairs: int, spread: float) -> np.ndarray:
    """A real n × n matrix with n_pairs complex pairs and the rest real eigenvalues, magnitudes over about
    ``spread`` decades and at least 0.1 decade apart (separated by construction), through a random
    well-conditioned similarity."""
    logs = np.sort(rng.uniform(-spread / 2, spread / 2, n - n_pairs)) + 0.1 * np.arange(n - n_pairs)
    J = np.zeros((n, n))
    for k in range(n_pairs):
        mag, zeta = 10.0 ** logs[k], rng.uniform(0.05, 0.95)
        a, b = -zeta * mag, mag * np.sqrt(1 - zeta ** 2)
        J[2 * k:2 * k + 2, 2 * k:2 * k + 2] = [[a, b], [-b, a]]
    for k in range(2 * n_pairs, n):
        J[k, k] = -(10.0 ** logs[n_pairs + k - 2 * n_pairs])
    T = np.eye(n) + 0.5 * rng.standard_normal((n, n))
    return T @ J @ np.linalg.inv(T)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 4), seed=st.integers(0, 2 ** 31 - 1), spread=st.floats(0.0, 3.0))
def test_small_eig_matches_lapack(n: int, seed: int, spread: float) -> None:
    """Verified rows are right; within a decade nearly all rows verify (over three decades the adjugate's
    cancellation costs the small eigenvalues' vectors their accuracy, and those rows go to LAPACK)."""
    rng = np.random.default_rng(seed)
    A = np.stack([_random_matrix(rng, n, int(rng.integers(0, n // 2 + 1)), spread) for _ in range(16)])
    lam, V, ok = small_eig(A)
    lam_l, V_l = np.linalg.eig(A)
    for i in np.flatnonzero(ok):
        W = np.linalg.inv(V_l[i])
        kappa = np.linalg.norm(W, axis=1) * np.linalg.norm(V_l[i], axis=0)       # eigenvalue condition numbers
        radius = np.max(np.abs(lam_l[i]))
        # as sets: each LAPACK eigenvalue has a closed-form one within its own error bound
        dist = np.min(np.abs(lam_l[i][:, None] - lam[i][None, :]), axis=1)
        assert np.all(dist <= 1e-12 * radius * kappa), (A[i], lam[i], lam_l[i])
        assert np.allclose(np.linalg.norm(V[i], axis=0), 1.0, rtol=0, atol=1e-14)
        res = np.linalg.norm(A[i] @ V[i] - V[i] * lam[i], axis=0)
        assert np.all(res <= 1e-13 * np.linalg.norm(A[i]))
    if spread <= 1.0:
        assert ok.mean() >= 0.75


def test_verified_rows_are_exact_conjugate_pairs() -> None:
    rng = np.random.default_rng(3)
    A = np.stack([_random_matrix(rng, 4, int(rng.integers(0, 3)), 1.0) for _ in range(200)])
    lam, V, ok = small_eig(A)
    assert ok.mean() > 0.75
    for i in np.flatnonzero(ok):
        li = lam[i]
        real = li.imag == 0.0
        n_real = int(np.sum(real))
        assert np.all(real[:n_real]) and not np.any(real[n_real:])          # real ones first
        for j in range(n_real, 4, 2):
            assert li[j].imag > 0.0 and li[j + 1] == np.conj(li[j])
            assert np.array_equal(V[i][:, j + 1], np.conj(V[i][:, j]))
        assert np.all(V[i][:, real].imag == 0.0)


@pytest.mark.parametrize("A", [
    np.array([[-1.0, 1.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -2.0, 0.0], [0.0, 0.0, 0.0, -3.0]]),
    -2.0 * np.eye(4),
    np.array([[-1.0, 1.0], [0.0, -1.0]]),
    np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, -3.0, -3.0]]),      # (s + 1)³
])
def test_repeated_eigenvalues_are_left_to_lapack(A: np.ndarray) -> None:
    stack = np.repeat(A[None], 40, axis=0)
    _, _, ok = small_eig(stack)
    assert not np.any(ok)
    mb = modal_batch(stack)                    # ≥ 32 rows: the closed form is tried, LAPACK takes over
    ref = _lapack_modal(stack)
    for field in ("lam", "V", "Vinv", "cond", "stable", "ok"):
        assert np.array_equal(getattr(mb, field), getattr(ref, field), equal_nan=True), field


@settings(max_examples=30, deadline=None)
@given(n=st.integers(1, 4), seed=st.integers(0, 2 ** 31 - 1))
def test_poly_roots_small_match_numpy_roots(n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    roots = rng.uniform(-3, 3, n) + 1j * rng.uniform(-3, 3, n)
    c = np.poly(roots)[1:][:, None]            # monic coefficients, one column (complex polynomial)
    got = poly_roots_small(c.astype(complex))[:, 0]
    dist = np.min(np.abs(roots[:, None] - got[None, :]), axis=1)
    gaps = np.abs(roots[:, None] - roots[None, :]) + np.eye(n) * 1e9
    assert np.all(dist <= 1e-9 * max(1.0, np.max(np.abs(roots))) / np.minimum(np.min(gaps, axis=1), 1.0) ** (n - 1))


def test_quarter_car_grid_residues_as_lapack() -> None:
    c_t, w, z = np.meshgrid(np.linspace(50e3, 400e3, 25), np.linspace(0.1, 4.0, 25), np.linspace(0.3, 1.5, 8))
    N = c_t.size
    cl = self_zero_quarter_car_batch(np.full(N, 30e3), np.full(N, 700e3), np.zeros(N), np.zeros(N),
                                     {"c_t": c_t.ravel(), "w_fc": w.ravel(), "zeta": z.ravel()})
    fast = modal_batch(cl.A)
    ref = _lapack_modal(cl.A)
    assert np.array_equal(fast.stable, ref.stable) and np.array_equal(fast.ok, ref.ok)
    rows = np.flatnonzero(ref.ok)
    for C in (cl.C_acc, cl.C_defl):
        r_fast = residues_batch(fast.take(rows), cl.B[rows], C[rows])
        r_ref = residues_batch(ref.take(rows), cl.B[rows], C[rows])
        # as sets of (pole, residue) per point: match each LAPACK pole to the nearest closed-form one
        k = np.argmin(np.abs(ref.lam[rows][:, :, None] - fast.lam[rows][:, None, :]), axis=2)
        matched = np.take_along_axis(r_fast, k, axis=1)
        # both are within ~κ_F ε of the truth (their difference: median 1e-15, max 5e-14 κ_F, κ_F up to 2e3)
        diff = np.max(np.abs(matched - r_ref), axis=1) / np.max(np.abs(r_ref), axis=1)
        assert np.all(diff <= 1e-13 * ref.cond[rows])


@pytest.mark.parametrize("scale", [1e200, 1e80, 1e-200, 0.0])
def test_extreme_and_non_finite_rows_are_lapacks_without_warnings(scale: float) -> None:
    """Entries beyond ~1e77 overflow the recursion's A⁴, NaN and inf rows are zeroed by modal_batch: those rows fail
    their check silently (the suite turns warnings into errors) and modal_batch has LAPACK's decomposition."""
    A = np.random.default_rng(5).standard_normal((40, 4, 4)) * scale
    A[3], A[5] = np.nan, np.inf
    mb = modal_batch(A)
    ref = _lapack_modal(A)
    assert np.array_equal(mb.stable, ref.stable) and np.array_equal(mb.ok, ref.ok)
