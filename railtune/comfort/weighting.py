"""Frequency weighting filters for ride comfort, as :class:`~railtune.lti.StateSpace` blocks.

Every filter has input ``"a"`` (acceleration [m/s²]) and output ``"a_w"`` (weighted acceleration [m/s²])
and is built from zeros, poles and gain (:meth:`StateSpace.from_zpk`, a cascade of ≤ 2nd-order sections),
never from expanded high-order polynomials.

Sperling (tilt-pid-2017 §2.2 weights the passenger lateral acceleration with "the Sperling index TF",
citing Orvnäs 2011). Magnitude, f in Hz (sourced from comfpy ``comfpy/filters.py`` and
janiex/SimulinkMatlab ``Matlab/sperling.m``, see ``shared/reference/comfort-and-track.md``)::

    B_z(f) = 0.588 sqrt[(1.911 f² + (0.25 f²)²) / ((1 − 0.277 f²)² + (1.563 f − 0.0368 f³)²)],
    B_y(f) = 1.25 B_z(f)    (lateral).

It is exactly the magnitude of the rational function (with p = s/2π)
0.588 (√1.911 p + 0.25 p²)/(1 + 1.563 p + 0.277 p² + 0.0368 p³), i.e.
B_z(s) = (25.099 s² + 872.01 s)/(s³ + 47.295 s² + 1676.76 s + 6740.49), built here from the formula's
constants (not the rounded coefficients).

EN 12299:2009 (also ISO 2631-1/-4) weightings, H = H_h H_l H_t H_s with ω_i = 2π f_i (sourced from comfpy
and PyRidy, same reference file)::

    band-limit high pass  H_h = s²/(s² + ω1 s/Q1 + ω1²),      Q1 = 1/√2
    band-limit low pass   H_l = ω2²/(s² + ω2 s/Q1 + ω2²)
    a–v transition        H_t = (1 + s/ω3)/(1 + s/(Q4 ω4) + s²/ω4²)
    upward step           H_s = K (1 + s/(Q5 ω5) + s²/ω5²)/(1 + s/(Q6 ω6) + s²/ω6²)

* W_d (horizontal): f1 0.4, f2 100, f3 = f4 = 2 Hz, Q4 0.63, no upward step;
* W_b (vertical): f1 0.4, f2 100, f3 = f4 = 16 Hz, Q4 0.63, f5 2.5, Q5 0.8, f6 4, Q6 0.8, K 0.4 — medium
  confidence in the step constants (BS 6841's W_b uses 0.55/0.9/0.95 instead);
* W_p (the P_CT pre-filter): W_d without the 0.4 Hz high pass — medium-low confidence.
"""

from __future__ import annotations

import numpy as np

from railtune.errors import check_choice
from railtune.lti import StateSpace
from railtune.lti.discretise import discretise_sections, section_polynomials

__all__ = ["sperling_bz", "sperling_by", "sperling_magnitude", "en12299_weighting", "en12299_magnitude",
           "en12299_sections", "EN12299_PARAMETERS", "WEIGHTINGS", "weighting_filter", "weighting_sections",
           "weighting_sos"]

# Sperling constants (comfort-and-track.md): 0.588 sqrt[(a f² + (b f²)²)/((1 − c2 f²)² + (c1 f − c3 f³)²)]
_SP_K, _SP_A, _SP_B = 0.588, 1.911, 0.25
_SP_C1, _SP_C2, _SP_C3 = 1.563, 0.277, 0.0368
#: Lateral / vertical Sperling factor (B_y = 1.25 B_z).
SPERLING_LATERAL_FACTOR = 1.25


def sperling_magnitude(f_hz: np.ndarray, direction: str = "lateral") -> np.ndarray:
    """|B(f)| of the Sperling weighting (module docstring), ``direction`` ``"vertical"`` (B_z) or
    ``"lateral"`` (B_y = 1.25 B_z)."""
    direction = check_choice("direction", direction, ("vertical", "lateral"))
    f = np.asarray(f_hz, float)
    num = _SP_A * f ** 2 + (_SP_B * f ** 2) ** 2
    den = (1.0 - _SP_C2 * f ** 2) ** 2 + (_SP_C1 * f - _SP_C3 * f ** 3) ** 2
    k = _SP_K * (SPERLING_LATERAL_FACTOR if direction == "lateral" else 1.0)
    return k * np.sqrt(num / den)


def _sperling_zpk(k: float) -> tuple[np.ndarray, np.ndarray, float]:
    w = 2.0 * np.pi
    # numerator  k (√a s/w + b s²/w²),  denominator 1 + c1 s/w + c2 s²/w² + c3 s³/w³  (descending powers)
    num = np.array([_SP_B / w ** 2, np.sqrt(_SP_A) / w, 0.0])
    den = np.array([_SP_C3 / w ** 3, _SP_C2 / w ** 2, _SP_C1 / w, 1.0])
    return np.roots(num[np.flatnonzero(num)[0]:]), np.roots(den), k * num[0] / den[0]


def _sperling(k: float) -> StateSpace:
    zeros, poles, gain = _sperling_zpk(k)
    return StateSpace.from_zpk(zeros, poles, gain, input="a", output="a_w")


def sperling_bz() -> StateSpace:
    """Sperling vertical weighting B_z(s) = (25.099 s² + 872.01 s)/(s³ + 47.295 s² + 1676.76 s + 6740.49)."""
    return _sperling(_SP_K)


def sperling_by() -> StateSpace:
    """Sperling lateral weighting B_y(s) = 1.25 B_z(s)."""
    return _sperling(_SP_K * SPERLING_LATERAL_FACTOR)


EN12299_PARAMETERS: dict[str, dict[str, float | None]] = {
    "wd": {"f1": 0.4, "f2": 100.0, "f3": 2.0, "f4": 2.0, "Q4": 0.63, "f5": None, "Q5": None, "f6": None,
           "Q6": None, "K": 1.0},
    "wb": {"f1": 0.4, "f2": 100.0, "f3": 16.0, "f4": 16.0, "Q4": 0.63, "f5": 2.5, "Q5": 0.8, "f6": 4.0,
           "Q6": 0.8, "K": 0.4},
    "wp": {"f1": None, "f2": 100.0, "f3": 2.0, "f4": 2.0, "Q4": 0.63, "f5": None, "Q5": None, "f6": None,
           "Q6": None, "K": 1.0},
    "wc": {"f1": 0.4, "f2": 100.0, "f3": 8.0, "f4": 8.0, "Q4": 0.63, "f5": None, "Q5": None, "f6": None,
           "Q6": None, "K": 1.0},
    "wb_iso": {"f1": 0.4, "f2": 100.0, "f3": 16.0, "f4": 16.0, "Q4": 0.55, "f5": 2.5, "Q5": 0.90, "f6": 4.0,
               "Q6": 0.95, "K": 0.4},
    "wk": {"f1": 0.4, "f2": 100.0, "f3": 12.5, "f4": 12.5, "Q4": 0.63, "f5": 2.37, "Q5": 0.91, "f6": 3.35,
           "Q6": 0.91, "K": (2.37 / 3.35) ** 2},
}
"""Weighting constants [Hz] (``None``: the factor is absent; W_p has no 0.4 Hz high pass).

``wb`` is the W_b of the EN-labelled codes (comfpy, PyRidy, MoniRail: Q 0.63/0.8/0.8), the default for EN 12299;
``wb_iso`` is ISO 2631-4 / ISO 8041-1's W_b (Q 0.55/0.90/0.95), which matches the 37 rows of ISO 8041-1 Annex B
Table B.1 — which set EN 12299:2009 prints is unconfirmed (``shared/reference/en12299.md`` §1), so the variant
is an option. ``wc`` (seat back, x) and ``wk`` (ISO 2631-1 vertical, not used by EN 12299; K = (f5/f6)² =
0.50050 is ISO's unit gain in this K(1 + s/(Q5ω5) + s²/ω5²)/(…) form — the rounded 0.5005 misses Table B.8 at
2 Hz) match ISO 8041-1 Annex B Tables B.2 and B.8."""

_Q1 = 1.0 / np.sqrt(2.0)


def en12299_magnitude(f_hz: np.ndarray, name: str) -> np.ndarray:
    """|H(j2πf)| of the weighting ``name`` (a key of :data:`EN12299_PARAMETERS`) from the factor formulas.

    |H_h| = f²/√((f1² − f²)² + (f f1/Q1)²), |H_l| = f2²/√((f2² − f²)² + (f f2/Q1)²),
    |H_t| = √(1 + (f/f3)²)/√((1 − (f/f4)²)² + (f/(Q4 f4))²),
    |H_s| = K √((1 − (f/f5)²)² + (f/(Q5 f5))²)/√((1 − (f/f6)²)² + (f/(Q6 f6))²).
    """
    p = EN12299_PARAMETERS[check_choice("name", name, tuple(EN12299_PARAMETERS))]
    f = np.asarray(f_hz, float)
    mag = np.ones_like(f)
    if p["f1"] is not None:
        f1 = p["f1"]
        mag = mag * f ** 2 / np.sqrt((f1 ** 2 - f ** 2) ** 2 + (f * f1 / _Q1) ** 2)
    f2 = p["f2"]
    mag = mag * f2 ** 2 / np.sqrt((f2 ** 2 - f ** 2) ** 2 + (f * f2 / _Q1) ** 2)
    f3, f4, q4 = p["f3"], p["f4"], p["Q4"]
    mag = mag * np.sqrt(1.0 + (f / f3) ** 2) / np.sqrt((1.0 - (f / f4) ** 2) ** 2 + (f / (q4 * f4)) ** 2)
    if p["f5"] is not None:
        f5, q5, f6, q6 = p["f5"], p["Q5"], p["f6"], p["Q6"]
        mag = mag * np.sqrt((1.0 - (f / f5) ** 2) ** 2 + (f / (q5 * f5)) ** 2) \
            / np.sqrt((1.0 - (f / f6) ** 2) ** 2 + (f / (q6 * f6)) ** 2)
    return p["K"] * mag


def _quad_roots(w: float, q: float) -> list[complex]:
    return list(np.roots([1.0, w / q, w * w]).astype(complex))


def en12299_sections(name: str) -> list[tuple[list[complex], list[complex], float]]:
    """The factors H_h, H_l, H_t, H_s of the weighting ``name`` as (zeros, poles, gain) sections [rad/s]."""
    p = EN12299_PARAMETERS[check_choice("name", name, tuple(EN12299_PARAMETERS))]
    w = {k: (2.0 * np.pi * v if (k.startswith("f") and v is not None) else v) for k, v in p.items()}
    sections: list[tuple[list[complex], list[complex], float]] = []
    if w["f1"] is not None:                                  # s²/(s² + ω1 s/Q1 + ω1²)
        sections.append(([0.0, 0.0], _quad_roots(w["f1"], _Q1), 1.0))
    sections.append(([], _quad_roots(w["f2"], _Q1), w["f2"] ** 2))           # ω2²/(…)
    # (1 + s/ω3)/(1 + s/(Q4ω4) + s²/ω4²)
    sections.append(([-w["f3"]], _quad_roots(w["f4"], w["Q4"]), w["f4"] ** 2 / w["f3"]))
    if w["f5"] is not None:                                  # K (1 + s/(Q5ω5) + s²/ω5²)/(…ω6…)
        sections.append((_quad_roots(w["f5"], w["Q5"]), _quad_roots(w["f6"], w["Q6"]),
                         w["K"] * w["f6"] ** 2 / w["f5"] ** 2))
    elif w["K"] != 1.0:
        z, pl, g = sections[-1]
        sections[-1] = (z, pl, g * w["K"])
    return sections


def en12299_weighting(name: str) -> StateSpace:
    """EN 12299 / ISO 8041 weighting ``name`` (:data:`EN12299_PARAMETERS`) as a StateSpace (module docstring)."""
    sections = en12299_sections(name)
    zeros = np.array([z for sec in sections for z in sec[0]], complex)
    poles = np.array([p for sec in sections for p in sec[1]], complex)
    gain = float(np.prod([sec[2] for sec in sections]))
    return StateSpace.from_zpk(zeros, poles, gain, input="a", output="a_w")


#: Names accepted by :func:`weighting_filter` and :func:`weighting_sos`.
WEIGHTINGS = ("none", "sperling", "sperling_by", "sperling_bz", "en12299_wd", "en12299_wb", "en12299_wp",
              "en12299_wc", "en12299_wb_iso", "iso2631_wk")


def _en_name(name: str) -> str:
    return name.removeprefix("en12299_").removeprefix("iso2631_")


def weighting_filter(name: str) -> StateSpace:
    """Weighting by name: ``"none"`` (unit gain), ``"sperling"``/``"sperling_by"`` (lateral B_y),
    ``"sperling_bz"``, ``"en12299_wd"``, ``"en12299_wb"``, ``"en12299_wp"``, ``"en12299_wc"``,
    ``"en12299_wb_iso"`` (ISO 2631-4/8041 Q values), ``"iso2631_wk"``."""
    name = check_choice("weighting", name, WEIGHTINGS)
    if name == "none":
        return StateSpace.gain(1.0, inputs=("a",), outputs=("a_w",))
    if name in ("sperling", "sperling_by"):
        return sperling_by()
    if name == "sperling_bz":
        return sperling_bz()
    return en12299_weighting(_en_name(name))


def weighting_sections(name: str) -> list[tuple[list[complex], list[complex], float]]:
    """The weighting ``name`` (:data:`WEIGHTINGS`) as analogue (zeros, poles, gain) sections of order ≤ 2."""
    name = check_choice("weighting", name, WEIGHTINGS)
    if name == "none":
        return []
    if name.startswith("sperling"):
        k = _SP_K * (1.0 if name == "sperling_bz" else SPERLING_LATERAL_FACTOR)
        zeros, poles, gain = _sperling_zpk(k)
        real = [p for p in poles if abs(p.imag) == 0.0]
        pair = [p for p in poles if abs(p.imag) > 0.0]
        return [(list(zeros), pair, gain), ([], real, 1.0)]
    return en12299_sections(_en_name(name))


def weighting_sos(name: str, fs: float, method: str = "matched") -> np.ndarray:
    """Digital weighting ``name`` at sampling rate ``fs`` [Hz] as an (n, 6) SOS array for
    ``scipy.signal.sosfilt`` (causal: never ``filtfilt``, which would apply |H|²). ``method``: ``"matched"``
    (default; magnitude within 1 % of the analogue one up to 80 Hz at fs = 1 kHz, 0.05 % up to 20 Hz:
    docs/conventions.md) or
    ``"bilinear"`` (Tustin, per-section prewarping) — :mod:`railtune.lti.discretise`."""
    sections = [section_polynomials(z, p, g) for z, p, g in weighting_sections(name)]
    if not sections:
        return np.array([[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]])
    return discretise_sections(sections, fs, method)
