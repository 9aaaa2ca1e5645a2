"""Continuous → discrete SISO systems for implementation on a controller's processor (issue 17).

Three mappings of a zero-pole-gain K(s) to K(z) at the sample rate f_s (period T = 1/f_s):

* ``"tustin"`` — the bilinear transform s = c (z − 1)/(z + 1), c = 2 f_s, or prewarped at f_w so that
  K(z) equals K(s) exactly at ω_w = 2π f_w: c = ω_w / tan(ω_w T / 2) (Franklin, Powell & Workman, *Digital
  Control of Dynamic Systems*, §6.3.2; MATLAB ``c2d(..., 'tustin', opts.PrewarpFrequency)``). Zeros at
  infinity map to z = −1. Through :func:`scipy.signal.bilinear_zpk` with the equivalent rate c/2.
* ``"zoh"`` — the exact zero-order-hold equivalent (step invariance): A_d = e^{AT}, B_d = ∫₀ᵀ e^{Aτ} dτ B from
  one matrix exponential (:func:`railtune.lti.timeresp.foh_matrices`), on the cascade realisation of K(s); zeros
  and gain of the discrete system from its Rosenbrock pencil (:func:`railtune.lti.minimal.minimal_zpk`, the same
  algebra in z).
* ``"matched"`` — matched pole-zero: z = e^{sT} for every pole and finite zero, the zeros at infinity at z = −1,
  the gain matched to K(s) at DC, or at ``match_hz`` (default f_s/20) when K has a pole or zero at s = 0.

The result is realised as second-order sections (rows [b0 b1 b2 1 a1 a2] for :func:`scipy.signal.sosfilt`,
transposed direct form II: each section's poles and zeros nearest each other), the form a fixed-point or
floating-point controller runs without the coefficient sensitivity of one high-order polynomial.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from railtune._scipy_lazy import bilinear_zpk, sosfreqz, zpk2sos
from railtune.errors import ParameterError, check_choice, check_positive
from railtune.lti.minimal import minimal_zpk
from railtune.lti.statespace import StateSpace
from railtune.lti.timeresp import foh_matrices

__all__ = ["C2D_METHODS", "c2d_zpk", "zpk_sos", "sos_response", "max_pole_hz", "at_most_nyquist"]

C2D_METHODS = ("tustin", "zoh", "matched")

ZPK = tuple[np.ndarray, np.ndarray, float]


def max_pole_hz(poles: Sequence[complex]) -> float:
    """The largest |p|/2π of the poles [Hz] (0 for none): what the sample rate must clear."""
    p = np.asarray(poles, complex)
    return float(np.max(np.abs(p)) / (2 * math.pi)) if p.size else 0.0


def _response(z: np.ndarray, p: np.ndarray, k: float, x: complex) -> complex:
    return k * np.prod(x - z) / np.prod(x - p)


def c2d_zpk(zeros: Sequence[complex], poles: Sequence[complex], gain: float, fs: float, method: str = "tustin",
            prewarp_hz: float | None = None, match_hz: float | None = None) -> ZPK:
    """(z_d, p_d, k_d) of K(z) at ``fs`` [Hz] by ``method`` (module docstring); ``prewarp_hz`` (Tustin) and
    ``match_hz`` (matched) in (0, fs/2)."""
    fs = check_positive("fs", fs, "Hz")
    method = check_choice("method", method, C2D_METHODS)
    if prewarp_hz is not None and method != "tustin":
        raise ParameterError("prewarp_hz", prewarp_hz, "no prewarp frequency unless method='tustin' (ZOH and "
                             f"matched pole-zero have none; method={method!r})")
    if match_hz is not None and method != "matched":
        raise ParameterError("match_hz", match_hz, "no matching frequency unless method='matched' "
                             f"(method={method!r})")
    z = np.asarray(zeros, complex).ravel()
    p = np.asarray(poles, complex).ravel()
    k = float(gain)
    if len(z) > len(p):
        raise ParameterError("controller", f"{len(z)} zeros, {len(p)} poles",
                             "a proper K(s) (no more zeros than poles)")
    T = 1.0 / fs
    if method == "tustin":
        rate = fs
        if prewarp_hz is not None:
            fw = check_positive("prewarp_hz", prewarp_hz, "Hz")
            if fw >= 0.5 * fs:
                raise ParameterError("prewarp_hz", fw, f"a frequency below fs/2 = {0.5 * fs:g} Hz")
            ww = 2 * math.pi * fw
            rate = 0.5 * ww / math.tan(0.5 * ww * T)
        zd, pd, kd = bilinear_zpk(z, p, k, rate)
        return np.asarray(zd, complex), np.asarray(pd, complex), float(np.real(kd))
    if method == "zoh":
        sys = StateSpace.from_zpk(z, p, k)
        if sys.nstates == 0:
            return np.zeros(0, complex), np.zeros(0, complex), float(sys.D[0, 0])
        Phi, Gam, _ = foh_matrices(sys.A, sys.B, T)
        disc = StateSpace(Phi, Gam, sys.C, sys.D)
        zd, pd, kd = minimal_zpk(disc)                                  # poles e^{pT} to rounding
        return np.asarray(zd, complex), np.asarray(pd, complex), float(kd)
    # matched pole-zero
    zd = np.concatenate([np.exp(z * T), -np.ones(len(p) - len(z))])
    pd = np.exp(p * T)
    at_zero = np.any(np.abs(np.concatenate([z, p])) < 1e-12)
    if at_zero:
        fm = 0.05 * fs if match_hz is None else check_positive("match_hz", match_hz, "Hz")
        if fm >= 0.5 * fs:
            raise ParameterError("match_hz", fm, f"a frequency below fs/2 = {0.5 * fs:g} Hz")
        s0, z0 = 2j * math.pi * fm, np.exp(2j * math.pi * fm * T)
    else:
        s0, z0 = 0.0, 1.0
    ratio = _response(z, p, k, s0) / _response(zd, pd, 1.0, z0)
    # a real gain: the magnitude matched, the sign of the real part kept (the phases differ off DC)
    kd = float(abs(ratio) * (1.0 if ratio.real >= 0 else -1.0))
    return zd, pd, kd


def at_most_nyquist(w: np.ndarray, fs: float) -> np.ndarray:
    """``w`` [rad/s] clamped to the Nyquist frequency π f_s: where a discrete loop's margin and peak searches,
    which range over all ω > 0, read its response (beyond Nyquist the limit ω → ∞ of a discrete loop is taken
    as its value at Nyquist)."""
    return np.minimum(np.asarray(w, float), math.pi * fs)


def zpk_sos(zeros: Sequence[complex], poles: Sequence[complex], gain: float) -> np.ndarray:
    """Second-order sections (n, 6) of a discrete K(z), poles paired with their nearest zeros; a static gain is
    one section [k 0 0 1 0 0]."""
    z = np.asarray(zeros, complex)
    p = np.asarray(poles, complex)
    if p.size == 0 and z.size == 0:
        return np.array([[float(gain), 0.0, 0.0, 1.0, 0.0, 0.0]])
    return np.asarray(zpk2sos(z, p, float(gain), pairing="nearest"), float)


def sos_response(sos: np.ndarray, w: np.ndarray, fs: float) -> np.ndarray:
    """K(e^{jωT}) of the sections at ``w`` [rad/s] (continuous frequencies), T = 1/fs."""
    w = np.asarray(w, float)
    return np.asarray(sosfreqz(sos, worN=w / fs)[1], complex)
