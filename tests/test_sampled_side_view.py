"""The sampled-data side view (issue 17, item 2, on issue 13's vehicle): the frequency-domain alias sum against an
independent time-domain Lyapunov solution (and the quarter car's), the limit f_s → ∞ against the continuous
evaluator, unstable loops null, bad input by name, the CLI."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

from railtune.cli.main import main
from railtune.controllers.registry import make_controller
from railtune.errors import ParameterError
from railtune.implementation.digital import SampleRateWarning
from railtune.implementation.harmonic import (
    HybridLoop,
    harmonic_power,
    hold_rule,
    output_psd,
    sampled_n_mv,
    tau_nodes,
)
from railtune.implementation.sampled import (
    gauss_legendre_01,
    hold_gain,
    interval_gramian,
    ride_variance,
    sampled_loop,
    steady_covariance,
    white_track,
)
from railtune.implementation.sampled_side_view import (
    _powers,
    assess_sampled_side_view,
    floor_rms,
    sampled_side_view_loop,
    sampled_side_view_metrics,
)
from railtune.lti.quadrature import gauss_legendre_panels
from railtune.lti.timeresp import zoh_matrices
from railtune.metrics.quarter_car_evaluator import VerticalEvaluator
from railtune.metrics.side_view import SIDE_VIEW_COMFORT_KEYS, SideViewEvaluator, SideViewScenario
from railtune.models import QuarterCar
from railtune.models.side_view import ModalSkyhook, SideView


def _lyapunov_rms(loop, S0: float, order: int = 24) -> np.ndarray:
    """σ of the four floor accelerations and the two forces of the sampled loop when every wheelset sees the same
    white velocity at once (all delays 0): the time-averaged variance from the steady covariance at the instants
    (discrete Lyapunov, exact per-step noise by Van Loan) and Gauss–Legendre over the hold interval — the
    time-domain route, nothing shared with the alias sum but the loop matrices."""
    A, n, T = loop.A, loop.A.shape[0], loop.T
    bw = loop.Bw.sum(axis=1, keepdims=True)                     # one white velocity at all four wheelsets
    BWB = (S0 / 2.0) * bw @ bw.T
    N = loop.Abig.shape[0]
    G = np.zeros((N, N))
    G[:n, :n] = interval_gramian(A, BWB, T)
    Sigma = steady_covariance(loop.Abig, G)
    Cz, Dz = loop.Cz, loop.Dz
    x, w = gauss_legendre_01(order)
    var = np.zeros(Cz.shape[0])
    for xi, wi in zip(x, w):
        tau = xi * T
        E, Gt = zoh_matrices(A, loop.Bu, tau)
        M = (Cz @ Gt + Dz) @ loop.F
        M[:, :n] += Cz @ E
        var += wi * (np.einsum("ri,ij,rj->r", M, Sigma, M) + np.einsum("ri,ij,rj->r", Cz,
                                                                           interval_gramian(A, BWB, tau), Cz))
    force = np.einsum("ri,ij,rj->r", loop.F, Sigma, loop.F)        # the held force: its samples' variance
    return np.sqrt(np.concatenate([var, force]))


@pytest.mark.parametrize("family, params, fs, delay, aa_hz", [
    ("skyhook", {"c_t": 1.9e5}, 100.0, 1, 0.0),
    ("self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59}, 200.0, 0, 60.0),
    ("modal", {}, 50.0, 0, 0.0),
    # f_s divides the band's top: a slow Oustaloup pole's alias peaks right there (the force's tail must not
    # read it as the envelope: it did, +2e-3)
    ("fo-skyhook", {"approx": "oustaloup"}, 100.0, 0, 0.0),
])
def test_alias_sum_matches_the_time_domain_lyapunov_solution(family, params, fs, delay, aa_hz):
    """With the wheelset delays set to 0 (one white input) the ride quality at the three floor points, the bending
    part and the forces' r.m.s. from the closed-form alias sum equal the discrete-Lyapunov solution to 1e-7
    relative (the quadrature's stated error is ~1e-8 %g; the forces 5e-7), and the stated error covers the
    difference."""
    ev = SideViewEvaluator()
    ev.delays = np.zeros(4)
    ctrl = ModalSkyhook() if family == "modal" else make_controller(family, params)
    loop = sampled_side_view_loop(ev, ctrl, fs, delay=delay, aa_hz=aa_hz)
    assert loop.stable()
    sigma, err = floor_rms(loop, ev)
    ref = _lyapunov_rms(loop, ev.psd_level)
    assert sigma[:4] == pytest.approx(ref[:4], rel=1e-7)
    # the forces 5e-7: above the band a slow controller pole's aliases (narrow peaks at l f_s) lie outside the
    # tail's f⁻⁴ envelope (tpCsky at 100 Hz: 1.8e-7 measured; 1e-9 for the others)
    assert sigma[4:] == pytest.approx(ref[4:], rel=5e-7)
    assert np.max(np.abs(sigma[:3] - ref[:3])) <= err + 1e-12


@pytest.mark.parametrize("family, params, fs, delay, aa_hz", [
    ("skyhook", {"c_t": 1.9e5}, 50.0, 1, 20.0),
    ("fo-skyhook", {"approx": "oustaloup"}, 500.0, 1, 0.0),
])
def test_alias_sum_matches_the_quarter_cars_lyapunov_ride_quality(family, params, fs, delay, aa_hz):
    """:func:`harmonic_power` on the quarter car (one input, no delay) integrated over 1e-8 Hz … 20 f_s with its
    f⁻² tail (the quarter car's body acceleration from track velocity falls as 1/f) equals the vertical sampled
    loop's Lyapunov ride variance (:func:`ride_variance`) to 1e-7."""
    qc = QuarterCar()
    ctrl = make_controller(family, params)
    loop = sampled_loop(qc, ctrl, fs, delay=delay, aa_hz=aa_hz)
    S0 = white_track(qc, VerticalEvaluator(qc).irregularity).velocity_psd_level
    ref = ride_variance(loop, S0 / 2.0, 24)
    hi = 20.0 * fs                      # [Hz]: the f⁻² tail's asymptote holds from there on
    nodes = tau_nodes(fs, hi)
    hybrid = HybridLoop(loop.A, loop.Bu, loop.Abig, loop.F[None], loop.Cz[:1], loop.Dzu[:1], fs)

    def power(f: np.ndarray) -> np.ndarray:
        w = 2 * np.pi * f
        b = np.broadcast_to(loop.Bw[:, 0].astype(complex), (len(w), loop.A.shape[0]))
        return harmonic_power(hybrid, w, b, nodes)[0][:, 0]

    edges = np.unique(np.concatenate([np.geomspace(1e-8, hi, 2001), np.arange(0.05, 200.0, 0.05)]))
    f, wq = gauss_legendre_panels(edges, 20)
    value = S0 * (np.sum(wq * power(f)) + power(np.array([hi]))[0] * hi)
    assert value == pytest.approx(ref, rel=1e-7)


def test_tends_to_the_continuous_design_as_the_rate_grows():
    """Every metric of the sampled side view approaches the continuous evaluator's as f_s grows (ZOH: the error
    falls like T), at 10 kHz within 0.1 % (the margins' loop-at-a-time ‖S‖∞ within 0.2 %)."""
    ev = SideViewEvaluator()
    ctrl = make_controller("self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59})
    cont = ev.assess(ctrl).as_dict()
    keys = ("ride_quality_pct_g", "ride_quality_front_pct_g", "ride_quality_rear_pct_g", "ride_quality_bending_pct_g",
            "actuator_force_rms_kn", "min_damping_pct", "phase_margin_deg", "disk_margin_multiloop_alpha")
    gaps = []
    for fs in (200.0, 10000.0):
        s = sampled_side_view_metrics(ev, ctrl, fs, only=("rq", "loop"))
        gaps.append({k: abs(s[k] / cont[k] - 1.0) for k in keys})
    for k in keys:
        assert gaps[1][k] < gaps[0][k] and gaps[1][k] < 1e-3, (k, gaps)
    s = sampled_side_view_metrics(ev, ctrl, 10000.0, only=("loop",))
    assert s["sensitivity_peak"] == pytest.approx(cont["sensitivity_peak"], rel=2e-3)
    d = sampled_side_view_metrics(ev, ctrl, 2000.0, only=("deflection",))
    for k in ("max_deflection_front_mm", "max_deflection_rear_mm"):
        assert d[k] == pytest.approx(cont[k], rel=2e-3), k


def test_the_delays_shape_the_sampled_ride_quality():
    """The exact wheelset delays matter: the centre ride quality with them differs from the one of the same loop
    with every wheelset seeing the track at once (wheelbase filtering), for the sampled loop as for the
    continuous one, and by a similar factor (within 2 %)."""
    ctrl = make_controller("skyhook", {"c_t": 1.9e5})
    ev, ev0 = SideViewEvaluator(), SideViewEvaluator()
    ev0.delays = np.zeros(4)
    s, s0 = (sampled_side_view_metrics(e, ctrl, 500.0, only=("rq",))["ride_quality_pct_g"] for e in (ev, ev0))
    sigma0 = _lyapunov_rms(sampled_side_view_loop(ev0, ctrl, 500.0), ev0.psd_level)[0]
    assert s0 == pytest.approx(100 * sigma0 / 9.81, rel=1e-6)
    assert abs(s / s0 - 1.0) > 0.05
    loop_c = SideView().close(ctrl)
    rq_c = ev.ride_quality(loop_c, ("ride_quality_pct_g",))[0]["ride_quality_pct_g"]
    rq_c0 = ev0.ride_quality(loop_c, ("ride_quality_pct_g",))[0]["ride_quality_pct_g"]
    assert s / s0 == pytest.approx(rq_c / rq_c0, rel=2e-2)


def test_an_unstable_sampled_loop_is_null_not_nan():
    """A gain the continuous loop takes but 10 Hz sampling does not: ``stable`` false, every metric null."""
    ev = SideViewEvaluator()
    ctrl = make_controller("skyhook", {"c_t": 5e6})
    assert ev.assess(ctrl).stable
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SampleRateWarning)
        out = assess_sampled_side_view(ev, ctrl, 10.0).as_dict()
    assert out["stable"] is False and out["fs_hz"] == 10.0
    assert all(out[k] is None for k in ("ride_quality_pct_g", "max_deflection_front_mm", "sensitivity_peak",
                                        "actuator_force_rms_kn", "min_damping_pct"))


def test_bad_input_is_named():
    ev = SideViewEvaluator()
    ctrl = make_controller("skyhook", {"c_t": 1.9e5})
    with pytest.raises(ParameterError, match="delay=2"):
        sampled_side_view_metrics(ev, ctrl, 200.0, delay=2)
    with pytest.raises(ParameterError, match="0 for the passive vehicle"):
        sampled_side_view_metrics(ev, None, 200.0)
    with pytest.raises(ParameterError, match="rq_band"):
        sampled_side_view_metrics(SideViewEvaluator(scenario=SideViewScenario(rq_band=(0.5, 20.0))), ctrl, 200.0)
    with pytest.raises(ParameterError, match="fs=-5"):
        sampled_side_view_metrics(ev, ctrl, -5.0)


def test_weighted_ride_quality_includes_the_filter_exactly():
    """With the EN 12299 W_b weighting the filter joins the outputs' system: at 5 kHz the weighted sampled ride
    quality is within 0.2 % of the continuous weighted one, and below the unweighted sampled value."""
    ctrl = make_controller("skyhook", {"c_t": 1.9e5})
    ev_w = SideViewEvaluator(scenario=SideViewScenario(weighting="en12299_wb"))
    s_w = sampled_side_view_metrics(ev_w, ctrl, 5000.0, only=("rq",))["ride_quality_pct_g"]
    assert s_w == pytest.approx(ev_w.assess(ctrl).ride_quality_pct_g, rel=2e-3)
    assert s_w < sampled_side_view_metrics(SideViewEvaluator(), ctrl, 5000.0, only=("rq",))["ride_quality_pct_g"]


def test_cli_assess_side_view_with_a_sample_rate(capsys):
    """`railtune assess side-view … --set fs=200 delay=1 --json`: the side-view contract keys first, equal to the
    library's, then the implementation keys."""
    argv = ["assess", "side-view", "--controller", "skyhook", "--set", "c_t=1.9e5", "fs=200", "delay=1", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert list(out)[:9] == ["ride_quality_pct_g", "ride_quality_front_pct_g", "ride_quality_rear_pct_g",
                             "max_deflection_front_mm", "max_deflection_rear_mm", "min_damping_pct",
                             "sensitivity_peak", "actuator_force_rms_kn", "stable"]
    direct = assess_sampled_side_view(SideViewEvaluator(), make_controller("skyhook", {"c_t": 1.9e5}), 200.0,
                                      delay=1).as_dict()
    for k in ("ride_quality_pct_g", "max_deflection_rear_mm", "gain_margin_db", "actuator_force_rms_kn"):
        assert out[k] == pytest.approx(direct[k], rel=1e-12) and math.isfinite(out[k])
    assert out["fs_hz"] == 200.0 and out["delay"] == 1 and 0.5 < out["n_mv"] < 2.0


def test_hold_interval_nodes_are_enough():
    """The Gauss–Legendre rule over the hold interval (:func:`tau_nodes`) at the lowest rate's worst frequency
    (200 Hz at 50 Hz sampling: ωT = 25 rad) agrees with twice as many nodes to 1e-12 relative."""
    ev = SideViewEvaluator()
    loop = sampled_side_view_loop(ev, make_controller("skyhook", {"c_t": 1.9e5}), 50.0, aa_hz=20.0)
    f = np.linspace(0.1, 200.0, 97)
    nodes = tau_nodes(50.0, 200.0, loop.A)
    assert _powers(loop, None, f, hold_rule(loop.hybrid, 2 * nodes)) == pytest.approx(
        _powers(loop, None, f, hold_rule(loop.hybrid, nodes)), rel=1e-12)


def test_modal_skyhook_with_matched_gains_is_local_skyhook_sampled_too():
    """Modal skyhook with c_θ = c_z l_c² is local skyhook with c_t = c_z/2 (its docstring): the sampled loops'
    metrics agree to 1e-9 at 250 Hz with a delay — a static 2 × 2 K(z) against two copies of a discretised SISO K."""
    ev = SideViewEvaluator()
    modal = assess_sampled_side_view(ev, ModalSkyhook(), 250.0, delay=1).as_dict()
    local = assess_sampled_side_view(ev, make_controller("skyhook", {"c_t": 1.9e5}), 250.0, delay=1).as_dict()
    for k in ("ride_quality_pct_g", "ride_quality_front_pct_g", "max_deflection_rear_mm", "min_damping_pct",
              "actuator_force_rms_kn", "sensitivity_peak", "disk_margin_multiloop_alpha"):
        assert modal[k] == pytest.approx(local[k], rel=1e-9), k


def test_output_spectrum_matches_the_uniform_sampling_lemma():
    """The outputs' time-averaged PSD per output frequency (:func:`output_psd`, from the lifted harmonic response)
    equals the uniform-sampling lemma written with the open-loop responses — |g_z − G_zu H₀/T v|² S(ν) +
    |G_zu H₀/T v(ν − l ω_s)|² S summed over l ≠ 0, v = (I + K̃ P_d)⁻¹ K̃ g_y, v(−ω) = conj v(ω) — to 1e-8 on the
    damped side view (a different route to the same aliases and the bookkeeping of negative input frequencies)."""
    ev = SideViewEvaluator()
    fs, L = 40.0, 3
    loop = sampled_side_view_loop(ev, make_controller("self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59}), fs,
                                  delay=1)
    tau = loop.delays

    def direction(f: np.ndarray) -> np.ndarray:
        return np.exp(-2j * np.pi * f[:, None] * tau[None, :]) @ loop.Bw.T

    f = np.linspace(0.05, 100.0, 41)
    got = output_psd(loop.hybrid, f, direction, ev.irregularity.velocity_psd, L)
    n = loop.A.shape[0]

    def resolvent(w: np.ndarray, B: np.ndarray) -> np.ndarray:       # (jωI − A)⁻¹ B, B (len(ω), n, k)
        return np.linalg.solve(1j * w[:, None, None] * np.eye(n)[None] - loop.A[None], B)

    def v_of(w: np.ndarray) -> np.ndarray:
        gy = (loop.Cy @ resolvent(w, direction(w / (2 * np.pi))[:, :, None]))[:, :, 0]
        Kz = loop.controller_d(w)
        return np.linalg.solve(np.eye(2)[None] + Kz @ loop.plant_d(np.exp(1j * w / fs)), Kz @ gy[:, :, None])[
            :, :, 0]

    w = 2 * np.pi * f
    gz = (loop.Cz @ resolvent(w, direction(f)[:, :, None]))[:, :, 0]
    a = (loop.Cz @ resolvent(w, np.broadcast_to(loop.Bu.astype(complex), (len(w), *loop.Bu.shape)))
         + loop.Dz[None]) * hold_gain(fs)(w)[:, None, None]
    S = ev.irregularity.velocity_psd
    ref = np.abs(gz - (a @ v_of(w)[:, :, None])[:, :, 0]) ** 2 * S(f)[:, None]
    for l in [k for k in range(-L, L + 1) if k != 0]:
        wl = w - 2 * np.pi * l * fs
        v = v_of(np.abs(wl))
        v = np.where((wl < 0)[:, None], v.conj(), v)                     # v(−ω) = conj v(ω): a real loop
        ref += np.abs((a @ v[:, :, None])[:, :, 0]) ** 2 * S(np.abs(wl) / (2 * np.pi))[:, None]
    assert got == pytest.approx(ref, rel=1e-8)


def test_sampled_n_mv_tends_to_the_continuous_and_its_aliases_suffice():
    """N_MV (centre, front, rear) of the sampled side view is within 5e-4 of the continuous evaluator's at 20 kHz
    and further from it at 500 Hz; at 100 Hz two more aliases than the default move it by less than 1e-6."""
    ev = SideViewEvaluator()
    ctrl = make_controller("skyhook", {"c_t": 1.9e5})
    cont = ev.assess(ctrl, only=frozenset(SIDE_VIEW_COMFORT_KEYS)).as_dict()
    fine = sampled_side_view_metrics(ev, ctrl, 20000.0, only=("comfort",))
    coarse = sampled_side_view_metrics(ev, ctrl, 500.0, only=("comfort",))
    for k in SIDE_VIEW_COMFORT_KEYS:
        assert fine[k] == pytest.approx(cont[k], rel=5e-4), k
        assert abs(coarse[k] - cont[k]) > abs(fine[k] - cont[k]), k
    loop = sampled_side_view_loop(ev, ctrl, 100.0)
    hybrid = HybridLoop(loop.A, loop.Bu, loop.Abig, loop.F, loop.Cz[:1], loop.Dz[:1], loop.fs)

    def direction(f: np.ndarray) -> np.ndarray:
        return np.exp(-2j * np.pi * f[:, None] * loop.delays[None, :]) @ loop.Bw.T

    base = sampled_n_mv(hybrid, direction, ev.irregularity.velocity_psd)[0]
    more = sampled_n_mv(hybrid, direction, ev.irregularity.velocity_psd, aliases=1 + 2 + 2)[0]
    assert more == pytest.approx(base, rel=1e-6)


def test_an_undamped_pole_on_the_grid_is_no_trouble():
    """The active quarter car's plant has an undamped pole (no passive damper): with k_s = m (2π · 1 Hz)² it
    sits on the N_MV grid. Within NEAR_POLE of it the harmonic response comes from the block exponential: the power
    there joins the resolvent form's from just outside it (1e-6), and N_MV is finite and within 1e-3 of the
    continuous evaluator's at 5 kHz (the resolvent form raised LinAlgError there)."""
    from railtune.implementation.sampled import sampled_metrics
    from railtune.metrics.quarter_car_evaluator import VerticalEvaluator

    qc = QuarterCar(k_s=30e3 * (2 * math.pi) ** 2)
    ctrl = make_controller("skyhook", {"c_t": 79.61e3})
    loop = sampled_loop(qc, ctrl, 200.0)
    hybrid = HybridLoop(loop.A, loop.Bu, loop.Abig, loop.F[None], loop.Cz[:1], loop.Dzu[:1], 200.0)
    w0 = float(np.max(np.abs(np.linalg.eigvals(qc.state_space().A).imag)))
    w = w0 * np.array([1.0, 1.0 + 1e-8, 1.0 + 3e-6])               # on it, inside NEAR_POLE, just outside
    b = np.broadcast_to(loop.Bw[:, 0].astype(complex), (3, loop.A.shape[0]))
    p = harmonic_power(hybrid, w, b, 16)[0][:, 0]
    assert np.all(np.isfinite(p)) and p[:2] == pytest.approx(p[2], rel=1e-5)
    nmv = sampled_metrics(qc, ctrl, 5000.0, only=("n_mv",))["n_mv"]
    assert nmv == pytest.approx(VerticalEvaluator(qc).assess(ctrl, only=frozenset({"n_mv"})).n_mv, rel=1e-3)


def test_a_coloured_track_and_a_rate_dividing_the_grid_give_a_finite_n_mv():
    """ν = l f_s on the N_MV grid makes an input at 0 Hz, where a coloured spectrum (FRA) is infinite: it carries
    no floor acceleration and is left out — N_MV finite at 50 Hz on the FRA class-4 track."""
    ev = SideViewEvaluator(scenario=SideViewScenario(track="fra-class-4"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SampleRateWarning)
        out = sampled_side_view_metrics(ev, make_controller("skyhook", {"c_t": 1.9e5}), 50.0, only=("comfort",))
    assert all(math.isfinite(out[k]) and out[k] > 0 for k in SIDE_VIEW_COMFORT_KEYS)


def test_more_bad_input_is_named():
    """Modal skyhook's static gain is exact at any rate, but the rate is still checked; the duration and the
    groups too."""
    ev = SideViewEvaluator()
    for fs, fragment in ((0.0, "fs=0"), (float("nan"), "fs=nan"), (-5.0, "fs=-5"), (float("inf"), "fs=inf")):
        with pytest.raises(ParameterError, match=fragment):
            sampled_side_view_metrics(ev, ModalSkyhook(), fs)
    ctrl = make_controller("skyhook", {"c_t": 1.9e5})
    with pytest.raises(ParameterError, match="duration_s"):
        sampled_side_view_metrics(ev, ctrl, 200.0, duration_s=-1.0)
    with pytest.raises(ParameterError, match="only='ride'"):
        sampled_side_view_metrics(ev, ctrl, 200.0, only=("ride",))


def test_every_side_view_path_takes_the_channels_from_the_vehicle():
    """A controller without a ``measured`` attribute whose realisation reads ``zm_dot``: the batched kernels read
    the body velocity above each bogie as the continuous loop does (they used to assume ``zm_ddot``), and a
    controller reading another signal is refused by name (SideView.local_measurements, the one place)."""
    from railtune.errors import ParameterError
    from railtune.lti import StateSpace
    from railtune.metrics.batch_side_view import assess_side_view_batch
    from railtune.models.side_view import SideView

    class VelocityGain:
        sign_convention = "K"

        def state_space(self):
            return StateSpace.gain(1.5e5, inputs=("zm_dot",), outputs=("f_a",))

    ev = SideViewEvaluator()
    single = ev.assess(VelocityGain()).as_dict()
    keys = ("ride_quality_pct_g", "ride_quality_front_pct_g", "actuator_force_rms_kn", "stable")
    batch = assess_side_view_batch([ev.vehicle], [VelocityGain()], ev.scenario, keys)
    for k in keys[:3]:
        assert batch[k][0] == pytest.approx(single[k], rel=1e-9), k
    assert SideView().local_measurements(VelocityGain()) == ("zm_dot_front", "zm_dot_rear")

    class DeflectionGain(VelocityGain):
        measured = "zm_dot_front"          # a measurement, but one bogie's: not a local controller's signal

    with pytest.raises(ParameterError, match="measured='zm_dot_front' is invalid: expected zm_ddot or zm_dot"):
        SideView().local_measurements(DeflectionGain())
