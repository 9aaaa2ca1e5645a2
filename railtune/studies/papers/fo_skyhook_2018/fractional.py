"""fo-skyhook-2018 §6: the fractional-order rows of Tables 2 and 3, computed.

Approximation conventions (``shared/reference/comfort-and-track.md``, confirmed by re-optimising):

* tpCsky — 3rd-order Oustaloup on [1e-2, 1e2] rad/s directly on s^(−1/n);
* tiCsky — s^(−1) exact, 3rd-order Oustaloup of s^(1−1/n) on [1e-2, 1e2];
* tifCsky — the exact fractional response (ride quality by quadrature, deflection converged).

Each row is evaluated at the paper's printed design and re-optimised from seeded starts. Min damping and
‖S‖∞ of the fractional rows depend on which rational approximant one computes them from, which the paper
does not state: where the printed value lies inside the spread over Oustaloup orders 3, 5, 7 and exact,
the cell is ``unreproducible`` with that spread in the note, else it is compared as usual.
"""

from __future__ import annotations

import dataclasses
from concurrent.futures import ThreadPoolExecutor

from railtune.controllers.registry import QUARTER_CAR_FAMILIES, make_controller
from railtune.design.multistart import Constraint, MultiStartResult
from railtune.design.quarter_car import QuarterCarProblem, Variable
from railtune.parallel import submit_in_context
from railtune.report.scorecard import ScoreRow, printed_tolerance
from railtune.studies.papers.fo_skyhook_2018.config import StudyConfig
from railtune.studies.papers.fo_skyhook_2018.data import QUANTITIES, TABLE2, TABLE3
from railtune.studies.papers.fo_skyhook_2018.scorecard_rows import _rows, reoptimised_rows
from railtune.studies.papers.tolerance import propagated_rounding

__all__ = ["FO_SCHEMES", "fo_problems", "run_fo_designs", "fo_rows", "fo_scheme_rows", "fo_printed_rows",
           "metric_spread", "rounding_spread", "FoScheme"]

CT_BAR = 190e3
PAPER_BAND = "0.01:100"


@dataclasses.dataclass(frozen=True)
class FoScheme:
    """A fractional scheme of the paper: family, evaluation convention, printed design, table."""

    family: str
    table: str
    row: str
    approx: dict
    printed: dict            # design variable → printed text
    fixed: dict
    variables: tuple[Variable, ...]
    tilted_gain: float | None = None


FO_SCHEMES: dict[str, FoScheme] = {
    "tpCsky": FoScheme("fo-skyhook", "Table 2", "tpCsky (optim.)",
                       {"approx": "oustaloup", "approx_order": 3, "band": PAPER_BAND},
                       {"n": "1.14", "k_t": "42286.7"}, {},
                       (Variable("n", 0.8, 1.6), Variable("w_tig", 0.02, 1.0)), tilted_gain=CT_BAR),
    "tiCsky": FoScheme("fo-integrator-skyhook", "Table 3", "tiCsky",
                       {"approx": "oustaloup", "approx_order": 3, "band": PAPER_BAND},
                       {"w_fc": "2.88", "zeta": "0.552", "n": "0.69"}, {"k_t": CT_BAR},
                       (Variable("w_fc", 0.5, 5.0), Variable("zeta", 0.55, 1.0), Variable("n", 0.55, 1.2))),
    "tifCsky": FoScheme("fo-self-zero-skyhook", "Table 3", "tifCsky",
                        {"approx": "exact"},
                        {"w_fc": "2.02", "zeta": "0.62", "n": "0.71"}, {"k_t": CT_BAR},
                        (Variable("w_fc", 1.0, 3.5), Variable("zeta", 0.55, 0.875), Variable("n", 0.55, 1.2))),
}


def fo_problems(cfg: StudyConfig) -> dict[str, QuarterCarProblem]:
    """Eq. (19) for each scheme: minimise ride quality s.t. max deflection ≤ 60 mm (k_t = 190 kN s/m where fixed)."""
    out = {}
    for name, sc in FO_SCHEMES.items():
        out[name] = QuarterCarProblem(sc.family, sc.variables, {**sc.approx, **sc.fixed},
                                      constraints=(Constraint("max_deflection_mm", upper=cfg.deflection_limit_mm),),
                                      vehicle=cfg.vehicle, gradient=cfg.gradient, irregularity=cfg.irregularity,
                                      tilted_gain=sc.tilted_gain)
    return out


def run_fo_designs(cfg: StudyConfig, map_fn=None) -> dict[str, MultiStartResult]:
    """Seeded multi-start re-optimisation of every fractional scheme."""
    return {name: p.solve(n_starts=cfg.n_starts, seed=cfg.seed, map_fn=map_fn) for name, p in fo_problems(cfg).items()}


def _assess(cfg: StudyConfig, family: str, params: dict) -> dict:
    return cfg.assess(make_controller(family, params))


def _assess_job(job: tuple) -> dict:
    """``_assess(*job)``, picklable for an executor's map."""
    return _assess(*job)


def metric_spread(cfg: StudyConfig, family: str, params: dict, orders=(3, 5, 7),
                  map_fn=None) -> dict[str, tuple[float, float]]:
    """(min, max) of each metric over Oustaloup orders ``orders`` on the paper's band and the exact response."""
    vals: dict[str, list[float]] = {k: [] for k, _, _ in QUANTITIES}
    variants = [{"approx": "oustaloup", "approx_order": o, "band": PAPER_BAND} for o in orders] + [{"approx": "exact"}]
    p = {k: val for k, val in params.items() if k not in QUARTER_CAR_FAMILIES[family].settings}
    for m in (map_fn or map)(_assess_job, [(cfg, family, {**p, **v}) for v in variants]):
        for k in vals:
            if m.get(k) is not None:
                vals[k].append(float(m[k]))
    return {k: (min(v), max(v)) for k, v in vals.items() if v}


def rounding_spread(cfg: StudyConfig, family: str, nominal: dict, halves: dict,
                    map_fn=None) -> tuple[dict, dict[str, float]]:
    """(metrics at ``nominal``, :func:`propagated_rounding` of them over the printed rounding box), the
    box's corners assessed through ``map_fn`` (same numbers as evaluating them one after the other)."""
    points: list[dict] = []
    propagated_rounding(lambda p: points.append(p) or {}, nominal, halves)   # records the points it needs
    assessed = list((map_fn or map)(_assess_job, [(cfg, family, p) for p in points]))
    replay = iter(assessed)
    return assessed[0], propagated_rounding(lambda p: next(replay), nominal, halves)


def _printed_params(sc: FoScheme) -> tuple[dict, dict]:
    nominal = {**sc.approx, **sc.fixed, **{k: float(v) for k, v in sc.printed.items()}}
    halves = {k: printed_tolerance(v) for k, v in sc.printed.items()}
    return nominal, halves


def fo_rows(cfg: StudyConfig, designs: dict[str, MultiStartResult], map_fn=None) -> dict[str, list[ScoreRow]]:
    """Scorecard rows per table for the fractional schemes: at printed parameters and re-optimised."""
    out: dict[str, list[ScoreRow]] = {"Table 2": [], "Table 3": []}
    for name, sc in FO_SCHEMES.items():
        out[sc.table] += fo_scheme_rows(cfg, name, designs[name], map_fn=map_fn)
    return out


def fo_scheme_rows(cfg: StudyConfig, name: str, result: MultiStartResult, map_fn=None,
                   printed_rows: tuple[list[ScoreRow], dict] | None = None) -> list[ScoreRow]:
    """One scheme's rows of :func:`fo_rows` (its table is ``FO_SCHEMES[name].table``).

    ``printed_rows`` is :func:`fo_printed_rows` if already computed; ``map_fn`` runs the assessments and
    the profile solves of the re-optimised rows in parallel (same numbers as without it).
    """
    sc = FO_SCHEMES[name]
    problem = fo_problems(cfg)[name]
    printed_row = (TABLE2 if sc.table == "Table 2" else TABLE3)[sc.row]
    out, ours = printed_rows or fo_printed_rows(cfg, name, map_fn)
    keys = _keys(printed_row)
    with ThreadPoolExecutor(max_workers=1) as side:
        # the approximant spread at the optimum needs only the optimum: computed alongside the profiles
        spread_opt = (submit_in_context(side, metric_spread, cfg, sc.family, problem.params(result.best.x),
                                        map_fn=map_fn)
                      if result.best is not None else None)

        def with_status(rs):
            marked = [_approximant_status(r, spread_opt.result(), k) for r, k in zip(rs, keys)]
            return [_better_optimum_note(r, k, ours) for r, k in zip(marked, keys)]

        printed = {k: (float(v), printed_tolerance(v)) for k, v in sc.printed.items()}
        return out + reoptimised_rows(sc.table, sc.row, problem, result, printed, printed_row,
                                      metric_rows=with_status, map_fn=map_fn)


def fo_printed_rows(cfg: StudyConfig, name: str, map_fn=None) -> tuple[list[ScoreRow], dict]:
    """(rows at the paper's printed parameters, metrics there) of one scheme: independent of the optimum."""
    sc = FO_SCHEMES[name]
    printed_row = (TABLE2 if sc.table == "Table 2" else TABLE3)[sc.row]
    nominal, halves = _printed_params(sc)
    ours, spread = rounding_spread(cfg, sc.family, nominal, halves, map_fn=map_fn)
    ms = metric_spread(cfg, sc.family, nominal, map_fn=map_fn)
    rows = _rows(sc.table, f"{sc.row} at printed parameters", printed_row, ours, extra_tol=spread)
    return [_approximant_status(r, ms, key) for r, key in zip(rows, _keys(printed_row))], ours


def _better_optimum_note(row: ScoreRow, key: str, at_printed: dict) -> ScoreRow:
    """Explain a re-optimised objective below the printed optimum (a better optimum, not an error)."""
    if key != "ride_quality_pct_g" or row.status != "mismatch" or row.ours is None or row.ours >= row.paper:
        return row
    note = (f"our optimum is {row.paper - row.ours:.4f} %g better than the printed one, at max deflection 60.0 mm; "
            f"the printed design evaluates to {at_printed['ride_quality_pct_g']:.4f} %g / "
            f"{at_printed['max_deflection_mm']:.2f} mm on our model (matching its printed row), so the paper's "
            "optimiser stopped short of this optimum. " + row.note)
    return dataclasses.replace(row, note=note.strip())


def _keys(printed_row: tuple[str, ...]) -> list[str]:
    return [k for (k, _, _), text in zip(QUANTITIES, printed_row) if text]


def _approximant_status(row: ScoreRow, spread: dict[str, tuple[float, float]], key: str) -> ScoreRow:
    if row.status == "match" or key not in ("min_damping_pct", "sensitivity_peak") or key not in spread:
        return row
    lo, hi = spread[key]
    half = row.tolerance or 0.0
    if lo - half <= row.paper <= hi + half:
        note = (f"depends on the unstated approximant: over Oustaloup orders 3, 5, 7 on [1e-2, 1e2] rad/s and the "
                f"exact response this metric spans {lo:.4g}-{hi:.4g}, which contains the printed {row.paper:g}. "
                + row.note).strip()
        return dataclasses.replace(row, status="unreproducible", note=note)
    return row

