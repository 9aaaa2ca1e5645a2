"""User input → validated vehicle, scenario and controller: the one spec layer of the CLI, the study files
and the Python API.

    from railtune.spec import assessment

    a = assessment("tilt", "pid", {"kp": 0.19, "ti": 0.21, "td": 0.10, "speed": 58, "plant": "P1"})
    a.assess().as_dict()                 # what `railtune assess tilt --controller pid --set ...` prints

A flat set of named values (``--set NAME=VALUE``) is split by name between

* the scenario of the vehicle's evaluation (:mod:`railtune.metrics.registry`: speed, track, metric
  settings) — ``speed`` is the scenario's, and a vehicle with a speed parameter takes it from there;
* the vehicle's parameters (:meth:`railtune.models.base.Vehicle.parameters`) and options
  (:meth:`~railtune.models.base.Vehicle.options`, e.g. the tilt vehicle's plant case);
* the controller family's parameters (:mod:`railtune.controllers.registry`),

with the documented aliases (:data:`railtune.spec.names.ALIASES`). Every value is checked by the object it
builds (the parameter declarations), so a range rule is written once and holds for Python callers too.
Values from the command line (numbers or words) are first converted to what each parameter takes
(:func:`coerce`); study files and Python give typed values.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from railtune.controllers.family import Family
from railtune.controllers.registry import FAMILIES
from railtune.errors import ParameterError, ParameterTypeError
from railtune.implementation.sampled import IMPLEMENTATION_PARAMS
from railtune.metrics.registry import COMFORT_KEYS, Evaluation, evaluation_of
from railtune.models.base import Vehicle
from railtune.models.registry import vehicle_class
from railtune.params import Param, parameters_of, suggest
from railtune.registry import choices_text

__all__ = ["Assessment", "assessment", "point", "family_for", "coerce", "split", "build_vehicle", "ParamTable"]


def family_for(kind: str, name: str, flag: str = "--controller") -> Family:
    """The family ``name`` if it fits vehicles of ``kind`` (else an error listing those that do)."""
    cls = vehicle_class(kind)
    fitting = [n for n, f in FAMILIES.items() if f.fits(cls.kind) or f.fits_vehicle(cls)]
    if name not in fitting and name not in FAMILIES:
        raise ParameterError(flag, name, choices_text(fitting), suggest(name, fitting))
    fam = FAMILIES[name]
    if fam.name not in fitting:
        raise ParameterError(flag, name, f"a controller family of the {kind} vehicle: " + ", ".join(fitting))
    return fam


def coerce(p: Param, value: Any, name: str) -> Any:
    """A command-line value (a float or a word) as parameter ``p`` takes it; ``name`` as the user wrote it."""
    if p.kind in ("real", "int"):
        if isinstance(value, str):
            raise ParameterTypeError(name, value, "a number")
        return value
    if p.kind == "choice":
        if not isinstance(value, str):
            raise ParameterTypeError(name, value, "a word (" + ", ".join(p.choices) + ")")
        return value
    if p.kind == "text":
        return value                   # its owner parses it (a band "LO:HI") and says what it expects
    if p.kind == "bool":
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.strip().lower() in ("true", "yes", "false", "no"):
            return value.strip().lower() in ("true", "yes")
        if value in (0, 1):
            return bool(value)
        raise ParameterError(name, value, "0 (false) or 1 (true)")
    return value


@dataclass(frozen=True)
class ParamTable:
    """The parameters a front end offers for one (vehicle kind, family), by owner."""

    kind: str
    family: Family
    vehicle: tuple[Param, ...]
    options: tuple[Param, ...]
    scenario: tuple[Param, ...]
    controller: tuple[Param, ...]
    #: the digital implementation (``fs``, ``c2d``, ``delay``, ``prewarp_hz``: :mod:`railtune.implementation.sampled`)
    implementation: tuple[Param, ...] = IMPLEMENTATION_PARAMS

    @classmethod
    def of(cls, kind: str, family: Family) -> ParamTable:
        vcls = vehicle_class(kind)
        ev = evaluation_of(vcls)
        scen = parameters_of(ev.scenario)
        scen_names = {p.name for p in scen}
        veh = tuple(p for p in vcls.parameters() if p.name not in scen_names)
        extra = tuple(Param(a, None, "-", f"alternative to {t}") for a, t in family.alternatives.items())
        return cls(kind, family, veh, vcls.options(), scen, (*family.params, *extra))

    def owners(self) -> dict[str, tuple[str, Param]]:
        """Every accepted name (and alias) → (owner, canonical parameter)."""
        out: dict[str, tuple[str, Param]] = {}
        for owner, params in (("scenario", self.scenario), ("vehicle", self.vehicle), ("options", self.options),
                              ("controller", self.controller), ("implementation", self.implementation)):
            for p in params:
                for n in (p.name, *p.aliases):
                    out.setdefault(n, (owner, p))
        return out


def split(table: ParamTable, params: Mapping[str, Any], source: str = "cli"
          ) -> dict[str, dict[str, Any]]:
    """``params`` by owner (``scenario``, ``vehicle``, ``options``, ``controller``), canonical names, values
    converted (``source="cli"``) or as given; unknown names raise naming the valid ones."""
    owners = table.owners()
    out: dict[str, dict[str, Any]] = {"scenario": {}, "vehicle": {}, "options": {}, "controller": {},
                                      "implementation": {}}
    for name, value in params.items():
        if name not in owners:
            valid = sorted({p.name for _, p in owners.values()})
            raise ParameterError("--set", name, f"a parameter name for {table.kind}/{table.family.name}: "
                                 + ", ".join(valid), suggest(name, valid))
        owner, p = owners[name]
        v = coerce(p, value, name) if source == "cli" else value
        key = p.name if owner != "options" else name
        if owner == "controller" and name in table.family.alternatives:
            key = name
        out[owner][key] = v
    return out


def build_vehicle(kind: str, vehicle_params: Mapping[str, Any], options: Mapping[str, Any],
                  scenario: Any) -> Vehicle:
    """The vehicle of ``kind`` from its parameters, the scenario's speed (when it has one) and its options."""
    cls = vehicle_class(kind)
    kw = dict(vehicle_params)
    names = {p.name for p in cls.parameters()}
    if "speed" in names and hasattr(scenario, "speed"):
        kw["speed"] = scenario.speed
    return cls.build(kw, options)


@dataclass(frozen=True)
class Assessment:
    """A validated design point: vehicle, scenario, controller family and controller."""

    kind: str
    family: Family
    vehicle: Vehicle
    scenario: Any
    controller: Any
    controller_params: dict[str, Any]
    #: checked implementation values (``fs`` > 0: assess the sampled-data loop)
    implementation: dict[str, Any] = dataclasses.field(default_factory=dict)

    @property
    def evaluation(self) -> Evaluation:
        return evaluation_of(self.vehicle)

    def evaluator(self) -> Any:
        return self.evaluation.make(self.vehicle, self.scenario)

    def assess(self, evaluator: Any = None) -> Any:
        """The metrics of the design point (an object with ``as_dict()``: the JSON of ``railtune assess``): every
        metric the evaluation declares, EN 12299 N_MV included (evaluators skip it unless asked). ``evaluator``:
        one already made for this vehicle and scenario (the explorer keeps it while a controller value moves)."""
        evaluator = self.evaluator() if evaluator is None else evaluator
        fs = self.implementation.get("fs", 0.0)
        if fs:
            # here, not at the top: the sampled-data modules (~50 ms of imports) serve only fs > 0
            from railtune.implementation.sampled import assess_sampled
            from railtune.implementation.sampled_side_view import assess_sampled_side_view
            from railtune.implementation.sampled_tilt import assess_sampled_tilt

            imp = self.implementation
            sampled = {"vertical": assess_sampled, "tilt": assess_sampled_tilt,
                       "side-view": assess_sampled_side_view}.get(self.evaluation.name)
            if sampled is None:
                raise ParameterError("fs", fs, f"0 for the {self.kind} vehicle: the sampled-data assessment is written "
                                     "for the vertical, tilt and side-view evaluations so far")
            return sampled(evaluator, self.controller, fs, imp.get("c2d", "tustin"), imp.get("delay", 0),
                           imp.get("prewarp_hz", 0.0), imp.get("aa_hz", 0.0), imp.get("aa_order", 2),
                           comfort=True)                   # N_MV, as the continuous assessment
        ev = evaluation_of(vehicle_class(self.kind))
        keys = frozenset({*ev.metric_keys, *(m.key for m in ev.metrics)})
        if not keys & COMFORT_KEYS:
            return evaluator.assess(self.controller)
        return evaluator.assess(self.controller, only=keys)

    def refuse_implementation(self, expected: str) -> None:
        """A :class:`ParameterError` naming the first implementation value (``fs``, ``delay``, …) that differs from
        its default, ``expected`` the valid alternative: for front ends whose work is not the sampled-data loop
        (sweeps, exports), so that a value they would not use is never ignored silently."""
        defaults = {p.name: p.default for p in IMPLEMENTATION_PARAMS}
        for name, value in self.implementation.items():
            if value != defaults[name]:
                raise ParameterError(name, value, expected)

    def replace(self, **controller_params: Any) -> Assessment:
        """The same vehicle and scenario with other controller parameters."""
        values = {**self.controller_params, **controller_params}
        return dataclasses.replace(self, controller=self.family.make(values, self.vehicle), controller_params=values)


def point(kind: str, family: str, params: Mapping[str, Any] | None = None, source: str = "python",
          flag: str = "--controller") -> tuple[Family, ParamTable, dict[str, dict[str, Any]], Vehicle, Any]:
    """(family, parameter table, values by owner, vehicle, scenario) of the flat named values ``params``: what
    :func:`assessment` builds before the controller (a model set builds many vehicles for one controller)."""
    fam = family_for(kind, family, flag)
    table = ParamTable.of(kind, fam)
    parts = split(table, dict(params or {}), source)
    scenario = evaluation_of(vehicle_class(kind)).scenario(**parts["scenario"])
    vehicle = build_vehicle(kind, parts["vehicle"], parts["options"], scenario)
    return fam, table, parts, vehicle, scenario


def assessment(kind: str, family: str, params: Mapping[str, Any] | None = None, source: str = "python",
               flag: str = "--controller") -> Assessment:
    """The design point ``family`` on a ``kind`` vehicle with the flat named values ``params`` (module
    docstring); ``source="cli"`` converts command-line values first."""
    fam, table, parts, vehicle, scenario = point(kind, family, params, source, flag)
    controller = fam.make(parts["controller"], vehicle)
    implementation = {p.name: p.check(parts["implementation"][p.name]) for p in table.implementation
                      if p.name in parts["implementation"]}
    return Assessment(kind, fam, vehicle, scenario, controller, dict(parts["controller"]), implementation)
