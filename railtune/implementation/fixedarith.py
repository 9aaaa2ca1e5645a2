"""Fixed-point arithmetic of a digital controller: scaling, a bit-exact model, and its error bound (issue 17, item 3).

:func:`fixed_point` takes a :class:`~railtune.implementation.digital.DigitalController`, its coefficients in
W-bit per-section Q formats (:func:`railtune.implementation.fixedpoint.quantise`) and the measurement's full
scale |y| ≤ Y, and chooses the Q format of every signal so that none can overflow:

* each section runs in transposed direct form II, ``out = b0 x + s1``, ``s1' = b1 x − a1 out + s2``,
  ``s2' = b2 x − a2 out``; products and sums are exact in a 64-bit accumulator, each stored value (the input
  sample, every section output, every state) is a W-bit integer rounded half up from the accumulator;
* the stored value v at a node is bounded by Y·‖h‖₁, h the impulse response from the controller input to that
  node (the ℓ1 or "worst-case" scaling of Jackson, *Digital Filters and Signal Processing*, 3rd ed., §11.5);
  its integer bits I = ⌊log2(bound)⌋ + 1 (bound + the node's own worst rounding error < 2^I) plus
  ``guard_bits`` (default 1) at the internal nodes, fraction bits F = W − 1 − I (F may exceed W − 1 for a small
  node). The rounding errors propagated from upstream nodes are not in that bound; the guard bit leaves them
  at least a factor 2 of headroom, values saturate rather than wrap, and a counter reports saturations. A pole
  on the unit circle (an integrator) has no finite ℓ1 norm: ``horizon_s`` then bounds the runs the scaling
  holds for (the norm summed over that many samples);
* the **error bound**: each rounding injects at most half an LSB, 2^−(F+1); at section i (output or either
  state) it reaches the controller output through z^−k / A_i(z) · ∏_{j>i} H_j(z), so
  |u_fixed − u| ≤ Σ_i (2^−(F_out,i+1) + 2^−(F_s1,i+1) + 2^−(F_s2,i+1)) ‖A_i⁻¹ ∏_{j>i} H_j‖₁
  + 2^−(F_in+1) ‖∏ H_j‖₁, where u is the output of the same sections in exact arithmetic with the quantised
  coefficients (:meth:`FixedPointController.reference_output`). It is rigorous for every run in which nothing
  saturated (each rounding then errs by at most half an LSB, and the sections are linear). Its statistical
  companion ``noise_rms`` takes each rounding as independent uniform noise of variance LSB²/12 (the standard
  model, Oppenheim & Schafer, *Discrete-Time Signal Processing*, 3rd ed., §6.9) through the ℓ2 norm of the
  same paths: what a ride-quality budget should compare with.

:meth:`FixedPointController.step_output` is the arithmetic bit for bit as the generated C
(:func:`railtune.implementation.ccode.c_sources` with ``fixed=``) computes it, in Python integers; the tests
compile the C and compare both. Accumulators are 64-bit: a word whose sums would not fit is refused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from railtune._scipy_lazy import sosfilt
from railtune.errors import ParameterError, check_int, check_positive
from railtune.implementation.digital import DigitalController
from railtune.implementation.fixedpoint import QuantisedCoefficients, quantise

__all__ = ["FixedPointController", "fixed_point", "noise_sources", "node_variances", "FIXED_WORD_BITS"]

#: Word lengths of the fixed-point C code [bits] (states stored as int32_t, accumulators int64_t).
FIXED_WORD_BITS = (8, 32)
_MAX_IMPULSE = 1 << 22
_ACC_BITS = 62


@dataclass(frozen=True, eq=False)
class FixedPointController:
    """The fixed-point realisation (module docstring): fraction bits of the input and of each section's output
    and states, the coefficient words, the bound, and the accumulator alignments the C code uses."""

    word_bits: int
    full_scale: float
    coefficients: QuantisedCoefficients
    frac_in: int
    frac_out: tuple[int, ...]
    frac_s1: tuple[int, ...]
    frac_s2: tuple[int, ...]
    error_bound: float
    output_sign: float
    horizon_samples: int | None
    #: the command's worst-case range Y·‖H_q‖₁ (the error bound is small against it, or the word too short)
    output_range: float = math.nan
    #: the r.m.s. of the rounding noise on the command, each rounding uniform over one LSB and independent
    #: (variance LSB²/12 through the ℓ2 norm of its path: the statistical companion of the bound)
    noise_rms: float = math.nan

    @property
    def sos(self) -> np.ndarray:
        return self.coefficients.sos

    def noise_sources(self) -> list[tuple[float, np.ndarray]]:
        """(variance per sample, path sections) of every independent rounding source (:func:`noise_sources`)."""
        return noise_sources(self.sos, self.frac_in, self.frac_out, self.frac_s1, self.frac_s2)

    def reference_output(self, y: np.ndarray) -> np.ndarray:
        """u = −K_q y in double precision: the same sections with the quantised coefficients, no rounding."""
        return self.output_sign * np.asarray(sosfilt(self.sos, np.asarray(y, float).ravel()), float)

    def accumulator_fracs(self, i: int) -> tuple[int, int, int]:
        """Fraction bits of the three sums of section ``i`` (out, s1', s2'): the finest of their terms."""
        fb, fa = self.coefficients.frac_bits[i]
        fx = self.frac_in if i == 0 else self.frac_out[i - 1]
        fo = self.frac_out[i]
        return (max(fb + fx, self.frac_s1[i]), max(fb + fx, fa + fo, self.frac_s2[i]), max(fb + fx, fa + fo))

    def simulate(self, y: np.ndarray) -> tuple[np.ndarray, int]:
        """(u, saturations): the command sequence of the fixed-point arithmetic from rest, bit for bit as the C
        code, and how many stored values saturated (the error bound holds when none did; module docstring)."""
        lim = 1 << (self.word_bits - 1)
        sat = [0]
        ints = [[int(v) for v in row] for row in self.coefficients.integers]
        fb_fa = self.coefficients.frac_bits
        state = [[0, 0] for _ in ints]
        fracs = [self.accumulator_fracs(i) for i in range(len(ints))]
        scale = 2.0 ** self.frac_in
        out = []
        for v in np.asarray(y, float).ravel():
            r = math.floor(v * scale + 0.5) if math.isfinite(v) else v      # as the C: NaN saturates low
            if not (r < lim and r >= -lim):
                sat[0] += 1
                x = lim - 1 if r > 0 else -lim
            else:
                x = int(r)
            fx = self.frac_in
            for i, (b0, b1, b2, a1, a2) in enumerate(ints):
                fb, fa = fb_fa[i]
                fo, f1, f2 = self.frac_out[i], self.frac_s1[i], self.frac_s2[i]
                acc_o, acc_1, acc_2 = fracs[i]
                o = _store(_align(b0 * x, fb + fx, acc_o) + _align(state[i][0], f1, acc_o), acc_o - fo, lim, sat)
                s1 = _store(_align(b1 * x, fb + fx, acc_1) - _align(a1 * o, fa + fo, acc_1)
                            + _align(state[i][1], f2, acc_1), acc_1 - f1, lim, sat)
                s2 = _store(_align(b2 * x, fb + fx, acc_2) - _align(a2 * o, fa + fo, acc_2), acc_2 - f2, lim, sat)
                state[i] = [s1, s2]
                x, fx = o, fo
            out.append(self.output_sign * x / 2.0 ** fx)
        return np.array(out, float), sat[0]

    def step_output(self, y: np.ndarray) -> np.ndarray:
        """The command sequence of :meth:`simulate` (what the C code's ``_step`` returns)."""
        return self.simulate(y)[0]


def _align(v: int, frac: int, target: int) -> int:
    """``v`` (``frac`` fraction bits) in ``target`` ≥ ``frac`` fraction bits: exact."""
    return v << (target - frac)


def _saturate(v: int, lim: int, sat: list[int]) -> int:
    if v >= lim or v < -lim:
        sat[0] += 1
        return lim - 1 if v > 0 else -lim
    return v


def _store(acc: int, shift: int, lim: int, sat: list[int]) -> int:
    """Round half up by ``shift`` bits (floor of acc/2^shift + 1/2) and saturate to the word."""
    return _saturate((acc + (1 << (shift - 1))) >> shift if shift > 0 else acc << (-shift), lim, sat)


def _impulse(sos: np.ndarray, n: int) -> np.ndarray:
    impulse = np.zeros(n)
    impulse[0] = 1.0
    return np.asarray(sosfilt(sos, impulse), float) if len(sos) else impulse


def _l1(sos: np.ndarray, n: int) -> float:
    """‖h‖₁ of the cascade ``sos`` over ``n`` samples (its impulse response summed)."""
    return float(np.sum(np.abs(_impulse(sos, n))))


def _radius(sos: np.ndarray) -> float:
    """The largest pole radius of the sections."""
    return max((float(np.max(np.abs(np.roots(r[3:])))) for r in sos if r[4] or r[5]), default=0.0)


def _impulse_length(sos: np.ndarray, fs: float, horizon_s: float | None) -> tuple[int, int | None]:
    radius = _radius(sos)
    if horizon_s is not None:
        n = int(math.ceil(check_positive("horizon_s", horizon_s, "s") * fs))
        if n > _MAX_IMPULSE:
            raise ParameterError("horizon_s", horizon_s, f"at most {_MAX_IMPULSE / fs:.6g} s at fs={fs:g} Hz")
        return n, n
    if radius >= 1.0 - 1e-9:
        raise ParameterError("horizon_s", None, "a run length in seconds: the controller has a pole on the unit "
                             f"circle (|z| = {radius:.12g}, an integrator), whose state has no bound for unbounded "
                             "runs")
    n = int(math.ceil(math.log(1e-16) / math.log(radius))) + 8 if radius > 0 else 8
    if n > _MAX_IMPULSE:
        raise ParameterError("horizon_s", None, f"a run length in seconds: the slowest pole (|z| = {radius:.12g}) "
                             f"needs more than {_MAX_IMPULSE} samples to decay")
    return n, None


def _node_sos(sos: np.ndarray, i: int, which: str) -> np.ndarray:
    """The cascade from the controller input to node ``which`` (out, s1, s2) of section ``i`` (module
    docstring): the sections before it, then the node's own numerator over A_i (the delay dropped)."""
    b0, b1, b2, _, a1, a2 = sos[i]
    if which == "out":
        own = sos[i]
    elif which == "s2":                                  # (b2 A − a2 B)/A
        own = np.array([b2 - a2 * b0, b2 * a1 - a2 * b1, 0.0, 1.0, a1, a2])
    else:                                                 # (b1 A − a1 B + z⁻¹ (b2 A − a2 B))/A
        own = np.array([b1 - a1 * b0, b1 * a1 - a1 * b1 + b2 - a2 * b0, b1 * a2 - a1 * b2 + b2 * a1 - a2 * b1,
                        1.0, a1, a2])
    return np.vstack([sos[:i], own[None, :]])


def _fraction_bits(bound: float, word: int, node: str, guard: int = 0) -> int:
    if not (math.isfinite(bound) and bound > 0):
        return word - 1                                   # a node that is always 0 (e.g. s2 of a first order)
    ibits = math.floor(math.log2(bound)) + 1 + guard
    frac = word - 1 - ibits
    if bound + 2.0 ** -(frac + 1) >= 2.0 ** ibits:        # its own rounding must fit too
        frac -= 1
    if frac < 0 and word - 1 - frac > 62:
        raise ParameterError("word_bits", word, f"a word whose integer part holds {node} (bound {bound:.6g})")
    return frac


def fixed_point(dc: DigitalController, word_bits: int, full_scale: float = 1.0,
                horizon_s: float | None = None, guard_bits: int = 1) -> FixedPointController:
    """``dc`` in ``word_bits``-bit fixed point for measurements |y| ≤ ``full_scale`` (module docstring);
    ``guard_bits`` more integer bits at every internal node (module docstring: the propagated rounding)."""
    guard = check_int("guard_bits", guard_bits, 0)
    if guard > 8:
        raise ParameterError("guard_bits", guard, "an integer in [0, 8]")
    w = int(word_bits) if isinstance(word_bits, (int, np.integer)) else word_bits
    if not isinstance(w, int) or not FIXED_WORD_BITS[0] <= w <= FIXED_WORD_BITS[1]:
        raise ParameterError("word_bits", word_bits, f"an integer in [{FIXED_WORD_BITS[0]}, {FIXED_WORD_BITS[1]}] "
                             "(fixed-point C: int32_t words, int64_t accumulators)")
    full_scale = check_positive("full_scale", full_scale)
    q = quantise(dc, w)
    if not q.stable:
        raise ParameterError("word_bits", w, "a word whose quantised poles stay inside the unit circle")
    sos = q.sos
    lost = np.all(sos[:, :3] == 0.0, axis=1) & np.any(dc.sos[:, :3] != 0.0, axis=1)
    if np.any(lost):
        i = int(np.argmax(lost))
        raise ParameterError("word_bits", w, f"a word that resolves section {i}'s numerator (its largest coefficient "
                             f"{float(np.max(np.abs(dc.sos[i, :3]))):.6g} rounds to 0: a longer word, or the "
                             "controller in other units)")
    if horizon_s is None and _radius(sos) >= 1.0 - 1e-9 > _radius(dc.sos):
        raise ParameterError("word_bits", w, "a longer word: quantised to it, a pole moves onto the unit circle "
                             f"(|z| = {_radius(sos):.12g}, from {_radius(dc.sos):.12g})")
    n, horizon = _impulse_length(sos, dc.fs, horizon_s)
    frac_in = _fraction_bits(full_scale, w, "the input")
    fo, f1, f2 = [], [], []
    for i in range(len(sos)):
        for which, acc in (("out", fo), ("s1", f1), ("s2", f2)):
            acc.append(_fraction_bits(full_scale * _l1(_node_sos(sos, i, which), n), w, f"section {i} {which}",
                                      guard))
    h = _impulse(sos, n)
    gain = float(np.sum(np.abs(h)))
    bound = 2.0 ** -(frac_in + 1) * gain
    sources = noise_sources(sos, frac_in, fo, f1, f2)
    variance = sources[0][0] * float(np.sum(h * h))
    for i in range(len(sos)):
        g = _impulse(sources[i + 1][1], n)
        bound += (2.0 ** -(fo[i] + 1) + 2.0 ** -(f1[i] + 1) + 2.0 ** -(f2[i] + 1)) * float(np.sum(np.abs(g)))
        variance += sources[i + 1][0] * float(np.sum(g * g))
    fp = FixedPointController(w, full_scale, q, frac_in, tuple(fo), tuple(f1), tuple(f2), float(bound),
                              dc.output_sign, horizon, full_scale * gain, math.sqrt(variance))
    _check_accumulators(fp)
    return fp


def noise_sources(sos: np.ndarray, frac_in: int, frac_out: tuple[int, ...] | list[int],
                  frac_s1: tuple[int, ...] | list[int], frac_s2: tuple[int, ...] | list[int]
                  ) -> list[tuple[float, np.ndarray]]:
    """The rounding noise of the fixed-point cascade as independent white sources at the command (module
    docstring): (variance [command units²] per sample, the sections from the source to the command) — the input
    sample's rounding (LSB²/12) through every section, then per section i its three roundings (output and both
    states, each LSB²/12 of its own format) through 1/A_i(z) and the sections after it. The states' extra delays
    change no spectrum, so a section's three sources share one path."""
    out = [(4.0 ** -frac_in / 12.0, np.asarray(sos, float))]
    for i in range(len(sos)):
        path = np.vstack([np.array([[1.0, 0.0, 0.0, *sos[i, 3:]]]), sos[i + 1:]])
        out.append(((4.0 ** -frac_out[i] + 4.0 ** -frac_s1[i] + 4.0 ** -frac_s2[i]) / 12.0, path))
    return out


def node_variances(fixed: FixedPointController) -> np.ndarray:
    """LSB²/12 of every rounding point, one per stored value, in the order of
    :func:`railtune.implementation.roundoff.section_cascade` (the input sample's format, then each section's
    output and states formats): the same model as :func:`noise_sources`, node by node."""
    fracs = [fixed.frac_in]
    for i in range(len(fixed.frac_out)):
        fracs += [fixed.frac_out[i], fixed.frac_s1[i], fixed.frac_s2[i]]
    return np.array([4.0 ** -f / 12.0 for f in fracs])


def _check_accumulators(fp: FixedPointController) -> None:
    """Every sum of the C code fits a signed 64-bit accumulator (terms bounded by their words, aligned)."""
    top = 2.0 ** (fp.word_bits - 1)
    for i in range(len(fp.sos)):
        fb, fa = fp.coefficients.frac_bits[i]
        fx = fp.frac_in if i == 0 else fp.frac_out[i - 1]
        acc = fp.accumulator_fracs(i)
        terms = ((acc[0], [(fb + fx, top * top), (fp.frac_s1[i], top)]),
                 (acc[1], [(fb + fx, top * top), (fa + fp.frac_out[i], top * top), (fp.frac_s2[i], top)]),
                 (acc[2], [(fb + fx, top * top), (fa + fp.frac_out[i], top * top)]))
        for target, parts in terms:
            worst = sum(mag * 2.0 ** (target - f) for f, mag in parts)
            if worst >= 2.0 ** _ACC_BITS or any(target - f > 62 for f, _ in parts):
                raise ParameterError("word_bits", fp.word_bits, f"a shorter word: section {i}'s sums would "
                                     "overflow the 64-bit accumulator")
