"""EN 12299 weightings and indices against printed numbers (ISO 8041-1 Annex B; shared/reference/en12299.md)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railtune.comfort.en12299 import (
    COMFORT_SCALE,
    chi2_rms_percentile,
    comfort_class,
    gaussian_rms_percentile,
    n_mv,
    n_va,
    n_vd,
    p_de,
)
from railtune.comfort.time_history import ComfortAccumulator
from railtune.comfort.weighting import WEIGHTINGS, en12299_magnitude, weighting_filter, weighting_sos
from railtune.errors import ParameterError
from railtune.lti.discretise import bilinear_section, matched_section, sos_magnitude

DATA = Path(__file__).parent / "data" / "iso8041_annex_b.csv"
ISO_NAME = {"Wb": "en12299_wb_iso", "Wc": "en12299_wc", "Wd": "en12299_wd", "Wk": "iso2631_wk"}


def _annex_b() -> list[dict]:
    with DATA.open() as fh:
        return list(csv.DictReader(line for line in fh if not line.startswith("#")))


def _print_tolerance(text: str) -> float:
    """Half a unit of the 4th significant figure, or of the last printed decimal when that is coarser."""
    v = abs(float(text))
    four = 0.5 * 10.0 ** (math.floor(math.log10(v)) - 3) if v else 5e-5
    decimals = len(text.split(".")[1]) if "." in text else 0
    return max(four, 0.5 * 10.0 ** -decimals) * (1 + 1e-9)


def _mag(name: str, f: np.ndarray) -> np.ndarray:
    return np.abs(weighting_filter(name).freqresp(2 * np.pi * np.asarray(f, float))[:, 0, 0])


@pytest.mark.parametrize("weighting", ["Wb", "Wc", "Wd", "Wk"])
def test_magnitude_matches_iso8041_annex_b(weighting: str) -> None:
    """All 37 printed rows (0.1–398 Hz) of Annex B within their 4 printed significant figures; Wb is the ISO
    2631-4/8041 variant (Q 0.55/0.90/0.95), not the EN-labelled default."""
    rows = [r for r in _annex_b() if r["weighting"] == weighting]
    assert len(rows) == 37
    f = 10.0 ** (np.array([int(r["band"]) for r in rows]) / 10.0)
    ours = _mag(ISO_NAME[weighting], f)
    for r, v in zip(rows, ours):
        assert abs(v - float(r["factor"])) <= _print_tolerance(r["factor"]), (weighting, r, v)


@pytest.mark.parametrize("weighting", ["Wb", "Wc", "Wd"])
def test_phase_matches_iso8041_annex_b(weighting: str) -> None:
    rows = [r for r in _annex_b() if r["weighting"] == weighting]
    f_rows = 10.0 ** (np.array([int(r["band"]) for r in rows]) / 10.0)
    grid = np.union1d(np.geomspace(1e-3, 400.0, 20001), f_rows)
    h = weighting_filter(ISO_NAME[weighting]).freqresp(2 * np.pi * grid)[:, 0, 0]
    phase = np.rad2deg(np.unwrap(np.angle(h)))
    phase += 360.0 * np.round((180.0 - phase[0]) / 360.0)      # the branch starting at +180° (H.2.3.4 k)
    ours = np.interp(f_rows, grid, phase)
    for r, v in zip(rows, ours):
        assert abs(v - float(r["phase_deg"])) <= _print_tolerance(r["phase_deg"]), (weighting, r, v)


# shared/reference/en12299.md §1, "Gains |H(j2πf)|, analogue (verified)", 4 decimals
EN_TABLE_F = [0.5, 1, 2, 4, 6.3, 8, 10, 16, 20]
EN_TABLE = {
    "en12299_wb": [0.3354, 0.3911, 0.4367, 0.8218, 1.0309, 1.0559, 1.0484, 0.9183, 0.7979],
    "en12299_wb_iso": [0.3342, 0.3853, 0.4173, 0.8891, 1.0546, 1.0251, 0.9745, 0.8103, 0.7076],
    "en12299_wc": [0.8431, 0.9910, 1.0117, 1.0238, 0.9743, 0.8909, 0.7762, 0.5118, 0.4088],
    "en12299_wd": [0.8528, 1.0110, 0.8902, 0.5119, 0.3231, 0.2531, 0.2017, 0.1254, 0.1002],
    "en12299_wp": [1.0125, 1.0239, 0.8910, 0.5119, 0.3231, 0.2531, 0.2017, 0.1254, 0.1002],
}


@pytest.mark.parametrize("name", sorted(EN_TABLE))
def test_magnitude_matches_reference_table(name: str) -> None:
    ours = _mag(name, EN_TABLE_F)
    np.testing.assert_allclose(ours, EN_TABLE[name], atol=5e-5 + 1e-12)
    # the closed-form factor magnitudes agree with the state-space realisation
    np.testing.assert_allclose(en12299_magnitude(np.array(EN_TABLE_F), name.removeprefix("en12299_")), ours,
                               rtol=1e-12)


def test_printed_single_vectors() -> None:
    """ISO 8041-1 Table 1 at 100 rad/s: Wd 0.1261, Wc 0.5145."""
    w = np.array([100.0])
    assert abs(np.abs(weighting_filter("en12299_wd").freqresp(w)[0, 0, 0]) - 0.1261) <= 5e-5
    assert abs(np.abs(weighting_filter("en12299_wc").freqresp(w)[0, 0, 0]) - 0.5145) <= 5e-5


def test_wb_variants_differ_as_the_reference_says() -> None:
    """EN/ISO − 1 at 1, 2, 4, 6.3, 10, 16 Hz: +1.5, +4.6, −7.6, −2.2, +7.6, +13.3 % (en12299.md §1)."""
    f = np.array([1, 2, 4, 6.3, 10, 16])
    ratio = _mag("en12299_wb", f) / _mag("en12299_wb_iso", f) - 1
    np.testing.assert_allclose(100 * ratio, [1.5, 4.6, -7.6, -2.2, 7.6, 13.3], atol=0.051)


# ---- digital filters -----------------------------------------------------------------------------------


@pytest.mark.parametrize("name", [w for w in WEIGHTINGS if w != "none"])
def test_digital_weighting_error_at_80_hz(name: str) -> None:
    """The figures docs/conventions.md states: matched within 1 % to 80 Hz at 1 kHz and within 16 % at 200 Hz
    (the 100 Hz band limit sits at Nyquist), always closer than per-section-prewarped bilinear at 80 Hz."""
    f = np.geomspace(0.1, 80.0, 400)
    ana = _mag(name, f)
    low = f <= 20
    for fs, bound, bound_low in ((1000, 0.01, 1e-3), (200, 0.16, 0.01)):
        matched = sos_magnitude(weighting_sos(name, fs, "matched"), f, fs) / ana - 1
        tustin = sos_magnitude(weighting_sos(name, fs, "bilinear"), f, fs) / ana - 1
        assert np.max(np.abs(matched)) < bound, (name, fs, np.max(np.abs(matched)))
        assert abs(matched[-1]) < abs(tustin[-1])
        if not name.startswith("sperling"):    # the docs' table covers the EN/ISO weightings on 0.1–20 Hz
            assert np.max(np.abs(matched[low])) < bound_low, (name, fs)


@settings(max_examples=60, deadline=None)
@given(fn=st.floats(0.05, 300.0), zeta=st.floats(0.05, 2.0), fz=st.floats(0.05, 300.0), zz=st.floats(0.2, 2.0),
       fs=st.sampled_from([100.0, 200.0, 1000.0, 5000.0]))
def test_matched_section_hits_its_three_targets(fn, zeta, fz, zz, fs) -> None:
    """Property: |H_d| = |H_a| at 0, at Nyquist and at the match frequency; the poles are e^{pT} (stable)."""
    wn, wz = 2 * np.pi * fn, 2 * np.pi * fz
    b = np.array([1.0, 2 * zz * wz, wz * wz]) * (wn * wn / (wz * wz))
    a = np.array([1.0, 2 * zeta * wn, wn * wn])
    fm = min(fn, 0.4 * fs)
    row = matched_section(b, a, fs, fm)
    assert np.all(np.abs(np.roots(row[3:])) < 1)
    T = 1.0 / fs       # e^{pT} for p = −ζω ± ω√(ζ²−1): a1 = −2 e^{−ζωT} cosh(ωT√(ζ²−1)), a2 = e^{−2ζωT}
    a1 = -2 * np.exp(-zeta * wn * T) * np.cosh(wn * T * np.sqrt(complex(zeta * zeta - 1))).real
    np.testing.assert_allclose(row[3:], [1.0, a1, np.exp(-2 * zeta * wn * T)], rtol=1e-9, atol=1e-13)
    f = np.array([0.0, fm, fs / 2])
    ana = np.abs(np.polyval(b, 2j * np.pi * f) / np.polyval(a, 2j * np.pi * f))
    dig = sos_magnitude(row[None], f, fs)
    assert dig[1] == pytest.approx(ana[1], rel=1e-6)
    if not np.allclose(dig, ana, rtol=1e-6):
        # no real numerator meets all three targets: the fallback maps the zeros by z = e^{sT}
        np.testing.assert_allclose(np.sort_complex(np.roots(row[:3])), np.sort_complex(np.exp(np.roots(b) * T)),
                                   rtol=1e-6)


def test_bilinear_section_is_tustin_at_its_prewarp_frequency() -> None:
    wn = 2 * np.pi * 5.0
    b, a = np.array([0.0, 0.0, wn * wn]), np.array([1.0, 2 * 0.3 * wn, wn * wn])
    row = bilinear_section(b, a, 100.0)
    ana = abs(np.polyval(b, 2j * np.pi * 5.0) / np.polyval(a, 2j * np.pi * 5.0))
    assert sos_magnitude(row[None], np.array([5.0]), 100.0)[0] == pytest.approx(ana, rel=1e-12)


@pytest.mark.parametrize("weighting,channel,f_hz", [("en12299_wb", "zp", 1.0), ("en12299_wb", "zp", 4.0),
                                                    ("en12299_wb", "zp", 8.0), ("en12299_wb", "zp", 16.0),
                                                    ("en12299_wd", "yp", 1.0), ("en12299_wd", "yp", 4.0),
                                                    ("en12299_wd", "yp", 8.0), ("en12299_wd", "yp", 16.0),
                                                    ("en12299_wc", "xd", 8.0)])
def test_sine_gives_the_weighted_rms_its_gain_predicts(weighting, channel, f_hz) -> None:
    """A sine of amplitude A: weighted r.m.s. |H(f)| A/√2 (1 kHz, the last 100 s of 200 s, as en12299.md §1)."""
    fs, A = 1000, 0.7
    t = np.arange(200 * fs) / fs
    acc = ComfortAccumulator(fs, [channel])
    x = A * np.sin(2 * np.pi * f_hz * t)
    for k in range(0, t.size, 50_000):
        acc.feed({channel: x[k:k + 50_000]})
    r = acc.result()
    predicted = _mag(weighting, [f_hz])[0] * A / np.sqrt(2)
    # within the digital weighting's accuracy below 20 Hz at 1 kHz (< 0.1 %, test above), not better
    np.testing.assert_allclose(r.window_rms[channel][-20:], predicted, rtol=1e-3)
    np.testing.assert_allclose(r.cc[channel][-1], predicted, rtol=1e-3)


def test_reference_sine_values() -> None:
    """en12299.md §1: 0.7149 A (Wd, 1 Hz), 0.7290 A (EN Wb, 6.3 Hz), 0.6300 A (Wc, 8 Hz)."""
    fs = 1000
    t = np.arange(200 * fs) / fs
    for ch, f, expected in (("yp", 1.0, 0.7149), ("zp", 6.3, 0.7290), ("xd", 8.0, 0.6300)):
        acc = ComfortAccumulator(fs, [ch])
        acc.feed({ch: np.sin(2 * np.pi * f * t)})
        assert acc.result().window_rms[ch][-20:].mean() == pytest.approx(expected, abs=5e-5)


# ---- indices -------------------------------------------------------------------------------------------


def test_worked_values() -> None:
    """en12299.md §4 (verified arithmetic) and §6."""
    assert n_mv(0.05, 0.10, 0.15) == pytest.approx(1.1225, abs=5e-5)
    assert n_vd(0.04, 0.08, 0.12, 0.10) == pytest.approx(1.2684, abs=5e-5)
    assert n_va(0.15, 0.10, 0.12, 0.06) == pytest.approx(1.1524, abs=5e-5)
    assert p_de(1.0, 1.5) == pytest.approx(20.1, abs=0.05)      # 20.135, printed as 20.1
    assert p_de(0.5, 0.5) == 0.0


def test_comfort_scale_bands_include_their_lower_boundary() -> None:
    assert [comfort_class(v) for v in (0.0, 0.999, 1.0, 1.99, 2.0, 3.99, 4.0, 4.99, 5.0, 12.0)] == [
        "very comfortable", "very comfortable", "comfortable", "comfortable", "medium", "medium", "uncomfortable",
        "uncomfortable", "very uncomfortable", "very uncomfortable"]
    assert len(COMFORT_SCALE) == 5
    with pytest.raises(ParameterError, match="N"):
        comfort_class(-1.0)


def test_lateral_sine_gives_the_reference_n_mv() -> None:
    """A steady lateral sine of 0.2 m/s² at 1 Hz: a_YP95 = 0.1430, N_MV = 0.858 (en12299.md §4)."""
    fs = 200
    t = np.arange(320 * fs) / fs
    acc = ComfortAccumulator(fs, ["xp", "yp", "zp"])
    acc.feed({"xp": 0 * t, "yp": 0.2 * np.sin(2 * np.pi * t), "zp": 0 * t})
    r = acc.result()
    assert r.zones[0].p95["yp"] == pytest.approx(0.1430, abs=5e-5)
    assert r.n_mv == pytest.approx(0.858, abs=5e-4)
    assert r.to_json()["classification"] == "very comfortable"


def test_n_mv_of_known_window_levels_equals_the_formula() -> None:
    """Sixty 5-s windows of 8 Hz sines with chosen amplitudes (one zone): the P95 of the window r.m.s. values is
    np.percentile of |W(8 Hz)| A_k/√2 and N_MV is the formula of the three P95s. Tolerance 0.5 %: each amplitude
    step makes the weighting ring for a fraction of a second, which moves a window's r.m.s. by up to 0.35 %."""
    fs = 1000
    rng = np.random.default_rng(7)
    amps = {"xp": rng.uniform(0.05, 0.3, 60), "yp": rng.uniform(0.05, 0.3, 60), "zp": rng.uniform(0.1, 0.6, 60)}
    t = np.arange(5 * fs) / fs
    acc = ComfortAccumulator(fs, list(amps))
    for k in range(60):
        acc.feed({ch: a[k] * np.sin(2 * np.pi * 8.0 * t) for ch, a in amps.items()})
    r = acc.result()
    assert len(r.zones) == 1 and r.zones[0].n_windows == 60
    gain = {"xp": _mag("en12299_wd", [8.0])[0], "yp": _mag("en12299_wd", [8.0])[0],
            "zp": _mag("en12299_wb", [8.0])[0]}
    expected = {ch: np.percentile(gain[ch] * a / np.sqrt(2), 95) for ch, a in amps.items()}
    for ch in amps:
        assert r.zones[0].p95[ch] == pytest.approx(expected[ch], rel=5e-3)
    assert r.n_mv == pytest.approx(n_mv(*(expected[c] for c in ("xp", "yp", "zp"))), rel=5e-3)
    assert r.n_mv == n_mv(*(r.zones[0].p95[c] for c in ("xp", "yp", "zp")))


def test_p_de_of_a_synthetic_event() -> None:
    """A lateral event of +1.0 then −0.5 m/s² within 2 s, no pre-filter: ÿ_p = 1.0, ÿ_pp = 1.5 → P_DE 20.1 %."""
    fs = 200
    t = np.arange(30 * fs) / fs
    y = np.where((t > 10) & (t < 10.5), np.sin(2 * np.pi * (t - 10)), 0.0)
    y = y - np.where((t > 10.5) & (t < 11.0), 0.5 * np.sin(2 * np.pi * (t - 10.5)), 0.0)
    acc = ComfortAccumulator(fs, ["yp"], lateral_prefilter="none")
    acc.feed({"yp": y})
    r = acc.result()
    assert float(np.max(r.pde)) == pytest.approx(p_de(1.0, 1.5), abs=0.05)


def test_missing_floor_axes_count_as_zero_with_a_warning() -> None:
    fs = 100
    acc = ComfortAccumulator(fs, ["zp"])
    acc.feed({"zp": np.sin(2 * np.pi * 5.0 * np.arange(10 * fs) / fs)})
    r = acc.result()
    assert any("no floor x channel" in w for w in r.warnings)
    assert r.to_json()["n_va"] is None and r.to_json()["cc_y_max"] is None
    assert r.to_json()["p_de_max"] is None


def test_too_short_a_record_is_refused() -> None:
    acc = ComfortAccumulator(100, ["zp"])
    acc.feed({"zp": np.zeros(499)})
    with pytest.raises(ParameterError, match="duration"):
        acc.result()


def test_gaussian_percentile_rule_predicts_simulated_windows() -> None:
    """Stationary Gaussian signals (resonances on white noise, seeded): the χ² rule predicts the 95th percentile
    of the 5-s r.m.s. values within 4 % (statistical error of 1 000 windows ≈ 1.5 %); σ alone is 10–50 % low."""
    from scipy import signal

    fs = 200
    rng = np.random.default_rng(2024)
    for fn, zeta in ((1.0, 0.2), (1.0, 0.05), (5.0, 0.3)):
        wn = 2 * np.pi * fn
        b, a = [wn * wn], [1.0, 2 * zeta * wn, wn * wn]
        S0 = 1e-3
        f = np.linspace(0.0, 100.0, 100_001)[1:]
        G = S0 * np.abs(np.polyval(b, 2j * np.pi * f) / np.polyval(a, 2j * np.pi * f)) ** 2
        p95 = gaussian_rms_percentile(f, G)
        sigma = gaussian_rms_percentile(f, G, rule="rms")
        n = fs * 5 * 1010
        y = signal.lfilter(*signal.bilinear(b, a, fs), rng.standard_normal(n) * np.sqrt(S0 * fs / 2))
        rms = np.sqrt((y.reshape(-1, 5 * fs) ** 2).mean(axis=1))[10:]
        assert p95 == pytest.approx(np.percentile(rms, 95), rel=0.04), (fn, zeta)
        assert sigma < 0.9 * np.percentile(rms, 95)


@settings(max_examples=40, deadline=None)
@given(nf=st.integers(20, 3000), j=st.integers(3, 9), k=st.integers(1, 400), exact=st.booleans())
def test_gaussian_percentile_keeps_exactly_the_lags_up_to_the_window(nf: int, j: int, k: int, exact: bool) -> None:
    """The FFT route keeps the prefix of the M lags k/(M Δf) that are ≤ T, the window included when it falls on a
    lag: the same value as masking all M lags and integrating those (the route before it formed only the prefix)."""
    df = 2.0 ** -j
    f = np.arange(nf) * df
    G = 1.0 / (1.0 + (f / (0.3 * f[-1] + df)) ** 4)
    M = 1 << int(np.ceil(np.log2(2 * nf)))
    T = k / (M * df) if exact else k / (M * df) * 1.37
    if not df < 1.0 / (2.0 * T):
        return
    w = G * df
    w[0] /= 2.0
    w[-1] /= 2.0
    X = np.zeros(M // 2 + 1)
    X[:nf] = w
    X[0] *= 2.0
    R_all = np.fft.irfft(X, n=M) * (M / 2.0)
    lags = np.arange(M) / (M * df)
    keep = lags <= T + 1e-12
    lags, R = lags[keep], R_all[keep]
    if exact:
        assert lags[-1] == pytest.approx(T, rel=1e-12)
    integrand = (1.0 - lags / T) * R ** 2
    var_ms = 4.0 / T * float(np.sum((integrand[1:] + integrand[:-1]) / 2.0 * np.diff(lags)))
    assert gaussian_rms_percentile(f, G, window_s=T) == chi2_rms_percentile(float(R[0]), var_ms, 95.0)
