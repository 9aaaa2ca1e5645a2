"""Beyond the paper: Pareto fronts of ride quality against max deflection, nominal and worst case (issue 15).

The paper's Fig. 10 shows the best ride quality per deflection level from grid searches on the nominal quarter
car. Here the fronts are traced by the ε-constraint sweep of :mod:`railtune.design.pareto` for the integer
practical scheme (iCsky, the self-zero skyhook: c_t, ω_fc, ζ) and a fractional one (tiCsky, the fractional
integrator: k_t, ω_fc, ζ, n; 3rd-order Oustaloup on [1e-2, 1e2] rad/s, the paper's convention), each on the
nominal vehicle and worst case over body mass and secondary stiffness at 0.8, 1.0 and 1.2 × nominal (9 models:
§7's ±20 % as a grid). Ride quality ≤ 5 %g and deflection ≤ 100 mm (on every model) bound the fronts to
where an engineer would choose. The worst-case fronts show what the ±20 % costs at each deflection level.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pandas as pd

from railtune.design.pareto import ParetoFront, pareto_front
from railtune.report import FigureBlock, Paragraph, Section, TableBlock, new_figure, save_figure, style
from railtune.spec.robust import robust_problem

__all__ = ["SCHEMES", "MODELS", "GOALS", "OBJECTIVES", "front_keys", "front", "fronts_data", "fronts_frame",
           "fronts_figure", "fronts_section"]

#: Scheme → (family, design variables, fixed values).
SCHEMES: dict[str, tuple[str, tuple[dict, ...], dict]] = {
    "iCsky": ("self-zero-skyhook", ({"name": "c_t", "low": 2e3, "high": 4e5}, {"name": "w_fc", "low": 0.1, "high": 5.0},
                                    {"name": "zeta", "low": 0.3, "high": 1.0}), {}),
    "tiCsky": ("fo-integrator-skyhook", ({"name": "k_t", "low": 2e3, "high": 4e5},
                                         {"name": "w_fc", "low": 0.3, "high": 5.0},
                                         {"name": "zeta", "low": 0.3, "high": 1.0},
                                         {"name": "n", "low": 0.55, "high": 1.2}),
               {"approx": "oustaloup", "approx_order": 3, "band": "0.01:100"}),
}
MODELS = {"factors": {"m": [0.8, 1.0, 1.2], "k_s": [0.8, 1.0, 1.2]}}
GOALS = ({"metric": "ride_quality_pct_g", "kind": "soft"}, {"metric": "ride_quality_pct_g", "upper": 5.0},
         {"metric": "max_deflection_mm", "upper": 100.0})
OBJECTIVES = ({"metric": "ride_quality_pct_g"}, {"metric": "max_deflection_mm"})
RQ, DEFL = "worst:ride_quality_pct_g", "worst:max_deflection_mm"


def front_keys() -> list[tuple[str, str]]:
    """The fronts of the section, in order: (scheme, "nominal" | "worst case")."""
    return [(name, case) for name in SCHEMES for case in ("nominal", "worst case")]


def front(key: tuple[str, str], quick: bool, seed: int, map_fn: Callable | None = None) -> ParetoFront:
    """One front of :func:`front_keys` (7 points; quick: 4 and the solves' quick settings): each front depends on
    nothing but its key, so a study may trace them concurrently."""
    name, case = key
    family, variables, fixed = SCHEMES[name]
    models = MODELS if case == "worst case" else None
    pb = robust_problem("quarter-car", family, variables, GOALS, models, fixed=fixed, name=f"{name} {case}")
    return pareto_front(pb, OBJECTIVES, n_points=4 if quick else 7, seed=seed, map_fn=map_fn, quick=quick)


def fronts_data(quick: bool, seed: int, map_fn: Callable | None = None) -> dict[tuple[str, str], ParetoFront]:
    """(scheme, "nominal" | "worst case") → its front (:func:`front`), one after the other."""
    return {key: front(key, quick, seed, map_fn) for key in front_keys()}


def fronts_frame(fronts: dict[tuple[str, str], ParetoFront]) -> pd.DataFrame:
    """Every ε-point of every front (tidy: scheme, models, then the front's columns)."""
    return pd.concat([f.points.assign(scheme=s, models=c) for (s, c), f in fronts.items()], ignore_index=True)[
        ["scheme", "models", "point", RQ, DEFL, "feasible", "dominated", "knee",
         *sorted({k for f in fronts.values() for k in f.points.columns} - {"point", RQ, DEFL, "feasible", "dominated",
                                                                           "knee"})]]


def fronts_figure(fronts: dict[tuple[str, str], ParetoFront], path: Path, dpi: int = 150) -> Path:
    """Ride quality against max deflection: each scheme's nominal (dashed) and worst-case (solid) front, knees
    starred."""
    with style():
        fig, ax = new_figure()
        for k, name in enumerate(SCHEMES):
            for case, ls in (("nominal", "--"), ("worst case", "-")):
                f = fronts[(name, case)]
                front = f.front
                ax.plot(front[DEFL], front[RQ], ls, marker="o", color=f"C{k}", label=f"{name}, {case}")
                knee = f.knee
                if knee is not None:
                    ax.plot([knee[DEFL]], [knee[RQ]], "*", color=f"C{k}", markersize=13)
        ax.set_xlabel("max deflection on the gradient [mm] (worst case over the models)")
        ax.set_ylabel("ride quality [%g] (worst case)")
        ax.legend()
        return save_figure(fig, path, dpi=dpi)


def _summary(fronts: dict[tuple[str, str], ParetoFront]) -> pd.DataFrame:
    rows = []
    for (name, case), f in fronts.items():
        front, knee = f.front, f.knee
        rows.append({"scheme": name, "models": case, "front points": len(front),
                     "best ride quality [%g]": front[RQ].min(),
                     "at deflection [mm]": front.loc[front[RQ].idxmin(), DEFL],
                     "least deflection [mm]": front[DEFL].min(),
                     "knee ride quality [%g]": None if knee is None else knee[RQ],
                     "knee deflection [mm]": None if knee is None else knee[DEFL], "evaluations": f.n_evaluations})
    return pd.DataFrame(rows)


def fronts_section(fronts: dict[tuple[str, str], ParetoFront], figure: Path, csv_name: str) -> Section:
    """The report section (module docstring)."""
    return Section("Beyond the paper - Pareto fronts, nominal and worst case over +-20 % mass and stiffness", [
        Paragraph("The paper's Fig. 10 shows the best ride quality per deflection level from grid searches on the "
                  "nominal quarter car. Here the fronts are traced by railtune's epsilon-constraint sweep (every point "
                  "a local optimum) for the integer practical scheme iCsky (self-zero skyhook: c_t, omega_fc, zeta) "
                  "and the fractional tiCsky (k_t, omega_fc, zeta, n; 3rd-order Oustaloup on [1e-2, 1e2] rad/s, the "
                  "paper's convention), each on the nominal vehicle and worst case over body mass and secondary "
                  "stiffness at 0.8, 1.0 and 1.2 x nominal (9 models: section 7's +-20 % as a grid). Ride quality "
                  "<= 5 %g and deflection <= 100 mm on every model bound the fronts to where an engineer would "
                  "choose; the worst-case fronts show what the +-20 % costs at each deflection level."),
        TableBlock(_summary(fronts), f"each front (tables/{csv_name} has every point)", float_format=".4g"),
        FigureBlock(figure, "Ride quality against max deflection: nominal (dashed) and worst-case (solid) fronts, "
                            "knees starred"),
    ])
