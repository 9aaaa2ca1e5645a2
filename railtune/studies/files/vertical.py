"""The study-file schema of vertical vehicles (``kind = "quarter-car"``, ``"side-view"`` or a plugin's vertical
vehicle).

    [vehicle]      the vehicle's parameters (QuarterCar: m, k_s, c_s, k_d [SI]; SideView: its parameters and
                   ``parameter_set``, the named set the given values change)
    [track]        the scenario of the vehicle's evaluation: speed, A_r, gradient, accel_limit, rq_band (the side
                   view: and weighting)
    [controller]   family = NAME and the family's parameters (approx, approx_order, band for fractional ones)
    [design]       objective, [[design.constraints]], [design.variables.NAME], n_starts, method, routh_hurwitz; or
                   [[design.goals]] over [design.models] and a [design.pareto] front (a robust design)
    [sweep]        NAME = {start, stop, count[, spacing]} over the family's numbers and the vehicle's parameters
    [robustness]   plants, spread, sampling, limit_mm[, parameters = two vehicle parameters to perturb]
    [outputs]      tables, figures

Every key is checked by the declaration of the object it builds (the vehicle's, the scenario's, the family's
parameters), so a study file accepts what the Python API and the CLI accept. :func:`normalise` returns the
config the runner (:mod:`railtune.studies.files.vertical_run`) uses — plain JSON-ready data, defaults filled.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from railtune.controllers.registry import FAMILIES, families_for
from railtune.errors import ParameterError, ParameterTypeError
from railtune.metrics.registry import evaluation_of
from railtune.models.registry import vehicle_class
from railtune.params import parameters_of
from railtune.studies.files.checks import MISSING, Checker
from railtune.studies.files.common import (
    constraints,
    outputs,
    params_section,
    robust_design,
    variables,
)
from railtune.studies.files.implementation import normalise_implementation
from railtune.studies.files.side_view_comparison import SCHEMES

__all__ = ["TABLES", "FIGURES", "normalise", "MAX_GRID"]

TABLES = ("assessment", "design", "optima", "sweep", "robustness", "comparison", "implementation", "goals", "models",
          "verdicts", "front")
FIGURES = ("sweep", "robustness", "trade_off", "front")
MAX_GRID = 100_000
_SECTIONS = ("study", "vehicle", "track", "controller", "design", "sweep", "robustness", "implementation", "outputs")
#: the side view's further section (:mod:`railtune.studies.files.side_view_comparison`)
_SIDE_VIEW_SECTIONS = ("comparison",)


def normalise(data: Mapping[str, Any], ck: Checker, kind: str) -> dict[str, Any]:
    """Check the sections of a vertical study (module docstring); problems go to ``ck``."""
    cls = vehicle_class(kind)
    evaluation = evaluation_of(cls)
    side_view = evaluation.name == "side-view"
    ck.keys("", data, _SECTIONS + (_SIDE_VIEW_SECTIONS if side_view else ()), what=f"a {kind} study")
    veh_params = cls.parameters()
    vehicle = _vehicle(ck, cls, ck.table("vehicle", data, "vehicle"))
    scen_params = parameters_of(evaluation.scenario)
    track: dict[str, Any] = {p.name: p.default for p in scen_params}
    track.update(params_section(ck, "track", ck.table("track", data, "track"), scen_params))

    ct = ck.table("controller", data, "controller", required=True)
    fitting = families_for(kind)
    family = ck.choice("controller.family", ct, "family", tuple(fitting))
    fam = FAMILIES[family] if family else None
    numeric = list(fam.numeric) if fam else []
    params: dict[str, Any] = {}
    if fam is not None:
        params = params_section(ck, "controller", ct, fam.params, extra=("family",),
                                what=f"[controller] of family {family}")
    metrics = list(dict.fromkeys([*(k for k in evaluation.metric_keys if k != "stable"),
                                  *(m.key for m in evaluation.metrics)]))
    base = None
    if not ck.problems:
        base = {k: v for k, v in vehicle.items() if v is not None} | {
            k: (tuple(v) if isinstance(v, list) else v) for k, v in track.items() if v is not None}
    design = _design(data, ck, numeric, metrics, kind, family, base)
    sweep = _sweep(data, ck, numeric, [p.name for p in veh_params])
    complete = False
    if fam is not None:
        provided = set(params) | {v["name"] for v in (design or {}).get("variables", [])}
        provided |= {v["name"] for v in (sweep or {}).get("variables", [])}
        for p in fam.params:
            if p.required and p.name not in provided:
                ck.add(f"controller.{p.name}", MISSING, f"a value (required by {family}; or make it a design or "
                       "sweep variable)")
        complete = all(not p.required or p.name in params for p in fam.params)
        if complete and not ck.problems:
            _try_controller(ck, family, params)
    robustness = _robustness(data, ck, design, [p.name for p in veh_params])
    if robustness is not None and not complete and design is None:
        ck.add("robustness", data.get("robustness"), "a complete [controller] or a [design] to evaluate")
    implementation = normalise_implementation(data, ck)
    if implementation is not None and evaluation.name not in ("vertical", "side-view"):
        ck.add("implementation", data.get("implementation"), f"no [implementation] for the {kind} vehicle (its "
               "sampled-data assessment is not written yet)")
    elif implementation is not None and not complete and design is None:
        ck.add("implementation", data.get("implementation"), "a complete [controller] or a [design] to implement")
    out = {"vehicle": vehicle, "track": track,
           "controller": {"family": family, "params": params, "complete": complete},
           "design": design, "sweep": sweep, "robustness": robustness, "implementation": implementation,
           "outputs": outputs(data, ck, TABLES, FIGURES)}
    if side_view:
        out["comparison"] = _comparison(data, ck)
    return out


def _comparison(data: Mapping[str, Any], ck: Checker) -> dict | None:
    """``[comparison]`` of a side-view study (:mod:`railtune.studies.files.side_view_comparison`)."""
    if "comparison" not in data:
        return None
    c = ck.table("comparison", data, "comparison")
    ck.keys("comparison", c, ("schemes", "limit_mm", "n_starts", "approx", "trade_off_points"))
    schemes = ck.string_list("comparison.schemes", c, "schemes", SCHEMES, list(SCHEMES))
    if not schemes:
        ck.add("comparison.schemes", c.get("schemes"), "at least one of " + ", ".join(SCHEMES))
    return {"schemes": schemes,
            "limit_mm": ck.number("comparison.limit_mm", c, "limit_mm", 60.0, low=0.0, low_open=True, unit="mm"),
            "n_starts": ck.integer("comparison.n_starts", c, "n_starts", 4, 1, 1000),
            "approx": ck.choice("comparison.approx", c, "approx", ("oustaloup", "exact"), "oustaloup"),
            "trade_off_points": ck.integer("comparison.trade_off_points", c, "trade_off_points", 15, 3, 500)}


def _vehicle(ck: Checker, cls: Any, table: Mapping[str, Any]) -> dict[str, Any]:
    """Every parameter value of the ``[vehicle]`` section's vehicle: the defaults — or, for a vehicle with named
    parameter sets, the chosen ``parameter_set``'s values — with the given keys on top."""
    options = {p.name: p for p in cls.options()}
    table = {k: (str(Path(ck.base_dir) / v) if k in cls.file_parameters and isinstance(v, str) and v
                 and ck.base_dir and not Path(v).is_absolute() else v) for k, v in table.items()}
    given = params_section(ck, "vehicle", {k: v for k, v in table.items() if k not in options}, cls.parameters())
    if "parameter_set" in options:
        name = ck.param("vehicle.parameter_set", table, "parameter_set", options["parameter_set"]) \
            if "parameter_set" in table else None
        if not ck.problems:
            try:
                return cls.build(given, {} if name is None else {"parameter_set": name}).values()
            except (ParameterError, ParameterTypeError) as exc:
                ck.add(f"vehicle.{exc.name}", exc.value, str(exc.valid))
    elif options:
        ck.keys("vehicle", {k: v for k, v in table.items() if k in options}, ())
    return {p.name: p.default for p in cls.parameters()} | given


def _try_controller(ck: Checker, family: str, params: Mapping[str, Any]) -> None:
    """The family's own checks (e.g. a refined approximant the family cannot take) as problems."""
    try:
        FAMILIES[family].make({k: (tuple(v) if k == "band" else v) for k, v in params.items()})
    except (ParameterError, ParameterTypeError) as exc:
        key = exc.name.split()[0] if isinstance(exc.name, str) else "family"
        ck.add(f"controller.{key}", params.get(key, exc.value), str(exc.valid))


def _design(data: Mapping[str, Any], ck: Checker, numeric: list[str], metrics: list[str], kind: str,
            family: str | None, base: dict[str, Any] | None) -> dict | None:
    if "design" not in data:
        return None
    d = ck.table("design", data, "design")
    ck.keys("design", d, ("objective", "constraints", "variables", "n_starts", "method", "routh_hurwitz", "goals",
                          "models", "pareto"))
    goals, models, pareto = robust_design(ck, d, kind, family, base, evaluation_of(vehicle_class(kind)).name)
    if goals:
        soft = next((g.get("metric") for g in goals if g.get("kind") == "soft"), metrics[0])
        return {"objective": soft, "constraints": [], "goals": goals, "models": models,
                "pareto": pareto,
                "variables": variables(ck, "design.variables", d, numeric),
                "n_starts": ck.integer("design.n_starts", d, "n_starts", 4, 1, 1000),
                "method": ck.choice("design.method", d, "method", ("SLSQP", "trust-constr"), "SLSQP"),
                "routh_hurwitz": False}
    return {"goals": [], "models": {}, "pareto": None,
            "objective": ck.choice("design.objective", d, "objective", metrics),
            "constraints": constraints(ck, "design.constraints", d, metrics),
            "variables": variables(ck, "design.variables", d, numeric),
            "n_starts": ck.integer("design.n_starts", d, "n_starts", 4, 1, 1000),
            "method": ck.choice("design.method", d, "method", ("SLSQP", "trust-constr"), "SLSQP"),
            "routh_hurwitz": ck.boolean("design.routh_hurwitz", d, "routh_hurwitz", True)}


def _sweep(data: Mapping[str, Any], ck: Checker, numeric: list[str], vehicle_names: list[str]) -> dict | None:
    if "sweep" not in data:
        return None
    s = ck.table("sweep", data, "sweep")
    allowed = [*numeric, *vehicle_names]
    out = []
    total = 1
    for name, spec in s.items():
        p = f"sweep.{name}"
        if name not in allowed:
            ck.keys("sweep", {name: spec}, allowed, what="a sweep variable (controller or vehicle parameter)")
            continue
        if not isinstance(spec, Mapping):
            ck.add(p, spec, "a table {start = ..., stop = ..., count = ...}")
            continue
        ck.keys(p, spec, ("start", "stop", "count", "spacing"), what="a sweep variable")
        start = ck.number(f"{p}.start", spec, "start", low=0.0, low_open=True)
        stop = ck.number(f"{p}.stop", spec, "stop", low=0.0, low_open=True)
        count = ck.integer(f"{p}.count", spec, "count", minimum=1, maximum=10_000)
        spacing = ck.choice(f"{p}.spacing", spec, "spacing", ("linear", "log"), "linear")
        if isinstance(count, int):
            total *= count
        out.append({"name": name, "start": start, "stop": stop, "count": count, "spacing": spacing})
    if not out and s:
        return None
    if not s:
        ck.add("sweep", s, "at least one variable NAME = {start, stop, count}")
    if total > MAX_GRID:
        ck.add("sweep", f"{total} points", f"a grid of at most {MAX_GRID} points")
    return {"variables": out}


def _robustness(data: Mapping[str, Any], ck: Checker, design: dict | None, vehicle_names: list[str]) -> dict | None:
    if "robustness" not in data:
        return None
    r = ck.table("robustness", data, "robustness")
    ck.keys("robustness", r, ("plants", "spread", "sampling", "limit_mm", "parameters"))
    plants = ck.integer("robustness.plants", r, "plants", 100, 1, 10_000)
    sampling = ck.choice("robustness.sampling", r, "sampling", ("random", "grid"), "random")
    if sampling == "grid" and isinstance(plants, int) and math.isqrt(plants) ** 2 != plants:
        ck.add("robustness.plants", plants, "a perfect square (4, 9, 16, ..., 100) for sampling = \"grid\"")
    default_names = ([k for k in ("m", "k_s") if k in vehicle_names] if "m" in vehicle_names else
                     [k for k in ("m_c", "k_s") if k in vehicle_names] if "m_c" in vehicle_names else [])
    default_names = default_names if len(default_names) == 2 else vehicle_names[:2]
    names = ck.string_list("robustness.parameters", r, "parameters", vehicle_names, default_names)
    if len(names) != 2:
        ck.add("robustness.parameters", r.get("parameters", names), "two vehicle parameters to perturb")
    limit = 60.0
    for c in (design or {}).get("constraints", []):
        if str(c.get("metric", "")).startswith("max_deflection") and c.get("upper") is not None:
            limit = c["upper"]
    out = {"plants": plants, "spread": ck.number("robustness.spread", r, "spread", 0.2, low=0.0, high=1.0,
                                                 high_open=True),
           "sampling": sampling, "limit_mm": ck.number("robustness.limit_mm", r, "limit_mm", limit, low=0.0,
                                                       low_open=True, unit="mm")}
    if "parameters" in r:
        out["parameters"] = names
    return out
