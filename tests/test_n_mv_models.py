"""EN 12299 N_MV of the vehicle models: the spectral (Gaussian χ²) value against its own other route and against
seeded time-domain runs through the streamed EN 12299 pipeline (issue 14, "Simulated data")."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from railtune.cli.assess import assess_command
from railtune.comfort.en12299 import N_MV_GRID_HZ, n_mv_from_psd
from railtune.comfort.time_history import ComfortAccumulator
from railtune.comfort.weighting import weighting_filter
from railtune.controllers import SelfZeroSkyhook
from railtune.lti import series
from railtune.metrics.quarter_car import vertical_n_mv
from railtune.metrics.side_view import SideViewEvaluator
from railtune.models import QuarterCar
from railtune.track import VerticalIrregularity

CTRL = SelfZeroSkyhook(c_t=79.61e3, w_fc=1.59, zeta=0.707)


def test_quarter_car_modal_route_equals_the_spectral_grid_route() -> None:
    """The exact modal window moments and the FFT of the PSD on the N_MV grid give the same N_MV (1e-5)."""
    loop = QuarterCar().close(CTRL)
    for track in ("ar-n2", "ore-b176-low"):
        irr = VerticalIrregularity(track=track)
        ours = vertical_n_mv(loop, irr)
        H = series(loop.select(inputs="zr_dot", outputs="zm_ddot"), weighting_filter("en12299_wb"))
        f = N_MV_GRID_HZ[1:]
        G = irr.velocity_psd(f) * np.abs(H.freqresp(2 * np.pi * f)[:, 0, 0]) ** 2
        assert ours == pytest.approx(n_mv_from_psd(N_MV_GRID_HZ, z=np.concatenate([[0.0], G])), rel=1e-5), track


def test_n_mv_scales_with_the_square_root_of_the_roughness() -> None:
    a = assess_command("quarter-car", "self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59, "A_r": 2.5e-7})["n_mv"]
    b = assess_command("quarter-car", "self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59, "A_r": 1.0e-6})["n_mv"]
    assert b == pytest.approx(2.0 * a, rel=1e-9)


def test_quarter_car_spectral_n_mv_matches_a_seeded_time_run() -> None:
    """One hour of the track (held white velocity, 500 Hz, seed 14) through the exactly discretised loop, the body
    acceleration weighted by the digital W_b and evaluated zone by zone (12 zones of 5 min): the mean zone N_MV
    is within 3 % of the spectral value (zone-to-zone s.d. ≈ 4 %, so the mean's standard error is ≈ 1.2 %)."""
    fs, minutes = 500, 60
    loop = QuarterCar().close(CTRL).select(inputs="zr_dot", outputs="zm_ddot")
    irr = VerticalIrregularity()
    sysd = signal.cont2discrete((loop.A, loop.B, loop.C, loop.D), 1.0 / fs, method="zoh")
    b, a = signal.ss2tf(*sysd[:4])
    u = irr.velocity_sequence(14, minutes * 60 * fs, 1.0 / fs)
    z = signal.lfilter(b[0], a, u)
    acc = ComfortAccumulator(fs, ["zp"])
    acc.feed({"zp": z})
    zones = [zone.n_mv for zone in acc.result().zones]
    assert len(zones) == 12
    spectral = vertical_n_mv(QuarterCar().close(CTRL), irr)
    assert np.mean(zones) == pytest.approx(spectral, rel=0.03)
    assert np.std(zones) / spectral < 0.08


@pytest.mark.slow
def test_side_view_spectral_n_mv_matches_a_seeded_time_run() -> None:
    """Ten minutes of the side view with the wheelbase delays exact (SideViewEvaluator.simulate, seed 5), the
    centre floor acceleration through the streamed EN 12299 pipeline: the P95 of all 120 windows within 8 % of
    the spectral P95 (its standard error from 120 windows is ≈ 3 %)."""
    ev = SideViewEvaluator()
    run = ev.simulate(CTRL, seed=5, duration_s=600.0, dt_s=2.5e-3)
    fs = int(round(1.0 / run["dt"]))
    assert abs(fs * run["dt"] - 1.0) < 1e-9
    acc = ComfortAccumulator(fs, ["zp"])
    acc.feed({"zp": run["accel_centre"]})
    res = acc.result()
    p95_time = np.percentile(res.window_rms["zp"], 95)
    spectral = ev.assess(CTRL, only=frozenset({"n_mv"})).n_mv
    assert 6.0 * p95_time == pytest.approx(spectral, rel=0.08)


def test_side_view_n_mv_keys_and_exact_fractional() -> None:
    r = assess_command("side-view", "self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59})
    assert {"n_mv", "n_mv_front", "n_mv_rear"} <= set(r)
    assert r["n_mv_front"] > r["n_mv"] and r["n_mv_rear"] > r["n_mv"]      # pitch and bogie inputs at the ends
    # the exact fractional loop (spectral grid) against a 12th-order Oustaloup approximant on [1e-4, 1e4] rad/s
    # (modal route): they differ as their ride qualities do (+0.37 %), by < 1 % and with the same sign
    p = {"k_t": 190e3, "w_fc": 2.045, "zeta": 0.618, "n": 0.711}
    q = assess_command("quarter-car", "fo-self-zero-skyhook", p)
    approx = assess_command("quarter-car", "fo-self-zero-skyhook", {**p, "approx": "oustaloup", "approx_order": 12,
                                                                    "band": "1e-4:1e4"})
    dev_nmv = approx["n_mv"] / q["n_mv"] - 1
    dev_rq = approx["ride_quality_pct_g"] / q["ride_quality_pct_g"] - 1
    assert abs(dev_nmv) < 0.01 and np.sign(dev_nmv) == np.sign(dev_rq)


def test_n_mv_is_a_design_objective(tmp_path) -> None:
    """A study-file design minimising N_MV under the 60 mm limit lands below the paper's optim-A point."""
    import pandas as pd

    from railtune.studies.files import run_study_file

    study = tmp_path / "nmv.toml"
    study.write_text('[study]\nname = "nmv"\nkind = "quarter-car"\nseed = 3\n'
                     '[controller]\nfamily = "self-zero-skyhook"\nc_t = 79.61e3\nw_fc = 1.59\nzeta = 0.707\n'
                     '[design]\nobjective = "n_mv"\nn_starts = 1\n'
                     '[[design.constraints]]\nmetric = "max_deflection_mm"\nupper = 60.0\n'
                     '[design.variables.c_t]\nlow = 20e3\nhigh = 300e3\n'
                     '[design.variables.w_fc]\nlow = 0.3\nhigh = 3.0\n')
    run_study_file(study, tmp_path / "out", quick=True)
    optima = pd.read_csv(tmp_path / "out" / "nmv" / "tables" / "optima.csv")
    start = assess_command("quarter-car", "self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59})["n_mv"]
    assert bool(optima["feasible"].iloc[0]) and optima["objective"].iloc[0] < start


def test_tilt_n_mv_is_a_design_objective_and_constraint() -> None:
    """N_MV is among the tilt designs' objectives and constraints (its own metric group, computed only then)."""
    from railtune.controllers import PID
    from railtune.design.multistart import Constraint
    from railtune.design.tilt import TiltDesignProblem

    p = TiltDesignProblem(objective="n_mv", constraints=(Constraint("gain_margin", lower=1.2),
                                                         Constraint("n_mv", upper=3.0)))
    assert set(p.groups) == {"margins", "comfort"}
    m = p.evaluator().evaluate(PID(kp=0.1947, ti=0.2064, td=0.1032), p.groups)
    assert m["n_mv"] == pytest.approx(assess_command("tilt", "pid", {"kp": 0.1947, "ti": 0.2064,
                                                                     "td": 0.1032})["n_mv"], rel=1e-12)
