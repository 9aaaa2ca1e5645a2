"""The explorer's model: one design point of any vehicle that a front end moves parameter by parameter.

:class:`ExploreSession` holds the flat named values of a design point (as ``railtune assess --set`` takes them)
and hands them to the one spec layer (:func:`railtune.spec.assessment`): every value is checked by the object
it builds, the metrics are those ``railtune assess`` prints, formatted the same way (:func:`shown`). The
browser page (:mod:`railtune.explore.app`) only parses and displays.

    s = ExploreSession.start("quarter-car", "self-zero-skyhook")
    s.set("c_t", 120e3)                  # ParameterError naming the valid range when out of it
    s.metric_rows()                      # [(key, unit, "1.234", "pass" | "fail" | ""), ...]
    s.curves()                           # loop, sensitivity, poles, responses, PSD (railtune.explore.views)
    s.study_toml()                       # a study file of the current point (railtune run takes it)

The controls come from the declarations (:class:`Control`): the family registry's parameters (units, validity
bounds), a study's design-variable ranges where it gives them, else a range around the family's reference
point (log-scaled when it spans more than two decades). Only what changed is rebuilt: a controller value
reuses the vehicle and its evaluator (the tilt evaluator's plant responses cost ~0.4 s, a controller ~8 ms).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from railtune.controllers.registry import FAMILIES
from railtune.errors import ParameterError
from railtune.explore import DEFAULT_FAMILY, EXPLORE_KINDS
from railtune.explore.toml_out import study_text
from railtune.explore.views import design_curves
from railtune.params import Param
from railtune.spec import Assessment, ParamTable, assessment, family_for
from railtune.spec.assessment import split
from railtune.studies.files import load_study
from railtune.studies.files.vertical_run import perturbed_parameters

__all__ = ["Control", "ExploreSession", "shown", "DEFAULT_FAMILY", "EXPLORE_KINDS"]

#: A slider spans one decade either way of its starting value unless a study or the bounds say otherwise.
_DECADE = 10.0


def shown(value: Any) -> str:
    """A metric as ``railtune assess`` prints it (``{:.6g}``, ``null`` when not applicable)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "null"
    if isinstance(value, bool):
        return str(value).lower()
    return f"{value:.6g}" if isinstance(value, float) else str(value)


@dataclass(frozen=True)
class Control:
    """One numeric value the page offers: a slider (controller) or a number box (vehicle, scenario)."""

    name: str
    owner: str
    param: Param
    value: float
    slider_low: float
    slider_high: float
    log: bool

    @property
    def unit(self) -> str:
        return self.param.unit

    def as_dict(self) -> dict[str, Any]:
        """What the page needs to validate a typed value itself (nothing invalid is sent to the model)."""
        p = self.param
        return {"name": self.name, "owner": self.owner, "unit": p.unit, "doc": p.doc, "value": self.value,
                "low": -math.inf if p.low is None else p.low, "high": math.inf if p.high is None else p.high,
                "low_open": p.low_open, "high_open": p.high_open, "integer": p.kind == "int",
                "range": p.range_text(), "slider_low": self.slider_low, "slider_high": self.slider_high,
                "log": self.log}


def _slider_range(p: Param, value: float, design: tuple[float, float] | None) -> tuple[float, float, bool]:
    """(low, high, log) of a slider: the study's design range, else a decade around ``value`` within the
    validity bounds; log-scaled when positive and wider than two decades."""
    lo_ok = -math.inf if p.low is None else p.low
    hi_ok = math.inf if p.high is None else p.high
    if design is not None:
        lo, hi = design
    elif value > 0:
        lo, hi = value / _DECADE, value * _DECADE
    elif value == 0:
        lo, hi = 0.0, (1.0 if hi_ok > 1.0 else hi_ok)
    else:
        lo, hi = value * _DECADE, value / _DECADE
    if math.isfinite(lo_ok) and math.isfinite(hi_ok) and hi_ok - lo_ok <= 10.0 and design is None and lo_ok >= 0:
        lo, hi = lo_ok, hi_ok                      # a bounded ratio (zeta, an order): the whole valid interval
    lo = max(lo, lo_ok if not p.low_open else lo_ok + 1e-9 * max(1.0, abs(lo_ok)))
    hi = min(hi, hi_ok if not p.high_open else hi_ok - 1e-9 * max(1.0, abs(hi_ok)))
    log = lo > 0 and hi / lo >= 99.99                # a decade either way of the value: log-scaled
    return float(lo), float(hi), log


@dataclass
class ExploreSession:
    """The design point a page is showing (module docstring)."""

    kind: str
    family: str
    values: dict[str, Any]
    #: the study's goals: ``[{"metric", "lower", "upper"}]`` (pass/fail in the metrics table)
    constraints: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    #: design-variable ranges of the study (slider ranges)
    design_ranges: dict[str, tuple[float, float]] = dataclasses.field(default_factory=dict)
    title: str = ""
    #: the study's ±spread of the perturbed plants and the two parameters it perturbs (vertical vehicles: the |S|
    #: band over a 3 × 3 grid of them)
    spread: float = 0.0
    perturbed: tuple[str, ...] = ("m", "k_s")
    _cache: dict[str, Any] = dataclasses.field(default_factory=dict, repr=False)

    # ------------------------------------------------------------------ starting points
    @classmethod
    def start(cls, kind: str, family: str | None = None, values: Mapping[str, Any] | None = None,
              source: str = "python") -> ExploreSession:
        """A session on ``kind`` with ``family`` (default :data:`DEFAULT_FAMILY`) at the family's reference point
        (its published optimum) updated with ``values`` (``source="cli"``: as parsed from ``--set``, converted
        to what each parameter takes); everything is checked now."""
        if kind not in DEFAULT_FAMILY:
            raise ParameterError("vehicle", kind, "one of " + ", ".join(EXPLORE_KINDS))
        fam = family_for(kind, family or DEFAULT_FAMILY[kind])
        given = dict(values or {})
        if source == "cli":
            parts = split(ParamTable.of(kind, fam), given, "cli")
            given = {k: v for owner in parts.values() for k, v in owner.items()}
        s = cls(kind, fam.name, {**fam.reference, **given})
        s.assessment()
        return s

    @classmethod
    def from_study(cls, path: str | Path, kind: str | None = None) -> ExploreSession:
        """A session at a study file's design point: its vehicle, track and controller, its design constraints
        as the goals and its design variables' ranges as the sliders'."""
        study = load_study(path)
        if kind is not None and kind != study.kind:
            raise ParameterError("vehicle", kind, f"{study.kind} (the kind of the study {path})")
        if study.kind not in DEFAULT_FAMILY:
            raise ParameterError("[study] kind", study.kind, "one of " + ", ".join(EXPLORE_KINDS))
        cfg = study.config
        design = cfg.get("design") or {}
        ctrl = _study_controller(cfg)
        family = ctrl.get("family") or design.get("family") or "passive"
        if family == "passive":                    # nothing to tune: the passive vehicle is drawn beside any design
            family = DEFAULT_FAMILY[study.kind]
        values: dict[str, Any] = {}
        for section in ("vehicle", "track", "assessment"):
            values.update({k: v for k, v in (cfg.get(section) or {}).items() if v is not None})
        if "theta0_ddot" in values:                # the tilt schema's first-wave name
            values["include_theta0_ddot"] = values.pop("theta0_ddot")
        factors = [k for k in values if k.endswith("_factor")]
        if values.get("plant", "P0") != "P0":      # a plant case or the perturbation factors, never both
            for k in factors:
                values.pop(k)
        else:
            values.pop("plant", None)
        if design.get("family") in (None, family):    # the design's fixed values belong to the design's family
            values.update({k: v for k, v in (design.get("fixed") or {}).items() if v is not None})
        values.update({k: v for k, v in (ctrl.get("params") or {}).items() if v is not None})
        fam = family_for(study.kind, family)
        values = {**{k: v for k, v in fam.reference.items() if k not in values}, **values}
        if isinstance(values.get("band"), list | tuple):
            values["band"] = ":".join(f"{float(x):g}" for x in values["band"])
        # a robust design's hard goals are the goals too, judged here on the study's own (nominal) point
        goals = [dict(c) for c in design.get("constraints", [])] + [
            {"metric": g["metric"], "upper": g.get("upper"), "lower": g.get("lower")} for g in design.get("goals", [])
            if g.get("kind", "hard") == "hard"]
        s = cls(study.kind, fam.name, values, goals,
                {v["name"]: (float(v["low"]), float(v["high"])) for v in design.get("variables", [])},
                cfg["study"].get("title") or study.name, float((cfg.get("robustness") or {}).get("spread") or 0.0),
                perturbed_parameters(cfg) if cfg.get("robustness") and "vehicle" in cfg else ("m", "k_s"))
        s.assessment()
        return s

    # ------------------------------------------------------------------ values
    def table(self) -> ParamTable:
        return ParamTable.of(self.kind, FAMILIES[self.family])

    def _current(self) -> dict[str, Any]:
        a = self.assessment()
        return {**a.vehicle.values(), **dataclasses.asdict(a.scenario), **a.controller_params, **self.values}

    def controls(self) -> list[Control]:
        """The numeric parameters of the point: the controller's design values (sliders), its numeric settings
        (``setting``: a number box, e.g. an approximant's order), then the vehicle's and the scenario's (number
        boxes), each with its current value."""
        table = self.table()
        current = self._current()
        out = []
        for owner, params in (("controller", table.controller), ("vehicle", table.vehicle),
                              ("scenario", table.scenario)):
            for p in params:
                if not p.numeric or p.name in table.family.alternatives:
                    continue
                v = current.get(p.name, p.default)
                if not isinstance(v, int | float) or isinstance(v, bool):
                    continue
                lo, hi, log = _slider_range(p, float(v), self.design_ranges.get(p.name))
                kind = "setting" if owner == "controller" and p.name in table.family.settings else owner
                out.append(Control(p.name, kind, p, float(v), lo, hi, log))
        return out

    def choices(self) -> list[tuple[str, str, tuple[str, ...], str]]:
        """(name, owner, options, current) of the words the point takes from a list: the controller's settings
        (an approximation method), the vehicle's options (the tilt plant case), the scenario's (track, weighting)."""
        table = self.table()
        current = self._current()
        out = []
        for owner, params in (("controller", table.controller), ("options", table.options),
                              ("scenario", table.scenario)):
            for p in params:
                if p.kind == "choice":
                    v = current.get(p.name, p.default)
                    out.append((p.name, owner, tuple(p.choices), str(v if v is not None else p.choices[0])))
                elif p.kind == "bool":
                    v = bool(current.get(p.name, p.default))
                    out.append((p.name, owner, ("false", "true"), "true" if v else "false"))
        return out

    def control(self, name: str) -> Control:
        for c in self.controls():
            if c.name == name:
                return c
        raise ParameterError("name", name, "a parameter of the page: " + ", ".join(c.name for c in self.controls()))

    def set(self, name: str, value: Any) -> None:
        """Change one value; the point is rebuilt and checked (a bad value raises and leaves it as it was).
        ``"true"``/``"false"`` set a boolean parameter."""
        before = dict(self.values)
        if value in ("true", "false") and any(c[0] == name and c[2] == ("false", "true") for c in self.choices()):
            value = value == "true"
        self.values[name] = value
        try:
            self.assessment()
        except Exception:
            self.values = before
            raise

    # ------------------------------------------------------------------ the point
    def assessment(self) -> Assessment:
        """The validated point; the vehicle and scenario are rebuilt only when one of their values changed."""
        parts = split(self.table(), self.values, source="python")
        key = tuple((o, tuple(sorted((k, repr(v)) for k, v in parts[o].items())))
                    for o in ("scenario", "vehicle", "options", "controller"))
        if self._cache.get("key") == key:
            return self._cache["assessment"]
        plant_key = key[:3]
        if self._cache.get("plant_key") == plant_key:
            a = self._cache["assessment"].replace(**parts["controller"])
        else:
            a = assessment(self.kind, self.family, self.values)
            self._cache.clear()
            self._cache["plant_key"] = plant_key
            self._cache["evaluator"] = a.evaluator()
            self._cache["memo"] = {}
        self._cache.update(key=key, assessment=a, metrics=None, curves=None)
        return a

    def evaluator(self) -> Any:
        self.assessment()
        return self._cache["evaluator"]

    def memo(self, name: str, compute: Any) -> Any:
        """``compute()`` once per vehicle and scenario (what does not depend on the controller: the passive
        vehicle's curves, the perturbed plants' responses), recomputed when one of their values changes."""
        self.assessment()
        memo = self._cache["memo"]
        if name not in memo:
            memo[name] = compute()
        return memo[name]

    def metrics(self) -> dict[str, Any]:
        """The metrics of ``railtune assess`` for the point (``stable`` false: every other value null)."""
        a = self.assessment()
        if self._cache.get("metrics") is None:
            self._cache["metrics"] = a.assess(self._cache["evaluator"]).as_dict()
        return self._cache["metrics"]

    def stable(self) -> bool:
        return bool(self.metrics().get("stable", True))

    def metric_rows(self) -> list[tuple[str, str, str, str]]:
        """(key, unit, value as ``railtune assess`` prints it, verdict against the goals) per metric."""
        a = self.assessment()
        units = {m.key: m.unit for m in a.evaluation.metrics}
        goals = {_metric_key(c["metric"]): c for c in self.constraints}
        rows = []
        for k, v in self.metrics().items():
            verdict = ""
            if k in goals and isinstance(v, float) and math.isfinite(v):
                g = goals[k]
                value = _goal_value(g["metric"], v)
                ok = (g.get("lower") is None or value >= g["lower"]) and (g.get("upper") is None or value <= g["upper"])
                verdict = "pass" if ok else "fail"
            elif k in goals:
                verdict = "fail"
            rows.append((k, units.get(k, "-"), shown(v), verdict))
        return rows

    def goal_text(self) -> list[str]:
        out = []
        for c in self.constraints:
            parts = [f"{c['metric']} >= {c['lower']:g}" if c.get("lower") is not None else "",
                     f"{c['metric']} <= {c['upper']:g}" if c.get("upper") is not None else ""]
            out.append(" and ".join(p for p in parts if p))
        return out

    def curves(self) -> dict[str, Any]:
        """The figures' data of the point (:func:`railtune.explore.views.design_curves`), cached."""
        if self._cache.get("curves") is None:
            self._cache["curves"] = design_curves(self)
        return self._cache["curves"]

    # ------------------------------------------------------------------ saving
    def point_values(self) -> dict[str, dict[str, Any]]:
        """Every value of the point by owner (``vehicle``, ``options``, ``scenario``, ``controller``), defaults
        included: what a study file of the point writes."""
        a = self.assessment()
        table = self.table()
        given = split(table, self.values, source="python")
        vehicle = a.vehicle.values()
        scenario = {}
        for p in table.scenario:
            v = getattr(a.scenario, p.name)
            scenario[p.name] = f"{v[0]:g}:{v[1]:g}" if isinstance(v, tuple) else v
        return {"vehicle": {p.name: vehicle[p.name] for p in table.vehicle if p.name in vehicle},
                "options": dict(given["options"]), "scenario": scenario,
                "controller": a.family.values(a.controller_params)}

    def study_toml(self, name: str = "explored-design") -> str:
        """A study file of the current point (:func:`railtune.explore.toml_out.study_text`; ``railtune run``
        assesses it)."""
        return study_text(name, self.kind, self.family, self.point_values(), self.title, self.constraints)


def _study_controller(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """The study's controller: ``[controller]``, else the ``[controllers.NAME]`` of the design's family, else the
    first one."""
    if cfg.get("controller"):
        return dict(cfg["controller"])
    named = list((cfg.get("controllers") or {}).values())
    family = (cfg.get("design") or {}).get("family")
    for c in named:
        if c.get("family") == family:
            return dict(c)
    return dict(named[0]) if named else {}


#: goal metric names of study files that are not metric keys (the tilt designs' absolute gain margin)
_GOAL_KEYS = {"gain_margin": "gain_margin_db"}


def _metric_key(metric: str) -> str:
    return _GOAL_KEYS.get(metric, metric)


def _goal_value(metric: str, value: float) -> float:
    """The metric in the goal's own unit (``gain_margin``: absolute, from dB)."""
    return 10.0 ** (value / 20.0) if metric == "gain_margin" else value
