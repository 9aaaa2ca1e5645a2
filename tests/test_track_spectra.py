"""Track spectra catalogue against shared/reference/track-spectra.md (closed forms, test values, realisations)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from railtune.errors import ParameterError
from railtune.lti import h2_norm
from railtune.track.spectra import TRACK_SPECTRA, MeasuredTrack, TrackSpectrum

ALL = [(name, d) for name in TRACK_SPECTRA for d in ("vertical", "alignment") if name != "ar-n2" or d == "vertical"]


@pytest.mark.parametrize("direction,level,expected", [
    ("vertical", "low", (5.477, 2.339, 2.863)), ("vertical", "high", (8.964, 3.829, 4.686)),
    ("alignment", "low", (3.970, 1.696, 2.076)), ("alignment", "high", (6.750, 2.883, 3.529))])
def test_ore_b176_rms_matches_the_reference_table(direction, level, expected) -> None:
    """r.m.s. [mm] over all wavelengths, 1–100 m and 3–150 m (track-spectra.md §1, verified, one-sided)."""
    s = TrackSpectrum(f"ore-b176-{level}", direction)
    spec = TRACK_SPECTRA[s.name]
    A, wc, wr = spec[direction], spec["Omega_c"], spec["Omega_r"]
    whole = np.pi * A * wc / (2 * wr * (wr + wc))
    assert s.band_variance(1e-9, 1e12) == pytest.approx(whole, rel=1e-6)
    ours = [1e3 * np.sqrt(v) for v in (whole, s.band_variance(1.0, 100.0), s.band_variance(3.0, 150.0))]
    np.testing.assert_allclose(ours, expected, atol=5e-4 + 1e-9)


def test_ore_b176_temporal_psd_at_55_m_s() -> None:
    """Low A_v at 55 m/s: G_f = 3.354e-6, 8.128e-7, 9.528e-8 m²/Hz at 1, 2, 5 Hz (track-spectra.md §1)."""
    G = TrackSpectrum("ore-b176-low").displacement_psd(np.array([1.0, 2.0, 5.0]), 55.0)
    np.testing.assert_allclose(G, [3.354e-6, 8.128e-7, 9.528e-8], rtol=2e-4)


def test_fra_classes_rms_matches_the_reference_table() -> None:
    """Vertical r.m.s. over 1.524–304.8 m (5–1000 ft): 37.6, 34.5, 28.2, 25.0, 15.6, 6.29 mm; class 6 over 1–100 m
    3.46 mm (track-spectra.md §2, verified)."""
    ours = [1e3 * np.sqrt(TrackSpectrum(f"fra-class-{c}").band_variance(1.524, 304.8)) for c in range(1, 7)]
    np.testing.assert_allclose(ours[:5], [37.6, 34.5, 28.2, 25.0, 15.6], atol=0.05 + 1e-9)
    assert ours[5] == pytest.approx(6.29, abs=0.005)
    assert 1e3 * np.sqrt(TrackSpectrum("fra-class-6").band_variance(1.0, 100.0)) == pytest.approx(3.46, abs=0.005)


def test_spatial_psd_comparison_table() -> None:
    """One-sided vertical G_n [mm²/(1/m)] at λ = 5, 20, 100 m (track-spectra.md §4), to the printed 3 digits —
    except FRA 6 at 5 m, printed 1.02 where its own formula and constants give 1.0148 (a rounding slip in the
    reference's table, 0.5 %; the same formula reproduces its r.m.s. column, test above)."""
    n = 1.0 / np.array([5.0, 20.0, 100.0])
    table = {"ore-b176-low": (0.483, 22.3, 576), "ore-b176-high": (1.29, 59.8, 1543),
             "fra-class-6": (1.0148, 47.1, 1341), "ar-n2": (6.25, 100, 2500)}
    for name, expected in table.items():
        np.testing.assert_allclose(1e6 * TrackSpectrum(name).psd_n(n), expected, rtol=3e-3)


@pytest.mark.parametrize("name,direction", ALL)
def test_velocity_shaping_filter_is_exact(name, direction) -> None:
    """S₀|H(j2πf)|² equals the temporal velocity PSD at every frequency, and S₀‖H‖₂²/2 its integral."""
    s = TrackSpectrum(name, direction)
    v = 55.0
    f = np.geomspace(1e-3, 1e3, 200)
    S0, H = s.velocity_shaping(v)
    mag2 = np.ones_like(f) if H is None else np.abs(H.freqresp(2 * np.pi * f)[:, 0, 0]) ** 2
    np.testing.assert_allclose(S0 * mag2, s.velocity_psd(f, v), rtol=1e-10)
    if H is not None:   # ‖s/((s+a)(s+b))‖₂² = 1/(2(a+b)), ‖1/(s+b)‖₂² = 1/(2b), a = vΩ_r, b = vΩ_c
        spec = TRACK_SPECTRA[name]
        a, b = v * spec.get("Omega_r", 0.0), v * spec["Omega_c"]
        closed = 1.0 / (2.0 * (a + b)) if spec["form"] == "ore" else 1.0 / (2.0 * b)
        assert h2_norm(H) ** 2 == pytest.approx(closed, rel=1e-10)


def test_two_sided_reading_doubles_the_spectrum() -> None:
    one, two = TrackSpectrum("ore-b176-low"), TrackSpectrum("ore-b176-low", sidedness="two")
    assert two.band_variance(1, 100) == pytest.approx(2 * one.band_variance(1, 100), rel=1e-12)


def test_ore_low_realisation_matches_the_reference_value() -> None:
    """L = 1200 m, k = 12…1200, Δs = 0.25 m: Σ a_k²/2 = 5.7192383e-6 m² for any seed, the realisation's mean square
    equals it, and it is 0.9994 of the analytic integral between the bin edges (track-spectra.md §5 a)."""
    s = TrackSpectrum("ore-b176-low")
    for seed in (1, 2, 3):
        r = s.realisation(seed, 1200.0, 0.25, 1.0, 100.0)
        assert r.period_variance_m2 == pytest.approx(5.7192383e-6, rel=1e-7)
        assert np.mean(r.z_m ** 2) == pytest.approx(r.period_variance_m2, rel=1e-10)
    edges = s.band_variance(1200.0 / 1200.5, 1200.0 / 11.5)
    assert r.period_variance_m2 / edges == pytest.approx(0.9994, abs=1e-4)


@pytest.mark.parametrize("name,direction", ALL)
def test_every_realisation_variance_matches_its_integral(name, direction) -> None:
    """Done-when of issue 14: the realisation's variance within 2 % of the spectrum's integral over its band
    (the bin-edge band: the random-phase sum is its midpoint rule), every spectrum, seeded."""
    s = TrackSpectrum(name, direction)
    L, lo, hi = 2000.0, 2.0, 200.0
    r = s.realisation(12299, L, 0.05, lo, hi)
    k_lo, k_hi = int(np.ceil(L / hi - 1e-9)), int(np.floor(L / lo + 1e-9))
    integral = s.band_variance(L / (k_hi + 0.5), L / (k_lo - 0.5))
    assert np.mean(r.z_m ** 2) == pytest.approx(integral, rel=0.02)
    # the slope is the derivative of the same realisation (central differences: 0.4 % error at 40 samples per λ_min)
    np.testing.assert_allclose(np.gradient(r.z_m, r.x_m)[1:-1], r.slope[1:-1], atol=0.02 * np.std(r.slope))


def test_realisation_psd_follows_the_target() -> None:
    """Welch estimate of an ORE-high realisation within ±25 % of G_n over 2–50 m (averaged over octave bands)."""
    from scipy import signal

    s = TrackSpectrum("ore-b176-high")
    r = s.realisation(5, 8000.0, 0.25, 1.0, 200.0)
    n, G = signal.welch(r.z_m, fs=4.0, nperseg=2048)
    for lo in (1 / 50, 1 / 25, 1 / 12.5, 1 / 6.25, 1 / 3.125):
        band = (n >= lo) & (n < 2 * lo)
        assert np.mean(G[band]) / np.mean(s.psd_n(n[band])) == pytest.approx(1.0, abs=0.25)


def test_bad_inputs_name_the_parameter() -> None:
    with pytest.raises(ParameterError, match="track"):
        TrackSpectrum("ore-b176-medium")
    with pytest.raises(ParameterError, match="direction"):
        TrackSpectrum("ar-n2", "alignment")
    with pytest.raises(ParameterError, match="track_sidedness"):
        TrackSpectrum("fra-class-3", sidedness="both")
    with pytest.raises(ParameterError, match="ds_m"):
        TrackSpectrum().realisation(1, 1000.0, 0.6, 1.0, 100.0)
    with pytest.raises(ParameterError, match="lambda_max_m"):
        TrackSpectrum().realisation(1, 50.0, 0.1, 1.0, 100.0)


def test_measured_track_geometry(tmp_path) -> None:
    x = np.arange(0, 480.0, 0.25)                           # 12 whole wavelengths: zero mean
    z = 2.0 * np.sin(2 * np.pi * x / 40.0)                   # mm
    path = tmp_path / "track.csv"
    pd.DataFrame({"s_m": x, "z_mm": z}).to_csv(path, index=False)
    tr = MeasuredTrack.from_csv(path, "s_m", "z_mm", units="mm")
    assert np.max(np.abs(tr.z_m)) == pytest.approx(2e-3, rel=1e-3)
    t, zd = tr.velocity(50.0)
    assert t[-1] == pytest.approx(x[-1] / 50.0)
    assert np.max(np.abs(zd)) == pytest.approx(2e-3 * 2 * np.pi / 40.0 * 50.0, rel=1e-3)
    bad = tmp_path / "bad.csv"
    pd.DataFrame({"s_m": x[::-1], "z_mm": z}).to_csv(bad, index=False)
    with pytest.raises(ParameterError, match="increasing"):
        MeasuredTrack.from_csv(bad, "s_m", "z_mm")
    with pytest.raises(ParameterError, match="columns"):
        MeasuredTrack.from_csv(path, "s", "z_mm")


# ---- every vehicle on every track ---------------------------------------------------------------------------

TRACKS = ["ar-n2", "ore-b176-low", "ore-b176-high", "fra-class-1", "fra-class-6"]


def _quadrature(H, psd, lo=1e-4, hi=1e4, per_decade=64):
    """∫ S(f)|H(j2πf)|² df by Gauss–Legendre in log f (independent of the Lyapunov route)."""
    x, w = np.polynomial.legendre.leggauss(per_decade)
    edges = np.log(np.geomspace(lo, hi, int(round(np.log10(hi / lo))) * 2 + 1))
    total = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        f = np.exp(0.5 * (b - a) * x + 0.5 * (b + a))
        total += 0.5 * (b - a) * float(np.sum(w * f * psd(f) * np.abs(H(2 * np.pi * f)) ** 2))
    return total


@pytest.mark.parametrize("track", TRACKS)
def test_quarter_car_ride_quality_on_every_track(track) -> None:
    """Exact H2 with the shaping filter in series = the quadrature of S_ż(f)|H(j2πf)|²; the batched kernel
    agrees with the single point to 1e-9; the gradient metric does not depend on the track."""
    from railtune.cli.assess import assess_command
    from railtune.controllers import SelfZeroSkyhook
    from railtune.metrics.batch_quarter_car import assess_quarter_car_batch
    from railtune.models import QuarterCar
    from railtune.track import VerticalIrregularity

    irr = VerticalIrregularity(track=track)
    point = assess_command("quarter-car", "self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59, "track": track})
    batch = assess_quarter_car_batch(None, "self-zero-skyhook", {"c_t": np.array([79.61e3]), "w_fc": np.array([1.59])},
                                     irregularity=irr)
    assert batch["ride_quality_pct_g"][0] == pytest.approx(point["ride_quality_pct_g"], rel=1e-9)
    loop = QuarterCar().close(SelfZeroSkyhook(c_t=79.61e3, w_fc=1.59)).select(inputs="zr_dot", outputs="zm_ddot")
    var = _quadrature(lambda w: loop.freqresp(w)[:, 0, 0], irr.velocity_psd, hi=1e8)   # white: |H|² ~ f⁻² tail
    assert point["ride_quality_pct_g"] == pytest.approx(100 * np.sqrt(var) / 9.81, rel=2e-6)
    assert point["max_deflection_mm"] == pytest.approx(59.97, abs=0.01)


@pytest.mark.parametrize("track", ["ore-b176-low", "fra-class-4"])
def test_side_view_ride_quality_on_a_coloured_track(track) -> None:
    """The delayed modal variance of the shaped system = the band quadrature (same evaluator, band 1e-3–1e3 Hz)
    and the batched kernel agrees."""
    from railtune.controllers import SelfZeroSkyhook
    from railtune.metrics.batch_side_view import assess_side_view_batch
    from railtune.metrics.side_view import SideViewEvaluator, SideViewScenario
    from railtune.models.side_view import SideView

    ctrl = SelfZeroSkyhook(c_t=79.61e3, w_fc=1.59)
    exact = SideViewEvaluator(SideView(), SideViewScenario(track=track)).assess(ctrl)
    band = SideViewEvaluator(SideView(), SideViewScenario(track=track, rq_band="0.001:1000")).assess(ctrl)
    for key in ("ride_quality_pct_g", "ride_quality_front_pct_g", "ride_quality_rear_pct_g"):
        assert getattr(band, key) == pytest.approx(getattr(exact, key), rel=1e-5)
    b = assess_side_view_batch([SideView()], [ctrl], SideViewScenario(track=track),
                               ("ride_quality_pct_g", "actuator_force_rms_kn", "stable"))
    assert b["ride_quality_pct_g"][0] == pytest.approx(exact.ride_quality_pct_g, rel=1e-9)
    assert b["actuator_force_rms_kn"][0] == pytest.approx(exact.actuator_force_rms_kn, rel=1e-9)


def test_tilt_ride_quality_on_a_catalogue_alignment_spectrum() -> None:
    from railtune.cli.assess import assess_command
    from railtune.track import LateralIrregularity

    base = {"kp": 0.1947, "ti": 0.2064, "td": 0.1032}
    ore = assess_command("tilt", "pid", {**base, "track": "ore-b176-low"})
    high = assess_command("tilt", "pid", {**base, "spectrum": "ore-b176-high"})
    # the same spectrum shape, amplitudes in the ratio of A_a: r.m.s. scales with √(A_high/A_low)
    ratio = np.sqrt(TRACK_SPECTRA["ore-b176-high"]["alignment"] / TRACK_SPECTRA["ore-b176-low"]["alignment"])
    assert high["ride_quality_pct_g"] / ore["ride_quality_pct_g"] == pytest.approx(ratio, rel=1e-9)
    irr = LateralIrregularity(speed=58.0, track="ore-b176-low")
    spec = TrackSpectrum("ore-b176-low", "alignment")
    assert irr.rms_displacement ** 2 == pytest.approx(spec.band_variance(58.0 / 20.0, 58.0 / 0.1), rel=1e-12)
    r = irr.realisation(3, length_m=2400.0, amplitudes="random_phase")
    assert np.mean(r.y0[:-1] ** 2) == pytest.approx(irr.rms_displacement ** 2, rel=0.02)


def test_paths_without_a_coloured_track_say_so() -> None:
    from railtune.cli.assess import assess_command
    from railtune.track import VerticalIrregularity

    with pytest.raises(ParameterError, match="track='ore-b176-low'.*exact fractional"):
        assess_command("quarter-car", "fo-skyhook", {"k_t": 42286.7, "n": 1.14, "track": "ore-b176-low"})
    with pytest.raises(ParameterError, match="held white velocity sequences"):   # the track itself is not white
        VerticalIrregularity(track="fra-class-3").velocity_sequence(1, 100, 0.01)
    with pytest.raises(ParameterError, match="track"):
        assess_command("quarter-car", "skyhook", {"c_t": 190e3, "track": "fra-class-9"})


def test_study_file_track_section_takes_the_spectrum(tmp_path) -> None:
    from railtune.studies.files import run_study_file

    study = tmp_path / "s.toml"
    study.write_text('[study]\nname = "t"\nkind = "quarter-car"\nseed = 1\n[track]\nspectrum = "fra-class-4"\n'
                     '[controller]\nfamily = "skyhook"\nc_t = 190e3\n')
    written = run_study_file(study, tmp_path / "out", quick=True)
    assert written
    text = " ".join(p.read_text(errors="ignore") for p in written if p.suffix in (".json", ".csv"))
    assert "fra-class-4" in text


def test_time_runs_on_a_coloured_track() -> None:
    """The shaping filter stepped with the vehicle: the run's variance follows the held input's expected one
    (side view, FRA class 5, 200 s: within 12 %, the statistical error of 200 s being ≈ 5 %); the quarter car's
    run agrees with its exact ride quality the same way."""
    from railtune.controllers import SelfZeroSkyhook
    from railtune.metrics.quarter_car_evaluator import VerticalEvaluator
    from railtune.metrics.side_view import SideViewEvaluator, SideViewScenario
    from railtune.track import VerticalIrregularity

    ctrl = SelfZeroSkyhook(c_t=79.61e3, w_fc=1.59)
    run = SideViewEvaluator(scenario=SideViewScenario(track="fra-class-5")).simulate(ctrl, seed=2, duration_s=200.0)
    for key in ("accel_centre", "accel_front", "deflection_rear"):
        assert np.var(run[key]) == pytest.approx(run["expected_var"][key], rel=0.12), key
    ev = VerticalEvaluator(irregularity=VerticalIrregularity(track="ore-b176-high"))
    r = ev.simulate(ctrl, seed=3, duration_s=600.0)
    assert 100 * np.std(r["zm_ddot"]) / 9.81 == pytest.approx(ev.assess(ctrl).ride_quality_pct_g, rel=0.06)
