"""FMUs in and out (issue 17, items 5 and 6).

Out: the digital controller as an FMI 2.0 co-simulation FMU, built from the generated C with FMPy's CMake project,
simulated with FMPy: its command equals the Python discrete controller's to 1e-9 relative (measured 0: the same
operations in the same order). In: a quarter car written by hand in C as a model-exchange FMU
(tests/data/fmu_quarter_car), built here, imported as a railtune vehicle and linearised by its directional
derivatives and by central differences: every metric equals the built-in quarter car's to 1e-6 (measured
≤ 1e-14 directional, ≤ 1e-12 by differences: the model is linear, so only rounding remains)."""

from __future__ import annotations

import json
import shutil
import warnings
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from railtune.cli.main import main
from railtune.controllers.registry import make_controller
from railtune.errors import ParameterError
from railtune.implementation.digital import digital_controller
from railtune.implementation.fmu import build_fmu, export_fmu
from railtune.metrics.quarter_car_evaluator import VerticalEvaluator
from railtune.models import QuarterCar
from railtune.models.fmu import FmuVehicle
from railtune.models.fmu_linearise import LinearisationWarning
from railtune.testing import check_vehicle

CC = shutil.which("cc") or shutil.which("gcc")
pytestmark = pytest.mark.skipif(CC is None, reason="no C compiler (make test installs gcc)")

FIXTURE = Path(__file__).parent / "data" / "fmu_quarter_car"
CONTROLLERS = {
    "iCsky": (make_controller("self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59}), 200.0, "-K"),
    "tpCsky-oustaloup": (make_controller("fo-skyhook", {"k_t": 42286.7, "n": 1.14, "approx": "oustaloup",
                                                        "approx_order": 3, "band": "0.01:100"}), 1000.0, "-K"),
    "CF8": (make_controller("table4", {"row": "CF8"}), 500.0, "K"),
}
MAPPING = {"f_a": "F", "zr_dot": "v_track", "zm_ddot": "a_body", "deflection": "defl", "zm_dot": "v_body"}
POINTS = [("skyhook", {"c_t": 79.61e3}), ("self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59}),
          ("fo-skyhook", {"k_t": 42286.7, "n": 1.14, "approx": "oustaloup", "approx_order": 3, "band": (0.01, 100.0)})]


# ---------------------------------------------------------------------------------------------- out: the controller
@pytest.fixture(scope="module")
def controller_fmus(tmp_path_factory):
    out = {}
    for name, (ctrl, fs, legacy) in CONTROLLERS.items():
        dc = digital_controller(ctrl, fs, "tustin", legacy=legacy)
        path = tmp_path_factory.mktemp("cs") / f"{name.replace('-', '_')}.fmu"
        out[name] = (dc, export_fmu(dc, path, {"design": name}, prefix=name.replace("-", "_")))
    return out


@pytest.mark.parametrize("name", CONTROLLERS)
def test_exported_fmu_simulated_with_fmpy_is_the_python_controller(controller_fmus, name):
    dc, path = controller_fmus[name]
    md = fmpy.read_model_description(str(path), validate=True)          # the FMI 2.0 schema and FMPy's rules
    assert md.coSimulation.modelIdentifier == name.replace("-", "_") and md.modelExchange is None
    assert float(md.defaultExperiment.stepSize) == pytest.approx(1.0 / dc.fs, rel=1e-15)
    n, T = 1500, 1.0 / dc.fs
    rng = np.random.default_rng(7)
    y = np.concatenate([np.ones(300), rng.standard_normal(n - 300)])
    signals = np.array(list(zip(np.arange(n) * T, y)), dtype=[("time", float), ("y", float)])
    res = fmpy.simulate_fmu(str(path), start_time=0.0, stop_time=(n - 1) * T, step_size=T, output_interval=T,
                            input=signals, output=["u"])
    expected = dc.step_output(y)
    # the command read after doStep(t_k, T) is u_k = step(y_k); FMPy records it at t_(k+1)
    got = res["u"][1:]
    assert got.size == n - 1 and res["u"][0] == 0.0
    assert np.max(np.abs(got - expected[:-1])) <= 1e-9 * np.max(np.abs(expected))


def test_fmu_steps_whole_sample_periods_and_saves_its_state(controller_fmus):
    dc, path = controller_fmus["iCsky"]
    md = fmpy.read_model_description(str(path))
    unzipped = fmpy.extract(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier)
    try:
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        T = 1.0 / dc.fs
        fmu.setReal([0], [1.0])
        fmu.doStep(0.0, 3 * T)                                             # three samples on the held input
        assert fmu.getReal([1])[0] == pytest.approx(dc.step_output(np.ones(3))[-1], rel=1e-12)
        saved = fmu.getFMUstate()
        fmu.doStep(3 * T, T)
        after = fmu.getReal([1])[0]
        fmu.setFMUstate(saved)
        fmu.doStep(3 * T, T)
        assert fmu.getReal([1])[0] == after
        with pytest.raises(FMICallException):                   # not a whole number of periods
            fmu.doStep(4 * T, 1.5 * T)
        fmu.freeFMUstate(saved)
    finally:
        fmu.freeInstance()
        shutil.rmtree(unzipped, ignore_errors=True)


def test_cli_export_fmu(tmp_path, capsys):
    out = tmp_path / "sky"
    assert main(["export", "fmu", "--model", "quarter-car", "--controller", "self-zero-skyhook", "--set",
                 "c_t=79.61e3", "w_fc=1.59", "--fs", "200", "--prefix", "icsky", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["icsky.fmu", "manifest.json", "test_vectors.csv"]
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["config"]["target"] == "fmu" and manifest["config"]["fs_hz"] == 200.0
    with zipfile.ZipFile(out / "icsky.fmu") as zf:
        names = set(zf.namelist())
    assert {"modelDescription.xml", "sources/icsky.c", "sources/icsky.h", "sources/fmi2_cs.c",
            f"binaries/{fmpy.platform}/icsky{fmpy.sharedLibraryExtension}"} <= names
    # the test vectors of the folder are what the FMU computes
    vectors = np.loadtxt(out / "test_vectors.csv", delimiter=",", skiprows=1)
    T = 1.0 / 200.0
    n = vectors.shape[0]
    signals = np.array(list(zip(np.arange(n) * T, vectors[:, 0])), dtype=[("time", float), ("y", float)])
    res = fmpy.simulate_fmu(str(out / "icsky.fmu"), stop_time=(n - 1) * T, step_size=T, output_interval=T,
                            input=signals, output=["u"])
    assert np.max(np.abs(res["u"][1:] - vectors[:-1, 1])) <= 1e-9 * np.max(np.abs(vectors[:, 1]))


def test_a_failing_compiler_is_a_clear_error(tmp_path, monkeypatch):
    dc = digital_controller(CONTROLLERS["iCsky"][0], 200.0, legacy="-K")
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    from railtune.errors import ToolchainError

    with pytest.raises(ToolchainError, match=r"CMake \(configure\) failed .*a C compiler and make are needed"):
        export_fmu(dc, tmp_path / "x.fmu")
    assert not (tmp_path / "x.fmu").exists()


# ---------------------------------------------------------------------------------------------- in: the vehicle
def _build_quarter_car(folder: Path, directional: bool) -> Path:
    shutil.copytree(FIXTURE / "sources", folder / "sources")
    text = (FIXTURE / "modelDescription.xml").read_text().replace("@DIRECTIONAL@", "true" if directional else "false")
    (folder / "modelDescription.xml").write_text(text)
    return build_fmu(folder, folder.parent / f"{folder.name}.fmu")


@pytest.fixture(scope="module")
def quarter_car_fmus(tmp_path_factory):
    return {kind: _build_quarter_car(tmp_path_factory.mktemp(f"qc_{kind}"), kind == "directional")
            for kind in ("directional", "finite-differences")}


@pytest.mark.parametrize("method", ["directional", "finite-differences"])
@pytest.mark.parametrize("family,params", POINTS, ids=[p[0] for p in POINTS])
def test_imported_quarter_car_gives_the_built_in_metrics(quarter_car_fmus, method, family, params):
    v = FmuVehicle(fmu=str(quarter_car_fmus[method]), **MAPPING)
    assert v.linearised().method == method and v.linearised().states == ("d", "v_body")
    c = make_controller(family, params)
    got = VerticalEvaluator(v).assess(c).as_dict()
    ref = VerticalEvaluator(QuarterCar()).assess(c).as_dict()
    for key, value in ref.items():
        if isinstance(value, float):
            assert got[key] == pytest.approx(value, rel=1e-6), key
    P, Q = v.state_space(), QuarterCar().state_space()
    for M, N in ((P.A, Q.A), (P.B, Q.B), (P.C, Q.C[:, :]), (P.D, Q.D)):
        np.testing.assert_allclose(M, N, rtol=1e-9, atol=1e-12 * np.abs(N).max())


def test_fmu_parameters_and_the_cli(quarter_car_fmus, capsys):
    fmu = str(quarter_car_fmus["finite-differences"])
    sets = [f"fmu={fmu}", *(f"{k}={v}" for k, v in MAPPING.items())]
    assert main(["assess", "fmu", "--controller", "self-zero-skyhook", "--set", *sets, "start=m=40e3; k_s=5e5",
                 "c_t=79.61e3", "w_fc=1.59", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert main(["assess", "quarter-car", "--controller", "self-zero-skyhook", "--set", "m=40e3", "k_s=5e5",
                 "c_t=79.61e3", "w_fc=1.59", "--json"]) == 0
    ref = json.loads(capsys.readouterr().out)
    assert got.keys() == ref.keys()
    for key, value in ref.items():
        assert got[key] == (pytest.approx(value, rel=1e-6) if isinstance(value, float) else value), key
    # the sampled-data assessment works on the imported vehicle as on the built-in one
    assert main(["assess", "fmu", "--controller", "self-zero-skyhook", "--set", *sets, "c_t=79.61e3", "w_fc=1.59",
                 "fs=200", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert main(["assess", "quarter-car", "--controller", "self-zero-skyhook", "--set", "c_t=79.61e3", "w_fc=1.59",
                 "fs=200", "--json"]) == 0
    ref = json.loads(capsys.readouterr().out)
    assert got["ride_quality_pct_g"] == pytest.approx(ref["ride_quality_pct_g"], rel=1e-6)


def test_imported_vehicle_conforms_and_sweeps(quarter_car_fmus):
    v = FmuVehicle(fmu=str(quarter_car_fmus["directional"]), **MAPPING)
    assert check_vehicle(v)
    ev, ref = VerticalEvaluator(v), VerticalEvaluator(QuarterCar())
    c_t = np.array([50e3, 100e3, 200e3])
    got = ev.assess_points("skyhook", {"c_t": c_t}, {})
    want = ref.assess_points("skyhook", {"c_t": c_t}, {})
    np.testing.assert_allclose(got["ride_quality_pct_g"], want["ride_quality_pct_g"], rtol=1e-9)


def test_a_point_off_equilibrium_is_linearised_with_a_warning(quarter_car_fmus):
    fmu = str(quarter_car_fmus["finite-differences"])
    with pytest.warns(LinearisationWarning, match="the initial point is not an equilibrium"):
        v = FmuVehicle(fmu=fmu, start="F=3000", **MAPPING)
    np.testing.assert_allclose(v.state_space().A, QuarterCar().state_space().A, rtol=1e-9)


def _refused(argv_sets, fragment, capsys):
    code = main(["assess", "fmu", "--controller", "self-zero-skyhook", "--set", *argv_sets, "c_t=8e4"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and fragment in err[0], err


def test_bad_fmu_input_is_a_clear_error(quarter_car_fmus, controller_fmus, tmp_path, capsys):
    fmu = str(quarter_car_fmus["finite-differences"])
    good = [f"fmu={fmu}", *(f"{k}={v}" for k, v in MAPPING.items())]
    _refused([*good, "f_a=Fx"], "f_a='Fx' is invalid: expected a Real input variable of the FMU", capsys)
    _refused([*good, "zm_ddot=acc"], "zm_ddot='acc' is invalid: expected a Real variable of the FMU", capsys)
    _refused([*good, "f_a=a_body"], "f_a='a_body' is invalid: expected a Real input variable", capsys)
    _refused([*good, "start=mass=3"], "start='mass' is invalid: expected a Real parameter or input", capsys)
    _refused([*good, "start=m"], "start='m' is invalid: expected assignments NAME=VALUE", capsys)
    _refused([*good, "linearisation=directional"], "linearisation='directional' is invalid: expected auto or "
             "finite-differences (this FMU does not provide directional derivatives)", capsys)
    _refused([*good, "fd_step=1"], "fd_step=1.0 is invalid: expected a number in (0, 0.1]", capsys)
    _refused(["fmu=" + str(tmp_path / "none.fmu")], "expected an existing FMU file", capsys)
    text = tmp_path / "model.fmu"
    text.write_text("not a zip")
    _refused([f"fmu={text}"], "this file is not a ZIP archive", capsys)
    empty = tmp_path / "empty.fmu"
    with zipfile.ZipFile(empty, "w") as zf:
        zf.writestr("readme.txt", "x")
    _refused([f"fmu={empty}"], "the archive has no modelDescription.xml", capsys)
    _refused([f"fmu={controller_fmus['iCsky'][1]}"], "expected a model-exchange FMU (this one is co-simulation "
             "only", capsys)
    _refused([], "fmu=None is invalid: expected a value", capsys)
    code = main(["assess", "fmu", "--controller", "skyhook", "--set", *good, "zm_dot=", "c_t=8e4"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "zm_dot='' is invalid" in err[0], err


def test_fmu_without_a_binary_for_this_platform(quarter_car_fmus, tmp_path):
    stripped = tmp_path / "stripped.fmu"
    with zipfile.ZipFile(quarter_car_fmus["directional"]) as src, zipfile.ZipFile(stripped, "w") as dst:
        for item in src.namelist():
            if not item.startswith("binaries/"):
                dst.writestr(item, src.read(item))
    with pytest.raises(ParameterError, match="expected an FMU with a binary for this platform"):
        FmuVehicle(fmu=str(stripped), **MAPPING)


def test_no_warning_on_an_equilibrium(quarter_car_fmus):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        v = FmuVehicle(fmu=str(quarter_car_fmus["directional"]), start="m=35e3", **MAPPING)
    assert v.state_space().A[1, 0] == pytest.approx(-700e3 / 35e3, rel=1e-12)


def test_study_file_with_the_fmu_as_vehicle(quarter_car_fmus, tmp_path):
    """kind = "fmu": the FMU path relative to the study file's folder; assessment and a design equal the built-in
    quarter car's (the same design problem on both vehicles)."""
    import pandas as pd

    from railtune.studies.files import load_study, run_study

    folder = tmp_path / "project"
    folder.mkdir()
    shutil.copy(quarter_car_fmus["directional"], folder / "car.fmu")
    mapping = "\n".join(f'{k} = "{v}"' for k, v in MAPPING.items())
    body = ('[controller]\nfamily = "self-zero-skyhook"\nc_t = 79.61e3\nw_fc = 1.59\n\n[design]\n'
            'objective = "ride_quality_pct_g"\nn_starts = 2\n\n[[design.constraints]]\nmetric = "max_deflection_mm"\n'
            'upper = 60.0\n\n[design.variables.c_t]\nlow = 50e3\nhigh = 200e3\n')
    (folder / "fmu.toml").write_text(f'[study]\nname = "on-fmu"\nkind = "fmu"\nseed = 2\n\n[vehicle]\nfmu = "car.fmu"\n'
                                     f"{mapping}\n\n{body}")
    (folder / "qc.toml").write_text(f'[study]\nname = "on-qc"\nkind = "quarter-car"\nseed = 2\n\n{body}')
    out = tmp_path / "out"
    for name in ("fmu.toml", "qc.toml"):
        run_study(load_study(folder / name), out)
    a = pd.read_csv(out / "on-fmu" / "tables" / "assessment.csv").set_index("scheme")
    b = pd.read_csv(out / "on-qc" / "tables" / "assessment.csv").set_index("scheme")
    for scheme in ("controller", "design"):
        for k in ("ride_quality_pct_g", "max_deflection_mm", "min_damping_pct", "sensitivity_peak"):
            assert a.loc[scheme, k] == pytest.approx(b.loc[scheme, k], rel=1e-6), (scheme, k)
