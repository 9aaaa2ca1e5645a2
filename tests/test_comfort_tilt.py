"""Comfort for the tilt study: weighting filters, P_CT, spectral ride quality."""

import numpy as np
import pytest
from scipy.integrate import quad

from railtune.comfort.pct import PCT_CONSTANTS, pct, pct_from_peaks, pct_peaks
from railtune.comfort.weighting import (
    WEIGHTINGS,
    en12299_magnitude,
    en12299_weighting,
    sperling_by,
    sperling_bz,
    sperling_magnitude,
    weighting_filter,
)
from railtune.controllers.pid import PID
from railtune.errors import ParameterError
from railtune.metrics.tilt import assess_tilt, spectral_ride_quality, tilt_closed_loop
from railtune.models.tilt import TiltEndView
from railtune.studies.papers.tilt_pid_2017.data import TABLE4_CONTROLLERS, TABLE5
from railtune.track.lateral import LateralIrregularity

F = np.logspace(-2, 2.5, 400)
W = 2 * np.pi * F


def mag(sys):
    return np.abs(sys.freqresp(W)[:, 0, 0])


def test_sperling_matches_its_formula_and_the_rational_form():
    assert np.allclose(mag(sperling_bz()), sperling_magnitude(F, "vertical"), rtol=1e-10)
    assert np.allclose(mag(sperling_by()), 1.25 * sperling_magnitude(F, "vertical"), rtol=1e-10)
    assert np.allclose(mag(sperling_by()), sperling_magnitude(F, "lateral"), rtol=1e-10)
    s = 1j * W
    printed = (25.099 * s ** 2 + 872.01 * s) / (s ** 3 + 47.295 * s ** 2 + 1676.76 * s + 6740.49)
    assert np.allclose(mag(sperling_bz()), np.abs(printed), rtol=1e-4)
    assert sperling_bz().is_stable()


@pytest.mark.parametrize("name", ["wb", "wd", "wp"])
def test_en12299_matches_magnitude_formula(name):
    sys = en12299_weighting(name)
    assert sys.is_stable()
    assert np.allclose(mag(sys), en12299_magnitude(F, name), rtol=1e-9)


def test_wd_against_iso_2631_table_and_wp_definition():
    # ISO 2631-1 Table 3 W_d factors ×1000 (recalled values; W_d is identical in EN 12299)
    f = np.array([0.5, 1.0, 2.0, 4.0, 8.0, 16.0])
    table = np.array([853, 1011, 890, 512, 253, 125]) / 1000
    assert np.allclose(en12299_magnitude(f, "wd"), table, rtol=6e-3)
    hh = F ** 2 / np.sqrt((0.4 ** 2 - F ** 2) ** 2 + (F * 0.4 * np.sqrt(2)) ** 2)
    assert np.allclose(en12299_magnitude(F, "wd"), en12299_magnitude(F, "wp") * hh, rtol=1e-12)


def test_weighting_registry():
    for name in WEIGHTINGS:
        sys = weighting_filter(name)
        assert sys.inputs == ("a",) and sys.outputs == ("a_w",)
    assert np.allclose(mag(weighting_filter("none")), 1.0)
    with pytest.raises(ParameterError, match="weighting"):
        weighting_filter("iso")


def test_pct_formula_against_table5_rows():
    """Appendix 2 constants applied to the paper's own peaks reproduce its P_CT cells (roll rounding)."""
    for row in TABLE5.values():
        args = (row["peak_lateral_accel_pct_g"], row["peak_jerk_pct_g_s"], np.rad2deg(row["peak_roll_rate_rad_s"]))
        assert pct_from_peaks(*args, "standing") == pytest.approx(row["pct_standing"], abs=1.2)
        assert pct_from_peaks(*args, "seated") == pytest.approx(row["pct_seated"], abs=0.3)
    A, B, C, D, E = PCT_CONSTANTS["standing"]
    assert pct_from_peaks(1.0, 1.0, 2.0) == pytest.approx(D * 2.0 ** E)        # clipped at zero
    with pytest.raises(ParameterError, match="condition"):
        pct_from_peaks(1, 1, 1, "lying")
    with pytest.raises(ParameterError, match="jerk_pct_g_s"):
        pct_from_peaks(1, -1, 1)


def test_pct_windows_on_synthetic_signals():
    t = np.linspace(0.0, 10.0, 10001)
    ts, te = 3.0, 5.0
    a = np.clip((t - ts) / (te - ts), 0, 1) * 0.981           # ramp to 10 %g over 2 s → 5 %g/s
    a_spike = a + np.where(np.abs(t - 7.0) < 0.01, 5.0, 0.0)   # after t_e + 1.6 s: ignored
    r = np.deg2rad(np.where((t >= ts) & (t <= te), 2.0, 0.0) + np.where(np.abs(t - 1.0) < 0.1, 9.0, 0.0))
    pk = pct_peaks(t, a_spike, r, ts, te)
    assert pk.accel_pct_g == pytest.approx(10.0, rel=1e-9)
    assert pk.jerk_pct_g_s == pytest.approx(5.0, rel=1e-6)
    assert pk.roll_rate_deg_s == pytest.approx(2.0)
    a2 = a + np.where(np.abs(t - 6.5) < 0.01, 1.0, 0.0)        # inside [t_s, t_e + 1.6]: counted
    assert pct_peaks(t, a2, r, ts, te).accel_pct_g > 15.0
    out = pct(t, a, r, ts, te)
    assert set(out) == {"standing", "seated"}
    with pytest.raises(ParameterError, match="t"):
        pct_peaks(t[t > 2.5], a[t > 2.5], r[t > 2.5], ts, te)   # does not cover t_s − 1 s
    with pytest.raises(ParameterError, match="transition_end"):
        pct_peaks(t, a, r, 5.0, 3.0)


def test_pct_prefilter_small_effect():
    pid = PID.from_transfer_function(*TABLE4_CONTROLLERS["CF6"])
    base = assess_tilt(pid)
    filt = assess_tilt(pid, pct_prefilter="wp")
    assert filt.pct_standing != base.pct_standing
    assert filt.pct_standing == pytest.approx(base.pct_standing, rel=0.015)


def test_spectral_ride_quality_exact_and_band_insensitive():
    veh = TiltEndView()
    path = veh.state_space(tilting=False).select(inputs="y0", outputs="accel_passenger")
    L = LateralIrregularity()
    rq, err = spectral_ride_quality(path, L, "sperling")
    # reference value for B_y at the c.o.g. (comfort-and-track.md): 1.917 %g exact
    assert rq == pytest.approx(1.917, abs=5e-4)
    assert err < 1e-5
    By = sperling_by()

    def integrand(f):
        w = np.array([2 * np.pi * f])
        return L.displacement_psd(f) * abs(path.freqresp(w)[0, 0, 0] * By.freqresp(w)[0, 0, 0]) ** 2

    edges = np.logspace(np.log10(0.1), np.log10(20.0), 12)
    ref = np.sqrt(sum(quad(integrand, a, b, epsrel=1e-11, limit=200)[0] for a, b in zip(edges[:-1], edges[1:])))
    assert rq == pytest.approx(100 * ref / 9.81, rel=1e-7)
    # band sensitivity: widening to 0.05–40 Hz or narrowing to 0.2–10 Hz changes RQ by < 0.2 %
    for band in ((0.05, 40.0), (0.2, 10.0)):
        other, _ = spectral_ride_quality(path, LateralIrregularity(band_hz=band), "sperling")
        assert other == pytest.approx(rq, rel=2e-3)


def test_band_sensitivity_of_degradation_below_a_point():
    pid = PID.from_transfer_function(*TABLE4_CONTROLLERS["CF1"])
    rqd = [assess_tilt(pid, irregularity=LateralIrregularity(band_hz=b)).ride_quality_degradation_pct
           for b in ((0.1, 20.0), (0.05, 40.0), (0.2, 10.0))]
    assert max(rqd) - min(rqd) < 1.0


def test_weighting_changes_ride_quality():
    pid = PID.from_transfer_function(*TABLE4_CONTROLLERS["CF6"])
    rq = {w: assess_tilt(pid, weighting=w).ride_quality_pct_g for w in ("sperling", "none", "en12299_wd")}
    assert len({round(v, 6) for v in rq.values()}) == 3
    loop = tilt_closed_loop(pid)
    path = loop.select(inputs="y0", outputs="accel_passenger")
    assert spectral_ride_quality(path, LateralIrregularity(), sperling_by())[0] == pytest.approx(rq["sperling"])
