"""``railtune reproduce fo-skyhook-2018``: compute, draw and write the study atomically."""

from __future__ import annotations

import dataclasses
import functools
import heapq
import itertools
import tempfile
import threading
from pathlib import Path

import numpy as np
import pandas as pd

from railtune.controllers import Approximation
from railtune.controllers.registry import make_controller
from railtune.parallel import Executor, concurrent_jobs
from railtune.report import (
    FigureBlock,
    KeyValueBlock,
    Paragraph,
    ScorecardBlock,
    Section,
    TableBlock,
    atomic_output_dir,
    build_manifest,
    write_manifest,
    write_reports,
)
from railtune.report.output import write_bytes_atomic
from railtune.report.scorecard import Scorecard, compare
from railtune.robustness.quarter_car import count_within, monte_carlo_rows, perturbed_quarter_cars
from railtune.studies.papers.fo_skyhook_2018 import figures as figs
from railtune.studies.papers.fo_skyhook_2018 import fractional as fo
from railtune.studies.papers.fo_skyhook_2018 import fractional_figures as fofigs
from railtune.studies.papers.fo_skyhook_2018 import fronts, grids
from railtune.studies.papers.fo_skyhook_2018 import grid_figures as gfigs
from railtune.studies.papers.fo_skyhook_2018.comfort import DESIGNED, comfort_table
from railtune.studies.papers.fo_skyhook_2018.config import StudyConfig
from railtune.studies.papers.fo_skyhook_2018.data import ROBUSTNESS_PAPER
from railtune.studies.papers.fo_skyhook_2018.designs import Designs, icsky_manual_wfc, optim_problems, pcsky_ct60
from railtune.studies.papers.fo_skyhook_2018.implementation import implementation_table
from railtune.studies.papers.fo_skyhook_2018.tables import table2, table3

__all__ = ["run_study", "compute", "CONVENTIONS"]

NAME = "fo-skyhook-2018"

CONVENTIONS = {
    "ride quality": "r.m.s. of the unweighted body vertical acceleration [%g, g = 9.81 m/s^2], one-sided track "
                    "velocity spectrum 4 pi^2 A_r v (white for A_r/n^2); exact H2 norm by Lyapunov for rational "
                    "loops, Gauss-Legendre quadrature with error bound for exact fractional loops",
    "max suspension deflection": "max over t >= 0 of |z_r - z_m| for the 1 % gradient entered at 0.5 m/s^2 (1.1 s "
                                 "ramp of track velocity to 0.55 m/s), exact modal/FOH response, horizon by a modal "
                                 "decay bound, local refinement; exact fractional: converged wide-band approximants",
    "min closed-loop damping": "min over closed-loop poles of -Re(p)/|p| [%]; exact fractional: principal-sheet "
                               "zeros of the characteristic function (Newton)",
    "sensitivity peak": "||1/(1 + K G)||inf, G = s^2/(m s^2 + k_s) (eq. (2)), K the controller from z''_m",
    "stability (exact fractional)": "argument principle on chi(jw) = m s^2 + k_s + K(s) s^2; cross-checked by the "
                                    "w-plane test of Appendix C (tests)",
    "controller gains": "iCsky c_t = 190e3 * omega_ig (eqs. (6), (7)); tpCsky k_t = 190e3 * omega_tig^(1/n) "
                        "multiplies s^(-1/n) directly (App. C); tiCsky/tifCsky k_t = 190 kN s/m; 'N/m' means N s/m",
    "approximants": "tpCsky: Oustaloup N=3 on [1e-2, 1e2] rad/s of s^(-1/n); tiCsky: s^-1 exact, Oustaloup N=3 of "
                    "s^(1-1/n); tifCsky: exact; grids of tifCsky: Oustaloup 9 pairs per factor on [1e-3, 1e3]",
    "Routh-Hurwitz bound": "eq. (4): 3.0848 rad/s = 0.982 pi at the paper's values (printed 0.95 pi)",
    "tolerances": "half a unit of the printed last digit + the spread over the rounding box of the printed inputs; "
                  "re-optimised design variables add the indifference half-width (objective within half a printed "
                  "unit of the optimum)",
    "optimiser": "seeded uniform multi-start (starts drawn where the loop is stable), SLSQP on box-scaled variables, "
                 "unstable points infeasible",
    "robustness": "the nominal plant + 100 plants with m and k_s drawn uniformly in +-20 % (seeded); controllers "
                  "are our re-optimised nominal designs",
}

@dataclasses.dataclass(frozen=True)
class Computed:
    cfg: StudyConfig
    designs: Designs
    fo_designs: dict
    table2: Scorecard
    table3: Scorecard
    robustness: Scorecard
    mc_frame: pd.DataFrame
    vehicles: list
    approximation: pd.DataFrame
    controllers: dict
    #: beyond the paper: N_MV beside ride quality for every scheme (issue 14)
    comfort: pd.DataFrame | None = None


def _best_controller(problem, result):
    return problem.controller(result.best.x) if result.best is not None else None


def approximation_table(cfg: StudyConfig, controllers: dict, map_fn=None) -> pd.DataFrame:
    """Each fractional design (exact) against Oustaloup orders 3, 5, 7 and refined Oustaloup: metric errors."""
    cases = []
    for name, ctrl in controllers.items():
        if not name.startswith(("tp", "ti")) or ctrl is None:
            continue
        variants = [("oustaloup", o) for o in (3, 5, 7)]
        if name != "tifCsky":
            variants.append(("refined-oustaloup", 3))
        cases.append((name, ctrl, variants))
    # every assessment of the table (exact first, then its approximants, per scheme) in one map
    jobs = [dataclasses.replace(ctrl, approx=a) for _, ctrl, variants in cases
            for a in [Approximation("exact")] + [Approximation(m, o, (1e-2, 1e2)) for m, o in variants]]
    assessed = iter((map_fn or map)(cfg.assess, jobs))
    rows = []
    for name, _, variants in cases:
        exact = next(assessed)
        for method, order in variants:
            m = next(assessed)
            row = {"scheme": name, "approximant": f"{method} N={order} [1e-2, 1e2]"}
            for key in ("ride_quality_pct_g", "max_deflection_mm", "min_damping_pct", "sensitivity_peak"):
                a, b = m.get(key), exact.get(key)
                row[f"{key} (exact)"] = b
                row[f"{key} error"] = None if a is None or b is None else a - b
            rows.append(row)
    return pd.DataFrame(rows)


#: §7 Monte Carlo schemes, in the order of the frame's rows.
MC_SCHEMES = ("tifCsky", "tiCsky", "iCsky (optim.-B)", "iCsky (optim.-A)")
#: Multi-starts in the order they are started: the longest first, so its local solves queue first.
SOLVE_ORDER = ("tifCsky", "tpCsky", "iCsky (optim.-B)", "tiCsky", "iCsky (optim.-A)")
#: Figure key → file names (a figure function takes its paths after its data arguments).
FIGURE_FILES = {"3": ("fig3.png",), "4": ("fig4.png",), "5ab": ("fig5a.png", "fig5b.png"),
                "8": ("fig8.png",), "5cd": ("fig5c.png", "fig5d.png"), "10": ("fig10a.png", "fig10b.png"),
                "11": ("fig11.png",), "13": ("fig13a.png", "fig13b.png"), "9": ("fig9.png",),
                "14": ("fig14a.png", "fig14b.png"), "15": ("fig15a.png", "fig15b.png", "fig15c.png")}

_DRAW_LOCK = threading.Lock()


def _draw(job: tuple) -> list[bytes]:
    """Draw one figure (picklable task: executor workers draw figures in parallel); PNG bytes of its files.

    Matplotlib is not thread-safe, so a process draws one figure at a time.
    """
    fn, args, names, kwargs = job
    with _DRAW_LOCK, tempfile.TemporaryDirectory() as d:
        paths = [Path(d) / n for n in names]
        fn(*args, *paths, **kwargs)
        return [p.read_bytes() for p in paths]


@dataclasses.dataclass(frozen=True)
class _Everything:
    computed: Computed
    grids: dict
    complementary_filter: pd.DataFrame
    figures: dict          # figure key → PNG bytes per file of FIGURE_FILES[key]
    fronts: dict           # (scheme, models) → ParetoFront (fronts.front_keys(); empty unless asked for)


def compute(cfg: StudyConfig, quick: bool, map_fn=None) -> Computed:
    """Every design, table, Monte Carlo and approximation study of the paper (no plotting)."""
    return _compute(cfg, quick, map_fn, draw=False).computed


class _PriorityGate:
    """At most ``slots`` concurrent maps on the executor, admitted by priority (then arrival).

    The executor runs its queue in order, so without the gate a late urgent map (the tifCsky chain:
    multi-start, then two rounds of profile solves) would wait behind all the work queued before it.
    A map of one item runs in the calling thread (as the executor does) and is not gated.
    """

    def __init__(self, map_fn, slots: int | None) -> None:
        self.map_fn, self.slots = map_fn, slots
        self.running = 0
        self.waiting: list[tuple[int, int]] = []
        self.arrivals = itertools.count()
        self.cond = threading.Condition()

    def at(self, priority: int):
        """A ``map_fn`` whose maps are admitted with ``priority`` (lower first)."""
        return functools.partial(self.map, priority=priority)

    def map(self, fn, items, priority: int = 0) -> list:
        items = list(items)
        if self.slots is None or len(items) <= 1:
            return list(self.map_fn(fn, items))
        ticket = (priority, next(self.arrivals))
        with self.cond:
            heapq.heappush(self.waiting, ticket)
            while self.running >= self.slots or self.waiting[0] != ticket:
                self.cond.wait()
            heapq.heappop(self.waiting)
            self.running += 1
            self.cond.notify_all()
        try:
            return list(self.map_fn(fn, items))
        finally:
            with self.cond:
                self.running -= 1
                self.cond.notify_all()


#: Priorities of the gate: the tifCsky chain (longest), the other designs and what the tables need, the rest.
URGENT, DESIGNS, REST = 0, 1, 2


def _compute(cfg: StudyConfig, quick: bool, map_fn, draw: bool, slots: int | None = None,
             pareto: bool = False, executor: Executor | None = None) -> _Everything:
    """The study's computations (and figures, if ``draw``) as concurrent jobs on threads of this process.

    Each job waits for the results it needs and sends its parallel work through ``map_fn`` (the executor),
    so independent parts (the five multi-starts, their scorecard rows, the Monte Carlo per scheme, the grids,
    the figures and, with ``pareto``, the four Pareto fronts) keep the executor's workers busy together;
    ``slots`` (the executor's local worker count, if any) turns on the :class:`_PriorityGate`; ``executor`` (the
    one ``map_fn`` belongs to) is aborted when a job fails or the run is interrupted, so the other jobs stop too.
    Every number is computed by the same functions from the same inputs as one after the other, so the results do
    not depend on the schedule.
    """
    problems = {**optim_problems(cfg), **fo.fo_problems(cfg)}
    n_grid = 8 if quick else 24
    gate = _PriorityGate(map_fn or (lambda fn, items: list(map(fn, items))), slots if map_fn else None)

    def prio(name: str) -> int:
        return URGENT if name == "tifCsky" else DESIGNS

    with concurrent_jobs(executor, "fo-skyhook", max_workers=40) as go:
        solved = {name: go(problems[name].solve, n_starts=cfg.n_starts, seed=cfg.seed, map_fn=gate.at(prio(name)))
                  for name in SOLVE_ORDER}
        printed_jobs = {name: go(fo.fo_printed_rows, cfg, name, gate.at(DESIGNS)) for name in fo.FO_SCHEMES}
        ct60 = go(pcsky_ct60, cfg)
        wfc = go(icsky_manual_wfc, cfg)
        grid_jobs = {label: go(grids.scheme_grid, cfg, label, n_grid, gate.at(REST))
                     for label in grids.scheme_grid_specs(cfg, n_grid)}
        cf_job = go(grids.complementary_filter_grid, cfg, 12 if quick else 40)
        front_jobs = {key: go(fronts.front, key, quick, cfg.seed, gate.at(REST)) for key in fronts.front_keys()} \
            if pareto else {}
        vehicles = perturbed_quarter_cars(cfg.vehicle, 30 if quick else 100, 0.2, cfg.seed, "random")

        def designs() -> Designs:
            return Designs(ct60.result(), wfc.result(),
                           {name: solved[name].result() for name in optim_problems(cfg)})

        def controller(name: str):
            return _best_controller(problems[name], solved[name].result())

        def mc_rows(name: str) -> list[dict]:
            # §7 Monte Carlo: tifCsky on the converged-grade approximant (exact is 40x dearer; error in the
            # approx. section)
            ctrl = controller(name)
            if ctrl is None:
                return []
            if name == "tifCsky":
                ctrl = dataclasses.replace(ctrl, approx=Approximation("oustaloup", 18, (1e-3, 1e3)))
            return monte_carlo_rows(name, ctrl, vehicles, cfg.gradient, cfg.irregularity,
                                    map_fn=gate.at(DESIGNS if name == "tifCsky" else REST))

        def scheme_rows(name: str) -> list:
            return fo.fo_scheme_rows(cfg, name, solved[name].result(), map_fn=gate.at(prio(name)),
                                     printed_rows=printed_jobs[name].result())

        designs_job = go(designs)
        mc_jobs = {name: go(mc_rows, name) for name in MC_SCHEMES}
        t2_job = go(lambda: table2(cfg, designs_job.result()))
        t3_job = go(lambda: table3(cfg, designs_job.result(), map_fn=gate.at(DESIGNS)))
        fo_jobs = {name: go(scheme_rows, name) for name in fo.FO_SCHEMES}
        approx_job = go(lambda: approximation_table(cfg, {k: controller(k) for k in ("tpCsky", "tiCsky", "tifCsky")},
                                                    map_fn=gate.at(DESIGNS)))
        comfort_job = go(lambda: comfort_table(cfg, designs_job.result(), {k: controller(k) for k in DESIGNED}))
        figure_jobs = _figure_jobs(cfg, quick, go, gate.at(REST), designs_job, controller, grid_jobs, cf_job,
                                   vehicles, mc_jobs) if draw else {}

        d = designs_job.result()
        fo_designs = {name: solved[name].result() for name in fo.FO_SCHEMES}
        fo_rows = {"Table 2": [], "Table 3": []}
        for name, sc in fo.FO_SCHEMES.items():
            fo_rows[sc.table] += fo_jobs[name].result()
        t2 = Scorecard(list(t2_job.result()) + fo_rows["Table 2"])
        t3 = Scorecard(list(t3_job.result()) + fo_rows["Table 3"])
        controllers = {name: controller(name) for name in {**d.optima, **fo_designs}}
        mc_ctrls = [k for k in MC_SCHEMES if controllers.get(k) is not None]
        frame = pd.DataFrame([row for k in mc_ctrls for row in mc_jobs[k].result()])
        counts = count_within(frame, cfg.deflection_limit_mm)
        rob = []
        n_plants = len(vehicles)
        for name, paper in ROBUSTNESS_PAPER.items():
            ours = counts.get(name)
            p = (ours or 0) / n_plants
            tol = 2.0 * np.sqrt(n_plants * p * (1 - p)) if not quick else None
            note = (f"{n_plants} plants (nominal + {n_plants - 1} seeded draws, seed {cfg.seed}, m and k_s uniform "
                    "in +-20 %); the paper's draws are not given, so counts are compared within 2 binomial "
                    "standard deviations of ours. All four nominal designs sit on the 60 mm limit, so about half "
                    "the plants exceed it for every scheme.")
            if quick or ours is None:
                rob.append(compare("Section 7", name, "plants with max deflection <= 60 mm", "count", paper, ours,
                                   None, status="unreproducible", note="quick run (30 plants): " + note))
            else:
                rob.append(compare("Section 7", name, "plants with max deflection <= 60 mm", "count", paper, ours,
                                   tol, note=note))
        computed = Computed(cfg, d, fo_designs, t2, t3, Scorecard(rob), frame, vehicles, approx_job.result(),
                            controllers, comfort_job.result())
        return _Everything(computed, {k: j.result() for k, j in grid_jobs.items()}, cf_job.result(),
                           {k: j.result() for k, j in figure_jobs.items()},
                           {k: j.result() for k, j in front_jobs.items()})


def _figure_jobs(cfg, quick, go, map_fn, designs_job, controller, grid_jobs, cf_job, vehicles, mc_jobs) -> dict:
    """Figure jobs in three batches by what they need (each batch one map, so the executor draws in parallel)."""
    run = map_fn or map

    def draw(specs: dict) -> dict:
        out = run(_draw, [(fn, args, FIGURE_FILES[key], kw) for key, (fn, args, kw) in specs.items()])
        return dict(zip(specs, out))

    def designs_batch() -> dict:
        d = designs_job.result()
        return draw({"3": (figs.figure3, (cfg, d), {"points": 20 if quick else 60}),
                     "4": (figs.figure4, (cfg, d), {}),
                     "5ab": (figs.figure5, (cfg, d), {"n": 10 if quick else 30}),
                     "8": (fofigs.figure8, (cfg, [(f"n = {n:g}", make_controller("fo-skyhook", {"k_t": 190e3, "n": n}))
                                                  for n in (0.8, 0.9, 1.0, 1.1, 1.2)]), {})})

    def grids_batch() -> dict:
        g = {k: j.result() for k, j in grid_jobs.items()}
        return draw({"5cd": (gfigs.figure5cd, (g["tpCsky"], controller("tpCsky")), {}),
                     "10": (gfigs.figure10, (g, cf_job.result()), {}),
                     "11": (gfigs.figure11, (g["tiCsky"],), {}),
                     "13": (gfigs.figure13, (g["tifCsky"],), {})})

    def last_batch() -> dict:
        d = designs_job.result()
        ctl = {k: controller(k) for k in ("iCsky (optim.-A)", "iCsky (optim.-B)", "tpCsky", "tiCsky", "tifCsky")}
        conv = [("pCsky (man.)", make_controller("skyhook", {"c_t": cfg.c_t_manual})),
                ("pCsky (mod.)", make_controller("skyhook", {"c_t": d.ct60}))]
        practical = [(k, ctl[k]) for k in ("iCsky (optim.-A)", "iCsky (optim.-B)") if ctl.get(k) is not None]
        frame = pd.DataFrame([row for k in MC_SCHEMES if ctl.get(k) is not None for row in mc_jobs[k].result()])
        return draw({"9": (fofigs.figure9, (cfg, conv + practical + [("tpCsky (ours)", ctl["tpCsky"])]), {}),
                     "14": (fofigs.figure14, (cfg, [(k, ctl[k]) for k in ("iCsky (optim.-B)", "tiCsky", "tifCsky")
                                                    if ctl.get(k) is not None]), {}),
                     "15": (fofigs.figure15, (vehicles, frame), {})})

    batches = [go(designs_batch), go(grids_batch), go(last_batch)]

    class _Key:
        def __init__(self, job, key):
            self.job, self.key = job, key

        def result(self):
            return self.job.result()[self.key]

    return {key: _Key(b, key) for b, keys in zip(batches, (("3", "4", "5ab", "8"), ("5cd", "10", "11", "13"),
                                                              ("9", "14", "15"))) for key in keys}


def run_study(out: Path, seed: int | None = None, quick: bool = False) -> list[Path]:
    """Compute Tables 2–3, Section 7 and Figures 3–5, 8–11, 13–15; write them under ``out/NAME``."""
    from railtune.parallel import get_executor

    cfg = StudyConfig()
    if seed is not None:
        cfg = dataclasses.replace(cfg, seed=seed)
    if quick:
        cfg = dataclasses.replace(cfg, n_starts=3)
    with get_executor() as ex:
        # start the worker processes now, before any thread of this process (forking a threaded process is unsafe)
        ex.map(abs, [0, 0])
        everything = _compute(cfg, quick, ex.map, draw=True, slots=getattr(ex, "workers", None), pareto=True,
                              executor=ex)
        impl = implementation_table(cfg, everything.computed.controllers, map_fn=ex.map)
        pareto = everything.fronts
    c = everything.computed
    final = Path(out) / NAME
    with atomic_output_dir(final) as tmp:
        (tmp / "tables").mkdir()
        fig_dir = tmp / "figures"
        fig_dir.mkdir()
        c.table2.write_csv(tmp / "tables" / "table2.csv")
        c.table3.write_csv(tmp / "tables" / "table3.csv")
        c.robustness.write_csv(tmp / "tables" / "robustness.csv")
        (tmp / "tables" / "comfort.csv").write_text(c.comfort.to_csv(index=False, float_format="%.10g"))
        (tmp / "tables" / "implementation.csv").write_text(impl.to_csv(index=False, float_format="%.10g"))
        (tmp / "tables" / "fronts.csv").write_text(fronts.fronts_frame(pareto).to_csv(index=False,
                                                                                  float_format="%.10g"))
        fronts_png = fronts.fronts_figure(pareto, fig_dir / "fronts.png")
        written = {}
        for key, names in FIGURE_FILES.items():
            written[key] = [write_bytes_atomic(fig_dir / n, data) for n, data in zip(names, everything.figures[key])]
        f = {"3": written["3"][0], "4": written["4"][0], "5a": written["5ab"][0], "5b": written["5ab"][1],
             "5c": written["5cd"][0], "5d": written["5cd"][1], "8": written["8"][0], "9": written["9"][0],
             "10a": written["10"][0], "10b": written["10"][1], "11": written["11"][0], "13a": written["13"][0],
             "13b": written["13"][1], "14a": written["14"][0], "14b": written["14"][1], "15a": written["15"][0],
             "15b": written["15"][1], "15c": written["15"][2]}
        designs_kv = {"c_t60 [kN s/m]": f"{c.designs.ct60 / 1e3:.4f}",
                      "iCsky (man.) omega_fc [rad/s]": f"{c.designs.wfc_manual:.5f}"}
        for name, res in {**c.designs.optima, **c.fo_designs}.items():
            for k, o in enumerate(res.optima):
                designs_kv[f"{name} start {k}"] = (
                    f"x0={[round(float(v), 4) for v in o.start]} -> x={[round(float(v), 5) for v in o.x]}, "
                    f"RQ={o.objective:.5f} %g, feasible={o.feasible}, nit={o.nit}, nfev={o.nfev}")
        config = {"vehicle": dataclasses.asdict(cfg.vehicle), "gradient": dataclasses.asdict(cfg.gradient),
                  "irregularity": dataclasses.asdict(cfg.irregularity), "c_t_manual": cfg.c_t_manual,
                  "zeta_butterworth": cfg.zeta_butterworth, "deflection_limit_mm": cfg.deflection_limit_mm,
                  "n_starts": cfg.n_starts, "optimiser": "SLSQP", "quick": quick,
                  "monte_carlo_plants": len(c.vehicles)}
        manifest = build_manifest(NAME, config, cfg.seed)
        write_manifest(tmp / "manifest.json", manifest)
        captions = {
            "3": "Fig. 3 — iCsky (man.) trade-off along omega_fc",
            "4": "Fig. 4 — suspension deflection, conventional schemes",
            "5a": "Fig. 5(a) — iCsky optim-A: min damping and the 60 mm isoline",
            "5b": "Fig. 5(b) — iCsky optim-A: ride quality and the 60 mm isoline",
            "5c": "Fig. 5(c) — tpCsky: max deflection contours over (n, k_t)",
            "5d": "Fig. 5(d) — tpCsky: ride quality contours over (n, k_t)",
            "8": "Fig. 8 — effect of the fractional order on pure skyhook (exact)",
            "9": "Fig. 9 — tpCsky vs conventional schemes",
            "10a": "Fig. 10(a) — best ride quality per max-deflection level, basic schemes (grid search)",
            "10b": "Fig. 10(b) — the same, practical schemes, with the complementary filter (reconstruction)",
            "11": "Fig. 11 — tiCsky surfaces over (omega_fc, n)",
            "13a": "Fig. 13(a) — tifCsky ternary diagram, ride quality",
            "13b": "Fig. 13(b) — tifCsky ternary diagram, max deflection",
            "14a": "Fig. 14(a) — ride-quality transfer functions",
            "14b": "Fig. 14(b) — deflection responses",
            "15a": "Fig. 15(a) — nominal and perturbed design plants",
            "15b": "Fig. 15(b) — max deflection over the perturbed plants",
            "15c": "Fig. 15(c) — ride quality over the perturbed plants",
        }

        def figs(*keys: str) -> list[FigureBlock]:
            return [FigureBlock(f[k], captions[k]) for k in keys]

        assert set(captions) == {"3", "4", "5a", "5b", "5c", "5d", "8", "9", "10a", "10b", "11", "13a", "13b", "14a",
                                 "14b", "15a", "15b", "15c"}, "every figure is placed beside its table"
        sections = [
            Section("About", [Paragraph(
                "Zolotas & Goodall (2018), fractional-order skyhook damping for railway vehicles: the quarter-car "
                "study, integer and fractional order. Each cell: paper value, ours, deviation, tolerance, status; "
                "notes give the reason for every cell that is not a plain match.")]),
            # the paper's order, each table followed by its figures (those before a table in the paper too)
            Section("Table 2 — basic skyhook schemes", [ScorecardBlock(c.table2, "Table 2"), *figs("3", "4", "5a",
                                                                                                  "5b", "5c", "5d")]),
            Section("Table 3 — practical skyhook schemes", [ScorecardBlock(c.table3, "Table 3"), *figs(
                "8", "9", "10a", "10b", "11", "13a", "13b", "14a", "14b")]),
            Section("Section 7 — plant uncertainty", [ScorecardBlock(c.robustness, "plants within 60 mm"),
                                                      *figs("15a", "15b", "15c")]),
            Section("Beyond the paper — EN 12299 comfort", [
                Paragraph("EN 12299 mean comfort N_MV of every scheme beside the paper's ride quality: the body "
                          "acceleration weighted by W_b, the 95th percentile of 5-s r.m.s. values from the spectrum "
                          "(Gaussian, chi-square rule); N < 1 is 'very comfortable'. Not part of any scorecard."),
                TableBlock(c.comfort, "tables/comfort.csv", float_format=".4g")]),
            Section("Beyond the paper — on the train: sample rate and word length", [
                Paragraph("What each optimum design needs on a control unit: the lowest standard sample rate from "
                          "which the sampled-data ride quality (exact: zero-order hold, sampling before the update, "
                          "Tustin K(z), no computation delay) stays within 1 % of the continuous value, and at that "
                          "rate the smallest coefficient word keeping K(e^jwT) within 1 % in gain and phase, and the "
                          "smallest word of the whole fixed-point arithmetic (coefficients, states, and the rounding "
                          "noise they carry into the loop) keeping the sampled ride quality within 1 % of its "
                          "floating-point value, scaled for body accelerations up to 5 m/s^2 (a stated range). "
                          "Fractional designs run as an Oustaloup N=5 approximant on [1e-2, 1e2] rad/s; its own "
                          "error against the exact design is listed. Not part of any scorecard."),
                TableBlock(impl, "tables/implementation.csv", float_format=".4g")]),
            fronts.fronts_section(pareto, fronts_png, "fronts.csv"),
            Section("Approximation: exact vs rational approximants", [
                Paragraph("Every fractional design evaluated exactly and through Oustaloup approximants of orders "
                          "3, 5, 7 (and refined Oustaloup) on the paper's band; error = approximant - exact."),
                TableBlock(c.approximation, "metric errors of the approximants")]),
            Section("Designs and every local optimum", [KeyValueBlock(designs_kv, "seed " + str(cfg.seed))]),
            Section("Methods and conventions", [KeyValueBlock(CONVENTIONS, "")]),
            Section("Manifest", [KeyValueBlock({k: str(v) for k, v in manifest.items()}, "manifest.json")]),
        ]
        write_reports(tmp, "railtune — fo-skyhook-2018 reproduction", sections)
    return sorted(p for p in final.rglob("*") if p.is_file())
