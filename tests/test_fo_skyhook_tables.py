"""fo-skyhook-2018 Tables 2 (conventional rows) and 3 (iCsky rows): paper vs ours, printed-digit tolerances.

Tolerances: half a unit of the printed digit plus the spread over the rounding box of the printed inputs
(railtune.studies.papers.tolerance). Rows we cannot match carry the reason in the scorecard note:
* Passive ride quality — unbounded H2 gives 3.450 %g vs 3.37 (band limit not stated), `unreproducible`;
* iCsky (man.) — its omega_fc is not printed and the printed 89.0 mm lies below the exact minimum peak
  deflection (89.19 mm) at c_t = 190 kN s/m, zeta = 0.707, so the row is `unreproducible`; we check instead
  that the defining point (argmin of peak deflection) is where the reference file puts it.
"""

from __future__ import annotations

import pytest

from railtune.studies.papers.fo_skyhook_2018.config import StudyConfig
from railtune.studies.papers.fo_skyhook_2018.designs import run_designs
from railtune.studies.papers.fo_skyhook_2018.tables import table2, table3


@pytest.fixture(scope="module")
def computed():
    cfg = StudyConfig()
    designs = run_designs(cfg)
    return cfg, designs, table2(cfg, designs), table3(cfg, designs)


def _status(card, row, quantity):
    hits = [r for r in card if r.row == row and r.quantity == quantity]
    assert len(hits) == 1, (row, quantity)
    return hits[0]


def test_table2_conventional_rows_match(computed):
    _, _, t2, _ = computed
    for r in t2:
        if r.table != "Table 2":
            continue
        if (r.row, r.quantity) == ("Passive", "ride quality"):
            assert r.status == "unreproducible" and r.ours == pytest.approx(3.4504, abs=1e-4)
            continue
        assert r.status == "match", (r.row, r.quantity, r.paper, r.ours, r.tolerance)


def test_table3_icsky_rows(computed):
    _, _, _, t3 = computed
    for r in t3:
        if r.row == "iCsky (man.)":
            assert r.status == "unreproducible" and "not printed" in r.note
        else:
            assert r.status == "match", (r.row, r.quantity, r.paper, r.ours, r.tolerance)
    rows = {r.row for r in t3}
    assert {"iCsky (optim.-A) re-optimised", "iCsky (optim.-B) re-optimised"} <= rows


def test_reoptimised_optima_land_on_the_papers(computed):
    _, designs, _, _ = computed
    a = designs.optima["iCsky (optim.-A)"].best
    b = designs.optima["iCsky (optim.-B)"].best
    assert a.x[0] == pytest.approx(1.59, abs=0.01) and a.x[1] * 190e3 == pytest.approx(79.61e3, rel=2e-3)
    assert a.objective == pytest.approx(1.843, abs=5e-4)
    assert b.x[0] == pytest.approx(1.87, abs=0.01) and b.x[1] == pytest.approx(0.55, abs=1e-6)
    assert b.x[2] * 190e3 == pytest.approx(79.23e3, rel=2e-3)
    assert b.objective == pytest.approx(1.808, abs=5e-4)
    for res in designs.optima.values():
        assert res.best.metrics["max_deflection_mm"] <= 60.0 + 1e-6
        assert len(res.optima) == 10


def test_manual_design_definition(computed):
    _, designs, _, _ = computed
    assert designs.wfc_manual == pytest.approx(1.708, abs=1e-3)
    assert designs.ct60 / 1e3 == pytest.approx(51.21, abs=0.01)
