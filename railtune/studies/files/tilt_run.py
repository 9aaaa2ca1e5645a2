"""Runner of ``kind = "tilt"`` study files: given controllers, an optional design, plant robustness.

Controllers (``[controllers.NAME]``) are built by their family in the registry (``pid`` eq. (10),
``zn-original`` / ``zn-detuned`` from the loop plant's ultimate gain §4.1, ``table4`` a printed Table 4 row,
``fopid``, ``precedence`` (tilt with precedence), ``non-tilting``, or a plugin's tilt family) and assessed
with :func:`railtune.metrics.tilt.assess_tilt` (the
Table 5 and 6 metrics). ``[design]`` builds a :class:`railtune.design.tilt.TiltDesignProblem` and adds its
best design as controller ``design``. ``[robustness]`` assesses every controller on the Table 7 plant cases.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from railtune.controllers.registry import FAMILIES
from railtune.design.multistart import Constraint
from railtune.design.quarter_car import Variable
from railtune.interop import results_frame
from railtune.metrics.scenario import TiltScenario
from railtune.metrics.tilt import TILT_METRIC_KEYS, assess_tilt
from railtune.metrics.tilt_evaluator import evaluator
from railtune.metrics.tilt_precedence import with_fixed_kappa
from railtune.models.tilt import TiltEndView
from railtune.parallel import run_map
from railtune.report import FigureBlock, KeyValueBlock, Paragraph, Section, TableBlock, new_figure, save_figure, style
from railtune.robustness.tilt import perturbed_vehicle
from railtune.studies.files.common import QUICK_LIMITS, describe, write_frame
from railtune.studies.files.implementation import implementation_frame, implementation_section
from railtune.studies.files.robust_run import robust_blocks, solve_robust
from railtune.studies.files.tilt import base_values
from railtune.studies.files.verdict import design_verdict
from railtune.track.curve import CurveProfile
from railtune.track.lateral import LateralIrregularity

__all__ = ["run_tilt", "tilt_scenario", "build_tilt_controller"]

_METRICS = [k for k in TILT_METRIC_KEYS if k != "stable"]
_FACTORS = ("body_mass_factor", "secondary_stiffness_factor", "secondary_damping_factor")
_FIRST_WAVE = ("speed", "plant", "theta0_ddot", *_FACTORS)


def _vehicle(cfg: dict[str, Any], plant: str | None = None) -> TiltEndView:
    """The study's vehicle in plant case ``plant`` (default the [vehicle] one), on top of its factors."""
    v = cfg["vehicle"]
    physical = {k: x for k, x in v.items() if k not in _FIRST_WAVE}
    base = TiltEndView(**physical, speed=v["speed"], include_theta0_ddot=bool(v.get("theta0_ddot", False)))
    factors = {k: v[k] for k in _FACTORS}
    nominal = base.perturbed(**factors) if any(f != 1.0 for f in factors.values()) else base
    return perturbed_vehicle(plant if plant is not None else v["plant"], nominal)


def tilt_scenario(cfg: dict[str, Any], plant: str | None = None) -> tuple[TiltEndView, CurveProfile,
                                                                         LateralIrregularity]:
    """(vehicle, curve, irregularity) of a normalised tilt study config (``plant`` overrides the case)."""
    vehicle = _vehicle(cfg, plant)
    track = {k: (tuple(x) if isinstance(x, list) else x) for k, x in cfg["track"].items()}
    scenario = TiltScenario(speed=vehicle.speed, **track, **cfg["assessment"])
    return vehicle, scenario.curve(g=vehicle.g), scenario.irregularity()


def build_tilt_controller(family: str, params: dict[str, Any], vehicle: TiltEndView) -> Any:
    """The controller of tilt family ``family`` with ``params`` on ``vehicle`` (Z-N needs its loop plant); a
    precedence command gain left to calibration is calibrated on ``vehicle`` (the study's nominal) and then fixed,
    so the robustness cases assess the same controller, as on a train."""
    return with_fixed_kappa(FAMILIES[family].make(params, vehicle), vehicle)


def study_controllers(study: Any) -> dict[str, tuple[Any, TiltEndView]]:
    """The study's [controllers.NAME] as ``{NAME: (controller, vehicle)}``, built as :func:`run_tilt` builds them
    (the non-tilting ``None`` left out)."""
    cfg = study.config
    vehicle, _, _ = tilt_scenario(cfg)
    built = {n: build_tilt_controller(c["family"], c["params"], vehicle) for n, c in cfg["controllers"].items()}
    return {n: (c, vehicle) for n, c in built.items() if c is not None}


def _assess(cfg: dict[str, Any], ctrl: Any, plant: str | None = None) -> dict[str, Any]:
    vehicle, curve, irr = tilt_scenario(cfg, plant)
    a = cfg["assessment"]
    m = assess_tilt(ctrl, vehicle, curve, irr, a["weighting"], compensation=a["compensation"], dt=a["dt"],
                    pct_transition=a["pct_transition"]).as_dict()
    return {k: (np.nan if m[k] is None else float(m[k])) for k in _METRICS} | {"stable": bool(m["stable"])}


_DESCRIBED = ("kp", "ti", "td", "lam", "mu", "N", "cutoff_hz", "filter_order", "preview_m", "tilt_ratio", "kappa")


def _describe(ctrl: Any) -> str:
    return describe({f: float(getattr(ctrl, f)) for f in _DESCRIBED if hasattr(ctrl, f)})


def _design(cfg: dict[str, Any], name: str, seed: int, quick: bool):
    from railtune.design.tilt import TiltDesignProblem

    d = cfg["design"]
    vehicle, curve, irr = tilt_scenario(cfg)
    problem = TiltDesignProblem(
        d["objective"], tuple(Constraint(c["metric"], upper=c["upper"], lower=c["lower"]) for c in d["constraints"]),
        controller_family=d["family"],
        variables=tuple(Variable(v["name"], v["low"], v["high"], scale=v["scale"]) for v in d["variables"]),
        fixed=d["fixed"], vehicle=vehicle, curve=curve, irregularity=irr, weighting=cfg["assessment"]["weighting"],
        log_scale=d["log_scale"], dt=cfg["assessment"]["dt"], name=name)
    n = min(d["n_starts"], QUICK_LIMITS["n_starts"]) if quick else d["n_starts"]
    return problem, problem.solve(n_starts=n, seed=seed, method=d["method"], quick=quick, map_fn=run_map())


def _bar_figure(frame: pd.DataFrame, path: Path) -> Path:
    with style():
        fig, axes = new_figure(1, 2, figsize=(7.5, 3.6))
        x = np.arange(frame.shape[0])
        for ax, key, label in zip(axes, ("pct_standing", "ride_quality_degradation_pct"),
                                  ("P_CT standing [%]", "ride-quality degradation [%]")):
            ax.bar(x, frame[key].to_numpy(float))
            ax.set_xticks(x, frame["controller"], rotation=45, ha="right")
            ax.set_ylabel(label)
        return save_figure(fig, path)


def _robustness_figure(frame: pd.DataFrame, path: Path) -> Path:
    with style():
        fig, ax = new_figure()
        for name, part in frame.groupby("controller", sort=False):
            ax.plot(part["plant"], part["pct_standing"], marker="o", label=str(name))
        ax.set_xlabel("plant case (Table 7)")
        ax.set_ylabel("P_CT standing [%]")
        ax.legend()
        return save_figure(fig, path)


def _robust_section(cfg: dict[str, Any], study: Any, tmp: Path, quick: bool, ctrls: dict, found: dict) -> Section:
    """[[design.goals]] over [design.models] (and a [design.pareto] front): :mod:`railtune.studies.files.robust_run`."""
    d, out = cfg["design"], cfg["outputs"]
    problem, result = solve_robust("tilt", d, base_values(cfg), d["fixed"], d["family"], study.name, study.seed, quick)
    if result.best is not None:
        ctrls["design"] = with_fixed_kappa(result.controller, _vehicle(cfg))
    others = {n: c for n, c in ctrls.items() if c is not None}
    return Section("Robust design", robust_blocks(problem, result, d, others, tmp, out["tables"], out["figures"],
                                                 study.seed, quick, found))


def _design_section(cfg: dict[str, Any], study: Any, tmp: Path, quick: bool, ctrls: dict, found: dict) -> Section:
    """The design's section; ``found`` receives what the verdict needs (best objective, a robust design's goals)."""
    if cfg["design"]["goals"]:
        return _robust_section(cfg, study, tmp, quick, ctrls, found)
    tables = cfg["outputs"]["tables"]
    problem, result = _design(cfg, study.name, study.seed, quick)
    blocks: list = []
    if result.best is not None:
        ctrls["design"] = with_fixed_kappa(result.controller, _vehicle(cfg))
        found.update(best_objective=result.best.objective, metrics=result.best.metrics)
        blocks.append(KeyValueBlock({"objective": cfg["design"]["objective"], "best objective": result.best.objective,
                                     **{f"x.{k}": v for k, v in (result.params or {}).items()},
                                     "feasible optima": f"{result.multistart.n_feasible} of "
                                                        f"{len(result.multistart.optima)}",
                                     "seed": study.seed}, "best feasible design"))
        if "design" in tables:
            write_frame(pd.DataFrame([{"parameter": k, "value": v} for k, v in (result.params or {}).items()]),
                        tmp / "tables" / "design.csv")
    else:
        blocks.append(Paragraph("No start ended at a feasible design: no 'design' controller is assessed."))
    optima = results_frame(result)
    if "optima" in tables:
        write_frame(optima, tmp / "tables" / "optima.csv")
    blocks.append(TableBlock(optima, "every local optimum (tables/optima.csv)", float_format=".6g"))
    return Section("Design", blocks)


def run_tilt(study: Any, tmp: Path, quick: bool) -> list[Section]:
    """Compute and write everything the tilt study asks for into ``tmp``; return the report sections."""
    cfg = study.config
    tables, figures = cfg["outputs"]["tables"], cfg["outputs"]["figures"]
    vehicle, _, _ = tilt_scenario(cfg)
    sections = [Section("Vehicle and inputs", [KeyValueBlock(
        {**{f"vehicle.{k}": v for k, v in cfg["vehicle"].items()}, **{f"track.{k}": v for k, v in cfg["track"].items()},
         **{f"assessment.{k}": v for k, v in cfg["assessment"].items()}}, "")])]
    ctrls = {name: build_tilt_controller(c["family"], c["params"], vehicle) for name, c in cfg["controllers"].items()}
    found: dict[str, Any] = {}
    if cfg["design"] is not None:
        sections.append(_design_section(cfg, study, tmp, quick, ctrls, found))
    assessment = pd.DataFrame([{"controller": n, "parameters": _describe(c), **_assess(cfg, c)}
                               for n, c in ctrls.items()])
    if cfg["design"] is not None:
        sections.insert(0, design_verdict(cfg["design"], assessment, "controller", **found))
    if "assessment" in tables:
        write_frame(assessment, tmp / "tables" / "assessment.csv")
    blocks = [TableBlock(assessment, "tables/assessment.csv", float_format=".5g")]
    if "assessment" in figures and not assessment.empty:
        blocks.append(FigureBlock(_bar_figure(assessment, tmp / "figures" / "assessment.png"),
                                  "P_CT (standing) and ride-quality degradation per controller"))
    sections.append(Section("Assessment", blocks))
    if cfg.get("implementation") is not None and ctrls:
        vehicle, curve, irr = tilt_scenario(cfg)
        a = cfg["assessment"]
        ev = evaluator(vehicle, curve, irr, a["weighting"], dt=a["dt"], compensation=a["compensation"],
                       pct_transition=a["pct_transition"])
        frame = implementation_frame(cfg["implementation"], ctrls, "tilt", ev)
        if "implementation" in tables:
            write_frame(frame, tmp / "tables" / "implementation.csv")
        sections.append(implementation_section(frame, cfg["implementation"], "tilt"))
    if cfg["robustness"] is not None and ctrls:
        plants = cfg["robustness"]["plants"]
        frame = pd.DataFrame([{"plant": p, "controller": n, **_assess(cfg, c, p)} for p in plants
                              for n, c in ctrls.items()])
        if "robustness" in tables:
            write_frame(frame, tmp / "tables" / "robustness.csv")
        blocks = [Paragraph("Every controller on the Table 7 plant cases " + ", ".join(plants) + "."),
                  TableBlock(frame, "tables/robustness.csv", float_format=".5g")]
        if "robustness" in figures:
            blocks.append(FigureBlock(_robustness_figure(frame, tmp / "figures" / "robustness.png"),
                                      "P_CT (standing) per plant case"))
        sections.append(Section("Robustness", blocks))
    return sections
