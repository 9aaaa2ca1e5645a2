"""Sampled-data assessment of the tilt vehicle (issue 17, item 2): the aliasing formula of the ride quality
against the exact (Lyapunov) sampled-data ride quality of the quarter car, convergence of every tilt metric to
the continuous design as f_s grows, the computation delay, and `railtune assess tilt … --set fs=500`."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

from railtune.cli.main import main
from railtune.comfort.ride_quality import to_pct_g
from railtune.controllers.registry import make_controller
from railtune.implementation.digital import SampleRateWarning, digital_controller
from railtune.implementation.sampled import sampled_metrics
from railtune.implementation.sampled_tilt import (
    _discrete_plant,
    aliased_power,
    sampled_tilt_metrics,
    smallest_tilt_word,
)
from railtune.metrics.tilt_evaluator import TILT_EXTRA_KEYS, TILT_METRIC_KEYS, evaluator
from railtune.models import QuarterCar
from railtune.track import VerticalIrregularity

COMPARED = ("pct_standing", "pct_seated", "peak_lateral_accel_pct_g", "rms_lateral_deviation_pct_g",
            "ride_quality_pct_g", "gain_margin_db", "phase_margin_deg", "sensitivity_peak", "itae")


@pytest.fixture(scope="module")
def cf8():
    ev = evaluator()
    ctrl = make_controller("table4", {"row": "CF8"})
    return ev, ctrl, ev.assess(ctrl).as_dict()


@pytest.mark.parametrize("family, params, fs, delay", [
    ("skyhook", {"c_t": 79.61e3}, 50.0, 0),
    ("skyhook", {"c_t": 79.61e3}, 20.0, 1),
    ("self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59}, 30.0, 0),      # y = z̈_m: feedthrough from f_a
])
def test_aliasing_formula_is_the_exact_sampled_ride_quality(family, params, fs, delay):
    """The tilt ride quality's kernel (uniform-sampling lemma, aliases) applied to the quarter car under white
    track velocity equals the Lyapunov-exact sampled-data ride quality of implementation.sampled (an independent
    method: covariance at the instants, Van Loan noise, intersample quadrature) to 1e-4 (measured 1e-5: the
    frequency quadrature is truncated at 20 kHz)."""
    qc, irr = QuarterCar(), VerticalIrregularity()
    ctrl = make_controller(family, params)
    exact = sampled_metrics(qc, ctrl, fs, delay=delay, irregularity=irr, only=("ride_quality_pct_g",))
    P = qc.state_space()
    meas = qc.measured_signal(ctrl)
    dc = digital_controller(ctrl, fs, legacy=qc.legacy_sign_convention)
    x, wq = np.polynomial.legendre.leggauss(64)
    edges = np.geomspace(1e-4, 2e4, 121)
    f = np.concatenate([0.5 * (b - a) * x + 0.5 * (a + b) for a, b in zip(edges[:-1], edges[1:])])
    wt = np.concatenate([0.5 * (b - a) * wq for a, b in zip(edges[:-1], edges[1:])])
    w = 2.0 * np.pi * f

    def resp(out, inp):
        return lambda nu: P.select(inputs=inp, outputs=out).freqresp(np.asarray(nu, float))[:, 0, 0]

    iy, iu = P.output_index(meas), P.input_index("f_a")
    z = np.exp(1j * w / fs)
    Pd = _discrete_plant(P.A, P.B[:, iu], P.C[iy], P.D[iy, iu], 1.0 / fs, z)     # y sampled before update
    power, half = aliased_power(w, resp("zm_ddot", "zr_dot")(w), resp("zm_ddot", "f_a"), resp(meas, "zr_dot")(w), Pd,
                                dc.freqresp(w) * z ** (-delay), fs, 200)
    rq = to_pct_g(math.sqrt(float(np.sum(wt * power)) * irr.velocity_psd_level))
    assert rq == pytest.approx(exact["ride_quality_pct_g"], rel=1e-4)
    rq_half = to_pct_g(math.sqrt(float(np.sum(wt * half)) * irr.velocity_psd_level))
    assert abs(rq_half - rq) < 1e-5 * rq                                   # the aliases converge


def test_sampled_tilt_converges_to_the_continuous_design(cf8):
    ev, ctrl, cont = cf8
    errors = {}
    for fs in (50.0, 500.0, 5000.0):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SampleRateWarning)
            m = sampled_tilt_metrics(ev, ctrl, fs)
        assert m["stable"]
        errors[fs] = {k: abs(m[k] / cont[k] - 1.0) for k in COMPARED}
        assert m["ride_quality_abs_error_pct_g"] < 1e-6
    for k in COMPARED:
        assert errors[5000.0][k] < 2e-3, k
        assert errors[5000.0][k] < errors[50.0][k], k
    assert errors[5000.0]["pct_standing"] < 1e-4                         # measured 3e-5


def test_sampled_n_mv_tends_to_the_continuous(cf8):
    """N_MV of the sampled tilt loop (W_d on the passenger lateral acceleration's spectrum per output frequency,
    every alias below 200 Hz beyond the band) is within 1e-4 of the continuous evaluator's at 20 kHz (measured
    3e-5) and further from it at 100 Hz."""
    ev, ctrl, cont = cf8
    cont = cont["n_mv"]
    fine = sampled_tilt_metrics(ev, ctrl, 20000.0, only=("comfort",))["n_mv"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SampleRateWarning)
        coarse = sampled_tilt_metrics(ev, ctrl, 100.0, only=("comfort",))["n_mv"]
    assert fine == pytest.approx(cont, rel=1e-4)
    assert abs(coarse - cont) > 10 * abs(fine - cont)


def test_a_computation_delay_costs_phase_and_a_low_rate_is_unstable(cf8):
    ev, ctrl, _ = cf8
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SampleRateWarning)
        now = sampled_tilt_metrics(ev, ctrl, 100.0, only=("loop",))
        late = sampled_tilt_metrics(ev, ctrl, 100.0, delay=1, only=("loop",))
        slow = sampled_tilt_metrics(ev, ctrl, 2.0)
    assert late["phase_margin_deg"] < now["phase_margin_deg"] - 0.1
    assert slow["stable"] is False and "pct_standing" not in slow


@pytest.mark.parametrize("delay", [0, 1])
def test_design_plant_loop_stability_against_python_control(cf8, delay):
    """The sampled loop around the loop plant (eq. (6)) whose margins are reported: stable or not as python-control's
    ZOH discretisation of eq. (6) closed with the same discrete controller says (its poles inside the unit circle),
    at rates from where it holds to where it fails."""
    import control
    from scipy.signal import sos2zpk

    from railtune.implementation.sampled_tilt import _loop_plant_ss

    ev, ctrl, _ = cf8
    G = _loop_plant_ss(ev)
    verdicts = []
    for fs in (4.0, 8.0, 15.0, 30.0, 100.0):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SampleRateWarning)
            ours = sampled_tilt_metrics(ev, ctrl, fs, delay=delay, only=("loop",))
            dc = digital_controller(ctrl, fs, "tustin", None, legacy="K")
        if not ours["stable"]:
            assert "design_plant_closed_loop_stable" not in ours
            continue
        Gd = control.c2d(control.ss(G.A, G.B, G.C, G.D), 1.0 / fs, "zoh")
        # the measurement is taken just before the update (the command of the previous period in its D term)
        Gd = control.ss(Gd.A, Gd.B, Gd.C, 0.0, 1.0 / fs) + control.ss([[0.0]], [[1.0]], Gd.D, 0.0, 1.0 / fs)
        z, p, k = dc.discrete if dc.discrete is not None else sos2zpk(dc.sos)
        Kd = control.tf(np.real(np.poly(z)) * k, np.real(np.poly(p)), 1.0 / fs)
        if delay:
            Kd = Kd * control.tf([1.0], [1.0, 0.0], 1.0 / fs)
        loop = control.feedback(Gd, Kd)
        reference = bool(np.all(np.abs(loop.poles()) < 1.0 - 1e-12))
        assert ours["design_plant_closed_loop_stable"] == reference, fs
        verdicts.append(reference)
    assert verdicts and all(verdicts[-2:])                       # stable at the usual rates


def test_cli_assess_tilt_with_a_sample_rate(cf8, capsys):
    ev, ctrl, _ = cf8
    assert main(["assess", "tilt", "--controller", "table4", "--set", "row=CF8", "fs=500", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert list(out) == [*TILT_METRIC_KEYS, *TILT_EXTRA_KEYS, "fs_hz", "c2d", "delay", "substeps",
                         "ride_quality_abs_error_pct_g", "aa_hz", "design_plant_closed_loop_stable"]
    assert out["design_plant_closed_loop_stable"] is True
    direct = sampled_tilt_metrics(ev, ctrl, 500.0)
    for k in COMPARED:
        assert out[k] == pytest.approx(direct[k], rel=1e-12), k
    assert out["robust_stability_peak"] is None
    assert out["n_mv"] == pytest.approx(sampled_tilt_metrics(ev, ctrl, 500.0, only=("comfort",))["n_mv"], rel=1e-12)
    for argv, fragment in ((["--controller", "precedence", "--set", "fs=500"],
                            "fs=500.0 is invalid: expected 0 for the non-tilting vehicle and tilt with precedence"),
                           (["--controller", "table4", "--set", "fs=-1"], "fs=-1.0 is invalid"),
                           (["--controller", "table4", "--set", "fs=500", "delay=2"], "delay=2 is invalid")):
        assert main(["assess", "tilt", *argv]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and fragment in err[0], err


def test_smallest_coefficient_word_keeps_the_metrics(cf8):
    ev, ctrl, cont = cf8
    word, values = smallest_tilt_word(ev, ctrl, 200.0, cont)
    assert word == 14                                                   # measured on this evaluator
    for k in ("pct_standing", "ride_quality_pct_g"):
        assert abs(values[k] / cont[k] - 1.0) <= 0.01


def test_antialias_filter_is_the_butterworth():
    from railtune.implementation.sampled import antialias_filter

    for order in (1, 2, 4):
        F = antialias_filter(50.0, order)
        w = 2.0 * np.pi * np.array([1e-6, 50.0, 500.0])
        g = np.abs(F.freqresp(w)[:, 0, 0])
        assert g[0] == pytest.approx(1.0, rel=1e-9) and g[1] == pytest.approx(2 ** -0.5, rel=1e-9)
        assert g[2] == pytest.approx(10.0 ** -order, rel=0.01)             # n-th order roll-off
    for kwargs, fragment in (({"aa_hz": 0.0}, "aa_hz=0.0 is invalid"), ({"aa_hz": 50.0, "order": 9},
                                                                           "aa_order=9 is invalid")):
        with pytest.raises(Exception, match=fragment.replace("(", r"\(")):
            antialias_filter(**kwargs)


def test_antialias_filter_in_the_sampled_loops(cf8):
    """Vertical: the Lyapunov-exact ride quality with the filter equals the aliasing formula with the filter on the
    measurement path; a filter far above the band changes nothing (1e-4). Tilt: a low cut-off costs phase."""
    from railtune.implementation.sampled import antialias_filter, with_antialias

    qc, irr, fs = QuarterCar(), VerticalIrregularity(), 50.0
    ctrl = make_controller("skyhook", {"c_t": 79.61e3})
    exact = sampled_metrics(qc, ctrl, fs, irregularity=irr, aa_hz=10.0, aa_order=2)
    plain = sampled_metrics(qc, ctrl, fs, irregularity=irr)
    far = sampled_metrics(qc, ctrl, fs, irregularity=irr, aa_hz=1e5)
    assert far["ride_quality_pct_g"] == pytest.approx(plain["ride_quality_pct_g"], rel=1e-4)
    P, F = qc.state_space(), antialias_filter(10.0, 2)
    iy, iu, iw = P.output_index("zm_dot"), P.input_index("f_a"), P.input_index("zr_dot")
    A, Bu, _, Cy, Dyu = with_antialias(P.A, P.B[:, [iu]], P.B[:, [iw]], P.C[iy], 0.0, P.D[iy, [iw]], F)
    f = np.geomspace(1e-4, 2e4, 40000)
    w = 2.0 * np.pi * f
    z = np.exp(1j * w / fs)
    dc = digital_controller(ctrl, fs, legacy="-K")

    def resp(out, inp):
        return lambda nu: P.select(inputs=inp, outputs=out).freqresp(np.asarray(nu, float))[:, 0, 0]

    Pew = resp("zm_dot", "zr_dot")(w) * F.freqresp(w)[:, 0, 0]
    power, _ = aliased_power(w, resp("zm_ddot", "zr_dot")(w), resp("zm_ddot", "f_a"), Pew,
                             _discrete_plant(A, Bu[:, 0], Cy, Dyu, 1.0 / fs, z), dc.freqresp(w), fs, 100)
    rq = to_pct_g(math.sqrt(float(np.trapezoid(power, f)) * irr.velocity_psd_level))
    assert rq == pytest.approx(exact["ride_quality_pct_g"], rel=1e-3)
    assert abs(exact["ride_quality_pct_g"] / plain["ride_quality_pct_g"] - 1.0) > 1e-3   # the filter matters
    ev, tilt, _ = cf8
    low = sampled_tilt_metrics(ev, tilt, 500.0, only=("loop",), aa_hz=2.0)
    none = sampled_tilt_metrics(ev, tilt, 500.0, only=("loop",))
    assert low["phase_margin_deg"] < none["phase_margin_deg"] - 1.0
