"""Loop margins of a SISO open loop L(jω) with ordinary negative feedback.

Definitions (``docs/conventions.md``, "Loops and margins"; they reproduce tilt-pid-2017 Table 6 and agree
with MATLAB ``margin`` / python-control ``stability_margins`` on their published test vectors):

* gain margin: 1/|L(jω_pc)| at the phase crossover (L real and negative) whose margin is closest to
  0 dB, over every crossover ω > 0 and the limits ω = 0 (L(0) real negative and finite: an open-loop
  unstable 2/(s − 1) has GM 0.5 there) and ω → ∞ (a biproper loop with L(∞) < 0); ``inf`` when the phase
  never crosses −180°;
* phase margin: 180° + ∠L(jω_gc) wrapped to (−180°, 180°], at the gain crossover |L| = 1 whose margin is
  smallest in magnitude (the one nearest instability);
* a loop that is real (and negative) over a whole band of frequencies — e.g. 1/s², on the negative real
  axis at every ω — has no isolated phase crossovers: each such band counts as one crossover, at the
  band's point nearest 0 dB (``Margins.degenerate`` says so);
* bandwidth ω_B: the lowest frequency at which |S(jω)| = |1/(1 + L)| first rises to 1/√2
  (Skogestad & Postlethwaite §2.4.5), not the −3 dB point of T;
* sensitivity peak ‖S‖∞ (ω = 0 and ω → ∞ included);
* disk margins (Seiler, Packard & Gahinet 2020, "An introduction to disk margins", IEEE CSM 40(5)):
  α = 1/‖S + (σ − 1)/2‖∞ for skew σ, with the disk's gain and phase margins.

Crossovers are bracketed on a dense logarithmic grid and refined with Brent's method on the exact
response, so they are accurate to ~1e-12 relative in frequency.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from railtune.errors import ParameterError
from railtune.lti.peaks import LIMIT_DECADES, grid_peak, sensitivity_peak_of
from railtune.lti.scalar_search import brentq

__all__ = ["Margins", "DiskMargins", "loop_margins", "disk_margins", "multiloop_disk_margin", "two_block_mu",
           "bandwidth_from_sensitivity",
           "sensitivity_peak", "all_crossovers"]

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
    #: some phase "crossover" is a band on which L stays real and negative (e.g. L = 1/s²)
    degenerate: bool = False

    @property
    def gain_margin_db(self) -> float:
        return float(20.0 * np.log10(self.gain_margin)) if np.isfinite(self.gain_margin) else float("inf")


def _grid(w: np.ndarray, positive: bool = True) -> np.ndarray:
    """The frequency grid as a float array, checked increasing (and restricted to ω > 0 if asked); an error
    says what is wrong with it (too short, which value is not finite, negative or out of order)."""
    w = np.asarray(w, float).ravel()
    valid = "at least 2 strictly increasing finite frequencies >= 0 rad/s"
    if w.size < 2:
        raise ParameterError("w", f"grid of {w.size} point{'s' if w.size != 1 else ''}", valid)
    bad = np.flatnonzero(~np.isfinite(w))
    if bad.size:
        raise ParameterError("w", f"{w[bad[0]]} at index {bad[0]}", valid)
    if w[0] < 0:
        raise ParameterError("w", f"{w[0]:g} at index 0", valid)
    down = np.flatnonzero(np.diff(w) <= 0)
    if down.size:
        k = int(down[0])
        raise ParameterError("w", f"{w[k]:g} then {w[k + 1]:g} at index {k + 1}", valid)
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


#: |Im L| / |L| below which L counts as real on a band of the grid (a loop real at every frequency)
REAL_AXIS_TOL = 1e-9


def _real_negative_bands(Lw: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [i, j] (≥ 3 grid points) on which L stays on the negative real axis (within rounding)."""
    on_axis = (np.abs(Lw.imag) <= REAL_AXIS_TOL * np.abs(Lw)) & (Lw.real < 0) & np.isfinite(Lw)
    bands, i = [], 0
    while i < on_axis.size:
        if on_axis[i]:
            j = i
            while j + 1 < on_axis.size and on_axis[j + 1]:
                j += 1
            if j - i >= 2:
                bands.append((i, j))
            i = j + 1
        else:
            i += 1
    return bands


def _crossovers(L: Response, w: np.ndarray) -> tuple[list[float], list[float], list[tuple[int, int]]]:
    """(isolated phase crossovers, gain crossovers, real-axis bands) of L on the grid ``w`` (ω > 0)."""
    Lw = L(w)

    def im_rel(x: float) -> float:
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            v = complex(L(np.array([x]))[0])
        # at a pole on the axis (the search for a sign change of Im L through it can land on it): a root the
        # finiteness check below discards, never a NaN that stops the search
        return float(v.imag / max(abs(v), 1e-300)) if np.isfinite(v) else 0.0

    def log_mag(x: float) -> float:
        return float(np.log(abs(L(np.array([x]))[0])))

    bands = _real_negative_bands(Lw)
    rel_im = Lw.imag / np.maximum(np.abs(Lw), 1e-300)
    for i, j in bands:                 # rounding-noise sign changes inside a band are not crossings
        rel_im[i:j + 1] = 0.0
    cand = _roots_of(im_rel, w, rel_im)
    phase = []
    for r in cand:
        if any(w[i] <= r <= w[j] for i, j in bands):
            continue
        v = L(np.array([r]))[0]
        # a sign change of Im L through a pole is not a crossing of the real axis
        if v.real < 0 and abs(v.imag) <= 1e-6 * abs(v) and np.isfinite(abs(v)):
            phase.append(r)
    with np.errstate(divide="ignore"):
        gain = _roots_of(log_mag, w, np.log(np.maximum(np.abs(Lw), 1e-300)))
    return phase, gain, bands


def all_crossovers(L: Response, w: np.ndarray) -> tuple[list[float], list[float]]:
    """(phase crossovers, gain crossovers) of L on the grid ``w`` [rad/s] (ω > 0), refined. A band on which
    L stays real and negative contributes its frequency nearest 0 dB (module docstring)."""
    w = _grid(w)
    phase, gain, bands = _crossovers(L, w)
    for i, j in bands:
        phase.append(_band_point(L, w, i, j))
    return sorted(phase), gain


def _band_point(L: Response, w: np.ndarray, i: int, j: int) -> float:
    """The frequency of the band w[i..j] where |L| is nearest 1 (a gain crossover inside it, else an end)."""
    mags = np.abs(L(w[i:j + 1]))
    return float(w[i + int(np.argmin(np.abs(np.log(mags))))])


def _limit(L: Response, w: float) -> complex | None:
    """L at ω = ``w`` when finite (``None`` at a pole: a callable may return inf or raise there)."""
    try:
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            v = complex(L(np.array([w]))[0])
    except (ZeroDivisionError, np.linalg.LinAlgError, FloatingPointError):
        return None
    return v if np.isfinite(v) else None


def loop_margins(L: Response, w: np.ndarray) -> Margins:
    """Gain and phase margins of the loop response ``L`` (a vectorised function of ω) on grid ``w``
    (definitions: module docstring)."""
    w = _grid(w)
    phase, gain, bands = _crossovers(L, w)
    phase = phase + [_band_point(L, w, i, j) for i, j in bands]
    with np.errstate(divide="ignore"):
        gms = [float(np.float64(1.0) / np.abs(L(np.array([x]))[0])) for x in phase]
    # the limits: L(0) real negative and finite (a type-0 loop; open-loop unstable ones included), and
    # L(∞) real negative for a biproper loop (strictly proper loops tend to 0: no crossing)
    for where, at in ((0.0, 0.0), (float("inf"), w[-1] * 10.0 ** LIMIT_DECADES)):
        v = _limit(L, at)
        if v is not None and v.real < 0 and abs(v.imag) <= 1e-6 * abs(v) and abs(v) > 1e-9:
            phase.append(where)
            gms.append(float(1.0 / abs(v)))
    order = np.argsort(phase, kind="stable")
    phase = [phase[k] for k in order]
    gms = [gms[k] for k in order]
    pms = tuple(float(np.degrees(np.angle(-L(np.array([x]))[0]))) for x in gain)
    if gms:
        k = int(np.argmin(np.abs(np.log(gms))))
        gm, wpc = gms[k], phase[k]
    else:
        gm, wpc = float("inf"), float("nan")
    if pms:
        k = int(np.argmin(np.abs(pms)))
        pm, wgc = pms[k], gain[k]
    else:
        pm, wgc = float("inf"), float("nan")
    return Margins(gm, pm, wpc, wgc, tuple(phase), tuple(gain), tuple(gms), pms, bool(bands))


@dataclass(frozen=True)
class DiskMargins:
    """Disk margin α and the gain (dB, symmetric: the smaller of the two directions) and phase (deg)
    variations it guarantees, at skew σ; ``omega``: where the worst-case disk is [rad/s] (0 or inf: a limit)."""

    alpha: float
    gain_margin_db: float
    phase_margin_deg: float
    omega: float
    skew: float


def disk_margins(L: Response, w: np.ndarray, skew: float = 0.0) -> DiskMargins:
    """Disk margins of the loop ``L`` (module docstring): α = 1/‖S + (σ − 1)/2‖∞, the sup found by
    :func:`railtune.lti.peaks.sensitivity_peak_of` on the grid ``w`` (ω → 0, ∞ included as L
    ``LIMIT_DECADES`` beyond its ends); the disk's real-axis intercepts γ_min, γ_max give the gain margin,
    its phase margin is arccos((1 + γ_min γ_max)/(γ_min + γ_max)) (90° when γ_max is unbounded)."""
    if not np.isfinite(skew):
        raise ParameterError("skew", skew, "a finite real number (0: balanced disk)")
    peak, w_peak = sensitivity_peak_of(L, _grid(w), shift=0.5 * (float(skew) - 1.0))
    alpha = 1.0 / peak if peak > 0 else float("inf")
    with np.errstate(divide="ignore", invalid="ignore"):
        g_min = (1.0 - 0.5 * alpha * (1.0 - skew)) / (1.0 + 0.5 * alpha * (1.0 + skew))
        den = 1.0 - 0.5 * alpha * (1.0 + skew)
        g_max = (1.0 + 0.5 * alpha * (1.0 - skew)) / den if den > 0 else float("inf")
        gm = float(20.0 * np.log10(min(1.0 / g_min if g_min > 0 else float("inf"), g_max)))
        if not np.isfinite(g_max):
            pm = 90.0
        else:
            c = (1.0 + g_min * g_max) / (g_min + g_max)
            pm = float(np.degrees(np.arccos(c))) if abs(c) < 1.0 else float("inf")
    return DiskMargins(float(alpha), gm, pm, float(w_peak), float(skew))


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


def two_block_mu(M: np.ndarray) -> np.ndarray:
    """μ of 2 × 2 matrices M (…, 2, 2) for two independent complex scalar perturbations: inf over positive diagonal
    D of σ̄(D M D⁻¹), exact for two blocks (Doyle 1982). det(D M D⁻¹) = det M, so σ̄² = (F + √(F² − 4|det M|²))/2
    is smallest where F = ‖D M D⁻¹‖_F² is: F* = |m₁₁|² + |m₂₂|² + 2|m₁₂ m₂₁| (d² = |m₂₁|/|m₁₂|) — in closed form."""
    M = np.asarray(M, complex)
    F = np.abs(M[..., 0, 0]) ** 2 + np.abs(M[..., 1, 1]) ** 2 + 2.0 * np.abs(M[..., 0, 1] * M[..., 1, 0])
    det = np.abs(M[..., 0, 0] * M[..., 1, 1] - M[..., 0, 1] * M[..., 1, 0])
    return np.sqrt(0.5 * (F + np.sqrt(np.maximum(F * F - 4.0 * det * det, 0.0))))


def multiloop_disk_margin(L: Callable[[np.ndarray], np.ndarray], w: np.ndarray) -> tuple[float, float]:
    """(α, ω [rad/s]): the balanced multiloop disk margin of a two-loop system, every loop broken at once at its
    actuator — ``L(ω)`` the (n_ω, 2, 2) loop response there (u = −L v): α = 1/sup_ω μ(S(jω) − I/2), S = (I + L)⁻¹,
    with independent complex perturbations in the two loops (Seiler, Packard & Gahinet 2020, "An introduction to
    disk margins", §"Multiple-input, multiple-output systems"; :func:`two_block_mu`). The grid (ω → 0, ∞ included
    as L ``LIMIT_DECADES`` beyond its ends) is refined around its worst point; α ≤ each loop-at-a-time α."""
    w = _grid(w)
    eye = np.eye(2)

    def mu(x: np.ndarray) -> np.ndarray:
        Lx = np.asarray(L(np.asarray(x, float)), complex)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            return two_block_mu(np.linalg.inv(eye + Lx) - 0.5 * eye)

    ends = mu(np.array([w[0] * 10.0 ** -LIMIT_DECADES, w[-1] * 10.0 ** LIMIT_DECADES]))
    peak, w_peak = grid_peak(mu(w), w, lambda x: float(mu(np.array([x]))[0]), dc=float(ends[0]), hf=float(ends[1]))
    return (1.0 / peak if peak > 0 else float("inf")), float(w_peak)
