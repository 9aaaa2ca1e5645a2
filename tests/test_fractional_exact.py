"""Exact fractional evaluation vs independent references.

* deflection: Grünwald–Letnikov simulation (Richardson, two steps) of the pseudo-polynomial equations
  (15) and (17) for tpCsky and tiCsky, a denser/wider approximant for tifCsky, and for all three a stored
  numerical inverse Laplace transform of the exact (irrational) response at random points;
* ride quality: the exact quadrature vs the H2 norm of a wide-band high-order Oustaloup approximant, and vs a
  stored adaptive quadrature (scipy.quad) of the exact response at random points;
* stability: the argument principle vs the w-plane test of Appendix C and vs approximant poles;
* min damping: Newton-refined principal-sheet poles vs the w-plane roots mapped back (Appendix C).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from railtune.controllers import (
    Approximation,
    FractionalIntegratorSkyhook,
    FractionalSelfZeroSkyhook,
    FractionalSkyhook,
)
from railtune.controllers.registry import make_controller
from railtune.fractional import BandMargins, commensurate_stability, gl_simulate
from railtune.lti import peak_abs_output
from railtune.metrics import assess_quarter_car
from railtune.metrics.batch_fractional_exact import assess_fractional_exact_batch
from railtune.metrics.fractional_exact import DEFLECTION_SEQUENCES, assess_exact, exact_ride_quality, rhp_zero_count
from railtune.models import QuarterCar
from railtune.track import GradientProfile, VerticalIrregularity

CAR = QuarterCar()
GRAD = GradientProfile()
IRR = VerticalIrregularity()
M, K = CAR.m, CAR.k_s


def gl_peak(den, num, t_final=8.0):
    u = GRAD.velocity
    vals = [np.abs(gl_simulate(den, num, u, t_final, h, richardson=True).y).max() * 1e3 for h in (0.004, 0.002)]
    return vals[-1], abs(vals[-1] - vals[-2])


@pytest.mark.parametrize("k_t, n", [(42286.7, 1.14), (60e3, 1.3), (30e3, 1.05)])
def test_tpcsky_deflection_vs_grunwald_letnikov(k_t, n):
    a = 1.0 / n
    # eq. (15): (m s^2 + k_t s^(2-1/n) + k_s) y = (k_t s^(1-1/n) + m s) zr_dot
    ref, err = gl_peak([(M, 2.0), (k_t, 2.0 - a), (K, 0.0)], [(k_t, 1.0 - a), (M, 1.0)])
    ours = assess_quarter_car(CAR, FractionalSkyhook(k_t, n)).max_deflection_mm
    assert ours == pytest.approx(ref, abs=max(5 * err, 0.01))


@pytest.mark.parametrize("n, w_fc, zeta", [(0.692, 2.878, 0.55), (0.85, 2.0, 0.7)])
def test_ticsky_deflection_vs_grunwald_letnikov(n, w_fc, zeta):
    a, k_t = 1.0 / n, 190e3
    # eq. (17): denominator k_t s^(4-1/n) + m s^4 + 2ζ m ω s^3 + (k_s + ω² m) s² + 2ζ k_s ω s + k_s ω²
    den = [(k_t, 4 - a), (M, 4.0), (2 * zeta * M * w_fc, 3.0), (K + w_fc ** 2 * M, 2.0), (2 * zeta * K * w_fc, 1.0),
           (K * w_fc ** 2, 0.0)]
    num = [(k_t, 3 - a), (M, 3.0), (2 * zeta * M * w_fc, 2.0), (M * w_fc ** 2, 1.0)]
    ref, err = gl_peak(den, num)
    ours = assess_quarter_car(CAR, FractionalIntegratorSkyhook(k_t, n, w_fc, zeta)).max_deflection_mm
    assert ours == pytest.approx(ref, abs=max(5 * err, 0.01))


def test_tifcsky_deflection_vs_denser_wider_approximant():
    ctrl = FractionalSelfZeroSkyhook(190e3, 0.711, 2.045, 0.618)
    m, diag = assess_exact(CAR, ctrl, GRAD, IRR)
    assert diag.deflection_abs_error_mm < 0.01
    # 42 pairs with 6-decade margins everywhere (1.4e-6 band limitation; κ too large for the modal response, so the
    # peak comes from FOH stepping): an approximant the sequence does not contain
    wide = dataclasses.replace(ctrl, approx=Approximation("oustaloup", 42, (1e-2, 1e2), margins=BandMargins.of(6.0)))
    loop = CAR.close(wide).select(outputs="deflection")
    ref = peak_abs_output(loop, *GRAD.velocity_knots(), 0).peak * 1e3
    assert m.max_deflection_mm == pytest.approx(ref, abs=diag.deflection_abs_error_mm)


REFERENCE = json.loads((Path(__file__).parent / "data" / "fractional-exact-reference.json").read_text())


@pytest.mark.parametrize("family", ["fo-skyhook", "fo-integrator-skyhook", "fo-self-zero-skyhook"])
def test_deflection_vs_exact_inverse_laplace_reference(family):
    """Single-point and batched exact deflections vs the de Hoog inversion of the exact F(s) (no approximant;
    tools/fractional_exact_reference.py): within the stated error estimate at every stored point, and within
    1.2e-5 (relative; measured: tpCsky 1.0e-5, tiCsky 8.9e-6, tifCsky 9.3e-6)."""
    assert REFERENCE["vehicle"] == {"m": CAR.m, "k_s": CAR.k_s}
    points = [p for p in REFERENCE["points"] if p["family"] == family]
    assert len(points) >= 15
    ref = np.array([p["reference"]["max_deflection_mm"] for p in points])
    assert max(p["reference"]["error_mm"] for p in points) < 1e-9
    single, estimate = [], []
    for p in points:
        m, diag = assess_exact(CAR, make_controller(family, {**p["parameters"], "approx": "exact"}), GRAD, IRR)
        single.append(m.max_deflection_mm)
        estimate.append(diag.deflection_abs_error_mm)
    single, estimate = np.array(single), np.array(estimate)
    assert np.all(np.abs(single - ref) <= estimate)
    np.testing.assert_allclose(single, ref, rtol=1.2e-5)
    params = {k: np.array([p["parameters"][k] for p in points]) for k in points[0]["parameters"]}
    batch = assess_fractional_exact_batch(None, family, params)
    # 5e-9: the batched and single-point modal peak searches of the 92-state loops (README, batched kernels)
    np.testing.assert_allclose(batch["max_deflection_mm"], single, rtol=5e-9)
    # a difference of two such values: within twice that spread of 210 mm, 2.1e-6 mm
    np.testing.assert_allclose(batch["_deflection_error_mm"], estimate, rtol=0, atol=2.1e-6)


def test_ride_quality_vs_quadrature_reference():
    """Single-point and batched exact ride quality vs scipy.quad of the exact |H|² (tools/fractional_exact_reference.py)
    at every stored point, lightly damped ones included (ζ down to 0.7 %, where the fixed 4-panel-a-decade rule
    alone was 5-8 % off): within the stated error bound, and within 5e-7 (measured 3.0e-7)."""
    lightly_damped = [p for p in REFERENCE["points"] if p["reference"]["min_damping_pct"] < 3.0]
    assert len(lightly_damped) >= 3
    for family in ("fo-skyhook", "fo-integrator-skyhook", "fo-self-zero-skyhook"):
        points = [p for p in REFERENCE["points"] if p["family"] == family]
        ref = np.array([p["reference"]["ride_quality_pct_g"] for p in points])
        assert max(p["reference"]["ride_quality_rel_error"] for p in points) < 1e-11
        controllers = [make_controller(family, {**p["parameters"], "approx": "exact"}) for p in points]
        single, bound = np.array([exact_ride_quality(CAR, c, IRR.velocity_psd_level) for c in controllers]).T
        assert np.all(np.abs(single - ref) <= bound), family
        np.testing.assert_allclose(single, ref, rtol=5e-7)
        params = {k: np.array([p["parameters"][k] for p in points]) for k in points[0]["parameters"]}
        batch = assess_fractional_exact_batch(None, family, params, only=frozenset({"ride_quality_pct_g"}))
        np.testing.assert_allclose(batch["ride_quality_pct_g"], single, rtol=1e-12)


def test_tifcsky_deflection_sequence_converges_to_the_exact_controller():
    """The sequence's finest approximant follows the exact K(jω) over its band: within 1.5e-3 (complex, relative;
    the s^α factor's lower edge, 3 decades below 1e-2 rad/s, where the loop hardly responds) and within 1e-4 in
    magnitude; with margin-2 bands (the sequence before 2026-12-24) the magnitude error was 1.4e-2 whatever the
    order."""
    ctrl = FractionalSelfZeroSkyhook(190e3, 0.71, 2.02, 0.62)
    w = np.logspace(-2, 2, 201)
    ratio = dataclasses.replace(ctrl, approx=DEFLECTION_SEQUENCES[ctrl.name][-1]).freqresp(w) / ctrl.exact_freqresp(w)
    np.testing.assert_allclose(np.abs(ratio), 1.0, atol=1e-4)
    np.testing.assert_allclose(ratio, 1.0, atol=1.5e-3)


@pytest.mark.parametrize("ctrl", [FractionalSkyhook(42286.7, 1.14),
                                  FractionalIntegratorSkyhook(190e3, 0.69, 2.88, 0.552),
                                  FractionalSelfZeroSkyhook(190e3, 0.71, 2.02, 0.62)], ids=["tp", "ti", "tif"])
def test_exact_ride_quality_vs_wide_band_approximant(ctrl):
    m, diag = assess_exact(CAR, ctrl, GRAD, IRR)
    assert diag.ride_quality_abs_error_pct_g < 1e-4     # the stated quadrature error, far below printed digits
    # tifCsky's three factors: a 13-decade approximant makes the Lyapunov equation singular to working
    # precision, so its reference uses 24 pairs per factor on [1e-4, 1e4]
    if ctrl.name != "fo-self-zero-skyhook":
        wide = dataclasses.replace(ctrl, approx=Approximation("oustaloup", 41, (1e-5, 1e5)))
    else:
        wide = dataclasses.replace(ctrl, approx=Approximation("oustaloup", 24, (1e-4, 1e4)))
    ref = assess_quarter_car(CAR, wide).ride_quality_pct_g
    # the approximant's band-limitation error (|nu| 1e-3 at the band edges) bounds the agreement
    assert m.ride_quality_pct_g == pytest.approx(ref, rel=2e-3)


def test_appendix_c_stability_and_damping():
    """App. C: 30000 s^2 + 42287 s^1.1 + 700000, first-sheet roots w = 1.1495 ± 0.2020j, stable, ζ 0.167."""
    res = commensurate_stability([30000, 42287, 700000], [2, 1.1, 0])
    assert res.stable
    w = res.sheet_roots[np.argmax(np.abs(res.sheet_roots))]
    s = w ** res.v
    zeta = -s.real / abs(s)
    assert zeta == pytest.approx(0.167, abs=1e-3)
    # our exact machinery on the same (truncated-order) characteristic equation: n with 2 - 1/n = 1.1
    ctrl = FractionalSkyhook(42287.0, 1.0 / 0.9)
    m, diag = assess_exact(CAR, ctrl, GRAD, IRR)
    assert diag.rhp_zeros == 0
    assert m.min_damping_pct == pytest.approx(100 * zeta, abs=0.05)


@pytest.mark.parametrize("seed", range(6))
def test_random_exact_stability_matches_wide_approximant_poles(seed):
    rng = np.random.default_rng(seed)
    family = [FractionalSkyhook, FractionalIntegratorSkyhook, FractionalSelfZeroSkyhook][seed % 3]
    n = rng.uniform(0.6, 1.4)
    if family is FractionalSkyhook:
        ctrl = family(rng.uniform(1e4, 2e5), n)
    else:
        ctrl = family(rng.uniform(5e4, 4e5), n, rng.uniform(0.5, 5.0), rng.uniform(0.4, 1.0))
    exact_stable = rhp_zero_count(CAR, ctrl) == 0
    wide = dataclasses.replace(ctrl, approx=Approximation("oustaloup", 31, (1e-5, 1e5)))
    poles = CAR.close(wide).poles()
    margin = np.max(poles.real)
    if abs(margin) > 1e-3:     # away from the boundary the two must agree
        assert exact_stable == (margin < 0)
    m = assess_quarter_car(CAR, ctrl).as_dict()
    assert m["stable"] == exact_stable
    if m["stable"]:
        assert m["ride_quality_pct_g"] > 0 and m["sensitivity_peak"] >= 1 - 1e-9
