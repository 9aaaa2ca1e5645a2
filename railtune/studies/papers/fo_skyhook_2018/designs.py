"""The conventional designs of fo-skyhook-2018 §4: c_t60, iCsky (man.) and the optim-A/B problems, solved.

The designs are our own, computed at the paper's definitions (seeded multi-start for the optimisations).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railtune._scipy_lazy import brentq, minimize_scalar
from railtune.controllers import PureSkyhook, SelfZeroSkyhook, routh_hurwitz_wfc_max
from railtune.design.multistart import MultiStartResult
from railtune.design.quarter_car import QuarterCarProblem, Variable
from railtune.studies.papers.fo_skyhook_2018.config import StudyConfig
from railtune.studies.papers.fo_skyhook_2018.data import CT_BAR

__all__ = ["pcsky_ct60", "icsky_manual_wfc", "optim_problems", "replace_limit", "Designs", "run_designs"]


def pcsky_ct60(cfg: StudyConfig) -> float:
    """The pure-skyhook gain whose max deflection equals the limit (paper's c_t60, §4.1) [N s/m]."""
    def f(c: float) -> float:
        return cfg.assess(PureSkyhook(c))["max_deflection_mm"] - cfg.deflection_limit_mm
    return float(brentq(f, 1e3, cfg.c_t_manual, xtol=1e-6))


def icsky_manual_wfc(cfg: StudyConfig) -> float:
    """iCsky (man.): the HPF cut-off minimising peak deflection at c_t = 190 kN s/m, ζ = 0.707 (Fig. 3)."""
    hi = routh_hurwitz_wfc_max(cfg.c_t_manual, cfg.vehicle.m, cfg.vehicle.k_s, cfg.zeta_butterworth)
    def f(w: float) -> float:
        return cfg.assess(SelfZeroSkyhook(cfg.c_t_manual, w, cfg.zeta_butterworth))["max_deflection_mm"]
    # coarse scan then bounded refinement (the curve has a kink at the minimum: two equal peaks)
    grid = np.linspace(0.05 * hi, 0.98 * hi, 60)
    vals = [f(w) for w in grid]
    k = int(np.argmin(vals))
    res = minimize_scalar(f, bounds=(grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]), method="bounded",
                          options={"xatol": 1e-9})
    return float(res.x)


def optim_problems(cfg: StudyConfig) -> dict[str, QuarterCarProblem]:
    """The paper's eq. (5) problems: optim-A (ω_fc, ω_ig; ζ = 0.707) and optim-B (ω_fc, ζ ≥ 0.55, ω_ig).

    ω_fc's upper bound is the Routh–Hurwitz bound (4) at the smallest c_t in the box; the c_t-dependent
    bound is imposed as a constraint inside the problem.
    """
    common = dict(vehicle=cfg.vehicle, gradient=cfg.gradient, irregularity=cfg.irregularity)
    w_ig = Variable("w_ig", 0.05, 2.0, "c_t", CT_BAR)
    w_hi = routh_hurwitz_wfc_max(CT_BAR * w_ig.low, cfg.vehicle.m, cfg.vehicle.k_s, 0.55)
    cons = (replace_limit(cfg.deflection_limit_mm),)
    return {
        "iCsky (optim.-A)": QuarterCarProblem("self-zero-skyhook", (Variable("w_fc", 0.1, w_hi), w_ig),
                                              {"zeta": cfg.zeta_butterworth}, constraints=cons, **common),
        "iCsky (optim.-B)": QuarterCarProblem("self-zero-skyhook", (Variable("w_fc", 0.1, w_hi),
                                                                    Variable("zeta", 0.55, 1.0), w_ig),
                                              constraints=cons, **common),
    }


def replace_limit(limit_mm: float):
    from railtune.design.multistart import Constraint
    return Constraint("max_deflection_mm", upper=limit_mm)


@dataclass(frozen=True)
class Designs:
    """Controllers of the study: computed definitions and re-optimised designs."""

    ct60: float
    wfc_manual: float
    optima: dict[str, MultiStartResult]


def run_designs(cfg: StudyConfig, map_fn=None) -> Designs:
    """Solve every design of §4: c_t60, iCsky (man.) and the two optimisations (seeded multi-start)."""
    optima = {name: p.solve(n_starts=cfg.n_starts, seed=cfg.seed, map_fn=map_fn)
              for name, p in optim_problems(cfg).items()}
    return Designs(pcsky_ct60(cfg), icsky_manual_wfc(cfg), optima)
