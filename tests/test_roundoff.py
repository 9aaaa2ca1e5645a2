"""Fixed-point rounding noise carried to ride quality (issue 17): the exact sampled-data variance against the
frequency-domain form, the standard-model variance on the command, and its vanishing as the word grows."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import signal

from railtune.controllers.registry import make_controller
from railtune.implementation.digital import digital_controller
from railtune.implementation.fixedarith import fixed_point, node_variances
from railtune.implementation.roundoff import fixed_point_ride_quality, roundoff_variance, section_cascade
from railtune.implementation.sampled import sampled_loop, sampled_metrics
from railtune.models import QuarterCar


@pytest.fixture(scope="module")
def design():
    qc = QuarterCar()
    return qc, make_controller("self-zero-skyhook", {"c_t": 190e3, "w_fc": 1.0, "zeta": 0.707})


def _frequency_domain_variance(loop, digital, sources, delay: int, points: int = 20000, aliases: int = 20) -> float:
    """(1/2π)∫ (1/T)|H_zu(jω) H₀(jω)|² |S_u(e^{jωT})|² Φ_d(e^{jωT}) dω over all ω: the command's noise
    Φ_d = Σ v_i |P_i|², the input sensitivity S_u = 1/(1 + K P̃_d) of the sampled loop, the hold H₀ =
    (1 − e^{−jωT})/(jω) and the continuous force → acceleration response, folded onto one Nyquist band (midpoint
    rule: the folded integrand is periodic) with ``aliases`` copies each side, the rest of the hold's aliases in
    closed form through its feedthrough (Σ_l |H₀(j(ω + lω_s))|² = T²)."""
    T = 1.0 / digital.fs
    ws = 2.0 * math.pi * digital.fs
    w = (np.arange(points) + 0.5) / points * ws - ws / 2.0
    z = np.exp(1j * w * T)
    n = loop.n
    X = np.linalg.solve(z[:, None, None] * np.eye(n)[None] - loop.Phi[None],
                        np.broadcast_to(loop.Gam.astype(complex), (points, n, 1)))[:, :, 0]
    Pd = (X @ loop.Cy + loop.Dyu / z) * z ** (-delay)
    Su = 1.0 / (1.0 + digital.freqresp(w) * Pd)
    Phid = sum(v * np.abs(signal.sosfreqz(sos, worN=w * T)[1]) ** 2 for v, sos in sources)
    wl = w[:, None] + np.arange(-aliases, aliases + 1)[None, :] * ws
    s = 1j * wl
    cz, dz = loop.Cz[0], float(loop.Dzu[0, 0])
    Xs = np.linalg.solve(s[..., None, None] * np.eye(n) - loop.A,
                         np.broadcast_to(loop.Bu.astype(complex), s.shape + (n, 1)))[..., 0]
    H0 = (1.0 - np.exp(-s * T)) / s
    folded = np.sum(np.abs((Xs @ cz + dz) * H0) ** 2, axis=1) + dz ** 2 * (T ** 2 - np.sum(np.abs(H0) ** 2, axis=1))
    return float(np.sum(folded / T * np.abs(Su) ** 2 * Phid) * (ws / points) / (2.0 * math.pi))


def _fixed_loop(qc, ctrl, fs, delay, word, horizon_s=None, full_scale=5.0):
    dc = digital_controller(ctrl, fs, "tustin", None, legacy=qc.legacy_sign_convention)
    fp = fixed_point(dc, word, full_scale, horizon_s)
    quantised = dataclasses.replace(dc, sos=fp.sos, discrete=None)
    K, E, F = section_cascade(fp.sos)
    return fp, quantised, sampled_loop(qc, ctrl, fs, delay=delay, digital=quantised, realisation=K), E, F


@pytest.mark.parametrize("fs, delay, word", [(200.0, 0, 16), (200.0, 1, 16), (500.0, 0, 20)])
def test_rounding_variance_against_the_frequency_domain(design, fs, delay, word):
    qc, ctrl = design
    fp, quantised, loop, E, F = _fixed_loop(qc, ctrl, fs, delay, word)
    ours = roundoff_variance(loop, E, F, node_variances(fp))
    # measured 5e-12 .. 1.2e-11 (the reference needs a fine grid: the controller's slow pole is at |z| = 0.993)
    assert ours == pytest.approx(_frequency_domain_variance(loop, quantised, fp.noise_sources(), delay), rel=1e-9)


def test_a_pole_the_loop_cannot_move_is_not_stable_never_a_zero_noise():
    """tpCsky (Oustaloup N = 3) at 1 kHz in 24 bits: quantised, its slowest pole lands on z = 1, and the quarter
    car's force-to-acceleration zero at DC leaves it a closed-loop pole (|z| = 1 + 1e-11): the rounding in that
    integrator would random-walk. The result says unstable (None values), not a clamped variance; the
    frequency-domain form stays finite there only because the acceleration does not see the drift."""
    qc = QuarterCar()
    ctrl = make_controller("fo-skyhook", {"k_t": 42286.7, "n": 1.14, "approx": "oustaloup", "approx_order": 3})
    dc = digital_controller(ctrl, 1000.0, "tustin", None, legacy=qc.legacy_sign_convention)
    m = fixed_point_ride_quality(qc, ctrl, dc, fixed_point(dc, 24, 5.0, 10.0))
    assert m == {"stable": False, "ride_quality_pct_g": None, "ride_quality_quantised_pct_g": None,
                 "ride_quality_roundoff_pct_g": None}


def test_section_cascade_is_the_sections_and_its_noise_the_standard_model(design):
    """The realisation is the cascade's K(z), and its rounding inputs reach the output as the documented paths:
    the controller alone carries noise_rms² of command noise."""
    qc, ctrl = design
    dc = digital_controller(ctrl, 200.0, "tustin", None, legacy=qc.legacy_sign_convention)
    fp = fixed_point(dc, 16, 5.0)
    K, E, F = section_cascade(fp.sos)
    w = np.linspace(0.1, 600.0, 50)
    z = np.exp(1j * w / 200.0)
    ours = np.array([complex(K.C[0] @ np.linalg.solve(zz * np.eye(K.nstates) - K.A, K.B[:, 0]) + K.D[0, 0])
                     for zz in z])
    # rtol 1e-10: measured 2.6e-12 at 0.1 rad/s, next to the slow pole (|z| = 0.9965), the sums conditioned there
    np.testing.assert_allclose(ours, signal.sosfreqz(fp.sos, worN=w / 200.0)[1], rtol=1e-10)
    # open-loop output noise: Σ v_m (‖C (zI − A)⁻¹ E_m + F_m‖₂²) by the discrete Lyapunov equation
    from scipy.linalg import solve_discrete_lyapunov

    v = node_variances(fp)
    P = solve_discrete_lyapunov(K.A, (E * v) @ E.T)
    total = float(K.C[0] @ P @ K.C[0] + np.sum(F * F * v))
    assert math.sqrt(total) == pytest.approx(fp.noise_rms, rel=1e-9)


def test_sources_are_the_standard_model_of_the_command_noise(design):
    """The sources' variances through their paths sum to the command's noise_rms² (the same model, one place)."""
    qc, ctrl = design
    dc = digital_controller(ctrl, 200.0, "tustin", None, legacy=qc.legacy_sign_convention)
    fp = fixed_point(dc, 16, 5.0)
    impulse = np.zeros(20000)
    impulse[0] = 1.0
    total = sum(v * float(np.sum(signal.sosfilt(sos, impulse) ** 2)) for v, sos in fp.noise_sources())
    assert math.sqrt(total) == pytest.approx(fp.noise_rms, rel=1e-9)


def test_fixed_point_ride_quality_adds_the_noise_and_vanishes_with_the_word(design):
    qc, ctrl = design
    dc = digital_controller(ctrl, 200.0, "tustin", None, legacy=qc.legacy_sign_convention)
    floating = sampled_metrics(qc, ctrl, 200.0, only=("ride_quality_pct_g",))["ride_quality_pct_g"]
    parts = {}
    for word in (16, 18, 24, 26):                  # 28 bits and more overflow this design's 64-bit accumulators
        m = fixed_point_ride_quality(qc, ctrl, dc, fixed_point(dc, word, 5.0))
        assert m["stable"]
        assert m["ride_quality_pct_g"] ** 2 == pytest.approx(
            m["ride_quality_quantised_pct_g"] ** 2 + m["ride_quality_roundoff_pct_g"] ** 2, rel=1e-12)
        parts[word] = m
    # each bit halves the noise: 8 bits more, 256 times less (to the word-dependent scaling's rounding)
    ratio = parts[16]["ride_quality_roundoff_pct_g"] / parts[24]["ride_quality_roundoff_pct_g"]
    assert 128 < ratio < 512
    # measured: 3.03 %g at 16 bits (the noise dominates: 2.80 of it), 1.240 at 18, 1.1378 at 24 and 26 bits
    # against 1.13778 in floating point
    assert parts[26]["ride_quality_pct_g"] == pytest.approx(floating, rel=1e-5)
    assert parts[16]["ride_quality_pct_g"] > 2.0 * floating
    assert parts[16]["ride_quality_roundoff_pct_g"] > parts[18]["ride_quality_roundoff_pct_g"]


def test_cli_export_fixed_reports_the_ride_quality_with_the_rounding_noise(tmp_path, capsys, design):
    """`railtune export c --fixed W` on a vertical vehicle: the ride quality the fixed-point controller gives (note
    and manifest), equal to fixed_point_ride_quality; the tilt vehicle gets no such line."""
    import json

    from railtune.cli.main import main

    qc, ctrl = design
    argv = ["export", "c", "--model", "quarter-car", "--controller", "self-zero-skyhook", "--set", "w_fc=1",
            "--fs", "200", "--fixed", "18", "--full-scale", "5", "--out", str(tmp_path / "qc")]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "ride quality with it at 200 Hz: 1.24 %g (1.14 with the quantised coefficients alone" in out
    got = json.loads((tmp_path / "qc" / "manifest.json").read_text())["config"]["fixed"]["sampled_ride_quality"]
    dc = digital_controller(ctrl, 200.0, "tustin", None, legacy=qc.legacy_sign_convention)
    assert got == fixed_point_ride_quality(qc, ctrl, dc, fixed_point(dc, 18, 5.0))
    assert main(["export", "c", "--model", "tilt", "--controller", "table4", "--set", "row=CF8", "--fs", "500",
                 "--fixed", "20", "--horizon-s", "60", "--out", str(tmp_path / "tilt")]) == 0
    assert "ride quality with it" not in capsys.readouterr().out


def test_smallest_arithmetic_word_is_the_smallest(design):
    from railtune.implementation.roundoff import smallest_arithmetic_word

    qc, ctrl = design
    dc = digital_controller(ctrl, 200.0, "tustin", None, legacy=qc.legacy_sign_convention)
    floating = sampled_metrics(qc, ctrl, 200.0, only=("ride_quality_pct_g",))["ride_quality_pct_g"]
    word, rq = smallest_arithmetic_word(qc, ctrl, dc, 5.0, floating, 0.01)
    assert word is not None and abs(rq / floating - 1) <= 0.01
    below = fixed_point_ride_quality(qc, ctrl, dc, fixed_point(dc, word - 1, 5.0))
    assert not (below["stable"] and abs(below["ride_quality_pct_g"] / floating - 1) <= 0.01)
    assert smallest_arithmetic_word(qc, ctrl, dc, 5.0, floating, 1e-12) == (None, None)


def _side_view_noise_by_frequency(loop, E, F=None, variances=None, points: int = 4000) -> np.ndarray:
    """The floor accelerations' rounding variance the frequency-domain way: per source j a harmonic e_k = z^k, the
    loop's steady response Ξ = (zI − 𝔸)⁻¹ b_j, the held command U = F_loop Ξ + g_j, the output over the hold
    interval r(τ) = C_z (e^{Aτ} X + Γ(τ) U) + D_z U; the variance (T/2π)∫ (1/T)∫₀ᵀ |r|² dτ dω over the Nyquist
    band, summed over the sources — nothing shared with the time-domain Lyapunov form but the loop matrices.
    ``E`` a list of blocks (output i, input j, E, F, variances): a controller matrix's entries, the input
    sample's rounding (source 0) one source per measurement, shared by the entries reading it."""
    from railtune.implementation.harmonic import gauss_legendre_01
    from railtune.lti.quadrature import gauss_legendre_panels
    from railtune.lti.timeresp import zoh_matrices

    n, N, T = loop.A.shape[0], loop.Abig.shape[0], loop.T
    blocks = E if isinstance(E, list) else [(i, i, E, F, variances) for i in range(2)]
    sources: dict = {}
    at = n + 2
    for b_index, (i, j, Eb, Fb, vb) in enumerate(blocks):
        nc = Eb.shape[0]
        for k in range(Eb.shape[1]):
            key = ("input", j) if k == 0 else (b_index, k)
            b, g, _ = sources.get(key, (np.zeros(N), np.zeros(2), 0.0))
            g[i] -= Fb[k]
            b[at:at + nc] += Eb[:, k]
            sources[key] = (b, g, vb[k])
        at += nc
    for b, g, _ in sources.values():
        b[:n] = loop.Gam @ g
        b[n:n + 2] = g
    sources = list(sources.values())
    edges = np.unique(np.concatenate([np.geomspace(1e-6, np.pi / T, points // 4), np.linspace(0, np.pi / T, points)]))
    w, wq = gauss_legendre_panels(edges, 8)
    z = np.exp(1j * w * T)
    x, tw = gauss_legendre_01(16)
    total = np.zeros(loop.Cz.shape[0])
    R = z[:, None, None] * np.eye(N)[None] - loop.Abig[None]
    for b, g, v in sources:
        Xi = np.linalg.solve(R, np.broadcast_to(b.astype(complex), (len(w), N))[:, :, None])[:, :, 0]
        U = Xi @ loop.F.T + g
        power = np.zeros((len(w), loop.Cz.shape[0]))
        for xq, wgt in zip(x, tw):
            Et, Gt = zoh_matrices(loop.A, loop.Bu, xq * T)
            r = Xi[:, :n] @ (loop.Cz @ Et).T + U @ (loop.Cz @ Gt + loop.Dz).T
            power += wgt * np.abs(r) ** 2
        total += v * (T / np.pi) * (wq @ power)          # (T/2π)∫ over ±π/T: twice the positive half
    return total


@pytest.mark.parametrize("fs, delay, word", [(200.0, 0, 16), (100.0, 1, 18)])
def test_side_view_rounding_variance_against_the_frequency_domain(fs, delay, word):
    """The side view's rounding variance (two copies of the cascade, independent sources) from the discrete
    Lyapunov form equals the frequency-domain form to 1e-7 at the centre and over both bogies."""
    from railtune.implementation.roundoff import side_view_roundoff_variance
    from railtune.implementation.sampled_side_view import sampled_side_view_loop
    from railtune.metrics.side_view import SideViewEvaluator
    from railtune.models.side_view import SideView

    ctrl = make_controller("self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59})
    dc = digital_controller(ctrl, fs, "tustin", None, legacy=SideView.legacy_sign_convention)
    fp = fixed_point(dc, word, 5.0)
    K, E, F = section_cascade(fp.sos)
    quantised = dataclasses.replace(dc, sos=fp.sos, discrete=None)
    loop = sampled_side_view_loop(SideViewEvaluator(), ctrl, fs, delay=delay, digital=quantised, realisation=K)
    ours = side_view_roundoff_variance(loop, E, F, node_variances(fp))
    ref = _side_view_noise_by_frequency(loop, E, F, node_variances(fp))
    assert ours[:3] == pytest.approx(ref[:3], rel=1e-7)


@pytest.mark.parametrize("word, delay", [(20, 0), (24, 1)])
def test_modal_skyhook_rounding_variance_against_the_frequency_domain(word, delay):
    """Modal skyhook with cross gains (c_θ ≠ c_z l_c²) as four fixed-point entries: the Lyapunov form with the
    measurements' roundings shared by the two entries reading each equals the frequency-domain form to 1e-7;
    the quantised loop's track part is the floating loop's to 1e-5 (the gains moved by < 1 LSB)."""
    from railtune.implementation.digital_mimo import digital_matrix, fixed_point_matrix
    from railtune.implementation.roundoff import matrix_cascade, side_view_roundoff_variance
    from railtune.implementation.sampled_side_view import floor_rms, sampled_side_view_loop
    from railtune.metrics.side_view import SideViewEvaluator

    ctrl = make_controller("modal-skyhook", {"c_z": 3.0e5, "c_theta": 2.0e7})
    dm = digital_matrix(ctrl, 200.0)
    assert len(dm.entries) == 4
    fp = fixed_point_matrix(dm, word, 0.5)
    K, blocks = matrix_cascade(fp)
    ev = SideViewEvaluator()
    loop = sampled_side_view_loop(ev, ctrl, 200.0, delay=delay, realisation=K)
    ours = side_view_roundoff_variance(loop, blocks)
    ref = _side_view_noise_by_frequency(loop, blocks, points=1000)     # measured 6e-11 apart at 500 to 4000 points
    assert ours[:3] == pytest.approx(ref[:3], rel=1e-7)
    # the same sources taken as independent (each entry its own rounding of y_j) give another variance (~10 %)
    alone = side_view_roundoff_variance(loop, [(i, 2 + n, E, F, v) for n, (i, _, E, F, v) in enumerate(blocks)])
    assert np.all(np.abs(alone[:3] / ref[:3] - 1.0) > 1e-2)
    floating = floor_rms(sampled_side_view_loop(ev, ctrl, 200.0, delay=delay), ev)[0][:3]
    assert floor_rms(loop, ev)[0][:3] == pytest.approx(floating, rel=1e-5)


def test_cli_export_fixed_on_the_side_view_reports_all_three_positions(tmp_path, capsys):
    """`railtune export c --model side-view … --fixed W`: the ride quality with the rounding noise at the centre
    and over each bogie (notes and manifest, equal to side_view_fixed_point_ride_quality); 4 more bits cut the
    noise's part 16-fold (the LSB halves per bit)."""
    import json

    from railtune.cli.main import main
    from railtune.implementation.roundoff import side_view_fixed_point_ride_quality
    from railtune.metrics.side_view import SideViewEvaluator
    from railtune.models.side_view import SideView

    argv = ["export", "c", "--model", "side-view", "--controller", "self-zero-skyhook", "--set", "c_t=79.61e3",
            "w_fc=1.59", "--fs", "200", "--fixed", "16", "--full-scale", "5", "--out", str(tmp_path / "sv")]
    assert main(argv) == 0
    out = capsys.readouterr().out
    for at in ("at the centre", "over the front bogie", "over the rear bogie"):
        assert f"ride quality {at} with it at 200 Hz:" in out, out
    got = json.loads((tmp_path / "sv" / "manifest.json").read_text())["config"]["fixed"]["sampled_ride_quality"]
    ctrl = make_controller("self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59})
    dc = digital_controller(ctrl, 200.0, "tustin", None, legacy=SideView.legacy_sign_convention)
    assert got == side_view_fixed_point_ride_quality(SideViewEvaluator(), ctrl, dc, fixed_point(dc, 16, 5.0))
    finer = side_view_fixed_point_ride_quality(SideViewEvaluator(), ctrl, dc, fixed_point(dc, 20, 5.0))
    for k in ("ride_quality_roundoff_pct_g", "ride_quality_front_roundoff_pct_g"):
        assert finer[k] == pytest.approx(got[k] / 16.0, rel=0.05), k


def test_export_takes_the_studys_track_and_refuses_what_it_would_ignore(tmp_path, capsys):
    """`export c --study FILE --fixed W` on a side-view study uses the study's speed and track (not the defaults),
    and `export … --set` refuses implementation values and a ride-quality band it would not use, by name."""
    import json
    from pathlib import Path

    from railtune.cli.main import main

    src = (Path(__file__).parents[1] / "examples" / "studies" / "side-view-self-zero-skyhook.toml").read_text()
    for speed in ("55.0", "30.0"):
        text = src.replace("speed = 55.0", f"speed = {speed}").replace('name = "side-view-self-zero-skyhook"',
                                                                      f'name = "sv{speed[:2]}"')
        (tmp_path / f"sv{speed[:2]}.toml").write_text(text)
        assert main(["export", "c", "--study", str(tmp_path / f"sv{speed[:2]}.toml"), "--fs", "200", "--fixed",
                     "20", "--full-scale", "5", "--out", str(tmp_path / f"out{speed[:2]}")]) == 0
    capsys.readouterr()
    got = [json.loads((tmp_path / f"out{s}" / "manifest.json").read_text())["config"]["fixed"]
           ["sampled_ride_quality"]["ride_quality_pct_g"] for s in ("55", "30")]
    assert abs(got[1] / got[0] - 1.0) > 0.05
    base = ["export", "c", "--model", "side-view", "--controller", "skyhook", "--fs", "200", "--fixed", "20",
            "--out", str(tmp_path / "never")]
    for extra, fragment in ((["--set", "delay=1"], "delay=1 is invalid: expected no implementation values"),
                            (["--set", "rq_band=0.5:20"], "rq_band=")):
        assert main([*base, *extra]) == 2
        err = capsys.readouterr().err
        assert fragment in err, err
