"""Constrained design of the fractional-order PID tilt controller — beyond tilt-pid-2017.

The controller, K(s) = kp [1 + s^(−λ)/ti + td s^μ · N/(s + N)] with Oustaloup approximants of explicit
order and band, is :class:`railtune.controllers.fopid.FOPID` (re-exported here; its docstring gives the
realisation).

The design (:func:`fopid_problem`, :func:`solve_fopid`) minimises P_CT (standing) under the CF7 or CF8
constraints of Table 3 on the same evaluation as the PID designs (:mod:`railtune.design.tilt`):
rqd ≤ 7.5 % (exact spectral convention), ‖S‖∞ ≤ 2, and for CF8 ‖W_δ T‖∞ ≤ 1. Since the family contains
the PID (λ = μ = 1), the multi-start includes the re-optimised PID as a start, so the FO-PID optimum can
only be better or equal; :func:`compare_fopid_pid` reports whether it lowers P_CT at equal degradation
and robust-stability bounds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from railtune.controllers.fopid import FOPID
from railtune.controllers.registry import family
from railtune.design.multistart import Constraint
from railtune.design.quarter_car import Variable
from railtune.design.tilt import TiltDesignProblem, TiltDesignResult
from railtune.errors import ParameterError
from railtune.params import parameters_of

__all__ = ["FOPID", "FOPID_PARAMS", "FOPID_VARIABLES", "fopid_from_params", "fopid_reference_point",
           "fopid_problem", "solve_fopid", "compare_fopid_pid"]

#: Parameters of the ``"fopid"`` family (kp, ti [s^λ], td [s^μ], λ, μ, N [rad/s], band [rad/s], order).
FOPID_PARAMS: tuple[str, ...] = tuple(p.name for p in parameters_of(FOPID))

#: Default FO-PID design variables: the PID bounds of :data:`railtune.design.tilt.PID_VARIABLES` and
#: λ ∈ [0.5, 1.5], μ ∈ [0.2, 1.5].
FOPID_VARIABLES: tuple[Variable, ...] = (Variable("kp", 1e-3, 1.0), Variable("ti", 1e-3, 5.0),
                                         Variable("td", 1e-3, 2.0), Variable("lam", 0.5, 1.5),
                                         Variable("mu", 0.2, 1.5))


def fopid_from_params(p: Mapping[str, float]) -> FOPID:
    """An FO-PID from parameter values (the registry's ``"fopid"`` family; ``order`` may be a float)."""
    kw: dict[str, Any] = dict(p)
    if "order" in kw:
        kw["order"] = int(round(float(kw["order"])))
    return family("fopid").make(kw)


def fopid_reference_point(problem: TiltDesignProblem) -> np.ndarray:
    """x0 of the multi-start box for an FO-PID problem: the Z-N original PID gains with λ = μ = 1."""
    return problem.reference_x()


def fopid_problem(cf: str = "CF7", rqd_limit: float = 7.5, order: int = 7, omega_b: float = 1e-3,
                  omega_h: float = 1e3, **kwargs: Any) -> TiltDesignProblem:
    """FO-PID design under the CF7 or CF8 constraints (Table 3): minimise P_CT (standing) s.t.
    rqd ≤ ``rqd_limit`` %, ‖S‖∞ ≤ 2 (and ‖W_δ T‖∞ ≤ 1 for CF8)."""
    if cf not in ("CF7", "CF8"):
        raise ParameterError("cf", cf, "CF7 or CF8")
    cons = [Constraint("ride_quality_degradation_pct", upper=float(rqd_limit)),
            Constraint("sensitivity_peak", upper=2.0)]
    if cf == "CF8":
        cons.append(Constraint("robust_stability_peak", upper=1.0))
    fixed = {"N": 1000.0, "omega_b": float(omega_b), "omega_h": float(omega_h), "order": float(order)}
    return TiltDesignProblem(objective="pct_standing", constraints=tuple(cons), controller_family="fopid",
                             variables=kwargs.pop("variables", FOPID_VARIABLES), fixed=fixed,
                             name=kwargs.pop("name", f"FO-PID {cf}"), **kwargs)


def solve_fopid(cf: str = "CF7", pid_params: Mapping[str, float] | None = None, n_starts: int = 4, seed: int = 0,
                quick: bool = False, rqd_limit: float = 7.5, map_fn: Any = None, **problem_kw: Any) -> TiltDesignResult:
    """Solve :func:`fopid_problem`. Starts: the PID optimum ``pid_params`` (kp, ti, td) with λ = μ = 1 when
    given, then seeded draws around it (×[0.7, 1.3] on the gains, λ, μ uniform in [0.7, 1.3]) clipped to
    the bounds — the paper's box [0.01 x0, 2 x0] is too wide for the sharply constrained CF7/CF8 region."""
    pb = fopid_problem(cf, rqd_limit=rqd_limit, **problem_kw)
    rng = np.random.default_rng(seed)
    lo = np.array([v.low for v in pb.variables])
    hi = np.array([v.high for v in pb.variables])
    if pid_params is not None:
        base = np.array([float(pid_params["kp"]), float(pid_params["ti"]), float(pid_params["td"]), 1.0, 1.0])
    else:
        base = pb.reference_x()
    n = min(n_starts, 2) if quick else n_starts
    starts = [np.clip(base, lo, hi)]
    draws = 0
    while len(starts) < n and draws < 50 * n:
        draws += 1
        x = np.clip(base * rng.uniform(0.7, 1.3, base.size), lo, hi)
        if pb._evaluate(x, ()) is not None:
            starts.append(x)
    return pb.solve(starts=np.array(starts), seed=seed, quick=quick, map_fn=map_fn)


def compare_fopid_pid(fo: TiltDesignResult, pid: TiltDesignResult) -> dict[str, Any]:
    """Side-by-side outcome: P_CT, rqd, ‖S‖∞, ‖W_δ T‖∞ of the best FO-PID and PID designs under the same
    constraints, and whether the FO-PID lowers P_CT (by more than 0.01 points) at equal bounds."""
    out: dict[str, Any] = {}
    for label, res in (("fopid", fo), ("pid", pid)):
        m = None if res.best is None else res.problem.metrics(res.best.x)
        out[label] = {"params": res.params, "metrics": m}
    fo_m, pid_m = out["fopid"]["metrics"], out["pid"]["metrics"]
    if fo_m is not None and pid_m is not None:
        d = fo_m["pct_standing"] - pid_m["pct_standing"]
        out["delta_pct_standing"] = d
        out["fopid_lowers_pct"] = bool(d < -0.01)
        out["relative_change"] = d / pid_m["pct_standing"]
    else:
        out["delta_pct_standing"] = math.nan
        out["fopid_lowers_pct"] = False
        out["relative_change"] = math.nan
    return out
