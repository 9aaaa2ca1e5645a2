"""``railtune assess tilt``: JSON contract, controller families, unstable loops, bad input → exit 2 + one line."""

from __future__ import annotations

import json

import pytest

from railtune.cli.assess_tilt import assess_tilt_command
from railtune.cli.main import main
from railtune.controllers.pid import PID
from railtune.errors import ParameterError, ParameterTypeError
from railtune.metrics.tilt import TILT_METRIC_KEYS, assess_tilt
from railtune.studies.papers.tilt_pid_2017.data import TABLE4_CONTROLLERS

KEYS = ["gain_margin_db", "phase_margin_deg", "bandwidth_rad_s", "sensitivity_peak", "robust_stability_peak",
        "peak_lateral_accel_pct_g", "rms_lateral_deviation_pct_g", "peak_roll_rate_rad_s", "rms_roll_deviation_rad_s",
        "peak_jerk_pct_g_s", "pct_standing", "pct_seated", "ride_quality_pct_g", "ride_quality_degradation_pct",
        "itae", "iae", "stable"]         # itae, iae: added by issue 12 (ITAE/IAE are metrics like the others)
# added by issue 14 (EN 12299 N_MV) and issue 15 (the goal library's loop metrics), after the contract's keys
EXTRA_KEYS = ["n_mv", "disk_margin_alpha", "complementary_sensitivity_peak", "control_sensitivity_peak"]
CF8 = PID.from_transfer_function(*TABLE4_CONTROLLERS["CF8"])


def run(capsys, *args):
    code = main(["assess", "tilt", *args])
    out = capsys.readouterr()
    return code, out.out, out.err


def pid_args(pid: PID) -> list[str]:
    return [f"kp={pid.kp!r}", f"ti={pid.ti!r}", f"td={pid.td!r}", f"N={pid.N!r}"]


def test_keys_are_the_contract():
    assert KEYS == list(TILT_METRIC_KEYS)


def test_pid_json_keys_and_values(capsys):
    code, out, err = run(capsys, "--controller", "pid", "--set", *pid_args(CF8), "--json")
    assert code == 0 and err == ""
    data = json.loads(out)
    assert list(data) == KEYS + EXTRA_KEYS and data["stable"] is True
    assert data["gain_margin_db"] == pytest.approx(6.074, abs=2e-3)            # Table 6 CF8 (paper 6.01)
    assert data["phase_margin_deg"] == pytest.approx(89.94, abs=0.02)
    assert data["robust_stability_peak"] == pytest.approx(0.992, abs=2e-3)     # the CF8 constraint
    assert data == pytest.approx(assess_tilt(CF8).as_dict())


def test_table4_row_equals_explicit_pid(capsys):
    code, out, _ = run(capsys, "--controller", "table4", "--set", "row=CF8", "--json")
    assert code == 0
    assert json.loads(out) == pytest.approx(assess_tilt(CF8).as_dict())


@pytest.mark.parametrize("family, gm_db, pm_deg", [("zn-original", 2.40, 80.9), ("zn-detuned", 3.7, 35.0)])
def test_ziegler_nichols_from_the_ultimate_gain(capsys, family, gm_db, pm_deg):
    """Z-N from the computed k_u = 0.3243, T_u = 0.8255 s reproduces the Table 6 Z-N rows."""
    code, out, _ = run(capsys, "--controller", family, "--json")
    data = json.loads(out)
    assert code == 0 and data["stable"] is True
    assert data["gain_margin_db"] == pytest.approx(gm_db, abs=0.1)
    assert data["phase_margin_deg"] == pytest.approx(pm_deg, abs=2.0)


def test_scenario_parameters_change_the_answer():
    base = assess_tilt_command("table4", {"row": "CF6"})
    slow = assess_tilt_command("table4", {"row": "CF6", "speed": 45.0})
    assert slow["peak_lateral_accel_pct_g"] < base["peak_lateral_accel_pct_g"]
    assert slow["gain_margin_db"] == pytest.approx(base["gain_margin_db"])      # v does not enter delta_ti -> y_ecd
    rough = assess_tilt_command("table4", {"row": "CF6", "omega_l": 4 * 0.33e-8})
    assert rough["ride_quality_pct_g"] == pytest.approx(2 * base["ride_quality_pct_g"], rel=1e-6)
    assert rough["ride_quality_degradation_pct"] == pytest.approx(base["ride_quality_degradation_pct"], abs=1e-6)
    flat = assess_tilt_command("table4", {"row": "CF6", "max_cant_deg": 3.0})
    assert flat["peak_lateral_accel_pct_g"] > base["peak_lateral_accel_pct_g"]
    heavy = assess_tilt_command("table4", {"row": "CF6", "plant": "P1"})
    assert heavy["stable"] and heavy["gain_margin_db"] != pytest.approx(base["gain_margin_db"])
    same = assess_tilt_command("table4", {"row": "CF6", "body_mass_factor": 1.2})
    assert same == pytest.approx(heavy)
    wd = assess_tilt_command("table4", {"row": "CF6", "weighting": "none", "rq_band": "0.2:10"})
    assert wd["ride_quality_pct_g"] != pytest.approx(base["ride_quality_pct_g"])


def test_table5_scenario_from_the_command_line(capsys):
    """``corner_rounding_m=29 theta0_ddot=1`` is the reproduction's Table 5 scenario: the same numbers as the
    study's configuration, and the loop metrics still on eq. (6) (θ̈0 is an input, not a plant change)."""
    from railtune.studies.papers.tilt_pid_2017.config import StudyConfig

    cfg = StudyConfig()
    code, out, err = run(capsys, "--controller", "table4", "--set", "row=CF8",
                         f"corner_rounding_m={cfg.curve.corner_rounding_m!r}", "theta0_ddot=1", "--json")
    assert code == 0, err
    data = json.loads(out)
    ref = assess_tilt(CF8, cfg.vehicle, cfg.curve).as_dict()
    for k in ("peak_lateral_accel_pct_g", "peak_jerk_pct_g_s", "pct_standing", "gain_margin_db"):
        assert data[k] == pytest.approx(ref[k], rel=1e-12), k
    sharp = assess_tilt(CF8).as_dict()
    assert data["gain_margin_db"] == pytest.approx(sharp["gain_margin_db"], rel=1e-12)
    assert abs(data["pct_standing"] / sharp["pct_standing"] - 1) > 0.05      # the scenario matters for P_CT


def test_unstable_loop_is_an_answer(capsys):
    code, out, err = run(capsys, "--controller", "pid", "--set", "kp=2", "ti=0.2", "td=0.1", "--json")
    assert code == 0 and err == ""
    assert json.loads(out) == dict.fromkeys(KEYS[:-1]) | {"stable": False} | dict.fromkeys(EXTRA_KEYS)
    assert "NaN" not in out and "Infinity" not in out


def test_p3_makes_zn_detuned_unstable():
    """Table 8/9: Z-N detuned is unstable on P3 (printed controller, nominal-plant design)."""
    out = assess_tilt_command("table4", {"row": "zn-detuned", "plant": "P3"})
    assert out["stable"] is False and all(out[k] is None for k in KEYS[:-1])


def test_readable_table(capsys):
    code, out, _ = run(capsys, "--controller", "table4", "--set", "row=CF7")
    assert code == 0
    lines = out.strip().splitlines()
    assert [ln.split()[0] for ln in lines] == KEYS + EXTRA_KEYS
    assert next(ln for ln in lines if ln.split()[0] == "stable").split()[1] == "true"


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["--controller", "pid", "--set", "kp=nan", "ti=1"], "kp=nan"),
        (["--controller", "pid", "--set", "kp=inf", "ti=1"], "kp=inf"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=0"], "ti=0.0"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=-1"], "ti=-1.0"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=0.2", "td=-1"], "td=-1.0"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=0.2", "speed=-58"], "speed=-58.0"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=0.2", "speed=0"], "speed=0.0"),
        (["--controller", "pid", "--set", "kp=0.2"], "ti"),
        (["--controller", "pid", "--set", "kp=abc", "ti=1"], "kp='abc'"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=0.2", "bogus=1"], "bogus"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=0.2", "weighting=nope"], "weighting='nope'"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=0.2", "weighting=2"], "weighting=2.0"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=0.2", "plant=P9"], "plant='P9'"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=0.2", "plant=P1", "body_mass_factor=1.1"], "plant"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=0.2", "rq_band=5:1"], "rq_band"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=0.2", "max_cant_deg=40"], "max_cant_deg=40.0"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=0.2", "omega_l=-1"], "omega_l=-1.0"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=0.2", "pct_transition=middle"], "pct_transition"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=0.2", "compensation=2"], "compensation=2.0"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=0.2", "dt=1"], "dt=1.0"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=0.2", "theta0_ddot=2"], "theta0_ddot=2.0"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=0.2", "theta0_ddot=1"], "corner_rounding_m > 0"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=0.2", "corner_rounding_m=-1"], "corner_rounding_m=-1.0"),
        (["--controller", "pid", "--set", "kp=0.2", "ti=0.2", "corner_rounding_m=200"], "corner_rounding_m=200.0"),
        (["--controller", "table4", "--set", "row=CF9"], "row='CF9'"),
        (["--controller", "zn-original", "--set", "kp=1"], "kp"),
        (["--controller", "lqg"], "lqg"),
    ],
)
def test_bad_input_exits_2_with_one_clear_line(capsys, args, fragment):
    code, out, err = run(capsys, *args)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0]
    assert "expected" in lines[0] or "invalid" in lines[0]


def test_errors_are_parameter_errors():
    with pytest.raises(ParameterError):
        assess_tilt_command("pid", {"kp": float("nan"), "ti": 1.0})
    with pytest.raises(ParameterTypeError):
        assess_tilt_command("pid", {"kp": "x", "ti": 1.0})
    with pytest.raises(ParameterError):
        assess_tilt_command("nope", {})
