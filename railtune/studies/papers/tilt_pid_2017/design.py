"""tilt-pid-2017 §4–5 re-done, the computations: Table 4 by constrained optimisation, the data of the
robustness Tables 8–9 and Figs 14–15, and a fractional-order PID.

Entry point (called by the study runner): :func:`compute_design_study` — all the numbers: the eight
Table 3 problems solved on our model (:data:`railtune.design.tilt.CF_PROBLEMS`), the same problems with the
rqd bound *calibrated* to the exact spectral degradation of the paper's own controller, the
plant-perturbation and controller-fragility frames of the paper's controllers, the compensated open loops
of Fig. 14, and the FO-PID outcome. The scorecards are :mod:`.design_tables` (conventions and statuses
there), the figures :func:`.figures.figure14` and :func:`.figures.figure15`.

The robustness assessments use Table 5's curving scenario (θ̈0 kept, corners rounded over
``TABLE5_CORNER_ROUNDING_M``); the CF design problems keep the optimiser's (sharp corners, no θ̈0).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import pandas as pd

from railtune.controllers.pid import PID
from railtune.design.fopid import compare_fopid_pid, solve_fopid
from railtune.design.tilt import CF_PROBLEMS, TiltDesignResult, cf_problem
from railtune.models.tilt import TiltEndView
from railtune.robustness.tilt import compensated_open_loops, controller_fragility, plant_robustness
from railtune.studies.papers.tilt_pid_2017.config import StudyConfig
from railtune.studies.papers.tilt_pid_2017.data import TABLE4_CONTROLLERS
from railtune.track.curve import CurveProfile

__all__ = ["ROBUSTNESS_CONTROLLERS", "FRAGILITY_CONTROLLERS", "paper_pid", "solve_designs", "robustness_data",
           "fopid_outcome", "compute_design_study"]

#: Column names of Tables 8–9 → Table 4 names.
ROBUSTNESS_CONTROLLERS: dict[str, str] = {"Z-N Detuned": "Z-N PID (De-tuned)", "CF3": "CF3", "CF6": "CF6",
                                          "CF7": "CF7", "CF8": "CF8"}
#: Controllers of Fig. 15 (CF3 is left out in the paper, §5.2.2).
FRAGILITY_CONTROLLERS: tuple[str, ...] = ("Z-N Detuned", "CF6", "CF7", "CF8")


_RQD_KEY = "ride_quality_degradation_pct"


def paper_pid(name: str) -> PID:
    """A Table 4 controller read from its printed coefficients (:meth:`PID.from_transfer_function`)."""
    return PID.from_transfer_function(*TABLE4_CONTROLLERS[name])


def _settings(quick: bool) -> dict[str, Any]:
    return {"n_starts": 3 if quick else 10, "quick": quick}


# ====================================================================== computations
def solve_designs(quick: bool, seed: int, map_fn: Callable | None = None,
                  problems: Sequence[str] | None = None) -> dict[str, Any]:
    """The eight Table 3 problems on our model (or the subset ``problems``), and the rqd-calibrated
    variants of CF3, CF5–CF8.

    Returns ``{"cf": {name: TiltDesignResult}, "calibrated": {name: TiltDesignResult},
    "calibration_rqd": {name: exact rqd of the paper's controller [%]}, "elapsed_s": {...}}``.
    """
    st = _settings(quick)
    out: dict[str, Any] = {"cf": {}, "calibrated": {}, "calibration_rqd": {}, "elapsed_s": {}}
    chosen = {k: v for k, v in CF_PROBLEMS.items() if problems is None or k in problems}
    for name, pb in chosen.items():
        out["cf"][name] = pb.solve(seed=seed, map_fn=map_fn, **st)
        out["elapsed_s"][name] = out["cf"][name].elapsed_s
    ev = CF_PROBLEMS["CF1"].evaluator()
    for name, pb in chosen.items():
        if not any(c.metric == _RQD_KEY for c in pb.constraints):
            continue
        lim = ev.metrics(paper_pid(name), ("rq",))[_RQD_KEY]
        out["calibration_rqd"][name] = lim
        cal = cf_problem(name, rqd_limit=lim, name=f"{name} (rqd <= {lim:.2f} %)")
        out["calibrated"][name] = cal.solve(seed=seed, map_fn=map_fn, **st)
        out["elapsed_s"][name + " calibrated"] = out["calibrated"][name].elapsed_s
    return out


def _scenario(vehicle: TiltEndView | None, curve: CurveProfile | None) -> tuple[TiltEndView, CurveProfile]:
    """The curving scenario of the assessments: Table 5's (θ̈0 kept, corners rounded) unless given."""
    cfg = StudyConfig()
    return (cfg.vehicle if vehicle is None else vehicle), (cfg.curve if curve is None else curve)


def robustness_data(designs: Mapping[str, TiltDesignResult] | None = None, vehicle: TiltEndView | None = None,
                    curve: CurveProfile | None = None) -> dict[str, pd.DataFrame]:
    """Tables 8–9 and Figs 14–15 data for the paper's controllers (and our re-optimised ones if given).

    Keys: ``plants`` (tidy plant × controller frame), ``fragility`` (controller × CP0–CP4),
    ``open_loops`` (Fig. 14), and with ``designs`` also ``plants_ours`` / ``fragility_ours`` for our
    CF3, CF6, CF7, CF8 designs. ``vehicle`` (nominal) and ``curve`` default to Table 5's scenario
    (:class:`railtune.studies.papers.tilt_pid_2017.config.StudyConfig`), so Table 9's P_CT is computed as Table 5's is.
    """
    vehicle, curve = _scenario(vehicle, curve)
    paper = {col: paper_pid(name) for col, name in ROBUSTNESS_CONTROLLERS.items()}
    out = {"plants": plant_robustness(paper, base=vehicle, curve=curve),
           "fragility": controller_fragility({k: paper[k] for k in FRAGILITY_CONTROLLERS}, vehicle=vehicle,
                                             curve=curve),
           "open_loops": compensated_open_loops({k: paper[k] for k in FRAGILITY_CONTROLLERS})}
    if designs:
        ours = {f"{k} (ours)": designs[k].controller for k in ("CF3", "CF6", "CF7", "CF8")
                if k in designs and designs[k].best is not None}
        if ours:
            out["plants_ours"] = plant_robustness(ours, base=vehicle, curve=curve)
            out["fragility_ours"] = controller_fragility({k: v for k, v in ours.items() if "CF3" not in k},
                                                         vehicle=vehicle, curve=curve)
    return out


def fopid_outcome(quick: bool, seed: int, designs: Mapping[str, TiltDesignResult],
                  map_fn: Callable | None = None, vehicle: TiltEndView | None = None,
                  curve: CurveProfile | None = None) -> dict[str, Any]:
    """FO-PID (PI^λ D^μ) under the CF7 and CF8 constraints, started from our PID optima; the comparison
    with those PID designs (:func:`railtune.design.fopid.compare_fopid_pid`) and the FO-PID's robustness
    on P0–P4 (tidy frame ``plants``)."""
    out: dict[str, Any] = {}
    ctrls = {}
    for cf in ("CF7", "CF8"):
        pid = designs.get(cf)
        if pid is None or pid.best is None:
            out[cf] = {"error": "no feasible PID design to start from"}
            continue
        fo = solve_fopid(cf, pid.params, n_starts=1 if quick else 4, seed=seed, quick=quick, map_fn=map_fn)
        cmp = compare_fopid_pid(fo, pid)
        cmp["result"] = fo
        out[cf] = cmp
        if fo.best is not None:
            ctrls[f"FO-PID {cf}"] = fo.controller
    if ctrls:
        vehicle, curve = _scenario(vehicle, curve)
        out["plants"] = plant_robustness(ctrls, base=vehicle, curve=curve)
    return out


def compute_design_study(quick: bool, seed: int, map_fn: Callable | None = None, fopid: bool = True,
                         problems: Sequence[str] | None = None, vehicle: TiltEndView | None = None,
                         curve: CurveProfile | None = None) -> dict[str, Any]:
    """Everything :func:`design_tables` and the figures need (see the module docstring), with timings.
    ``problems`` restricts the CF problems solved (default all eight). ``vehicle``/``curve``: the scenario
    of the robustness assessments (default Table 5's); the CF problems keep their own (eq. (6) loop,
    sharp-cornered curve without θ̈0, as the optimiser's cached evaluator is built)."""
    t0 = time.perf_counter()
    data: dict[str, Any] = {"quick": quick, "seed": seed}
    data["designs"] = solve_designs(quick, seed, map_fn, problems)
    t1 = time.perf_counter()
    veh, cur = _scenario(vehicle, curve)
    data["scenario"] = {"include_theta0_ddot": bool(veh.include_theta0_ddot),
                        "corner_rounding_m": float(cur.corner_rounding_m)}
    data["robustness"] = robustness_data(data["designs"]["cf"], veh, cur)
    t2 = time.perf_counter()
    data["fopid"] = fopid_outcome(quick, seed, data["designs"]["cf"], map_fn, vehicle, curve) if fopid else {}
    t3 = time.perf_counter()
    data["timings_s"] = {"designs": t1 - t0, "robustness": t2 - t1, "fopid": t3 - t2, "total": t3 - t0}
    return data
