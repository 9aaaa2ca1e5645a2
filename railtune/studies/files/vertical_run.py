"""Runner of vertical study files (``kind = "quarter-car"``, ``"side-view"`` or a plugin's vertical vehicle):
assessment, design, sweep, robustness → tables, figures, report sections. The vehicle's evaluation
(:mod:`railtune.metrics.registry`) gives the scenario, the evaluator and the metric keys.

Schemes evaluated: ``passive`` (the vehicle's own damper, as a reference), ``controller`` (the ``[controller]``
parameters, when complete) and ``design`` (the best feasible optimum of ``[design]``). The sweep varies its
variables around the ``[controller]`` parameters completed by the design optimum, through the one batched
dispatch of :meth:`railtune.metrics.quarter_car_evaluator.VerticalEvaluator.assess_points` (batched kernels
where the family has them, point by point otherwise).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from railtune.controllers.registry import FAMILIES, parse_band
from railtune.design.multistart import Constraint, MultiStartResult
from railtune.design.quarter_car import QuarterCarProblem, Variable
from railtune.design.sweep import check_sweep_memory, evaluate_points_columns
from railtune.interop import results_frame
from railtune.metrics.quarter_car_evaluator import VerticalEvaluator, batched_method
from railtune.metrics.quarter_car_metrics import METRIC_KEYS
from railtune.metrics.registry import evaluation_of
from railtune.models.base import Vehicle
from railtune.models.registry import vehicle_class
from railtune.parallel import run_map
from railtune.report import FigureBlock, KeyValueBlock, Paragraph, Section, TableBlock, new_figure, save_figure, style
from railtune.report.figures import mark_regions
from railtune.robustness.quarter_car import count_within, perturbed_vehicles, plant_monte_carlo
from railtune.studies.files.common import QUICK_LIMITS, describe, write_frame
from railtune.studies.files.implementation import implementation_frame, implementation_section
from railtune.studies.files.robust_run import robust_blocks, solve_robust
from railtune.studies.files.side_view_comparison import comparison_section, model_checks_section
from railtune.studies.files.verdict import design_verdict

__all__ = ["run_vertical", "sweep_grid", "evaluate_sweep", "vertical_scenario", "study_setting"]

_METRICS = [k for k in METRIC_KEYS if k != "stable"]
#: the metrics the 1-D sweep figure shows (every vertical evaluation has them)
_FIGURE_METRICS = ("ride_quality_pct_g", "max_deflection_mm", "min_damping_pct", "sensitivity_peak")


def _metrics(kind: str) -> list[str]:
    """The metric columns of the vehicle kind's evaluation."""
    return [k for k in evaluation_of(vehicle_class(kind)).metric_keys if k != "stable"]


def _other(kind: str) -> bool:
    """A vehicle of another evaluation than the vertical one (the side view)."""
    return evaluation_of(vehicle_class(kind)).name != "vertical"
_TABLE_ROWS_SHOWN = 40
_METHODS = {"batched": "batched kernel", "approximant-batched": "batched approximant kernel",
            "exact-batched": "batched exact fractional kernel", "point-by-point": "point-by-point assessment"}


def _values(params: dict[str, Any]) -> dict[str, Any]:
    """Config values as the family takes them (bands as tuples)."""
    out = {k: (tuple(v) if isinstance(v, list) else v) for k, v in params.items()}
    if isinstance(out.get("band"), str):
        out["band"] = parse_band(out["band"])
    return out


def _controller(family: str, params: dict[str, Any], vehicle: Any = None):
    return FAMILIES[family].make(_values(params), vehicle)


def study_controllers(study: Any) -> dict[str, tuple[Any, Vehicle]]:
    """The study's [controller] as ``{"controller": (controller, vehicle)}`` (empty when it is passive or
    incomplete, e.g. left to the [design])."""
    cfg = study.config
    family, params = cfg["controller"]["family"], dict(cfg["controller"]["params"])
    if not cfg["controller"]["complete"] or family == "passive":
        return {}
    vehicle = study_setting(cfg, study.kind)[0]
    return {"controller": (_controller(family, params, vehicle), vehicle)}


def study_setting(cfg: dict[str, Any], kind: str = "quarter-car") -> tuple[Vehicle, Any, Any]:
    """(vehicle, scenario, evaluator) of a normalised vertical study config."""
    vehicle = vehicle_class(kind)(**{k: v for k, v in cfg["vehicle"].items() if v is not None})
    track = _values({k: v for k, v in cfg["track"].items() if v is not None})
    ev = evaluation_of(vehicle)
    scenario = ev.scenario(**track)
    return vehicle, scenario, ev.make(vehicle, scenario)


def vertical_scenario(cfg: dict[str, Any], kind: str = "quarter-car") -> tuple[Vehicle, Any]:
    """(vehicle, evaluator) of a normalised vertical study config."""
    vehicle, _, ev = study_setting(cfg, kind)
    return vehicle, ev


def _design(cfg: dict[str, Any], kind: str, quick: bool, seed: int) -> tuple[QuarterCarProblem, MultiStartResult]:
    d = cfg["design"]
    vehicle, scenario, ev = study_setting(cfg, kind)
    other = _other(kind)
    names = {v["name"] for v in d["variables"]}
    family = cfg["controller"]["family"]
    # the family's defaults made explicit (the Routh-Hurwitz slack needs c_t, w_fc and zeta in the params)
    values = FAMILIES[family].values({k: v for k, v in _values(cfg["controller"]["params"]).items()}
                                     | {n: 1.0 for n in names})
    fixed = {k: v for k, v in values.items() if k not in names}
    problem = QuarterCarProblem(
        family, tuple(Variable(v["name"], v["low"], v["high"], scale=v["scale"]) for v in d["variables"]),
        fixed, objective=d["objective"],
        constraints=tuple(Constraint(c["metric"], upper=c["upper"], lower=c["lower"]) for c in d["constraints"]),
        vehicle=vehicle, gradient=scenario.gradient_profile(), irregularity=scenario.irregularity(),
        band_hz=None if other else ev.band_hz, routh_hurwitz=d["routh_hurwitz"], scenario=scenario if other else None)
    n = min(d["n_starts"], QUICK_LIMITS["n_starts"]) if quick else d["n_starts"]
    return problem, problem.solve(n_starts=n, seed=seed, method=d["method"], map_fn=run_map())


def sweep_grid(variables: list[dict[str, Any]], quick: bool = False) -> dict[str, np.ndarray]:
    """Axis values of each sweep variable (``linear`` or ``log`` spacing; ``quick`` caps the count)."""
    axes = {}
    for v in variables:
        count = min(v["count"], QUICK_LIMITS["sweep_count"]) if quick else v["count"]
        space = np.geomspace if v["spacing"] == "log" else np.linspace
        axes[v["name"]] = space(v["start"], v["stop"], count)
    return axes


def evaluate_sweep(cfg: dict[str, Any], base: dict[str, Any], axes: dict[str, np.ndarray],
                   kind: str = "quarter-car") -> tuple[pd.DataFrame, str]:
    """Metrics over the full grid of ``axes`` around the controller parameters ``base``; (frame, method). The
    points go through the one chunked sweep evaluation (:func:`railtune.design.sweep.evaluate_points_columns`:
    bounded memory, the run's executor, a failing point costs only itself)."""
    family = cfg["controller"]["family"]
    vehicle, scenario, ev = study_setting(cfg, kind)
    names = list(axes)
    mesh = np.meshgrid(*axes.values(), indexing="ij")
    points = np.column_stack([g.ravel() for g in mesh])
    check_sweep_memory(len(points), len(names), len(_metrics(kind)) + 1, "sweep")
    fixed = {k: v for k, v in _values(base).items() if k not in axes}
    res = evaluate_points_columns(family, names, points, fixed, vehicle, scenario=scenario, map_fn=run_map())
    frame = pd.DataFrame({n: res[n] for n in names})
    for k in _metrics(kind):
        frame[k] = np.asarray(res[k], float).ravel()
    frame["stable"] = np.asarray(res["stable"], bool).ravel()
    settings = {k: v for k, v in fixed.items() if k in FAMILIES[family].settings}
    if _other(kind):
        batched = ev.scenario.weighting == "none" and ev.scenario.rq_band is None
        return frame, ("batched side-view kernel" if batched else "point-by-point assessment") + \
            f" ({type(ev).__name__}.assess_points)"
    method = batched_method(family, settings, ev.band_hz) if type(vehicle).__name__ == "QuarterCar" \
        else "point-by-point"
    return frame, f"{_METHODS[method]} (VerticalEvaluator.assess_points)"


def _assessment(cfg: dict[str, Any], kind: str, schemes: dict[str, tuple[Any, dict]]) -> pd.DataFrame:
    vehicle, ev = vertical_scenario(cfg, kind)
    passive = ev if _other(kind) else VerticalEvaluator(vehicle, ev.gradient, ev.irregularity, None)
    rows = []
    for name, (ctrl, params) in schemes.items():
        m = (ev if ctrl is not None else passive).assess(ctrl).as_dict()
        family = "passive" if ctrl is None else cfg["controller"]["family"]
        rows.append({"scheme": name, "family": family, "parameters": describe(params),
                     **{k: (np.nan if m[k] is None else float(m[k])) for k in _metrics(kind)},
                     "stable": bool(m["stable"])})
    return pd.DataFrame(rows)


def _sweep_figure(frame: pd.DataFrame, names: list[str], metric: str, limit: float | None, path: Path) -> Path | None:
    with style():
        if len(names) == 1:
            fig, axes = new_figure(2, 2, figsize=(7.0, 5.0))
            for ax, k in zip(np.ravel(axes), _FIGURE_METRICS):
                ax.plot(frame[names[0]], frame[k], marker=".")
                ax.set_xlabel(names[0])
                ax.set_ylabel(k)
                if k == "max_deflection_mm" and limit is not None:
                    ax.axhline(limit, color="#cc4125", linestyle="--", linewidth=1.0)
        elif len(names) == 2:
            x, y = (np.unique(frame[n].to_numpy()) for n in names)
            if x.size < 2 or y.size < 2:
                return None
            z = frame[metric].to_numpy(float).reshape(x.size, y.size).T
            fig, ax = new_figure()
            finite = np.isfinite(z)
            if finite.sum() >= 2 and np.nanmax(z) > np.nanmin(z):
                cs = ax.contourf(x, y, np.ma.masked_invalid(z), levels=12)
                fig.colorbar(cs, ax=ax, label=metric)
            regions: dict = {"unstable": ~frame["stable"].to_numpy(bool).reshape(x.size, y.size).T}
            if limit is not None:
                d = frame["max_deflection_mm"].to_numpy(float).reshape(x.size, y.size).T
                regions["infeasible"] = (d, limit)           # hatched up to its isoline
            mark_regions(ax, x, y, regions, {"infeasible": f"max deflection > {limit:g} mm"})
            ax.set_xlabel(names[0])
            ax.set_ylabel(names[1])
            ax.set_title(metric)
        else:
            return None
        return save_figure(fig, path)


def _robustness_figure(frame: pd.DataFrame, limit: float, path: Path) -> Path:
    with style():
        fig, ax = new_figure()
        for scheme, part in frame.groupby("scheme", sort=False):
            ax.scatter(part["max_deflection_mm"], part["ride_quality_pct_g"], s=10, label=str(scheme))
        ax.axvline(limit, color="#cc4125", linestyle="--", linewidth=1.0)
        ax.set_xlabel("max deflection [mm]")
        ax.set_ylabel("ride quality [%g]")
        ax.legend()
        return save_figure(fig, path)


def _limit(cfg: dict[str, Any]) -> float | None:
    for c in (cfg.get("design") or {}).get("constraints", []):
        if c["metric"].startswith("max_deflection") and c["upper"] is not None:
            return c["upper"]
    return (cfg.get("robustness") or {}).get("limit_mm", 60.0)


def _robust_section(cfg: dict[str, Any], kind: str, study: Any, tmp: Path, quick: bool,
                    schemes: dict, base: dict, found: dict) -> Section:
    """[[design.goals]] over [design.models] (and a [design.pareto] front): :mod:`railtune.studies.files.robust_run`."""
    d, out, family = cfg["design"], cfg["outputs"], cfg["controller"]["family"]
    names = {v["name"] for v in d["variables"]}
    fixed = {k: v for k, v in _values(cfg["controller"]["params"]).items() if k not in names}
    point = {k: v for k, v in cfg["vehicle"].items() if v is not None} | _values(
        {k: v for k, v in cfg["track"].items() if v is not None})
    problem, result = solve_robust(kind, d, point, fixed, family, study.name, study.seed, quick)
    if result.best is not None:
        best = result.params
        schemes["design"] = (result.controller, best)
        base.update(best)
    others = {n: c for n, (c, _) in schemes.items() if c is not None}
    return Section("Robust design", robust_blocks(problem, result, d, others, tmp, out["tables"], out["figures"],
                                                 study.seed, quick, found))


def _design_section(cfg: dict[str, Any], kind: str, study: Any, tmp: Path, quick: bool,
                    schemes: dict, base: dict, found: dict) -> Section:
    """The design's section; ``found`` receives what the verdict needs (best objective, a robust design's goals)."""
    if cfg["design"]["goals"]:
        return _robust_section(cfg, kind, study, tmp, quick, schemes, base, found)
    family, tables = cfg["controller"]["family"], cfg["outputs"]["tables"]
    problem, result = _design(cfg, kind, quick, study.seed)
    blocks: list = []
    if result.best is not None:
        best = problem.params(result.best.x)
        schemes["design"] = (_controller(family, best, problem.vehicle), best)
        base.update(best)
        found.update(best_objective=result.best.objective, metrics=result.best.metrics)
        blocks.append(KeyValueBlock({"objective": cfg["design"]["objective"], "best objective": result.best.objective,
                                     **{f"x.{n}": float(x) for n, x in zip(problem.names, result.best.x)},
                                     "feasible optima": f"{result.n_feasible} of {len(result.optima)}",
                                     "seed": result.seed, "method": result.method}, "best feasible design"))
    else:
        blocks.append(Paragraph("No start ended at a feasible design: no 'design' scheme is evaluated."))
    optima = results_frame(result)
    blocks.append(TableBlock(optima, "every local optimum (tables/optima.csv)", float_format=".6g"))
    if "design" in tables and result.best is not None:
        write_frame(pd.DataFrame([{"variable": v.name, "low": v.low, "high": v.high, "value": float(x)}
                                  for v, x in zip(problem.variables, result.best.x)]), tmp / "tables" / "design.csv")
    if "optima" in tables:
        write_frame(optima, tmp / "tables" / "optima.csv")
    return Section("Design", blocks)


def _sweep_section(cfg: dict[str, Any], kind: str, tmp: Path, quick: bool, base: dict) -> Section:
    tables, figures = cfg["outputs"]["tables"], cfg["outputs"]["figures"]
    axes = sweep_grid(cfg["sweep"]["variables"], quick)
    frame, method = evaluate_sweep(cfg, base, axes, kind)
    if "sweep" in tables:
        write_frame(frame, tmp / "tables" / "sweep.csv")
    blocks = [Paragraph(f"{frame.shape[0]} points over {', '.join(axes)}, evaluated with the {method}; other "
                        f"parameters: {describe({k: v for k, v in base.items() if k not in axes})}.")]
    metric = (cfg["design"] or {}).get("objective", "ride_quality_pct_g")
    if "sweep" in figures:
        png = _sweep_figure(frame, list(axes), metric, _limit(cfg), tmp / "figures" / "sweep.png")
        if png is not None:
            blocks.append(FigureBlock(png, f"sweep over {', '.join(axes)}"))
    shown = frame.head(_TABLE_ROWS_SHOWN)
    blocks.append(TableBlock(shown, f"first {len(shown)} of {frame.shape[0]} points (tables/sweep.csv)",
                             float_format=".5g"))
    return Section("Sweep", blocks)


def perturbed_parameters(cfg: dict[str, Any]) -> tuple[str, ...]:
    """The two vehicle parameters ``[robustness]`` perturbs: its ``parameters``, else body mass and secondary
    stiffness (``m``/``m_c`` and ``k_s``), else the first two of ``[vehicle]``."""
    r = cfg.get("robustness") or {}
    pairs = [pair for pair in (("m", "k_s"), ("m_c", "k_s")) if all(k in cfg["vehicle"] for k in pair)]
    return tuple(r.get("parameters") or (pairs[0] if pairs else list(cfg["vehicle"])[:2]))


def _robustness_section(cfg: dict[str, Any], kind: str, study: Any, tmp: Path, quick: bool,
                        schemes: dict) -> Section:
    tables, figures = cfg["outputs"]["tables"], cfg["outputs"]["figures"]
    r = cfg["robustness"]
    n = min(r["plants"], QUICK_LIMITS["plants"]) if quick else r["plants"]
    vehicle, scenario, ev = study_setting(cfg, kind)
    names = perturbed_parameters(cfg)
    vehicles = perturbed_vehicles(vehicle, names, n, r["spread"], study.seed, r["sampling"])
    ctrls = {k: c for k, (c, _) in schemes.items() if k != "passive"}
    if _other(kind):
        frame = plant_monte_carlo(ctrls, vehicles, columns=names, scenario=scenario, map_fn=run_map())
    else:
        frame = plant_monte_carlo(ctrls, vehicles, ev.gradient, ev.irregularity, columns=names, map_fn=run_map())
    within = count_within(frame, r["limit_mm"])
    summary = pd.DataFrame([{"scheme": s, "plants": int((frame["scheme"] == s).sum()),
                             "stable": int(frame.loc[frame["scheme"] == s, "stable"].astype(bool).sum()),
                             f"within {r['limit_mm']:g} mm": within.get(s, 0),
                             "max deflection max [mm]": frame.loc[frame["scheme"] == s, "max_deflection_mm"].max(),
                             "ride quality max [%g]": frame.loc[frame["scheme"] == s, "ride_quality_pct_g"].max()}
                            for s in ctrls])
    if "robustness" in tables:
        write_frame(frame, tmp / "tables" / "robustness.csv")
        write_frame(summary, tmp / "tables" / "robustness_summary.csv")
    blocks = [Paragraph(f"The nominal vehicle and {n} perturbations of ({', '.join(names)}) within "
                        f"±{100 * r['spread']:g} % ({r['sampling']} sampling, seed {study.seed}); every scheme on "
                        "every plant."),
              TableBlock(summary, "tables/robustness_summary.csv", float_format=".5g")]
    if "robustness" in figures:
        blocks.append(FigureBlock(_robustness_figure(frame, r["limit_mm"], tmp / "figures" / "robustness.png"),
                                  "ride quality vs max deflection on the perturbed plants"))
    return Section("Robustness", blocks)


def run_vertical(study: Any, tmp: Path, quick: bool) -> list[Section]:
    """Compute and write everything the study asks for into ``tmp``; return the report sections."""
    cfg, kind = study.config, study.kind
    family, params = cfg["controller"]["family"], dict(cfg["controller"]["params"])
    sections = [Section("Vehicle and inputs", [KeyValueBlock(
        {**{f"vehicle.{k}": v for k, v in cfg["vehicle"].items()}, **{f"track.{k}": v for k, v in cfg["track"].items()},
         "controller.family": family, "controller parameters": describe(params) or "(none)"}, "")])]
    schemes: dict[str, tuple[Any, dict]] = {"passive": (None, {})}
    if cfg["controller"]["complete"] and family != "passive":
        schemes["controller"] = (_controller(family, params, study_setting(cfg, kind)[0]), params)
    base = dict(params)
    found: dict[str, Any] = {}
    if cfg["design"] is not None:
        sections.append(_design_section(cfg, kind, study, tmp, quick, schemes, base, found))
    assessment = _assessment(cfg, kind, schemes)
    if cfg["design"] is not None:
        sections.insert(0, design_verdict(cfg["design"], assessment, "scheme", **found))
    if "assessment" in cfg["outputs"]["tables"]:
        write_frame(assessment, tmp / "tables" / "assessment.csv")
    sections.append(Section("Assessment", [TableBlock(assessment, "tables/assessment.csv", float_format=".5g")]))
    if cfg.get("implementation") is not None:
        _, ev = vertical_scenario(cfg, kind)
        evaluation = evaluation_of(vehicle_class(kind)).name
        frame = implementation_frame(cfg["implementation"], {n: c for n, (c, _) in schemes.items()}, evaluation, ev)
        if "implementation" in cfg["outputs"]["tables"]:
            write_frame(frame, tmp / "tables" / "implementation.csv")
        sections.append(implementation_section(frame, cfg["implementation"], evaluation))
    if cfg["sweep"] is not None:
        sections.append(_sweep_section(cfg, kind, tmp, quick, base))
    if cfg["robustness"] is not None:
        sections.append(_robustness_section(cfg, kind, study, tmp, quick, schemes))
    if cfg.get("comparison") is not None:
        vehicle, scenario, ev = study_setting(cfg, kind)
        sections.append(model_checks_section(vehicle))
        sections.append(comparison_section(cfg, vehicle, scenario, ev, study, tmp, quick))
    return sections
