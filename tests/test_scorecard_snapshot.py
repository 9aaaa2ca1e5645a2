"""Every scorecard cell of the full reproduction (``make reproduce``) is where it was before the redesign of
issue 12 (snapshot: ``tests/data/scorecards-before-redesign``, written by ``make reproduce`` on commit
72c92ee), to 1e-6 relative, with the same status — except the cells listed in :data:`ALLOWED_MOVES` (and the
status changes in :data:`ALLOWED_STATUS`), each
with the reason and the bound it must stay within (some move with the CPU the run is on: the reasons say
how that was established).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from railtune.report.compare import compare_scorecards
from railtune.studies.registry import reproduce

SNAPSHOT = Path(__file__).parent / "data" / "scorecards-before-redesign"

_HISTORY = ("the first-wave code (72c92ee) gives the new value too when the problem is solved on its own "
            "(solve_designs(problems=[...])): the snapshot's value came out of the whole run's process history "
            "(rounding of SIMD reductions depends on array alignment), which SLSQP amplifies in a flat valley of "
            "the objective; the evaluation itself is bitwise the first wave's (tests/test_tilt_design.py)")

_CPU = ("the snapshot was written on an Intel x86-64 machine; on an AMD EPYC the first-wave code (72c92ee) gives "
        "the moved value itself (measured 2026-12-21: make reproduce at 72c92ee and at the redesign on one AMD "
        "machine differ only in the CF7 calibrated gains): NumPy's SIMD reductions round differently per CPU and "
        "the optimisers amplify ~1e-16 in flat valleys of their objectives (measured moves: CF4 gains 2.8e-3, "
        "tifCsky re-optimised 6e-5, CF1 gains 2e-6 relative, one Monte Carlo plant of 100 within 1e-5 of the "
        "60 mm limit); no status changes")

_RQ_REFINED = ("2026-12-24: the tilt ride quality refines its quadrature adaptively where the two fixed rules differ "
               "by more than 1e-4 (a closed-loop resonance narrower than a panel: docs/conventions.md). The perturbed "
               "plants' loops of Table 8 have such resonances (P4 / CF3: 176.81 -> 175.95 %, the new value the "
               "converged one), and CF3's optimiser visits such points on its way (gains move ~4e-5 relative); "
               "no status changes")

_POWERS = ("2026-12-25: the tilt curve response takes (e^{λh})^k by doubling instead of a running product (4.8e-15 "
           "apart, a fifth of the cost): in the same flat valleys CF4's gains moved 3.8-4.3e-3, CF7 calibrated's "
           "3.1-6.1e-3, CF3 calibrated's 1.4-2.2e-6 and CF4's ITAE 1.9e-6 relative (measured against the run "
           "before, one machine); no status changes")

#: (file, table, row prefix, quantity) → (absolute bound on the move, reason). Nothing else may move.
_DEFLECTION_FIXED = (
    "2026-12-24: the exact tifCsky deflection was 0.03-0.77 % low — every member of its approximant sequence carried "
    "the shifted factors' 2-decade band limitation (docs/conventions.md, Fractional operators). At the printed design "
    "it is 60.052 mm, not 59.930 (an exact inverse Laplace transform: 60.05214 mm); the re-optimised design, now held "
    "at the true 60 mm, moves inside its indifference region, and its ride quality 1.70718 %g matches the printed "
    "1.706 (the 'better optimum' of 0.0021 %g was this bias)")

ALLOWED_MOVES: dict[tuple[str, str, str, str], tuple[float, str]] = {
    ("fo-skyhook-2018/table3.csv", "Table 3", "tifCsky at printed parameters", "max suspension deflection"):
        (0.13, _DEFLECTION_FIXED),
    ("fo-skyhook-2018/table3.csv", "Table 3", "tifCsky re-optimised", "max suspension deflection"):
        (3e-3, _DEFLECTION_FIXED),
    ("fo-skyhook-2018/table3.csv", "Table 3", "tifCsky re-optimised", "ride quality"): (4e-3, _DEFLECTION_FIXED),
    **{("tilt-pid-2017/table4.csv", "Table 4", row, q): (1e-4 * v, _RQ_REFINED + "; " + _POWERS)
       for row in ("CF3 (ITAE", "CF3 calibrated") for q, v in (("kp", 0.28), ("ti", 0.24), ("td", 0.11))},
    **{("tilt-pid-2017/table8.csv", "Table 8", row, q): (1.0, _RQ_REFINED)
       for row in ("P2 / CF6", "P3 / CF7", "P3 / CF8", "P4 / CF3", "P4 / CF6", "P4 / CF7")
       for q in ("ride_quality_degradation_pct", "ride_quality_degradation_pct change from P0")},
    **{("tilt-pid-2017/table4.csv", "Table 4", "CF4 (ITAE", q): (1e-2 * v, _HISTORY + "; " + _CPU + "; " + _POWERS)
       for q, v in (("kp", 0.0775), ("ti", 0.0589), ("td", 0.444))},
    **{("tilt-pid-2017/table4.csv", "Table 4", "CF1 (ITAE", q): (1e-5 * v, _CPU)
       for q, v in (("kp", 0.172), ("ti", 0.109), ("td", 0.222))},
    ("tilt-pid-2017/cf_designs.csv", "CF designs", "CF4", "itae no worse than paper's controller"):
        (1e-5 * 3.69, _CPU + "; " + _POWERS),
    ("fo-skyhook-2018/robustness.csv", "Section 7", "tifCsky", "plants with max deflection <= 60 mm"): (1.0, _CPU),
    ("fo-skyhook-2018/table3.csv", "Table 3", "tifCsky re-optimised", "min closed-loop damping"):
        (0.1, _DEFLECTION_FIXED + "; " + _CPU),
    ("fo-skyhook-2018/table3.csv", "Table 3", "tifCsky re-optimised", "sensitivity peak ||S||inf"): (1e-4 * 1.89, _CPU),
    **{("fo-skyhook-2018/table3.csv", "Table 3 (design)", "tifCsky re-optimised", q):
       (3e-3 * v, _DEFLECTION_FIXED + "; " + _CPU)
       for q, v in (("HPF cut-off omega_fc", 2.04), ("HPF damping ratio", 0.619), ("fractional order n", 0.713))},
    # a P_CT objective: the issue allows 5 % for these gains
    **{("tilt-pid-2017/table4.csv", "Table 4", "CF7 calibrated", q): (0.05 * v, _HISTORY + "; " + _POWERS)
       for q, v in (("kp", 0.128), ("ti", 0.148), ("td", 0.155))},
}

#: Status changes allowed, with the status the cell must now have and the reason.
ALLOWED_STATUS: dict[tuple[str, str, str, str], tuple[str, str]] = {
    ("fo-skyhook-2018/table3.csv", "Table 3", "tifCsky re-optimised", "ride quality"): ("match", _DEFLECTION_FIXED),
}


@pytest.fixture(scope="module")
def full_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("reproduce")
    reproduce("all", out)
    return out


def _allowed(change, allowed: dict = ALLOWED_MOVES):
    for (f, t, r, q), bound in allowed.items():
        if change.file == f and change.table == t and change.row.startswith(r) and change.quantity == q:
            return bound
    return None


@pytest.mark.slow
def test_every_cell_is_where_it_was(full_run: Path) -> None:
    changes = compare_scorecards(SNAPSHOT, full_run, rtol=1e-6)
    bad = []
    for c in changes:
        if c.kind == "status" and (_allowed(c, ALLOWED_STATUS) or ("",))[0] == c.new:
            continue
        allowed = _allowed(c)
        if c.kind != "moved" or allowed is None:
            bad.append(str(c))
            continue
        if abs(float(c.new) - float(c.old)) > allowed[0]:
            bad.append(f"{c} beyond its allowed {allowed[0]:g} ({allowed[1]})")
    assert not bad, "\n".join(bad)
