"""``railtune assess quarter-car``: JSON contract, readable output, bad input → exit 2 with one line."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from railtune.cli.main import main

KEYS = ["ride_quality_pct_g", "max_deflection_mm", "min_damping_pct", "sensitivity_peak", "stable"]
#: added by issue 14 after the first wave's keys (the order of those is kept)
EXTRA_KEYS = ["n_mv", "gain_margin_db", "phase_margin_deg", "disk_margin_alpha", "complementary_sensitivity_peak",
              "control_sensitivity_peak"]


def run(capsys, *args):
    code = main(["assess", "quarter-car", *args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_json_keys_and_values(capsys):
    code, out, _ = run(capsys, "--controller", "self-zero-skyhook", "--set", "c_t=79.61e3", "w_fc=1.59", "--json")
    assert code == 0
    data = json.loads(out)
    assert list(data) == KEYS + EXTRA_KEYS
    assert data["stable"] is True
    assert data["n_mv"] == pytest.approx(0.5866, abs=5e-4)
    assert data["ride_quality_pct_g"] == pytest.approx(1.8440, abs=5e-4)
    assert data["max_deflection_mm"] == pytest.approx(59.97, abs=0.01)


def test_passive_has_null_sensitivity_peak(capsys):
    code, out, _ = run(capsys, "--controller", "passive", "--json")
    data = json.loads(out)
    assert code == 0 and data["sensitivity_peak"] is None and data["stable"] is True


def test_unstable_design_is_an_answer(capsys):
    code, out, _ = run(capsys, "--controller", "self-zero-skyhook", "--set", "w_fc=3.2", "--json")
    assert code == 0
    assert json.loads(out) == dict.fromkeys(KEYS[:-1]) | {"stable": False} | dict.fromkeys(EXTRA_KEYS)
    assert "NaN" not in out


def test_readable_table(capsys):
    code, out, _ = run(capsys, "--controller", "skyhook")
    assert code == 0
    assert "ride_quality_pct_g" in out and "1.10101" in out


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["--controller", "skyhook", "--set", "m=0"], "m=0.0"),
        (["--controller", "skyhook", "--set", "m=nan"], "m=nan"),
        (["--controller", "skyhook", "--set", "c_t=-5"], "c_t=-5.0"),
        (["--controller", "self-zero-skyhook", "--set", "w_fc=1", "zeta=0"], "zeta=0.0"),
        (["--controller", "skyhook", "--set", "speed=-55"], "speed=-55.0"),
        (["--controller", "skyhook", "--set", "bogus=1"], "bogus"),
        (["--controller", "nope"], "nope"),
        (["--controller", "skyhook", "--set", "c_t=abc"], "c_t='abc'"),
        (["--controller", "self-zero-skyhook"], "w_fc"),
        (["--controller", "passive", "--set", "rq_band=5:1"], "rq_band"),
        (["--controller", "skyhook", "--set", "k_s=inf"], "k_s=inf"),
        (["--controller", "skyhook", "--set", "A_r=-1"], "A_r"),
    ],
)
def test_bad_input_exits_2_with_one_clear_line(capsys, args, fragment):
    code, out, err = run(capsys, *args)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0]
    assert "expected" in lines[0] or "invalid" in lines[0]


def test_console_script_no_traceback():
    proc = subprocess.run([sys.executable, "-m", "railtune", "assess", "quarter-car", "--controller", "skyhook",
                           "--set", "m=0"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert "m=0.0 is invalid: expected a number in [1, 1e+06] kg" in proc.stderr


def test_version_is_printed(capsys):
    """``railtune --version`` (issue 20): the installed distribution's version, exit status 0."""
    from importlib import metadata

    from railtune.cli.main import main

    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.strip() == f"railtune {metadata.version('railtune')}"
