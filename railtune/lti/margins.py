"""Loop margins of a SISO open loop L(jω) with ordinary negative feedback.

Definitions (those that reproduce tilt-pid-2017 Table 6; ``shared/reference/tilt-design-plant.md``):

* gain margin: 1/|L(jω_pc)| at the phase crossover (L real and negative) whose margin is closest to
  0 dB — what MATLAB's ``margin`` reports; ``inf`` when the phase never crosses −180°;
* phase margin: the smallest 180° + ∠L(jω_gc) over all gain crossovers |L| = 1;
* bandwidth ω_B: the lowest frequency at which |S(jω)| = |1/(1 + L)| first rises to 1/√2
  (Skogestad & Postlethwaite §2.4.5), not the −3 dB point of T;
* sensitivity peak ‖S‖∞ (ω = 0 and ω → ∞ included).

Crossovers are bracketed on a dense logarithmic grid and refined with Brent's method on the exact
response, so they are accurate to ~1e-12 relative in frequency.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from railtune._scipy_lazy import brentq
from railtune.errors import ParameterError
from railtune.lti.peaks import sensitivity_peak_of

__all__ = ["Margins", "loop_margins", "bandwidth_from_sensitivity", "sensitivity_peak", "all_crossovers"]

Response = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Margins:
    """Gain/phase margins and crossover frequencies of a SISO loop (see module docstring)."""

    gain_margin: float          # absolute (inf if no phase crossover)
    phase_margin_deg: float     # deg (inf if no gain crossover)
    w_phase_crossover: float    # rad/s (nan if none)
    w_gain_crossover: float     # rad/s (nan if none)
    phase_crossovers: tuple[float, ...]
    gain_crossovers: tuple[float, ...]
    gain_margins: tuple[float, ...]
    phase_margins_deg: tuple[float, ...]

    @property
    def gain_margin_db(self) -> float:
        return float(20.0 * np.log10(self.gain_margin)) if np.isfinite(self.gain_margin) else float("inf")


def _grid(w: np.ndarray, positive: bool = True) -> np.ndarray:
    """The frequency grid as a float array, checked increasing (and restricted to ω > 0 if asked)."""
    w = np.asarray(w, float).ravel()
    if w.size < 2 or not np.all(np.isfinite(w)) or np.any(np.diff(w) <= 0) or w[0] < 0:
        raise ParameterError("w", f"grid of {w.size} points", "at least 2 strictly increasing finite frequencies >= 0")
    return w[w > 0] if positive else w


def _roots_of(fun: Callable[[float], float], w: np.ndarray, values: np.ndarray) -> list[float]:
    roots = []
    sign = np.sign(values)
    for k in np.nonzero(sign[:-1] * sign[1:] < 0)[0]:
        a, b = np.log(w[k]), np.log(w[k + 1])
        r = brentq(lambda lw: fun(np.exp(lw)), a, b, xtol=1e-14, rtol=1e-14, maxiter=200)
        roots.append(float(np.exp(r)))
    for k in np.nonzero(values == 0.0)[0]:
        roots.append(float(w[k]))
    return sorted(roots)


def all_crossovers(L: Response, w: np.ndarray) -> tuple[list[float], list[float]]:
    """(phase crossovers, gain crossovers) of L on the grid ``w`` [rad/s], refined."""
    w = _grid(w)
    Lw = L(w)

    def im_rel(x: float) -> float:
        v = L(np.array([x]))[0]
        return float(v.imag / max(abs(v), 1e-300))

    def log_mag(x: float) -> float:
        return float(np.log(abs(L(np.array([x]))[0])))

    cand = _roots_of(im_rel, w, Lw.imag / np.maximum(np.abs(Lw), 1e-300))
    phase = []
    for r in cand:
        v = L(np.array([r]))[0]
        # a sign change of Im L through a pole is not a crossing of the real axis
        if v.real < 0 and abs(v.imag) <= 1e-6 * abs(v) and np.isfinite(abs(v)):
            phase.append(r)
    with np.errstate(divide="ignore"):
        gain = _roots_of(log_mag, w, np.log(np.maximum(np.abs(Lw), 1e-300)))
    return phase, gain


def loop_margins(L: Response, w: np.ndarray) -> Margins:
    """Gain and phase margins of the loop response ``L`` (a vectorised function of ω) on grid ``w``."""
    phase, gain = all_crossovers(L, w)
    with np.errstate(divide="ignore"):
        gms = tuple(float(np.float64(1.0) / np.abs(L(np.array([x]))[0])) for x in phase)
    pms = tuple(float(np.degrees(np.angle(-L(np.array([x]))[0]))) for x in gain)
    if gms:
        k = int(np.argmin(np.abs(np.log(gms))))
        gm, wpc = gms[k], phase[k]
    else:
        gm, wpc = float("inf"), float("nan")
    if pms:
        k = int(np.argmin(pms))
        pm, wgc = pms[k], gain[k]
    else:
        pm, wgc = float("inf"), float("nan")
    return Margins(gm, pm, wpc, wgc, tuple(phase), tuple(gain), gms, pms)


def bandwidth_from_sensitivity(L: Response, w: np.ndarray, level: float = 1.0 / np.sqrt(2.0)) -> float:
    """ω_B [rad/s]: the lowest frequency where |S(jω)| = |1/(1+L)| first reaches ``level`` from below.

    Returns 0.0 when |S| is already at or above the level at the first grid frequency (the grid
    should start well below the crossover), ``inf`` if it never reaches it on the grid.
    """
    if not level > 0:
        raise ParameterError("level", level, "a number > 0")
    w = _grid(w, positive=False)
    with np.errstate(divide="ignore", invalid="ignore"):
        S = np.abs(1.0 / (1.0 + L(w)))
    above = np.nonzero(S >= level)[0]
    if above.size == 0:
        return float("inf")
    k = int(above[0])
    if k == 0:
        return 0.0

    def f(x: float) -> float:
        return float(np.abs(1.0 / (1.0 + L(np.array([x]))))[0] - level)

    if w[k - 1] <= 0.0:
        return float(brentq(f, w[k - 1], w[k], xtol=1e-14 * w[k], rtol=1e-14))
    return float(np.exp(brentq(lambda lw: f(np.exp(lw)), np.log(w[k - 1]), np.log(w[k]),
                               xtol=1e-14, rtol=1e-14)))


def sensitivity_peak(L: Response, w: np.ndarray) -> tuple[float, float]:
    """(‖S‖∞, frequency [rad/s]) with S = 1/(1+L): :func:`railtune.lti.peaks.sensitivity_peak_of` on the grid
    ``w`` (ω > 0), the limits ω → 0 and ω → ∞ included (frequency 0 or inf when a limit is the peak)."""
    return sensitivity_peak_of(L, _grid(w))
