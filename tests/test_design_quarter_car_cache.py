"""QuarterCarProblem.evaluate is memoised per process: a hit is exactly a re-evaluation, solves are unchanged."""

from __future__ import annotations

import numpy as np

from railtune.design import quarter_car as dq
from railtune.studies.papers.fo_skyhook_2018.config import StudyConfig
from railtune.studies.papers.fo_skyhook_2018.designs import optim_problems


def _problem():
    return optim_problems(StudyConfig())["iCsky (optim.-A)"]


def test_hit_equals_fresh_evaluation_and_is_a_copy():
    p = _problem()
    x = np.array([1.5, 0.4])
    first = p.evaluate(x)
    first["ride_quality_pct_g"] = -1.0            # the caller's copy: the cache keeps its own
    again = p.evaluate(x.copy())
    fresh = p._evaluate(x)
    assert again == fresh and again["ride_quality_pct_g"] > 0


def test_problems_with_other_fields_do_not_share_entries():
    p = _problem()
    q = dq.QuarterCarProblem(p.family, p.variables, {"zeta": 0.8}, constraints=p.constraints, vehicle=p.vehicle)
    x = np.array([1.5, 0.4])
    assert p.evaluate(x) != q.evaluate(x)
    assert q.evaluate(x) == q._evaluate(x)


def test_solve_identical_with_and_without_the_cache(monkeypatch):
    p = _problem()
    cached = p.solve(n_starts=2, seed=3)
    monkeypatch.setattr(dq, "_EVALUATIONS_MAX", 0)      # every entry evicted at once: no hits
    dq._EVALUATIONS.clear()
    plain = dq.QuarterCarProblem(**{f: getattr(p, f) for f in p.__dataclass_fields__}).solve(n_starts=2, seed=3)
    for a, b in zip(cached.optima, plain.optima):
        assert np.array_equal(a.x, b.x) and a.objective == b.objective and (a.nit, a.nfev) == (b.nit, b.nfev)
