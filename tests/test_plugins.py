"""A vehicle defined outside railtune reaches the CLI and study files through a real entry point: a
distribution's ``entry_points.txt`` in the ``railtune.plugins`` group, found by ``importlib.metadata`` on the
path of a fresh interpreter — the way an installed plugin package is found."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def _site(tmp: Path, value: str = "own_vehicle_model:register", name: str = "railtune-body-bogie") -> Path:
    site = tmp / "site"
    info = site / f"{name.replace('-', '_')}-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n", encoding="utf-8")
    (info / "entry_points.txt").write_text(f"[railtune.plugins]\nbody_bogie = {value}\n", encoding="utf-8")
    return site


def _railtune(site: Path, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    path = os.pathsep.join([str(site), str(EXAMPLES), os.environ.get("PYTHONPATH", "")])
    env = {**os.environ, "PYTHONPATH": path, "MPLBACKEND": "Agg"}
    env.pop("RAILTUNE_DISABLE_PLUGIN_AUTOLOAD", None)
    return subprocess.run([sys.executable, "-m", "railtune", *args], capture_output=True, text=True, timeout=300,
                          env=env, cwd=str(cwd))


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    return _site(tmp_path_factory.mktemp("plugin"))


def test_plugins_lists_the_entry_point_and_what_it_registered(site, tmp_path):
    proc = _railtune(site, "plugins", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "railtune-body-bogie 0.1" in proc.stdout and "vehicle body-bogie" in proc.stdout, proc.stdout


def test_describe_lists_the_plugin_vehicle_with_its_parameters(site, tmp_path):
    proc = _railtune(site, "describe", "body-bogie", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    for name in ("m_b", "m_g", "k_p", "c_p", "self-zero-skyhook"):
        assert name in proc.stdout, proc.stdout


def test_assess_on_the_plugin_vehicle_matches_the_python_api(site, tmp_path):
    sys.path.insert(0, str(EXAMPLES))
    from own_vehicle_model import BodyBogie

    from railtune.controllers.registry import make_controller
    from railtune.metrics.quarter_car_evaluator import VerticalEvaluator
    from railtune.metrics.quarter_car_metrics import METRIC_KEYS, VERTICAL_EXTRA_KEYS
    from railtune.metrics.scenario import VerticalScenario

    proc = _railtune(site, "assess", "body-bogie", "--controller", "self-zero-skyhook", "--set", "c_t=150e3",
                     "w_fc=1.2", "m_b=35e3", "speed=60", "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    got = json.loads(proc.stdout)
    ev = VerticalEvaluator.from_scenario(BodyBogie(m_b=35e3), VerticalScenario(speed=60.0))
    ctrl = make_controller("self-zero-skyhook", {"c_t": 150e3, "w_fc": 1.2})
    # EN 12299 and the loop's margins and peaks: computed when asked (assess asks for every declared metric)
    want = ev.assess(ctrl, only=frozenset((*METRIC_KEYS, *VERTICAL_EXTRA_KEYS))).as_dict()
    for key, value in want.items():
        assert got[key] == pytest.approx(value, rel=1e-12), key


def test_bad_plugin_vehicle_parameter_names_it(site, tmp_path):
    proc = _railtune(site, "assess", "body-bogie", "--controller", "skyhook", "--set", "m_g=-3", cwd=tmp_path)
    assert proc.returncode != 0 and "Traceback" not in proc.stderr
    assert "m_g=-3.0 is invalid: expected a finite number > 0 kg" in proc.stderr, proc.stderr


def test_study_file_of_the_plugin_vehicle(site, tmp_path):
    study = tmp_path / "bb.toml"
    study.write_text("""
[study]
name = "bb"
kind = "body-bogie"

[vehicle]
m_b = 32e3
k_p = 4e6

[track]
speed = 50.0

[controller]
family = "self-zero-skyhook"
c_t = 120e3
w_fc = 1.0

[sweep]
c_t = { start = 60e3, stop = 240e3, count = 3 }

[robustness]
plants = 4
parameters = ["m_b", "k_s"]
""", encoding="utf-8")
    proc = _railtune(site, "run", str(study), "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "out" / "bb" / "tables"
    sweep = (out / "sweep.csv").read_text(encoding="utf-8").splitlines()
    assert sweep[0].startswith("c_t,ride_quality_pct_g") and len(sweep) == 4
    rob = (out / "robustness.csv").read_text(encoding="utf-8").splitlines()
    assert rob[0].startswith("scheme,plant,m_b,k_s") and len(rob) == 6
    bad = tmp_path / "bad.toml"
    bad.write_text(study.read_text(encoding="utf-8").replace("m_b = 32e3", "m_b = 32e3\nm = 3"), encoding="utf-8")
    proc = _railtune(site, "run", str(bad), "--out", str(tmp_path / "out2"), cwd=tmp_path)
    assert proc.returncode != 0 and "vehicle.m" in proc.stderr and "m_b" in proc.stderr, proc.stderr


def test_no_plugins_flag_loads_none(site, tmp_path):
    proc = _railtune(site, "--no-plugins", "assess", "body-bogie", "--controller", "skyhook", cwd=tmp_path)
    assert proc.returncode != 0 and "Traceback" not in proc.stderr
    assert "body-bogie" in proc.stderr and "quarter-car" in proc.stderr, proc.stderr


def test_a_broken_plugin_is_reported_and_railtune_keeps_working(tmp_path):
    site = _site(tmp_path, "no_such_module_xyz:register", "railtune-broken")
    proc = _railtune(site, "plugins", cwd=tmp_path)
    assert proc.returncode == 0 and "ModuleNotFoundError" in proc.stdout, proc.stdout + proc.stderr
    proc = _railtune(site, "assess", "quarter-car", "--controller", "skyhook", "--set", "c_t=190e3", "--json",
                     cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr


def test_importing_railtune_loads_no_plugin(site, tmp_path):
    """Plugins load at the first registry lookup of a running program, never while railtune's own modules are
    being imported (a plugin importing railtune would then meet half-initialised modules)."""
    code = ("import importlib, pkgutil, railtune, railtune.registry as r\n"
            "for m in pkgutil.walk_packages(railtune.__path__, 'railtune.'):\n"
            "    if m.name != 'railtune.__main__':\n"
            "        importlib.import_module(m.name)\n"
            "assert not r._loaded, 'a module-level registry lookup loaded the plugins'\n"
            "from railtune.models.registry import VEHICLES\n"
            "assert 'body-bogie' in VEHICLES and VEHICLES.provider('quarter-car') == 'railtune'\n"
            "from railtune.controllers.registry import FAMILIES\n"
            "assert FAMILIES.provider('skyhook') == 'railtune', FAMILIES.provider('skyhook')\n"
            "assert VEHICLES.provider('body-bogie').startswith('railtune-body-bogie 0.1')\n")
    path = os.pathsep.join([str(site), str(EXAMPLES), os.environ.get("PYTHONPATH", "")])
    env = {**os.environ, "PYTHONPATH": path, "MPLBACKEND": "Agg"}
    env.pop("RAILTUNE_DISABLE_PLUGIN_AUTOLOAD", None)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, env=env,
                          cwd=str(tmp_path))
    assert proc.returncode == 0, proc.stderr
