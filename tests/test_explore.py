"""The explorer's model (issue 18) without a browser: the metrics are those of ``railtune assess``, the curves
agree with the metrics computed another way, bad values are refused naming the range, a saved design runs."""

from __future__ import annotations

import math
import socket
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from railtune.cli.assess import assess_command
from railtune.errors import ParameterError
from railtune.explore.server import DEFAULT_PORT, free_port
from railtune.explore.session import ExploreSession, shown
from railtune.studies.files import parse_study

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "studies"


@pytest.fixture(scope="module")
def quarter_car() -> ExploreSession:
    return ExploreSession.start("quarter-car")


@pytest.fixture(scope="module")
def tilt() -> ExploreSession:
    return ExploreSession.start("tilt")


def _all_finite(curves: dict) -> bool:
    return all(np.all(np.isfinite(v)) for v in curves.values() if isinstance(v, np.ndarray))


@pytest.mark.parametrize("kind", ["quarter-car", "tilt", "side-view"])
def test_metrics_are_those_of_railtune_assess(kind: str) -> None:
    s = ExploreSession.start(kind)
    c = [x for x in s.controls() if x.owner == "controller"][0]
    s.set(c.name, c.value * 1.13)
    expected = assess_command(kind, s.family, dict(s.values))
    assert {k: shown(v) for k, v in expected.items()} == {k: v for k, v, *_ in
                                                           [(r[0], r[2]) for r in s.metric_rows()]}


def test_bad_value_is_refused_with_the_range_and_the_point_kept(quarter_car: ExploreSession) -> None:
    before = dict(quarter_car.values)
    with pytest.raises(ParameterError, match=r"c_t=-5.*valid|c_t=-5.*expected"):
        quarter_car.set("c_t", -5.0)
    assert quarter_car.values == before
    box = quarter_car.control("c_t").as_dict()
    assert box["low"] == 0.0 and box["range"]


def test_psd_integrates_to_the_exact_ride_quality(quarter_car: ExploreSession) -> None:
    """∫ S_a df over the page's band (0.1–30 Hz) against the exact H2 ride quality (Lyapunov): the band holds
    all but the tails, so the two agree within 1 %. Two independent computations of one number."""
    c = quarter_car.curves()
    rms = math.sqrt(np.trapezoid(c["psd"], c["psd_f"]))
    rq = float(quarter_car.metrics()["ride_quality_pct_g"])
    assert rms * 100.0 / 9.81 == pytest.approx(rq, rel=0.01)


def test_loop_curve_gives_the_phase_margin_of_the_metrics(tilt: ExploreSession) -> None:
    """Every gain crossover of the drawn loop, interpolated on the grid; the margin is the one nearest
    instability (docs/conventions.md), as the metric's."""
    c = tilt.curves()
    lw, m = np.log(c["w"]), c["loop_mag_db"]
    margins = []
    for i in np.where(np.diff(np.sign(m)) != 0)[0]:
        x = lw[i] + (lw[i + 1] - lw[i]) * m[i] / (m[i] - m[i + 1])
        phase = np.interp(x, lw, c["loop_phase_deg"])
        margins.append((phase + 180.0 + 180.0) % 360.0 - 180.0)
    assert len(margins) == 3                                     # this PID's loop crosses 0 dB three times
    assert min(margins, key=abs) == pytest.approx(tilt.metrics()["phase_margin_deg"], abs=0.5)
    assert np.all(c["sens_band_low"] <= c["sens_band_high"])


def test_unstable_point_has_no_nan_and_no_response() -> None:
    s = ExploreSession.start("tilt")
    s.set("kp", 1.0)
    assert not s.stable()
    rows = s.metric_rows()
    assert all("nan" not in v.lower() for _, _, v, _ in rows)
    c = s.curves()
    assert _all_finite(c) and "accel_pct_g" not in c and "pole_re" in c
    assert np.max(c["pole_re"]) > 0.0                              # the poles show why


def test_fractional_family_shows_the_approximant_error() -> None:
    s = ExploreSession.start("quarter-car", "fo-skyhook")
    c = s.curves()
    assert "approx_mag_err_pct" in c and _all_finite(c)
    assert "Oustaloup" in c["poles_note"]
    err = np.interp([0.1, 1.0], c["approx_w"], c["approx_mag_err_pct"])
    # the paper's 3rd-order approximant on [0.01, 100] rad/s: |K̂/K − 1| ≈ 1.3 % at the band's centre (phase
    # ripple 0.74°) and 8.6 % a decade inside its edge (phase 4.6°, magnitude 0.967), its edges' effect
    assert err[1] < 2.0 and 4.0 < err[0] < 10.0


@pytest.mark.parametrize("kind", ["quarter-car", "tilt", "side-view"])
def test_saved_design_parses_and_gives_the_same_point(kind: str, tmp_path: Path) -> None:
    s = ExploreSession.start(kind)
    c = [x for x in s.controls() if x.owner == "controller"][0]
    s.set(c.name, c.value * 0.9)
    path = tmp_path / "d.toml"
    path.write_text(s.study_toml("d"))
    parse_study(path.read_text(), str(path))
    again = ExploreSession.from_study(path)
    assert again.metric_rows() == s.metric_rows()


@pytest.mark.parametrize("name", sorted(p.name for p in EXAMPLES.glob("*.toml")))
def test_example_studies_open_with_their_goals(name: str) -> None:
    s = ExploreSession.from_study(EXAMPLES / name)
    data = tomllib.loads((EXAMPLES / name).read_text())
    design = data.get("design", {})
    goals = design.get("constraints", []) + [g for g in design.get("goals", []) if g.get("kind", "hard") == "hard"]
    verdicts = [r for r in s.metric_rows() if r[3]]
    assert len(verdicts) == len(goals)
    assert _all_finite(s.curves())


def test_band_over_the_studys_perturbed_plants_holds_the_nominal() -> None:
    """The heavy-vehicle study's [robustness] spread 0.2: |S| over m, k_s on a 3 × 3 grid of 0.8, 1, 1.2 (the
    nominal is its centre, so the band holds the nominal curve)."""
    s = ExploreSession.from_study(EXAMPLES / "heavy-vehicle-fo-skyhook.toml")
    c = s.curves()
    assert s.spread == 0.2 and c["band_label"].startswith("|S| over m, k_s ± 20 %")
    assert np.all(c["sens_band_low"] <= c["sens_mag"] + 1e-12) and np.all(c["sens_mag"] <= c["sens_band_high"] + 1e-12)
    assert np.max(c["sens_band_high"] - c["sens_band_low"]) > 0.01


def test_slider_ranges_follow_the_study_design_variables() -> None:
    s = ExploreSession.from_study(EXAMPLES / "side-view-self-zero-skyhook.toml")
    c = s.control("c_t")
    assert (c.slider_low, c.slider_high) == (20000.0, 400000.0) and not c.log   # 20:1, linear


def test_saved_values_read_back_exactly(tmp_path: Path) -> None:
    s = ExploreSession.start("quarter-car")
    s.set("c_t", 0.1 + 79610.2)                                    # not a short decimal
    data = tomllib.loads(s.study_toml("x"))
    assert data["controller"]["c_t"] == 0.1 + 79610.2 and data["controller"]["family"] == "self-zero-skyhook"
    assert data["vehicle"]["m"] == s.assessment().vehicle.m


def test_busy_port_is_named_and_a_free_one_found() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(ParameterError, match=f"{port} is in use"):
            free_port("127.0.0.1", port)
        r = subprocess.run([sys.executable, "-m", "railtune", "explore", "--port", str(port), "--no-browser"],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode != 0 and f"{port} is in use" in r.stderr
    assert free_port() >= DEFAULT_PORT


def test_bad_vehicle_or_family_fails_before_serving() -> None:
    r = subprocess.run([sys.executable, "-m", "railtune", "explore", "tram", "--no-browser"], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode != 0 and "quarter-car" in r.stderr and "Traceback" not in r.stderr


def test_choices_switch_the_approximation_and_the_plant_case() -> None:
    s = ExploreSession.start("quarter-car", "fo-skyhook")
    names = {c[0]: c for c in s.choices()}
    assert names["approx"][2] == ("exact", "oustaloup", "refined-oustaloup") and names["approx"][3] == "exact"
    assert s.control("approx_order").owner == "setting"           # a number box, not a slider
    exact = s.metrics()["ride_quality_pct_g"]
    s.set("approx", "oustaloup")
    assert s.metrics()["ride_quality_pct_g"] != exact
    assert s.metrics() == assess_command("quarter-car", "fo-skyhook", dict(s.values))
    t = ExploreSession.start("tilt")
    gm0 = t.metrics()["gain_margin_db"]
    t.set("plant_case", "P2")
    assert t.metrics()["gain_margin_db"] != gm0
    assert t.metrics() == assess_command("tilt", "pid", dict(t.values))


def test_cli_values_are_converted_as_railtune_assess_converts_them() -> None:
    s = ExploreSession.start("quarter-car", "fo-skyhook", {"approx": "oustaloup", "approx_order": 5.0}, source="cli")
    assert s.values["approx_order"] == 5.0
    assert s.metrics() == assess_command("quarter-car", "fo-skyhook", {"approx": "oustaloup", "approx_order": 5.0})


@pytest.mark.parametrize("kind,key", [("quarter-car", "max_deflection_mm"), ("side-view", "max_deflection_front_mm")])
def test_drawn_deflection_peaks_at_the_metric(kind: str, key: str) -> None:
    """The drawn gradient-entry response (400 samples, exact at each) peaks within 0.2 % below the metric's exact
    peak (side view: every wheelset delayed exactly in both)."""
    s = ExploreSession.start(kind)
    drawn = float(np.max(np.abs(s.curves()["deflection_mm"])))
    exact = float(s.metrics()[key])
    assert exact * 0.998 <= drawn <= exact * (1 + 1e-9)


def _at(sys, s: complex) -> complex:
    """A SISO realisation's transfer function at the complex point ``s``."""
    x = np.linalg.solve(s * np.eye(sys.nstates) - sys.A, sys.B[:, 0])
    return complex(sys.C[0] @ x + sys.D[0, 0])


@pytest.mark.parametrize("kind", ["quarter-car", "side-view"])
def test_pole_zero_map_has_the_loop_zeros(kind: str) -> None:
    """The zeros drawn beside the closed-loop poles are zeros of L = K G: at each, K or G (side view: the front
    loop L itself) is a millionth of its size a little way off."""
    from railtune.models.base import controller_realisation

    s = ExploreSession.start(kind)
    c = s.curves()
    zeros = c["zero_re"] + 1j * c["zero_im"]
    a = s.assessment()
    if kind == "quarter-car":
        systems = [controller_realisation(a.controller, a.vehicle.legacy_sign_convention),
                   a.vehicle.loop_plant(a.vehicle.measured_signal(a.controller)).ss]
    else:
        systems = [a.vehicle.loop_at_a_time(a.controller, "front")]
    assert len(zeros) >= 1
    for z in zeros:
        off = z * 1.1 + 0.1
        assert min(abs(_at(g, z)) / abs(_at(g, off)) for g in systems) < 1e-6


def test_side_view_band_over_the_studys_parameters() -> None:
    """The side-view study perturbs m_c and k_s by ± 20 %: the front loop's |S| over the 3 × 3 grid holds the
    nominal."""
    s = ExploreSession.from_study(EXAMPLES / "side-view-self-zero-skyhook.toml")
    c = s.curves()
    assert s.perturbed == ("m_c", "k_s") and c["band_label"].startswith("|S| over m_c, k_s ± 20 %")
    assert np.all(c["sens_band_low"] <= c["sens_mag"] + 1e-12) and np.all(c["sens_mag"] <= c["sens_band_high"] + 1e-12)
