"""Coloured inputs: a shaping filter H in front of every input of a (stack of) state-space system(s).

A stochastic input that is white noise through H(s) (a track spectrum, :mod:`railtune.track.spectra`) is handled
exactly by augmenting the system: with H = (A_h, b_h, c_h, d_h) in front of input j,

    x' = A x + Σ_j B_j (c_h ξ_j + d_h w_j),   ξ_j' = A_h ξ_j + b_h w_j,

so variances, H2 norms and delayed variances of the augmented system are those of the coloured input. Each
input gets its own copy of H: delayed copies of one coloured signal (the wheelsets of a vehicle) are the
same white noise, delayed, through H.
"""

from __future__ import annotations

import numpy as np

from railtune.lti.statespace import StateSpace

__all__ = ["shape_inputs", "shape_system"]


def shape_inputs(A: np.ndarray, B: np.ndarray, C: np.ndarray, H: StateSpace | None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A', B', C') of the system(s) (A (..., n, n), B (..., n, m), C (..., p, n)) with the SISO filter ``H`` in
    front of every input (module docstring); ``H=None`` returns the arrays unchanged."""
    A, B, C = (np.asarray(x, float) for x in (A, B, C))
    if H is None:
        return A, B, C
    Ah, bh, ch, dh = H.A, H.B[:, 0], H.C[0, :], float(H.D[0, 0])
    n, m, nh = A.shape[-1], B.shape[-1], Ah.shape[0]
    batch = A.shape[:-2]
    N = n + m * nh
    A2 = np.zeros((*batch, N, N))
    B2 = np.zeros((*batch, N, m))
    A2[..., :n, :n] = A
    for j in range(m):
        sl = slice(n + j * nh, n + (j + 1) * nh)
        A2[..., :n, sl] = B[..., :, j:j + 1] * ch          # B_j c_h
        A2[..., sl, sl] = Ah
        B2[..., sl, j] = bh
        B2[..., :n, j] = B[..., :, j] * dh
    C2 = np.concatenate([C, np.zeros((*C.shape[:-1], m * nh))], axis=-1)
    return A2, B2, C2


def shape_system(sys: StateSpace, H: StateSpace | None) -> StateSpace:
    """:func:`shape_inputs` on a StateSpace (same signal names; feedthrough D·d_h); ``H=None`` returns ``sys``."""
    if H is None:
        return sys
    A, B, C = shape_inputs(sys.A, sys.B, sys.C, H)
    return StateSpace(A, B, C, sys.D * float(H.D[0, 0]), sys.inputs, sys.outputs)
