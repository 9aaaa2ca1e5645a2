"""Beyond the paper: one PID (and one FO-PID) tuned robustly over P0–P4 × {45, 58, 65} m/s (issue 15).

The paper tunes CF1–CF8 on the nominal plant and checks them on the perturbed plants P1–P4 afterwards (Tables
8–9). Here the goals hold on every model while tuning (:mod:`railtune.design.robust`): minimise the worst-case
P_CT (standing) over the 15 models subject to GM ≥ 1.45 (absolute), PM ≥ 45°, ‖S‖∞ ≤ 2 and ride-quality
degradation ≤ 7.5 % (the exact spectral convention) on every model — through the same goal and model-set layer
a study file's ``[[design.goals]]`` and ``[design.models]`` use. The printed CF7 and CF8 are then assessed on the
same 15 models: which stay stable, which meet the goals (a Table 9-style table), and how much nominal P_CT the
robust design gives up against CF7. The scenario is the CF problems' (the spec layer's default tilt point:
sharp-cornered curve, no θ̈₀ terms), each model at its own speed.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pandas as pd

from railtune.report import KeyValueBlock, Paragraph, Section, TableBlock
from railtune.spec.robust import robust_problem
from railtune.studies.papers.tilt_pid_2017.design import paper_pid

__all__ = ["GOALS", "MODELS", "PID_BOX", "FOPID_BOX", "robust_data", "robust_section", "pct_table"]

GOALS = ({"metric": "pct_standing", "kind": "soft"}, {"metric": "gain_margin", "lower": 1.45},
         {"metric": "phase_margin_deg", "lower": 45.0}, {"metric": "sensitivity_peak", "upper": 2.0},
         {"metric": "ride_quality_degradation_pct", "upper": 7.5})
MODELS = {"plant": ["P0", "P1", "P2", "P3", "P4"], "speed": [45.0, 58.0, 65.0]}
PID_BOX = ({"name": "kp", "low": 0.02, "high": 2.0}, {"name": "ti", "low": 0.02, "high": 10.0},
           {"name": "td", "low": 0.005, "high": 2.0})
FOPID_BOX = (*PID_BOX, {"name": "lam", "low": 0.5, "high": 1.5}, {"name": "mu", "low": 0.2, "high": 1.5})
NOMINAL = "plant=P0 speed=58"


def robust_data(quick: bool, seed: int, map_fn: Callable | None = None) -> dict[str, Any]:
    """The robust PID (2 starts; quick: 1) and FO-PID (started from the PID with λ = μ = 1 and draws ±30 % around
    it; left out when quick), and every controller's verdicts on the 15 models."""
    pid_pb = robust_problem("tilt", "pid", PID_BOX, GOALS, MODELS, fixed={"N": 1000.0}, name="robust PID")
    pid = pid_pb.solve(n_starts=1 if quick else 2, seed=seed, map_fn=map_fn, quick=quick)
    out: dict[str, Any] = {"problem": pid_pb, "pid": pid, "fopid": None}
    controllers = {"CF7": paper_pid("CF7"), "CF8": paper_pid("CF8")}
    if pid.best is not None:
        controllers["robust PID"] = pid.controller
        if not quick:
            p = pid.params
            fo_pb = robust_problem("tilt", "fopid", FOPID_BOX, GOALS, MODELS, fixed={"N": 1000.0},
                                   x0=(p["kp"], p["ti"], p["td"], 1.0, 1.0), name="robust FO-PID")
            fo = fo_pb.solve(n_starts=2, seed=seed, map_fn=map_fn, spread=0.3, tol=1e-6, maxiter=40)
            out["fopid"] = fo
            if fo.best is not None:
                controllers["robust FO-PID"] = fo.controller
    out["verdicts"] = pid_pb.verdicts(controllers)
    return out


def pct_table(verdicts: pd.DataFrame) -> pd.DataFrame:
    """Table 9 layout over the 15 models: P_CT (standing) per model × controller, "Unstable" where it is, and
    "*" after a value whose model misses a hard goal."""
    cells = verdicts.apply(lambda r: "Unstable" if not r["stable"] else
                           f"{r['pct_standing']:.2f}" + ("" if r["met"] else " *"), axis=1)
    out = verdicts.assign(_cell=cells).pivot(index="model", columns="controller", values="_cell")
    out = out.reindex(index=list(dict.fromkeys(verdicts["model"])), columns=list(dict.fromkeys(verdicts["controller"])))
    out.columns.name = None
    return out.reset_index()


def summary(data: dict[str, Any]) -> pd.DataFrame:
    """Per controller: models unstable, models missing a hard goal, nominal and worst-case P_CT (standing)."""
    v = data["verdicts"]
    rows = []
    for name, part in v.groupby("controller", sort=False):
        nominal = part.loc[part["model"] == NOMINAL, "pct_standing"]
        missed = [c[len("met:worst:"):] for c in part.columns if c.startswith("met:") and not part[c].all()]
        rows.append({"controller": name, "models": len(part), "unstable": int((~part["stable"]).sum()),
                     "missing a hard goal": int((~part["met"]).sum()), "goals missed": ", ".join(missed) or "-",
                     "P_CT nominal (P0, 58 m/s) [%]": float(nominal.iloc[0]) if len(nominal) else float("nan"),
                     "P_CT worst case [%]": float(part["pct_standing"].max()) if part["stable"].all()
                     else float("nan")})
    return pd.DataFrame(rows)


def robust_section(data: dict[str, Any], csv_name: str) -> Section:
    """The report section (module docstring)."""
    pid, fo = data["pid"], data["fopid"]
    s = summary(data)
    blocks: list = [Paragraph(
        "The goals hold on every one of 15 models (P0-P4 x 45, 58, 65 m/s) while tuning: minimise the worst-case "
        "P_CT (standing) subject to GM >= 1.45, PM >= 45 deg, ||S||inf <= 2 and ride-quality degradation <= 7.5 % "
        "(exact spectral convention) on every model; the printed CF7 and CF8 are assessed on the same models. "
        "A '*' marks a model where the controller misses a hard goal. The ride-quality degradation of the printed "
        "controllers is measured in the exact convention, where CF7's nominal value is about 13.7 % against the "
        "paper's 7.5 % on its single time realisation (see 'CF designs'): on that goal CF7 and CF8 are judged by a "
        "bound their own optimiser saw differently.")]
    if pid.best is not None:
        by = s.set_index("controller")
        gave_up = by.loc["robust PID", "P_CT nominal (P0, 58 m/s) [%]"] - by.loc["CF7", "P_CT nominal (P0, 58 m/s) [%]"]
        kv = {"robust PID": ", ".join(f"{k}={v:.6g}" for k, v in pid.params.items()),
              "robust PID worst-case P_CT [%]": f"{pid.best.objective:.3f}",
              "nominal P_CT given up against CF7 [points]": f"{gave_up:.2f}",
              "CF7 models unstable / missing a goal": f"{by.loc['CF7', 'unstable']} / "
                                                      f"{by.loc['CF7', 'missing a hard goal']} of 15",
              "CF8 models unstable / missing a goal": f"{by.loc['CF8', 'unstable']} / "
                                                      f"{by.loc['CF8', 'missing a hard goal']} of 15",
              "robust PID: starts feasible": f"{pid.multistart.n_feasible} of {len(pid.multistart.optima)}"}
        if fo is not None and fo.best is not None:
            kv["robust FO-PID"] = ", ".join(f"{k}={v:.6g}" for k, v in fo.params.items())
            kv["robust FO-PID worst-case P_CT [%]"] = f"{fo.best.objective:.3f}"
        blocks.append(KeyValueBlock(kv, "robust designs"))
    else:
        blocks.append(Paragraph("No start of the robust PID met every hard goal on every model."))
    blocks += [TableBlock(s, "controllers on the 15 models", float_format=".4g"),
               TableBlock(pct_table(data["verdicts"]), f"P_CT (standing) [%] on every model (tables/{csv_name} has "
                          "every goal's metric)")]
    return Section("Beyond the paper - robust PID over P0-P4 and three speeds", blocks)
