"""Fixed-point arithmetic and its C code (issue 17, items 3 and 4).

The compiled fixed-point C equals railtune's bit-exact model of the same arithmetic (error 0, its check program
exits 1 otherwise); the model's command stays within the stated worst-case bound of the exact-arithmetic output
of the same quantised sections (a property over random stable sections, hypothesis) and its r.m.s. rounding
noise is what the uniform-noise model predicts (measured within 10 %)."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import fmpy
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from railtune.cli.main import main
from railtune.controllers.registry import make_controller
from railtune.errors import ParameterError
from railtune.implementation.ccode import c_sources
from railtune.implementation.digital import DigitalController, digital_controller
from railtune.implementation.fixedarith import fixed_point
from railtune.implementation.fmu import export_fmu

CC = shutil.which("cc") or shutil.which("gcc")
CASES = {
    "iCsky": (make_controller("self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59}), 200.0, "-K", None),
    "tpCsky-oustaloup": (make_controller("fo-skyhook", {"k_t": 42286.7, "n": 1.14, "approx": "oustaloup",
                                                        "approx_order": 3, "band": "0.01:100"}), 1000.0, "-K", 10.0),
    "CF8": (make_controller("table4", {"row": "CF8"}), 500.0, "K", 60.0),
}


def _dc(name: str) -> tuple[DigitalController, float | None]:
    ctrl, fs, legacy, horizon = CASES[name]
    return digital_controller(ctrl, fs, legacy=legacy), horizon


def _check(folder: Path) -> str:
    subprocess.run([CC, "-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-O2", "controller.c",
                    "controller_check.c", "-lm", "-o", "check"], cwd=folder, check=True, capture_output=True)
    run = subprocess.run(["./check"], cwd=folder, capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stdout + run.stderr
    return run.stdout.strip()


@pytest.mark.skipif(CC is None, reason="no C compiler (make test installs gcc)")
@pytest.mark.parametrize("name", CASES)
@pytest.mark.parametrize("word", [16, 24])
def test_fixed_point_c_is_the_model_bit_for_bit(tmp_path, name, word):
    dc, horizon = _dc(name)
    fp = fixed_point(dc, word, 1.0, horizon)
    for fname, text in c_sources(dc, {"design": name}, fixed=fp).items():
        (tmp_path / fname).write_text(text)
    assert _check(tmp_path).startswith("0.000e+00 (saturations ")
    vectors = np.loadtxt(tmp_path / "test_vectors.csv", delimiter=",", skiprows=1)
    u, saturations = fp.simulate(vectors[:, 0])
    assert np.array_equal(u, vectors[:, 1])
    if saturations == 0:                               # the bound is a statement about runs without saturation
        assert np.max(np.abs(u - fp.reference_output(vectors[:, 0]))) <= fp.error_bound
    text = (tmp_path / "controller.h").read_text()
    assert f"fixed point: {word}-bit words" in text and "error bound |u_fixed - u| <=" in text


def test_rounding_noise_matches_the_uniform_model():
    dc, _ = _dc("iCsky")
    fp = fixed_point(dc, 20, 1.0)
    y = np.random.default_rng(3).uniform(-0.9, 0.9, 20000)
    u, saturations = fp.simulate(y)
    assert saturations == 0
    noise = (u - fp.reference_output(y))[2000:]
    assert np.std(noise) == pytest.approx(fp.noise_rms, rel=0.1)
    assert np.max(np.abs(noise)) <= fp.error_bound


@st.composite
def _sections(draw):
    n = draw(st.integers(1, 3))
    rows = []
    for _ in range(n):
        r = draw(st.floats(0.05, 0.995))
        theta = draw(st.floats(0.0, np.pi))
        b0 = draw(st.floats(0.1, 3.0))                  # a nonzero numerator (K = 0 has no relative change)
        b12 = draw(st.lists(st.floats(-3.0, 3.0), min_size=2, max_size=2))
        rows.append([b0, *b12, 1.0, -2.0 * r * np.cos(theta), r * r])
    return np.array(rows)


@settings(max_examples=40, deadline=None)
@given(sos=_sections(), word=st.integers(10, 28), seed=st.integers(0, 2 ** 16))
def test_fixed_point_error_is_within_its_bound(sos, word, seed):
    dc = DigitalController(sos, 100.0, "tustin", None, (np.zeros(0), np.zeros(0), 1.0))
    try:
        fp = fixed_point(dc, word, 2.0)
    except ParameterError as exc:   # a word too short (coefficients, a pole quantised onto |z| = 1) or too long
        assert exc.name == "word_bits"
        return
    y = np.random.default_rng(seed).uniform(-2.0, 2.0, 600)
    u, saturations = fp.simulate(y)
    assume(saturations == 0)
    assert np.max(np.abs(u - fp.reference_output(y))) <= fp.error_bound


@pytest.mark.parametrize("kwargs, fragment", [
    ({"word_bits": 7}, "word_bits=7 is invalid: expected an integer in [8, 32]"),
    ({"word_bits": 33}, "word_bits=33 is invalid: expected an integer in [8, 32]"),
    ({"word_bits": 16, "full_scale": 0.0}, "full_scale=0.0 is invalid"),
    ({"word_bits": 16, "full_scale": float("inf")}, "full_scale=inf is invalid"),
    ({"word_bits": 16, "horizon_s": -1.0}, "horizon_s=-1.0 is invalid"),
    ({"word_bits": 16, "guard_bits": 9}, "guard_bits=9 is invalid: expected an integer in [0, 8]"),
])
def test_fixed_point_bad_input(kwargs, fragment):
    dc, _ = _dc("iCsky")
    with pytest.raises(ParameterError) as err:
        fixed_point(dc, **kwargs)
    assert fragment in str(err.value)


def test_a_pole_quantised_onto_the_unit_circle_asks_for_a_longer_word():
    """Found by hypothesis: z² − 1.9375 z + 0.93847656 (poles 0.969) in 10 bits becomes (z − 1)(z − 0.9375)."""
    sos = np.array([[1.0, 0.0, 0.0, 1.0, -1.9375, 0.93847656]])
    dc = DigitalController(sos, 100.0, "tustin", None, (np.zeros(0), np.zeros(0), 1.0))
    with pytest.raises(ParameterError, match=r"word_bits=10 is invalid: expected a longer word: quantised to it, a "
                                             r"pole moves onto the unit circle \(\|z\| = 1"):
        fixed_point(dc, 10, 2.0)
    assert fixed_point(dc, 16, 2.0).error_bound > 0


def test_an_integrator_needs_a_horizon():
    dc, _ = _dc("CF8")
    with pytest.raises(ParameterError, match=r"horizon_s=None is invalid: expected a run length in seconds: the "
                                             r"controller has a pole on the unit circle"):
        fixed_point(dc, 24)
    short, long_ = fixed_point(dc, 24, horizon_s=1.0), fixed_point(dc, 24, horizon_s=100.0)
    assert long_.error_bound > 10 * short.error_bound   # an integrator accumulates its rounding over the run


@pytest.mark.skipif(CC is None, reason="no C compiler (make test installs gcc)")
def test_cli_export_fixed_and_its_fmu(tmp_path, capsys):
    out = tmp_path / "cf8"
    assert main(["export", "c", "--model", "tilt", "--controller", "table4", "--set", "row=CF8", "--fs", "500",
                 "--fixed", "24", "--full-scale", "0.2", "--horizon-s", "600", "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert "railtune: fixed point 24 bits: error bound" in said and "rounding noise r.m.s." in said
    fixed = json.loads((out / "manifest.json").read_text())["config"]["fixed"]
    assert fixed["word_bits"] == 24 and fixed["full_scale"] == 0.2 and fixed["error_bound"] > 0
    assert _check(out) == "0.000e+00 (saturations 0)"
    # the FMU carries the same fixed-point arithmetic
    dc, _ = _dc("CF8")
    fp = fixed_point(dc, 24, 0.2, 600.0)
    path = export_fmu(dc, tmp_path / "cf8_fixed.fmu", {"design": "CF8"}, fixed=fp)
    y = 0.2 * np.random.default_rng(1).uniform(-1, 1, 800)
    T = 1.0 / 500.0
    signals = np.array(list(zip(np.arange(y.size) * T, y)), dtype=[("time", float), ("y", float)])
    res = fmpy.simulate_fmu(str(path), stop_time=(y.size - 1) * T, step_size=T, output_interval=T, input=signals,
                            output=["u"])
    assert np.array_equal(res["u"][1:], fp.step_output(y)[:-1])


@pytest.mark.parametrize("argv, fragment", [
    (["--fixed", "7"], "word_bits=7 is invalid: expected an integer in [8, 32]"),
    (["--fixed", "24"], "horizon_s=None is invalid: expected a run length in seconds"),
    (["--full-scale", "2"], "--full-scale=2.0 is invalid: expected given together with --fixed W"),
    (["--horizon-s", "60"], "--horizon-s=60.0 is invalid: expected given together with --fixed W"),
])
def test_cli_export_fixed_bad_input(tmp_path, capsys, argv, fragment):
    code = main(["export", "c", "--model", "tilt", "--controller", "table4", "--fs", "500", "--out",
                 str(tmp_path / "x"), *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and fragment in err[0], err
    assert not (tmp_path / "x").exists()
