"""Every scorecard cell of the full reproduction (``make reproduce``) is where it was before the redesign of
issue 12 (snapshot: ``tests/data/scorecards-before-redesign``, written by ``make reproduce`` on commit
72c92ee), to 1e-6 relative, with the same status — except the cells listed in :data:`ALLOWED_MOVES`, each
with the reason and the bound it must stay within.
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

#: (file, table, row prefix, quantity) → (absolute bound on the move, reason). Nothing else may move.
ALLOWED_MOVES: dict[tuple[str, str, str, str], tuple[float, str]] = {
    **{("tilt-pid-2017/table4.csv", "Table 4", "CF4 (ITAE", q): (1e-4 * v, _HISTORY)
       for q, v in (("kp", 0.0775), ("ti", 0.0589), ("td", 0.444))},
    # a P_CT objective: the issue allows 5 % for these gains
    **{("tilt-pid-2017/table4.csv", "Table 4", "CF7 calibrated", q): (0.05 * v, _HISTORY)
       for q, v in (("kp", 0.128), ("ti", 0.148), ("td", 0.155))},
}


@pytest.fixture(scope="module")
def full_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("reproduce")
    reproduce("all", out)
    return out


def _allowed(change) -> tuple[float, str] | None:
    for (f, t, r, q), bound in ALLOWED_MOVES.items():
        if change.file == f and change.table == t and change.row.startswith(r) and change.quantity == q:
            return bound
    return None


@pytest.mark.slow
def test_every_cell_is_where_it_was(full_run: Path) -> None:
    changes = compare_scorecards(SNAPSHOT, full_run, rtol=1e-6)
    bad = []
    for c in changes:
        allowed = _allowed(c)
        if c.kind != "moved" or allowed is None:
            bad.append(str(c))
            continue
        if abs(float(c.new) - float(c.old)) > allowed[0]:
            bad.append(f"{c} beyond its allowed {allowed[0]:g} ({allowed[1]})")
    assert not bad, "\n".join(bad)
