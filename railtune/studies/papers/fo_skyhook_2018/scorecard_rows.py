"""Scorecard rows of fo-skyhook-2018 Tables 2–3: printed metrics against ours, and re-optimised designs.

:func:`_rows` compares the printed metrics of a row (:data:`.data.QUANTITIES`) with ours, at half a unit
of the printed digit plus any propagated spread. :func:`reoptimised_rows` adds a re-optimised design's
rows, whose tolerances come from the optimum's *indifference region*: how far each variable can move (the
others re-optimised, :func:`profile_halfwidth`) before the constrained optimum of the ride quality rises by
half a printed unit, and how much each metric varies over that region (:func:`indifference_spread`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from railtune.design.multistart import MultiStartResult
from railtune.design.quarter_car import QuarterCarProblem
from railtune.report.scorecard import ScoreRow, compare, printed_tolerance
from railtune.studies.papers.fo_skyhook_2018.data import QUANTITIES, TEXT_DIGITS

__all__ = ["DESIGN_DISPLAY", "reoptimised_rows", "profile_halfwidth", "indifference_spread"]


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
        out.append(compare(table, row, qty, unit, float(text), ours.get(key), tol, note=note, status=status,
                           printed=text))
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
