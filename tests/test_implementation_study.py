"""``[implementation]`` in study files (issue 17, item 2): the study's controllers at the given sample rates,
their lowest rate and word, equal to the library's functions called directly; bad sections reported by key path
and line."""

from __future__ import annotations

import pandas as pd
import pytest

from railtune.controllers.registry import make_controller
from railtune.implementation.digital import digital_controller
from railtune.implementation.fixedpoint import smallest_word
from railtune.implementation.sampled import assess_sampled, lowest_sample_rate
from railtune.implementation.sampled_side_view import assess_sampled_side_view, lowest_side_view_rate
from railtune.implementation.sampled_tilt import assess_sampled_tilt
from railtune.metrics.quarter_car_evaluator import VerticalEvaluator
from railtune.metrics.side_view import SideViewEvaluator
from railtune.metrics.tilt_evaluator import evaluator
from railtune.models import QuarterCar
from railtune.studies.files import StudyFileError, parse_study, run_study

VERTICAL = """[study]
name = "impl-qc"
kind = "quarter-car"

[controller]
family = "self-zero-skyhook"
c_t = 79.61e3
w_fc = 1.59

[implementation]
fs = [100, 200]
delay = 1
"""

TILT = """[study]
name = "impl-tilt"
kind = "tilt"

[controllers.cf8]
family = "table4"
row = "CF8"

[controllers.prec]
family = "precedence"

[implementation]
fs = 500
lowest_rate = false
"""


def test_vertical_study_implementation(tmp_path):
    files = run_study(parse_study(VERTICAL, "impl.toml"), tmp_path)
    table = pd.read_csv(next(f for f in files if f.name == "implementation.csv"))
    assert list(table["fs_hz"]) == [100.0, 200.0] and set(table["scheme"]) == {"controller"}
    ctrl = make_controller("self-zero-skyhook", {"c_t": 79.61e3, "w_fc": 1.59})
    ev = VerticalEvaluator(QuarterCar())
    for _, row in table.iterrows():
        direct = assess_sampled(ev, ctrl, row["fs_hz"], delay=1).as_dict()
        for k in ("ride_quality_pct_g", "max_deflection_mm", "min_damping_pct", "sensitivity_peak"):
            assert row[k] == pytest.approx(direct[k], rel=1e-9), k
    cont = ev.assess(ctrl).ride_quality_pct_g
    lowest, _ = lowest_sample_rate(QuarterCar(), ctrl, cont, delay=1)
    assert set(table["lowest fs within 1 % [Hz]"]) == {lowest}
    word = smallest_word(digital_controller(ctrl, lowest, legacy="-K"), 0.01).word_bits
    assert set(table["smallest word at that fs [bits]"]) == {word}
    assert (tmp_path / "impl-qc" / "report.html").read_text(encoding="utf-8").count("sample rate and word length")


def test_tilt_study_implementation(tmp_path):
    files = run_study(parse_study(TILT, "tilt.toml"), tmp_path)
    table = pd.read_csv(next(f for f in files if f.name == "implementation.csv"))
    assert list(table["scheme"]) == ["cf8"]                         # precedence is command-driven: no K(z)
    direct = assess_sampled_tilt(evaluator(), make_controller("table4", {"row": "CF8"}), 500.0).as_dict()
    for k in ("pct_standing", "ride_quality_pct_g", "gain_margin_db", "phase_margin_deg"):
        assert table.loc[0, k] == pytest.approx(direct[k], rel=1e-9), k
    assert table["lowest fs within 1 % [Hz]"].isna().all()


@pytest.mark.parametrize("section, path, fragment", [
    ("fs = 0", "implementation.fs", "a number in (0, 1e+06] [Hz]"),
    ("fs = []", "implementation.fs", "a non-empty list"),
    ('fs = [100, "x"]', "implementation.fs[1]", "a number in (0, 1e+06] [Hz]"),
    ('fs = 100\nc2d = "euler"', "implementation.c2d", "tustin"),
    ("fs = 100\ndelay = 2", "implementation.delay", "<= 1"),
    ("fs = 100\ntolerance = 0", "implementation.tolerance", "a number in (0, 1)"),
    ("fs = 100\nrate = 3", "implementation.rate", "fs"),
    ("delay = 1", "implementation.fs", "a number"),
])
def test_bad_implementation_section(section, path, fragment):
    text = VERTICAL.split("[implementation]")[0] + "[implementation]\n" + section + "\n"
    with pytest.raises(StudyFileError) as info:
        parse_study(text, "bad.toml")
    got = {p.path: p for p in info.value.problems}
    assert path in got and fragment in got[path].expected, info.value
    assert got[path].line is not None or path == "implementation.fs"


SIDE_VIEW = """[study]
name = "impl-sv"
kind = "side-view"

[controller]
family = "skyhook"
c_t = 1.9e5

[implementation]
fs = [50, 200]
smallest_word = false
"""


def test_side_view_study_implementation(tmp_path):
    """The side view takes an [implementation] too: its rows are the sampled-data side view's metrics, the lowest
    rate the library's search."""
    files = run_study(parse_study(SIDE_VIEW, "sv.toml"), tmp_path)
    table = pd.read_csv(next(f for f in files if f.name == "implementation.csv"))
    assert list(table["fs_hz"]) == [50.0, 200.0]
    ctrl = make_controller("skyhook", {"c_t": 1.9e5})
    ev = SideViewEvaluator()
    for _, row in table.iterrows():
        direct = assess_sampled_side_view(ev, ctrl, row["fs_hz"]).as_dict()
        for k in ("ride_quality_pct_g", "ride_quality_rear_pct_g", "max_deflection_front_mm", "actuator_force_rms_kn"):
            assert row[k] == pytest.approx(direct[k], rel=1e-9), k
    lowest, _ = lowest_side_view_rate(ev, ctrl, ev.assess(ctrl).as_dict())
    assert set(table["lowest fs within 1 % [Hz]"]) == {lowest} and lowest is not None


def test_side_view_study_implementation_of_modal_skyhook(tmp_path):
    """Modal skyhook (a 2 × 2 gain) in a side-view study: the smallest word is the largest of its entries'
    smallest words (each entry's |K| within the tolerance), at least the 18 bits its 1.3e5 N s/m direct gain needs
    (17 integer bits and the sign)."""
    from railtune.implementation.digital_mimo import digital_matrix
    from railtune.implementation.fixedpoint import smallest_word

    text = SIDE_VIEW.replace('family = "skyhook"\nc_t = 1.9e5', 'family = "modal-skyhook"\nc_z = 3e5\nc_theta = 2e7')
    files = run_study(parse_study(text.replace("fs = [50, 200]\nsmallest_word = false", "fs = [250]"), "m.toml"),
                      tmp_path)
    table = pd.read_csv(next(f for f in files if f.name == "implementation.csv"))
    lowest = table["lowest fs within 1 % [Hz]"].iloc[0]
    word = table["smallest word at that fs [bits]"].iloc[0]
    dm = digital_matrix(make_controller("modal-skyhook", {"c_z": 3e5, "c_theta": 2e7}), lowest)
    assert dm.gain_matrix()[0, 0] == pytest.approx(3e5 / 4 + 2e7 / (4 * 9.5**2), rel=1e-12)   # c_z/4 + c_θ/(4 l_c²)
    assert word == max(smallest_word(dc, 0.01).word_bits for _, _, dc in dm.entries) >= 18
