"""Study files (``railtune run``): validation reports every problem at once; runs are complete,
deterministic, and ``kind = "paper"`` gives exactly the tables of ``reproduce``."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from conftest import SHARED_TILT_SEED

import railtune
from railtune.errors import ParameterError
from railtune.studies.files import StudyFileError, StudySyntaxError, load_study, parse_study, run_study
from railtune.studies.registry import reproduce

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ROOT / "examples" / "studies" / "heavy-vehicle-fo-skyhook.toml"
TILT = ROOT / "examples" / "studies" / "tilt-own-pid.toml"
PAPER_FILES = {name: Path(railtune.__file__).parent / "studies" / f"{name}.toml"
               for name in ("fo-skyhook-2018", "tilt-pid-2017")}

THREE_MISTAKES = """\
[study]
name = "three-mistakes"
kind = "quarter-car"

[vehicle]
m = -30e3

[track]
sped = 55.0

[controller]
family = "self-zero-skyhook"
c_t = 79.61e3
w_fc = 1.59

[design]
objective = "comfort"
[[design.constraints]]
metric = "max_deflection_mm"
upper = 60.0
[design.variables.w_fc]
low = 0.5
high = 3.0
"""


def _cli_has_run() -> bool:
    from railtune.cli import main as cli

    parser = cli._build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return "run" in sub.choices


def test_three_mistakes_reported_together():
    with pytest.raises(StudyFileError) as info:
        parse_study(THREE_MISTAKES, "three.toml")
    err = info.value
    assert isinstance(err, ParameterError) and isinstance(err, ValueError)
    got = {p.path: p for p in err.problems}
    assert set(got) == {"vehicle.m", "track.sped", "design.objective"}
    assert got["vehicle.m"].value == -30e3 and "[1, 1e+06]" in got["vehicle.m"].expected and got["vehicle.m"].line == 6
    assert got["track.sped"].line == 9 and "speed" in got["track.sped"].expected
    assert got["design.objective"].value == "comfort" and "ride_quality_pct_g" in got["design.objective"].expected
    assert got["design.objective"].line == 17
    text = str(err)
    assert "3 problems" in text
    for needle in ("line 6: vehicle.m = -30000", "line 9: track.sped = 55", "did you mean 'speed'?",
                   "line 17: design.objective = 'comfort'"):
        assert needle in text


def test_more_checks_paths_and_lines():
    head = '[[design.constraints]]\nmetric = "max_deflection_mm"'
    bad = THREE_MISTAKES.replace('family = "self-zero-skyhook"', 'family = "skyhookk"').replace(
        head, head + "\nlower = 80.0")
    bad += "\n[robustness]\nplants = 10\nsampling = \"grid\"\n\n[outputs]\ntables = [\"assessment\", \"pictures\"]\n"
    with pytest.raises(StudyFileError) as info:
        parse_study(bad, "more.toml")
    paths = {p.path for p in info.value.problems}
    assert {"controller.family", "design.constraints[0].lower", "robustness.plants", "outputs.tables[1]"} <= paths
    assert all(p.line is not None for p in info.value.problems)


def test_malformed_toml_one_line_with_line_number():
    with pytest.raises(StudySyntaxError) as info:
        parse_study('[study]\nname = "x"\nkind = quarter-car\n', "broken.toml")
    text = str(info.value)
    assert "\n" not in text and "line 3" in text and "invalid TOML" in text


def test_paper_kind_accepts_only_study_section():
    with pytest.raises(StudyFileError) as info:
        parse_study('[study]\nname = "p"\nkind = "paper"\npaper = "fo-skyhook-2019"\n[vehicle]\nm = 1\n')
    assert {p.path for p in info.value.problems} == {"study.paper", "vehicle"}


def test_shipped_files_are_valid():
    for path in [*PAPER_FILES.values(), HEAVY, TILT]:
        study = load_study(path)
        assert study.name == path.stem


@pytest.fixture(scope="module")
def heavy_runs(tmp_path_factory):
    study = load_study(HEAVY)
    a = tmp_path_factory.mktemp("a")
    b = tmp_path_factory.mktemp("b")
    run_study(study, a, quick=True)
    run_study(study, b, quick=True)
    return a / study.name, b / study.name


def test_heavy_vehicle_report_complete(heavy_runs):
    out, _ = heavy_runs
    for name in ("assessment", "design", "optima", "sweep", "robustness", "robustness_summary"):
        assert (out / "tables" / f"{name}.csv").stat().st_size > 0
    for name in ("sweep", "robustness"):
        assert (out / "figures" / f"{name}.png").read_bytes().startswith(b"\x89PNG")
    html = (out / "report.html").read_text(encoding="utf-8")
    for title in ("Vehicle and inputs", "Design", "Assessment", "Sweep", "Robustness", "Study file", "Manifest"):
        assert title in html
    assert html.count("data:image/png;base64,") == 2
    # issue 20: the design's verdict opens the report: each requirement checked at the design, the objective
    # against passive, the design against the study's other schemes
    assert html.index("<h2>Verdict</h2>") < html.index("<h2>About</h2>") < html.index("<h2>Design</h2>")
    verdict = html[html.index("<h2>Verdict</h2>"):html.index("<h2>About</h2>")]
    assert "The design meets 1 of 1 requirements" in verdict and "against passive" in verdict
    assert "max_deflection_mm&lt;=60" in verdict and "<th>change vs passive [%]</th>" in verdict
    md = (out / "report.md").read_text(encoding="utf-8")
    assert "figures/sweep.png" in md
    manifest = json.loads((out / "manifest.json").read_text(encoding="utf-8"))
    assert manifest["extra"]["study_file"] == HEAVY.read_text(encoding="utf-8")
    assert manifest["seed"] == 7 and manifest["config"]["vehicle"]["m"] == 40e3
    assert {"packages", "git_commit", "railtune_version"} <= set(manifest)
    assessment = (out / "tables" / "assessment.csv").read_text().splitlines()
    assert [line.split(",")[0] for line in assessment[1:]] == ["passive", "controller", "design"]


def test_heavy_vehicle_byte_identical(heavy_runs):
    a, b = heavy_runs
    files_a = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    assert files_a == sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file())
    for rel in files_a:
        assert (a / rel).read_bytes() == (b / rel).read_bytes(), rel


def test_tilt_example_runs(tmp_path):
    files = run_study(load_study(TILT), tmp_path, quick=True)
    out = tmp_path / "tilt-own-pid"
    assert out / "report.html" in files
    rows = (out / "tables" / "assessment.csv").read_text().splitlines()
    assert [r.split(",")[0] for r in rows[1:]] == ["zn", "cf4", "mine", "design"]
    md = (out / "report.md").read_text(encoding="utf-8")
    verdict = md[md.index("## Verdict"):md.index("## About")]
    # gain_margin (absolute) is not an assessment column: the design's own evaluation of it is used
    assert "The design meets 2 of 2 requirements" in verdict and "not assessed" not in verdict
    assert len((out / "tables" / "robustness.csv").read_text().splitlines()) == 1 + 5 * 4


#: fo-skyhook-2018 now re-optimises the fractional rows (minutes even with quick=True): compared only when
#: RAILTUNE_SLOW_TESTS=1. tilt-pid-2017 (quick, ~15 s for both runs) is always compared.
_SLOW = os.environ.get("RAILTUNE_SLOW_TESTS", "") not in ("", "0")


@pytest.mark.slow
@pytest.mark.parametrize("paper", [pytest.param("fo-skyhook-2018", marks=pytest.mark.skipif(
    not _SLOW, reason="minutes long; set RAILTUNE_SLOW_TESTS=1")), "tilt-pid-2017"])
def test_paper_study_file_gives_the_tables_of_reproduce(tmp_path, paper, request):
    study = load_study(PAPER_FILES[paper])
    run_study(study, tmp_path / "run", quick=True)
    if paper == "tilt-pid-2017":           # the session's quick run (conftest) is reproduce at the default seed
        assert study.seed == SHARED_TILT_SEED
        rep = request.getfixturevalue("shared_quick_tilt")
    else:
        rep = tmp_path / "rep"
        reproduce(paper, rep, quick=True)
    ours = tmp_path / "run" / paper / "tables"
    ref = rep / paper / "tables"
    names = sorted(p.name for p in ref.iterdir())
    assert names and sorted(p.name for p in ours.iterdir()) == names
    for name in names:
        assert (ours / name).read_bytes() == (ref / name).read_bytes(), name
    manifest = json.loads((tmp_path / "run" / paper / "manifest.json").read_text(encoding="utf-8"))
    assert manifest["extra"]["paper"] == paper and "kind = \"paper\"" in manifest["extra"]["study_file"]


@pytest.mark.skipif(not _cli_has_run(), reason="railtune run is not wired into the CLI yet")
def test_cli_run_exit_2_lists_every_problem(tmp_path, capsys):
    from railtune.cli.main import main

    path = tmp_path / "three.toml"
    path.write_text(THREE_MISTAKES, encoding="utf-8")
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "vehicle.m" in err and "track.sped" in err and "design.objective" in err
    assert not (tmp_path / "out").exists()


TILT_TABLE5_SCENARIO = """\
[study]
name = "t5"
kind = "tilt"
[vehicle]
theta0_ddot = {dd}
[track]
{rounding}
[controllers.cf8]
family = "table4"
row = "CF8"
"""


def test_tilt_file_sets_table5_scenario():
    """``theta0_ddot`` and ``corner_rounding_m`` reach the vehicle and the curve; θ̈0 on sharp corners is
    refused (impulsive) with the path of the key."""
    from railtune.studies.files.tilt_run import tilt_scenario
    from railtune.studies.papers.tilt_pid_2017.config import TABLE5_CORNER_ROUNDING_M

    rounding = f"corner_rounding_m = {TABLE5_CORNER_ROUNDING_M}"
    cfg = parse_study(TILT_TABLE5_SCENARIO.format(dd="true", rounding=rounding))
    vehicle, curve, _ = tilt_scenario(cfg.config)
    assert vehicle.include_theta0_ddot and curve.corner_rounding_m == TABLE5_CORNER_ROUNDING_M
    with pytest.raises(StudyFileError) as info:
        parse_study(TILT_TABLE5_SCENARIO.format(dd="true", rounding=""))
    assert {p.path for p in info.value.problems} == {"vehicle.theta0_ddot"}
    with pytest.raises(StudyFileError) as info:
        parse_study(TILT_TABLE5_SCENARIO.format(dd="false", rounding="corner_rounding_m = -3"))
    assert {p.path for p in info.value.problems} == {"track.corner_rounding_m"}
