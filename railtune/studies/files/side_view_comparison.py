"""``[comparison]`` of a side-view study: the skyhook schemes of fo-skyhook-2018 Tables 2–3 re-optimised on the
quarter car and on the side view, their improvements over passive side by side (the paper's open question:
does the fractional schemes' ride-quality gain survive pitch, bending, two bogies and wheelbase filtering?).

    [comparison]
    schemes = ["pCsky", "iCsky (optim.-B)", "tpCsky", "tiCsky", "tifCsky"]
    limit_mm = 60.0          # max secondary deflection on the gradient: the quarter car's, and both bogies'
    n_starts = 4
    approx = "oustaloup"     # how the side view evaluates fractional schemes in the design (3rd order, paper band)
    trade_off_points = 15    # points of each scheme's trade-off curve (its gain swept around the optimum)

Each scheme is the paper's design problem (:mod:`railtune.studies.papers.fo_skyhook_2018`: family, variables,
bounds, fixed values) on the quarter car of the study's vehicle per bogie — m = m_c/2, the same k_s, c_s, k_d
(what the paper's quarter car stands for) — and the same problem on the side view: objective the body-centre
ride quality, constraints both bogies' deflections ≤ limit. The side view evaluates the schemes the paper
evaluates exactly through ``approx`` (the exact side view costs seconds per point, a design thousands of
points). Trade-off curves: ride quality against max deflection as each optimum's gain (c_t or k_t) is scaled
by 0.25…4, the other parameters held.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from railtune.design.multistart import Constraint
from railtune.design.quarter_car import QuarterCarProblem, Variable
from railtune.models import QuarterCar
from railtune.models.side_view import SideView
from railtune.parallel import run_map
from railtune.report import FigureBlock, Paragraph, Section, TableBlock, new_figure, save_figure, style
from railtune.studies.files.common import QUICK_LIMITS, describe, write_frame
from railtune.studies.papers.fo_skyhook_2018.config import StudyConfig
from railtune.studies.papers.fo_skyhook_2018.designs import optim_problems
from railtune.studies.papers.fo_skyhook_2018.fractional import fo_problems

__all__ = ["SCHEMES", "comparison_problems", "comparison_section", "model_checks_section"]

#: The schemes of fo-skyhook-2018 Tables 2–3 a comparison can name.
SCHEMES = ("pCsky", "iCsky (optim.-A)", "iCsky (optim.-B)", "tpCsky", "tiCsky", "tifCsky")


def equivalent_quarter_car(vehicle: Any) -> QuarterCar:
    """The quarter car a side view's bogie stands for: half the body mass on one bogie's secondary suspension."""
    return QuarterCar(m=vehicle.m_c / 2.0, k_s=vehicle.k_s, c_s=vehicle.c_s, k_d=vehicle.k_d)


def comparison_problems(vehicle: Any, scenario: Any, names: list[str], limit_mm: float, approx: str
                        ) -> dict[str, tuple[QuarterCarProblem, QuarterCarProblem]]:
    """(quarter-car problem, side-view problem) per scheme (module docstring)."""
    qc = equivalent_quarter_car(vehicle)
    cfg = StudyConfig(vehicle=qc, gradient=scenario.gradient_profile(), irregularity=scenario.irregularity(),
                      deflection_limit_mm=limit_mm)
    paper = {**optim_problems(cfg), **fo_problems(cfg)}
    # pCsky: the gain alone, c_t = 190 kN s/m · ω_ig as the paper scales it (Table 2's c_t60 is this optimum)
    paper["pCsky"] = QuarterCarProblem("skyhook", (Variable("w_ig", 0.05, 5.0, "c_t", 190e3),), {},
                                       constraints=(Constraint("max_deflection_mm", upper=limit_mm),),
                                       vehicle=qc, gradient=cfg.gradient, irregularity=cfg.irregularity)
    both = (Constraint("max_deflection_front_mm", upper=limit_mm), Constraint("max_deflection_rear_mm", upper=limit_mm))
    out = {}
    for name in names:
        q = paper[name]
        fixed = dict(q.fixed)
        if fixed.get("approx") == "exact" and approx != "exact":
            fixed.update({"approx": approx, "approx_order": 3, "band": (0.01, 100.0)})
        s = dataclasses.replace(q, fixed=fixed, constraints=both, vehicle=vehicle, scenario=scenario,
                                routh_hurwitz=False)
        out[name] = (q, s)
    return out


def _gain(params: dict[str, Any]) -> str:
    return "c_t" if "c_t" in params else "k_t"


def _curve(problem: QuarterCarProblem, params: dict[str, Any], points: int) -> pd.DataFrame:
    """Ride quality vs max deflection as the optimum's gain is scaled by 0.25…4 (batched where it can be)."""
    gain = _gain(params)
    scale = np.geomspace(0.25, 4.0, points)
    cols = {gain: params[gain] * scale}
    fixed = {k: v for k, v in params.items() if k != gain}
    res = problem.evaluator().assess_points(problem.family, cols, fixed)
    return pd.DataFrame({"scale": scale, gain: cols[gain], "ride_quality_pct_g": res["ride_quality_pct_g"],
                         "max_deflection_mm": res["max_deflection_mm"], "stable": res["stable"]})


def comparison_section(cfg: dict[str, Any], vehicle: Any, scenario: Any, evaluator: Any, study: Any, tmp: Path,
                       quick: bool) -> Section:
    """Run the comparison and return its report section (tables/comparison.csv, figures/trade_off.png)."""
    c = cfg["comparison"]
    n = min(c["n_starts"], QUICK_LIMITS["n_starts"]) if quick else c["n_starts"]
    points = min(c["trade_off_points"], 5) if quick else c["trade_off_points"]
    problems = comparison_problems(vehicle, scenario, c["schemes"], c["limit_mm"], c["approx"])
    qc_passive = problems[c["schemes"][0]][0].evaluator().assess(None).as_dict()
    sv_passive = evaluator.assess(None).as_dict()
    rows, curves = [], {}
    for name, (qp, sp) in problems.items():
        row: dict[str, Any] = {"scheme": name, "family": qp.family}
        for label, prob, passive in (("quarter car", qp, qc_passive), ("side view", sp, sv_passive)):
            res = prob.solve(n_starts=n, seed=study.seed, map_fn=run_map())
            if res.best is None:
                row[f"{label}: parameters"] = "no feasible optimum"
                continue
            params = prob.params(res.best.x)
            m = prob.assess(res.best.x)
            row[f"{label}: parameters"] = describe(params)
            if label == "quarter car":
                row["quarter car: ride quality [%g]"] = m["ride_quality_pct_g"]
                row["quarter car: improvement [%]"] = 100 * (1 - m["ride_quality_pct_g"]
                                                             / passive["ride_quality_pct_g"])
                row["quarter car: max deflection [mm]"] = m["max_deflection_mm"]
            else:
                for pos, key in (("centre", "ride_quality_pct_g"), ("front", "ride_quality_front_pct_g"),
                                 ("rear", "ride_quality_rear_pct_g")):
                    row[f"side view: ride quality {pos} [%g]"] = m[key]
                    row[f"side view: improvement {pos} [%]"] = 100 * (1 - m[key] / passive[key])
                row["side view: max deflection front/rear [mm]"] = (f"{m['max_deflection_front_mm']:.2f} / "
                                                                    f"{m['max_deflection_rear_mm']:.2f}")
            curves[(label, name)] = _curve(prob, params, points)
        rows.append(row)
    table = pd.DataFrame(rows)
    tables, figures = cfg["outputs"]["tables"], cfg["outputs"]["figures"]
    if "comparison" in tables:
        write_frame(table, tmp / "tables" / "comparison.csv")
        if curves:                          # none when no scheme meets the limit anywhere
            write_frame(pd.concat([df.assign(vehicle=k[0], scheme=k[1]) for k, df in curves.items()]),
                        tmp / "tables" / "trade_off.csv")
    blocks: list = [
        Paragraph(f"Each scheme re-optimised ({n} starts, seed {study.seed}) for the best ride quality with max "
                  f"deflection ≤ {c['limit_mm']:g} mm: on the quarter car m = m_c/2 = {vehicle.m_c / 2:g} kg with the "
                  f"side view's per-bogie suspension (passive {qc_passive['ride_quality_pct_g']:.4g} %g), and on the "
                  f"side view at both bogies (passive {sv_passive['ride_quality_pct_g']:.4g} / "
                  f"{sv_passive['ride_quality_front_pct_g']:.4g} / {sv_passive['ride_quality_rear_pct_g']:.4g} %g "
                  f"centre / front / rear). Improvement: 1 − scheme/passive at the same point. Fractional schemes "
                  f"the paper evaluates exactly are designed on the side view with approx = {c['approx']}."),
        TableBlock(table, "quarter car vs side view (tables/comparison.csv)", float_format=".4g")]
    if not curves:
        blocks.append(Paragraph(f"No scheme has a feasible optimum with max deflection ≤ {c['limit_mm']:g} mm on "
                                "either vehicle: no trade-off curves."))
    elif "trade_off" in figures:
        blocks.append(FigureBlock(_trade_off_figure(curves, c["limit_mm"], tmp / "figures" / "trade_off.png"),
                                  "ride quality vs max deflection along each optimum's gain (tables/trade_off.csv)"))
    return Section("Quarter car vs side view", blocks)


def _trade_off_figure(curves: dict, limit: float, path: Path) -> Path:
    with style():
        fig, axes = new_figure(1, 2, figsize=(10.0, 4.2), squeeze=False)
        for j, label in enumerate(("quarter car", "side view")):
            ax = axes[0][j]
            for (lab, name), df in curves.items():
                if lab != label:
                    continue
                ok = df["stable"].astype(bool)
                ax.plot(df.loc[ok, "max_deflection_mm"], df.loc[ok, "ride_quality_pct_g"], marker=".", label=name)
            ax.axvline(limit, color="#cc4125", linestyle="--", linewidth=1.0)
            ax.set_xlabel("max deflection [mm]" + (" (worse bogie)" if label == "side view" else ""))
            ax.set_ylabel("ride quality [%g]" + (" (body centre)" if label == "side view" else ""))
            ax.set_title(label)
            ax.legend(fontsize=7)
        return save_figure(fig, path)


def model_checks_section(vehicle: Any) -> Section:
    """Scorecard of the side-view model against the published and the reference's values (its parameter set)."""
    rows = []
    pub = SideView.preset("hindawi-2014-trailer", flexible=False).modes()

    def dominant(modes: list[dict], coords: tuple[str, ...]) -> list[float]:
        return [m["f_hz"] for m in modes if max((k for k in m if k != "f_hz"), key=lambda k: m[k]) in coords]

    for what, coords, published in (("body bounce", ("z_c",), 0.75), ("body pitch", ("theta_c",), 0.84),
                                    ("bogie bounce", ("z_b1", "z_b2"), 6.00),
                                    ("bogie pitch", ("theta_b1", "theta_b2"), 7.10)):
        ours = dominant(pub, coords)[0]
        rows.append({"check": f"Hindawi 2014 trailer, {what} [Hz]", "source": "published (Shock Vib. 2014, 304219)",
                     "value": published, "railtune": ours, "deviation [%]": 100 * (ours / published - 1),
                     "tolerance [%]": 1.0, "pass": abs(ours / published - 1) <= 0.01})
    ref = SideView(c_p=0.0, zeta_b=0.0)
    freqs = sorted(m["f_hz"] for m in ref.modes())
    for value, ours, what in zip((1.068, 1.297, 7.405, 7.426, 10.065, 11.617), freqs[:6],
                                 ("body bounce", "body pitch", "bogie bounce in phase", "bogie bounce anti-phase",
                                  "bending", "bogie pitch")):
        rows.append({"check": f"set A undamped {what} [Hz]", "source": "reference, computed (regression)",
                     "value": value, "railtune": ours, "deviation [%]": 100 * (ours / value - 1),
                     "tolerance [%]": 0.06, "pass": abs(ours / value - 1) <= 6e-4})
    frame = pd.DataFrame(rows)
    return Section("Model checks", [Paragraph(
        f"The side-view model against published eigenfrequencies (a rigid trailer car) and the reference file's "
        f"computed values for set A; this study's vehicle: {type(vehicle).__name__} with m_c = {vehicle.m_c:g} kg, "
        f"f_b = {vehicle.f_b:g} Hz (bending {'on' if vehicle.flexible else 'off'})."),
        TableBlock(frame, "model checks", float_format=".4g")])
