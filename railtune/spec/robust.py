"""Model sets and robust design problems from user input: the spec layer of ``[design] goals`` and ``models``.

A model set is named values on top of a design point's (``base``: the study's vehicle, track and scenario
values), each model built through :func:`railtune.spec.assessment.point` exactly as ``railtune assess`` builds
its vehicle — so every parameter, option (the tilt plant case) and scenario value (speed) can vary:

    models = {
        "plant": ["P0", "P1", "P2", "P3", "P4"],      # lists: every combination (a grid)
        "speed": [45, 58, 65],
        "factors": {"m": [0.8, 1.2]},                 # relative to the base value, combined with the lists
        "cases": {"laden": {"m": 40e3}},              # named models, one each
        "sample": {"n": 20, "seed": 1,                # seeded Monte Carlo: value = base × (1 + spread × u)
                   "spread": {"m": 0.2, "k_s": 0.2}, "distribution": "uniform"},   # u ~ U(−1, 1) or N(0, 1)
    }

The grid (lists and factors) comes first (its first combination is the nominal when every list starts with the
base value), then the cases, then the draws; with none of these the set is the base point alone. Model names are
``plant=P1 speed=45``, the case names, ``draw1``… Values are checked by what they build, so a bad value names
``models.NAME`` and its valid range.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from railtune.design.goals import Goal, check_goals
from railtune.design.quarter_car import Variable
from railtune.design.robust import Model, RobustProblem
from railtune.errors import ParameterError, ParameterTypeError, check_choice, check_int, check_real
from railtune.metrics.registry import evaluation_of
from railtune.spec.assessment import point

__all__ = ["model_set", "robust_problem", "MODEL_KEYS", "DISTRIBUTIONS"]

MODEL_KEYS = ("factors", "cases", "sample")
DISTRIBUTIONS = ("uniform", "normal")


def _label(values: Mapping[str, Any]) -> str:
    def show(v: Any) -> str:
        return f"{v:g}" if isinstance(v, float) else str(v)

    return " ".join(f"{k}={show(v)}" for k, v in values.items())


def _base_value(name: str, vehicle: Any, scenario: Any, path: str) -> float:
    for owner in (vehicle, scenario):
        v = getattr(owner, name, None)
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return float(v)
    raise ParameterError(path, name, "a numeric vehicle or scenario parameter (a factor multiplies its base value)")


def _grid(spec: Mapping[str, Any], vehicle: Any, scenario: Any, path: str) -> list[tuple[str, dict[str, Any]]]:
    """The combinations of the lists and factors: (name, values); a factor shows as ``m=x0.8``."""
    axes: list[tuple[str, list[Any], list[Any]]] = []        # (name, values, as shown in the model name)
    for k, v in spec.items():
        if k in MODEL_KEYS:
            continue
        if isinstance(v, (str, bytes)) or not isinstance(v, Sequence) or not v:
            raise ParameterError(f"{path}.{k}", v, "a non-empty list of values (one model per value)")
        axes.append((k, list(v), list(v)))
    factors = spec.get("factors", {})
    if not isinstance(factors, Mapping):
        raise ParameterTypeError(f"{path}.factors", factors, "a table NAME = [factors]")
    for k, v in factors.items():
        if isinstance(v, (str, bytes)) or not isinstance(v, Sequence) or not v:
            raise ParameterError(f"{path}.factors.{k}", v, "a non-empty list of positive factors")
        base = _base_value(k, vehicle, scenario, f"{path}.factors.{k}")
        fs = [check_real(f"{path}.factors.{k}", f) for f in v]
        for f in fs:
            if f <= 0:
                raise ParameterError(f"{path}.factors.{k}", f, "factors > 0")
        axes.append((k, [base * f for f in fs], [f"x{f:g}" for f in fs]))
    if not axes:
        return []
    out = []
    for idx in itertools.product(*(range(len(a[1])) for a in axes)):
        values = {a[0]: a[1][i] for a, i in zip(axes, idx)}
        out.append((_label({a[0]: a[2][i] for a, i in zip(axes, idx)}), values))
    return out


def _sample(spec: Any, vehicle: Any, scenario: Any, path: str) -> list[tuple[str, dict[str, Any]]]:
    if not isinstance(spec, Mapping):
        raise ParameterTypeError(path, spec, "a table with n, seed, spread = {NAME = relative spread}")
    bad = [k for k in spec if k not in ("n", "seed", "spread", "distribution")]
    if bad:
        raise ParameterError(f"{path}.{bad[0]}", spec[bad[0]], "a sample key: n, seed, spread, distribution")
    n = check_int(f"{path}.n", spec.get("n", 0), 1)
    if "seed" not in spec:
        raise ParameterError(f"{path}.seed", None, "an explicit integer seed (draws are reproducible)")
    seed = check_int(f"{path}.seed", spec["seed"], 0)
    dist = check_choice(f"{path}.distribution", spec.get("distribution", "uniform"), DISTRIBUTIONS)
    spread = spec.get("spread")
    if not isinstance(spread, Mapping) or not spread:
        raise ParameterError(f"{path}.spread", spread, "a table NAME = relative spread (0.2: ±20 %)")
    names = list(spread)
    rel = np.array([check_real(f"{path}.spread.{k}", spread[k]) for k in names])
    for k, r in zip(names, rel):
        if not 0.0 < r < 1.0:
            raise ParameterError(f"{path}.spread.{k}", float(r), "a relative spread in (0, 1)")
    base = np.array([_base_value(k, vehicle, scenario, f"{path}.spread.{k}") for k in names])
    rng = np.random.default_rng(seed)
    u = rng.uniform(-1.0, 1.0, (n, len(names))) if dist == "uniform" else rng.standard_normal((n, len(names)))
    width = len(str(n))
    return [(f"draw{i + 1:0{width}d}", {k: float(v) for k, v in zip(names, base * (1.0 + rel * u[i]))})
            for i in range(n)]


def model_set(kind: str, family: str, base: Mapping[str, Any] | None = None, models: Mapping[str, Any] | None = None,
              path: str = "models") -> tuple[Model, ...]:
    """The models of ``models`` (module docstring) around the design point ``base`` (flat named values of
    ``kind``'s vehicle and scenario; controller values are not model values)."""
    base = dict(base or {})
    _, table, parts, vehicle, scenario = point(kind, family, base)
    if parts["controller"]:
        name = next(iter(parts["controller"]))
        raise ParameterError(name, parts["controller"][name], "a vehicle or scenario value (the design sets the "
                             "controller)")
    if models is None or not models:
        return (Model("nominal", {}, vehicle, scenario),)
    if not isinstance(models, Mapping):
        raise ParameterTypeError(path, models, "a table of model values (lists, factors, cases, sample)")
    entries = _grid(models, vehicle, scenario, path)
    cases = models.get("cases", {})
    if not isinstance(cases, Mapping):
        raise ParameterTypeError(f"{path}.cases", cases, "a table NAME = {values}")
    for name, values in cases.items():
        if not isinstance(values, Mapping):
            raise ParameterTypeError(f"{path}.cases.{name}", values, "a table of vehicle or scenario values")
        entries.append((str(name), dict(values)))
    if "sample" in models:
        entries += _sample(models["sample"], vehicle, scenario, f"{path}.sample")
    out = []
    owners = table.owners()
    for name, values in entries:
        for k in values:
            if k in owners and owners[k][0] in ("controller", "implementation"):
                raise ParameterError(f"{path}.{k}", values[k], "a vehicle or scenario value (not a controller's)")
        try:
            _, _, _, veh, scen = point(kind, family, {**base, **values})
        except (ParameterError, ParameterTypeError) as exc:
            key = exc.name.split()[0] if isinstance(exc.name, str) else ""
            label = key if key and key != "--set" else str(exc.value)
            raise ParameterError(f"{path}.{label}", exc.value, str(exc.valid)) from None
        out.append(Model(name, values, veh, scen))
    if len({m.name for m in out}) != len(out):
        raise ParameterError(path, [m.name for m in out], "distinct model names")
    return tuple(out)


def robust_problem(kind: str, family: str, variables: Sequence[Variable | Mapping[str, Any]],
                   goals: Sequence[Goal | Mapping[str, Any]], models: Mapping[str, Any] | None = None,
                   base: Mapping[str, Any] | None = None, fixed: Mapping[str, Any] | None = None,
                   log_scale: bool = True, x0: Sequence[float] | None = None, name: str = "robust design",
                   path: str = "design") -> RobustProblem:
    """A :class:`~railtune.design.robust.RobustProblem` of ``family`` on ``kind`` vehicles: ``variables``
    (``Variable`` or ``{name, low, high, scale}``), ``goals`` (:func:`railtune.design.goals.check_goals`) over
    :func:`model_set` ``(models, base)``; the controller is built on the base point's vehicle."""
    fam, _, _, vehicle, _ = point(kind, family, dict(base or {}))
    evaluation = evaluation_of(vehicle).name
    checked = check_goals(goals, evaluation, f"{path}.goals")
    ms = model_set(kind, family, base, models, f"{path}.models")
    vs = tuple(v if isinstance(v, Variable) else Variable(v["name"], v["low"], v["high"], scale=v.get("scale", 1.0))
               for v in variables)
    return RobustProblem(fam, vs, checked, ms, dict(fixed or {}), vehicle, log_scale,
                         None if x0 is None else tuple(x0), name)
