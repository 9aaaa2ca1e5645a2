"""A small frozen zero-pole-gain container for rational approximants of fractional operators.

The approximants of this package (Oustaloup, refined Oustaloup, fractional powers of rational functions)
reach 20–60 pole/zero pairs spread over many decades; expanded into polynomials they lose every digit.
They therefore stay as roots: :meth:`Zpk.freqresp` evaluates the product factor by factor, pairing each
zero with a pole so that intermediate values stay O(1), and :meth:`Zpk.to_ss` hands the roots to
:meth:`railtune.lti.StateSpace.from_zpk`, which realises a cascade of first/second-order sections.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from railtune.errors import ParameterError, check_real
from railtune.lti.statespace import StateSpace
from railtune.lti.zpk import SortedZpk

__all__ = ["Zpk"]


def _roots_array(name: str, values: Sequence[complex] | np.ndarray) -> np.ndarray:
    arr = np.asarray(values, dtype=complex).ravel()
    if not np.all(np.isfinite(arr)):
        raise ParameterError(name, arr, "finite complex numbers")
    return arr


def _check_conjugate(name: str, roots: np.ndarray, rtol: float = 1e-8) -> None:
    """Complex roots must come in conjugate pairs (a real-coefficient transfer function)."""
    if roots.size == 0 or not roots.imag.any():     # real roots (every Oustaloup approximant's) pair trivially
        return
    scale = np.maximum(1.0, np.abs(roots))
    mirror = np.sort_complex(np.conj(roots))
    if not np.allclose(np.sort_complex(roots), mirror, rtol=0.0, atol=rtol * float(scale.max())):
        raise ParameterError(name, roots, "complex roots in conjugate pairs (real coefficients)")


@dataclass(frozen=True, eq=False)
class Zpk:
    """SISO transfer function ``gain · Π(s − zeros) / Π(s − poles)`` (s in rad/s).

    Parameters
    ----------
    zeros, poles : array_like of complex
        Roots [rad/s]; complex roots must come in conjugate pairs. Stored as read-only complex arrays.
    gain : float
        Real leading coefficient ``k`` (not the DC gain).
    """

    zeros: np.ndarray
    poles: np.ndarray
    gain: float

    __array_ufunc__ = None      # make NumPy scalars defer to __rmul__ instead of building object arrays

    def __post_init__(self) -> None:
        zeros = _roots_array("zeros", self.zeros)
        poles = _roots_array("poles", self.poles)
        _check_conjugate("zeros", zeros)
        _check_conjugate("poles", poles)
        gain = check_real("gain", self.gain)
        for arr in (zeros, poles):
            arr.setflags(write=False)
        object.__setattr__(self, "zeros", zeros)
        object.__setattr__(self, "poles", poles)
        object.__setattr__(self, "gain", gain)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_tf(cls, num: Sequence[float], den: Sequence[float]) -> Zpk:
        """From polynomial coefficients (highest power first). Meant for low-order data only."""
        num_a = np.trim_zeros(np.atleast_1d(np.asarray(num, dtype=float)), "f")
        den_a = np.trim_zeros(np.atleast_1d(np.asarray(den, dtype=float)), "f")
        if num_a.size == 0:
            raise ParameterError("num", list(np.atleast_1d(num)), "a nonzero polynomial")
        if den_a.size == 0:
            raise ParameterError("den", list(np.atleast_1d(den)), "a nonzero polynomial")
        return cls(np.roots(num_a), np.roots(den_a), float(num_a[0] / den_a[0]))

    # ------------------------------------------------------------------ properties
    @property
    def order(self) -> int:
        """Number of states of a minimal realisation, max(#poles, #zeros)."""
        return int(max(self.poles.size, self.zeros.size))

    @property
    def is_proper(self) -> bool:
        """True when #zeros ≤ #poles (realisable as a state-space system)."""
        return self.zeros.size <= self.poles.size

    def __repr__(self) -> str:
        return f"Zpk(order={self.order}, nzeros={self.zeros.size}, npoles={self.poles.size}, gain={self.gain:.6g})"

    # ------------------------------------------------------------------ evaluation
    @functools.cached_property
    def _sorted(self) -> SortedZpk:
        """The sorted form, once per instance (the roots are read-only): the loop metrics' scalar searches evaluate
        one approximant thousands of times per design point, and sorting its 20-60 roots cost as much as that."""
        return SortedZpk(self.zeros, self.poles, self.gain)

    def evaluate(self, s: np.ndarray | complex) -> np.ndarray:
        """G(s) at complex points ``s``, evaluated as a product of zero/pole ratios (no polynomials): the one
        zero-pole-gain evaluator, :class:`railtune.lti.zpk.SortedZpk`."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return self._sorted.response(s)

    def freqresp(self, omega: np.ndarray | float) -> np.ndarray:
        """G(jω) for angular frequencies ``omega`` [rad/s] (any shape; same shape returned)."""
        return self.evaluate(1j * np.asarray(omega, dtype=float))

    def to_ss(self, input: str = "u", output: str = "y") -> StateSpace:
        """A railtune :class:`~railtune.lti.StateSpace` (cascade of ≤ 2nd-order sections).

        Raises :class:`~railtune.errors.ParameterError` when the transfer function is improper.
        """
        if not self.is_proper:
            raise ParameterError("zpk", repr(self), "a proper transfer function (#zeros <= #poles) for to_ss",
                                 "keep_integer_part with a positive integer order adds zeros at s = 0")
        return StateSpace.from_zpk(self.zeros, self.poles, self.gain, input=input, output=output)

    # ------------------------------------------------------------------ algebra
    def __mul__(self, other: Zpk | float) -> Zpk:
        """Series connection (product of transfer functions) or scaling by a real number."""
        if isinstance(other, Zpk):
            return Zpk(np.concatenate([self.zeros, other.zeros]), np.concatenate([self.poles, other.poles]),
                       self.gain * other.gain)
        k = check_real("other", other)
        return Zpk(self.zeros, self.poles, self.gain * k)

    __rmul__ = __mul__

    def inverse(self) -> Zpk:
        """1/G (zeros and poles swapped)."""
        if self.gain == 0.0:
            raise ParameterError("gain", self.gain, "a nonzero gain to invert")
        return Zpk(self.poles, self.zeros, 1.0 / self.gain)

    def cancel_origin(self) -> Zpk:
        """Cancel zeros exactly at s = 0 against poles exactly at s = 0."""
        z0 = self.zeros == 0
        p0 = self.poles == 0
        n = int(min(z0.sum(), p0.sum()))
        if n == 0:
            return self
        zi = np.flatnonzero(z0)[:n]
        pi = np.flatnonzero(p0)[:n]
        return Zpk(np.delete(self.zeros, zi), np.delete(self.poles, pi), self.gain)
