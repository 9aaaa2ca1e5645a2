"""A multi-input multi-output controller as a matrix of digital filters, in floating and fixed point (issue 17).

A controller whose vehicle reads several measurements and drives several actuators through one gain — the side
view's modal skyhook, u = −G y with G mixing the body velocities above both bogies into both forces — has K(s) as
a transfer matrix. :func:`digital_matrix` discretises it entry by entry: each nonzero K_ij(s) is a SISO
:class:`~railtune.implementation.digital.DigitalController` (its own second-order sections, the vehicle's sign
included), and the command is

    u_i[k] = Σ_j (−K_ij y_j)[k],   the terms added in increasing j,

which is what the generated C (:mod:`railtune.implementation.ccode_mimo`) computes, in the same order. Every
discretisation method is exact entrywise: zero-order hold and Tustin of a transfer matrix are the matrices of the
entries' (both are linear in the input and act column by column), and matched pole-zero is defined per SISO
channel. A static gain is one section [g 0 0 1 0 0] per entry, exact at any rate; a static entry below
:data:`NEGLIGIBLE` of the largest is left out.

:func:`fixed_point_matrix` puts each entry in fixed point on its own
(:func:`railtune.implementation.fixedarith.fixed_point`, the same word and full scale); an output's error bound is
the sum of its entries' bounds and its rounding noise the root sum of squares (its entries read different
measurements, so their roundings are independent). The entries' commands are added in double precision after
each is converted (on an integer target: add them in a common format, one more rounding).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from railtune.errors import ParameterError
from railtune.implementation.digital import DigitalController, digital_controller
from railtune.implementation.fixedarith import FixedPointController, fixed_point
from railtune.lti.statespace import StateSpace
from railtune.models.base import controller_matrix

#: A static entry below this fraction of the largest is the rounding of a modal mixing (e.g. modal skyhook with
#: c_θ = c_z l_c², local skyhook exactly: its cross gains come out ~1e-17 of the direct ones) and is left out.
NEGLIGIBLE = 1e-14

__all__ = ["NEGLIGIBLE", "DigitalMatrix", "FixedPointMatrix", "digital_matrix", "fixed_point_matrix", "is_multichannel",
           "per_channel_matrix"]


@dataclass(frozen=True, eq=False)
class DigitalMatrix:
    """K(z) as a matrix of SISO digital controllers: ``entries`` (output index, input index, controller), the
    zero entries left out; ``inputs`` the measurements' names, ``outputs`` the actuators'."""

    entries: tuple[tuple[int, int, DigitalController], ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    fs: float
    method: str
    prewarp_hz: float | None
    provenance: Mapping[str, Any] = field(default_factory=dict)

    @property
    def shape(self) -> tuple[int, int]:
        return len(self.outputs), len(self.inputs)

    def gain_matrix(self) -> np.ndarray:
        """K(z = 1) (outputs × inputs) in the positive convention (u = −K y): the static gain of every entry."""
        G = np.zeros(self.shape)
        for i, j, dc in self.entries:
            G[i, j] = float(np.real(dc.freqresp(np.zeros(1))[0]))
        return G

    def step_output(self, y: np.ndarray) -> np.ndarray:
        """The commands (samples × outputs) for the measurements ``y`` (samples × inputs) from rest — the C code's
        output, each output's terms added in increasing input index."""
        return _summed(self, y, [dc.step_output for _, _, dc in self.entries])


@dataclass(frozen=True, eq=False)
class FixedPointMatrix:
    """The entries of a :class:`DigitalMatrix` each in fixed point (module docstring)."""

    matrix: DigitalMatrix
    entries: tuple[FixedPointController, ...]     # in the order of matrix.entries

    @property
    def word_bits(self) -> int:
        return self.entries[0].word_bits

    @property
    def full_scale(self) -> float:
        return self.entries[0].full_scale

    def _per_output(self, values: list[float], combine: Any) -> np.ndarray:
        out = np.zeros(len(self.matrix.outputs))
        for (i, _, _), v in zip(self.matrix.entries, values):
            out[i] = combine(out[i], v)
        return out

    @property
    def error_bound(self) -> np.ndarray:
        """|u_fixed − u| per output: the sum of its entries' bounds."""
        return self._per_output([fp.error_bound for fp in self.entries], lambda a, b: a + b)

    @property
    def noise_rms(self) -> np.ndarray:
        """The rounding noise's r.m.s. per output (its entries' roundings independent)."""
        return self._per_output([fp.noise_rms for fp in self.entries], math.hypot)

    @property
    def output_range(self) -> np.ndarray:
        """The worst-case command per output: the sum of its entries' ranges."""
        return self._per_output([fp.output_range for fp in self.entries], lambda a, b: a + b)

    def step_output(self, y: np.ndarray) -> np.ndarray:
        """The commands of the fixed-point entries, added as the C code adds them (bit for bit)."""
        return _summed(self.matrix, y, [fp.step_output for fp in self.entries])


def _summed(dm: DigitalMatrix, y: np.ndarray, steps: list[Any]) -> np.ndarray:
    y = np.asarray(y, float)
    if y.ndim != 2 or y.shape[1] != len(dm.inputs):
        raise ParameterError("y", f"array of shape {y.shape}", f"(samples, {len(dm.inputs)}): one column per "
                             "measurement " + ", ".join(dm.inputs))
    u = np.zeros((y.shape[0], len(dm.outputs)))
    if not y.shape[0]:
        return u
    for (i, j, _), step in zip(dm.entries, steps):       # entries are ordered by output, then input
        u[:, i] += step(y[:, j])
    return u


def is_multichannel(controller: Any) -> bool:
    """Whether ``controller`` is a transfer matrix (``mimo_state_space()``) rather than a SISO K(s)."""
    return controller_matrix(controller) is not None


def digital_matrix(controller: Any, fs: float, method: str = "tustin", prewarp_hz: float | None = None,
                   match_hz: float | None = None, provenance: Mapping[str, Any] | None = None) -> DigitalMatrix:
    """The transfer matrix of ``controller`` (``mimo_state_space()``: u = −K y) discretised entry by entry at
    ``fs`` [Hz] by ``method`` (module docstring); each entry's rate check and warning as
    :func:`~railtune.implementation.digital.digital_controller`'s."""
    K = controller_matrix(controller)
    if K is None:
        raise ParameterError("controller", type(controller).__name__, "a multi-channel controller "
                             "(mimo_state_space(): a transfer matrix, e.g. modal skyhook)")
    floor = NEGLIGIBLE * max(float(np.max(np.abs(K.D), initial=0.0)), 1e-300)
    entries = []
    for i in range(K.noutputs):
        for j in range(K.ninputs):
            sub = StateSpace(K.A, K.B[:, j:j + 1], K.C[i:i + 1], K.D[i:i + 1, j:j + 1])
            if not (abs(sub.D[0, 0]) > floor or (np.any(sub.B) and np.any(sub.C))):
                continue                                 # K_ij ≡ 0 (to the mixing's rounding): no code, no term
            dc = digital_controller(sub, fs, method, prewarp_hz, match_hz, legacy="K")
            if dc.continuous[2] == 0.0:                  # input j does not reach output i (a minimal K_ij = 0)
                continue
            entries.append((i, j, dc))
    if not entries:
        raise ParameterError("controller", controller, "a controller with a nonzero gain (every entry of its "
                             "transfer matrix is 0)")
    first = entries[0][2]
    return DigitalMatrix(tuple(entries), tuple(K.inputs), tuple(K.outputs), first.fs, first.method,
                         first.prewarp_hz, dict(provenance or {}))


def per_channel_matrix(dc: DigitalController, inputs: tuple[str, ...], outputs: tuple[str, ...]) -> DigitalMatrix:
    """One SISO ``dc`` on each channel, u_i = −K y_i (a diagonal matrix: the side view's local controller at both
    bogies as one two-channel controller)."""
    if len(inputs) != len(outputs):
        raise ParameterError("inputs", list(inputs), f"one measurement per command ({len(outputs)})")
    return DigitalMatrix(tuple((i, i, dc) for i in range(len(inputs))), tuple(inputs), tuple(outputs), dc.fs,
                         dc.method, dc.prewarp_hz, dict(dc.provenance))


def fixed_point_matrix(dm: DigitalMatrix, word_bits: int, full_scale: float = 1.0,
                       horizon_s: float | None = None) -> FixedPointMatrix:
    """Every entry of ``dm`` in ``word_bits``-bit fixed point for measurements |y_j| ≤ ``full_scale``
    (:func:`~railtune.implementation.fixedarith.fixed_point`, its checks and errors)."""
    fixed = []
    for i, j, dc in dm.entries:
        try:
            fixed.append(fixed_point(dc, word_bits, full_scale, horizon_s))
        except ParameterError as exc:                    # say which entry could not be realised
            raise ParameterError(exc.name, exc.value, exc.valid, f"entry ({i}, {j}): {dm.outputs[i]} from "
                                 f"{dm.inputs[j]}, K = {dc.continuous[2]:.6g}") from None
    return FixedPointMatrix(dm, tuple(fixed))
