"""Plant-uncertainty Monte Carlo for quarter-car designs (fo-skyhook-2018 §7, Fig. 15).

"100 perturbed plant cases based on the combination of vehicle mass uncertainty and stiffness
uncertainty (±20 % parameter variation from their nominal values)" plus the nominal plant: the
controllers designed on the nominal plant are evaluated on every perturbed plant.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from railtune.errors import ParameterError, PointFailedWarning, check_choice, check_in_range, check_int, guarded
from railtune.metrics import assess_quarter_car
from railtune.metrics.quarter_car_metrics import UNSTABLE
from railtune.metrics.registry import evaluation_of, evaluator_for
from railtune.models import QuarterCar
from railtune.models.base import Vehicle
from railtune.progress import track
from railtune.track import GradientProfile, VerticalIrregularity

__all__ = ["perturbed_vehicles", "perturbed_quarter_cars", "plant_monte_carlo", "monte_carlo_rows", "count_within"]


def perturbed_vehicles(nominal: Vehicle, names: Sequence[str] = ("m", "k_s"), n: int = 100, spread: float = 0.2,
                       seed: int = 0, sampling: str = "random") -> list[Vehicle]:
    """The nominal vehicle followed by ``n`` perturbations of the two parameters ``names`` within ±``spread``.

    ``sampling="random"``: independent uniform factors in [1 − spread, 1 + spread] from a seeded generator;
    ``"grid"``: a √n × √n grid of equally spaced factors (n must be a square).
    """
    n = check_int("n", n, 1)
    spread = check_in_range("spread", spread, 0.0, 1.0, high_open=True)
    check_choice("sampling", sampling, ("random", "grid"))
    names = tuple(names)
    valid = [p.name for p in nominal.parameters()]
    if len(names) != 2 or len(set(names)) != 2 or any(k not in valid for k in names):
        raise ParameterError("parameters", list(names), "two distinct parameters of the vehicle: " + ", ".join(valid))
    if sampling == "random":
        f = np.random.default_rng(seed).uniform(1 - spread, 1 + spread, size=(n, 2))
    else:
        side = int(round(np.sqrt(n)))
        if side * side != n:
            raise ParameterError("n", n, "a perfect square for sampling='grid'")
        g = np.linspace(1 - spread, 1 + spread, side)
        f = np.array([(a, b) for a in g for b in g])
    a_name, b_name = names
    a0, b0 = getattr(nominal, a_name), getattr(nominal, b_name)
    return [nominal] + [nominal.replace(**{a_name: a0 * a, b_name: b0 * b}) for a, b in f]


def perturbed_quarter_cars(nominal: QuarterCar, n: int = 100, spread: float = 0.2, seed: int = 0,
                           sampling: str = "random") -> list[QuarterCar]:
    """The nominal vehicle followed by ``n`` perturbations of (m, k_s) within ±``spread`` (fo-skyhook-2018 §7;
    :func:`perturbed_vehicles`). The passive damper is irrelevant (the active schemes drop it)."""
    return perturbed_vehicles(nominal, ("m", "k_s"), n, spread, seed, sampling)  # type: ignore[return-value]


def _evaluate(job: tuple) -> dict:
    """One (scheme, plant) row; a plant whose evaluation raises an unexpected error (not a
    :class:`~railtune.errors.RailtuneError`) is a row of empty metrics, ``stable`` False, with its ``error``."""
    scheme, index, vehicle, controller, gradient, irregularity, columns, scenario = job
    if scenario is not None:                 # another evaluation (the side view): its own evaluator
        m, reason = guarded(lambda: evaluator_for(vehicle, scenario).assess(controller).as_dict())
    else:
        m, reason = guarded(lambda: assess_quarter_car(vehicle, controller, gradient, irregularity).as_dict())
    if reason:
        keys = evaluation_of(vehicle).metric_keys if scenario is not None else UNSTABLE.as_dict()
        m = {**dict.fromkeys(keys), "stable": False, "error": reason}
    return {"scheme": scheme, "plant": index, **{k: getattr(vehicle, k) for k in columns}, **m}


def _reported(rows: list[dict], columns: Sequence[str]) -> list[dict]:
    """``rows``, each failed one warned about (:class:`~railtune.errors.PointFailedWarning`) with its plant."""
    for r in rows:
        if r.get("error"):
            where = ", ".join(f"{k}={r[k]:.6g}" for k in columns)
            warnings.warn(PointFailedWarning(f"plant {r['plant']} ({where}) of scheme {r['scheme']} failed "
                                             f"({r['error']}); left empty, the other plants are kept"), stacklevel=3)
    return rows


def _columns(vehicles: list, columns: Sequence[str] | None) -> tuple[str, ...]:
    """The vehicle parameters recorded per row: ``columns``, else the quarter car's (m, k_s)."""
    if columns is not None:
        return tuple(columns)
    return tuple(k for k in ("m", "k_s") if vehicles and hasattr(vehicles[0], k))


def monte_carlo_rows(name: str, controller, vehicles: list[QuarterCar], gradient: GradientProfile | None = None,
                     irregularity: VerticalIrregularity | None = None, map_fn: Callable | None = None,
                     columns: Sequence[str] | None = None, scenario: object = None) -> list[dict]:
    """One controller on every vehicle: the rows of :func:`plant_monte_carlo` for scheme ``name``.

    Schemes can so be evaluated as soon as each design exists; ``pd.DataFrame`` of the concatenated rows
    (in the schemes' order) is exactly the frame of :func:`plant_monte_carlo`.
    """
    gradient = gradient or GradientProfile()
    irregularity = irregularity or VerticalIrregularity()
    cols = _columns(vehicles, columns)
    jobs = [(name, i, v, controller, gradient, irregularity, cols, scenario) for i, v in enumerate(vehicles)]
    return _reported(list(track((map_fn or map)(_evaluate, jobs), len(jobs), f"Monte Carlo {name}", "plant")), cols)


def plant_monte_carlo(controllers: Mapping[str, object], vehicles: list[QuarterCar],
                      gradient: GradientProfile | None = None, irregularity: VerticalIrregularity | None = None,
                      map_fn: Callable | None = None, columns: Sequence[str] | None = None,
                      scenario: object = None) -> pd.DataFrame:
    """Every controller on every vehicle: one row per (scheme, plant) with the vehicle parameters ``columns``
    (default the quarter car's m, k_s), the four metrics and ``stable``. Any vertical vehicle works; a vehicle of
    another evaluation (the side view) is assessed by its evaluator on ``scenario`` (its metric keys)."""
    gradient = gradient or GradientProfile()
    irregularity = irregularity or VerticalIrregularity()
    cols = _columns(vehicles, columns)
    jobs = [(name, i, v, c, gradient, irregularity, cols, scenario) for name, c in controllers.items()
            for i, v in enumerate(vehicles)]
    rows = _reported(list(track((map_fn or map)(_evaluate, jobs), len(jobs), "Monte Carlo", "plant")), cols)
    return pd.DataFrame(rows)


def count_within(frame: pd.DataFrame, limit_mm: float = 60.0) -> dict[str, int]:
    """Per scheme, how many plants keep max deflection ≤ ``limit_mm`` (unstable plants do not)."""
    ok = frame["stable"].astype(bool) & (frame["max_deflection_mm"].astype(float) <= limit_mm)
    return {str(k): int(v) for k, v in ok.groupby(frame["scheme"]).sum().items()}
