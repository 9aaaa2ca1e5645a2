"""One executor interface for sweeps, multi-starts and Monte Carlo: local cores or a Dask cluster.

    with get_executor() as ex:                   # all local cores (processes)
        results = ex.map(fn, items)
    with get_executor("tcp://host:8786") as ex:  # a Dask distributed scheduler
        ...

``map`` returns results in the order of ``items`` whatever the engine, so results are identical locally
and on a cluster (every task is a pure function of its item; seeds travel inside the items). The address
can also come from the environment variable ``RAILTUNE_DASK``.

A study run (``railtune run --workers N | --dask ADDR``) makes its executor the *run's* executor for its
duration (:func:`using`); the multi-starts, robust designs, Pareto fronts and Monte Carlo sets inside it send
their independent solves through :func:`run_map` (``None`` outside such a run: in-process), so the study-file
runners need no executor argument of their own (a plugin's runner gets it the same way).
"""

from __future__ import annotations

import contextvars
import functools
import logging
import os
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor, ThreadPoolExecutor
from contextlib import contextmanager, suppress
from contextvars import ContextVar

from railtune.errors import EngineError, ParameterError, check_int

__all__ = ["Executor", "SerialExecutor", "LocalExecutor", "DaskExecutor", "get_executor", "DASK_ENV", "using",
           "run_map", "engine", "concurrent_jobs", "submit_in_context"]

DASK_ENV = "RAILTUNE_DASK"
#: seconds to wait for a Dask scheduler before the run is refused with a clear error
CONNECT_TIMEOUT_S = 5


class Executor(ABC):
    """Ordered ``map`` over an engine; a context manager that releases the engine."""

    name = "executor"
    _aborted = False          # set by abort()

    @abstractmethod
    def map(self, fn: Callable, items: Iterable) -> list:
        """``[fn(x) for x in items]``, in order, computed on the engine."""

    def close(self) -> None:  # noqa: B027 - engines without resources need no close
        """Release the engine (processes, cluster connection); a no-op where there is none."""

    def abort(self) -> None:
        """Stop the run on this engine: every later ``map`` raises :class:`~railtune.errors.EngineError`, and work
        queued and not started is dropped (:func:`concurrent_jobs` calls it when a study's block fails, so its other
        jobs stop at their next map instead of running on to the end)."""
        self._aborted = True

    def _check_running(self) -> None:
        if self._aborted:
            raise EngineError(f"{self.name}: the run was stopped (another part of it failed or was interrupted)")

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class SerialExecutor(Executor):
    """In-process, one item after the other (tests, tiny jobs)."""

    name = "serial"

    def map(self, fn: Callable, items: Iterable) -> list:
        self._check_running()
        return [fn(x) for x in items]


class LocalExecutor(Executor):
    """A process pool over the local cores (``workers`` default: all of them)."""

    name = "local"

    def __init__(self, workers: int | None = None) -> None:
        self.workers = check_int("workers", workers, 1) if workers is not None else (os.cpu_count() or 1)
        self._pool: ProcessPoolExecutor | None = None

    def map(self, fn: Callable, items: Iterable) -> list:
        self._check_running()
        items = list(items)
        if self.workers == 1 or len(items) <= 1:
            return [fn(x) for x in items]
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self.workers)
        chunk = max(1, len(items) // (4 * self.workers))
        return list(self._pool.map(fn, items, chunksize=chunk))

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    def abort(self) -> None:
        super().abort()
        pool = self._pool
        if pool is None:
            return
        # the tasks not started are cancelled, and the workers stopped: a running task (a robust design's start runs
        # for many seconds) would otherwise hold its map, and so the run, until it ends. Python 3.14 has
        # terminate_workers(); before it the pool's own process table (a CPython attribute since 3.2) is the way.
        terminate = getattr(pool, "terminate_workers", None)
        if callable(terminate):
            terminate()
            return
        processes = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in processes:
            with suppress(Exception):
                proc.terminate()


class DaskExecutor(Executor):
    """Tasks on a Dask distributed cluster (``address`` of its scheduler, e.g. ``tcp://host:8786``)."""

    name = "dask"

    def __init__(self, address: str) -> None:
        if not isinstance(address, str) or "://" not in address:
            raise ParameterError("dask", address, "a scheduler address such as tcp://HOST:PORT")
        from distributed import Client

        try:
            # an unreachable scheduler is reported within CONNECT_TIMEOUT_S, never a hang
            self.client = Client(address, timeout=f"{CONNECT_TIMEOUT_S}s")
        except OSError as exc:
            raise ParameterError("dask", address, f"a reachable Dask scheduler ({exc})") from None
        self.address = address
        self._in_flight: dict[int, list] = {}

    def map(self, fn: Callable, items: Iterable) -> list:
        from distributed.client import FutureCancelledError
        from distributed.comm import CommClosedError

        self._check_running()
        items = list(items)
        try:
            futures = self.client.map(fn, items, pure=False)
            self._in_flight[id(futures)] = futures
            try:
                return self.client.gather(futures)
            finally:
                self._in_flight.pop(id(futures), None)
        except (FutureCancelledError, CommClosedError, OSError) as exc:
            if self._aborted:
                self._check_running()           # cancelled by abort(): the run was stopped, the scheduler is fine
            # the scheduler died or the connection to it broke: the run stops here with one line
            self.lost = True
            reason = getattr(exc, "reason", None) or " ".join(str(exc).split()) or type(exc).__name__
            raise EngineError(f"dask={self.address}: the Dask scheduler was lost mid-run ({reason}); nothing of "
                              "this run was written, earlier results are intact — re-run when it is back") from None

    def abort(self) -> None:
        super().abort()
        for futures in list(self._in_flight.values()):      # the maps waiting on them raise at once
            with suppress(Exception):
                self.client.cancel(futures)

    def close(self) -> None:
        if not getattr(self, "lost", False):
            self.client.close()
            return
        # a lost scheduler: close without the client's reconnection attempts and their log lines
        quiet = [logging.getLogger(n) for n in ("distributed", "distributed.client", "distributed.core")]
        levels = [q.level for q in quiet]
        for q in quiet:
            q.setLevel(logging.CRITICAL + 1)
        try:
            with suppress(Exception):
                self.client.close(timeout=1)
        finally:
            for q, level in zip(quiet, levels):
                q.setLevel(level)


def get_executor(dask: str | None = None, workers: int | None = None) -> Executor:
    """A Dask executor when ``dask`` (or ``$RAILTUNE_DASK``) names a scheduler, else local processes; with
    neither argument inside :func:`engine`, the engine's settings."""
    if dask is None and workers is None:
        dask, workers = _ENGINE.get()
    address = dask or os.environ.get(DASK_ENV) or None
    if address:
        return DaskExecutor(address)
    return LocalExecutor(workers)


_RUN_EXECUTOR: ContextVar[Executor | None] = ContextVar("railtune_run_executor", default=None)
_ENGINE: ContextVar[tuple[str | None, int | None]] = ContextVar("railtune_engine", default=(None, None))


@contextmanager
def engine(dask: str | None = None, workers: int | None = None) -> Iterator[Executor]:
    """A run's engine: :func:`get_executor` (``dask``, ``workers``) made the run's executor (:func:`run_map`) and
    the settings of every ``get_executor()`` inside the block (a paper study's own executor), released at its
    end. An unreachable scheduler is refused here, before any work."""
    ex = get_executor(dask, workers)
    settings = _ENGINE.set((dask, workers))
    try:
        with ex, using(ex):
            yield ex
    finally:
        _ENGINE.reset(settings)


@contextmanager
def using(executor: Executor | None) -> Iterator[Executor | None]:
    """Make ``executor`` the run's executor (:func:`run_map`) inside the ``with`` block (``None``: in-process)."""
    token = _RUN_EXECUTOR.set(executor)
    try:
        yield executor
    finally:
        _RUN_EXECUTOR.reset(token)


def run_map() -> Callable | None:
    """The ``map`` of the run's executor (:func:`using`), ``None`` outside a run with one (callers then map
    in-process)."""
    ex = _RUN_EXECUTOR.get()
    return None if ex is None else ex.map


@contextmanager
def concurrent_jobs(executor: Executor | None, name: str, max_workers: int = 8) -> Iterator[Callable[..., Future]]:
    """A study's concurrent jobs, on threads of this process that share ``executor``: yields ``submit(fn, *args,
    **kwargs) -> Future`` (:func:`submit_in_context`). When the block fails — a job's error re-raised, Ctrl-C — the
    executor is aborted (:meth:`Executor.abort`) before the pool is left, so the other jobs stop at their next map
    (a local pool's running tasks with it): an interrupted run ends in a second rather than after every other job
    has run to its end (measured: 30 s before, on Ctrl-C during tilt-pid-2017's robust designs)."""
    with ThreadPoolExecutor(max_workers=max_workers, thread_name_prefix=name) as threads:
        try:
            yield functools.partial(submit_in_context, threads)
        except BaseException:
            if executor is not None:
                executor.abort()
            threads.shutdown(wait=False, cancel_futures=True)
            raise


def submit_in_context(threads: ThreadPoolExecutor, fn: Callable, /, *args, **kwargs) -> Future:
    """``threads.submit(fn, …)`` with ``fn`` run in a copy of the caller's context: a study's concurrent jobs then see
    the run's settings held in context variables — :func:`railtune.progress.quiet`, :func:`engine`, :func:`using` —
    which a plain pool thread does not inherit (it starts from an empty context)."""
    return threads.submit(contextvars.copy_context().run, fn, *args, **kwargs)
