"""``railtune reproduce tilt-pid-2017`` (quick): files, scorecard structure and statuses, report, determinism."""

from __future__ import annotations

import csv
import io
import json
import re

import pytest
from conftest import SHARED_TILT_SEED

from railtune.models.tilt import tilt_design_plant_zpk
from railtune.studies.papers.tilt_pid_2017.compute import eq6_zpk_from_printed
from railtune.studies.papers.tilt_pid_2017.config import NAME
from railtune.studies.papers.tilt_pid_2017.data import TABLE4_CONTROLLERS

COLUMNS = "table,row,quantity,unit,paper,ours,deviation,tolerance,status,note"
SEED = SHARED_TILT_SEED
FIGURES = ("fig4", "fig5ab", "fig5c", "fig6", "fig7ace", "fig7bdf", "fig12", "fig13", "ranking", "fig14", "fig15",
           "precedence")
TABLES = ("table4", "table5", "table6", "table8", "table9", "cf_designs", "comfort", "precedence", "implementation",
          "robust")
ERRATA = {("CF1", "gain margin GM"), ("CF2", "gain margin GM"), ("CF2", "phase margin PM"),
          ("CF2", "sensitivity peak ||S||inf")}


@pytest.fixture(scope="module")
def run_a(shared_quick_tilt):
    """The session's quick run (conftest): its byte-identity on a second run is test_reproducibility's."""
    root = shared_quick_tilt / NAME
    return root, sorted(p for p in root.rglob("*") if p.is_file())


def rows(path) -> list[dict[str, str]]:
    return list(csv.DictReader(io.StringIO(path.read_text(encoding="utf-8"))))


def test_files_exist(run_a):
    root, files = run_a
    expected = ({root / "tables" / f"{t}.csv" for t in TABLES} | {root / "report.html", root / "report.md",
                root / "manifest.json"} | {root / "figures" / f"{f}.png" for f in (*FIGURES, "summary")})
    assert set(files) == expected
    assert files == sorted(files)
    assert all(p.stat().st_size > 0 for p in files)
    assert not [p for p in root.parent.iterdir() if p.name.startswith(".")]          # no temporaries left


def test_csv_columns_exact(run_a):
    root, _ = run_a
    for name in ("table5.csv", "table6.csv"):
        assert (root / "tables" / name).read_text(encoding="utf-8").splitlines()[0] == COLUMNS


def test_table6_statuses(run_a):
    root, _ = run_a
    t6 = rows(root / "tables" / "table6.csv")
    cells = [r for r in t6 if r["table"] == "Table 6"]
    assert len(cells) == 40 and {r["row"] for r in cells} == set(TABLE4_CONTROLLERS)
    assert sum(r["status"] == "match" for r in cells) == 36
    errata = {(r["row"], r["quantity"]) for r in cells if r["status"] == "erratum"}
    assert errata == ERRATA
    assert all("erratum" in r["note"] for r in cells if r["status"] == "erratum")
    zn = {r["quantity"]: r for r in t6 if r["table"].startswith("Section 4.1")}
    assert set(zn) == {"ultimate gain k_u", "ultimate period T_u"}
    assert all(r["status"] == "match" for r in zn.values())
    assert float(zn["ultimate gain k_u"]["ours"]) == pytest.approx(0.3243, abs=1e-4)
    assert float(zn["ultimate period T_u"]["ours"]) == pytest.approx(0.8255, abs=1e-4)


def test_table5_statuses_as_designed(run_a):
    root, _ = run_a
    t5 = rows(root / "tables" / "table5.csv")
    main = [r for r in t5 if r["table"] == "Table 5"]
    assert len(main) == 10 * 11
    compared = {"lateral accel. peak", "roll gyro peak", "P_CT peak jerk", "P_CT standing", "P_CT seated"}
    rms = {"lateral accel. r.m.s. deviation", "roll gyro r.m.s. deviation"}
    for r in main:
        if r["quantity"] in compared:
            assert r["status"] in ("match", "mismatch") and r["tolerance"] != ""
            dev = float(r["ours"]) / float(r["paper"]) - 1.0
            assert (abs(float(r["deviation"])) <= float(r["tolerance"]) + 1e-12) == (r["status"] == "match")
            assert f"{100 * dev:+.1f} %" in r["note"]                   # the measured deviation is reported
        else:
            assert r["status"] == "unreproducible" and r["note"]
            assert r["quantity"] in rms or r["quantity"].startswith("ride quality")
    by = {(r["row"], r["quantity"]): r for r in main}
    # with theta0_ddot and rounded corners (StudyConfig) every compared cell matches (Z-N rows 5 %, CF rows 10 %)
    # except the Z-N original roll-gyro peak (+7.5 %), whose note says why
    for name in ("Z-N PID (Original)", "Z-N PID (De-tuned)"):
        for q in ("lateral accel. peak", "P_CT peak jerk", "P_CT standing", "P_CT seated"):
            assert by[(name, q)]["status"] == "match", (name, q)
        assert "corners rounded over 29 m" in by[(name, "P_CT standing")]["note"]
    n_match = sum(r["status"] == "match" for r in main)
    mismatches = [(r["row"], r["quantity"]) for r in main if r["status"] == "mismatch"]
    assert n_match + len(mismatches) == 50 and n_match >= 49
    assert mismatches in ([], [("Z-N PID (Original)", "roll gyro peak")])
    if mismatches:
        assert "least damped loop" in by[mismatches[0]]["note"]
    stochastic = [r for r in main if r["quantity"].startswith("ride quality")]
    assert len(stochastic) == 40
    assert all("single" in r["note"] and "s.d." in r["note"] for r in stochastic if "single-run" in r["quantity"])
    foot = [r for r in t5 if r["table"] == "Table 5 (footnote)"]
    assert len(foot) == 2 and all(r["status"] == "unreproducible" and r["paper"] == "2.848" for r in foot)
    assert float(foot[0]["ours"]) == pytest.approx(1.917, abs=1e-3)


def test_manifest(run_a):
    root, _ = run_a
    m = json.loads((root / "manifest.json").read_text(encoding="utf-8"))
    assert {"study", "config", "seed", "railtune_version", "python", "platform", "packages", "git_commit",
            "git_dirty", "command"} <= set(m)
    assert m["study"] == "tilt-pid-2017" and m["seed"] == SEED
    cfg = m["config"]
    assert cfg["quick"] is True and cfg["seeds"] == list(range(SEED, SEED + cfg["n_seeds"]))
    assert {"vehicle", "curve", "irregularity", "weighting", "table5_rel_tol", "table6_tolerance"} <= set(cfg)
    assert "nondeterministic" not in m


def test_report_self_contained(run_a):
    root, _ = run_a
    html = (root / "report.html").read_text(encoding="utf-8")
    assert html.count("data:image/png;base64,") == len(FIGURES) + 1           # + the headline figure
    assert (root / "figures" / "summary.png").read_bytes().startswith(b"\x89PNG")
    srcs = re.findall(r'(?:src|href)="([^"]*)"', html)
    assert all(s.startswith(("data:", "#")) for s in srcs), srcs
    for title in ("About", "Table 6", "Table 5", "ranking", "conventions", "errata"):
        assert title.lower() in html.lower()
    # issue 20: the paper's order, each table followed by its figures
    order = [html.index(t) for t in ("<h2>What was reproduced</h2>", "alt=\"Every compared number", "<h2>About</h2>",
                                     "<h2>Ziegler-Nichols design", "Fig. 4 -", "<h2>Table 4", "Fig. 6 -", "<h2>Table 5",
                                     "<h2>Table 6", "Fig. 7(a)", "Fig. 12 -", "<h2>Table 8", "Fig. 14 -",
                                     "<h2>Table 9", "Fig. 15 -", "<h2>Beyond the paper", "<h2>Manifest")]
    assert order == sorted(order)
    for phrase in ("single realisation", "unknown weighting", "Spearman", "tilt with precedence", "published trend"):
        assert phrase.lower() in html.lower()
    md = (root / "report.md").read_text(encoding="utf-8")
    links = re.findall(r"!\[[^\]]*\]\(<([^>]+)>\)", md)
    assert len(links) == len(FIGURES) + 1 and all((root / link).is_file() for link in links)


def test_eq6_printed_numbers_are_the_design_plant():
    z, p, k = eq6_zpk_from_printed()
    z0, p0, k0 = tilt_design_plant_zpk()
    key = lambda x: (round(x.real, 9), round(x.imag, 9))  # noqa: E731
    assert sorted(z, key=key) == pytest.approx(sorted(z0, key=key))
    assert sorted(p, key=key) == pytest.approx(sorted(p0, key=key))
    assert k == k0


def test_precedence_beside_nulling(run_a):
    """Beyond the paper (issue 16): precedence (following, leading) beside Z-N, CF7, CF8 and the FO-PID on P0-P4,
    the non-tilting references; every published trend the report checks agrees with our numbers."""
    root, _ = run_a
    import pandas as pd

    f = pd.read_csv(root / "tables" / "precedence.csv")
    assert {"precedence (following)", "precedence (leading)", "Z-N detuned", "CF7", "CF8", "non-tilting 45 m/s",
            "non-tilting 58 m/s"} <= set(f["scheme"])
    assert set(f["plant"]) == {"P0", "P1", "P2", "P3", "P4"}
    nom = f[f["plant"] == "P0"].set_index("scheme")
    assert nom.loc["precedence (leading)", "pct_standing"] > nom.loc["precedence (following)", "pct_standing"]
    assert nom.loc["precedence (following)", "ride_quality_degradation_pct"] <= 7.5 + 1e-6
    html = (root / "report.html").read_text(encoding="utf-8")
    section = html[html.index("tilt with precedence"):]
    assert "wins" in section and ">False<" not in section[:section.index("Table 6")]


def test_cf7_cf8_on_the_train(run_a):
    """Beyond the paper (issue 17): CF7 and CF8's lowest standard sample rate and smallest coefficient word keeping
    P_CT (standing) and ride quality within 1 % of the continuous design, on the study's scenario (measured: CF7
    100 Hz / 10 bits, CF8 200 Hz / 14 bits; every change listed is within the 1 %)."""
    root, _ = run_a
    import pandas as pd

    t = pd.read_csv(root / "tables" / "implementation.csv").set_index("scheme")
    assert list(t.index) == ["CF7", "CF8"]
    assert list(t["lowest fs within 1 % [Hz]"]) == [100.0, 200.0]
    assert list(t["smallest word at that fs [bits]"]) == [10, 14]
    for col in ("P_CT change at that fs [%]", "ride quality change at that fs [%]", "P_CT change at that word [%]",
                "ride quality change at that word [%]"):
        assert (t[col].abs() <= 1.0).all(), col
    assert "CF7 and CF8 on the train" in (root / "report.html").read_text(encoding="utf-8")
