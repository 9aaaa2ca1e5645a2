"""``railtune reproduce tilt-pid-2017``: compute, draw and write the tilt PID study atomically.

Output under ``out/tilt-pid-2017/``: ``tables/table5.csv`` and ``tables/table6.csv`` (scorecards),
``tables/precedence.csv`` (beyond the paper: tilt with precedence beside the nulling controllers),
``tables/implementation.csv`` (beyond the paper: CF7/CF8's lowest sample rate and word length),
``tables/robust.csv`` (beyond the paper: the robust PID / FO-PID and CF7/CF8 on P0-P4 × three speeds),
``figures/*.png``, ``report.html`` (self-contained), ``report.md`` and ``manifest.json``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pandas as pd

from railtune.comfort.ride_quality import G
from railtune.parallel import concurrent_jobs, get_executor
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
from railtune.studies.papers.tilt_pid_2017 import figures as figs
from railtune.studies.papers.tilt_pid_2017 import implementation, precedence, robust
from railtune.studies.papers.tilt_pid_2017.comfort import comfort_frame
from railtune.studies.papers.tilt_pid_2017.compute import StudyResults, compute
from railtune.studies.papers.tilt_pid_2017.config import NAME, StudyConfig
from railtune.studies.papers.tilt_pid_2017.data import TABLE3_CONSTRAINTS
from railtune.studies.papers.tilt_pid_2017.tables import (
    TABLE5_REL_TOL,
    TABLE6_TOLERANCE,
    constraints_table,
    ranking,
    table5,
    table6,
    ultimate_rows,
)

__all__ = ["run_study", "CONVENTIONS", "ERRATA_TEXT", "NAME", "QUICK", "DPI"]

#: Settings of ``quick=True`` (tests): fewer and coarser-sampled realisations, a coarser frequency grid.
QUICK = {"n_seeds": 3, "points_per_decade": 50, "realisation_dt": 0.01}
#: PNG resolution of the figures (``quick``: a draft resolution).
DPI = {False: 150.0, True: 60.0}

CONVENTIONS = {
    "design plant": "eq. (6) in the verified numerator/denominator arrangement (8 zeros incl. NMP +6.02, +29.36; "
                    "11 poles; G(0) = +0.84), delta_ti [rad] -> effective cant deficiency y_ecd [rad]; loop "
                    "L = K G with ordinary negative feedback",
    "PID form": "eq. (10) with the derivative filter corrected: K = kp (1 + 1/(ti s) + td s/(s/N + 1)), N = 1000 "
                "rad/s; every Table 4 controller fits it exactly (PID.from_transfer_function)",
    "Table 6 definitions": "GM at the phase crossover nearest 0 dB (MATLAB margin); PM the smallest over gain "
                           "crossovers; 'CL B/W' = omega_B where |S| first rises to 1/sqrt(2) (not the -3 dB point "
                           "of T); ||S||inf; ||W_delta T||inf with W_delta of eq. (15)",
    "Z-N (section 4.1)": "k_u, T_u of eq. (6) under proportional feedback (phase crossover, verified by closed-loop "
                         "poles at 0.999/1.001 k_u); original kp 0.6 k_u, ti 0.5 T_u, td 0.125 T_u; detuned "
                         "ti 0.25 T_u",
    "vehicle model": "13-state end view (A1)-(A7) with the seed's typos corrected; missing parameters identified "
                     "from eq. (6) (tilt-vehicle-parameters.md); theta0'' terms left out (impulses on linear "
                     "transitions); loop closed around the full model for Table 5",
    "curve (Table 2)": "6 deg cant, R = 1000 m, 145 m linear transitions at 58 m/s; layout 100 + 145 + 710 + 145 + "
                       "100 m (not printed: r.m.s. values depend on it, peaks and P_CT do not); exact responses on a "
                       "5 ms grid by modal superposition",
    "Table 5 deterministic": "peak |y''_vm| (eq. (8)) and peak |absolute roll rate| over the run; r.m.s. of "
                             "y''_vm minus 40 % of the cant-deficiency profile and of the roll rate minus its "
                             "ideal; P_CT (EN 12299, Appendix 2) on the entry transition, no pre-filter",
    "Table 5 tolerances": "Z-N rows 5 % of the paper value, CF rows 12 %, each + half a printed unit: the "
                          "agreement the reconstructed model is expected to give (Z-N 'a few per cent', CF 'about "
                          "+-10 %'); cells outside are reported as mismatch with the measured deviation",
    "ride quality (unknown weighting)": "the paper says only 'W_Z Sperling index TF'. Ours: Sperling B_y (lateral) "
                                        "on the passenger acceleration at the body c.o.g., irregularity Omega_l/n^3 "
                                        "(Omega_l = 0.33e-8 m) entering through y0 and the wheelset filter (A7), band "
                                        "0.1-20 Hz, exact spectral integral. 2 646 combinations of weighting, signal, "
                                        "input path and band were scored against Table 5: this one fits best and "
                                        "ranks the controllers as the paper does, but its degradations are 1.5-2x "
                                        "the paper's; EN 12299/ISO Wd is ruled out",
    "ride quality (single realisation)": "the paper evidently used one fixed 1200 m realisation (20.7 s): a single "
                                         "run's degradation has an s.d. of 3-15 points across seeds, all controllers "
                                         "moving together, and its four identical '7.5 %' values are the optimiser's "
                                         "constraint evaluated on that same run. We report the exact spectral value "
                                         "and the single-run mean +- s.d. over seeded runs, and compare rankings "
                                         "(Spearman); the stochastic cells are 'unreproducible'",
    "degradation": "rqd = 100 (RQ_tilting / RQ_non-tilting - 1), the non-tilting vehicle at the same 58 m/s with the "
                   "same weighting (and, for single runs, the same realisation); bound 7.5 %",
    "seeds": "single runs use seeds seed, seed + 1, ..., seed + n_seeds - 1 (Gaussian harmonic amplitudes, inverse "
             "FFT, exact first-order-hold simulation)",
}

ERRATA_TEXT = {
    "Table 6, CF1 GM 1.45 dB": "impossible with its own ||S||inf = 6.16 (needs GM >= Ms/(Ms - 1), 1.5 dB); the "
                               "printed controller gives 1.57 dB = GM 1.2, the CF1 'absolute stability' bound",
    "Table 6, CF2 GM/PM/||S||inf (and omega_B)": "CF2 equals CF1 to 4 significant figures (Table 4) and Table 5 gives "
                                                 "them identical performance, so its margins cannot differ from "
                                                 "CF1's; omega_B 4.16 happens to lie within the 5 % tolerance",
    "Table 6, CF4 PM 44.9 deg": "violates CF4's own PM >= 45 deg constraint; the printed controller gives 45.7 deg",
    "Table 3 / section 4.2 remark (i)": "CF1/CF2 'at least absolute stability' is said to mean GM >= 1.2, PM >= 20 "
                                        "deg, but both print PM 15 deg or less",
    "eq. (6)": "the PDF layout of the fraction is garbled; the verified arrangement puts (s + 40.73)(s - 29.36)"
               "(s - 6.02) and the two last quadratics in the numerator",
    "eq. (10)": "the derivative term is printed 'td s/(s + 1)'; the text's 1000 rad/s cut-off and Table 4 give "
                "td s/(s/1000 + 1)",
    "Appendix 1": "(A2) 'K - s_y' is k_sy and its damping term lacks -y_b' - h2 theta_b'; (A3) c_sy sign; (A4) delta_a "
                  "is delta_t; (A5) left side is theta_r'; Appendix 2 writes the jerk term as theta''",
    "section 4.1 lambda": "lambda1, lambda2 = 0.6, 0.4 is the rounded design intent; eq. (6) needs 0.6154, 0.3852",
}


def _frame(rows: list[dict]) -> pd.DataFrame:
    return pd.DataFrame(rows)


def run_study(out: Path, seed: int | None = None, quick: bool = False) -> list[Path]:
    """Compute Tables 5–6 (+ §4.1 Z-N data) and Figs 4–7, 12, 13; write them under ``out/tilt-pid-2017``.

    ``seed`` is the first realisation seed (default :attr:`StudyConfig.seed`); ``quick`` uses
    :data:`QUICK` (fewer, coarser-sampled realisations, coarser frequency grid) and draft-resolution
    figures. Returns the written files, sorted.
    """
    cfg = StudyConfig()
    if seed is not None:
        cfg = dataclasses.replace(cfg, seed=seed)
    if quick:
        cfg = dataclasses.replace(cfg, **QUICK)
    res = compute(cfg)
    from railtune.studies.papers.tilt_pid_2017 import design
    from railtune.studies.papers.tilt_pid_2017.design_tables import design_tables

    with get_executor() as ex:
        # the worker processes start now, before any thread of this process (forking a threaded process is unsafe)
        ex.map(abs, [0, 0])
        # three independent parts as concurrent jobs on the one executor: their maps keep its workers busy together
        # where one part alone leaves one idle (2 robust starts, 2 implementation rows); each number is computed by
        # the same functions from the same inputs as one after the other
        with concurrent_jobs(ex, "tilt-pid", max_workers=3) as submit:
            ddata_job = submit(design.compute_design_study, bool(quick), cfg.seed, map_fn=ex.map, vehicle=cfg.vehicle,
                               curve=cfg.curve)
            impl_job = submit(implementation.implementation_table, cfg, map_fn=ex.map)
            rob_job = submit(robust.robust_data, bool(quick), cfg.seed, map_fn=ex.map)
            ddata, impl, rob = ddata_job.result(), impl_job.result(), rob_job.result()
    dtables = design_tables(bool(quick), cfg.seed, data=ddata)
    fo = ((ddata.get("fopid") or {}).get("CF8") or {}).get("result")
    prec = precedence.precedence_data(cfg.vehicle, cfg.curve, bool(quick), cfg.seed,
                                      fo.controller if fo is not None and fo.best is not None else None)
    t6 = table6(res) + ultimate_rows(res)
    t5 = table5(res)
    rk = ranking(res)
    final = Path(out) / NAME
    with atomic_output_dir(final) as tmp:
        (tmp / "tables").mkdir()
        (tmp / "figures").mkdir()
        t5.write_csv(tmp / "tables" / "table5.csv")
        t6.write_csv(tmp / "tables" / "table6.csv")
        precedence.write_frame(prec["frame"], tmp / "tables" / "precedence.csv")
        (tmp / "tables" / "implementation.csv").write_text(impl.to_csv(index=False, float_format="%.10g"))
        (tmp / "tables" / "robust.csv").write_text(rob["verdicts"].to_csv(index=False, float_format="%.10g"))
        (tmp / "tables" / "comfort.csv").write_text(comfort_frame(res).to_csv(index=False, float_format="%.10g"))
        for key, fname in (("Table 4", "table4.csv"), ("CF designs", "cf_designs.csv"), ("Table 8", "table8.csv"),
                           ("Table 9", "table9.csv")):
            dtables[key].write_csv(tmp / "tables" / fname)
        fd = tmp / "figures"
        fig14 = figs.figure14(ddata["robustness"]["open_loops"], fd / "fig14.png")
        fig15 = figs.figure15(ddata["robustness"]["fragility"], fd / "fig15.png")
        dpi = DPI[bool(quick)]
        fig4 = figs.figure4(res, fd / "fig4.png", dpi=dpi)
        fig5ab, fig5c = figs.figure5(res, fd / "fig5ab.png", fd / "fig5c.png", dpi=dpi)
        fig6 = figs.figure6(res, fd / "fig6.png", dpi=dpi)
        fig7ace, fig7bdf = figs.figure7(res, fd / "fig7ace.png", fd / "fig7bdf.png", dpi=dpi)
        fig12 = figs.figure12(res, fd / "fig12.png", dpi=dpi)
        fig13 = figs.figure13(res, fd / "fig13.png", dpi=dpi)
        figr = figs.figure_ranking(res, fd / "ranking.png", dpi=dpi)
        figp = precedence.transition_figure(prec, fd / "precedence.png", dpi=dpi)
        config = {**config_dict(cfg), "quick": quick,
                  "design": {"n_starts": ddata["designs"].get("n_starts") if isinstance(ddata["designs"], dict)
                             else None}}
        manifest = build_manifest(NAME, config, cfg.seed)
        write_manifest(tmp / "manifest.json", manifest)
        figures = {
            "4": FigureBlock(fig4, "Fig. 4 - pole-zero map of eq. (6); the two NMP zeros +6.02 and +29.36 limit the "
                                   "bandwidth"),
            "5ab": FigureBlock(fig5ab, "Fig. 5(a)-(b) - |L|, |S|, |T| of the Z-N original and detuned loops"),
            "5c": FigureBlock(fig5c, "Fig. 5(c) - deterministic lateral acceleration, Z-N controllers"),
            "6": FigureBlock(fig6, "Fig. 6 - Bode plots of the Table 4 controllers"),
            "7ace": FigureBlock(fig7ace, "Fig. 7(a)(c)(e) - deterministic lateral acceleration, CF1-CF8"),
            "7bdf": FigureBlock(fig7bdf, "Fig. 7(b)(d)(f) - Nichols plots of the compensated open loops"),
            "12": FigureBlock(fig12, "Fig. 12 - sensitivity magnitude of CF4-CF8"),
            "13": FigureBlock(fig13, "Fig. 13 - complementary sensitivity with the W_delta bound (CF8 is the only "
                                     "controller with ||W_delta T||inf <= 1)"),
            "ranking": FigureBlock(figr, "Ride-quality degradation, ours vs Table 5 (ranking comparison)"),
            "14": FigureBlock(fig14, "Fig. 14 - compensated open loops on the perturbed plants P0-P4"),
            "15": FigureBlock(fig15, "Fig. 15 - controller fragility CP1-CP4: P_CT and peak acceleration vs "
                                     "degradation"),
        }
        design_sections = {
            "Table 4": Section("Table 4 - CF1-CF8 re-optimised on our model", [
                ScorecardBlock(dtables["Table 4"], "tables/table4.csv"), figures["6"]]),
            "CF designs": Section("CF designs - constraints checked independently, objective vs the paper's "
                                  "controller", [ScorecardBlock(dtables["CF designs"], "tables/cf_designs.csv")]),
            "Table 8": Section("Table 8 - ride-quality degradation under plant perturbation",
                               [ScorecardBlock(dtables["Table 8"], "tables/table8.csv"), figures["14"]]),
            "Table 9": Section("Table 9 - P_CT (standing) under plant perturbation",
                               [ScorecardBlock(dtables["Table 9"], "tables/table9.csv"), figures["15"]]),
        }
        beyond = [
            Section("Beyond the paper - fractional-order PID", [KeyValueBlock(
                {k: str(v) for k, v in _fopid_summary(ddata).items()}, "FO-PID under the CF7/CF8 constraints")]),
            precedence.precedence_section(prec, figp, "precedence.csv"),
            robust.robust_section(rob, "robust.csv"),
            implementation.implementation_section(impl, "implementation.csv"),
        ]
        sections = _sections(res, t5, t6, rk, manifest, figures, design_sections, beyond)
        title = "railtune - tilt-pid-2017 reproduction"
        write_reports(tmp, title, sections)
    return sorted(p for p in final.rglob("*") if p.is_file())


def config_dict(cfg: StudyConfig) -> dict[str, object]:
    """The configuration as plain data for the manifest."""
    return {"vehicle": dataclasses.asdict(cfg.vehicle), "curve": dataclasses.asdict(cfg.curve),
            "irregularity": dataclasses.asdict(cfg.irregularity), "weighting": cfg.weighting,
            "n_seeds": cfg.n_seeds, "seeds": list(cfg.seeds), "realisation_length_m": cfg.realisation_length_m,
            "realisation_dt": cfg.realisation_dt,
            "points_per_decade": cfg.points_per_decade, "dt": cfg.dt, "table5_rel_tol": dict(TABLE5_REL_TOL),
            "table6_tolerance": {k: [v[0], v[1]] for k, v in TABLE6_TOLERANCE.items()}, "g": G}


def _fopid_summary(ddata: dict) -> dict:
    out = {}
    fo = ddata.get("fopid") or {}
    for key, value in fo.items():
        if "time" in key or "elapsed" in key:
            continue
        if isinstance(value, (str, int, float, bool)) or value is None:
            out[key] = value
        elif isinstance(value, dict):
            for k2, v2 in value.items():
                if "time" in k2 or "elapsed" in k2:
                    continue
                if isinstance(v2, (str, int, float, bool)) or v2 is None:
                    out[f"{key}.{k2}"] = v2
    # (timings stay out: the report must be byte-identical for the same study and seed)
    return out


def _summary(card) -> str:
    return ", ".join(f"{k} {v}" for k, v in card.summary().items() if v)


def _constraints_text(res: StudyResults) -> str:
    rqd = {n: res.metrics[n].ride_quality_degradation_pct for n, c in TABLE3_CONSTRAINTS.items() if "rqd" in c}
    failing = [n for n, v in rqd.items() if v > 7.5]
    robust = [n for n, m in res.metrics.items() if m.robust_stability_peak <= 1.0]
    return ("Margin constraints are evaluated at the printed (rounded) controllers, so an active constraint shows as "
            "'on the bound' within 1 %. ||W_delta T||inf <= 1 holds for: " + (", ".join(robust) or "none") + ". "
            "The rqd <= 7.5 % constraint (exact spectral convention) fails for: " + (", ".join(failing) or "none") +
            " - that convention is stricter than the paper's single fixed run, so designs re-optimised under it "
            "would differ from Table 4.")


def _sections(res: StudyResults, t5, t6, rk: dict, manifest: dict, figures: dict, design: dict,
              beyond: list[Section]) -> list[Section]:
    """The report in the paper's order (section 4.1, Tables 4, 5, 6, section 5.2, Tables 8, 9), each table followed
    by its figures, then what goes beyond the paper, then methods, errata and the manifest."""
    cfg = res.config
    t6_only = t6.__class__([r for r in t6 if r.table == "Table 6"])
    zn = {}
    for name, pid in res.zn_computed.items():
        printed = res.pids[name]
        zn[f"{name}: kp, ti, td (ours from k_u, T_u)"] = f"{pid.kp:.5g}, {pid.ti:.5g} s, {pid.td:.5g} s"
        zn[f"{name}: kp, ti, td (Table 4 fitted)"] = f"{printed.kp:.5g}, {printed.ti:.5g} s, {printed.td:.5g} s"
    zn = {"k_u (ours / paper)": f"{res.ultimate.k_u:.5g} / 0.325", "T_u [s] (ours / paper)": f"{res.ultimate.T_u:.5g} "
          "/ 0.825", **zn}
    rank_kv = {
        "Spearman rho, exact spectral degradations vs paper": f"{rk['spearman_exact']:.4f}",
        "Spearman rho, single-run mean degradations vs paper": f"{rk['spearman_single_run_mean']:.4f}",
        "Spearman rho of each single run vs paper (min / median / max)":
            "{:.3f} / {:.3f} / {:.3f}".format(min(rk["spearman_per_seed"]), float(pd.Series(rk["spearman_per_seed"])
                                              .median()), max(rk["spearman_per_seed"])),
        "Spearman rho, exact tilting RQ vs paper": f"{rk['spearman_rq_exact']:.4f}",
        "non-tilting RQ at 58 m/s (exact B_y / paper)": f"{res.nontilting_exact_pct_g:.4f} / 2.848 %g",
        "realisation seeds": f"{cfg.seeds[0]}..{cfg.seeds[-1]} ({len(cfg.seeds)} runs of "
                             f"{cfg.realisation_length_m:g} m)",
    }
    return [
        Section("About", [Paragraph(
            "Hassan, Zolotas & Margetts (2017), Optimised PID control for tilting trains: the ARB tilt vehicle with "
            "nulling-type (partial, 60 %) tilt control. This run evaluates the ten printed Table 4 controllers on the "
            "design plant eq. (6) (Table 6, section 4.1) and on the full end-view model at 58 m/s (Table 5), "
            "re-optimises CF1-CF8 (Table 4), assesses the perturbed plants and controllers (Tables 8-9, "
            "Figs 14-15), adds a fractional-order PID, and draws Figs 4-7, 12 and 13. Each cell: paper value, "
            "ours, deviation, tolerance, status. "
            f"Table 6: {_summary(t6_only)}. Section 4.1: {_summary(t6[len(t6_only):])}. Table 5: {_summary(t5)}.")]),
        Section("Ziegler-Nichols design (section 4.1) and the design plant eq. (6)", [
            KeyValueBlock(zn, ""), figures["4"], figures["5ab"], figures["5c"]]),
        design["Table 4"],
        design["CF designs"],
        Section("Table 3 constraints at the printed controllers", [
            Paragraph(_constraints_text(res)),
            TableBlock(_frame(constraints_table(res)), "", float_format=".4g")]),
        Section("Table 5 - tilt performance on the full model", [ScorecardBlock(t5, "tables/table5.csv")]),
        Section("Ride-quality degradation: ranking comparison", [
            Paragraph("The stochastic cells cannot be matched digit for digit (see Conventions). What can be compared "
                      "is the order in which the controllers degrade ride quality: Spearman rank correlation of our "
                      "degradations with the paper's."),
            KeyValueBlock(rank_kv, "rank correlations"),
            TableBlock(_frame(rk["rows"]), "per controller (z: paper's value in single-run standard deviations)",
                       float_format=".4g"), figures["ranking"]]),
        Section("Table 6 - stability margins (and section 4.1 Z-N data)", [
            ScorecardBlock(t6, "tables/table6.csv"), figures["7ace"], figures["7bdf"]]),
        Section("Section 5.2 - sensitivity and robust stability of the nominal loops", [figures["12"], figures["13"]]),
        design["Table 8"],
        design["Table 9"],
        Section("Beyond the paper - EN 12299 comfort", [
            Paragraph("EN 12299 mean comfort N_MV of every controller beside the paper's ride quality: the passenger "
                      "lateral acceleration on the irregularity weighted by W_d, the 95th percentile of 5-s r.m.s. "
                      "values from the spectrum (Gaussian, chi-square rule). Not part of any scorecard."),
            TableBlock(comfort_frame(res), "tables/comfort.csv", float_format=".4g")]),
        *beyond,
        Section("Methods and conventions", [KeyValueBlock(CONVENTIONS, "")]),
        Section("Paper errata", [KeyValueBlock(ERRATA_TEXT, "")]),
        Section("Manifest", [KeyValueBlock({k: str(v) for k, v in manifest.items()}, "manifest.json")]),
    ]
