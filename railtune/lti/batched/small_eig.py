"""Eigendecompositions of stacks of small real matrices (2 ≤ n ≤ 4) in closed form.

LAPACK's ``geev`` spends ~4–6 µs on one 4 × 4 matrix, most of it fixed cost per matrix (balancing, Hessenberg
reduction, workspace, back-transformation), and on a 10⁴-point quarter-car grid that was 30–45 % of the whole
batched kernel. For n ≤ 4 the eigenpairs follow from a handful of array operations over the whole stack:

* the characteristic polynomial p(s) = sⁿ + c₁sⁿ⁻¹ + … + cₙ and the adjugate by the Faddeev–LeVerrier
  recursion, exact identities in real arithmetic: M₀ = I, c_k = −tr(A M_{k−1})/k, M_k = A M_{k−1} + c_k I,
  adj(sI − A) = Σ_{k<n} s^{n−1−k} M_k;
* the roots in closed form (the quadratic formula; Cardano for the cubic; Ferrari's resolvent cubic for the
  quartic), polished by Newton steps on p;
* each eigenvector v ∝ adj(λI − A) b, b = (1, …, 1): at a simple eigenvalue the adjugate has rank one,
  adj(λI − A) ∝ v wᵀ (w the left eigenvector), so this is v unless wᵀb = 0; with the left one, bᵀ adj(λI − A),
  the two-sided Rayleigh quotient wᵀAv / wᵀv refines each eigenvalue (the polynomial's roots alone lose up to
  ~1e-12 of max|λ| on the smallest eigenvalues to the coefficients' rounding) before v is formed at it.

Each row is accepted only when its n eigenpairs are verified: every residual ‖A v − λ v‖ ≤ ``RESIDUAL_TOL`` ·
‖A‖_F (a backward error within a small factor of LAPACK's) and the n eigenvalues pairwise apart by more
than ``SEPARATION`` · max|λ| (so that they are n different eigenvalues: all of them). :func:`small_eig`
returns that mask; :func:`railtune.lti.batched.modal.modal_batch` recomputes the other rows with LAPACK, so
near-repeated poles are treated exactly as before. Rows also fail where the spectrum spans several decades: the
recursion's M_k cancel to the small adjugate of a small eigenvalue, whose vector then loses digits (random
matrices over two decades: one row in thirty; over three: one in eight). The quarter car's loops verify to the
last row (10⁴-point grid), with eigenvalues closer to extended-precision references than LAPACK's (max 6e-15
against 5e-14 relative).

Layout: everything after the matrix products runs on arrays with the stack index last ((n, N), (n, n, N)), so
every NumPy loop runs over N; with it first, the broadcasts against (N, n, 1) ran inner loops of length n and
cost 5–10× more.
"""

from __future__ import annotations

import numpy as np

__all__ = ["small_eig", "char_poly_adjugate", "poly_roots_small", "RESIDUAL_TOL", "SEPARATION", "MAX_ORDER"]

#: Orders handled in closed form.
MAX_ORDER = 4
#: Largest accepted eigenpair residual ‖A v − λ v‖₂ / ‖A‖_F (unit v). LAPACK's are ~1e-16–1e-15; measured
#: on the 10⁴-point self-zero skyhook grid: median 1e-16, max 5e-15.
RESIDUAL_TOL = 1e-13
#: Smallest accepted distance between two eigenvalues of a row, relative to its largest |λ|.
SEPARATION = 1e-6
_NEWTON_STEPS = 2


def char_poly_adjugate(A: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """(c (n, N), [M₁ … M_{n−1}] each (N, n, n)) of a stack A (N, n, n): p(s) = sⁿ + Σ_k c_k sⁿ⁻ᵏ = det(sI − A)
    and adj(sI − A) = sⁿ⁻¹ I + Σ_{k≥1} s^{n−1−k} M_k (Faddeev–LeVerrier)."""
    n = A.shape[1]
    diag = np.arange(n)
    Ms: list[np.ndarray] = []
    cs = []
    for k in range(1, n + 1):
        AM = A if not Ms else A @ Ms[-1]
        ck = -np.einsum("nii->n", AM) / k
        cs.append(ck)
        if k < n:
            M = AM.copy()
            M[:, diag, diag] += ck[:, None]
            Ms.append(M)
    return np.stack(cs, axis=0), Ms


def _quadratic(b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Roots of x² + b x + c (complex arrays), the larger one without cancellation, the other as c / it."""
    d = np.sqrt(b * b - 4.0 * c)
    d = np.where((b.conj() * d).real >= 0.0, d, -d)
    q = -0.5 * (b + d)
    with np.errstate(divide="ignore", invalid="ignore"):
        return q, np.where(q != 0.0, c / q, 0.0)


def _cubic(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> list[np.ndarray]:
    """The three roots of x³ + a x² + b x + c (complex arrays), Cardano's formula."""
    P = b - a * a / 3.0
    Q = 2.0 * a ** 3 / 27.0 - a * b / 3.0 + c
    d = np.sqrt(Q * Q / 4.0 + P ** 3 / 27.0)
    u3 = np.where(np.abs(-0.5 * Q + d) >= np.abs(-0.5 * Q - d), -0.5 * Q + d, -0.5 * Q - d)
    u = u3 ** (1.0 / 3.0)
    out = []
    for k in range(3):
        uk = u * np.exp(2j * np.pi * k / 3.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            out.append(np.where(uk != 0.0, uk - P / (3.0 * uk), 0.0) - a / 3.0)
    return out


def _quartic(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> list[np.ndarray]:
    """The four roots of x⁴ + a x³ + b x² + c x + d (complex arrays), Ferrari's method: for the depressed
    y⁴ + p y² + q y + r (x = y − a/4), (y² + m)² = (2m − p) y² − q y + m² − r is a perfect square for m a root
    of 8m³ − 4p m² − 8r m + 4pr − q² = 0; the one with the largest |2m − p| is taken."""
    p = b - 0.375 * a * a
    q = c - 0.5 * a * b + 0.125 * a ** 3
    r = d - 0.25 * a * c + a * a * b / 16.0 - 3.0 * a ** 4 / 256.0
    ms = _cubic(-0.5 * p, -r, 0.5 * p * r - 0.125 * q * q)
    m = ms[0]
    s2 = 2.0 * m - p
    for mk in ms[1:]:
        sk = 2.0 * mk - p
        better = np.abs(sk) > np.abs(s2)
        m, s2 = np.where(better, mk, m), np.where(better, sk, s2)
    s = np.sqrt(s2)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = q / (2.0 * s)
    y1, y2 = _quadratic(-s, m + h)
    y3, y4 = _quadratic(s, m - h)
    return [y - 0.25 * a for y in (y1, y2, y3, y4)]


def poly_roots_small(c: np.ndarray, newton_steps: int = _NEWTON_STEPS) -> np.ndarray:
    """Roots (n, N) of the monic polynomials sⁿ + c₁sⁿ⁻¹ + … + cₙ, columns of c (n, N), n ≤ 4: closed form,
    then ``newton_steps`` Newton steps on each root (NaN where a step divides by zero: the caller's check
    then rejects the column)."""
    n = c.shape[0]
    cc = [c[k].astype(complex) for k in range(n)]
    if n == 1:
        roots = [-cc[0]]
    elif n == 2:
        roots = list(_quadratic(cc[0], cc[1]))
    elif n == 3:
        roots = _cubic(*cc)
    elif n == 4:
        roots = _quartic(*cc)
    else:
        raise ValueError(f"order {n} > {MAX_ORDER}")
    x = np.stack(roots, axis=0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for _ in range(newton_steps):
            pv = np.ones_like(x)
            dp = np.zeros_like(x)
            for k in range(n):
                dp = dp * x + pv
                pv = pv * x + c[k]
            x = x - pv / dp
    return x


#: A root with |Im λ| at most this times its column's max |λ| is real (its imaginary part is rounding); a pair
#: closer to the real axis than SEPARATION / 2 fails the separation check anyway.
_REAL_TOL = 1e-9


def _as_conjugate_pairs(lam: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The roots (n, N) of real polynomials as LAPACK returns the eigenvalues of a real matrix: real ones
    exactly real, then complex ones in adjacent exactly conjugate pairs, positive imaginary part first; a mask
    (N,) of the columns where that pairing holds to 1e-8 relative (the others are left to LAPACK); and the
    order (n, N) the roots were taken in (``np.take_along_axis(lam, order, axis=0)`` before the pairing).

    Exact conjugates matter downstream: the conjugate modes' frequencies |λ|, |Im λ| are then equal to the
    bit, as the searches that merge them into their grids expect (a pair 1e-16 apart would be two grid points
    that narrow a refinement bracket to nothing)."""
    n, N = lam.shape
    scale = np.max(np.abs(lam), axis=0)
    real = np.abs(lam.imag) <= _REAL_TOL * scale
    lam = np.where(real, lam.real + 0j, lam)
    order = np.lexsort((np.abs(lam.imag), lam.real, ~real), axis=0)
    lam = np.take_along_axis(lam, order, axis=0)
    real = np.take_along_axis(real, order, axis=0)
    # complex roots sit at positions n_real + 2k (first of a pair) and n_real + 2k + 1
    n_real = np.sum(real, axis=0)
    ok = (n - n_real) % 2 == 0                          # an odd number of complex roots cannot pair up
    first = ~real & ((np.arange(n)[:, None] - n_real) % 2 == 0) & ok
    pos, cols = np.nonzero(first)
    if pos.size:
        a, b = lam[pos, cols], lam[pos + 1, cols]
        up = np.where(a.imag > 0.0, a, b)
        ok[cols[np.abs(a - np.conj(b)) > 1e-8 * scale[cols]]] = False
        lam[pos, cols] = up
        lam[pos + 1, cols] = np.conj(up)
    return lam, ok, order


def _horner(lr: np.ndarray, li: np.ndarray, Mb: list[np.ndarray], first: np.ndarray | float) -> np.ndarray:
    """Σ_k λ^{n−1−k} (M_k b)_i per component, eigenvalue and matrix (n, n, N) in real arithmetic (the real
    M_k b against complex λ: a third of the time of the complex broadcasts); ``first`` = b (M₀ = I)."""
    ur = lr * first + Mb[0]
    ui = li * first + 0.0 * Mb[0]
    for m in Mb[1:]:
        ur, ui = ur * lr - ui * li + m, ur * li + ui * lr
    return ur + 1j * ui


def _adjugate_ones(lam: np.ndarray, Ms: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(adj(λI − A) b, bᵀ adj(λI − A)) for b = (1, …, 1), (n, n, N) each: at a simple eigenvalue adj(λI − A) ∝
    v wᵀ (right and left eigenvectors), so these are v and w unless wᵀb = 0 or bᵀv = 0."""
    lr, li = lam.real[None], lam.imag[None]
    return tuple(_horner(lr, li, [np.einsum(spec, M)[:, None, :] for M in Ms], 1.0)
                 for spec in ("nij->in", "nij->jn"))


def _adjugate_column(lam: np.ndarray, Ms: list[np.ndarray], j: np.ndarray) -> np.ndarray:
    """Unit v ∝ adj(λI − A) e_j, column j (n, N) of the adjugate per eigenvalue (n, n, N): with j the largest
    component of the left eigenvector this is the adjugate's largest column (adj ∝ v wᵀ), the most accurate
    multiple of v."""
    n = lam.shape[0]
    lr, li = lam.real[None], lam.imag[None]
    idx = np.ascontiguousarray(j.T)[:, None, :]                      # (N, 1, eigenvalue)
    Mb = [np.take_along_axis(M, np.broadcast_to(idx, (M.shape[0], n, n)), axis=2).transpose(1, 2, 0)
          for M in Ms]                                               # M[N, i, j(eigenvalue)] → (i, eigenvalue, N)
    u = _horner(lr, li, Mb, (np.arange(n)[:, None, None] == j[None]).astype(float))
    return u / np.sqrt(np.sum(u.real ** 2 + u.imag ** 2, axis=0))


def _times(AT: np.ndarray, v: np.ndarray) -> np.ndarray:
    """A v per eigenvector and matrix: AT (n, n, N) (A's rows, columns, stack), v (n, n, N) → (n, n, N)."""
    out = AT[:, 0, None, :] * v[0][None]
    for k in range(1, AT.shape[1]):
        out += AT[:, k, None, :] * v[k][None]
    return out


#: Matrices per block: the (n, n, block) temporaries then stay in cache (10⁴ 4 × 4 matrices, measured on this
#: module's first version in one paired run: 37 ms in one block, 26 ms in blocks of 2048, 28 of 1024, 43 of 256).
_BLOCK = 2048


def small_eig(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(λ (N, n), V (N, n, n) with unit columns, verified (N,) bool) of a stack of real A (N, n, n), 2 ≤ n ≤ 4.

    Rows not ``verified`` (see the module docstring) hold values that must not be used."""
    A = np.asarray(A, float)
    N, n = A.shape[0], A.shape[1]
    if A.ndim != 3 or A.shape[2] != n or not 2 <= n <= MAX_ORDER:
        raise ValueError(f"small_eig is for stacks (N, n, n) of orders 2..{MAX_ORDER}, not {A.shape}")
    if N <= _BLOCK:
        return _small_eig(A)
    lam = np.empty((N, n), complex)
    V = np.empty((N, n, n), complex)
    verified = np.empty(N, bool)
    for s0 in range(0, N, _BLOCK):
        sl = slice(s0, s0 + _BLOCK)
        lam[sl], V[sl], verified[sl] = _small_eig(A[sl])
    return lam, V, verified


def _small_eig(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`small_eig` on one block. Floating-point exceptions are silent: a row that overflows (entries
    beyond ~1e77: the recursion forms A⁴) or divides by zero ends with non-finite values that fail its check."""
    with np.errstate(all="ignore"):
        return _small_eig_checked(A)


def _small_eig_checked(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n = A.shape[1]
    c, Ms = char_poly_adjugate(A)
    lam, paired, _ = _as_conjugate_pairs(poly_roots_small(c))
    AT = np.ascontiguousarray(A.transpose(1, 2, 0))
    # the roots of the computed p carry its coefficients' rounding (up to ~1e-12 of max|λ| on the smallest
    # root of a spread spectrum): the two-sided Rayleigh quotient wᵀAv / wᵀv of the adjugate's right and left
    # vectors brings each eigenvalue to LAPACK's accuracy (its error is quadratic in theirs)
    v, w = _adjugate_ones(lam, Ms)
    lam_rq = np.sum(w * _times(AT, v), axis=0) / np.sum(w * v, axis=0)
    lam, paired_rq, order = _as_conjugate_pairs(np.where(np.isfinite(lam_rq), lam_rq, lam))
    # the eigenvector at the refined λ from the adjugate's largest column: the one of the left vector's largest
    # component (w at the unrefined λ is close enough to choose it; conjugate eigenvalues choose alike), taken
    # along with its eigenvalue when the refined values sort differently
    j = np.take_along_axis(np.argmax(np.abs(w), axis=0), order, axis=0)
    v = _adjugate_column(lam, Ms, j)
    res = _times(AT, v) - v * lam[None]
    res = np.sqrt(np.max(np.sum(res.real ** 2 + res.imag ** 2, axis=0), axis=0))
    scale = np.sqrt(np.einsum("nij,nij->n", A, A))
    gap = np.abs(lam[:, None] - lam[None, :]) + np.where(np.eye(n, dtype=bool), np.inf, 0.0)[:, :, None]
    apart = np.min(gap, axis=(0, 1)) > SEPARATION * np.max(np.abs(lam), axis=0)
    verified = (res <= RESIDUAL_TOL * scale) & apart & paired & paired_rq & np.all(np.isfinite(lam), axis=0)
    return np.ascontiguousarray(lam.T), np.ascontiguousarray(v.transpose(2, 0, 1)), verified
