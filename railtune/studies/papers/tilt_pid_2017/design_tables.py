"""Scorecards of the tilt-pid-2017 design study: "Table 4", "CF designs", "Table 8", "Table 9".

:func:`design_tables` builds them from the data of :func:`.design.compute_design_study`.

Conventions and honest statuses
-------------------------------
* The rqd ≤ 7.5 % constraint is evaluated on the exact spectral ride quality, which is 1.5–2× the paper's
  single-realisation degradation (``shared/reference/comfort-and-track.md``): the paper's CF3, CF5–CF8
  controllers have exact degradations 11–16 %, so they are *infeasible* for our CF3, CF5–CF8 and the
  re-optimised gains are necessarily different → ``unreproducible`` rows with the reason. The
  *calibrated* problems replace 7.5 % by the exact degradation of the paper's controller (the paper's
  controller is then feasible), and these gains are compared with :data:`GAIN_RTOL`.
* :data:`GAIN_RTOL` = 5 %: the Table 4 coefficients are printed to 4 significant figures (≤ 0.05 % on the
  gains) and the loop metrics of the printed controllers are reproduced within GM ±0.1 dB (≈ 1.2 %) and
  ‖S‖∞ ±3 % (``tilt-design-plant.md``); at an optimum pinned by those constraints the gains move by a
  similar relative amount, so 5 % leaves margin for the optimisers' tolerances. Gains further away are a
  real design difference (usually because the objective — ITAE weighted by the unprinted track layout, or
  P_CT whose CF values our model reproduces only within ±14 % — differs).
* Table 8: the stability pattern is compared exactly; degradations are single-run numbers in the paper
  (``unreproducible`` in absolute value), their *change from P0* on the same plant is compared with
  :data:`TABLE8_CHANGE_TOL` = 3 points (the lower end of the single-run s.d. of 3–15 points).
* Table 9: P_CT standing on Table 5's curving scenario (θ̈0 kept, corners rounded over
  ``TABLE5_CORNER_ROUNDING_M``, identified on Table 5 only), compared with Table 5's rule (Z-N 5 %, CF 10 %
  of the paper value + half a printed unit), with the change from P0 in the note. On the sharp-cornered
  curve without θ̈0 the cells are ``unreproducible`` (errors up to 25 %). The robustness assessments use
  this scenario; the CF design problems keep the optimiser's (sharp corners, no θ̈0).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import pandas as pd

from railtune.controllers.pid import PID
from railtune.design.tilt import CF_TABLE3, TiltDesignResult, zn_start
from railtune.report.scorecard import Scorecard, ScoreRow, compare, printed_tolerance
from railtune.robustness.tilt import PLANT_IDS
from railtune.studies.papers.tilt_pid_2017.data import TABLE8_PAPER, TABLE9_PAPER
from railtune.studies.papers.tilt_pid_2017.design import (
    _RQD_KEY,
    ROBUSTNESS_CONTROLLERS,
    compute_design_study,
    paper_pid,
)
from railtune.studies.papers.tilt_pid_2017.independent import independent_constraint_metrics
from railtune.studies.papers.tilt_pid_2017.tables import TABLE5_REL_TOL

__all__ = ["GAIN_RTOL", "TABLE8_CHANGE_TOL", "TABLE9_REASONS", "design_tables"]

GAIN_RTOL = 0.05
TABLE8_CHANGE_TOL = 3.0
_CHECK_RTOL = 1e-4          # independent constraint check: relative slack allowed (grid/quadrature round-off)


#: Why Table 9 cells may miss Table 5's rule (appended to the notes of a plant's rows).
TABLE9_REASONS: dict[str, str] = {
    "P4": ("; P4 (body mass +20 %, secondary stiffness -30 %, damping +20 %): ours is 8-12 % above the paper for "
           "every controller, a systematic offset of this plant case, not of the controllers (which stiffnesses "
           "and dampers the paper's factors apply to is a reading: tilt-vehicle-parameters.md)"),
}



# ====================================================================== scorecards
def _gain_rows(table: str, row: str, ours: Mapping[str, float] | None, paper: PID, status_note: str | None,
               extra: str = "") -> list[ScoreRow]:
    rows = []
    for q, unit in (("kp", "-"), ("ti", "s"), ("td", "s")):
        p = float(getattr(paper, q))
        o = None if ours is None else float(ours[q])
        if status_note is not None:
            rows.append(compare(table, row, q, unit, p, o, None, note=status_note, status="unreproducible"))
        else:
            dev = "" if o is None else f"; deviation {100 * (o / p - 1):+.1f} %"
            rows.append(compare(table, row, q, unit, p, o, GAIN_RTOL * abs(p),
                                note=f"relative tolerance {100 * GAIN_RTOL:g} %{dev}{extra}"))
    return rows


def _obj_note(res: TiltDesignResult, paper_m: Mapping[str, float] | None) -> str:
    pb = res.problem
    if res.best is None:
        return "no feasible design found"
    o = res.best.objective
    if paper_m is None:
        return f"{pb.objective}: ours {o:.5g}; paper's controller unstable on our model"
    return f"{pb.objective}: ours {o:.5g} vs paper's controller on our model {paper_m[pb.objective]:.5g}"


def _table4(data: Mapping[str, Any]) -> Scorecard:
    des = data["designs"]
    rows: list[ScoreRow] = []
    zn = {"Z-N PID (Original)": zn_start(variant="original"), "Z-N PID (De-tuned)": zn_start(variant="detuned")}
    for name, ours in zn.items():
        p = paper_pid(name)
        for q, unit in (("kp", "-"), ("ti", "s"), ("td", "s")):
            rows.append(compare("Table 4", name, q, unit, getattr(p, q), getattr(ours, q), 0.01 * abs(getattr(p, q)),
                                note="Z-N rules on the ultimate gain of eq. (6); 1 % (the paper rounds k_u, T_u)"))
    for name, res in des["cf"].items():
        pb = res.problem
        p = paper_pid(name)
        paper_m = pb.metrics([getattr(p, v.target) for v in pb.variables])
        f, c = CF_TABLE3[name]
        label = f"{name} ({f}; {c})"
        has_rqd = any(cc.metric == _RQD_KEY for cc in pb.constraints)
        if has_rqd:
            rqd_p = "unstable" if paper_m is None else f"{paper_m[_RQD_KEY]:.2f} %"
            why = (f"rqd <= 7.5 % on the exact spectral convention is stricter than the paper's single-run one "
                   f"(the paper's controller has exact rqd {rqd_p}, infeasible here); "
                   + _obj_note(res, paper_m))
            rows += _gain_rows("Table 4", label, res.params, p, why)
            cal = des["calibrated"].get(name)
            lim = des["calibration_rqd"].get(name)
            if cal is not None:
                lab = f"{name} calibrated (rqd <= {lim:.2f} %, the paper controller's exact rqd)"
                if cal.best is None:
                    rows += _gain_rows("Table 4", lab, None, p, "no feasible design found by the multi-start")
                else:
                    rows += _gain_rows("Table 4", lab, cal.params, p, None, extra="; " + _obj_note(cal, paper_m))
        else:
            rows += _gain_rows("Table 4", label, res.params, p, None, extra="; " + _obj_note(res, paper_m))
    return Scorecard(rows)


def _independent(controller: Any) -> dict[str, float] | None:
    """Constraint metrics of ``controller`` by python-control and SciPy alone (:mod:`.independent`), not by
    railtune's evaluator (which the design and ``assess`` share); ``None`` when the closed loop is unstable."""
    m = independent_constraint_metrics(controller)
    if not m["closed_loop_stable"]:
        return None
    return {k: float(v) for k, v in m.items()}


def _cf_designs(data: Mapping[str, Any]) -> Scorecard:
    rows: list[ScoreRow] = []
    for name, res in data["designs"]["cf"].items():
        pb = res.problem
        tab = "CF designs"
        if res.best is None:
            rows.append(compare(tab, name, "feasible design found", "-", 1.0, 0.0, 0.0,
                                note="no start ended feasible"))
            continue
        ind = _independent(res.controller)
        if ind is None:
            rows.append(compare(tab, name, "closed loop stable (assess_tilt)", "-", 1.0, 0.0, 0.0,
                                note="design unstable on the independent check (python-control)"))
            continue
        for c in pb.constraints:
            v = ind[c.metric]
            ok = c.slack(v) >= -_CHECK_RTOL * max(1.0, abs(v))
            bound = f">= {c.lower:g}" if c.lower is not None else f"<= {c.upper:g}"
            rows.append(compare(tab, name, f"{c.metric} {bound} satisfied (1 = yes)", "-", 1.0, float(ok), 0.0,
                                note=f"independent value {v:.6g} (python-control + SciPy, not railtune's evaluator); "
                                     f"relative slack allowance {_CHECK_RTOL:g}"))
        p = paper_pid(name)
        xp = [getattr(p, v.target) for v in pb.variables]
        pm = pb.metrics(xp)
        ours = res.best.objective
        if pm is None:
            rows.append(compare(tab, name, f"{pb.objective} no worse than paper's controller", "-", None, ours, None,
                                status="unreproducible", note="the paper's controller is unstable on our model"))
            continue
        viol = [f"{c.metric} {pm[c.metric]:.4g}" for c in pb.constraints if c.slack(pm[c.metric]) < -_CHECK_RTOL
                * max(1.0, abs(pm[c.metric]))]
        if viol:
            rows.append(compare(tab, name, f"{pb.objective} no worse than paper's controller", "-",
                                pm[pb.objective], ours, None, status="unreproducible",
                                note="the paper's controller violates our constraints (" + ", ".join(viol)
                                     + "), so it is not a feasible competitor; paper = its objective on our model"))
        else:
            better = ours <= pm[pb.objective] * (1.0 + 1e-6)
            rows.append(compare(tab, name, f"{pb.objective} no worse than paper's controller (1 = yes)", "-", 1.0,
                                float(better), 0.0,
                                note=f"ours {ours:.6g} vs paper's controller on our model {pm[pb.objective]:.6g}"))
    return Scorecard(rows)


def _robustness_rows(table: str, df: pd.DataFrame, paper: Mapping[str, Mapping[str, float | None]], key: str,
                     unit: str, change_tol: float | None, scenario: Mapping[str, Any] | None = None
                     ) -> list[ScoreRow]:
    rows: list[ScoreRow] = []
    scenario = scenario or {}
    table5_scenario = bool(scenario.get("include_theta0_ddot")) and scenario.get("corner_rounding_m", 0.0) > 0
    cell = {(r.plant, r.controller): r for r in df.itertuples(index=False)}
    for pid in PLANT_IDS:
        for col in ROBUSTNESS_CONTROLLERS:
            r = cell[(pid, col)]
            pv = paper[pid][col]
            p_stable = pv is not None
            rows.append(compare(table, f"{pid} / {col}", "closed loop stable (1 = yes)", "-", float(p_stable),
                                float(r.stable), 0.0, note="paper 'Unstable' = 0"
                                + ("; P3 verdicts lie within ~10 % of the stability boundary" if pid == "P3" else "")))
            if not (p_stable and r.stable):
                continue
            ours = float(getattr(r, key))
            base_p = paper["P0"][col]
            base_o = float(getattr(cell[("P0", col)], key))
            dp, do = (pv - base_p), (ours - base_o)
            if table == "Table 8":
                rows.append(compare(table, f"{pid} / {col}", key, unit, pv, ours, None, status="unreproducible",
                                    note="paper: one 1200 m realisation (exact spectral values are 1.5-2x; "
                                         "comfort-and-track.md)"))
                if pid != "P0" and change_tol is not None:
                    rows.append(compare(table, f"{pid} / {col}", key + " change from P0", unit, dp, do, change_tol,
                                        note=f"tolerance {change_tol:g} points (lower end of the single-run s.d.)"))
            else:
                trend = "" if pid == "P0" else (f"; change from P0: paper {dp:+.2f}, ours {do:+.2f} (trend "
                                                 f"{'agrees' if np.sign(dp) == np.sign(do) else 'disagrees'})")
                dev = f"; deviation {100 * (ours / pv - 1):+.1f} %"
                if table5_scenario:
                    # the same quantity on the same scenario as Table 5: Table 5's rule, fixed before comparing
                    rel = TABLE5_REL_TOL["zn" if col.startswith("Z-N") else "cf"]
                    note = (f"Table 5's rule: {100 * rel:g} % of the paper value + half a printed unit; curve "
                            f"with theta0_ddot kept, corners rounded over {scenario['corner_rounding_m']:g} m "
                            f"(identified on Table 5, not on this table)" + dev + trend
                            + (TABLE9_REASONS.get(pid, "")))
                    rows.append(compare(table, f"{pid} / {col}", key, unit, pv, ours,
                                        rel * abs(pv) + printed_tolerance(repr(float(pv))), note=note))
                else:
                    rows.append(compare(table, f"{pid} / {col}", key, unit, pv, ours, None, status="unreproducible",
                                        note="P_CT is known not to reproduce on the sharp-cornered curve without "
                                             "theta0_ddot (Table 5's scenario reproduces it)" + dev + trend))
    return rows


def design_tables(quick: bool, seed: int, data: Mapping[str, Any] | None = None,
                  map_fn: Callable | None = None) -> dict[str, Scorecard]:
    """Scorecards "Table 4", "CF designs", "Table 8", "Table 9" (module docstring). ``data`` from
    :func:`compute_design_study` is reused when given, else computed (without the FO-PID stage)."""
    if data is None:
        data = compute_design_study(quick, seed, map_fn=map_fn, fopid=False)
    df = data["robustness"]["plants"]
    return {
        "Table 4": _table4(data),
        "CF designs": _cf_designs(data),
        "Table 8": Scorecard(_robustness_rows("Table 8", df, TABLE8_PAPER, _RQD_KEY, "%", TABLE8_CHANGE_TOL)),
        "Table 9": Scorecard(_robustness_rows("Table 9", df, TABLE9_PAPER, "pct_standing", "% of passengers", None,
                                              data.get("scenario"))),
    }
