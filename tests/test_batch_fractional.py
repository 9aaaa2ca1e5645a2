"""Vectorised fractional approximants and their batched evaluation agree with the single-point path.

* ``approximant_batch`` gives every point the roots and gain of its own ``zpk()`` (all three families,
  ζ below, at and above 1), and its stacked cascade realisation has the frequency response of those roots;
* ``assess_fractional_batch`` equals ``assess_quarter_car`` to 1e-9 relative on seeded points of the
  paper's design region, including tiCsky at n = 1 (built one by one) and refined Oustaloup (one by one);
* the diagonal balancing of ``modal_batch`` is an exact similarity and the balanced Lyapunov H2 fixes
  a loop whose plain Gramian loses every digit.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railtune.controllers.fractional_skyhook import Approximation, approximant_batch
from railtune.controllers.registry import make_controller
from railtune.errors import ParameterError
from railtune.fractional import BandMargins
from railtune.lti import StateSpace, connect
from railtune.lti.batched import balance_batch, modal_batch
from railtune.lti.norms import h2_squared_lyapunov
from railtune.lti.zpk_batch import Section, SectionedZpkBatch
from railtune.metrics import assess_quarter_car
from railtune.metrics.batch_fractional import assess_fractional_batch
from railtune.models import QuarterCar

OUSTALOUP = {"approx": "oustaloup", "approx_order": 3, "band": "0.01:100"}
APPROX = Approximation("oustaloup", 3, (1e-2, 1e2))
# the paper's design region (papers/fo_skyhook_2018/fractional.FO_SCHEMES), ζ up to 1.2 to cover real HPF poles
REGION = {
    "fo-skyhook": {"k_t": (2e4, 8e4), "n": (0.8, 1.6)},
    "fo-integrator-skyhook": {"k_t": (1.5e5, 2.5e5), "w_fc": (0.5, 5.0), "zeta": (0.55, 1.0), "n": (0.55, 1.2)},
    "fo-self-zero-skyhook": {"k_t": (1.5e5, 2.5e5), "w_fc": (1.0, 3.5), "zeta": (0.55, 1.2), "n": (0.55, 1.2)},
}
METRICS = ("ride_quality_pct_g", "max_deflection_mm", "min_damping_pct", "sensitivity_peak")


def _points(family: str, n: int, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {k: rng.uniform(lo, hi, n) for k, (lo, hi) in REGION[family].items()}


def _sorted(roots: np.ndarray) -> np.ndarray:
    return np.array(sorted(np.asarray(roots).ravel(), key=lambda r: (round(r.real, 9), round(r.imag, 9))))


# tifCsky's deflection member: unequal band margins on each side of each factor
MARGINS = Approximation("oustaloup", 5, (1e-2, 1e2), margins=BandMargins(3.0, 5.0, 4.5, 4.0))


@pytest.mark.parametrize("family, approx", [*((f, APPROX) for f in REGION), ("fo-self-zero-skyhook", MARGINS)])
def test_approximant_batch_has_each_points_roots_and_gain(family, approx):
    p = _points(family, 12, 1)
    if "zeta" in p:
        p["zeta"][:3] = [1.0, 0.3, 1.7]         # a double, a complex and two distinct real HPF poles
    batch = approximant_batch(family, p, approx)
    for i in range(12):
        z = dataclasses.replace(make_controller(family, {k: v[i] for k, v in p.items()}), approx=approx).zpk()
        assert batch.gain[i] == pytest.approx(z.gain, rel=1e-12)
        np.testing.assert_allclose(_sorted(batch.poles()[i]), _sorted(z.poles), rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(_sorted(batch.zeros()[i]), _sorted(z.zeros), rtol=1e-11, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(n=st.floats(0.5, 3.0), w_fc=st.floats(0.2, 10.0), zeta=st.floats(0.05, 3.0),
       family=st.sampled_from(list(REGION)))
def test_stacked_realisation_has_the_roots_response(n, w_fc, zeta, family):
    p = {"k_t": np.array([1.9e5]), "n": np.array([n]), "w_fc": np.array([w_fc]), "zeta": np.array([zeta])}
    if family == "fo-skyhook":
        p = {k: p[k] for k in ("k_t", "n")}
    if family == "fo-integrator-skyhook" and n == 1.0:
        return
    batch = approximant_batch(family, p, APPROX)
    A, B, C, D = batch.to_ss()
    w = np.logspace(-2, 2, 41)
    G = np.array([C[0] @ np.linalg.solve(1j * wk * np.eye(A.shape[1]) - A[0], B[0]) + D[0] for wk in w])
    ref = batch.evaluate(1j * w[None, :])[0]
    # 1e-7: near a lightly damped HPF pair (ζ ≈ 0.05, n = 0.5: K has a 1/ζ² resonance) the reference solve
    # (jωI − A)⁻¹B itself loses digits; in the design region the agreement is ≤ 3e-12
    np.testing.assert_allclose(G, ref, rtol=1e-7)


WIDE_MARGIN = {**OUSTALOUP, "approx_order": 9, "approx_margin": 3}


@pytest.mark.parametrize("family, spec", [*((f, OUSTALOUP) for f in REGION), ("fo-self-zero-skyhook", WIDE_MARGIN)])
def test_batched_metrics_equal_single_point(family, spec):
    p = _points(family, 24, 2)
    out = assess_fractional_batch(None, family, p, spec)
    car = QuarterCar()
    for i in range(24):
        ref = assess_quarter_car(car, make_controller(family, {**spec, **{k: v[i] for k, v in p.items()}}))
        ref = ref.as_dict()
        assert bool(out["stable"][i]) == ref["stable"]
        if not ref["stable"]:
            assert all(np.isnan(out[k][i]) for k in METRICS)
            continue
        for k in METRICS:
            assert out[k][i] == pytest.approx(ref[k], rel=1e-9), (k, i)


def test_one_by_one_points_join_the_batch():
    """tiCsky at n = 1 (order 2 + 0) and the refined filter are built point by point, same answers."""
    p = _points("fo-integrator-skyhook", 6, 3)
    p["n"][:2] = 1.0
    for spec in (OUSTALOUP, {**OUSTALOUP, "approx": "refined-oustaloup"}):
        out = assess_fractional_batch(None, "fo-integrator-skyhook", p, spec)
        for i in range(6):
            ref = assess_quarter_car(QuarterCar(), make_controller("fo-integrator-skyhook",
                                                                   {**spec, **{k: v[i] for k, v in p.items()}}))
            for k in METRICS:
                assert out[k][i] == pytest.approx(getattr(ref, k), rel=1e-9), (spec["approx"], k, i)


def test_approx_margin_is_tifcskys_setting():
    """approx_margin (tifCsky only) widens every band of its approximant: the roots of BandMargins.of(margin), a
    magnitude error near the factors' corners 30 times smaller at 4 decades than at 2 (24 pairs); other families
    reject it."""
    ctrl = make_controller("fo-self-zero-skyhook", {"k_t": 190e3, "n": 0.71, "w_fc": 2.02, "zeta": 0.62,
                                                    "approx": "oustaloup", "approx_order": 24, "approx_margin": 4})
    assert ctrl.approx.margins == BandMargins.of(4.0)
    w = np.logspace(-1, 1, 41)
    err = {}
    for m in (BandMargins(), ctrl.approx.margins):
        response = dataclasses.replace(ctrl, approx=dataclasses.replace(ctrl.approx, margins=m)).freqresp(w)
        err[m] = np.max(np.abs(np.abs(response / ctrl.exact_freqresp(w)) - 1))
    assert err[BandMargins.of(4.0)] < 0.04 * err[BandMargins()]
    with pytest.raises(ParameterError, match="approx_margin"):
        make_controller("fo-skyhook", {"k_t": 4e4, "n": 1.1, "approx_margin": 3})
    with pytest.raises(ParameterError, match="approx_margin=11"):
        make_controller("fo-self-zero-skyhook", {"k_t": 190e3, "n": 0.71, "w_fc": 2.02, "zeta": 0.62,
                                                 "approx_margin": 11})


def test_batch_rejects_bad_points_like_one_point():
    p = _points("fo-self-zero-skyhook", 4, 4)
    p["n"][2] = 5e3
    with pytest.raises(ParameterError, match=r"n=5000.0 is invalid: expected a number in \[0.001, 1000\]"):
        approximant_batch("fo-self-zero-skyhook", p, APPROX)
    p = _points("fo-self-zero-skyhook", 4, 4)
    p["zeta"][1] = -0.5
    with pytest.raises(ParameterError, match="zeta=-0.5"):
        approximant_batch("fo-self-zero-skyhook", p, APPROX)
    with pytest.raises(ParameterError, match="approx"):
        approximant_batch("fo-skyhook", _points("fo-skyhook", 2, 1), Approximation("refined-oustaloup"))


def test_section_layout_is_checked():
    with pytest.raises(ParameterError, match="conjugate pair or two real roots"):
        Section(np.zeros((1, 0)), np.array([[-1 + 1j, -2 + 1j]]))
    with pytest.raises(ParameterError, match="real root"):
        Section(np.zeros((1, 0)), np.array([[-1 + 1j]]))
    with pytest.raises(ParameterError, match="points in every section"):
        SectionedZpkBatch(np.ones(2), (Section(np.zeros((1, 0)), np.array([[-1.0]])),))


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), spread=st.floats(0.0, 12.0))
def test_balancing_is_an_exact_similarity(seed, spread):
    rng = np.random.default_rng(seed)
    n = 6
    scale = 10.0 ** rng.uniform(-spread / 2, spread / 2, (3, n))
    A = rng.standard_normal((3, n, n)) * scale[:, :, None] / scale[:, None, :]
    Ab, t = balance_batch(A)
    assert np.all(np.log2(t) == np.round(np.log2(t)))            # powers of two
    np.testing.assert_array_equal(Ab, A * t[:, None, :] / t[:, :, None])   # T⁻¹AT, exactly
    norms = lambda M: np.linalg.norm(M, axis=(1, 2))              # noqa: E731
    off = ~np.eye(n, dtype=bool)
    assert np.all(norms(np.where(off, Ab, 0)) <= norms(np.where(off, A, 0)) * (1 + 1e-12))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), spread=st.floats(0.0, 12.0), n=st.integers(2, 20),
       sparsity=st.floats(0.0, 0.7))
def test_balancing_one_by_one_decides_as_the_stack(seed, spread, n, sparsity):
    """A few matrices are balanced one by one (cheaper), a stack of eight or more at once: the same scalings."""
    rng = np.random.default_rng(seed)
    scale = 10.0 ** rng.uniform(-spread / 2, spread / 2, (8, n))
    A = rng.standard_normal((8, n, n)) * scale[:, :, None] / scale[:, None, :]
    A[rng.random(A.shape) < sparsity] = 0.0
    Ab, t = balance_batch(A)
    for k in range(8):
        Ab1, t1 = balance_batch(A[k:k + 1])
        np.testing.assert_array_equal(t1[0], t[k])
        np.testing.assert_array_equal(Ab1[0], Ab[k])


def test_balancing_extreme_but_finite_entries_one_by_one_as_the_stack():
    """Norms that overflow (entries near 1e160) and ratios r/c beyond the floating range (1e150 against 1e-160):
    no warning, no error, and the decisions of the stack (such an index is left unscaled)."""
    A = np.array([[0.0, 1e150, 1e150], [1e-160, 0.0, 1e160], [1e-160, 2.0, -1.0]])
    stack = np.stack([A] * 8)
    Ab, t = balance_batch(stack)
    Ab1, t1 = balance_batch(A[None])
    np.testing.assert_array_equal(t1[0], t[0])
    np.testing.assert_array_equal(Ab1[0], Ab[0])


def test_modal_batch_residues_survive_balancing():
    rng = np.random.default_rng(5)
    A = -np.diag([1e-3, 0.1, 3.0, 40.0, 2e3, 1e5]) + np.triu(rng.standard_normal((6, 6)), 1) * 50.0
    B, C = rng.standard_normal(6), rng.standard_normal(6)
    m = modal_batch(A[None])
    r = (C @ m.V[0]) * (m.Vinv[0] @ B)
    w = np.logspace(-4, 6, 30)
    G = np.array([C @ np.linalg.solve(1j * wk * np.eye(6) - A, B) for wk in w])
    np.testing.assert_allclose((r[None, :] / (1j * w[:, None] - m.lam[0][None, :])).sum(axis=1), G, rtol=1e-9)


def test_balanced_lyapunov_h2_on_a_stiff_tifcsky_loop():
    """n = 0.478, ζ = 0.34: closed-loop modes from 0.04 to 2.9e5 rad/s, cond(A) ≈ 1e14 in the generic
    cascade. Its unbalanced Gramian gave ‖G‖₂² = 308.7; adaptive quadrature of |G(jω)|² (rel. 1e-11 per
    piece) gives 469.3177, and so does the balanced Lyapunov solution for both realisations."""
    c = make_controller("fo-self-zero-skyhook", {**OUSTALOUP, "k_t": 217081.83601149402, "n": 0.47757819751237396,
                                                "w_fc": 2.1442701495702945, "zeta": 0.3377488628600931})
    car = QuarterCar()
    plant = car.active_plant()
    generic = c.zpk().to_ss(input="zm_ddot", output="f_a")          # nearest-pairing cascade
    K = StateSpace(generic.A, generic.B, -generic.C, -generic.D, ("zm_ddot",), ("f_a",))
    loops = [connect([plant, K], inputs=["zr_dot"], outputs=["zm_ddot"],
                     connections={"f_a": "f_a", "zm_ddot": "zm_ddot"}),
             car.close(c).select(outputs="zm_ddot")]                  # the batch layout
    for loop in loops:
        assert h2_squared_lyapunov(loop.A, loop.B, loop.C) == pytest.approx(469.3177, rel=2e-6)


# ------------------------------------------------------------------------------------------ exact, batched
@pytest.mark.parametrize("family", list(REGION))
def test_exact_batch_equals_single_point(family):
    from railtune.metrics.batch_fractional_exact import assess_fractional_exact_batch

    p = _points(family, 5, 6)
    if family == "fo-skyhook":
        p["n"][0] = 0.7             # a fractional integrator above first order: unbounded deflection
    else:                           # far too much gain on a lightly damped filter: two RHP zeros of χ
        p.update(k_t=np.r_[1e7, p["k_t"][1:]], zeta=np.r_[0.1, p["zeta"][1:]], w_fc=np.r_[5.0, p["w_fc"][1:]])
    out = assess_fractional_exact_batch(None, family, p)
    assert (out["_rhp_zeros"][0] == 2) != (family == "fo-skyhook")
    car = QuarterCar()
    for i in range(5):
        ref = assess_quarter_car(car, make_controller(family, {"approx": "exact", **{k: v[i] for k, v in p.items()}}))
        ref = ref.as_dict()
        assert bool(out["stable"][i]) == ref["stable"]
        for k in METRICS:
            if ref[k] is None:
                assert not np.isfinite(out[k][i]), (k, i)
            else:
                # the deflection comes from 56-74-state approximant loops (tifCsky, κ ≈ 4e6): their peak carries
                # ~1e-9 of rounding whatever the method (measured on one point: single-point modal, FOH/expm
                # and batched modal within 1.0e-9 of each other), so 5e-9 there; 1e-9 for everything else
                rel = 5e-9 if k == "max_deflection_mm" else 1e-9
                assert out[k][i] == pytest.approx(ref[k], rel=rel), (k, i)
    assert np.all(np.isfinite(out["_ride_quality_error_pct_g"][out["stable"]]))


def test_exact_batch_rejects_what_one_point_rejects():
    from railtune.metrics.batch_fractional_exact import assess_fractional_exact_batch

    with pytest.raises(ParameterError, match=r"n=0.4 is invalid: expected n > 0.5"):
        assess_fractional_exact_batch(None, "fo-skyhook", {"k_t": [4e4, 4e4], "n": [1.1, 0.4]})
    with pytest.raises(ParameterError, match="w_fc"):
        assess_fractional_exact_batch(None, "fo-self-zero-skyhook", {"k_t": 1.9e5, "n": 0.7, "zeta": 0.6})
    with pytest.raises(ParameterError, match="bogus"):
        assess_fractional_exact_batch(None, "fo-skyhook", {"k_t": 4e4, "n": 1.1, "bogus": 1.0})


def test_peak_search_falls_back_where_the_modal_sum_cancels():
    """Two slow poles (1e-4, 1.02e-4 rad/s) with residues ±1: the ramp's modal coefficients are ~5e7 for a
    response of ~108, beyond PEAK_CANCEL_LIMIT, so the per-point method answers (and agrees)."""
    from railtune.lti import peak_abs_output
    from railtune.lti.batched import METHOD_FALLBACK, peak_abs_output_batch

    A = np.diag([-1e-4, -1.02e-4])
    B, C = np.ones(2), np.array([1.0, -1.0])
    tk, uk = np.array([0.0, 1.1]), np.array([0.0, 0.55])
    batch = peak_abs_output_batch(A[None], B[None], C[None], None, tk, uk)
    single = peak_abs_output(StateSpace(A, B[:, None], C[None, :], np.zeros((1, 1))), tk, uk[:, None], 0)
    assert batch.method[0] == METHOD_FALLBACK
    assert batch.peak[0] == pytest.approx(single.peak, rel=1e-12)
    assert single.peak == pytest.approx(0.55 * (1 / 1e-4 - 1 / 1.02e-4), rel=1e-8)   # the final value


@pytest.mark.parametrize("family", list(REGION))
def test_parallel_realisation_of_high_order_approximants(family):
    """The partial fraction form has the roots' response (where it is chosen) and better conditioned loops."""
    from railtune.metrics.batch_quarter_car import close_active_loop_batch
    from railtune.metrics.fractional_exact import DEFLECTION_SEQUENCES

    p = _points(family, 8, 9)
    approx = DEFLECTION_SEQUENCES[family][0]
    batch = approximant_batch(family, p, approx)
    poles, res, D = batch.partial_fractions()
    w = np.logspace(-3, 3, 31)
    s = 1j * w[None, :]
    if family != "fo-self-zero-skyhook":     # tifCsky: some points cancel, and keep the cascade (checked below)
        np.testing.assert_allclose(D[:, None] + (res[:, None, :] / (s[:, :, None] - poles[:, None, :])).sum(axis=2),
                                   batch.evaluate(np.broadcast_to(s, (8, w.size))), rtol=1e-6)
    conds = {}
    for form in ("cascade", "parallel"):
        A, B, C, Dk = batch.to_ss(form)
        # the parallel form reproduces the roots' K(jω) to 2e-9 (its points that cancel keep the cascade, which
        # for 40-50 pairs over ten decades is itself only good to ~1e-7 at the low-frequency end)
        for i in range(8 if form == "parallel" else 0):
            G = np.array([C[i] @ np.linalg.solve(1j * wk * np.eye(A.shape[1]) - A[i], B[i]) + Dk[i] for wk in w])
            np.testing.assert_allclose(G, batch.evaluate(1j * w[None, :], np.array([i]))[0], rtol=2e-9)
        Acl = close_active_loop_batch(np.full(8, 3.6e4), np.full(8, 1.0e6), A, B, C, Dk)[0]
        conds[form] = modal_batch(Acl).cond
    # never materially worse (κ below 1e3 is perfect for every kernel), and better where the cascade is poor
    assert np.all(conds["parallel"] <= np.maximum(1.01 * conds["cascade"], 1e3))
    assert np.median(conds["parallel"]) <= np.median(conds["cascade"])

