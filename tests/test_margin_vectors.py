"""Margins against published test vectors.

Provenance: python-control's own test suite, ``control/tests/margin_test.py`` (python-control 0.10.x, read
2026-12-21; BSD licence): the ``tsys`` fixture (``stability_margins`` results, also what MATLAB ``margin``
gives) and the "tricky systems" of ``test_zmore_margin`` from Bavafi-Toosi, "A note on the gain and phase
margin concepts", J. Control Syst. Eng. 3(1) 51–59 (2015). Their values are printed to 4 decimals (their own
tolerance 1.5e-3 absolute); ours are refined crossovers, checked to 1e-4 relative (1e-3 absolute where the
source prints fewer digits).

Where railtune deliberately differs, the test says so: a type-2 loop approaching −180° only as ω → 0
(``type2``) has GM ``inf`` here and in python-control, 0 in MATLAB (L(0) is infinite, not a crossing).
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from railtune.lti.margins import disk_margins, loop_margins

s = control.TransferFunction.s
W = np.logspace(-6, 6, 24001)
inf, nan = float("inf"), float("nan")

T4 = ((8.75 * (4 * s**2 + 0.4 * s + 1)) / ((100 * s + 1) * (s**2 + 0.22 * s + 1))
      / (s**2 / 10.0**2 + 2 * 0.04 * s / 10.0 + 1))
EX21 = 0.002 * (s + 0.02) * (s + 0.05) * (s + 5) * (s + 10) / (
    (s - 0.0005) * (s + 0.0001) * (s + 0.01) * (s + 0.2) * (s + 1) * (s + 100) ** 2)

#: name → (loop, (gm, pm_deg, w_pc, w_gc) as margin_test.py gives them (``margin`` order), its absolute tolerance)
VECTORS = {
    "tf(s+2, s^2+2s+3)": (control.tf([1, 2], [1, 2, 3]), (inf, inf, nan, nan), 1.5e-3),
    "1/(s^3+2s^2+3s+4)": (control.tf([1], [1, 2, 3, 4]), (2.0, inf, 1.7321, nan), 1.5e-3),
    "unstable ss": (control.ss([[1.0, 4.0], [3.0, 2.0]], [[1.0], [-4.0]], [[1.0, 0.0]], [[0.0]]),
                    (inf, 147.0743, nan, 2.5483), 1.5e-3),
    "T4 (three gain crossovers)": (T4, (2.2716, 97.5941, 10.0053, 0.0850), 1.5e-3),
    "1/(1+s)": (1 / (1 + s), (inf, inf, nan, nan), 1.5e-3),
    "3(10+s)/(2+s)": (3 * (10 + s) / (2 + s), (inf, inf, nan, nan), 1.5e-3),
    "0.01(10-s)/((2+s)(1+s))": (0.01 * (10 - s) / (2 + s) / (1 + s), (300.0, inf, 5.6569, nan), 1.5e-3),
    "typem1 K=2": (2.0 * s / (s + 1), (inf, -120.0007, nan, 0.5774), 1.5e-3),
    "type0 K=0.8": (0.8 / (s + 1) ** 3, (10.0014, inf, 1.7322, nan), 1.5e-3),
    "type0 K=2": (2.0 / (s + 1) ** 3, (4.000, 67.6058, 1.7322, 0.7663), 1e-2),
    "type1": ((s + 0.1) / s / (s + 1), (inf, 144.9032, nan, 0.3162), 1e-4),
    "type2 (MATLAB: GM 0)": ((s + 0.1) / s**2 / (s + 1), (inf, 44.4594, nan, 0.7907), 1e-4),
    "type3": ((s + 0.1) * (s + 0.1) / s**3 / (s + 1), (0.0626, 37.1748, 0.1119, 0.7951), 1.5e-3),
    "example21 K=1 (GM at w = 0)": (EX21, (0.0100, -14.5640, 0.0, 0.0022), 1e-2),
    "example21 K=1000": (1000 * EX21, (0.1793, 22.5215, 0.0243, 0.0630), 1e-2),
    "example21 K=5000": (5000 * EX21, (4.5596, 21.2101, 0.4385, 0.1868), 1.5e-3),
    # the case (not in margin_test.py): 2/(s − 1) is real and negative at ω = 0, halving the gain
    # destabilises it; its gain crossover is at ω = √3 with PM 180° − 120° = 60°
    "2/(s-1) (GM at w = 0)": (control.tf([2.0], [1.0, -1.0]), (0.5, 60.0, 0.0, 3 ** 0.5), 1e-9),
}


def _response(sys):
    """L(jω) from the transfer function's polynomials (inf at a pole on the axis, e.g. ω = 0)."""
    tf = control.tf(sys)
    num, den = (np.asarray(c[0][0], float) for c in (tf.num, tf.den))

    def L(w):
        jw = 1j * np.asarray(w, float)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.polyval(num, jw) / np.polyval(den, jw)
    return L


def _close(ours: float, ref: float, atol: float) -> bool:
    if np.isnan(ref):
        return bool(np.isnan(ours))
    if np.isinf(ref):
        return ours == ref
    return ours == pytest.approx(ref, rel=1e-4, abs=atol)


@pytest.mark.parametrize("name", list(VECTORS))
def test_margins_match_python_control_vectors(name):
    sys, ref, atol = VECTORS[name]
    m = loop_margins(_response(sys), W)
    got = (m.gain_margin, m.phase_margin_deg, m.w_phase_crossover, m.w_gain_crossover)
    assert all(_close(o, r, atol) for o, r in zip(got, ref)), (got, ref)


def test_t4_lists_every_crossover_and_picks_the_one_nearest_instability():
    m = loop_margins(_response(T4), W)
    # the fixture's third value, 134.7359, is 3.3e-3° from what python-control itself computes (134.73257, and
    # so do we: |L(jω_gc)| = 1 to 1e-15 there); margin_test.py compares that list to 1.5e-2
    np.testing.assert_allclose(m.phase_margins_deg, [97.5941, -157.7844, 134.7359], atol=1.5e-2)
    np.testing.assert_allclose(m.phase_margins_deg, [97.59397914, -157.78448321, 134.73257365], atol=1e-7)
    np.testing.assert_allclose(m.gain_crossovers, [0.0850, 0.9373, 1.0919], atol=1.5e-3)
    assert m.phase_margin_deg == pytest.approx(97.5941, abs=1.5e-3)      # smallest |PM|, not the most negative


def test_a_loop_real_at_every_frequency_has_one_defined_crossover():
    """1/s² lies on the negative real axis for every ω: one phase 'crossover' (the band's point nearest
    0 dB, ω = 1 where |L| = 1), GM 1 (0 dB), PM 0° — the closed loop s² + 1 is marginally stable."""
    m = loop_margins(_response(1 / s**2), W)
    assert m.degenerate
    assert len(m.phase_crossovers) == 1
    assert m.w_phase_crossover == pytest.approx(1.0, rel=2e-3)           # a grid point of the band
    assert m.gain_margin == pytest.approx(1.0, rel=3e-3) and m.gain_margin_db == pytest.approx(0.0, abs=0.03)
    assert m.phase_margin_deg == pytest.approx(0.0, abs=1e-9) and m.w_gain_crossover == pytest.approx(1.0)


@pytest.mark.parametrize("name", ["type0 K=2", "T4 (three gain crossovers)", "example21 K=5000", "type3",
                                  "1/(s^3+2s^2+3s+4)"])
@pytest.mark.parametrize("skew", [0.0, 0.5, -0.5])
def test_disk_margins_match_python_control(name, skew):
    """Against ``control.disk_margins`` (a grid worst case) on our grid plus a dense grid around the worst
    frequency we find. Deliberate difference: when the disk's upper real-axis intercept is unbounded
    (1 − α(1 + σ)/2 <= 0, e.g. when the worst case is the limit |S| → 1), python-control's γ_max is 0/0 or
    negative and it may report DGM = inf; the disk still guarantees only gains down to γ_min, so ours is
    20 log10(1/γ_min) there."""
    sys = control.ss(VECTORS[name][0])
    ours = disk_margins(_response(VECTORS[name][0]), W, skew=skew)
    w_ref = W if not 0 < ours.omega < np.inf else np.union1d(W, ours.omega * np.linspace(0.999, 1.001, 4001))
    ref = control.disk_margins(sys, w_ref, skew=skew)                 # (α, DGM dB, DPM deg)
    # ours refines the supremum between grid points: α never above python-control's grid value
    assert ours.alpha <= ref[0] * (1 + 1e-12)
    assert ours.alpha == pytest.approx(ref[0], rel=1e-7)
    if 1.0 - 0.5 * ours.alpha * (1.0 + skew) <= 0.0:
        g_min = (1.0 - 0.5 * ours.alpha * (1.0 - skew)) / (1.0 + 0.5 * ours.alpha * (1.0 + skew))
        assert ours.gain_margin_db == pytest.approx(20 * np.log10(1 / g_min))
        assert ref[1] == np.inf or ref[1] == pytest.approx(ours.gain_margin_db, rel=1e-6)
    else:
        assert ours.gain_margin_db == pytest.approx(ref[1], rel=1e-6, abs=1e-9)
    assert ours.phase_margin_deg == pytest.approx(ref[2], rel=1e-6, abs=1e-9)
