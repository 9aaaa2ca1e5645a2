"""Minimal zero-pole-gain form of one channel of a state-space model (uncontrollable and unobservable modes
removed by orthogonal staircase projections, transmission zeros from the Rosenbrock pencil)."""

from __future__ import annotations

import numpy as np

from railtune._scipy_lazy import eigvals
from railtune.errors import ParameterError
from railtune.lti.statespace import StateSpace

__all__ = ["minimal_zpk"]


def _reachable_basis(A: np.ndarray, B: np.ndarray, tol: float) -> np.ndarray:
    """Orthonormal basis of the controllable subspace of (A, B) by the staircase (block Arnoldi)."""
    n = A.shape[0]
    basis = np.zeros((n, 0))
    new = B
    while basis.shape[1] < n:
        new = new - basis @ (basis.T @ new)
        new = new - basis @ (basis.T @ new)            # re-orthogonalise
        if new.size == 0:
            break
        U, s, _ = np.linalg.svd(new, full_matrices=False)
        r = int(np.sum(s > tol))
        if r == 0:
            break
        basis = np.hstack([basis, U[:, :r]])
        new = A @ U[:, :r]
    return basis


def _vanishes(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, z: complex, rel: float = 1e-2) -> bool:
    """True when the transfer function vanishes at ``z`` (a zero): |G(z)| below ``rel`` times |G| a short way off
    (1 % of max(1, |z|), off the real axis). The pencil's infinite eigenvalues, computed as finite ones of size
    about ε^(−1/r) times the system's (r the relative degree: only 5 times its largest pole for r = 8), are not
    zeros of G: there G ≈ k s^−r changes by a per cent, not by orders of magnitude."""
    n = A.shape[0]
    eye = np.eye(n)

    def G(s: complex) -> complex:
        return complex(C[0] @ np.linalg.solve(s * eye - A, B)[:, 0] + D[0, 0])

    with np.errstate(all="ignore"):
        try:
            near = G(z + 1e-2 * max(1.0, abs(z)) * np.exp(1j * np.pi / 3))   # off the real axis: never z itself
            at = G(z)
        except np.linalg.LinAlgError:              # z on a pole: not a zero of the minimal system
            return False
    return bool(np.isfinite(at) and np.isfinite(near) and abs(at) <= rel * abs(near))


def minimal_zpk(sys: StateSpace, input: str | None = None, output: str | None = None,
                tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray, float]:
    """(zeros, poles, gain) of one SISO channel after removing uncontrollable and unobservable modes.

    Uncontrollable and unobservable modes are removed with orthogonal staircase projections (relative
    rank tolerance ``tol``), then the transmission zeros are the finite generalised eigenvalues of the
    Rosenbrock pencil [[A, B], [C, D]] − s [[I, 0], [0, 0]] at which the transfer function vanishes (the
    pencil's infinite eigenvalues may come out large but finite) — and the gain is read off the response at
    test points away from every pole and zero: gain = G(s₀) Π(s₀ − p) / Π(s₀ − z).
    """
    chan = sys.select(inputs=input if input is not None else [sys.inputs[0]],
                      outputs=output if output is not None else [sys.outputs[0]])
    if chan.ninputs != 1 or chan.noutputs != 1:
        raise ParameterError("input/output", (input, output), "one input and one output")
    A, B, C, D = chan.A, chan.B, chan.C, chan.D
    scale = max(np.linalg.norm(A, 2), 1.0)
    Qc = _reachable_basis(A, B / max(np.linalg.norm(B), 1e-300), tol * scale)
    A, B, C = Qc.T @ A @ Qc, Qc.T @ B, C @ Qc
    Qo = _reachable_basis(A.T, C.T / max(np.linalg.norm(C), 1e-300), tol * scale)
    A, B, C = Qo.T @ A @ Qo, Qo.T @ B, C @ Qo
    n = A.shape[0]
    poles = np.linalg.eigvals(A) if n else np.zeros(0, complex)
    M = np.block([[A, B], [C, D]])
    N = np.zeros_like(M)
    N[:n, :n] = np.eye(n)
    z = eigvals(M, N) if n else np.zeros(0, complex)
    z = z[np.isfinite(z) & (np.abs(z) < 1e8 * scale)]
    # the pencil's infinite eigenvalues can come out large but finite (seen: ±2.8e7j for a 4-pole, 2-zero cascade
    # of norm 7): keep the candidates at which the transfer function does vanish
    zeros = np.array([x for x in z if _vanishes(A, B, C, D, x)], complex)
    mag = np.abs(np.concatenate([poles, zeros, [1.0]])).max()
    s0 = mag * np.array([1.5j + 0.3, 2.5j + 1.0, 4.0j])
    G = np.array([(C @ np.linalg.solve(s * np.eye(n) - A, B))[0, 0] + D[0, 0] for s in s0])
    ratio = G * np.prod(s0[:, None] - poles[None, :], axis=1) / np.prod(s0[:, None] - zeros[None, :], axis=1)
    return zeros, poles, float(np.median(ratio.real))
