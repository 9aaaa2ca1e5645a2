"""A task raising an unexpected error on one point (issue 19, faults on the distributed path): in a sweep, a
Monte Carlo set and a multi-start — in process, on local workers and on a real Dask ``LocalCluster`` — that
point is reported with its parameters (one :class:`~railtune.errors.PointFailedWarning`, one line in the CLI)
and left empty, and every other point is what a run without the fault gives. Bad input
(:class:`~railtune.errors.RailtuneError`) is not swallowed: it stays a clear error.

The faults are injected by ``tests/_faulty.py`` (a family and a vehicle that raise at one poisoned value).
"""

from __future__ import annotations

import math
import warnings

import _faulty
import numpy as np
import pandas as pd
import pytest
from _faulty import POISON_C_T, POISON_M, FaultyCar

from railtune.controllers.registry import make_controller
from railtune.design.quarter_car import QuarterCarProblem, Variable
from railtune.design.sweep import evaluate_grid, parse_grid
from railtune.errors import ParameterError, PointFailedWarning
from railtune.models import QuarterCar
from railtune.parallel import DaskExecutor, LocalExecutor, SerialExecutor
from railtune.robustness.quarter_car import plant_monte_carlo

distributed = pytest.importorskip("distributed")
GRID = "c_t=100000:146912:3"          # 100 000, 123 456 (poisoned), 146 912 N s/m


@pytest.fixture(autouse=True, scope="module")
def faulty_family():
    """``faulty-skyhook`` registered for this module's tests only."""
    from railtune.controllers.registry import FAMILIES

    _faulty.register()
    yield
    FAMILIES.unregister("faulty-skyhook")


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=":0") as c:
        with distributed.Client(c.scheduler_address) as client:
            # the workers import it too (they inherit this sys.path) and register the family there
            client.run(_faulty.register)
        yield c


def _engines(cluster):
    return [("serial", SerialExecutor()), ("local", LocalExecutor(2)),
            ("dask", DaskExecutor(cluster.scheduler_address))]


def _caught(fn, *args, **kwargs):
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        out = fn(*args, **kwargs)
    return out, [str(w.message) for w in seen if issubclass(w.category, PointFailedWarning)]


def test_sweep_reports_the_failing_point_and_keeps_the_others(cluster):
    axes = [parse_grid(GRID)]
    reference = evaluate_grid("skyhook", axes)               # the same controller, batched, no fault
    for name, ex in _engines(cluster):
        with ex:
            frame, warned = _caught(evaluate_grid, "faulty-skyhook", axes, chunk=3, map_fn=ex.map)
        assert len(warned) == 1 and "c_t=123456" in warned[0] and "RuntimeError: injected fault" in warned[0], name
        bad = frame["c_t"] == POISON_C_T
        assert not frame.loc[bad, "stable"].any() and frame.loc[bad, "ride_quality_pct_g"].isna().all()
        ok = ~bad
        for k in ("ride_quality_pct_g", "max_deflection_mm", "min_damping_pct"):
            np.testing.assert_allclose(frame.loc[ok, k], reference.loc[ok, k], rtol=1e-9, err_msg=f"{name} {k}")


def test_monte_carlo_reports_the_failing_plant_and_keeps_the_others(cluster):
    vehicles = [FaultyCar(m=m) for m in (27e3, POISON_M, 33e3)]
    ctrls = {"skyhook": make_controller("skyhook", {"c_t": 150e3})}
    reference = plant_monte_carlo(ctrls, [QuarterCar(m=m) for m in (27e3, 30e3, 33e3)])
    for name, ex in _engines(cluster):
        with ex:
            frame, warned = _caught(plant_monte_carlo, ctrls, vehicles, map_fn=ex.map)
        assert len(warned) == 1 and "plant 1 (m=31415" in warned[0] and "injected fault" in warned[0], name
        assert frame.loc[1, "error"] == "RuntimeError: injected fault at m=31415.0" and not frame.loc[1, "stable"]
        assert math.isnan(frame.loc[1, "ride_quality_pct_g"])
        pd.testing.assert_frame_equal(frame.drop(columns="error").drop(index=1), reference.drop(index=1),
                                      check_dtype=False)


def test_multistart_reports_the_failing_start_and_keeps_the_others(cluster):
    problem = QuarterCarProblem("faulty-skyhook", (Variable("c_t", 5e4, 3e5),), constraints=())
    alone = problem.solve(starts=np.array([[2e5]]))
    for name, ex in _engines(cluster):
        with ex:
            res, warned = _caught(problem.solve, starts=np.array([[POISON_C_T], [2e5]]), map_fn=ex.map)
        assert len(warned) == 1 and "c_t=123456" in warned[0] and "injected fault" in warned[0], name
        failed, kept = res.optima
        assert failed.message == "failed: RuntimeError: injected fault at c_t=123456.0" and not failed.feasible
        assert kept.objective == alone.best.objective and np.array_equal(res.best.x, alone.best.x)


def test_bad_input_on_a_point_is_still_an_error():
    with pytest.raises(ParameterError, match="c_t"):
        evaluate_grid("skyhook", [parse_grid("c_t=1e5:-1e5:3")])


def test_the_cli_prints_a_failed_point_as_one_warning_line(tmp_path, capsys):
    from railtune.cli.main import main

    assert main(["sweep", "quarter-car", "--controller", "faulty-skyhook", "--grid", GRID, "--workers", "1",
                 "--out", str(tmp_path / "s")]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("railtune: warning: grid point c_t=123456 of faulty-skyhook failed")
    assert (tmp_path / "s" / "sweep.csv").read_text().count("\n") == 4


def _sweep_study(family: str) -> str:
    return f"""\
[study]
name = "sweep-{family}"
kind = "quarter-car"

[controller]
family = "{family}"
c_t = 150e3

[sweep]
c_t = {{start = 100000.0, stop = 146912.0, count = 3}}

[outputs]
figures = []
"""


@pytest.mark.parametrize("workers", [None, 2])
def test_study_file_sweep_reports_the_failing_point_and_keeps_the_others(tmp_path, workers):
    """A study file's sweep goes through the one chunked sweep evaluation (as ``railtune sweep``): the poisoned
    point is one warning and an empty row, in process and on local workers; the other rows are the fault-free
    family's to the bit."""
    from railtune.studies.files import parse_study, run_study

    reference = tmp_path / "reference"
    run_study(parse_study(_sweep_study("skyhook")), reference)
    ref = pd.read_csv(reference / "sweep-skyhook" / "tables" / "sweep.csv")
    _, warned = _caught(run_study, parse_study(_sweep_study("faulty-skyhook")), tmp_path / "faulty", workers=workers)
    assert len(warned) == 1 and "c_t=123456" in warned[0] and "RuntimeError: injected fault" in warned[0]
    got = pd.read_csv(tmp_path / "faulty" / "sweep-faulty-skyhook" / "tables" / "sweep.csv")
    bad = got["c_t"] == POISON_C_T
    assert bad.sum() == 1 and not got.loc[bad, "stable"].any() and got.loc[bad, "ride_quality_pct_g"].isna().all()
    pd.testing.assert_frame_equal(got[~bad], ref[~bad], check_dtype=False)     # a NaN makes its column float
