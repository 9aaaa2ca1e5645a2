"""A solve's EvaluationCache: one evaluation per distinct recent point, a hit exactly a re-evaluation, solves unchanged
(only fewer evaluations: SLSQP's finite differences of the constraints revisit the objective's points)."""

from __future__ import annotations

import numpy as np

from railtune.design import multistart as ms
from railtune.studies.papers.fo_skyhook_2018.config import StudyConfig
from railtune.studies.papers.fo_skyhook_2018.designs import optim_problems


def _problem():
    return optim_problems(StudyConfig())["iCsky (optim.-A)"]


def test_hit_equals_fresh_evaluation_and_counts_evaluations():
    p = _problem()
    calls = []

    def evaluate(x):
        calls.append(np.array(x))
        return p.evaluate(x)

    cache = ms.EvaluationCache(evaluate)
    a, b = np.array([1.5, 0.4]), np.array([1.6, 0.4])
    first = cache(a)
    assert cache(b) == p.evaluate(b)
    assert cache(a.copy()) is first and first == p.evaluate(a)      # not the last point, still a hit
    assert cache.count == 2 and len(calls) == 2


def test_only_recent_points_are_kept(monkeypatch):
    monkeypatch.setattr(ms.EvaluationCache, "RECENT", 2)
    n = []
    cache = ms.EvaluationCache(lambda x: n.append(1) or {"f": float(x[0])})
    for v in (1.0, 2.0, 3.0, 1.0):          # 1.0 evicted by 3.0
        cache(np.array([v]))
    assert cache.count == 4 == len(n)
    cache(np.array([3.0]))
    assert cache.count == 4


def test_unevaluable_points_are_cached_as_none():
    n = []
    cache = ms.EvaluationCache(lambda x: n.append(1) or {"f": float("nan")})
    assert cache(np.array([1.0])) is None and cache(np.array([1.0])) is None and len(n) == 1


def test_solve_identical_with_and_without_hits(monkeypatch):
    p = _problem()
    cached = p.solve(n_starts=2, seed=3)
    monkeypatch.setattr(ms.EvaluationCache, "RECENT", 0)       # every entry evicted at once: no hits
    plain = p.solve(n_starts=2, seed=3)
    for a, b in zip(cached.optima, plain.optima):
        assert np.array_equal(a.x, b.x) and a.objective == b.objective and a.nit == b.nit
        assert a.nfev < b.nfev
