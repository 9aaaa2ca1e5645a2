"""A user study's verdict section (issue 20): requirements at the design, objective against passive, the design
against the study's other schemes; no design; a requirement the assessment does not list."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from railtune.report import KeyValueBlock, Paragraph, TableBlock
from railtune.studies.files.verdict import VERDICT_TITLE, design_verdict

ASSESSMENT = pd.DataFrame([
    {"scheme": "passive", "ride_quality_pct_g": 3.45, "max_deflection_mm": 33.8},
    {"scheme": "controller", "ride_quality_pct_g": 1.34, "max_deflection_mm": 96.7},
    {"scheme": "design", "ride_quality_pct_g": 2.06, "max_deflection_mm": 60.0},
])
DESIGN = {"objective": "ride_quality_pct_g",
          "constraints": [{"metric": "max_deflection_mm", "upper": 60.0, "lower": None},
                          {"metric": "min_damping_pct", "upper": None, "lower": 10.0}]}


def test_requirements_objective_and_comparison():
    section = design_verdict(DESIGN, ASSESSMENT, "scheme", metrics={"min_damping_pct": 4.0})
    assert section.title == VERDICT_TITLE
    text, checks, comparison = section.blocks
    assert isinstance(text, Paragraph) and isinstance(checks, TableBlock) and isinstance(comparison, TableBlock)
    # 60.0 <= 60 holds (bound inclusive); the damping comes from the optimiser's metrics and fails
    assert text.text.startswith("The design meets 1 of 2 requirements. Objective ride_quality_pct_g = 2.06 (-40.3 % "
                                "against passive, 3.45).")
    assert list(checks.dataframe["met"]) == [True, False]
    assert list(checks.dataframe["requirement"]) == ["max_deflection_mm<=60", "min_damping_pct>=10"]  # .label
    row = comparison.dataframe.set_index("metric").loc["ride_quality_pct_g"]
    assert math.isclose(row["change vs passive [%]"], 100 * (2.06 / 3.45 - 1))
    assert math.isclose(row["change vs controller [%]"], 100 * (2.06 / 1.34 - 1))


def test_a_requirement_nobody_evaluated_is_said_so():
    section = design_verdict(DESIGN, ASSESSMENT, "scheme")
    assert list(section.blocks[1].dataframe["met"]) == [True, "not assessed"]
    assert "meets 1 of 2" in section.blocks[0].text


def test_no_design_says_why():
    section = design_verdict(DESIGN, ASSESSMENT[ASSESSMENT.scheme != "design"], "scheme")
    assert len(section.blocks) == 1 and "No design" in section.blocks[0].text
    assert not any(isinstance(b, KeyValueBlock) for b in section.blocks)


def test_a_tilt_controller_named_design_beside_a_design_is_refused():
    """The optimum is assessed as the 'design' row; a user's [controllers.design] would be overwritten by it."""
    import pytest

    from railtune.studies.files import StudyFileError, parse_study

    text = (Path(__file__).resolve().parents[1] / "examples" / "studies" / "tilt-own-pid.toml").read_text()
    assert "[design]" in text
    text = text.replace("[controllers.mine]", "[controllers.design]")
    with pytest.raises(StudyFileError) as info:
        parse_study(text)
    assert "controllers.design" in {p.path for p in info.value.problems}
