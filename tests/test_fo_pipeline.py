"""fo-skyhook-2018 run pipeline: the parallel/concurrent pieces give the numbers of the one-by-one path."""

from __future__ import annotations

import threading
import time

import numpy as np
import pandas as pd

from railtune.controllers import PureSkyhook, SelfZeroSkyhook
from railtune.robustness.quarter_car import monte_carlo_rows, perturbed_quarter_cars, plant_monte_carlo
from railtune.studies.papers.fo_skyhook_2018 import figures as figs
from railtune.studies.papers.fo_skyhook_2018 import fractional as fo
from railtune.studies.papers.fo_skyhook_2018.config import StudyConfig
from railtune.studies.papers.fo_skyhook_2018.run import _PriorityGate
from railtune.studies.papers.tolerance import propagated_rounding


def test_rounding_spread_is_propagated_rounding():
    cfg = StudyConfig()
    sc = fo.FO_SCHEMES["tpCsky"]
    nominal, halves = fo._printed_params(sc)
    ours, spread = fo.rounding_spread(cfg, sc.family, nominal, halves, map_fn=lambda f, xs: [f(x) for x in xs])
    assert ours == fo._assess(cfg, sc.family, nominal)
    assert spread == propagated_rounding(lambda p: fo._assess(cfg, sc.family, p), nominal, halves)


def test_monte_carlo_rows_make_the_plant_monte_carlo_frame():
    cfg = StudyConfig()
    ctrls = {"a": PureSkyhook(60e3), "b": SelfZeroSkyhook(80e3, 1.6, 0.707)}
    vehicles = perturbed_quarter_cars(cfg.vehicle, 3, 0.2, 1)
    frame = plant_monte_carlo(ctrls, vehicles, cfg.gradient, cfg.irregularity)
    rows = [r for k, c in ctrls.items() for r in monte_carlo_rows(k, c, vehicles, cfg.gradient, cfg.irregularity)]
    pd.testing.assert_frame_equal(pd.DataFrame(rows), frame)


def test_figure_grid_batch_matches_point_by_point():
    cfg = StudyConfig()
    c, w = np.array([50e3, 120e3]), np.array([0.8, 2.4])
    grid = figs._self_zero_batch(cfg, c[:, None], w[None, :])
    for i, ci in enumerate(c):
        for j, wj in enumerate(w):
            m = cfg.assess(SelfZeroSkyhook(ci, wj, cfg.zeta_butterworth))
            for k in ("ride_quality_pct_g", "max_deflection_mm", "min_damping_pct"):
                assert abs(grid[k][i, j] - m[k]) <= 1e-10 * abs(m[k])


def test_priority_gate_admits_by_priority():
    order = []
    release = threading.Event()

    def fake_map(fn, items):
        order.append(items[0])
        if items[0] == "first":
            release.wait(5)
        return [fn(x) for x in items]

    gate = _PriorityGate(fake_map, slots=1)
    threads = [threading.Thread(target=gate.map, args=(str, ["first", 0]), kwargs={"priority": 5})]
    threads[0].start()
    while not order:
        time.sleep(0.001)
    for name, prio in (("late", 2), ("urgent", 0), ("later", 2)):
        t = threading.Thread(target=gate.map, args=(str, [name, 0]), kwargs={"priority": prio})
        t.start()
        threads.append(t)
        time.sleep(0.05)
    assert gate.map(str, ["single"]) == ["single"]       # one item: not gated (runs in the caller)
    release.set()
    for t in threads:
        t.join(5)
    assert order == ["first", "single", "urgent", "late", "later"]
