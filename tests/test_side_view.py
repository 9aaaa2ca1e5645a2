"""The side-view vehicle (issue 13): the checks of shared/reference/side-view-vehicle.md, published
frequencies, the limits (rigid body, decoupled quarter cars), the exact-delay spectrum against a time-domain
simulation, and the evaluator's contract."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.linalg
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st

from railtune.cli.main import main
from railtune.controllers.registry import make_controller
from railtune.errors import ParameterError
from railtune.lti.delayed import delayed_freqresp, delayed_knots, delayed_variance_lyapunov, delayed_variances
from railtune.metrics.side_view import SIDE_VIEW_METRIC_KEYS, SideViewEvaluator, SideViewScenario
from railtune.models.side_view import SideView, bending_mode_shape
from railtune.spec import assessment

#: one-sided white track-velocity PSD 4π² A_r v at A_r 2.5e-7, 55 m/s [(m/s)²/Hz]
S0 = 4 * np.pi ** 2 * 2.5e-7 * 55.0
RQ = ("ride_quality_pct_g", "ride_quality_front_pct_g", "ride_quality_rear_pct_g")


def _rq(vehicle: SideView, controller=None, **scenario) -> np.ndarray:
    m = SideViewEvaluator(vehicle, SideViewScenario(**scenario)).assess(controller).as_dict()
    return np.array([m[k] for k in RQ])


# ---------------------------------------------------------------------------------------------------- mode shape
def test_mode_shape_normalisation_and_orthogonality():
    L = 25.0
    x = np.linspace(-L / 2, L / 2, 400_001)
    phi = bending_mode_shape(x, L)
    assert np.trapezoid(phi ** 2, x) / L == pytest.approx(1.0, abs=1e-9)      # modal mass m_c
    assert abs(np.trapezoid(phi, x)) / L < 1e-9                                # orthogonal to bounce
    assert abs(np.trapezoid(x * phi, x)) / L ** 2 < 1e-9                       # and to pitch
    assert bending_mode_shape(np.array([-L / 2, L / 2]), L) == pytest.approx([2.0, 2.0], abs=1e-9)
    assert float(bending_mode_shape(0.0, L)) == pytest.approx(-1.2156, abs=1e-4)
    nodes = np.array([-L / 2 + 0.2242 * L, L / 2 - 0.2242 * L])
    assert np.abs(bending_mode_shape(nodes, L)).max() < 2e-3
    assert float(bending_mode_shape(9.5, L)) == pytest.approx(0.892, abs=1e-3)  # reference §1, l_c/L = 0.38


# ---------------------------------------------------------------------------------------------------- modes
def _independent_mass_stiffness(v: SideView) -> tuple[np.ndarray, np.ndarray]:
    """M and K written out from the potential energy in absolute coordinates (z_c, θ_c, q, z_b1, θ_b1, z_b2,
    θ_b2), not from the model's deformation matrix."""
    ph = float(bending_mode_shape(v.l_c, v.L)) if v.flexible else 0.0
    K = np.zeros((7, 7))

    def spring(k: float, r: np.ndarray) -> None:
        K[:] += k * np.outer(r, r)

    spring(v.k_s, np.array([1, v.l_c, ph, -1, 0, 0, 0]))
    spring(v.k_s, np.array([1, -v.l_c, ph, 0, 0, -1, 0]))
    for zb, tb in ((3, 4), (5, 6)):
        for a in (v.l_w, -v.l_w):
            r = np.zeros(7)
            r[zb], r[tb] = 1.0, a
            spring(v.k_p, r)
    K[2, 2] += v.m_c * (2 * np.pi * v.f_b) ** 2
    M = np.diag([v.m_c, v.J_c, v.m_c, v.m_b, v.J_b, v.m_b, v.J_b])
    return M, K


def test_the_model_is_assembled_once_per_parameter_set():
    """Equal parameter sets share one read-only model; any changed field (a float, a bool) gives its own."""
    v = SideView()
    assert v.state_space() is v.replace().state_space()
    assert v.passive() is SideView().passive() and v.passive() is not v.state_space()
    for change in ({"flexible": False}, {"series_damper": False}, {"k_s": 900e3}):
        other = v.replace(**change)
        assert other.passive() is not v.passive()
        assert not (np.array_equal(other.passive().A, v.passive().A) and other.passive().states == v.passive().states)
    with pytest.raises(ValueError):
        v.state_space().A[0, 0] = 1.0         # shared, so read-only


def test_undamped_modes_match_an_independent_eigen_analysis():
    v = SideView(c_p=0.0, zeta_b=0.0)
    M, K = _independent_mass_stiffness(v)
    f_ind = np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True)) / (2 * np.pi)
    lam = v.state_space().poles()                   # active plant: no secondary dampers; here no damping at all
    assert np.abs(lam.real).max() < 1e-6 * np.abs(lam).max()
    f_model = np.sort(np.abs(lam[lam.imag > 0])) / (2 * np.pi)
    assert f_model == pytest.approx(np.sort(f_ind), rel=1e-9)
    # the reference's computed values (regression, not truth): 1.068 / 1.297 / 7.405 / 7.426 / 10.065 / 11.617 Hz
    assert np.sort(f_ind) == pytest.approx([1.068, 1.297, 7.405, 7.426, 10.065, 11.617, 11.617], abs=6e-4)
    names = [m["f_hz"] for m in v.modes()]
    assert np.sort(names) == pytest.approx(np.sort(f_ind), rel=1e-9)


def test_damped_passive_poles_regression():
    """Reference §4 table (set A, plain secondary damper): |λ|/2π and ζ."""
    lam = SideView(series_damper=False).passive().poles()
    got = sorted((abs(p) / (2 * np.pi), -p.real / abs(p)) for p in lam if p.imag > 0)
    want = [(1.074, 0.132), (1.309, 0.162), (7.360, 0.242), (7.431, 0.237), (9.969, 0.036), (11.617, 0.122),
            (11.617, 0.122)]
    for (f, z), (fw, zw) in zip(got, want):
        assert f == pytest.approx(fw, abs=6e-4)
        assert z == pytest.approx(zw, abs=6e-4)


def test_published_frequencies_hindawi_2014_trailer():
    """Shock and Vibration 2014, 304219, Table 1 (trailer car): body bounce 0.75, pitch 0.84, bogie bounce 6.00,
    bogie pitch 7.10 Hz — rigid body. Tolerance 1 %: the table gives the inputs to two digits (J_c = 2.7e6 kg m²
    means 2.65–2.75e6, i.e. pitch 0.827–0.842 Hz; we get 0.8347, which prints as 0.83)."""
    v = SideView.preset("hindawi-2014-trailer", flexible=False)
    modes = v.modes()

    def dominant(coord: str) -> list[float]:
        return [m["f_hz"] for m in modes if max((k for k in m if k != "f_hz"), key=lambda k: m[k]) in coord]

    assert dominant("z_c")[0] == pytest.approx(0.75, rel=0.01)
    assert dominant("theta_c")[0] == pytest.approx(0.84, rel=0.01)
    assert all(f == pytest.approx(6.00, rel=0.01) for f in dominant(("z_b1", "z_b2")))
    assert all(f == pytest.approx(7.10, rel=0.01) for f in dominant(("theta_b1", "theta_b2")))


# ---------------------------------------------------------------------------------------------------- spectrum
def test_passive_rms_regression_rigid_and_flexible():
    """Reference §4: 55 m/s, A_r 2.5e-7, 0.01–100 Hz, plain damper: centre / front / rear 2.24 / 5.15 / 5.89 %g
    rigid, 2.85 / 5.11 / 5.85 %g flexible (printed to 2 decimals)."""
    for flexible, want in ((False, (2.24, 5.15, 5.89)), (True, (2.85, 5.11, 5.85))):
        v = SideView(series_damper=False, flexible=flexible)
        exact = _rq(v)
        band = _rq(v, rq_band="0.01:100")
        assert band == pytest.approx(want, abs=0.0051)
        assert exact == pytest.approx(band, rel=2e-3)        # the band loses < 0.2 % of the variance


def test_local_skyhook_regression():
    """Reference §1: local skyhook 190 kN s/m per bogie: 1.671 / 2.023 / 2.021 %g with bending,
    1.161 / 2.110 / 2.089 %g rigid."""
    c = make_controller("skyhook", {"c_t": 190e3})
    assert _rq(SideView(), c, rq_band="0.01:100") == pytest.approx([1.671, 2.023, 2.021], abs=6e-4)
    assert _rq(SideView(flexible=False), c, rq_band="0.01:100") == pytest.approx([1.161, 2.110, 2.089], abs=6e-4)


def test_bending_pole_damping_under_skyhook():
    """Reference §1: the pole that starts as bending has ζ 4.4 / 11 / 24 % at c_sky 50 / 190 / 500 kN s/m (passive
    secondary dampers removed), followed by continuation from c_sky = 0."""
    v = SideView()
    p = [x for x in v.state_space().poles() if x.imag > 0]
    track = min(p, key=lambda x: abs(abs(x) / (2 * np.pi) - 10.0))
    got = {}
    for c in np.arange(5e3, 500e3 + 1, 5e3):
        lam = v.close(make_controller("skyhook", {"c_t": float(c)})).poles()
        track = lam[np.argmin(np.abs(lam - track))]
        got[round(c)] = -track.real / abs(track)
    assert got[50_000] == pytest.approx(0.044, abs=0.0011)
    assert got[190_000] == pytest.approx(0.11, abs=0.006)
    assert got[500_000] == pytest.approx(0.24, abs=0.006)


def _floor_response(v: SideView, controller, f: np.ndarray, speed: float = 55.0) -> np.ndarray:
    loop = v.close(controller)
    w = 2 * np.pi * f
    H = loop.select(outputs=["accel_centre", "accel_front", "accel_rear"]).freqresp(w)
    return np.abs(delayed_freqresp(H, w, v.wheelset_delays(speed)))


@pytest.mark.parametrize("controller", [None, "skyhook", "self-zero-skyhook"])
def test_geometric_filtering_zeros(controller):
    """Centre floor: exact zeros at f = (2k+1) v/(4 l_c); every body output at (2k+1) v/(4 l_w)."""
    v, speed = SideView(), 55.0
    c = None if controller is None else make_controller(controller, {"w_fc": 1.59} if "self" in controller else {})
    for k in range(2):
        f0 = (2 * k + 1) * speed / (4 * v.l_c)
        near = _floor_response(v, c, f0 * np.array([0.97, 1.0, 1.03]))
        assert near[1, 0] < 1e-9 * max(near[0, 0], near[2, 0])
    f1 = speed / (4 * v.l_w)
    near = _floor_response(v, c, f1 * np.array([0.97, 1.0, 1.03]))
    assert np.all(near[1] < 1e-9 * np.maximum(near[0], near[2]))


def test_stiff_body_recovers_the_rigid_body():
    rigid = _rq(SideView(series_damper=False, flexible=False))
    d3 = np.abs(_rq(SideView(series_damper=False, f_b=1e3)) - rigid)
    d4 = np.abs(_rq(SideView(series_damper=False, f_b=1e4)) - rigid)
    # first order in 1/f_b (the modal damping ratio is held, so the bending damper 2 ζ_b ω_b m_c grows with f_b)
    assert np.all(d4 < 5e-5 * rigid)
    assert np.all((d4 < d3 / 8) & (d4 > d3 / 12))


@pytest.mark.parametrize("family, params", [("passive", {}), ("skyhook", {"c_t": 150e3}),
                                            ("self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59})])
def test_decoupled_side_view_is_two_quarter_cars(family, params):
    """Rigid body, J_c = m_c l_c² (front and rear decouple), near-rigid light bogies and a short wheelbase: the
    metrics over each bogie are the quarter car's with m = m_c/2 (same k_s, c_s, k_d and controller). The centre
    sees the average of the two, delayed by 2 l_c / v, so it is not a quarter car's."""
    m_c, l_c = 32e3, 9.5
    v = SideView(flexible=False, J_c=m_c * l_c ** 2, m_b=0.1, J_b=1476e-6, k_p=1e12, c_p=7e5, l_w=1e-5)
    sa = assessment("side-view", family, {**params, **{k: getattr(v, k) for k in ("flexible", "J_c", "m_b", "J_b",
                                                                                  "k_p", "c_p", "l_w")}})
    side = sa.assess()
    qc = assessment("quarter-car", family, {**params, "m": m_c / 2, "k_s": v.k_s, "c_s": v.c_s, "k_d": v.k_d})
    q = qc.assess().as_dict()
    s = side.as_dict()
    # measured: ≤ 6e-6 relative (ride quality), ≤ 1.3e-7 (deflection); the residue is the 0.1 kg bogies
    for key in ("ride_quality_front_pct_g", "ride_quality_rear_pct_g"):
        assert s[key] == pytest.approx(q["ride_quality_pct_g"], rel=2e-5)
    for key in ("max_deflection_front_mm", "max_deflection_rear_mm"):
        assert s[key] == pytest.approx(q["max_deflection_mm"], rel=1e-6)
    if family != "passive":
        assert s["sensitivity_peak"] == pytest.approx(q["sensitivity_peak"], rel=1e-6)
    # every quarter-car pole is a (double: front and rear) pole of the side view; the bogies add fast ones
    side_poles = sa.vehicle.close(sa.controller).poles()
    qc_poles = qc.vehicle.close(qc.controller).poles()
    for p in qc_poles:
        assert np.sort(np.abs(side_poles - p))[1] < 1e-5 * abs(p)


def test_exact_delay_spectrum_matches_a_long_time_simulation():
    """A seeded realisation (``SideViewEvaluator.simulate``): the track velocity white and held over Δt, each
    wheelset the same sequence shifted by its delay (whole steps), the loop stepped exactly. Its variance must
    agree with the held input's expected ∫ S₀ sinc²(fΔt) |Σ_j H_j e^{−jωτ_j}|² df within 4 standard errors
    (batch means over 40 blocks), and with the exact white-noise value within that plus the hold's effect."""
    v = SideView(series_damper=False)
    ev = SideViewEvaluator(v, SideViewScenario(speed=50.0))
    run = ev.simulate(None, seed=20261221, duration_s=3000.0, dt_s=2.5e-3, outputs=("accel_centre", "accel_front"))
    dt = run["dt"]
    assert run["lags"] * dt * 50.0 == pytest.approx(v.wheelset_positions[0] - v.wheelset_positions, abs=1e-9)
    for out in ("accel_centre", "accel_front"):
        y = run[out][int(20 / dt):]                                   # drop the start-up transient
        bvar = (y[: len(y) // 40 * 40].reshape(40, -1) ** 2).mean(axis=1)
        sim, se = bvar.mean(), bvar.std(ddof=1) / math.sqrt(40)
        expected, white = run["expected_var"][out], run["white_var"][out]
        assert abs(sim - expected) < 4 * se, (out, sim, expected, se)
        assert abs(sim - white) < 4 * se + abs(expected - white), (out, sim, white, se)
        assert abs(expected / white - 1) < 2e-3                        # the hold costs < 0.2 % of the variance


# ---------------------------------------------------------------------------------------------------- kernel
@st.composite
def _stable_systems(draw):
    n = draw(st.integers(2, 6))
    seed = draw(st.integers(0, 2 ** 31 - 1))
    rng = np.random.default_rng(seed)
    Q = rng.standard_normal((n, n))
    A = Q - (np.max(np.linalg.eigvals(Q).real) + draw(st.floats(0.05, 3.0))) * np.eye(n)
    B = rng.standard_normal((n, 3))
    C = rng.standard_normal((2, n))
    tau = np.sort(np.array(draw(st.lists(st.floats(0.0, 2.0), min_size=3, max_size=3))))
    return A, B, C, tau


@settings(max_examples=40, deadline=None)
@given(_stable_systems())
def test_modal_delayed_variance_equals_lyapunov_reference(system):
    A, B, C, tau = system
    fast, modal = delayed_variances(A, B, C, tau)
    ref = delayed_variance_lyapunov(A, B, C, tau)
    assert np.all(fast >= -1e-9 * np.abs(ref).max())
    assert fast == pytest.approx(ref, rel=1e-6, abs=1e-9 * np.abs(ref).max())


@settings(max_examples=30, deadline=None)
@given(_stable_systems())
def test_delayed_variance_from_the_callers_decomposition(system):
    """The batched side view hands its loop's balanced eigendecomposition over (``eigen``): the same variances as
    the function's own (scipy-balanced) one, to rounding."""
    from railtune.lti.batched import modal_batch

    A, B, C, tau = system
    own, _ = delayed_variances(A[None], B[None], C[None], tau)
    given_, modal = delayed_variances(A[None], B[None], C[None], tau, eigen=modal_batch(A[None]))
    assert given_ == pytest.approx(own, rel=1e-8, abs=1e-10 * np.abs(own).max())
    with pytest.raises(ParameterError, match="eigen"):
        delayed_variances(A[None], B[None], C[None], tau, eigen=modal_batch(np.stack([A, A])))


def test_delayed_variance_zero_delays_is_h2_of_the_summed_input():
    from railtune.lti import StateSpace, h2_norm

    v = SideView()
    sys = v.passive().select(outputs=["accel_centre"])
    var, _ = delayed_variances(sys.A, sys.B, sys.C, np.zeros(4))
    summed = StateSpace(sys.A, sys.B.sum(axis=1, keepdims=True), sys.C, np.zeros((1, 1)))
    assert var[0] == pytest.approx(h2_norm(summed) ** 2, rel=1e-9)


def test_delayed_knots_are_the_shifted_profile():
    t, u = delayed_knots(np.array([0.0, 1.1]), np.array([[0.0], [0.55]]), np.array([0.0, 0.5, 2.0]))
    assert t.tolist() == [0.0, 0.5, 1.1, 1.6, 2.0, 3.1]
    assert u[:, 1].tolist() == pytest.approx([0.0, 0.0, 0.3, 0.55, 0.55, 0.55])
    assert u[:, 2].tolist() == pytest.approx([0.0, 0.0, 0.0, 0.0, 0.0, 0.55])


# ---------------------------------------------------------------------------------------------------- evaluator
def test_modal_skyhook_with_matched_gains_is_local_skyhook():
    v = SideView()
    local = SideViewEvaluator(v).assess(make_controller("skyhook", {"c_t": 190e3})).as_dict()
    modal = SideViewEvaluator(v).assess(make_controller("modal-skyhook", {"c_z": 380e3, "c_theta": 380e3 * 9.5 ** 2},
                                                        vehicle=v)).as_dict()
    for k in SIDE_VIEW_METRIC_KEYS:
        if k != "stable":
            assert modal[k] == pytest.approx(local[k], rel=1e-8), k


def test_bending_psd_parts_add_up_and_the_bending_rms_is_its_integral():
    ev = SideViewEvaluator(SideView())
    c = make_controller("skyhook", {"c_t": 190e3})
    f = np.linspace(0.01, 100, 200_001)
    psd = ev.psd(c, f, "centre")
    total = np.trapezoid(psd["total"], f)
    m = ev.assess(c).as_dict()
    assert math.sqrt(total) / 9.81 * 100 == pytest.approx(m["ride_quality_pct_g"], rel=2e-3)
    bend = math.sqrt(np.trapezoid(psd["bending"], f)) / 9.81 * 100
    assert bend == pytest.approx(m["ride_quality_bending_pct_g"], rel=2e-3)
    peak = f[np.argmax(psd["bending"])]
    assert 7.0 < peak < 11.0                               # body bending near the bogie bounce (reference §1)
    front = ev.psd(c, f[::100], "front")
    assert front["total"] == pytest.approx(ev.psd(c, f[::100], 9.5)["total"], rel=1e-12)


def test_weighted_ride_quality_is_lower_and_exact_matches_band():
    v = SideView()
    c = make_controller("skyhook", {"c_t": 190e3})
    wb = _rq(v, c, weighting="en12299_wb")
    wb_band = _rq(v, c, weighting="en12299_wb", rq_band="0.01:200")
    assert np.all(wb < _rq(v, c))
    assert wb == pytest.approx(wb_band, rel=2e-3)


def test_unstable_design_is_infeasible_with_null_metrics():
    ev = SideViewEvaluator()                    # a skyhook of the wrong sign: negative damping
    m = ev.assess(_neg_skyhook()).as_dict()
    assert m["stable"] is False
    assert all(v is None for k, v in m.items() if k != "stable")
    assert ev.evaluate(_neg_skyhook()) is None


def _neg_skyhook():
    from railtune.controllers.skyhook import PureSkyhook

    class Negative(PureSkyhook):
        def state_space(self):
            ss = super().state_space()
            return type(ss)(ss.A, ss.B, -ss.C, -ss.D, ss.inputs, ss.outputs, ss.states)

    return Negative(c_t=2e6)


def test_cli_assess_side_view_json_keys(capsys):
    code = main(["assess", "side-view", "--controller", "self-zero-skyhook", "--set", "c_t=79.61e3", "w_fc=1.59",
                 "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert list(out)[:len(SIDE_VIEW_METRIC_KEYS)] == list(SIDE_VIEW_METRIC_KEYS)
    assert out["stable"] is True
    assert all(isinstance(out[k], float) and math.isfinite(out[k]) for k in SIDE_VIEW_METRIC_KEYS if k != "stable")
    assert out["max_deflection_mm"] == max(out["max_deflection_front_mm"], out["max_deflection_rear_mm"])


def test_parameter_sets_and_options():
    a = assessment("side-view", "passive", {"parameter_set": "hindawi-2014-trailer", "f_b": 8.0})
    assert a.vehicle.m_c == 4.4e4 and a.vehicle.f_b == 8.0 and a.vehicle.series_damper is False
    assert SideView().bending_stiffness_EI == pytest.approx(3.94e9, rel=2e-3)   # reference §1: 10 Hz ↔ 3.94e9


def test_assess_points_point_by_point_matches_assess():
    ev = SideViewEvaluator(scenario=SideViewScenario(weighting="en12299_wb"))     # a weighting: point by point
    res = ev.assess_points("skyhook", {"c_t": np.array([50e3, 190e3])})
    for i, c in enumerate((50e3, 190e3)):
        m = ev.assess(make_controller("skyhook", {"c_t": c})).as_dict()
        assert res["ride_quality_pct_g"][i] == m["ride_quality_pct_g"]
        assert bool(res["stable"][i])


# ---------------------------------------------------------------------------------------------------- batched
_BATCH_CASES = [
    ("self-zero-skyhook", {"c_t": np.array([30e3, 79.61e3, 250e3])}, {"w_fc": 1.59}),
    ("skyhook", {"c_t": np.array([50e3, 190e3]), "m_c": np.array([28e3, 40e3])}, {}),
    ("modal-skyhook", {"c_z": np.array([100e3, 380e3]), "c_theta": np.array([5e6, 34.295e6])}, {}),
    ("fo-self-zero-skyhook", {"k_t": np.array([100e3, 190e3])},
     {"n": 0.71, "w_fc": 2.02, "zeta": 0.62, "approx": "oustaloup"}),
]


@pytest.mark.parametrize("family, cols, fixed", _BATCH_CASES, ids=[c[0] for c in _BATCH_CASES])
def test_batched_points_equal_single_points(family, cols, fixed):
    """The batched evaluation (arrays, multi-input peak search, batched ‖S‖∞) against the single point: equal to
    1e-9 relative; the margins are single-point metrics (NaN in the batch)."""
    ev = SideViewEvaluator()
    res = ev.assess_points(family, cols, fixed)
    n = len(next(iter(cols.values())))
    for i in range(n):
        veh = {k: float(v[i]) for k, v in cols.items() if k == "m_c"}
        point = SideViewEvaluator(ev.vehicle.replace(**veh)) if veh else ev
        c = make_controller(family, {**fixed, **{k: float(v[i]) for k, v in cols.items() if k != "m_c"}},
                            vehicle=point.vehicle)
        single = point.assess(c).as_dict()
        assert bool(res["stable"][i]) is single["stable"]
        for k, v in single.items():
            if k == "stable" or v is None:
                continue
            if k in ("gain_margin_db", "phase_margin_deg", "disk_margin_alpha", "disk_margin_multiloop_alpha",
                     "complementary_sensitivity_peak", "control_sensitivity_peak"):
                assert np.isnan(res[k][i])
                continue
            assert res[k][i] == pytest.approx(v, rel=1e-9, abs=1e-12), k


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), nk=st.integers(0, 4), spread=st.floats(0.0, 6.0))
def test_batched_controller_response_equals_the_statespace_one(seed, nk, spread):
    """K(jω) of stacked SISO realisations (the two-state adjugate, the general solve, a static gain) against
    StateSpace.freqresp per point, on badly scaled systems."""
    from railtune.lti import StateSpace
    from railtune.metrics.batch_side_view import siso_freqresp_batch

    rng = np.random.default_rng(seed)
    M, W = 3, 7
    scale = 10.0 ** rng.uniform(-spread / 2, spread / 2, (M, nk))
    A = rng.standard_normal((M, nk, nk)) * scale[:, :, None] / scale[:, None, :] - 2.0 * np.eye(nk)
    B, C, D = rng.standard_normal((M, nk)), rng.standard_normal((M, nk)), rng.standard_normal(M)
    w = 10.0 ** rng.uniform(-2, 3, (M, W))
    K = siso_freqresp_batch(A, B, C, D, w)
    for i in range(M):
        ref = StateSpace(A[i], B[i][:, None], C[i][None, :], [[D[i]]]).freqresp(w[i])[:, 0, 0]
        np.testing.assert_allclose(K[i], ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())


class _TwoLocalSkyhooks:
    """A dynamic 2 × 2 controller: the self-zero skyhook at each bogie as one two-channel K (no family has one)."""

    is_rational = True

    def __init__(self, **params: float) -> None:
        self.K = make_controller("self-zero-skyhook", params).state_space()

    def mimo_state_space(self):
        from railtune.lti import StateSpace

        K, z = self.K, np.zeros_like(self.K.A)
        return StateSpace(np.block([[K.A, z], [z, K.A]]), np.block([[K.B, 0 * K.B], [0 * K.B, K.B]]),
                          np.block([[K.C, 0 * K.C], [0 * K.C, K.C]]), np.eye(2) * K.D[0, 0],
                          ("zm_ddot_front", "zm_ddot_rear"), ("f_a_front", "f_a_rear"))


def test_a_dynamic_controller_matrix_is_assessed_as_its_local_twin():
    """A dynamic 2 × 2 K (its loops assembled, never read as a gain matrix) gives the metrics of the same local
    skyhook, single point and batched (the batch hands such a K back to the point-by-point path)."""
    from railtune.metrics.batch_side_view import assess_side_view_batch

    params = {"c_t": 79.61e3, "w_fc": 1.59, "zeta": 0.707}
    ev = SideViewEvaluator()
    local = ev.assess(make_controller("self-zero-skyhook", params)).as_dict()
    matrix = ev.assess(_TwoLocalSkyhooks(**params)).as_dict()
    for k in ("ride_quality_pct_g", "max_deflection_mm", "sensitivity_peak", "gain_margin_db", "min_damping_pct"):
        assert matrix[k] == pytest.approx(local[k], rel=1e-9), k
    assert assess_side_view_batch([ev.vehicle], [_TwoLocalSkyhooks(**params)], ev.scenario,
                                  ("sensitivity_peak", "stable")) is None


def test_batched_realisations_check_every_column_as_a_single_point_would():
    """The batch from a family's stacked realisation builds no controller per point, so each column is checked at
    once: the first bad value is the single point's error, naming the parameter, the value and the range."""
    ev = SideViewEvaluator()
    with pytest.raises(ParameterError) as single:
        make_controller("self-zero-skyhook", {"c_t": -1.0, "w_fc": 1.59})
    with pytest.raises(ParameterError) as batch:
        ev.assess_points("self-zero-skyhook", {"c_t": np.array([79.61e3, -1.0, -2.0])}, {"w_fc": 1.59})
    assert str(batch.value) == str(single.value) and "c_t" in str(batch.value) and "-1" in str(batch.value)
    with pytest.raises(ParameterError, match="zeta"):
        ev.assess_points("self-zero-skyhook", {"zeta": np.array([0.7, np.nan])}, {"w_fc": 1.59})
    with pytest.raises(ParameterError, match="w_fc"):
        ev.assess_points("self-zero-skyhook", {"c_t": np.array([1e5])}, {"w_fc": -1.0})
    # the first bad point across the columns, as point by point: zeta of point 1 before c_t of point 2
    with pytest.raises(ParameterError, match="zeta=nan"):
        ev.assess_points("self-zero-skyhook", {"c_t": np.array([1e5, 1e5, -1.0]), "zeta": np.array([0.7, np.nan, 0.7])},
                         {"w_fc": 1.59})
    with pytest.raises(ParameterError, match="columns.*one length"):
        ev.assess_points("self-zero-skyhook", {"c_t": np.array([1e5, 2e5]), "zeta": np.array([0.7])}, {"w_fc": 1.59})


@pytest.mark.parametrize("family, cols, fixed", _BATCH_CASES[:3], ids=[c[0] for c in _BATCH_CASES[:3]])
def test_batched_blocks_do_not_change_values(family, cols, fixed, monkeypatch):
    """The per-point stages go in blocks of BLOCK_POINTS points (memory: the allocator reuses small stacks); with
    blocks of 2 (an unstable point and a repeated vehicle mixed in) every metric equals the one-block batch to
    rounding (the ‖S‖∞ search spans all points in both)."""
    from railtune.metrics import batch_side_view

    cols = {k: np.concatenate([v, v[::-1], v[:1]]) for k, v in cols.items()}
    if family == "self-zero-skyhook":
        cols["c_t"][-1] = 5e6          # unstable at ζ 0.05
        fixed = {**fixed, "zeta": 0.05}
    one = SideViewEvaluator().assess_points(family, cols, fixed)
    monkeypatch.setattr(batch_side_view, "BLOCK_POINTS", 2)
    blocks = SideViewEvaluator().assess_points(family, cols, fixed)
    assert blocks["stable"].tolist() == one["stable"].tolist()
    if family == "self-zero-skyhook":
        assert not one["stable"][-1] and one["stable"][0]
    for k, v in one.items():
        if k != "stable" and np.asarray(v).dtype.kind == "f":
            np.testing.assert_allclose(blocks[k], v, rtol=1e-14, atol=0.0, equal_nan=True, err_msg=k)


def test_batched_marks_unstable_points():
    ev = SideViewEvaluator()
    res = ev.assess_points("self-zero-skyhook", {"c_t": np.array([79.61e3, 5e6])}, {"w_fc": 1.59, "zeta": 0.05})
    single = [ev.assess(make_controller("self-zero-skyhook", {"c_t": c, "w_fc": 1.59, "zeta": 0.05})).stable
              for c in (79.61e3, 5e6)]
    assert res["stable"].tolist() == single
    for i, ok in enumerate(single):
        assert np.isnan(res["ride_quality_pct_g"][i]) != ok


def test_multi_input_batched_peak_matches_single_point():
    from railtune.lti import peak_abs_output
    from railtune.lti.batched import peak_abs_output_batch
    from railtune.lti.statespace import StateSpace

    rng = np.random.default_rng(7)
    n, m = 5, 3
    As, Bs, Cs, Ds = [], [], [], []
    for _ in range(4):
        Q = rng.standard_normal((n, n))
        As.append(Q - (np.max(np.linalg.eigvals(Q).real) + 0.3) * np.eye(n))
        Bs.append(rng.standard_normal((n, m)))
        Cs.append(rng.standard_normal(n))
        Ds.append(rng.standard_normal(m) * 0.1)
    t, u = delayed_knots(np.array([0.0, 1.0, 2.5]), np.array([[0.0], [1.0], [-0.5]]), np.array([0.0, 0.3, 1.7]))
    res = peak_abs_output_batch(np.stack(As), np.stack(Bs), np.stack(Cs), np.stack(Ds), t, u)
    for i in range(4):
        ref = peak_abs_output(StateSpace(As[i], Bs[i], Cs[i][None, :], Ds[i][None, :]), t, u, 0).peak
        assert res.peak[i] == pytest.approx(ref, rel=1e-9)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), points=st.integers(1, 6), n=st.integers(2, 8), knots=st.integers(2, 5))
def test_batched_peak_sampled_in_one_stack_equals_group_by_group(seed, points, n, knots):
    """The finite segments' samples of a few points go in one padded stack (one point's delayed wheelset knots),
    of many points group by group: bit for bit the same peak search either way."""
    from unittest import mock

    import railtune.lti.batched.peak as peak

    rng = np.random.default_rng(seed)
    As, Bs, Cs = [], [], []
    for _ in range(points):
        Q = rng.standard_normal((n, n)) * 10.0 ** rng.uniform(-1, 2)
        As.append(Q - (np.max(np.linalg.eigvals(Q).real) + rng.uniform(0.05, 3.0)) * np.eye(n))
        Bs.append(rng.standard_normal((n, 3)))
        Cs.append(rng.standard_normal(n))
    t0 = np.cumsum(rng.uniform(0.05, 1.0, knots))
    t, u = delayed_knots(t0, rng.standard_normal((knots, 1)), np.sort(rng.uniform(0.0, 0.5, 3)))
    runs = []
    for budget in (0, 10 ** 12):
        with mock.patch.object(peak, "STACK_BUDGET", budget):
            runs.append(peak.peak_abs_output_batch(np.stack(As), np.stack(Bs), np.stack(Cs), None, t, u))
    for field in ("peak", "time", "final_value", "horizon", "method"):
        np.testing.assert_array_equal(getattr(runs[0], field), getattr(runs[1], field))


def test_cli_sweep_side_view(tmp_path):
    out = tmp_path / "sv"
    code = main(["sweep", "side-view", "--controller", "self-zero-skyhook", "--set", "w_fc=1.59", "--grid",
                 "c_t=5e4:1.5e5:3", "--grid", "zeta=0.5:0.9:2", "--out", str(out)])
    assert code == 0
    lines = (out / "sweep.csv").read_text().splitlines()
    header = lines[0].split(",")
    assert header[:2] == ["c_t", "zeta"] and header[2:2 + len(SIDE_VIEW_METRIC_KEYS)] == list(SIDE_VIEW_METRIC_KEYS)
    assert len(lines) == 1 + 6
    row = dict(zip(header, lines[1].split(",")))
    single = assessment("side-view", "self-zero-skyhook", {"w_fc": 1.59, "c_t": 5e4, "zeta": 0.5}).assess().as_dict()
    assert float(row["ride_quality_pct_g"]) == pytest.approx(single["ride_quality_pct_g"], rel=1e-9)
    assert (out / "sweep.png").exists()


# ---------------------------------------------------------------------------------------------------- study files
def test_side_view_study_file_runs(tmp_path):
    from pathlib import Path

    import pandas as pd

    from railtune.studies.files import load_study, run_study

    path = Path(__file__).resolve().parents[1] / "examples" / "studies" / "side-view-self-zero-skyhook.toml"
    study = load_study(path)
    assert study.kind == "side-view" and study.config["vehicle"]["m_c"] == 32e3
    run_study(study, tmp_path, quick=True)
    out = tmp_path / study.name
    a = pd.read_csv(out / "tables" / "assessment.csv").set_index("scheme")
    assert list(a.index) == ["passive", "controller", "design"]
    assert a.loc["design", "max_deflection_front_mm"] <= 60.0 + 1e-6
    assert a.loc["design", "max_deflection_rear_mm"] <= 60.0 + 1e-6
    assert a.loc["design", "ride_quality_pct_g"] < a.loc["controller", "ride_quality_pct_g"]
    # the assessment is the evaluator's (the same numbers as railtune assess side-view)
    single = assessment("side-view", "self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59}).assess().as_dict()
    assert a.loc["controller", "ride_quality_rear_pct_g"] == pytest.approx(single["ride_quality_rear_pct_g"],
                                                                          rel=1e-9)
    sweep = pd.read_csv(out / "tables" / "sweep.csv")
    assert {"ride_quality_front_pct_g", "max_deflection_rear_mm"} <= set(sweep.columns)
    rob = pd.read_csv(out / "tables" / "robustness.csv")
    assert {"m_c", "k_s", "max_deflection_front_mm"} <= set(rob.columns)
    assert (out / "figures" / "sweep.png").exists() and (out / "report.html").exists()


def test_side_view_study_file_problems_reported_together():
    from railtune.studies.files import StudyFileError, parse_study

    text = """[study]\nname = "bad"\nkind = "side-view"\n[vehicle]\nparameter_set = "nope"\nm_c = -1\n
[track]\nweighting = "wz"\n[controller]\nfamily = "pid"\n"""
    with pytest.raises(StudyFileError) as info:
        parse_study(text)
    paths = {p.path for p in info.value.problems}
    assert {"vehicle.parameter_set", "vehicle.m_c", "track.weighting", "controller.family"} <= paths
    with pytest.raises(StudyFileError) as info:
        parse_study("""[study]\nname = "b"\nkind = "side-view"\n[vehicle]\nl_c = 20.0\n[controller]\n"""
                    """family = "skyhook"\n""")
    assert [p.path for p in info.value.problems] == ["vehicle.l_c"]


# ---------------------------------------------------------------------------------------------------- exact fractional
def test_exact_path_equals_the_rational_path_at_integer_order():
    """fo-integrator-skyhook with n = 1 is K = k_t s/(s² + 2ζω s + ω²), the self-zero skyhook: the exact machinery
    (argument principle, quadrature, exact loops, Newton poles) against Lyapunov / eigenvalues / state space."""
    ev = SideViewEvaluator()
    exact = ev.assess(make_controller("fo-integrator-skyhook", {"k_t": 79.61e3, "n": 1.0, "w_fc": 1.59,
                                                                "zeta": 0.707})).as_dict()
    rational = ev.assess(make_controller("self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59})).as_dict()
    err = exact["ride_quality_abs_error_pct_g"]
    assert 0 < err < 1e-6
    for k in RQ:
        assert abs(exact[k] - rational[k]) <= err, k                 # within the stated error estimate
    for k in ("max_deflection_front_mm", "max_deflection_rear_mm", "min_damping_pct", "sensitivity_peak",
              "gain_margin_db", "phase_margin_deg", "disk_margin_alpha", "actuator_force_rms_kn"):
        assert exact[k] == pytest.approx(rational[k], rel=1e-8), k


@pytest.mark.parametrize("family, params", [("fo-skyhook", {"k_t": 42286.7, "n": 1.14}),
                                            ("fo-integrator-skyhook", {"k_t": 190e3, "n": 0.8, "w_fc": 1.5})])
def test_exact_fractional_side_view_against_a_wide_band_approximant(family, params):
    """The exact evaluation against a 12th-order Oustaloup approximant on [1e-4, 1e4] rad/s (measured: ≤ 4e-4
    relative on the ride qualities, deflections, ‖S‖∞ and forces; the approximant's own error dominates)."""
    ev = SideViewEvaluator()
    exact = ev.assess(make_controller(family, params)).as_dict()
    approx = ev.assess(make_controller(family, {**params, "approx": "oustaloup", "approx_order": 12,
                                                "band": "1e-4:1e4"})).as_dict()
    assert exact["stable"] and approx["stable"]
    for k in (*RQ, "max_deflection_front_mm", "max_deflection_rear_mm", "sensitivity_peak", "actuator_force_rms_kn"):
        assert exact[k] == pytest.approx(approx[k], rel=2e-3), k
    # the damping: Newton-refined exact poles against the approximant loop's eigenvalues (measured 0.2 % apart
    # for fo-skyhook: the approximant's phase error moves the lightly damped poles)
    assert exact["min_damping_pct"] == pytest.approx(approx["min_damping_pct"], rel=5e-3)
    assert exact["max_deflection_abs_error_mm"] < 1e-2


def test_exact_fractional_integrator_above_first_order_has_unbounded_deflections():
    """tpCsky with n < 1 on the side view: the force's fractional integral of the acceleration phase grows like
    t^(1/n − 1), so do both deflections (null, as on the quarter car; the approximant sequence said 34 mm ± 7.7)."""
    m = SideViewEvaluator().assess(make_controller("fo-skyhook", {"k_t": 2e4, "n": 0.9})).as_dict()
    assert m["stable"] is True and m["ride_quality_pct_g"] > 0
    assert m["max_deflection_front_mm"] is None and m["max_deflection_rear_mm"] is None
    assert m["max_deflection_mm"] is None
    bounded = SideViewEvaluator().assess(make_controller("fo-skyhook", {"k_t": 2e4, "n": 1.1})).as_dict()
    assert bounded["max_deflection_mm"] > 0


def test_exact_fractional_unstable_is_infeasible():
    from railtune.metrics.side_view_exact import ExactSideView

    ev = SideViewEvaluator()
    bad = make_controller("fo-integrator-skyhook", {"k_t": 190e3, "n": 0.8, "w_fc": 1.5, "zeta": 0.02})
    rational = make_controller("fo-integrator-skyhook", {"k_t": 190e3, "n": 0.8, "w_fc": 1.5, "zeta": 0.02,
                                                         "approx": "oustaloup", "approx_order": 12,
                                                         "band": "1e-4:1e4"})
    stable_rational = ev.assess(rational).stable
    assert stable_rational is False                  # a lightly damped HPF (ζ = 0.02): two unstable pairs
    assert ev.assess(bad).stable is stable_rational
    assert ExactSideView(ev, bad).rhp_zeros() == 4
    assert (ExactSideView(ev, bad).rhp_zeros() == 0) is stable_rational


def test_side_view_comparison_study(tmp_path):
    """examples/studies/side-view-fo-skyhook.toml (quick: one start, five trade-off points): every scheme on the
    quarter car and on the side view, each optimum within 60 mm (both bogies on the side view), improvements
    over passive reported, the model-check scorecard all passing."""
    from pathlib import Path

    import pandas as pd

    from railtune.studies.files import load_study, run_study

    path = Path(__file__).resolve().parents[1] / "examples" / "studies" / "side-view-fo-skyhook.toml"
    study = load_study(path)
    run_study(study, tmp_path, quick=True)
    out = tmp_path / study.name
    table = pd.read_csv(out / "tables" / "comparison.csv").set_index("scheme")
    assert list(table.index) == ["pCsky", "iCsky (optim.-B)", "tpCsky", "tiCsky", "tifCsky"]
    assert (table["quarter car: max deflection [mm]"] <= 60.0 + 1e-3).all()
    for text in table["side view: max deflection front/rear [mm]"]:
        assert max(float(x) for x in text.split("/")) <= 60.0 + 1e-2
    for col in ("quarter car: improvement [%]", "side view: improvement centre [%]"):
        assert ((table[col] > 0) & (table[col] < 100)).all()
    curves = pd.read_csv(out / "tables" / "trade_off.csv")
    assert set(curves["vehicle"]) == {"quarter car", "side view"} and len(curves) == 2 * 5 * 5
    assert (out / "figures" / "trade_off.png").exists()
    report = (out / "report.md").read_text()
    assert "Model checks" in report and "Quarter car vs side view" in report
    assert "| False |" not in report.split("## Model checks")[1].split("##")[0]
