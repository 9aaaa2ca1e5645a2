"""fo-skyhook-2018 (Zolotas & Goodall, VSD 2018): the quarter-car skyhook study, computed.

Every number here comes from the general code path — :func:`railtune.metrics.assess_quarter_car` and
:class:`railtune.design.quarter_car.QuarterCarProblem` — at the paper's printed parameters or at our
own re-optimised designs. Paper values are data (:data:`TABLE2`, :data:`TABLE3`) with their printed
digits, from which the tolerances are derived (:mod:`railtune.studies.papers.tolerance`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from railtune._scipy_lazy import brentq, minimize_scalar
from railtune.controllers import PureSkyhook, SelfZeroSkyhook, routh_hurwitz_wfc_max
from railtune.design.multistart import MultiStartResult
from railtune.design.quarter_car import QuarterCarProblem, Variable
from railtune.metrics import assess_quarter_car
from railtune.models import QuarterCar
from railtune.report.scorecard import Scorecard, ScoreRow, compare, printed_tolerance
from railtune.studies.papers.tolerance import propagated_rounding
from railtune.track import GradientProfile, VerticalIrregularity

__all__ = ["StudyConfig", "TABLE2", "TABLE3", "QUANTITIES", "table2", "table3", "optim_problems",
           "icsky_manual_wfc", "pcsky_ct60", "run_designs", "Designs"]

#: (key in the metrics, scorecard quantity, unit)
QUANTITIES = (("ride_quality_pct_g", "ride quality", "%g"),
              ("max_deflection_mm", "max suspension deflection", "mm"),
              ("min_damping_pct", "min closed-loop damping", "%"),
              ("sensitivity_peak", "sensitivity peak ||S||inf", "abs"))

#: Table 2 as printed (ride qual. %g, max defl. mm, min ζ %, ‖S‖∞). "" = not printed.
TABLE2 = {
    "Passive": ("3.37", "33.8", "17.3", ""),
    "pCsky (man.)": ("1.10", "156.0", "66.0", "1.00"),
    "pCsky (mod.)": ("2.12", "60.0", "17.7", "1.00"),
    "tpCsky (optim.)": ("2.11", "60.0", "16.7", "1.02"),
}
#: Table 3 as printed.
TABLE3 = {
    "iCsky (man.)": ("1.270", "89.0", "23.9", "2.22"),
    "iCsky (optim.-A)": ("1.843", "60.0", "26.9", "1.40"),
    "iCsky (optim.-B)": ("1.808", "60.0", "31.4", "1.52"),
    "tiCsky": ("1.733", "60.0", "24.3", "1.65"),
    "tifCsky": ("1.706", "60.0", "25.6", "1.84"),
}
#: §4.1 prints the pCsky (man.) deflection and damping as "156mm" and "66% damping"; Table 2 appends ".0".
TEXT_DIGITS = {("pCsky (man.)", "max_deflection_mm"): "156", ("pCsky (man.)", "min_damping_pct"): "66"}
#: Printed design values: optim-A eq. (6), optim-B eq. (7); c_t = 190e3·ω_ig with ω_ig printed to 3 decimals.
OPTIM_PRINTED = {
    "iCsky (optim.-A)": {"w_fc": ("1.59", 1.59), "w_ig": ("0.419", 0.419), "zeta": ("0.707", 0.707)},
    "iCsky (optim.-B)": {"w_fc": ("1.87", 1.87), "w_ig": ("0.417", 0.417), "zeta": ("0.55", 0.55)},
}
CT_BAR = 190e3   # c̄_t [N s/m]: c_t = c̄_t·ω_ig (paper eqs. (6), (7))


@dataclass(frozen=True)
class StudyConfig:
    """Scenario and run settings (paper defaults)."""

    vehicle: QuarterCar = field(default_factory=QuarterCar)
    gradient: GradientProfile = field(default_factory=GradientProfile)
    irregularity: VerticalIrregularity = field(default_factory=VerticalIrregularity)
    c_t_manual: float = 190e3
    zeta_butterworth: float = 0.707
    deflection_limit_mm: float = 60.0
    n_starts: int = 10
    seed: int = 2018

    def assess(self, controller) -> dict:
        return assess_quarter_car(self.vehicle, controller, self.gradient, self.irregularity).as_dict()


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


def _rows(table: str, row: str, printed: tuple[str, ...], ours: dict, extra_tol: dict | None = None,
          notes: dict | None = None, statuses: dict | None = None) -> list[ScoreRow]:
    out = []
    for (key, qty, unit), text in zip(QUANTITIES, printed):
        if not text:
            continue
        digits = TEXT_DIGITS.get((row, key), text)
        tol = printed_tolerance(digits) + (extra_tol or {}).get(key, 0.0)
        note = (notes or {}).get(key, "")
        if digits != text:
            note = (f"Table 2 prints {text}; §4.1 prints the same value as '{digits}' — tolerance from the "
                    f"text's digits. " + note).strip()
        status = (statuses or {}).get(key)
        out.append(compare(table, row, qty, unit, float(text), ours.get(key), tol, note=note, status=status))
    return out


def _sz(cfg: StudyConfig, p: dict) -> dict:
    return cfg.assess(SelfZeroSkyhook(CT_BAR * p["w_ig"], p["w_fc"], p["zeta"]))


def table2(cfg: StudyConfig, designs: Designs) -> Scorecard:
    """Table 2 conventional rows (the tpCsky row belongs to the fractional part)."""
    rows: list[ScoreRow] = []
    passive = cfg.assess(None)
    rows += _rows("Table 2", "Passive", TABLE2["Passive"], passive, statuses={"ride_quality_pct_g": "unreproducible"},
                  notes={"ride_quality_pct_g": (
                      "Exact (unbounded) H2 gives 3.450 %g while deflection and damping match: the end-stiffness "
                      "path rolls off as 1/f, so the printed 3.37 needs an unstated band limit (~160-200 Hz) or "
                      "k_d ~ 6.27 MN/m. Not tuned to; the band is an explicit option (band_hz).")})
    rows += _rows("Table 2", "pCsky (man.)", TABLE2["pCsky (man.)"], cfg.assess(PureSkyhook(cfg.c_t_manual)))
    ct60 = designs.ct60
    rows += _rows("Table 2", "pCsky (mod.)", TABLE2["pCsky (mod.)"], cfg.assess(PureSkyhook(ct60)),
                  notes={"min_damping_pct": f"evaluated at c_t60 = {ct60 / 1e3:.3f} kN s/m solved from the 60 mm "
                                            "limit (pure skyhook zeta = c_t/(2 sqrt(k_s m)) exactly, so the printed "
                                            "17.7 % is inconsistent with the printed c_t60 = 51.1)"})
    rows.append(compare("Table 2 (text)", "pCsky (mod.)", "c_t60 (gain for 60 mm)", "kN s/m", 51.1, ct60 / 1e3,
                        printed_tolerance("51.1"),
                        note="§4.1: c_t60 = 51.1 kN s/m. The paper's deflection reads 0.03-0.1 % above the exact "
                             "value (its 60.0 mm at 51.1 is our 59.94 mm; same sign at optim-A/B), which moves c_t60."))
    at_printed = cfg.assess(PureSkyhook(51.1e3))
    rows.append(compare("Table 2 (text)", "pCsky (mod.) at printed c_t = 51.1", "max suspension deflection", "mm",
                        60.0, at_printed["max_deflection_mm"], printed_tolerance("60.0") + propagated_rounding(
                            lambda p: cfg.assess(PureSkyhook(p["c_t"])), {"c_t": 51.1e3}, {"c_t": 50.0}
                        )["max_deflection_mm"]))
    return Scorecard(rows)


def _printed_corner_tolerance(cfg: StudyConfig, name: str) -> tuple[dict, dict]:
    printed = OPTIM_PRINTED[name]
    nominal = {k: v[1] for k, v in printed.items()}
    halves = {k: printed_tolerance(v[0]) for k, v in printed.items()}
    if name.endswith("-A)"):
        halves.pop("zeta")     # ζ = 0.707 is a fixed choice of the scheme, not a printed result
    return _sz(cfg, nominal), propagated_rounding(lambda p: _sz(cfg, p), nominal, halves)


def table3(cfg: StudyConfig, designs: Designs, map_fn=None) -> Scorecard:
    """Table 3 conventional (iCsky) rows: manual design, optim-A/B at printed and re-optimised values.

    ``map_fn`` runs the re-optimised rows' profile solves in parallel (same numbers)."""
    rows: list[ScoreRow] = []
    w_man = designs.wfc_manual
    man = cfg.assess(SelfZeroSkyhook(cfg.c_t_manual, w_man, cfg.zeta_butterworth))
    where = _where_attained(cfg, w_man)
    reason = (f"omega_fc of the manual design is not printed; the defining point (min peak deflection at c_t = "
              f"190 kN s/m, zeta = 0.707) is omega_fc = {w_man:.4f} rad/s with exact min deflection "
              f"{man['max_deflection_mm']:.2f} mm, above the printed 89.0 (no omega_fc attains it). The other printed "
              f"values are attained at omega_fc = " + ", ".join(f"{k} {v:.4f}" for k, v in where.items()) +
              " rad/s: consistent with a coarse search near 1.70.")
    rows += _rows("Table 3", "iCsky (man.)", TABLE3["iCsky (man.)"], man,
                  statuses={k: "unreproducible" for k, _, _ in QUANTITIES}, notes={k: reason for k, _, _ in QUANTITIES})
    for name in ("iCsky (optim.-A)", "iCsky (optim.-B)"):
        ours, spread = _printed_corner_tolerance(cfg, name)
        rows += _rows("Table 3", f"{name} at printed parameters", TABLE3[name], ours, extra_tol=spread)
        printed = {("c_t" if k == "w_ig" else k): (v[1] * (CT_BAR if k == "w_ig" else 1.0),
                                                    printed_tolerance(v[0]) * (CT_BAR if k == "w_ig" else 1.0))
                   for k, v in OPTIM_PRINTED[name].items() if not (k == "zeta" and name.endswith("-A)"))}
        rows += reoptimised_rows("Table 3", name, optim_problems(cfg)[name], designs.optima[name], printed,
                                 TABLE3[name], map_fn=map_fn)
    return Scorecard(rows)


def _where_attained(cfg: StudyConfig, w_man: float) -> dict[str, float]:
    """ω_fc (below the manual optimum) at which each printed iCsky (man.) value is attained, where one is."""
    out = {}
    for (key, qty, _), text in zip(QUANTITIES, TABLE3["iCsky (man.)"]):
        if key == "max_deflection_mm":
            continue
        def f(w: float, key=key, text=text) -> float:
            return cfg.assess(SelfZeroSkyhook(cfg.c_t_manual, w, cfg.zeta_butterworth))[key] - float(text)
        try:
            out[qty.split()[0] if key != "sensitivity_peak" else "Ms"] = brentq(f, 0.8 * w_man, 1.2 * w_man, xtol=1e-6)
        except ValueError:
            pass
    return out


#: How design variables are shown: name → (quantity, unit, factor applied to the controller parameter).
DESIGN_DISPLAY = {"w_fc": ("HPF cut-off omega_fc", "rad/s", 1.0), "zeta": ("HPF damping ratio", "-", 1.0),
                  "c_t": ("controller gain c_t", "kN s/m", 1e-3), "k_t": ("controller gain k_t", "kN s/m", 1e-3),
                  "n": ("fractional order n", "-", 1.0)}


def reoptimised_rows(table: str, row: str, problem: QuarterCarProblem, result: MultiStartResult,
                     printed_design: dict[str, tuple[float, float]], printed_metrics: tuple[str, ...],
                     metric_rows=None, map_fn=None) -> list[ScoreRow]:
    """Rows for a re-optimised design: each printed design parameter, then the metrics at our optimum.

    ``printed_design`` maps a controller parameter to (printed value, half a unit of its printed digit) in
    the parameter's units. A design parameter's tolerance is that half unit plus the indifference
    half-width of the optimum: how far the parameter can move (the others re-optimised) before the
    constrained optimum of the ride quality rises by half a unit of its printed digit (quadratic profile
    fit, :func:`profile_halfwidth`), mapped from the design variable to the parameter.

    ``map_fn`` (an executor's ``map``) runs the independent profile solves and assessments in parallel;
    the numbers are the same as without it.
    """
    best = result.best
    label = f"{row} re-optimised"
    if best is None:
        return [compare(table, label, "feasible optimum", "-", None, None, None, status="unreproducible",
                        note=f"no feasible local optimum from {len(result.optima)} starts (seed {result.seed})")]
    rq_half = printed_tolerance(printed_metrics[0])
    params = problem.params(best.x)
    widths: dict[str, float] = {}
    # every profile point of every variable (and the full assessment at the optimum) in one parallel map
    points = [(i, x) for i in range(len(problem.variables)) for x in _halfwidth_points(problem, best.x, i)]
    jobs = [(problem, best.x, None, None)] + [(problem, best.x, i, x) for i, x in points]
    done = list((map_fn or map)(_profile_job, jobs))
    base, profiles = done[0], done[1:]
    var_widths: list[float] = []
    for i in range(len(problem.variables)):
        values = [_profile_value(pt) for (j, _), pt in zip(points, profiles) if j == i]
        wx = _halfwidth_from_profile(problem, i, values, best.objective, rq_half)
        var_widths.append(wx)
        x_hi = best.x.copy()
        x_hi[i] += wx
        moved = problem.params(x_hi)
        for name in params:
            if isinstance(params[name], float) and moved[name] != params[name]:
                widths[name] = max(widths.get(name, 0.0), abs(moved[name] - params[name]))
    rows = []
    for name, (paper, half) in printed_design.items():
        quantity, unit, factor = DESIGN_DISPLAY[name]
        width = widths.get(name, 0.0)
        rows.append(compare(f"{table} (design)", label, quantity, unit, paper * factor, params[name] * factor,
                            (half + width) * factor,
                            note=f"tolerance = printed digits + indifference half-width {width * factor:.4g} "
                                 f"(ride quality within {rq_half} %g of the optimum)"))
    metric_rows = metric_rows or (lambda rs: rs)
    spread = indifference_spread(problem, best.x, var_widths, map_fn=map_fn, base=base)
    notes = {k: f"tolerance = printed digits + the metric's spread {v:.3g} over the optimum's indifference region"
             for k, v in spread.items()}
    rows += metric_rows(_rows(table, label, printed_metrics, base, extra_tol=spread, notes=notes))
    return rows


def _profile_job(job: tuple):
    """One task of :func:`reoptimised_rows` (picklable): ``i is None`` → the full assessment at x_best,
    else the profile optimum (x, objective) with variable i fixed at ``value`` (``None`` if none)."""
    problem, x_best, i, value = job
    if i is None:
        return problem.assess(x_best)
    return _profile_point(problem, x_best, i, value)


def _spread_job(job: tuple) -> dict | None:
    """The full assessment at the profile optimum with variable i fixed at ``value`` (``None`` if none)."""
    problem, x_best, i, value = job
    pt = _profile_point(problem, x_best, i, value)
    return None if pt is None else problem.assess(pt[0])


def _profile_value(pt) -> float:
    return float("inf") if pt is None else pt[1]


def _halfwidth_points(problem: QuarterCarProblem, x_best: np.ndarray, i: int, rel_step: float = 0.03) -> list[float]:
    """x_i ± h (h = ``rel_step`` of the range) inside the bounds: where :func:`profile_halfwidth` solves."""
    var = problem.variables[i]
    h = rel_step * (var.high - var.low)
    return [x for x in (x_best[i] - h, x_best[i] + h) if var.low <= x <= var.high]


def _halfwidth_from_profile(problem: QuarterCarProblem, i: int, values: list[float], f_opt: float, delta: float,
                            rel_step: float = 0.03) -> float:
    var = problem.variables[i]
    h = rel_step * (var.high - var.low)
    rises = [v - f_opt for v in values]
    rises = [r for r in rises if np.isfinite(r) and r > 0]
    if not rises:
        return 0.0
    curvature = max(rises) / h ** 2
    return float(min(np.sqrt(delta / curvature), var.high - var.low))


def profile_halfwidth(problem: QuarterCarProblem, x_best: np.ndarray, i: int, f_opt: float, delta: float,
                      rel_step: float = 0.03, map_fn=None) -> float:
    """Indifference half-width of variable i: Δx with profile(x_i ± Δx) = f_opt + delta, quadratic model.

    The profile (constrained optimum with x_i fixed, others re-solved from the optimum) is evaluated at
    x_i ± h, h = ``rel_step`` of the variable's range (one side only at an active bound); the larger
    curvature is used, so the width is the conservative (smaller) one. Zero when the profile does not rise.
    """
    jobs = [(problem, x_best, i, x) for x in _halfwidth_points(problem, x_best, i, rel_step)]
    values = [_profile_value(pt) for pt in (map_fn or map)(_profile_job, jobs)]
    return _halfwidth_from_profile(problem, i, values, f_opt, delta, rel_step)


def _profile(problem: QuarterCarProblem, x_best: np.ndarray, i: int, value: float) -> float:
    """Constrained optimum of the objective with variable i fixed at ``value`` (others re-solved)."""
    return _profile_value(_profile_point(problem, x_best, i, value))


def _profile_point(problem: QuarterCarProblem, x_best: np.ndarray, i: int,
                   value: float) -> tuple[np.ndarray, float] | None:
    """(full design vector, objective) of the profile optimum with variable i fixed at ``value``."""
    var = problem.variables[i]
    others = tuple(v for j, v in enumerate(problem.variables) if j != i)
    fixed = dict(problem.fixed)
    fixed[var.target] = var.scale * value
    sub = replace(problem, variables=others, fixed=fixed)
    start = np.delete(np.asarray(x_best, float), i)[None, :]
    res = sub.solve(starts=start)
    if res.best is None:
        return None
    return np.insert(res.best.x, i, value), res.best.objective


def indifference_spread(problem: QuarterCarProblem, x_best: np.ndarray, widths: list[float], map_fn=None,
                        base: dict | None = None) -> dict[str, float]:
    """How much each metric varies over the optimum's indifference region.

    For each variable, the profile optima at x_i ± (its indifference half-width) are re-assessed; the
    largest change of each metric from the optimum is summed over the variables. A metric that is not
    optimised (damping, ‖S‖∞) is only determined by the paper's optimum up to this spread. ``base`` is
    ``problem.assess(x_best)`` when the caller has it; ``map_fn`` runs the profile solves in parallel.
    """
    base = problem.assess(x_best) if base is None else base
    spread = {k: 0.0 for k, v in base.items() if isinstance(v, float)}
    points = [(i, value) for i, (var, w) in enumerate(zip(problem.variables, widths)) if w > 0
              for value in (x_best[i] - w, x_best[i] + w) if var.low <= value <= var.high]
    assessed = list((map_fn or map)(_spread_job, [(problem, x_best, i, value) for i, value in points]))
    for i, w in enumerate(widths):
        if w <= 0:
            continue
        worst = dict.fromkeys(spread, 0.0)
        for m in (m for (j, _), m in zip(points, assessed) if j == i):
            if m is None:
                continue
            for k in spread:
                if m.get(k) is not None:
                    worst[k] = max(worst[k], abs(m[k] - base[k]))
        for k in spread:
            spread[k] += worst[k]
    return spread
