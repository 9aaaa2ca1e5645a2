"""Faults on the distributed path (issue 19), on a real Dask ``LocalCluster`` on loopback:

* a worker process killed (SIGKILL) while a sweep, a multi-start or a Monte Carlo runs → the run completes
  and its results are identical to a local run (Dask reschedules the lost tasks; every task is a pure
  function of its item, so where it runs does not matter);
* an unreachable scheduler → a clear one-line error naming ``dask`` within 10 s, no hang.
"""

from __future__ import annotations

import os
import signal
import time

import numpy as np
import pandas as pd
import pytest

from railtune.design.quarter_car import QuarterCarProblem, Variable
from railtune.design.sweep import evaluate_grid, parse_grid
from railtune.errors import ParameterError
from railtune.parallel import DaskExecutor, SerialExecutor, get_executor

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=":0") as c:     # a free port: clusters side by side
        yield c


class KillingMap:
    """``map`` on the cluster that SIGKILLs one worker process once the first ``after`` tasks are done (the
    others still queued or running), then gathers: what a crashed node does to a running study."""

    def __init__(self, ex: DaskExecutor, after: int = 1) -> None:
        self.ex, self.after, self.killed = ex, after, []

    def __call__(self, fn, items):
        items = list(items)
        futures = self.ex.client.map(fn, items, pure=False)
        distributed.wait(futures[: self.after])
        pending = [f for f in futures if not f.done()]
        pids = self.ex.client.run(os.getpid)                    # worker address → its process id
        processing = self.ex.client.processing()                # worker address → keys it is running
        victim = max(pids, key=lambda w: (len(processing.get(w, ())), w))
        pid = pids[victim]
        os.kill(pid, signal.SIGKILL)
        self.killed.append((pid, len(pending)))
        return self.ex.client.gather(futures)


def test_sweep_survives_a_killed_worker(cluster):
    axes = [parse_grid("c_t=40e3:300e3:8"), parse_grid("w_fc=0.3:3:6"), parse_grid("zeta=0.5:1.0:3")]
    local = evaluate_grid("self-zero-skyhook", axes, chunk=1, map_fn=SerialExecutor().map)
    with DaskExecutor(cluster.scheduler_address) as ex:
        kill = KillingMap(ex, after=1)
        # one point per task (144 tasks): with 4-point tasks a loaded machine sometimes finished all 36 before the
        # kill, leaving nothing for the dead worker to lose
        remote = evaluate_grid("self-zero-skyhook", axes, chunk=1, map_fn=kill)
    assert kill.killed and kill.killed[0][1] > 0            # a worker died with tasks still to do
    pd.testing.assert_frame_equal(local, remote)


def test_multistart_survives_a_killed_worker(cluster):
    problem = QuarterCarProblem("self-zero-skyhook", (Variable("w_fc", 0.2, 3.0),
                                                      Variable("w_ig", 0.05, 2.0, "c_t", 190e3)), {"zeta": 0.707})
    local = problem.solve(n_starts=4, seed=3)
    with DaskExecutor(cluster.scheduler_address) as ex:
        kill = KillingMap(ex, after=1)
        remote = problem.solve(n_starts=4, seed=3, map_fn=kill)
    assert kill.killed
    assert [o.objective for o in local.optima] == [o.objective for o in remote.optima]
    np.testing.assert_array_equal(local.best.x, remote.best.x)


def test_monte_carlo_survives_a_killed_worker(cluster):
    from railtune.controllers.registry import make_controller
    from railtune.models.quarter_car import QuarterCar
    from railtune.robustness.quarter_car import perturbed_vehicles, plant_monte_carlo

    vehicles = perturbed_vehicles(QuarterCar(), ("m", "k_s"), 24, 0.2, seed=5)
    ctrls = {"skyhook": make_controller("skyhook", {"c_t": 190e3})}
    local = plant_monte_carlo(ctrls, vehicles, map_fn=SerialExecutor().map, columns=("m", "k_s"))
    with DaskExecutor(cluster.scheduler_address) as ex:
        kill = KillingMap(ex, after=1)
        remote = plant_monte_carlo(ctrls, vehicles, map_fn=kill, columns=("m", "k_s"))
    assert kill.killed
    pd.testing.assert_frame_equal(local, remote)


def test_unreachable_scheduler_is_a_clear_error_within_10_s():
    start = time.monotonic()
    with pytest.raises(ParameterError) as err:
        get_executor("tcp://127.0.0.1:9")            # the discard port: nothing listens there
    assert time.monotonic() - start < 10.0
    msg = str(err.value)
    assert msg.startswith("dask=") and "reachable Dask scheduler" in msg and "\n" not in msg


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _kill_at(item: tuple[int, int]) -> int:
    """A task that, at its item ``k == 3``, SIGKILLs the scheduler process ``pid`` (a crashed head node)."""
    k, pid = item
    if k == 3:
        os.kill(pid, signal.SIGKILL)
    time.sleep(0.2)
    return k


def test_scheduler_dying_mid_run_is_a_clear_error_within_10_s():
    """A scheduler in its own process (``dask scheduler``, one ``dask worker``), SIGKILLed while a map runs: the map
    ends with one line naming the scheduler within 10 s — no hang, no traceback."""
    import subprocess
    import sys
    from pathlib import Path

    from railtune.errors import EngineError

    dask_cli = str(Path(sys.executable).with_name("dask"))
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    here = str(Path(__file__).parent)      # scheduler and worker unpickle this module's task function
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (here, os.environ.get("PYTHONPATH")) if p)}
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "env": env}
    scheduler = subprocess.Popen([dask_cli, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                  "--no-dashboard"], **quiet)
    worker = None
    try:
        deadline = time.monotonic() + 60
        while True:                                     # the scheduler is up when a client connects
            try:
                ex = DaskExecutor(address)
                break
            except ParameterError:
                assert time.monotonic() < deadline, "the scheduler did not start"
        worker = subprocess.Popen([dask_cli, "worker", address, "--nworkers", "1", "--nthreads", "1",
                                   "--no-dashboard"], **quiet)
        ex.client.wait_for_workers(1, timeout=60)
        start = time.monotonic()
        with pytest.raises(EngineError) as err:
            ex.map(_kill_at, [(k, scheduler.pid) for k in range(40)])
        assert time.monotonic() - start < 10.0
        msg = str(err.value)
        assert msg.startswith(f"dask={address}: the Dask scheduler was lost mid-run") and "\n" not in msg
        assert "earlier results are intact" in msg
        ex.close()
    finally:
        for p in (worker, scheduler):
            if p is not None:
                p.kill()
                p.wait(timeout=30)
