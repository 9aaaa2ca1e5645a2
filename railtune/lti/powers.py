"""Integer powers q^k (k = 0 … T − 1) of complex numbers by doubling: the samples e^{λ k h} of modal responses on
uniform grids without one exponential per sample (the batched peak search, the tilt curve response)."""

from __future__ import annotations

import numpy as np

__all__ = ["powers"]


def powers(q: np.ndarray, T: int) -> np.ndarray:
    """P[k] = q^k for k < T, by doubling (relative error ≲ k ε, as a running product's): q (...) → (T, ...).

    Each step multiplies the first block of powers by q^(2^j) into the next one: log₂T contiguous multiplies
    instead of a running product's T dependent ones (16 modes × 4 140 samples: 0.08 against 0.38 ms, measured).
    """
    q = np.asarray(q, complex)
    P = np.empty((T,) + q.shape, complex)
    if T < 1:
        return P
    P[0] = 1.0
    if T > 1:
        P[1] = q
    k, qk = 2, q * q
    while k < T:
        m = min(k, T - k)
        np.multiply(P[:m], qk, out=P[k:k + m])
        qk = qk * qk
        k *= 2
    return P
