"""Digital controllers and their C code (issue 17, first steps): discretisation against SciPy's, the Tustin
identity as a property, and the generated C99 compiled with the system compiler and run on its test vectors
(float output equal to the Python discrete simulation to 1e-9 relative: measured 0, the same operations)."""

from __future__ import annotations

import math
import re
import shutil
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal

from railtune.cli.main import main
from railtune.controllers.registry import make_controller
from railtune.errors import ParameterError
from railtune.implementation.ccode import c_sources
from railtune.implementation.digital import SampleRateWarning, digital_controller
from railtune.lti.c2d import c2d_zpk
from railtune.lti.minimal import minimal_zpk
from railtune.models.base import controller_realisation

CONTROLLERS = {
    "CF8": (make_controller("table4", {"row": "CF8"}), 500.0),
    "iCsky": (make_controller("self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59, "zeta": 0.707}), 200.0),
    "tpCsky-oustaloup": (make_controller("fo-skyhook", {"k_t": 42286.7, "n": 1.14, "approx": "oustaloup",
                                                        "approx_order": 3, "band": "0.01:100"}), 1000.0),
}


def _zpk(ctrl):
    return minimal_zpk(controller_realisation(ctrl))


@pytest.mark.parametrize("name", CONTROLLERS)
@pytest.mark.parametrize("method, scipy_method", [("tustin", "bilinear"), ("zoh", "zoh")])
def test_discretisation_equals_scipy(name, method, scipy_method):
    """The discrete K(z) of our Tustin and ZOH equals scipy.signal.cont2discrete's (an outside reference) on
    the unit circle to 1e-9 relative."""
    ctrl, fs = CONTROLLERS[name]
    z, p, k = _zpk(ctrl)
    zd, pd, kd = c2d_zpk(z, p, k, fs, method)
    num, den, _ = signal.cont2discrete(signal.zpk2tf(z, p, k), 1 / fs, method=scipy_method)
    w = np.linspace(0.01, 0.95 * math.pi, 50)
    ours = kd * np.prod(np.exp(1j * w)[:, None] - zd, axis=1) / np.prod(np.exp(1j * w)[:, None] - pd, axis=1)
    ref = signal.freqz(np.ravel(num), den, worN=w)[1]
    assert np.allclose(ours, ref, rtol=1e-9, atol=1e-12 * np.max(np.abs(ref)))


@settings(max_examples=40, deadline=None)
@given(wn=st.floats(0.5, 200.0), zeta=st.floats(0.1, 2.0), wz=st.floats(0.1, 100.0), fs=st.floats(50.0, 5000.0),
       frac=st.floats(0.01, 0.45))
def test_tustin_is_the_warped_frequency_map(wn, zeta, wz, fs, frac):
    """Property: K_d(e^{jωT}) = K(j c tan(ωT/2)), c = 2 f_s — and with prewarping at f_w, K_d = K exactly at f_w."""
    p = np.roots([1.0, 2 * zeta * wn, wn * wn])
    z, k = np.array([-wz]), wn * wn / wz
    zd, pd, kd = c2d_zpk(z, p, k, fs, "tustin")
    w = 2 * math.pi * fs * np.array([0.05, 0.2, 0.4])
    ez = np.exp(1j * w / fs)
    Kd = kd * np.prod(ez[:, None] - zd, axis=1) / np.prod(ez[:, None] - pd, axis=1)
    s = 1j * 2 * fs * np.tan(w / (2 * fs))
    Kc = k * np.prod(s[:, None] - z, axis=1) / np.prod(s[:, None] - p, axis=1)
    assert np.allclose(Kd, Kc, rtol=1e-8)
    fw = frac * fs
    zd, pd, kd = c2d_zpk(z, p, k, fs, "tustin", prewarp_hz=fw)
    ez, s0 = np.exp(2j * math.pi * fw / fs), 2j * math.pi * fw
    Kd = kd * np.prod(ez - zd) / np.prod(ez - pd)
    assert Kd == pytest.approx(k * np.prod(s0 - z) / np.prod(s0 - p), rel=1e-8)


def test_matched_maps_poles_and_keeps_the_gain():
    ctrl, fs = CONTROLLERS["iCsky"]                    # a zero at s = 0: the gain is matched at fs/20
    z, p, k = _zpk(ctrl)
    zd, pd, kd = c2d_zpk(z, p, k, fs, "matched")
    assert np.allclose(np.sort_complex(pd), np.sort_complex(np.exp(p / fs)))
    f = 0.05 * fs
    Kd = kd * np.prod(np.exp(2j * math.pi * f / fs) - zd) / np.prod(np.exp(2j * math.pi * f / fs) - pd)
    Kc = k * np.prod(2j * math.pi * f - z) / np.prod(2j * math.pi * f - p)
    assert abs(Kd) == pytest.approx(abs(Kc), rel=1e-12)


def test_digital_controller_follows_the_design_in_band():
    """At 500 Hz the Tustin CF8 PID is within 0.04 % of K(s) below 5 Hz (the tilt loop's band)."""
    ctrl, fs = CONTROLLERS["CF8"]
    dc = digital_controller(ctrl, fs)
    w = 2 * math.pi * np.array([0.1, 1.0, 5.0])
    K = controller_realisation(ctrl).freqresp(w)[:, 0, 0]
    assert np.max(np.abs(dc.freqresp(w) / K - 1)) < 4e-4
    assert dc.is_stable()


def test_sample_rate_rules():
    ctrl, _ = CONTROLLERS["CF8"]                       # derivative filter pole 1000 rad/s = 159 Hz
    with pytest.warns(SampleRateWarning, match="fs=200 Hz is below twice the fastest controller pole"):
        digital_controller(ctrl, 200.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SampleRateWarning)
        digital_controller(ctrl, 400.0)
    for bad in (0.0, -5.0, math.inf):
        with pytest.raises(ParameterError, match="fs="):
            digital_controller(ctrl, bad)
    with pytest.raises(ParameterError, match="prewarp_hz=300.0 is invalid: expected a frequency below fs/2"):
        digital_controller(ctrl, 500.0, prewarp_hz=300.0)
    with pytest.raises(ParameterError, match="method='euler' is invalid"):
        digital_controller(ctrl, 500.0, "euler")


# ------------------------------------------------------------------------------------------------ C code
CC = shutil.which("cc") or shutil.which("gcc")


def _compile_and_check(folder: Path) -> str:
    exe = folder / "check"
    subprocess.run([CC, "-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-O2", "controller.c",
                    "controller_check.c", "-lm", "-o", str(exe)], cwd=folder, check=True, capture_output=True)
    run = subprocess.run([str(exe), "test_vectors.csv"], cwd=folder, capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stdout + run.stderr
    return run.stdout.strip()


@pytest.mark.skipif(CC is None, reason="no C compiler (make test installs gcc)")
@pytest.mark.parametrize("name", CONTROLLERS)
@pytest.mark.parametrize("method", ["tustin", "zoh", "matched"])
def test_generated_c_runs_the_test_vectors(tmp_path, name, method):
    ctrl, fs = CONTROLLERS[name]
    dc = digital_controller(ctrl, fs, method)
    files = c_sources(dc, {"design": name})
    for fname, text in files.items():
        (tmp_path / fname).write_text(text)
    assert float(_compile_and_check(tmp_path)) <= 1e-9
    src = files["controller.c"] + files["controller.h"]
    assert not re.search(r"\b(malloc|calloc|realloc|free)\b", src)            # no allocation
    # the vectors are the Python simulation: u = −K y through the sections, from rest
    y = np.loadtxt(tmp_path / "test_vectors.csv", delimiter=",", skiprows=1)
    assert np.allclose(y[:, 1], -signal.sosfilt(dc.sos, y[:, 0]), rtol=0, atol=1e-15 * np.abs(y[:, 1]).max())


@pytest.mark.skipif(CC is None, reason="no C compiler (make test installs gcc)")
def test_cli_export_c(tmp_path, capsys):
    out = tmp_path / "cf8"
    assert main(["export", "c", "--model", "tilt", "--controller", "table4", "--set", "row=CF8", "--fs", "500",
                 "--out", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["controller.c", "controller.h", "controller_check.c", "manifest.json", "test_vectors.csv"]
    assert "design: tilt / table4: row=CF8" in (out / "controller.h").read_text()
    assert float(_compile_and_check(out)) <= 1e-9
    assert main(["export", "c", "--model", "tilt", "--controller", "table4", "--set", "row=CF8", "--fs", "200",
                 "--out", str(tmp_path / "slow")]) == 0
    assert "warning: fs=200 Hz is below twice the fastest controller pole" in capsys.readouterr().err


@pytest.mark.parametrize("argv, fragment", [
    (["--fs", "0"], "fs=0.0 is invalid: expected a finite number > 0 Hz"),
    (["--fs", "500", "--method", "euler"], "method='euler' is invalid: expected one of tustin, zoh, matched"),
    (["--fs", "500", "--prefix", "9lives"], "prefix='9lives' is invalid: expected a C identifier"),
    (["--fs", "500", "--prewarp-hz", "250"], "prewarp_hz=250.0 is invalid: expected a frequency below fs/2"),
])
def test_cli_export_bad_input(tmp_path, capsys, argv, fragment):
    code = main(["export", "c", "--model", "tilt", "--controller", "table4", "--out", str(tmp_path / "x"), *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and fragment in err[0], err
    assert not (tmp_path / "x").exists()


# ------------------------------------------------------------------------------------------------ fixed point
def test_quantised_coefficients_are_the_stored_words():
    from railtune.implementation.fixedpoint import quantise

    dc = digital_controller(*CONTROLLERS["tpCsky-oustaloup"])
    q = quantise(dc, 20)
    for row, ints, (fb, fa) in zip(q.sos, q.integers, q.frac_bits):
        assert np.array_equal(row[[0, 1, 2]], ints[:3] / 2.0 ** fb)
        assert np.array_equal(row[[4, 5]], ints[3:] / 2.0 ** fa)
        assert np.all(np.abs(ints) < 2 ** 19)                   # they fit the 20-bit word
    q64 = quantise(dc, 64)
    assert q64.max_gain_change < 1e-12 and q64.pole_shift < 1e-12 and q64.stable


@pytest.mark.parametrize("name", CONTROLLERS)
def test_smallest_word_is_the_smallest(name):
    """The smallest word meets the 1 % tolerance (gain and phase in rad over 0.1 Hz … 0.4 fs) and is stable; one
    bit less does not (measured: CF8 24, iCsky 21, tpCsky 27 bits at 500/200/1000 Hz)."""
    from railtune.implementation.fixedpoint import quantise, smallest_word

    dc = digital_controller(*CONTROLLERS[name])
    q = smallest_word(dc, 0.01)
    assert q.stable and q.max_gain_change <= 0.01 and math.radians(q.max_phase_change_deg) <= 0.01
    try:
        less = quantise(dc, q.word_bits - 1)
    except ParameterError:
        return                                                  # the word cannot even hold the coefficients
    assert not (less.stable and less.max_gain_change <= 0.01 and math.radians(less.max_phase_change_deg) <= 0.01)


def test_fixed_point_bad_input():
    from railtune.implementation.fixedpoint import quantise, smallest_word

    dc = digital_controller(*CONTROLLERS["CF8"])
    for w, frag in ((7, "word_bits=7 is invalid: expected an integer >= 8"),
                    (65, "word_bits=65 is invalid: expected an integer in [8, 64]")):
        with pytest.raises(ParameterError, match=re.escape(frag)):
            quantise(dc, w)
    with pytest.raises(ParameterError, match="word_bits=8 is invalid: expected at least 9 bits"):
        quantise(digital_controller(*CONTROLLERS["iCsky"]), 8)
    with pytest.raises(ParameterError, match="band_hz"):
        quantise(dc, 16, band_hz=(10.0, 300.0))
    with pytest.raises(ParameterError, match="tolerance=0.0"):
        smallest_word(dc, 0.0)


@pytest.mark.skipif(CC is None, reason="no C compiler (make test installs gcc)")
def test_cli_export_c_from_a_study_file(tmp_path, capsys):
    """`railtune export c --study FILE --name NAME`: the study's controller as its run builds it."""
    study = Path(__file__).resolve().parents[1] / "examples" / "studies" / "tilt-precedence.toml"
    out = tmp_path / "cf8"
    assert main(["export", "c", "--study", str(study), "--name", "cf8", "--fs", "500", "--out", str(out)]) == 0
    assert "study tilt-precedence (tilt), controller cf8" in (out / "controller.h").read_text()
    assert float(_compile_and_check(out)) <= 1e-9
    direct = digital_controller(make_controller("table4", {"row": "CF8"}), 500.0)
    vec = np.loadtxt(out / "test_vectors.csv", delimiter=",", skiprows=1)
    assert np.array_equal(vec[:, 1], direct.step_output(vec[:, 0]))
    capsys.readouterr()
    for argv, fragment in ((["--fs", "500"], "--name=None is invalid: expected one of following, leading, cf8"),
                           (["--name", "following", "--fs", "500"], "a feedback controller K(s)"),
                           (["--name", "cf9", "--fs", "500"], "--name='cf9' is invalid")):
        assert main(["export", "c", "--study", str(study), "--out", str(tmp_path / "x"), *argv]) == 2
        assert fragment in capsys.readouterr().err


# ------------------------------------------------------------------------------------------------ sampled data
@pytest.fixture(scope="module")
def quarter_car_designs():
    from railtune.metrics import assess_quarter_car
    from railtune.models import QuarterCar

    qc = QuarterCar()
    iCsky = make_controller("self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59, "zeta": 0.707})
    return qc, iCsky, assess_quarter_car(qc, iCsky).as_dict()


def test_sampled_data_metrics_converge_to_the_continuous_design(quarter_car_designs):
    """ZOH, sampling and K(z) exact: as f_s grows every metric tends to the continuous design's — within 0.1 %
    at 1 kHz and 0.02 % at 5 kHz (measured 0.04 % / 0.009 % on ride quality), closer at each step."""
    from railtune.implementation.sampled import sampled_metrics

    qc, ctrl, cont = quarter_car_designs
    gaps = []
    for fs, tol in ((200.0, 0.01), (1000.0, 1e-3), (5000.0, 2e-4)):
        m = sampled_metrics(qc, ctrl, fs, substeps=4)
        assert m["stable"] and m["ride_quality_abs_error_pct_g"] < 1e-9
        rel = {k: abs(m[k] / cont[k] - 1) for k in ("ride_quality_pct_g", "max_deflection_mm", "min_damping_pct",
                                                     "sensitivity_peak")}
        assert max(rel.values()) < 5 * tol, rel
        assert rel["ride_quality_pct_g"] < tol
        gaps.append(rel["ride_quality_pct_g"])
    assert gaps == sorted(gaps, reverse=True)


def test_computation_delay_and_instability(quarter_car_designs):
    from railtune.implementation.sampled import sampled_metrics

    qc, ctrl, _ = quarter_car_designs
    a = sampled_metrics(qc, ctrl, 100.0, only=("ride_quality_pct_g", "min_damping_pct"))
    b = sampled_metrics(qc, ctrl, 100.0, delay=1, only=("ride_quality_pct_g", "min_damping_pct"))
    assert a["ride_quality_pct_g"] != b["ride_quality_pct_g"] and b["stable"]
    # a stiff skyhook sampled slowly with a delay goes unstable: infeasible, every metric None
    hard = make_controller("skyhook", {"c_t": 5e6})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = sampled_metrics(qc, hard, 25.0, delay=1)
    assert m["stable"] is False and m["ride_quality_pct_g"] is None
    with pytest.raises(ParameterError, match="delay=2 is invalid: expected 0 or 1 sample"):
        sampled_metrics(qc, ctrl, 100.0, delay=2)
    from railtune.track import VerticalIrregularity

    with pytest.raises(ParameterError, match="track='ore-b176-low' is invalid"):
        sampled_metrics(qc, ctrl, 100.0, irregularity=VerticalIrregularity(track="ore-b176-low"))


def test_lowest_sample_rate(quarter_car_designs):
    """The lowest standard rate from which ride quality stays within 1 % of continuous (iCsky: 50 Hz, measured
    −0.8 %; 25 Hz is −1.4 %)."""
    from railtune.implementation.sampled import lowest_sample_rate

    qc, ctrl, cont = quarter_car_designs
    lowest, values = lowest_sample_rate(qc, ctrl, cont["ride_quality_pct_g"], tolerance=0.01)
    assert lowest == 50.0
    assert abs(values[25.0] / cont["ride_quality_pct_g"] - 1) > 0.01
    assert all(abs(values[f] / cont["ride_quality_pct_g"] - 1) <= 0.01 for f in values if f >= 50.0)


def test_paper_designs_on_the_train():
    """fo-skyhook-2018's report section: every designed scheme gets its lowest standard sample rate (ride quality
    within 1 % of continuous) and the smallest word at it; measured on the published tpCsky and iCsky optim.-A:
    25 Hz / 17 bits and 50 Hz / 18 bits, the N=5 approximant 0.4 % from exact tpCsky."""
    from railtune.controllers import SelfZeroSkyhook
    from railtune.studies.papers.fo_skyhook_2018.config import StudyConfig
    from railtune.studies.papers.fo_skyhook_2018.implementation import implementation_table

    ctrls = {"tpCsky": make_controller("fo-skyhook", {"k_t": 42286.7, "n": 1.14}),
             "iCsky (optim.-A)": SelfZeroSkyhook(79.61e3, 1.59, 0.707)}
    t = implementation_table(StudyConfig(), ctrls).set_index("scheme")
    assert t.loc["tpCsky", "lowest fs within 1 % [Hz]"] == 25.0 and t.loc["iCsky (optim.-A)",
                                                                         "lowest fs within 1 % [Hz]"] == 50.0
    assert list(t["smallest word at that fs [bits]"]) == [17, 18]
    # the whole arithmetic (rounding noise included) judged by ride quality, |z̈| <= 5 m/s²: measured 19 and 15
    # bits — tpCsky needs more than its coefficients (its slow Oustaloup pole), iCsky less (ride quality forgives
    # a 1 % error of K(e^jwT) far from its band)
    assert list(t["smallest arithmetic word, |y| <= 5 m/s^2 [bits]"]) == [19, 15]
    assert abs(t.loc["tpCsky", "approximant error vs exact [%]"]) < 0.5
    assert (t["ride quality at that fs [%]"].abs() <= 1.0).all()


def test_cli_assess_with_a_sample_rate(capsys, quarter_car_designs):
    """`railtune assess quarter-car … --set fs=200 delay=1`: the sampled-data loop through the spec layer, the
    contract keys first and equal to sampled_metrics; the passive vehicle (no digital controller) refuses fs > 0
    by name."""
    import json

    from railtune.implementation.sampled import sampled_metrics

    qc, ctrl, _ = quarter_car_designs
    argv = ["assess", "quarter-car", "--controller", "self-zero-skyhook", "--set", "c_t=79.61e3", "w_fc=1.59",
            "zeta=0.707", "fs=200", "delay=1", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert list(out)[:5] == ["ride_quality_pct_g", "max_deflection_mm", "min_damping_pct", "sensitivity_peak",
                             "stable"]
    direct = sampled_metrics(qc, ctrl, 200.0, delay=1)
    for k in ("ride_quality_pct_g", "max_deflection_mm", "min_damping_pct", "sensitivity_peak"):
        assert out[k] == pytest.approx(direct[k], rel=1e-12)
    assert out["fs_hz"] == 200.0 and out["delay"] == 1 and out["c2d"] == "tustin"
    assert main(["assess", "side-view", "--controller", "passive", "--set", "fs=500"]) == 2
    assert "fs=500.0 is invalid: expected 0 for the passive vehicle" in capsys.readouterr().err


def test_sampled_n_mv_tends_to_the_continuous(quarter_car_designs):
    """N_MV of the sampled quarter car (W_b on the body acceleration's time-averaged spectrum per output frequency,
    :func:`railtune.implementation.harmonic.sampled_n_mv`) is within 1e-3 of the continuous evaluator's exact-moment
    N_MV at 5 kHz (measured 4e-4) and further from it at 100 Hz; ``railtune assess … fs=`` reports it."""
    from railtune.implementation.sampled import sampled_metrics
    from railtune.metrics.quarter_car_evaluator import VerticalEvaluator

    qc, ctrl, _ = quarter_car_designs
    cont = VerticalEvaluator(qc).assess(ctrl, only=frozenset({"n_mv"})).n_mv
    fine = sampled_metrics(qc, ctrl, 5000.0, only=("n_mv",))["n_mv"]
    coarse = sampled_metrics(qc, ctrl, 100.0, only=("n_mv",))["n_mv"]
    assert fine == pytest.approx(cont, rel=1e-3)
    assert abs(coarse - cont) > abs(fine - cont)


def test_sampled_loop_metrics_tend_to_the_continuous(quarter_car_designs):
    """The margins, ‖T‖∞ and ‖K S‖∞ of the sampled quarter car's L = K(z) z^{−d} P_d(z) (``loop``) are within
    2e-3 of the continuous evaluator's at 5 kHz and further at 200 Hz with a delay; ``railtune assess`` has them."""
    from railtune.implementation.sampled import assess_sampled, sampled_metrics
    from railtune.lti.loop import RESPONSE_LOOP_KEYS
    from railtune.metrics.quarter_car_evaluator import VerticalEvaluator

    qc, ctrl, _ = quarter_car_designs
    cont = VerticalEvaluator(qc).assess(ctrl, only=frozenset(RESPONSE_LOOP_KEYS)).as_dict()
    fine = sampled_metrics(qc, ctrl, 5000.0, only=("loop",))
    coarse = sampled_metrics(qc, ctrl, 200.0, delay=1, only=("loop",))
    for k in RESPONSE_LOOP_KEYS:
        assert fine[k] == pytest.approx(cont[k], rel=2e-3), k
        assert abs(coarse[k] - cont[k]) > abs(fine[k] - cont[k]), k
    out = assess_sampled(VerticalEvaluator(qc), ctrl, 5000.0).as_dict()
    assert all(out[k] == pytest.approx(fine[k], rel=1e-12) for k in RESPONSE_LOOP_KEYS)


def test_held_loop_outputs_are_exact_wherever_the_knots_fall(quarter_car_designs):
    """The deflection of the sampled loop on the gradient (superposition: the track's part exact at every knot)
    is the same at common times on sub-grids of 4 and 12 points per sample, at 333 Hz where the gradient's knot
    (1.1 s) falls between sub-grid points — to 1e-10 relative (a sub-grid with the track linear between its points
    moved it by 1e-7)."""
    from railtune.implementation.sampled import held_loop_outputs, sampled_loop
    from railtune.track import GradientProfile

    qc, ctrl, _ = quarter_car_designs
    loop = sampled_loop(qc, ctrl, 333.0)
    knots = GradientProfile().velocity_knots()
    assert (knots[0][1] * 333.0 * 12) % 1 > 1e-6                   # the knot is off both sub-grids

    def run(substeps: int) -> np.ndarray:
        return held_loop_outputs(loop.A, loop.Bw, loop.Bu, loop.Cz[1:2], loop.Dzu[1:2], loop.Abig, loop.F[None],
                                 loop.Phi, loop.Gam, loop.T, substeps, 1500, *knots)[:, 0]

    coarse, fine = run(4), run(12)
    np.testing.assert_allclose(fine[::3], coarse, rtol=1e-10, atol=1e-12 * np.max(np.abs(coarse)))


@pytest.mark.parametrize("options, fragment", [({"substeps": 0}, "substeps=0"), ({"duration_s": -1.0}, "duration_s=-1"),
                                               ({"duration_s": float("nan")}, "duration_s=nan"),
                                               ({"order": 1}, "order=1")])
def test_sampled_metrics_options_are_checked(quarter_car_designs, options, fragment):
    from railtune.errors import ParameterError
    from railtune.implementation.sampled import sampled_metrics

    qc, ctrl, _ = quarter_car_designs
    with pytest.raises(ParameterError, match=fragment):
        sampled_metrics(qc, ctrl, 200.0, **options)
