"""Analogue first/second-order sections to digital second-order sections (SOS rows for ``scipy.signal.sosfilt``).

A section is ``(b, a)``: numerator and denominator coefficients in s, descending powers, length 3, with a
second-order denominator (``a[0] ≠ 0``) or a first-order one (``a[0] = 0``, ``a[1] ≠ 0``). A digital row is
``[b0, b1, b2, 1, a1, a2]`` in z⁻¹.

Two methods:

* ``"matched"`` (default) — magnitude-matched sections after M. Vicanek, *Matched Second Order Digital Filters*
  (2016): the poles are mapped exactly, z = e^{pT} (impulse invariance of the denominator), and the numerator
  is the one whose magnitude equals the analogue section's at ω = 0, at Nyquist (ω = π) and at one match
  frequency (the section's natural frequency, or fs/4 when that is above 0.45 fs). With φ0 = cos²(ω/2),
  φ1 = sin²(ω/2), φ2 = 4φ0φ1, any real b has |B(e^{jω})|² = B0 φ0 + B1 φ1 + B2 φ2 with B0 = (b0+b1+b2)²,
  B1 = (b0−b1+b2)², B2 = −4 b0 b2; the three targets fix B0, B1, B2 and b follows in closed form
  (b1 = (√B0 − √B1)/2, b0 + b2 = (√B0 + √B1)/2, b0 b2 = −B2/4). Unlike the bilinear transform it does not
  squeeze the whole axis into [0, fs/2], so a corner near or above Nyquist keeps its magnitude; the phase is
  not matched (irrelevant for r.m.s. values). A first-order section matches at 0 and π only. When no real b
  meets the three targets (W² + B2 < 0, e.g. zeros on or near the jω axis), the zeros are mapped by the matched
  z-transform (z = e^{sT}) and the gain is set at the match frequency.
* ``"bilinear"`` — Tustin, each section prewarped at its own natural frequency when that is below 0.45 fs
  (not prewarped otherwise).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from railtune.errors import ParameterError, check_choice, check_positive

__all__ = ["DISCRETISATION_METHODS", "section_polynomials", "natural_frequency", "matched_section",
           "bilinear_section", "discretise_sections", "sos_magnitude"]

DISCRETISATION_METHODS = ("matched", "bilinear")

# sections whose natural frequency is above this fraction of fs are matched at fs/4 / not prewarped
_NEAR_NYQUIST = 0.45

Section = tuple[np.ndarray, np.ndarray]


def section_polynomials(zeros: Sequence[complex], poles: Sequence[complex], gain: float) -> Section:
    """(b, a), length-3 real coefficient arrays in s (descending), of gain·Π(s − z)/Π(s − p); ≤ 2 zeros and
    1 or 2 poles, complex ones in conjugate pairs."""
    if len(zeros) > 2 or not 1 <= len(poles) <= 2 or len(zeros) > len(poles):
        raise ParameterError("section", f"{len(zeros)} zeros, {len(poles)} poles", "a proper section of order 1 or 2")
    b = gain * np.real(np.poly(np.asarray(zeros, complex))) if len(zeros) else np.array([float(gain)])
    a = np.real(np.poly(np.asarray(poles, complex)))
    return np.concatenate([np.zeros(3 - b.size), b]), np.concatenate([np.zeros(3 - a.size), a])


def natural_frequency(a: np.ndarray) -> float:
    """Natural frequency [rad/s] of a section's denominator: √(a2/a0), or a2/a1 for a first-order one."""
    return float(np.sqrt(abs(a[2] / a[0]))) if a[0] != 0 else float(abs(a[2] / a[1]))


def _analog_mag2(b: np.ndarray, a: np.ndarray, w: float) -> float:
    s = 1j * w
    return float(abs(np.polyval(b, s) / np.polyval(a, s)) ** 2)


def _digital_denominator(a: np.ndarray, T: float) -> np.ndarray:
    poles = np.roots(a[np.flatnonzero(a)[0]:])
    zp = np.exp(poles * T)
    den = np.real(np.poly(zp))
    return np.concatenate([den, np.zeros(3 - den.size)])


def _poly_z_mag2(c: np.ndarray, w: float) -> float:
    return float(abs(c[0] + c[1] * np.exp(-1j * w) + c[2] * np.exp(-2j * w)) ** 2)


def matched_section(b: np.ndarray, a: np.ndarray, fs: float, f_match_hz: float | None = None) -> np.ndarray:
    """Magnitude-matched digital row of the analogue section (b, a) at ``fs`` [Hz] (module docstring);
    ``f_match_hz`` defaults to the section's natural frequency (fs/4 when that is above 0.45 fs)."""
    fs = check_positive("fs", fs, "Hz")
    T = 1.0 / fs
    den = _digital_denominator(a, T)
    target = lambda w: _analog_mag2(b, a, w * fs) * _poly_z_mag2(den, w)  # noqa: E731 - |H(jωfs)|²|A(e^{jω})|²
    B0, B1 = target(0.0), target(np.pi)
    sq0, sq1 = np.sqrt(B0), np.sqrt(B1)
    if a[0] == 0 and b[0] == 0:          # first order: b0 + b1 z⁻¹ matched at 0 and π
        return np.array([(sq0 + sq1) / 2.0, (sq0 - sq1) / 2.0, 0.0, 1.0, den[1], 0.0])
    if f_match_hz is None:
        f_match_hz = natural_frequency(a) / (2.0 * np.pi)
        if f_match_hz > _NEAR_NYQUIST * fs:
            f_match_hz = fs / 4.0
    wm = 2.0 * np.pi * check_positive("f_match_hz", f_match_hz, "Hz") / fs
    phi0, phi1 = np.cos(wm / 2.0) ** 2, np.sin(wm / 2.0) ** 2
    B2 = (target(wm) - B0 * phi0 - B1 * phi1) / (4.0 * phi0 * phi1)
    W = (sq0 + sq1) / 2.0
    disc = W * W + B2
    if -1e-6 * W * W <= disc < 0.0:   # a double zero at z = ±1 (high pass: disc = 0 exactly) seen through round-off
        disc = 0.0
    if disc < 0.0:    # no real b meets all three targets: matched z-transform zeros, gain right at f_match
        num = np.real(np.poly(np.exp(np.roots(b[np.flatnonzero(b)[0]:]) * T))) if np.count_nonzero(b) > 1 \
            else np.array([1.0])
        num = np.concatenate([num, np.zeros(3 - num.size)])
        num *= np.sqrt(target(wm) / _poly_z_mag2(num, wm))
        return np.array([num[0], num[1], num[2], 1.0, den[1], den[2]])
    b0 = (W + np.sqrt(disc)) / 2.0
    b2 = -B2 / (4.0 * b0) if b0 != 0 else 0.0
    return np.array([b0, (sq0 - sq1) / 2.0, b2, 1.0, den[1], den[2]])


def bilinear_section(b: np.ndarray, a: np.ndarray, fs: float, f_prewarp_hz: float | None = None) -> np.ndarray:
    """Tustin digital row of (b, a) at ``fs`` [Hz], prewarped at ``f_prewarp_hz`` (default: the section's
    natural frequency when below 0.45 fs, else no prewarping): s = K (1 − z⁻¹)/(1 + z⁻¹), K = ω_p/tan(ω_p T/2)."""
    fs = check_positive("fs", fs, "Hz")
    if f_prewarp_hz is None:
        f_nat = natural_frequency(a) / (2.0 * np.pi)
        f_prewarp_hz = f_nat if f_nat < _NEAR_NYQUIST * fs else None
    if f_prewarp_hz is None:
        K = 2.0 * fs
    else:
        wp = 2.0 * np.pi * check_positive("f_prewarp_hz", f_prewarp_hz, "Hz")
        K = wp / np.tan(wp / (2.0 * fs))
    # substitute s = K (1 − q)/(1 + q), q = z⁻¹, and multiply through by (1 + q)²
    basis = [np.array([K * K, -2 * K * K, K * K]), np.array([K, 0.0, -K]), np.array([1.0, 2.0, 1.0])]
    num = sum(c * v for c, v in zip(b, basis))
    den = sum(c * v for c, v in zip(a, basis))
    return np.concatenate([num / den[0], den / den[0]])


def discretise_sections(sections: Sequence[Section], fs: float, method: str = "matched") -> np.ndarray:
    """(n, 6) SOS array of the cascade of analogue ``sections`` at ``fs`` [Hz] by ``method``."""
    method = check_choice("method", method, DISCRETISATION_METHODS)
    fs = check_positive("fs", fs, "Hz")
    one = matched_section if method == "matched" else bilinear_section
    return np.array([one(np.asarray(b, float), np.asarray(a, float), fs) for b, a in sections])


def sos_magnitude(sos: np.ndarray, f_hz: np.ndarray, fs: float) -> np.ndarray:
    """|H(e^{j2πf/fs})| of an SOS cascade at frequencies f [Hz]."""
    q = np.exp(-2j * np.pi * np.asarray(f_hz, float) / fs)
    h = np.ones(q.shape, complex)
    for row in np.asarray(sos, float):
        h *= (row[0] + row[1] * q + row[2] * q * q) / (row[3] + row[4] * q + row[5] * q * q)
    return np.abs(h)
