"""A designed controller as a digital filter at a sample rate: second-order sections, simulation, response.

:func:`digital_controller` takes any controller railtune assesses (a family's controller, a StateSpace, a
python-control or SciPy system; fractional families through their rational approximant) and discretises its
K(s) (:func:`railtune.lti.c2d.c2d_zpk`). The sign convention: the vehicle applies u = −K y
(:mod:`railtune.models.base`), so :meth:`DigitalController.step_output` — what the C code computes — is the
actuator command u for the measurement y, sign included.

A sample rate below twice the fastest controller pole (|p|/2π) is allowed with a :class:`SampleRateWarning`
(the discrete controller then differs from the design well inside the band of interest); f_s ≤ 0 is an error.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from railtune._scipy_lazy import sosfilt
from railtune.errors import check_positive
from railtune.lti.c2d import C2D_METHODS, c2d_zpk, max_pole_hz, sos_response, zpk_sos
from railtune.lti.minimal import minimal_zpk
from railtune.models.base import controller_realisation

__all__ = ["DigitalController", "digital_controller", "SampleRateWarning", "C2D_METHODS"]


class SampleRateWarning(UserWarning):
    """f_s is below twice the fastest pole of the controller."""


@dataclass(frozen=True, eq=False)
class DigitalController:
    """K(z) as second-order sections ``sos`` (rows [b0 b1 b2 1 a1 a2]) at ``fs`` [Hz]; ``continuous`` is K(s)
    as (zeros, poles, gain) [rad/s]; ``output_sign`` −1: the command is u = −K y."""

    sos: np.ndarray
    fs: float
    method: str
    prewarp_hz: float | None
    continuous: tuple[np.ndarray, np.ndarray, float]
    output_sign: float = -1.0
    provenance: Mapping[str, Any] = field(default_factory=dict)
    #: K(z) as (zeros, poles, gain), before the sections
    discrete: tuple[np.ndarray, np.ndarray, float] | None = None

    @property
    def n_sections(self) -> int:
        return int(self.sos.shape[0])

    def poles(self) -> np.ndarray:
        """Poles of K(z) (roots of every section's denominator)."""
        return np.concatenate([np.roots(r[3:]) for r in self.sos]) if self.sos.size else np.zeros(0, complex)

    def is_stable(self) -> bool:
        """Every pole strictly inside the unit circle, or an integrator's at z = 1 (|z| ≤ 1 + 1e-12)."""
        return bool(np.all(np.abs(self.poles()) <= 1.0 + 1e-12))

    def freqresp(self, w: np.ndarray) -> np.ndarray:
        """K(e^{jωT}) at ``w`` [rad/s] (positive convention, as K(s))."""
        return sos_response(self.sos, w, self.fs)

    def step_output(self, y: np.ndarray) -> np.ndarray:
        """The command sequence u_k = −(K y)_k for the measurement samples ``y`` from rest — the C code's output."""
        y = np.asarray(y, float).ravel()
        return self.output_sign * np.asarray(sosfilt(self.sos, y), float)


def digital_controller(controller: Any, fs: float, method: str = "tustin", prewarp_hz: float | None = None,
                       match_hz: float | None = None, legacy: str = "K",
                       provenance: Mapping[str, Any] | None = None) -> DigitalController:
    """``controller`` discretised at ``fs`` [Hz] by ``method`` (``"tustin"``, ``"zoh"``, ``"matched"``);
    ``legacy``: the sign convention of a bare StateSpace (:func:`railtune.models.base.controller_realisation`)."""
    fs = check_positive("fs", fs, "Hz")
    K = controller_realisation(controller, legacy)
    z, p, k = minimal_zpk(K)
    fastest = max_pole_hz(p)
    if fs < 2.0 * fastest:
        warnings.warn(SampleRateWarning(f"fs={fs:g} Hz is below twice the fastest controller pole ({fastest:.4g} Hz):"
                                        " the digital controller departs from the design"), stacklevel=2)
    zd, pd, kd = c2d_zpk(z, p, k, fs, method, prewarp_hz, match_hz)
    sos = zpk_sos(zd, pd, kd)
    return DigitalController(sos, fs, method, prewarp_hz, (z, p, k), provenance=dict(provenance or {}),
                             discrete=(zd, pd, kd))
