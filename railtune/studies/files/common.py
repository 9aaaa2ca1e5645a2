"""What the study kinds share: the quick limits, the CSV writer, and the schema of the sections every kind has
([design] constraints, variables, goals and models, [outputs]) and of the sections made of declared parameters.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from railtune.design.goals import check_goals
from railtune.errors import ParameterError, ParameterTypeError
from railtune.metrics.registry import evaluation_of
from railtune.params import Param
from railtune.spec.assessment import point
from railtune.spec.robust import model_set
from railtune.studies.files.checks import MISSING, Checker

__all__ = ["QUICK_LIMITS", "write_frame", "params_section", "constraints", "variables", "outputs", "describe",
           "goals_and_models", "pareto_spec", "robust_design"]

#: Caps applied by ``quick=True`` (tests, smoke runs): starts, robustness plants, points per sweep axis.
QUICK_LIMITS = {"n_starts": 1, "plants": 9, "sweep_count": 3}


def write_frame(frame: pd.DataFrame, path: Path) -> Path:
    """A DataFrame as CSV with fixed formatting (10 significant digits, ``\\n`` line ends): byte-stable."""
    text = frame.to_csv(index=False, float_format="%.10g", lineterminator="\n")
    path.write_text(text, encoding="utf-8")
    return path


def params_section(ck: Checker, path: str, table: Mapping[str, Any], params: Iterable[Param],
                   extra: Sequence[str] = (), what: str | None = None) -> dict[str, Any]:
    """The keys of a section made of declared parameters: unknown keys, types and ranges checked (each by its
    declaration), aliases mapped to their canonical names; absent keys are left out (their defaults apply
    when the object is built). ``extra``: keys the caller reads itself."""
    params = list(params)
    names = [n for p in params for n in (p.name, *p.aliases)]
    ck.keys(path, table, [*names, *extra], what=what or f"[{path}]")
    out: dict[str, Any] = {}
    for p in params:
        for key in (p.name, *p.aliases):
            if key in table:
                if p.kind == "text" and p.unit in ("Hz", "rad/s"):
                    v = ck.band(f"{path}.{key}", table, key, p.unit)
                    v = None if v is None else list(v)
                else:
                    v = ck.param(f"{path}.{key}", table, key, p)
                if v is not None:
                    out[p.name] = v
    return out


def constraints(ck: Checker, path: str, table: Mapping[str, Any], metrics: list[str]) -> list[dict[str, Any]]:
    """``[[design.constraints]]``: metric and upper and/or lower bound each."""
    raw = table.get("constraints", [])
    if not isinstance(raw, list):
        ck.add(path, raw, "an array of tables [[design.constraints]] with metric and upper and/or lower")
        return []
    out = []
    for i, c in enumerate(raw):
        p = f"{path}[{i}]"
        if not isinstance(c, Mapping):
            ck.add(p, c, "a table with metric and upper and/or lower")
            continue
        ck.keys(p, c, ("metric", "upper", "lower"), what="a constraint")
        metric = ck.choice(f"{p}.metric", c, "metric", metrics)
        upper = ck.number(f"{p}.upper", c, "upper", None)
        lower = ck.number(f"{p}.lower", c, "lower", None)
        if "upper" not in c and "lower" not in c:
            ck.add(f"{p}.upper", MISSING, "an upper and/or a lower bound")
        elif upper is not None and lower is not None and lower > upper:
            ck.add(f"{p}.lower", lower, f"a bound <= upper = {upper:g}")
        out.append({"metric": metric, "upper": upper, "lower": lower})
    return out


def robust_design(ck: Checker, table: Mapping[str, Any], kind: str, family: str | None,
                  base: Mapping[str, Any] | None, evaluation: str) -> tuple[list, dict, dict | None]:
    """(goals, models, pareto) of a ``[design]`` table: ``[[design.goals]]`` replace objective and constraints
    (both given is a problem), ``[design.models]`` and ``[design.pareto]`` need goals; ``base``: the study's flat
    values (``None`` when earlier problems leave none to check the models against)."""
    if "goals" not in table:
        if "models" in table or "pareto" in table:
            key = "models" if "models" in table else "pareto"
            ck.add("design.goals", MISSING, f"[[design.goals]] with [design.{key}] (each goal says how the models "
                   "aggregate; the soft goal is the front's starting objective)")
        return [], {}, None
    for key in ("objective", "constraints"):
        if key in table:
            ck.add(f"design.{key}", table[key], "no objective or constraints beside [[design.goals]] (soft goals are "
                   "the objective, hard goals the constraints)")
    goals, models = goals_and_models(ck, "design", table, kind, family if base is not None else None, base or {})
    return goals, models, pareto_spec(ck, "design.pareto", table, evaluation) if goals else None


def goals_and_models(ck: Checker, path: str, table: Mapping[str, Any], kind: str, family: str | None,
                     base: Mapping[str, Any]) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """``[[design.goals]]`` and ``[design.models]``, checked by what they build: the goals on the vehicle's
    evaluation (:func:`railtune.design.goals.check_goals`) and the models around the study's point ``base``
    (:func:`railtune.spec.robust.model_set`), each problem with its key path (``design.goals[1].upper``)."""
    raw_goals = table.get("goals", [])
    raw_models = table.get("models", {})
    if not isinstance(raw_goals, list) or not all(isinstance(g, Mapping) for g in raw_goals):
        ck.add(f"{path}.goals", raw_goals, "an array of tables [[design.goals]] with metric, kind, upper/lower, "
               "weight, aggregate")
        return [], {}
    if not isinstance(raw_models, Mapping):
        ck.add(f"{path}.models", raw_models, "a table [design.models] of lists, factors, cases, sample")
        return [], {}
    if family is None or ck.problems:
        return [dict(g) for g in raw_goals], dict(raw_models)
    try:
        _, _, _, vehicle, _ = point(kind, family, base)
        check_goals(raw_goals, evaluation_of(vehicle).name, f"{path}.goals")
        model_set(kind, family, base, raw_models, f"{path}.models")
    except (ParameterError, ParameterTypeError) as exc:
        ck.add(str(exc.name), exc.value, str(exc.valid))
    return [dict(g) for g in raw_goals], dict(raw_models)


def pareto_spec(ck: Checker, path: str, table: Mapping[str, Any], evaluation: str | None) -> dict[str, Any] | None:
    """``[design.pareto]``: ``objectives`` (two or three metric names, or tables {metric, aggregate}) and
    ``points`` (default 9): the front of a robust design (:func:`railtune.design.pareto.pareto_front`)."""
    if "pareto" not in table:
        return None
    raw = ck.table(path, table, "pareto")
    ck.keys(path, raw, ("objectives", "points"), what="a Pareto front")
    objs = raw.get("objectives", MISSING)
    if objs is MISSING or not isinstance(objs, list) or not 2 <= len(objs) <= 3:
        ck.add(f"{path}.objectives", objs, "two or three objectives (metric names or {metric, aggregate} tables)")
        return None
    goals = [{"metric": o} if isinstance(o, str) else dict(o) if isinstance(o, Mapping) else {"metric": o}
             for o in objs]
    if evaluation is not None:
        try:
            check_goals([{**g, "kind": "soft"} for g in goals], evaluation, f"{path}.objectives")
        except (ParameterError, ParameterTypeError) as exc:
            ck.add(str(exc.name), exc.value, str(exc.valid))
    return {"objectives": goals, "points": ck.integer(f"{path}.points", raw, "points", 9, 3, 101)}


def variables(ck: Checker, path: str, table: Mapping[str, Any], allowed: list[str],
              positive: bool = False) -> list[dict[str, Any]]:
    """``[design.variables.NAME]`` with low, high (and scale) for NAME among ``allowed``."""
    raw = table.get("variables", MISSING)
    if raw is MISSING or not isinstance(raw, Mapping) or not raw:
        ck.add(path, None if raw is MISSING else raw, "a table of design variables [design.variables.NAME] "
               "with low and high (NAME one of " + ", ".join(allowed) + ")")
        return []
    out = []
    for name, spec in raw.items():
        p = f"{path}.{name}"
        if name not in allowed:
            ck.keys(path, {name: spec}, allowed, what="a design variable (a controller parameter)")
            continue
        if not isinstance(spec, Mapping):
            ck.add(p, spec, "a table {low = ..., high = ...}")
            continue
        ck.keys(p, spec, ("low", "high", "scale"), what="a design variable")
        low = ck.number(f"{p}.low", spec, "low", low=0.0 if positive else None, low_open=positive)
        high = ck.number(f"{p}.high", spec, "high")
        scale = ck.number(f"{p}.scale", spec, "scale", 1.0, low=0.0, low_open=True)
        if isinstance(low, float) and isinstance(high, float) and not high > low:
            ck.add(f"{p}.high", high, f"a bound > low = {low:g}")
        out.append({"name": name, "low": low, "high": high, "scale": scale})
    return out


def outputs(data: Mapping[str, Any], ck: Checker, tables: tuple[str, ...], figures: tuple[str, ...]) -> dict:
    """``[outputs]``: which tables and figures to write (default all)."""
    o = ck.table("outputs", data, "outputs")
    ck.keys("outputs", o, ("tables", "figures"))
    return {"tables": ck.string_list("outputs.tables", o, "tables", tables, tables),
            "figures": ck.string_list("outputs.figures", o, "figures", figures, figures)}


def describe(params: Mapping[str, Any]) -> str:
    """``k=v, ...`` of controller parameters for tables and reports."""
    def show(v: Any) -> str:
        if isinstance(v, float):
            return f"{v:.6g}"
        if isinstance(v, list | tuple):
            return ":".join(f"{float(x):g}" for x in v)
        return str(v)

    return ", ".join(f"{k}={show(v)}" for k, v in params.items())
