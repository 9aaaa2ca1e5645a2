"""A multi-channel controller to C and to an FMU (issue 17): the side view's modal skyhook, both body velocities
into both forces.

The matrix is discretised entry by entry (railtune.implementation.digital_mimo); the generated C, compiled with
-Wall -Wextra -pedantic -Werror, runs its test vectors to 0 (float: the same operations in the same order as the
Python; fixed point: bit for bit), the FMU simulated by FMPy gives the Python commands one sample later (its
documented exchange) to 1e-9 (measured 0), and the command is u = −G y with G the controller's own gain matrix
(written independently, to 1e-15)."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import fmpy
import numpy as np
import pytest

from railtune.cli.main import main
from railtune.controllers.registry import make_controller
from railtune.errors import ParameterError
from railtune.implementation.ccode_mimo import matrix_c_sources, matrix_test_vectors
from railtune.implementation.digital_mimo import digital_matrix, fixed_point_matrix
from railtune.implementation.fmu import export_fmu, fmu_variables

CC = shutil.which("cc") or shutil.which("gcc")
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler (make test installs gcc)")

MODAL = {"c_z": 3.0e5, "c_theta": 2.0e7}


@pytest.fixture(scope="module")
def modal():
    ctrl = make_controller("modal-skyhook", MODAL)
    return ctrl, digital_matrix(ctrl, 200.0)


def test_entries_are_the_gain_matrix(modal):
    """Four entries, each a static section; u = −G y with the controller's G; the local-equivalent modal gain
    (c_θ = c_z l_c²) is diagonal: its cross gains are rounding (~1e-17 relative) and are left out."""
    ctrl, dm = modal
    assert dm.shape == (2, 2) and [(i, j) for i, j, _ in dm.entries] == [(0, 0), (0, 1), (1, 0), (1, 1)]
    G = ctrl.gain_matrix()
    assert np.allclose(dm.gain_matrix(), G, rtol=1e-15, atol=0)
    y = np.random.default_rng(1).standard_normal((50, 2))
    assert np.allclose(dm.step_output(y), -y @ G.T, rtol=1e-14, atol=1e-14 * np.abs(G).max())
    local = digital_matrix(make_controller("modal-skyhook", {}), 200.0)
    assert [(i, j) for i, j, _ in local.entries] == [(0, 0), (1, 1)]
    assert local.gain_matrix()[0, 0] == pytest.approx(make_controller("skyhook", {"c_t": 1.9e5}).c_t, rel=1e-15)


def _compile_and_run(folder: Path, files: dict[str, str]) -> str:
    for name, text in files.items():
        (folder / name).write_text(text)
    sources = sorted(p.name for p in folder.glob("*.c"))
    subprocess.run([CC, "-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-O2", *sources, "-lm", "-o",
                    "check"], cwd=folder, check=True, capture_output=True)
    run = subprocess.run(["./check"], cwd=folder, capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stdout + run.stderr
    return run.stdout.strip()


@needs_cc
@pytest.mark.parametrize("word", [None, 20, 24])
def test_generated_c_runs_its_vectors(tmp_path, modal, word):
    """Float: relative error ≤ 1e-9 (measured 0); fixed point: 0 and no saturation, and the fixed commands stay
    within the stated bound of the exact ones on every output."""
    _, dm = modal
    fixed = None if word is None else fixed_point_matrix(dm, word, 0.5)
    files = matrix_c_sources(dm, {"design": "modal"}, "ctl", fixed=fixed)
    assert sorted(files) == ["ctl.c", "ctl.h", "ctl_check.c", "ctl_k0_0.c", "ctl_k0_0.h", "ctl_k0_1.c", "ctl_k0_1.h",
                             "ctl_k1_0.c", "ctl_k1_0.h", "ctl_k1_1.c", "ctl_k1_1.h", "test_vectors.csv"]
    out = _compile_and_run(tmp_path, files)
    assert float(out.split()[0]) <= 1e-9
    head = (tmp_path / "test_vectors.csv").read_text().splitlines()[0]
    assert head == "y_zm_dot_front,y_zm_dot_rear,u_f_a_front,u_f_a_rear"
    if fixed is not None:
        assert float(out.split()[0]) == 0.0 and "(saturations 0)" in out
        y, u = matrix_test_vectors(dm, 2000, 0, fixed)
        err = np.abs(u - dm.step_output(y)).max(axis=0)
        assert np.all(err <= fixed.error_bound) and np.all(err > 0)


@needs_cc
@pytest.mark.parametrize("word", [None, 24])
def test_fmu_of_the_matrix_is_the_python_controller(tmp_path, modal, word):
    """FMPy drives the FMU's two inputs; its two outputs are the Python commands one sample later (the FMU's
    documented exchange), to 1e-9 relative (measured 0)."""
    _, dm = modal
    fixed = None if word is None else fixed_point_matrix(dm, word, 0.5)
    path = export_fmu(dm, tmp_path / "modal.fmu", {"design": "modal"}, "modal", fixed)
    names = list(fmu_variables(dm))
    assert names == ["zm_dot_front", "zm_dot_rear", "f_a_front", "f_a_rear", "sample_period"]
    y, u = matrix_test_vectors(dm, 400, 3, fixed)
    T = 1.0 / dm.fs
    signals = np.zeros(len(y), dtype=[("time", float), ("zm_dot_front", float), ("zm_dot_rear", float)])
    signals["time"] = np.arange(len(y)) * T
    signals["zm_dot_front"], signals["zm_dot_rear"] = y[:, 0], y[:, 1]
    res = fmpy.simulate_fmu(str(path), start_time=0.0, stop_time=(len(y) - 1) * T, step_size=T, output_interval=T,
                            input=signals, output=["f_a_front", "f_a_rear"])
    got = np.column_stack([res["f_a_front"], res["f_a_rear"]])
    assert np.abs(got[1:] - u[:-1]).max() <= 1e-9 * np.abs(u).max()


@needs_cc
def test_cli_export_modal_skyhook(tmp_path, capsys):
    """`railtune export c --model side-view --controller modal-skyhook`: the joined C, the entries in the manifest,
    and with --fixed the ride quality at the three positions, its quantised part equal to the floating sampled
    side view's to 1e-5."""
    from railtune.spec import assessment

    out = tmp_path / "modal"
    argv = ["export", "c", "--model", "side-view", "--controller", "modal-skyhook", "--set", "c_z=3e5",
            "c_theta=2e7", "--fs", "200", "--out", str(out)]
    assert main(argv) == 0
    assert "2 measurements (zm_dot_front, zm_dot_rear) -> 2 commands" in capsys.readouterr().out
    config = json.loads((out / "manifest.json").read_text())["config"]
    assert [(e["output"], e["input"]) for e in config["entries"]] == [(0, 0), (0, 1), (1, 0), (1, 1)]
    assert config["inputs"] == ["zm_dot_front", "zm_dot_rear"] and "sections" not in config
    assert float(_compile_and_run(out, {})) == 0.0
    assert main(argv[:-2] + ["--fixed", "24", "--full-scale", "0.5", "--out", str(tmp_path / "fx")]) == 0
    text = capsys.readouterr().out
    assert "error bound" in text and "on the command f_a_rear" in text
    for at in ("at the centre", "over the front bogie", "over the rear bogie"):
        assert f"ride quality {at} with it at 200 Hz:" in text, text
    fixed = json.loads((tmp_path / "fx" / "manifest.json").read_text())["config"]["fixed"]
    assert len(fixed["entries"]) == 4 and len(fixed["error_bound"]) == 2
    a = assessment("side-view", "modal-skyhook", {"c_z": 3e5, "c_theta": 2e7, "fs": 200.0}, source="cli")
    floating = a.assess().as_dict()
    rq = fixed["sampled_ride_quality"]
    for key in ("ride_quality_pct_g", "ride_quality_front_pct_g", "ride_quality_rear_pct_g"):
        assert rq[key.replace("_pct_g", "_quantised_pct_g")] == pytest.approx(floating[key], rel=1e-5), key
        assert 0.0 < rq[key.replace("_pct_g", "_roundoff_pct_g")] < 1e-3 * rq[key]


def test_matrix_bad_input(modal, capsys):
    """A SISO family is not a matrix; a prefix leaving no room for the entries' names; a measurement sequence of
    the wrong shape: each a clear error naming the value."""
    _, dm = modal
    with pytest.raises(ParameterError, match="controller='PureSkyhook' is invalid: expected a multi-channel"):
        digital_matrix(make_controller("skyhook", {"c_t": 1e5}), 200.0)
    with pytest.raises(ParameterError, match="prefix='a_prefix_of_twenty_eight_ch'"):
        matrix_c_sources(dm, prefix="a_prefix_of_twenty_eight_ch")
    with pytest.raises(ParameterError, match=r"y=.*\(samples, 2\)"):
        dm.step_output(np.zeros(10))
    with pytest.raises(ParameterError, match="word_bits=16"):       # 3e5 N s/m needs 19 integer bits
        fixed_point_matrix(dm, 16)


def test_entries_that_are_zero_are_left_out():
    """A decoupled dynamic 2 × 2 K (input j reaches only output j): its off-diagonal entries, though B and C are
    nonzero, have a minimal K_ij = 0 and get no code; the fixed-point matrix of the rest warns of nothing."""
    import warnings

    from railtune.lti.statespace import StateSpace

    class Decoupled:
        def mimo_state_space(self):
            return StateSpace(np.diag([-3.0, -3.0]), 3.0 * np.eye(2), 8e4 * np.eye(2), np.zeros((2, 2)),
                              ("y0", "y1"), ("u0", "u1"))

    dm = digital_matrix(Decoupled(), 200.0)
    assert [(i, j) for i, j, _ in dm.entries] == [(0, 0), (1, 1)]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fp = fixed_point_matrix(dm, 24, 1.0)
    assert np.all(fp.error_bound > 0)


@needs_cc
def test_fmu_guid_tells_the_arithmetics_apart(tmp_path, modal):
    """The float FMU and the fixed-point ones of one design (two words, two full scales) have four GUIDs; the
    same export twice has one."""
    from railtune.implementation.fmu import fmu_guid

    _, dm = modal
    guids = {fmu_guid(dm, "m"), fmu_guid(dm, "m", fixed_point_matrix(dm, 20, 0.5)),
             fmu_guid(dm, "m", fixed_point_matrix(dm, 24, 0.5)), fmu_guid(dm, "m", fixed_point_matrix(dm, 24, 0.25))}
    assert len(guids) == 4
    assert fmu_guid(dm, "m", fixed_point_matrix(dm, 24, 0.5)) == fmu_guid(dm, "m", fixed_point_matrix(dm, 24, 0.5))


@pytest.mark.parametrize("extra, fragment", [
    (["--set", "c_z=1e-300", "c_theta=0", "--fixed", "24"],
     "word_bits=24 is invalid: expected a word that resolves section 0's numerator (its largest coefficient "
     "2.5e-301 rounds to 0"),
    (["--set", "c_z=0", "c_theta=0"], "controller=ModalSkyhook(c_z=0.0, c_theta=0.0, l_c=9.5) is invalid: expected a "
     "controller with a nonzero gain"),
    (["--set", "c_z=3e5", "c_theta=2e7", "--fixed", "17"],
     "word_bits=17 is invalid: expected at least 18 bits for section 0's coefficient 130402 (entry (0, 0): "
     "f_a_front from zm_dot_front"),
    (["--horizon-s", "2"], "--horizon-s=2.0 is invalid: expected given together with --fixed W"),
    (["--full-scale", "3"], "--full-scale=3.0 is invalid: expected given together with --fixed W"),
    (["--method", "zoh", "--prewarp-hz", "5"], "prewarp_hz=5.0 is invalid: expected no prewarp frequency unless "
     "method='tustin'"),
])
def test_cli_export_modal_bad_input(tmp_path, capsys, extra, fragment):
    argv = ["export", "c", "--model", "side-view", "--controller", "modal-skyhook", "--fs", "200",
            "--out", str(tmp_path / "x"), *extra]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "x").exists()


def test_cli_export_fixed_auto_finds_the_smallest_word(tmp_path, capsys):
    """`--fixed auto`: the smallest arithmetic word whose ride quality at the centre and over both bogies (noise
    included) is within 1 % of floating point — the word below it is not (side view, iCsky at 200 Hz, |y| ≤ 5
    m/s²: 17 bits); the word and the tolerance in the manifest; the tilt vehicle and a tolerance without auto are
    refused by name."""
    from railtune.implementation.digital import digital_controller
    from railtune.implementation.fixedarith import fixed_point
    from railtune.implementation.roundoff import side_view_fixed_point_ride_quality
    from railtune.implementation.sampled_side_view import sampled_side_view_metrics
    from railtune.metrics.side_view import SideViewEvaluator
    from railtune.models.side_view import SideView

    argv = ["export", "c", "--model", "side-view", "--controller", "self-zero-skyhook", "--set", "c_t=79.61e3",
            "w_fc=1.59", "--fs", "200", "--fixed", "auto", "--full-scale", "5", "--out", str(tmp_path / "a")]
    assert main(argv) == 0
    assert "rounding noise included): 17 bits" in capsys.readouterr().out
    fixed = json.loads((tmp_path / "a" / "manifest.json").read_text())["config"]["fixed"]
    assert fixed["word_bits"] == 17 and fixed["auto_tolerance"] == 0.01
    ctrl = make_controller("self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59})
    ev = SideViewEvaluator()
    ref = sampled_side_view_metrics(ev, ctrl, 200.0, only=("rq",))
    dc = digital_controller(ctrl, 200.0, legacy=SideView.legacy_sign_convention)
    keys = ("ride_quality_pct_g", "ride_quality_front_pct_g", "ride_quality_rear_pct_g")
    for word, within in ((17, True), (16, False)):
        m = side_view_fixed_point_ride_quality(ev, ctrl, dc, fixed_point(dc, word, 5.0))
        assert all(abs(m[k] / ref[k] - 1) <= 0.01 for k in keys) is within, word
    for extra, fragment in ((["--model", "tilt", "--controller", "table4", "--set", "row=CF8", "--fixed", "auto"],
                             "--fixed='auto' is invalid: expected a word W in [8, 32] for this vehicle"),
                            (["--controller", "skyhook", "--tolerance", "0.1"],
                             "--tolerance=0.1 is invalid: expected given together with --fixed auto"),
                            (["--controller", "skyhook", "--fixed", "auto", "--tolerance", "2"],
                             "--tolerance=2.0 is invalid: expected a relative tolerance in (0, 1)"),
                            (["--controller", "skyhook", "--fixed", "16.5"],
                             "--fixed='16.5' is invalid: expected an integer word length W in [8, 32], or auto")):
        assert main(["export", "c", "--fs", "200", "--out", str(tmp_path / "x"), *extra]) == 2
        assert fragment in capsys.readouterr().err


@needs_cc
def test_cli_export_both_bogies_as_one_controller(tmp_path, capsys):
    """`--both-bogies`: the side view's local iCsky as one two-channel controller (the SISO K on the diagonal):
    its C runs its vectors exactly, each channel is the per-bogie export's K, and the fixed-point ride quality is
    the per-bogie export's (the same two copies, each rounding its own measurement); refused on modal skyhook and
    on the quarter car."""
    base = ["export", "c", "--model", "side-view", "--controller", "self-zero-skyhook", "--set", "c_t=79.61e3",
            "w_fc=1.59", "--fs", "200", "--fixed", "18", "--full-scale", "5"]
    assert main([*base, "--both-bogies", "--out", str(tmp_path / "both")]) == 0
    assert main([*base, "--out", str(tmp_path / "one")]) == 0
    capsys.readouterr()
    assert float(_compile_and_run(tmp_path / "both", {}).split()[0]) == 0.0
    both = json.loads((tmp_path / "both" / "manifest.json").read_text())["config"]
    one = json.loads((tmp_path / "one" / "manifest.json").read_text())["config"]
    assert [(e["output"], e["input"]) for e in both["entries"]] == [(0, 0), (1, 1)]
    assert all(e["sections"] == one["sections"] for e in both["entries"])
    assert both["inputs"] == ["zm_ddot_front", "zm_ddot_rear"] and both["outputs"] == ["f_a_front", "f_a_rear"]
    assert both["fixed"]["sampled_ride_quality"] == one["fixed"]["sampled_ride_quality"]
    assert [e["coefficients"] for e in both["fixed"]["entries"]] == [one["fixed"]["coefficients"]] * 2
    for extra in (["--model", "side-view", "--controller", "modal-skyhook"], ["--controller", "skyhook"]):
        assert main(["export", "c", "--fs", "200", "--both-bogies", "--out", str(tmp_path / "x"), *extra]) == 2
        assert "--both-bogies=True is invalid: expected a local (SISO) controller on the side view" in \
            capsys.readouterr().err
