"""One executor, local or cluster: a real Dask LocalCluster on loopback gives exactly the local results."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from railtune.design.sweep import evaluate_grid, parse_grid
from railtune.errors import ParameterError
from railtune.parallel import DaskExecutor, LocalExecutor, SerialExecutor, get_executor


def _square(x: int) -> int:
    return x * x


def test_local_executor_keeps_order():
    with LocalExecutor(workers=2) as ex:
        assert ex.map(_square, range(50)) == [i * i for i in range(50)]


def test_bad_dask_address_is_a_clear_error():
    with pytest.raises(ParameterError, match="dask"):
        get_executor("not-an-address")


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=":0") as c:     # a free port: clusters side by side
        yield c


def test_sweep_on_dask_equals_local(cluster):
    axes = [parse_grid("c_t=40e3:300e3:6"), parse_grid("w_fc=0.3:3:5"), parse_grid("zeta=0.5:1.0:3")]
    local = evaluate_grid("self-zero-skyhook", axes, chunk=20, map_fn=SerialExecutor().map)
    with DaskExecutor(cluster.scheduler_address) as ex:
        remote = evaluate_grid("self-zero-skyhook", axes, chunk=20, map_fn=ex.map)
    pd.testing.assert_frame_equal(local, remote)


def test_multistart_on_dask_equals_local(cluster):
    from railtune.design.quarter_car import QuarterCarProblem, Variable

    problem = QuarterCarProblem("self-zero-skyhook", (Variable("w_fc", 0.2, 3.0),
                                                      Variable("w_ig", 0.05, 2.0, "c_t", 190e3)), {"zeta": 0.707})
    local = problem.solve(n_starts=2, seed=3)
    with get_executor(cluster.scheduler_address) as ex:
        remote = problem.solve(n_starts=2, seed=3, map_fn=ex.map)
    assert [o.objective for o in local.optima] == [o.objective for o in remote.optima]
    np.testing.assert_array_equal(local.best.x, remote.best.x)


def test_environment_variable_selects_dask(cluster, monkeypatch):
    monkeypatch.setenv("RAILTUNE_DASK", cluster.scheduler_address)
    with get_executor() as ex:
        assert isinstance(ex, DaskExecutor)
        assert ex.map(_square, [1, 2, 3]) == [1, 4, 9]


def test_run_map_is_the_engine_map_inside_a_run_only():
    from railtune.parallel import engine, run_map

    assert run_map() is None
    with engine(workers=2) as ex:
        assert isinstance(ex, LocalExecutor) and run_map() == ex.map
        with get_executor() as inner:                 # a paper study's own executor takes the engine's settings
            assert isinstance(inner, LocalExecutor) and inner.workers == 2
    assert run_map() is None


def test_robust_study_on_workers_and_on_dask_equals_in_process(cluster, tmp_path):
    """``railtune run --workers 2`` and ``--dask ADDR`` (issue 15: robust designs and fronts on the executor):
    the multi-start, the ε-solves of the front and the verdicts give byte-identical tables."""
    from railtune.cli.main import main
    from railtune.studies.files import load_study, run_study

    study = load_study("examples/studies/skyhook-robust-front.toml")
    run_study(study, tmp_path / "serial", quick=True)
    assert main(["run", "examples/studies/skyhook-robust-front.toml", "--quick", "--workers", "2",
                 "--out", str(tmp_path / "local")]) == 0
    run_study(study, tmp_path / "dask", quick=True, dask=cluster.scheduler_address)
    tables = sorted((tmp_path / "serial" / study.name / "tables").glob("*.csv"))
    assert {t.name for t in tables} >= {"front.csv", "goals.csv", "models.csv", "verdicts.csv", "design.csv"}
    for engine_name in ("local", "dask"):
        for t in tables:
            assert (tmp_path / engine_name / study.name / "tables" / t.name).read_bytes() == t.read_bytes(), t.name


def test_run_refuses_a_bad_engine_before_any_work(tmp_path, capsys):
    from railtune.cli.main import main

    assert main(["run", "examples/studies/skyhook-robust-front.toml", "--dask", "not-an-address",
                 "--out", str(tmp_path)]) == 2
    assert "dask='not-an-address'" in capsys.readouterr().err and not any(tmp_path.iterdir())
    assert main(["run", "examples/studies/skyhook-robust-front.toml", "--workers", "0", "--out", str(tmp_path)]) == 2


def _sleep(seconds: float) -> float:
    import time

    time.sleep(seconds)
    return seconds


@pytest.mark.parametrize("make", [SerialExecutor, lambda: LocalExecutor(2)])
def test_an_aborted_executor_refuses_every_later_map(make):
    from railtune.errors import EngineError

    with make() as ex:
        assert ex.map(abs, [-1, -2]) == [1, 2]
        ex.abort()
        with pytest.raises(EngineError, match="stopped"):
            ex.map(abs, [-1, -2])


def test_a_failing_job_stops_the_others_running_tasks_at_once():
    """concurrent_jobs: when one job fails, the executor is aborted before the pool is left — the other job's
    running 30 s tasks are stopped (its map raises) instead of holding the run until they end; no worker is left."""
    import multiprocessing
    import time
    from concurrent.futures import CancelledError
    from concurrent.futures.process import BrokenProcessPool

    from railtune.parallel import concurrent_jobs

    def fails() -> None:
        time.sleep(0.5)
        raise RuntimeError("a part of the study failed")

    others = set(multiprocessing.active_children())       # e.g. a module's Dask cluster
    t0 = time.monotonic()
    with LocalExecutor(2) as ex:
        ex.map(abs, [0, 0])                  # the workers start before the threads
        with pytest.raises(RuntimeError, match="a part of the study failed"):
            with concurrent_jobs(ex, "test") as submit:
                slow = submit(ex.map, _sleep, [30.0, 30.0])
                submit(fails).result()
        with pytest.raises((BrokenProcessPool, CancelledError)):      # either way not the 30 s result
            slow.result(timeout=10)
    assert time.monotonic() - t0 < 10.0
    deadline = time.monotonic() + 5.0
    while set(multiprocessing.active_children()) - others and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not set(multiprocessing.active_children()) - others


def test_an_aborted_dask_run_stops_its_running_tasks(cluster):
    """On Dask, abort() cancels the maps in flight: a job waiting on 3 s tasks gets the run's stop at once (the
    cancelled tasks may still occupy the module's workers for their 3 s)."""
    import time
    from concurrent.futures import ThreadPoolExecutor

    from railtune.errors import EngineError

    with DaskExecutor(cluster.scheduler_address) as ex, ThreadPoolExecutor(max_workers=1) as threads:
        slow = threads.submit(ex.map, _sleep, [3.0, 3.0])
        time.sleep(0.5)
        t0 = time.monotonic()
        ex.abort()
        with pytest.raises(EngineError, match="stopped"):
            slow.result(timeout=20)
        assert time.monotonic() - t0 < 2.0
