"""The modal form of a stack of SISO systems: batched balanced eigendecomposition, residues, damping.

With A = V diag(λ) V⁻¹ (V with unit-norm columns), b̃ = V⁻¹B, c̃ = C V, a SISO system is fully described by
its poles λ_i and residues r_i = c̃_i b̃_i: G(s) = Σ_i r_i / (s − λ_i) + D. :func:`modal_batch` checks per
point that the form may be used (the conditioning assumption of :mod:`railtune.lti.batched`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from railtune.errors import ParameterError
from railtune.lti.batched.small_eig import MAX_ORDER, small_eig
from railtune.lti.timeresp import EIGVEC_COND_LIMIT

__all__ = ["ModalBatch", "modal_batch", "residues_batch", "balance_batch", "min_damping_batch",
           "METHOD_MODAL", "METHOD_FALLBACK", "METHOD_UNSTABLE"]

#: Method codes of the per-point results.
METHOD_MODAL, METHOD_FALLBACK, METHOD_UNSTABLE = 0, 1, -1


# ----------------------------------------------------------------------------------------------- modal form
@dataclass(frozen=True)
class ModalBatch:
    """A stack of eigendecompositions A = V diag(λ) V⁻¹ and their per-point validity.

    Attributes
    ----------
    lam : (N, n) complex
        Poles λ_i [rad/s].
    V, Vinv : (N, n, n) complex
        Right eigenvectors (unit columns) and their inverse (rows: scaled left eigenvectors).
    cond : (N,) float
        κ_F = ‖V‖_F ‖V⁻¹‖_F (inf where the inverse failed or is not finite).
    stable : (N,) bool
        All Re λ_i < 0 (strictly).
    ok : (N,) bool
        κ_F ≤ the limit, finite, and no pole at the origin (|λ| > 1e-13 max(1, max|λ|)): the modal
        formulas may be used.
    """

    lam: np.ndarray
    V: np.ndarray
    Vinv: np.ndarray
    cond: np.ndarray
    stable: np.ndarray
    ok: np.ndarray

    def take(self, rows: np.ndarray) -> ModalBatch:
        """The decompositions of ``rows`` (a mask or indices; an index may repeat: one system, several outputs)."""
        return ModalBatch(self.lam[rows], self.V[rows], self.Vinv[rows], self.cond[rows], self.stable[rows],
                          self.ok[rows])


def _as_stack(A, B, C, D=None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Validate/convert a SISO stack: A (N, n, n), B (N, n), C (N, n), D (N,)."""
    A = np.asarray(A, float)
    if A.ndim != 3 or A.shape[1] != A.shape[2]:
        raise ParameterError("A", f"array of shape {A.shape}", "a stack of square matrices (N, n, n)")
    N, n = A.shape[0], A.shape[1]
    B = np.asarray(B, float).reshape(N, n) if np.size(B) == N * n else None
    C = np.asarray(C, float).reshape(N, n) if np.size(C) == N * n else None
    if B is None or C is None:
        raise ParameterError("B/C", "arrays of the wrong size", f"B and C of shape (N, n) = ({N}, {n})")
    D = np.zeros(N) if D is None else np.broadcast_to(np.asarray(D, float).reshape(-1), (N,)).copy()
    return A, B, C, D


def modal_batch(A: np.ndarray, cond_limit: float = EIGVEC_COND_LIMIT) -> ModalBatch:
    """Batched eigendecomposition of A (N, n, n) with the per-point conditioning check (see ModalBatch)."""
    A = np.asarray(A, float)
    if A.ndim != 3 or A.shape[1] != A.shape[2]:
        raise ParameterError("A", f"array of shape {A.shape}", "a stack of square matrices (N, n, n)")
    N, n = A.shape[0], A.shape[1]
    finite = np.all(np.isfinite(A), axis=(1, 2))
    if not np.all(finite):
        A = np.where(finite[:, None, None], A, 0.0)
    # eigenvectors of the balanced matrix Â = T⁻¹AT (T diagonal, powers of two: exact): V = T V̂ exactly,
    # V⁻¹ = V̂⁻¹T⁻¹, so residues are those of the balanced system, and κ is that of V̂ (much smaller for
    # cascades spanning many decades)
    A, t = balance_batch(A)
    lam, V = _eig(A)
    try:
        Vinv = np.linalg.inv(V)
        bad_inv = np.zeros(N, bool)
    except np.linalg.LinAlgError:
        Vinv = np.empty_like(V)
        bad_inv = np.zeros(N, bool)
        for i in range(N):
            try:
                Vinv[i] = np.linalg.inv(V[i])
            except np.linalg.LinAlgError:
                Vinv[i] = np.nan
                bad_inv[i] = True
    with np.errstate(over="ignore", invalid="ignore"):
        cond = np.sqrt(float(n)) * np.sqrt(np.sum(Vinv.real ** 2 + Vinv.imag ** 2, axis=(1, 2)))
    cond = np.where(np.isfinite(cond) & ~bad_inv & finite, cond, np.inf)
    amax = np.max(np.abs(lam), axis=1) if n else np.zeros(N)
    # a pole at the origin (to rounding): the modal ramp formulas divide by λ. Wide-band approximants have
    # genuine poles ten decades below their fastest; the kernels check their own cancellation.
    nonzero = np.min(np.abs(lam), axis=1) > 1e-13 * np.maximum(1.0, amax) if n else np.zeros(N, bool)
    stable = np.all(lam.real < 0.0, axis=1) & finite
    ok = (cond <= cond_limit) & nonzero & finite
    V = V * t[:, :, None]
    Vinv = Vinv / t[:, None, :]
    return ModalBatch(lam, V, Vinv, cond, stable, ok)


#: From this many matrices of order 2..4 the closed-form eigendecomposition (:mod:`.small_eig`) is used: it
#: costs ~150 array operations per block whatever N, LAPACK a few µs per matrix (10⁴ 4 × 4 matrices: 37 -> 29 ms
#: for the eigenpairs, modal_batch 49 -> 40 ms, paired). The threshold of 32 is a judgement, not a measured
#: crossover: below it the closed form's fixed cost is not worth its risk.
_SMALL_EIG_MIN_ROWS = 32


def _eig(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(λ, V) of a stack of real matrices: LAPACK, or for many small ones the closed form of
    :func:`~railtune.lti.batched.small_eig.small_eig` with LAPACK on the rows it does not verify."""
    N, n = A.shape[0], A.shape[1]
    if 2 <= n <= MAX_ORDER and N >= _SMALL_EIG_MIN_ROWS:
        lam, V, verified = small_eig(A)
        redo = np.flatnonzero(~verified)
        if redo.size:
            lam_l, V_l = np.linalg.eig(A[redo])
            lam[redo], V[redo] = lam_l, V_l
        return lam, V
    lam, V = np.linalg.eig(A)
    return lam.astype(complex, copy=False), V.astype(complex, copy=False)


def balance_batch(A: np.ndarray, max_sweeps: int = 30) -> tuple[np.ndarray, np.ndarray]:
    """Diagonal balancing of a stack A (N, n, n): Â = T⁻¹AT, T = diag(t) with t powers of two.

    Parlett & Reinsch's scaling iteration (1969), the one LAPACK's ``xGEBAL`` (job 'S') is built on,
    vectorised over the stack: for each index i, with c and r the 2-norms of column i and row i without the
    diagonal, scale by the power of two f nearest √(r/c) when that reduces c + r by at least 5 %; sweep until
    no index changes. Returns (Â, t); powers of two make the similarity exact in floating point. Its scalings
    are not LAPACK's to the bit (``scipy.linalg.matrix_balance`` chose other powers of two on each of 40 tifCsky
    deflection loops, 2026-12-24), so it must not be swapped for it without re-checking the paper tables.
    """
    A = np.array(A, float, copy=True)
    N, n = A.shape[0], A.shape[1]
    t = np.ones((N, n))
    if n < 2:
        return A, t
    if N < _BALANCE_ONE_BY_ONE:
        for k in range(N):
            t[k] = _balance_one(A[k], max_sweeps)
        return A, t
    # a diagonal similarity leaves the diagonal unchanged: balance the off-diagonal part, restore it after
    diag = np.einsum("nii->ni", A).copy()
    np.einsum("nii->ni", A)[...] = 0.0
    for _ in range(max_sweeps):
        changed = False
        for i in range(n):
            col = np.sqrt(np.einsum("nj,nj->n", A[:, :, i], A[:, :, i]))
            row = np.sqrt(np.einsum("nj,nj->n", A[:, i, :], A[:, i, :]))
            live = (col > 0) & (row > 0) & np.isfinite(col) & np.isfinite(row)
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                e = np.where(live, np.round(0.5 * np.log2(np.where(live, row / col, 1.0))), 0.0)
                f = np.exp2(e)
                gain = live & (e != 0) & (col * f + row / f < 0.95 * (col + row))
            if not np.any(gain):
                continue
            changed = True
            f = np.where(gain, f, 1.0)
            A[:, :, i] *= f[:, None]         # column i × f, row i ÷ f: Â = T⁻¹AT with t_i × f
            A[:, i, :] /= f[:, None]
            t[:, i] *= f
        if not changed:
            break
    np.einsum("nii->ni", A)[...] = diag
    return A, t


#: Below this many matrices the balancing goes matrix by matrix: a sweep of the stacked iteration costs about
#: fifteen NumPy calls per index whatever N, the scalar one two dot products (an 18-state side-view loop:
#: 1.2 ms -> 0.3 ms a matrix). The decisions are the same (tested): the scalings are powers of two.
_BALANCE_ONE_BY_ONE = 8


def _balance_one(A: np.ndarray, max_sweeps: int) -> np.ndarray:
    """:func:`balance_batch`'s iteration on one matrix A (n, n), in place; returns t."""
    n = A.shape[0]
    t = np.ones(n)
    diag = A.diagonal().copy()
    np.fill_diagonal(A, 0.0)
    with np.errstate(over="ignore"):          # norms beyond 1e154 overflow to inf, as in the stacked einsum
        for _ in range(max_sweeps):
            changed = False
            for i in range(n):
                col, row = A[:, i], A[i, :]
                c, r = math.sqrt(col @ col), math.sqrt(row @ row)
                if not (c > 0.0 and r > 0.0 and math.isfinite(c) and math.isfinite(r)):
                    continue
                q = r / c
                if not 0.0 < q < math.inf:      # the stacked scaling is then 0 or inf and fails its gain test
                    continue
                e = round(0.5 * math.log2(q))
                f = 2.0 ** e
                if e == 0 or not c * f + r / f < 0.95 * (c + r):
                    continue
                changed = True
                col *= f
                row /= f
                t[i] *= f
            if not changed:
                break
    np.fill_diagonal(A, diag)
    return t


def residues_batch(modal: ModalBatch, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Residues r_i = (C V)_i (V⁻¹ B)_i (N, n) of G(s) = Σ r_i/(s − λ_i) + D."""
    Bt = np.einsum("nij,nj->ni", modal.Vinv, np.asarray(B, float))
    Ct = np.einsum("nj,nji->ni", np.asarray(C, float), modal.V)
    return Ct * Bt


def _as_stack_mimo(A, B, C, D=None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A (N, n, n), B (N, n, m), C (N, n), D (N, m): single-output systems with m inputs."""
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    if A.ndim != 3 or A.shape[1] != A.shape[2] or B.shape[:2] != A.shape[:2]:
        raise ParameterError("A/B", f"arrays of shapes {A.shape}, {B.shape}", "A (N, n, n) and B (N, n, m)")
    N, n, m = B.shape
    C = np.asarray(C, float).reshape(N, n)
    D = np.zeros((N, m)) if D is None else np.broadcast_to(np.asarray(D, float), (N, m)).copy()
    return A, B, C, D


def _residues_mimo(modal: ModalBatch, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Residues r_ij = (C V)_i (V⁻¹ B)_ij (N, n, m) per mode and input."""
    Bt = np.einsum("nij,njm->nim", modal.Vinv, B)
    Ct = np.einsum("nj,nji->ni", C, modal.V)
    return Ct[:, :, None] * Bt


# ----------------------------------------------------------------------------------------------- damping
def min_damping_batch(lam: np.ndarray) -> np.ndarray:
    """min_i ζ_i, ζ = −Re λ/|λ| (poles with |λ| ≤ 1e-12 left out; 1.0 when none), per row of ``lam``."""
    lam = np.asarray(lam, complex)
    mag = np.abs(lam)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(mag > 1e-12, -lam.real / np.where(mag > 0, mag, 1.0), np.inf)
    zmin = z.min(axis=-1) if lam.shape[-1] else np.full(lam.shape[:-1], np.inf)
    return np.where(np.isfinite(zmin), zmin, 1.0)
