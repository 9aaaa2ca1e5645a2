"""Grid sweeps of quarter-car design points: the batched kernels where a family has one, else point by point.

``evaluate_grid`` evaluates the full tensor grid of the given parameter ranges and returns one row per
point: the grid parameters, then the metric keys of ``railtune assess --json`` (NaN where unstable or not
applicable) and ``stable``. Work is split in chunks mapped over an executor (:mod:`railtune.parallel`),
so the same sweep runs on local cores or on a Dask cluster with identical results.
``evaluate_grid_columns`` returns the same table as NumPy columns (no pandas import: the CLI's start-up
time is part of its cost), and :func:`columns_to_csv` writes it as ``DataFrame.to_csv`` would.
``evaluate_points_columns`` is the chunked evaluation under both, for any set of points: a study file's sweep
(linear or log axes) goes through it too.
"""

from __future__ import annotations

import itertools
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from railtune.controllers.registry import FAMILIES, families_for, make_controller
from railtune.errors import ParameterError, ParameterTypeError, PointFailedWarning, check_int, check_real, guarded
from railtune.metrics import METRIC_KEYS
from railtune.metrics.quarter_car_evaluator import VEHICLE_PARAMETERS, VerticalEvaluator
from railtune.metrics.registry import evaluation_of, evaluator_for
from railtune.models import QuarterCar
from railtune.models.registry import VEHICLES
from railtune.track import GradientProfile, VerticalIrregularity

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["GridAxis", "parse_grid", "evaluate_grid", "evaluate_grid_columns", "evaluate_points_columns",
           "columns_to_csv", "VEHICLE_PARAMETERS", "grid_memory_bytes", "check_grid_memory", "check_sweep_memory"]



@dataclass(frozen=True)
class GridAxis:
    """NAME = START:STOP:COUNT (linear, inclusive)."""

    name: str
    start: float
    stop: float
    count: int

    def __post_init__(self) -> None:
        check_real(f"{self.name}.start", self.start)
        check_real(f"{self.name}.stop", self.stop)
        check_int(f"{self.name}.count", self.count, 1)
        if self.count > 1 and self.stop <= self.start:
            raise ParameterError(f"--grid {self.name}", f"{self.start:g}:{self.stop:g}:{self.count}",
                                 "START < STOP (a non-empty, increasing range)")

    @property
    def values(self) -> np.ndarray:
        return np.linspace(self.start, self.stop, self.count)


def parse_grid(text: str) -> GridAxis:
    """``"w_fc=0.5:3:25"`` → GridAxis."""
    name, sep, spec = text.partition("=")
    parts = spec.split(":")
    if not sep or not name.strip() or len(parts) != 3:
        raise ParameterError("--grid", text, "NAME=START:STOP:COUNT")
    try:
        start, stop = float(parts[0]), float(parts[1])
        count = int(parts[2])
    except ValueError:
        raise ParameterError("--grid", text, "NAME=START:STOP:COUNT with numbers (COUNT an integer >= 1)") from None
    return GridAxis(name.strip(), start, stop, count)


#: Key of a chunk's result listing its points that raised: (index in the chunk, ``Type: message``).
FAILED = "_failed"


def _assess_chunk(job: tuple) -> dict[str, np.ndarray]:
    family, fixed, cols, vehicle, gradient, irregularity, only, scenario = job
    if scenario is not None:                 # another evaluation (the side view): its own evaluator
        return evaluator_for(vehicle, scenario).assess_points(family, cols, fixed, only=only)
    ev = VerticalEvaluator(vehicle, gradient, irregularity)
    return ev.assess_points(family, cols, fixed, only=only)


def _chunk_eval(job: tuple) -> dict[str, np.ndarray]:
    """Evaluate one chunk of points (picklable, for process pools and Dask): the quarter-car evaluator's
    batched dispatch (:meth:`railtune.metrics.quarter_car_evaluator.QuarterCarEvaluator.assess_points`). An
    unexpected error (not a :class:`~railtune.errors.RailtuneError`: bad input stays an error) costs only its
    own point: the chunk is then evaluated point by point, a point that raises is left empty (NaN, unstable)
    and listed under :data:`FAILED`."""
    whole, reason = guarded(_assess_chunk, job)
    if not reason:
        return whole
    cols, scenario, vehicle = job[2], job[7], job[3]
    keys = _metric_keys(vehicle, scenario)
    n = len(next(iter(cols.values())))
    out: dict = {k: np.zeros(n, bool) if k == "stable" else np.full(n, np.nan) for k in keys}
    failed = []
    for i in range(n):
        one, reason = guarded(_assess_chunk, (*job[:2], {k: np.asarray(v)[i:i + 1] for k, v in cols.items()},
                                              *job[3:]))
        if reason:
            failed.append((i, reason))
            continue
        for k in keys:
            out[k][i] = np.asarray(one[k]).ravel()[0]
    out[FAILED] = failed
    return out


#: bytes per grid point while a sweep runs: the product's tuple (~56 + 32 per axis), the points array (8 per
#: axis) and each metric column twice (the chunks' parts and the final column)
_TUPLE_BYTES, _AXIS_BYTES, _METRIC_BYTES = 56, 40, 16
#: a sweep may use at most this fraction of the memory available when it starts
GRID_MEMORY_FRACTION = 0.5


def grid_memory_bytes(axes: list[GridAxis], n_metrics: int) -> tuple[int, int]:
    """(points, estimated peak bytes) of the tensor grid of ``axes`` with ``n_metrics`` result columns."""
    n = 1
    for a in axes:
        n *= int(a.count)
    return n, _sweep_bytes(n, len(axes), n_metrics)


def _sweep_bytes(n_points: int, n_axes: int, n_metrics: int) -> int:
    return n_points * (_TUPLE_BYTES + _AXIS_BYTES * n_axes + _METRIC_BYTES * n_metrics)


def check_grid_memory(axes: list[GridAxis], n_metrics: int, available: int | None = None) -> None:
    """Refuse, before any work, a grid whose estimated memory exceeds ``GRID_MEMORY_FRACTION`` of the memory
    available now (``available`` bytes, default: psutil's reading), naming its size and the estimate."""
    n, _ = grid_memory_bytes(axes, n_metrics)
    check_sweep_memory(n, len(axes), n_metrics, "--grid", available)


def check_sweep_memory(n_points: int, n_axes: int, n_metrics: int, parameter: str,
                       available: int | None = None) -> None:
    """:func:`check_grid_memory` for a sweep of ``n_points`` over ``n_axes`` axes (the error names ``parameter``:
    the CLI's ``--grid``, a study file's ``sweep``)."""
    need = _sweep_bytes(n_points, n_axes, n_metrics)
    if available is None:
        import psutil

        available = int(psutil.virtual_memory().available)
    limit = GRID_MEMORY_FRACTION * available
    if need > limit:
        raise ParameterError(parameter, f"{n_points:,} points (~{need / 1e9:.3g} GB)",
                             f"a grid within {GRID_MEMORY_FRACTION:.0%} of the {available / 1e9:.3g} GB available "
                             f"(at most ~{int(limit // max(need // max(n_points, 1), 1)):,} points here)",
                             "split the sweep or use fewer points per axis")


def evaluate_grid(family: str, axes: list[GridAxis], fixed: Mapping[str, object] | None = None,
                  vehicle: QuarterCar | None = None, gradient: GradientProfile | None = None,
                  irregularity: VerticalIrregularity | None = None, map_fn: Callable | None = None,
                  chunk: int = 2000, progress: Callable[[int, int], None] | None = None,
                  only: frozenset[str] | None = None) -> pd.DataFrame:
    """Metrics at every point of the tensor grid of ``axes`` (first axis varies slowest), as a DataFrame.

    ``only`` limits point-by-point evaluations (exact fractional families) to the named metrics (others
    NaN); the batched kernels always compute all four. Work is split into chunks of at most ``chunk``
    points, and into at least eight chunks when there are enough points, so executors can spread it.
    """
    import pandas as pd

    return pd.DataFrame(evaluate_grid_columns(family, axes, fixed, vehicle, gradient, irregularity, map_fn,
                                              chunk, progress, only))


def evaluate_grid_columns(family: str, axes: list[GridAxis], fixed: Mapping[str, object] | None = None,
                          vehicle: QuarterCar | None = None, gradient: GradientProfile | None = None,
                          irregularity: VerticalIrregularity | None = None, map_fn: Callable | None = None,
                          chunk: int = 2000, progress: Callable[[int, int], None] | None = None,
                          only: frozenset[str] | None = None, scenario: object = None) -> dict[str, np.ndarray]:
    """:func:`evaluate_grid` as ordered columns: the grid parameters, then ``METRIC_KEYS`` (float arrays,
    NaN where unstable or not applicable; ``stable`` bool). ``vehicle``: the quarter car (default) or any
    vertical vehicle; the grid may vary its parameters and the family's numeric ones. A vehicle of another
    evaluation (the side view) is given with its ``scenario`` (then ``gradient``/``irregularity`` are unused)
    and its evaluation's metric keys are the columns."""
    vehicle = vehicle or QuarterCar()
    fits = families_for(vehicle.kind) if vehicle.kind in VEHICLES else []
    if family not in fits and not (family in FAMILIES and FAMILIES[family].fits_vehicle(vehicle)):
        raise ParameterError("--controller", family, "one of " + ", ".join(fits))
    fam = FAMILIES[family]
    vehicle_names = [p.name for p in vehicle.parameters()]
    names = [a.name for a in axes]
    if len(set(names)) != len(names):
        raise ParameterError("--grid", names, "each parameter at most once")
    for a in axes:
        if a.name not in fam.numeric and a.name not in vehicle_names:
            raise ParameterError("--grid", a.name, f"a numeric parameter of {vehicle.kind}/{family}: "
                                 + ", ".join([*vehicle_names, *fam.numeric]))
    fixed = dict(fixed or {})
    # validate the fixed part once through the single-point builder (clear errors before any work)
    probe = {**fixed, **{a.name: float(a.values[0]) for a in axes if a.name not in vehicle_names}}
    make_controller(family, probe, vehicle=vehicle)
    vehicle.replace(**{a.name: float(a.values[0]) for a in axes if a.name in vehicle_names})
    check_grid_memory(axes, len(_metric_keys(vehicle, scenario)))
    points = np.array(list(itertools.product(*(a.values for a in axes))), float).reshape(-1, len(axes))
    return evaluate_points_columns(family, names, points, fixed, vehicle, gradient, irregularity, map_fn, chunk,
                                   progress, only, scenario)


def _metric_keys(vehicle: object, scenario: object) -> tuple[str, ...]:
    """The columns of a sweep: the vertical evaluation's ``METRIC_KEYS``, or with a ``scenario`` the vehicle's own
    evaluation's keys."""
    return tuple(evaluation_of(vehicle).metric_keys) if scenario is not None else tuple(METRIC_KEYS)


def evaluate_points_columns(family: str, names: list[str], points: np.ndarray, fixed: Mapping[str, object],
                            vehicle: object, gradient: GradientProfile | None = None,
                            irregularity: VerticalIrregularity | None = None, map_fn: Callable | None = None,
                            chunk: int = 2000, progress: Callable[[int, int], None] | None = None,
                            only: frozenset[str] | None = None, scenario: object = None) -> dict[str, np.ndarray]:
    """The metrics at given points (rows of ``points``, columns ``names``), as :func:`evaluate_grid_columns`
    returns them: the one chunked evaluation of every sweep (the CLI's grid, a study file's sweep). Chunks of at
    most ``chunk`` points, at least eight when there are enough, mapped with ``map_fn``: the memory of a batched
    kernel stays bounded whatever the sweep's size, an executor spreads the chunks, and a point that raises
    unexpectedly costs only itself (a :class:`~railtune.errors.PointFailedWarning`). With a ``scenario`` the
    vehicle's own evaluation assesses the points (``gradient``/``irregularity`` unused) and its metric keys are
    the columns."""
    keys = _metric_keys(vehicle, scenario)
    gradient = gradient or GradientProfile()
    irregularity = irregularity or VerticalIrregularity()
    points = np.asarray(points, float).reshape(-1, len(names))
    jobs = []
    chunk = max(1, min(chunk, max(25, -(-len(points) // 8))))
    for s in range(0, len(points), chunk):
        block = points[s:s + chunk]
        jobs.append((family, dict(fixed), {n: block[:, j] for j, n in enumerate(names)}, vehicle, gradient,
                     irregularity, only, scenario))
    results = (map_fn or map)(_chunk_eval, jobs)
    parts: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    done = 0
    for job, res in zip(jobs, results):
        for i, reason in res.get(FAILED, ()):
            where = ", ".join(f"{n}={float(v[i]):.6g}" for n, v in job[2].items())
            warnings.warn(PointFailedWarning(f"grid point {where} of {family} failed ({reason}); its metrics "
                                             "are left empty, the other points are kept"), stacklevel=2)
        for k in keys:
            parts[k].append(np.asarray(res[k]).ravel())
        done += len(next(iter(job[2].values())))
        if progress:
            progress(done, len(points))
    out: dict[str, np.ndarray] = {n: points[:, j].copy() for j, n in enumerate(names)}
    for k in keys:
        col = np.concatenate(parts[k]) if parts[k] else np.zeros(0)
        out[k] = col.astype(bool) if k == "stable" else col.astype(float)
    return out


def _format_column(col: np.ndarray, float_format: str) -> list[str]:
    if col.dtype == bool:
        return ["True" if v else "False" for v in col.tolist()]
    if col.dtype.kind in "iu":
        return [str(v) for v in col.tolist()]
    return [("" if v != v else float_format % v) for v in col.tolist()]     # v != v: NaN → empty field


def columns_to_csv(columns: Mapping[str, np.ndarray], float_format: str = "%.10g") -> str:
    """CSV text of equal-length float, integer or bool columns (header row, ``\n`` line ends, NaN → empty,
    bools True/False): the text ``pandas.DataFrame(columns).to_csv(index=False, float_format=...,
    na_rep="")`` gives for such columns."""
    names = list(columns)
    for n in names:
        if any(c in n for c in ',"\n'):
            raise ParameterError("column", n, "a name without commas, quotes or line breaks")
    arrays = [np.asarray(columns[n]).ravel() for n in names]
    sizes = {a.size for a in arrays}
    if len(sizes) > 1:
        raise ParameterError("columns", {n: a.size for n, a in zip(names, arrays)}, "columns of equal length")
    for n, a in zip(names, arrays):
        if a.dtype != bool and a.dtype.kind not in "iuf":
            raise ParameterTypeError(n, a.dtype, "a float, integer or bool column")
    cols = [_format_column(a, float_format) for a in arrays]
    if len(cols) == 1:
        cols[0] = [v if v else '""' for v in cols[0]]        # a lone empty field is quoted (no blank line)
    lines = [",".join(names)]
    lines.extend(",".join(row) for row in zip(*cols))
    return "\n".join(lines) + "\n"
