"""Fixed-point coefficients of a digital controller: quantisation, pole movement, stability, the smallest word.

Each section's coefficients are stored as W-bit two's-complement integers, the numerator (b0 b1 b2) and the
denominator (a1 a2) each in its own Q format: fraction length F = W − 1 − I, where I = max(0, ⌈log2 max|c|⌉)
integer bits hold the group's largest coefficient (|c| < 2^I; exactly 2^I takes one more bit), each value rounded
to the nearest multiple of 2^−F (the per-section formats of a fixed-point DSP; the denominator's |a1| < 2 keeps
W − 2 fraction bits whatever the gain). :func:`quantise` reports what that does to the
controller:

* the pole movement max |p_q − p| (poles of each section, matched to their unquantised counterparts),
* the stability verdict (every pole inside the unit circle, an integrator's at most on it, |z| ≤ 1 + 1e-12),
* the largest relative change of |K(e^{jωT})| over a band (default 0.1 Hz to 0.4 f_s), and of its phase.

:func:`smallest_word` finds the smallest W in [8, 64] for which the quantised controller is stable and within a
relative tolerance of the unquantised one over the band (the metrics' own change follows once the sampled-data
assessment of issue 17 lands; the band deviation bounds it for a loop whose sensitivity is moderate).

What quantisation of the *signals and states* (the arithmetic) adds is :mod:`railtune.implementation.fixedarith`
(ℓ1 scaling, a bit-exact model, the worst-case error bound and the rounding noise; ``railtune export c --fixed W``).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from railtune.errors import ParameterError, check_int
from railtune.implementation.digital import DigitalController
from railtune.lti.c2d import sos_response

__all__ = ["QuantisedCoefficients", "quantise", "quantisations", "smallest_word", "WORD_BITS"]

#: Valid word lengths [bits].
WORD_BITS = (8, 64)


@dataclass(frozen=True, eq=False)
class QuantisedCoefficients:
    """The outcome of :func:`quantise` (module docstring); ``sos`` holds the quantised values as floats,
    ``integers`` the stored words (b0 b1 b2 a1 a2 per section), ``frac_bits`` (F_b, F_a) per section."""

    word_bits: int
    frac_bits: tuple[tuple[int, int], ...]
    sos: np.ndarray
    integers: np.ndarray
    pole_shift: float
    stable: bool
    max_gain_change: float
    max_phase_change_deg: float
    band_hz: tuple[float, float]

    def as_dict(self) -> dict[str, object]:
        return {"word_bits": self.word_bits, "frac_bits": [list(f) for f in self.frac_bits],
                "pole_shift": self.pole_shift, "stable": self.stable, "max_gain_change": self.max_gain_change,
                "max_phase_change_deg": self.max_phase_change_deg, "band_hz": list(self.band_hz)}


def _check_word(word_bits: int) -> int:
    w = check_int("word_bits", word_bits, WORD_BITS[0])
    if w > WORD_BITS[1]:
        raise ParameterError("word_bits", w, f"an integer in [{WORD_BITS[0]}, {WORD_BITS[1]}]")
    return w


def _band(dc: DigitalController, band_hz: tuple[float, float] | None) -> tuple[float, float]:
    lo, hi = (0.1, 0.4 * dc.fs) if band_hz is None else (float(band_hz[0]), float(band_hz[1]))
    if not (0.0 < lo < hi < 0.5 * dc.fs):
        raise ParameterError("band_hz", (lo, hi), f"0 < LO < HI < fs/2 = {0.5 * dc.fs:g} Hz")
    return lo, hi


def _integer_bits(big: float, word: int, section: int) -> int:
    """Integer bits I (sign excluded) with |c| < 2^I for the largest coefficient ``big``; an error if the word
    cannot hold it."""
    ibits = max(0, math.ceil(math.log2(big))) if big > 0 else 0
    if big > 0 and big >= 2.0 ** ibits:
        ibits += 1
    if ibits > word - 1:
        raise ParameterError("word_bits", word, f"at least {ibits + 1} bits for section {section}'s coefficient "
                             f"{big:.6g}")
    return ibits


def _section_poles(row: np.ndarray) -> np.ndarray:
    return np.roots(row[3:]) if row[4] != 0.0 or row[5] != 0.0 else np.zeros(0, complex)


def quantise(dc: DigitalController, word_bits: int, band_hz: tuple[float, float] | None = None,
             points: int = 400) -> QuantisedCoefficients:
    """``dc``'s coefficients in ``word_bits``-bit per-section Q formats, and what that changes (module docstring)."""
    w = _check_word(word_bits)
    lo, hi = _band(dc, band_hz)
    frac, ints, q = [], np.zeros((dc.n_sections, 5), dtype=np.int64), dc.sos.copy()
    for i, row in enumerate(dc.sos):
        fs_ = []
        for cols in ([0, 1, 2], [4, 5]):                # numerator and denominator each in their own format
            c = row[cols]
            f = w - 1 - _integer_bits(float(np.max(np.abs(c))), w, i)
            n = np.clip(np.round(c * 2.0 ** f), -(2 ** (w - 1)), 2 ** (w - 1) - 1)
            ints[i, [0, 1, 2] if cols[0] == 0 else [3, 4]] = n.astype(np.int64)
            q[i, cols] = n / 2.0 ** f
            fs_.append(f)
        frac.append(tuple(fs_))
    shift = 0.0
    for r, rq in zip(dc.sos, q):
        p, pq = _section_poles(r), _section_poles(rq)
        if p.size:
            shift = max(shift, max(float(np.min(np.abs(pq - x))) for x in p))
    poles = np.concatenate([_section_poles(r) for r in q]) if len(q) else np.zeros(0)
    stable = bool(np.all(np.abs(poles) <= 1.0 + 1e-12))
    ww = 2 * math.pi * np.geomspace(lo, hi, points)
    K, Kq = sos_response(dc.sos, ww, dc.fs), sos_response(q, ww, dc.fs)
    with np.errstate(divide="ignore", invalid="ignore"):
        gain = np.abs(np.abs(Kq) / np.abs(K) - 1.0)
        phase = np.degrees(np.abs(np.angle(Kq / K)))
    return QuantisedCoefficients(w, tuple(frac), q, ints, shift, stable, float(np.nanmax(gain)),
                                 float(np.nanmax(phase)), (lo, hi))


def quantisations(dc: DigitalController, band_hz: tuple[float, float] | None = None
                  ) -> Iterator[tuple[int, QuantisedCoefficients]]:
    """(word, quantisation) for every word of :data:`WORD_BITS` upwards that can hold the coefficients (a word too
    short for a section's integer part is skipped): the one search order of every smallest-word finder."""
    for w in range(WORD_BITS[0], WORD_BITS[1] + 1):
        try:
            yield w, quantise(dc, w, band_hz)
        except ParameterError as exc:
            if exc.name != "word_bits":
                raise


def smallest_word(dc: DigitalController, tolerance: float = 0.01, band_hz: tuple[float, float] | None = None
                  ) -> QuantisedCoefficients:
    """The quantisation with the smallest word in [8, 64] bits that is stable and changes |K| by at most
    ``tolerance`` (relative) and its phase by at most ``tolerance`` rad over the band; an error if none does."""
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise ParameterError("tolerance", tolerance, "a finite number > 0")
    last = None
    for _, q in quantisations(dc, band_hz):
        last = q
        if q.stable and q.max_gain_change <= tolerance and math.radians(q.max_phase_change_deg) <= tolerance:
            return q
    raise ParameterError("tolerance", tolerance, "one a 64-bit word meets" + (
        f" (64 bits: |K| change {last.max_gain_change:.3g})" if last is not None else ""))
