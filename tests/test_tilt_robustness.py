"""Robustness of tilt controllers (railtune.robustness.tilt; tilt-pid-2017 §5.2, Tables 7–10) and the
design-study scorecards (railtune.studies.papers.tilt_pid_2017.design, .design_tables)."""

from __future__ import annotations

import numpy as np
import pytest

from railtune.controllers.pid import PID
from railtune.errors import ParameterError
from railtune.models.tilt import TiltEndView
from railtune.robustness.tilt import (
    CONTROLLER_PERTURBATIONS,
    PLANT_IDS,
    compensated_open_loops,
    controller_fragility,
    perturb_controller,
    perturbed_vehicle,
    plant_robustness,
    table8,
    table9,
)
from railtune.studies.papers.tilt_pid_2017.data import TABLE8_PAPER, TABLE9_PAPER
from railtune.studies.papers.tilt_pid_2017.design import ROBUSTNESS_CONTROLLERS, compute_design_study, paper_pid
from railtune.studies.papers.tilt_pid_2017.design_tables import design_tables
from railtune.studies.papers.tilt_pid_2017.figures import figure14, figure15


@pytest.fixture(scope="module")
def paper_controllers():
    return {col: paper_pid(name) for col, name in ROBUSTNESS_CONTROLLERS.items()}


@pytest.fixture(scope="module")
def robustness(paper_controllers):
    return plant_robustness(paper_controllers)


def test_unstable_pattern_of_tables_8_and_9(robustness):
    """Z-N detuned unstable on P3; CF3 on P2, P3; CF6 on P3; CF7 and CF8 stable everywhere (20/20 cells).
    The P3 verdicts sit within ~10 % of the stability boundary (tilt-vehicle-parameters.md)."""
    stable = {(r.plant, r.controller): bool(r.stable) for r in robustness.itertuples()}
    for pid in PLANT_IDS:
        for col in ROBUSTNESS_CONTROLLERS:
            assert stable[(pid, col)] == (TABLE8_PAPER[pid][col] is not None), (pid, col)
            assert stable[(pid, col)] == (TABLE9_PAPER[pid][col] is not None), (pid, col)
    unstable = sorted(k for k, v in stable.items() if not v)
    assert unstable == [("P2", "CF3"), ("P3", "CF3"), ("P3", "CF6"), ("P3", "Z-N Detuned")]


def test_tables_8_9_layout(robustness):
    t8, t9 = table8(robustness), table9(robustness)
    assert list(t8.index) == list(PLANT_IDS) and list(t8.columns) == list(ROBUSTNESS_CONTROLLERS)
    assert t8.loc["P3", "Z-N Detuned"] == "Unstable" and t9.loc["P2", "CF3"] == "Unstable"
    assert isinstance(t8.loc["P0", "CF7"], float)
    # degradation is against the same perturbed plant without tilt; P0 is the nominal value
    p0 = robustness[(robustness.plant == "P0") & (robustness.controller == "CF8")].iloc[0]
    assert p0.ride_quality_degradation_pct == pytest.approx(11.29, abs=0.05)
    p1 = robustness[(robustness.plant == "P1") & (robustness.controller == "CF8")].iloc[0]
    assert p1.ride_quality_nontilting_pct_g != pytest.approx(p0.ride_quality_nontilting_pct_g, rel=1e-3)


def test_plant_perturbations_are_table7():
    nom = TiltEndView()
    assert perturbed_vehicle("P0") == nom
    p3 = perturbed_vehicle("P3")
    assert p3.m_v == pytest.approx(0.8 * nom.m_v) and p3.i_vr == pytest.approx(0.8 * nom.i_vr)
    assert p3.c_rz == pytest.approx(0.6 * nom.c_rz) and p3.k_vr == pytest.approx(1.2 * nom.k_vr)
    assert p3.k_sy == nom.k_sy and p3.c_sy == nom.c_sy
    p4 = perturbed_vehicle("P4")
    assert p4.k_sz == pytest.approx(0.7 * nom.k_sz) and p4.c_rz == pytest.approx(1.2 * nom.c_rz)
    with pytest.raises(ParameterError):
        perturbed_vehicle("P5")


def test_controller_perturbations_are_table10():
    k = PID(0.1, 0.2, 0.3)
    expect = {"CP1": (1.2, 0.8, 1.2), "CP2": (0.8, 1.2, 0.8), "CP3": (1.2, 1.0, 1.0), "CP4": (0.8, 1.0, 1.0)}
    assert set(CONTROLLER_PERTURBATIONS) == set(expect)
    for cp, (fk, fi, fd) in expect.items():
        q = perturb_controller(k, cp)
        assert (q.kp, q.ti, q.td, q.N) == pytest.approx((0.1 * fk, 0.2 * fi, 0.3 * fd, k.N))
    assert perturb_controller(k, "CP0") is k
    with pytest.raises(ParameterError):
        perturb_controller(k, "CP9")


def test_fragility_and_open_loops(paper_controllers, tmp_path):
    sub = {k: paper_controllers[k] for k in ("CF7", "CF8")}
    fr = controller_fragility(sub)
    assert len(fr) == 10 and fr["stable"].all()
    cf7 = fr[fr.controller == "CF7"].set_index("perturbation")
    # more gain (CP1, CP3) lowers P_CT and raises the degradation: the trade-off of Fig. 15
    assert cf7.loc["CP1", "pct_standing"] < cf7.loc["CP0", "pct_standing"] < cf7.loc["CP2", "pct_standing"]
    assert cf7.loc["CP1", "ride_quality_degradation_pct"] > cf7.loc["CP2", "ride_quality_degradation_pct"]
    ol = compensated_open_loops(sub, omega=np.logspace(-1, 1, 20))
    assert len(ol) == 2 * len(PLANT_IDS) * 20 and {"mag_db", "phase_deg"} <= set(ol.columns)
    assert figure14(ol, tmp_path / "f14.png").stat().st_size > 0
    assert figure15(fr, tmp_path / "f15.png").stat().st_size > 0


@pytest.fixture(scope="module")
def cards():
    data = compute_design_study(quick=True, seed=0, fopid=False, problems=("CF5",))
    return design_tables(quick=True, seed=0, data=data)


def test_design_scorecards(cards):
    assert set(cards) == {"Table 4", "CF designs", "Table 8", "Table 9"}
    for name in ("Table 8", "Table 9"):
        stab = [r for r in cards[name] if r.quantity.startswith("closed loop stable")]
        assert len(stab) == 25 and all(r.status == "match" for r in stab)
    # Table 9's P_CT on Table 5's scenario, by Table 5's rule: all but the three P4 cells match
    pct = [r for r in cards["Table 9"] if r.quantity == "pct_standing"]
    assert len(pct) == 21
    missed = sorted(r.row for r in pct if r.status != "match")
    assert missed == ["P4 / CF6", "P4 / CF7", "P4 / Z-N Detuned"]
    assert all(r.status == "mismatch" and "systematic offset" in r.note for r in pct if r.row in missed)
    cons = [r for r in cards["CF designs"] if "satisfied" in r.quantity]
    assert cons and all(r.status == "match" for r in cons)
    t4 = {(r.row.split(" ")[0] + (" cal" if "calibrated" in r.row else ""), r.quantity): r for r in cards["Table 4"]}
    assert t4[("CF5", "kp")].status == "unreproducible"            # exact-spectral rqd is stricter
    for q in ("kp", "ti", "td"):                                   # CF5 is pinned by GM, PM and rqd
        assert t4[("CF5 cal", q)].status == "match"
        assert t4[("Z-N", q)].status == "match"
