"""The study-file schema of tilt vehicles (``kind = "tilt"``).

    [vehicle]          speed, plant (alias of plant_case: "P0".."P4") or the three perturbation factors,
                       theta0_ddot (alias of include_theta0_ddot) and any TiltEndView parameter (m_v, k_sy, ...)
    [track]            the curve (max_cant_deg, radius_m, transition_m, straight_before_m, steady_m,
                       straight_after_m, corner_rounding_m) and the lateral irregularity (omega_l, rq_band)
    [assessment]       weighting, compensation, pct_transition (alias transition), dt
    [controllers.NAME] family = a tilt family of the registry and its parameters
    [design]           family, objective, [[design.constraints]], [design.variables.NAME], [design.fixed],
                       n_starts, method, log_scale; or, for a robust design, [[design.goals]] (metric, kind =
                       "hard"/"soft", upper/lower, weight, aggregate = "worst"/"mean") over [design.models]
                       (lists, factors, cases, sample: :mod:`railtune.spec.robust`) instead of objective/constraints,
                       and [design.pareto] objectives, points for a Pareto front
    [robustness]       plants = the Table 7 cases every controller is assessed on
    [outputs]          tables, figures

Every key is checked by the declaration of what it builds (TiltEndView and its options, TiltScenario, the
families' parameters), so a study file accepts what ``railtune assess --vehicle tilt`` accepts.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from railtune.controllers.registry import FAMILIES, families_for
from railtune.design.tilt import OBJECTIVES
from railtune.errors import ParameterError, ParameterTypeError
from railtune.metrics.scenario import TiltScenario
from railtune.metrics.tilt_evaluator import DESIGN_METRICS
from railtune.models.tilt import TABLE7_PERTURBATIONS, TiltEndView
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

__all__ = ["TABLES", "FIGURES", "PLANTS", "DESIGN_FAMILIES", "normalise", "base_values"]

TABLES = ("assessment", "design", "optima", "robustness", "implementation", "goals", "models", "verdicts", "front")
FIGURES = ("assessment", "robustness", "front")
PLANTS = ("P0", *TABLE7_PERTURBATIONS)
#: Tilt families a [design] can tune.
DESIGN_FAMILIES = ("pid", "fopid", "precedence")
_SECTIONS = ("study", "vehicle", "track", "assessment", "controllers", "design", "robustness", "implementation",
             "outputs")
_ASSESSMENT = ("weighting", "compensation", "pct_transition", "dt")
_FACTORS = ("body_mass_factor", "secondary_stiffness_factor", "secondary_damping_factor")


def normalise(data: Mapping[str, Any], ck: Checker, kind: str = "tilt") -> dict[str, Any]:
    """Check the sections of a tilt study (module docstring); problems go to ``ck``."""
    ck.keys("", data, _SECTIONS, what="a tilt study")
    vehicle = _vehicle(ck, ck.table("vehicle", data, "vehicle"))
    scenario = [p for p in parameters_of(TiltScenario) if p.name != "speed"]
    tr = ck.table("track", data, "track")
    track = params_section(ck, "track", tr, [p for p in scenario if p.name not in _ASSESSMENT])
    if vehicle["theta0_ddot"] and not track.get("corner_rounding_m"):
        ck.add("vehicle.theta0_ddot", True, "false on sharp-cornered transitions (their theta0_ddot is impulsive): "
               "set [track] corner_rounding_m > 0 to keep it")
    a_params = [p for p in scenario if p.name in _ASSESSMENT]
    assessment = {p.name: p.default for p in a_params}
    assessment.update(params_section(ck, "assessment", ck.table("assessment", data, "assessment"), a_params))
    fitting = tuple(families_for(kind))
    controllers = {}
    for name, spec in ck.table("controllers", data, "controllers").items():
        p = f"controllers.{name}"
        if not isinstance(spec, Mapping):
            ck.add(p, spec, "a table [controllers.NAME] with family and its parameters")
            continue
        family = ck.choice(f"{p}.family", spec, "family", fitting)
        params: dict[str, Any] = {}
        if family:
            fam = FAMILIES[family]
            given = params_section(ck, p, spec, fam.params, extra=("family",), what=f"a {family} controller")
            for q in fam.params:
                if q.required and q.name not in spec:
                    ck.add(f"{p}.{q.name}", MISSING, q.range_text())
            params = {q.name: q.default for q in fam.params if not q.required} | given
            if not fam.needs_vehicle and not ck.problems:
                _try_controller(ck, p, family, params)
        controllers[name] = {"family": family, "params": params}
    base = None if ck.problems else base_values({"vehicle": vehicle, "track": track, "assessment": assessment})
    design = _design(data, ck, [f for f in DESIGN_FAMILIES if f in fitting], base)
    if not controllers and design is None:
        ck.add("controllers", MISSING, "at least one [controllers.NAME] table or a [design]")
    if design is not None and "design" in controllers:     # the designed controller is assessed as "design"
        ck.add("controllers.design", "design", "another name: with a [design] the optimum is the 'design' row")
    rob = None
    if "robustness" in data:
        r = ck.table("robustness", data, "robustness")
        ck.keys("robustness", r, ("plants",))
        rob = {"plants": ck.string_list("robustness.plants", r, "plants", PLANTS, PLANTS)}
        if rob["plants"] == []:
            ck.add("robustness.plants", [], "at least one plant case of " + ", ".join(PLANTS))
    return {"vehicle": vehicle, "track": track, "assessment": assessment, "controllers": controllers,
            "design": design, "robustness": rob, "implementation": normalise_implementation(data, ck),
            "outputs": outputs(data, ck, TABLES, FIGURES)}


def _vehicle(ck: Checker, veh: Mapping[str, Any]) -> dict[str, Any]:
    """[vehicle]: the config keeps the first wave's names (speed, plant, theta0_ddot, the three factors) and
    adds any other TiltEndView parameter given."""
    options = TiltEndView.options()
    given = params_section(ck, "vehicle", veh, [*TiltEndView.parameters(), *options])
    if "plant_case" in given and any(f in given for f in _FACTORS):
        key = "plant" if "plant" in veh else "plant_case"
        ck.add(f"vehicle.{key}", veh[key], "either plant = \"P0\"..\"P4\" or the perturbation factors, not both")
    out: dict[str, Any] = {"speed": given.pop("speed", 58.0), "plant": given.pop("plant_case", None) or "P0",
                           "theta0_ddot": bool(given.pop("include_theta0_ddot", False))}
    for f in _FACTORS:
        out[f] = given.pop(f, 1.0)
    return out | given


def _try_controller(ck: Checker, path: str, family: str, params: Mapping[str, Any]) -> None:
    """The family's own checks (e.g. FO-PID's approximation band) as problems."""
    try:
        FAMILIES[family].make(params)
    except (ParameterError, ParameterTypeError) as exc:
        key = exc.name.split()[0] if isinstance(exc.name, str) else "family"
        ck.add(f"{path}.{key}", params.get(key, exc.value), str(exc.valid))


def base_values(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """The study's vehicle, track and assessment as the flat named values of the spec layer (``railtune assess
    tilt --set``): the point a model set varies."""
    v = dict(cfg["vehicle"])
    out: dict[str, Any] = {"speed": v.pop("speed"), "include_theta0_ddot": bool(v.pop("theta0_ddot"))}
    plant = v.pop("plant")
    factors = {f: v.pop(f) for f in _FACTORS}
    if any(x != 1.0 for x in factors.values()):
        out.update({f: x for f, x in factors.items() if x != 1.0})
    else:
        out["plant_case"] = plant
    out.update(v)
    for k, x in {**cfg["track"], **cfg["assessment"]}.items():
        out[k] = tuple(x) if isinstance(x, list) else x
    return out


def _design(data: Mapping[str, Any], ck: Checker, families: list[str], base: dict[str, Any] | None) -> dict | None:
    if "design" not in data:
        return None
    d = ck.table("design", data, "design")
    ck.keys("design", d, ("family", "objective", "constraints", "variables", "fixed", "n_starts", "method",
                          "log_scale", "goals", "models", "pareto"))
    family = ck.choice("design.family", d, "family", tuple(families), "pid")
    fam = FAMILIES[family or "pid"]
    allowed = [p.name for p in fam.params if p.kind == "real"] + list(fam.alternatives)
    log_scale = ck.boolean("design.log_scale", d, "log_scale", True)
    fixed_raw = ck.table("design.fixed", d, "fixed")
    fixable = [*allowed, *(p.name for p in fam.params if p.kind != "real")]   # orders, words, flags too
    ck.keys("design.fixed", fixed_raw, fixable, what="a fixed parameter")
    fixed = {}
    for k in fixed_raw:
        if k in fam.alternatives:
            fixed[k] = ck.number(f"design.fixed.{k}", fixed_raw, k)
        elif k in fixable:
            fixed[k] = ck.param(f"design.fixed.{k}", fixed_raw, k, fam.param(k))
    metrics = list(DESIGN_METRICS)
    goals, models, pareto = robust_design(ck, d, "tilt", family, base, "tilt")
    return {"family": family, "goals": goals, "models": models, "pareto": pareto,
            "objective": None if goals else ck.choice("design.objective", d, "objective", OBJECTIVES),
            "constraints": [] if goals else constraints(ck, "design.constraints", d, metrics),
            "variables": variables(ck, "design.variables", d, allowed, positive=log_scale),
            "fixed": {"N": 1000.0, **fixed} if family == "pid" else fixed,
            "n_starts": ck.integer("design.n_starts", d, "n_starts", 4, 1, 1000),
            "method": ck.choice("design.method", d, "method", ("SLSQP", "trust-constr"), "SLSQP"),
            "log_scale": log_scale}
