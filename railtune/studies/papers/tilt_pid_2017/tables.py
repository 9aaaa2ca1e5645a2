"""tilt-pid-2017 scorecards of the printed controllers: Table 6 and §4.1, Table 5, rankings, constraints.

* :func:`table6` — Table 6 (GM, PM, ω_B, ‖S‖∞) on eq. (6): tolerances GM ±0.1 dB, PM ±2°, ω_B ±5 %,
  Ms ±3 % (rounding the printed Table 4 coefficients by half their last digit,
  ``shared/reference/tilt-design-plant.md``); four cells are paper errata (:data:`TABLE6_ERRATA`). Plus the
  §4.1 Ziegler–Nichols data k_u, T_u (:func:`ultimate_rows`).
* :func:`table5` — Table 5 on the full model at 58 m/s. Peaks, jerk and P_CT are compared with relative
  tolerances (:data:`TABLE5_REL_TOL`: Z-N rows 5 % — "a few per cent" — and CF rows 10 % — "about ±10 %",
  the agreement the reconstructed model is expected to give, ``tilt-vehicle-parameters.md``) plus half a
  printed unit; the r.m.s. deviations depend on the unprinted track layout / r.m.s. window and are
  ``unreproducible``; the stochastic cells are ``unreproducible`` (unknown weighting, one fixed
  realisation, ``comfort-and-track.md``) and are reported both as exact spectral values and as single-run
  mean ± s.d. over seeds, compared by ranking (:func:`ranking`). The footnote's non-tilting RQ 2.848 %g is
  ``unreproducible`` too.
* :func:`constraints_table` — the Table 3 constraints evaluated at the printed controllers.

Every function takes the :class:`~.compute.StudyResults` of :func:`~.compute.compute`.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from scipy.stats import spearmanr

from railtune.metrics.tilt import RealisationRideQuality, TiltMetrics
from railtune.report.scorecard import Scorecard, ScoreRow, compare, printed_tolerance
from railtune.studies.papers.tilt_pid_2017.compute import StudyResults
from railtune.studies.papers.tilt_pid_2017.config import NONTILTING, ZN_NAMES
from railtune.studies.papers.tilt_pid_2017.data import (
    TABLE3_CONSTRAINTS,
    TABLE4_CONTROLLERS,
    TABLE5,
    TABLE5_NONTILTING_RQ_PCT_G,
    TABLE6_MARGINS,
    ZN_ULTIMATE,
)

__all__ = ["TABLE6_TOLERANCE", "TABLE6_ERRATA", "table6", "ultimate_rows", "TABLE5_QUANTITIES", "TABLE5_REL_TOL",
           "table5", "ranking", "constraints_table"]

# ---------------------------------------------------------------------- Table 6 and §4.1
TABLE6_TOLERANCE: dict[str, tuple[str, float, str, str]] = {
    "gain_margin_db": ("abs", 0.1, "gain margin GM", "dB"),
    "phase_margin_deg": ("abs", 2.0, "phase margin PM", "deg"),
    "bandwidth_rad_s": ("rel", 0.05, "CL B/W omega_B (|S| first reaches 1/sqrt 2)", "rad/s"),
    "sensitivity_peak": ("rel", 0.03, "sensitivity peak ||S||inf", "abs"),
}
"""Table 6 quantity → (kind, tolerance, label, unit); tolerances from rounding the printed Table 4
coefficients by half their last digit (tilt-design-plant.md)."""

TABLE6_ERRATA: dict[tuple[str, str], str] = {
    ("CF1", "gain_margin_db"): "paper erratum: Ms 6.16 requires GM >= Ms/(Ms-1) = 1.19 (1.5 dB), so 1.45 dB is "
                               "impossible; the computed value is GM = 1.199 (1.57 dB), exactly the CF1 bound "
                               "'GM >= 1.2' of Table 3 remark (i)",
    ("CF2", "gain_margin_db"): "paper erratum: CF2 equals CF1 to 4 significant figures (Table 4; Table 5 gives them "
                               "identical performance); its GM sits on the same GM >= 1.2 bound as CF1's",
    ("CF2", "phase_margin_deg"): "paper erratum: CF2 is the same controller as CF1 (Table 4), so its PM cannot differ "
                                 "from CF1's 15 deg",
    ("CF2", "sensitivity_peak"): "paper erratum: CF2 is the same controller as CF1 (Table 4), so ||S||inf cannot "
                                 "differ from CF1's 6.16",
}
"""The four Table 6 cells the printed controllers cannot reproduce, with the reason (tilt-design-plant.md)."""

_TABLE6_NOTES: dict[tuple[str, str], str] = {
    ("CF2", "bandwidth_rad_s"): "erratum inside the tolerance: CF2 is CF1 to 4 s.f., so its omega_B equals CF1's; the "
                                "printed 4.16 lies within 5 % of it only by chance",
    ("CF4", "phase_margin_deg"): "the printed 44.9 deg violates CF4's own PM >= 45 deg constraint (Table 3); ours "
                                 "satisfies it",
}


def _loop_value(m: TiltMetrics, key: str) -> float | None:
    return m.as_dict()[key]


def table6(res: StudyResults) -> Scorecard:
    """Table 6 rows: ten controllers × (GM, PM, ω_B, ‖S‖∞) on eq. (6) (36 match, 4 erratum expected)."""
    rows: list[ScoreRow] = []
    for name, printed in TABLE6_MARGINS.items():
        m = res.metrics[name]
        for key, (kind, tol, label, unit) in TABLE6_TOLERANCE.items():
            paper = printed[key]
            ours = _loop_value(m, key)
            t = tol if kind == "abs" else tol * abs(paper)
            what = f"+-{tol:g} {unit}" if kind == "abs" else f"+-{100 * tol:g} %"
            base = f"tolerance {what} (half-digit rounding of the printed Table 4 coefficients)"
            if (name, key) in TABLE6_ERRATA:
                rows.append(compare("Table 6", name, label, unit, paper, ours, t, status="erratum",
                                    note=TABLE6_ERRATA[(name, key)] + "; " + base))
            else:
                note = "; ".join(x for x in (_TABLE6_NOTES.get((name, key), ""), base) if x)
                rows.append(compare("Table 6", name, label, unit, paper, ours, t, note=note))
    return Scorecard(rows)


def ultimate_rows(res: StudyResults) -> Scorecard:
    """§4.1: ultimate gain k_u and period T_u of eq. (6) against the printed 0.325 and 0.825 s."""
    spread = res.ultimate_spread
    rows = []
    for key, label, unit, ours in (("k_u", "ultimate gain k_u", "-", res.ultimate.k_u),
                                   ("T_u", "ultimate period T_u", "s", res.ultimate.T_u)):
        text = f"{ZN_ULTIMATE[key]:.3f}"
        half = printed_tolerance(text)
        rows.append(compare("Section 4.1 (Z-N)", "design plant eq. (6)", label, unit, ZN_ULTIMATE[key], ours,
                            half + spread[key], printed=text,
                            note=f"tolerance = half a printed unit {half:g} + first-order worst case {spread[key]:.3g} "
                                 f"over the half-digit rounding of eq. (6)'s printed numbers (the actuator '22' read "
                                 f"as 21.99 +- 0.05); deviation {100 * (ours / ZN_ULTIMATE[key] - 1):+.2f} %"))
    return Scorecard(rows)


# ---------------------------------------------------------------------- Table 5
#: Table 5 quantity key → (label, unit); the order of the paper's rows.
TABLE5_QUANTITIES: dict[str, tuple[str, str]] = {
    "rms_lateral_deviation_pct_g": ("lateral accel. r.m.s. deviation", "%g"),
    "peak_lateral_accel_pct_g": ("lateral accel. peak", "%g"),
    "rms_roll_deviation_rad_s": ("roll gyro r.m.s. deviation", "rad/s"),
    "peak_roll_rate_rad_s": ("roll gyro peak", "rad/s"),
    "peak_jerk_pct_g_s": ("P_CT peak jerk", "%g/s"),
    "pct_standing": ("P_CT standing", "% of passengers"),
    "pct_seated": ("P_CT seated", "% of passengers"),
}
#: Relative tolerances of the compared Table 5 cells: the agreement the reconstructed vehicle model is
#: expected to give (tilt-vehicle-parameters.md: Z-N "within a few per cent", CF "about ±10 %").
TABLE5_REL_TOL = {"zn": 0.05, "cf": 0.10}
_RMS_KEYS = ("rms_lateral_deviation_pct_g", "rms_roll_deviation_rad_s")
_RMS_REASON = ("unreproducible: the split of the 1200 m track, the r.m.s. window and the ideal reference are not "
               "printed (here: run window over 100+145+710+145+100 m, ideal = 40 % of the cant-deficiency profile "
               "and its roll rate); r.m.s. values scale with the window while peaks and P_CT do not depend on it")
_STOCH_REASON = ("unreproducible: the paper's stochastic cells come from one fixed 1200 m time realisation with an "
                 "unstated weighting and band (its four identical 7.5 % are the optimiser's constraint on that run); "
                 "ours: Sperling B_y on the passenger acceleration at the body c.o.g., y0 through (A7), band "
                 "{band} Hz; compare rankings (report)")


def _printed(value: float) -> str:
    return repr(float(value))


def _single_run_note(r: RealisationRideQuality, key: str, paper: float, length_m: float) -> str:
    vals = r.tilting_pct_g if key == "ride_quality_pct_g" else r.degradation_pct
    mean, sd = float(np.mean(vals)), float(np.std(vals, ddof=1))
    note = (f"single {length_m:g} m runs over {len(r.seeds)} seeds {r.seeds[0]}..{r.seeds[-1]}: mean {mean:.4g} +- "
            f"{sd:.3g} (s.d.), range {float(np.min(vals)):.4g}..{float(np.max(vals)):.4g}")
    if key == "ride_quality_degradation_pct" and sd > 0:       # absolute RQ levels differ by the unknown weighting
        note += f"; the paper's value is {(paper - mean) / sd:+.2f} s.d. from the single-run mean"
    return note


#: Known deviations of single Table 5 cells, appended to their notes.
_TABLE5_REASONS = {
    ("Z-N PID (Original)", "peak_roll_rate_rad_s"):
        "; the least damped loop: its roll-rate overshoot at the corners is the cell most sensitive to the "
        "unprinted corner rounding (the other 49 compared cells match with one rounding length)",
}


def table5(res: StudyResults) -> Scorecard:
    """Table 5 rows for the ten controllers plus the non-tilting footnote (see the module docstring)."""
    rows: list[ScoreRow] = []
    band = "{:g}-{:g}".format(*res.config.irregularity.band_hz)
    stoch = _STOCH_REASON.format(band=band)
    for name, printed in TABLE5.items():
        d = res.metrics[name].as_dict()
        rel = TABLE5_REL_TOL["zn" if name in ZN_NAMES else "cf"]
        group = "Z-N rows: 'a few per cent'" if name in ZN_NAMES else "CF rows: 'about +-10 %'"
        for key, (label, unit) in TABLE5_QUANTITIES.items():
            paper, ours = printed[key], d[key]
            dev = f"deviation {100 * (ours / paper - 1):+.1f} %"
            if key in _RMS_KEYS:
                rows.append(compare("Table 5", name, label, unit, paper, ours, None, status="unreproducible",
                                    note=f"{_RMS_REASON}; {dev}"))
                continue
            half = printed_tolerance(_printed(paper))
            scenario = (f"; curve with theta0_ddot kept, corners rounded over {res.config.curve.corner_rounding_m:g} m "
                        f"(identified on this table, TABLE5_CORNER_ROUNDING_M)"
                        if res.config.curve.corner_rounding_m > 0 and res.config.vehicle.include_theta0_ddot else "")
            extra = _TABLE5_REASONS.get((name, key), "")
            rows.append(compare("Table 5", name, label, unit, paper, ours, rel * abs(paper) + half,
                                note=f"tolerance {100 * rel:g} % of the paper value ({group}, reconstructed model) "
                                     f"+ half a printed unit; {dev}{scenario}{extra}"))
        r = res.realisations[name]
        for key, label, unit, exact, single in (
                ("ride_quality_pct_g", "ride quality, tilting", "%g", d["ride_quality_pct_g"], r.mean_tilting_pct_g),
                ("ride_quality_degradation_pct", "ride quality degradation", "%", d["ride_quality_degradation_pct"],
                 r.mean_degradation_pct)):
            paper = printed[key]
            rows.append(compare("Table 5", name, f"{label} (exact spectral)", unit, paper, exact, None,
                                status="unreproducible", note=stoch))
            rows.append(compare("Table 5", name, f"{label} (single-run mean)", unit, paper, single, None,
                                status="unreproducible",
                                note=stoch + "; " + _single_run_note(r, key, paper, res.config.realisation_length_m)))
    cfg = res.config
    rq0_runs = res.nontilting_single_run_pct_g
    rq0 = res.nontilting_exact_pct_g
    why = (f"unreproducible: the paper's reference value comes from one fixed 1200 m run with an unstated weighting "
           f"and band. Exact with Sperling B_y {rq0:.4g} %g ({rq0 * np.sqrt(2):.4g} if the one-sided spectrum were "
           f"doubled as Simulink 'noise power' - a guess), unweighted {res.nontilting_unweighted_pct_g:.4g} %g "
           f"(band {band} Hz)")
    rows.append(compare("Table 5 (footnote)", f"{NONTILTING} at {cfg.vehicle.speed:g} m/s", "ride quality (exact "
                        "spectral)", "%g", TABLE5_NONTILTING_RQ_PCT_G, rq0, None, status="unreproducible", note=why))
    rows.append(compare("Table 5 (footnote)", f"{NONTILTING} at {cfg.vehicle.speed:g} m/s", "ride quality "
                        "(single-run mean)", "%g", TABLE5_NONTILTING_RQ_PCT_G, float(np.mean(rq0_runs)), None,
                        status="unreproducible",
                        note=why + f"; single runs over {len(rq0_runs)} seeds: mean {np.mean(rq0_runs):.4g} +- "
                                   f"{np.std(rq0_runs, ddof=1):.3g} %g (s.d.)"))
    return Scorecard(rows)


# ---------------------------------------------------------------------- rankings and constraints
def _spearman(a: Iterable[float], b: Iterable[float]) -> float:
    return float(spearmanr(list(a), list(b)).statistic)


def ranking(res: StudyResults) -> dict[str, object]:
    """Ranking comparison of the ride-quality degradations with the paper's (Table 5, last row).

    Returns ``rows`` (per controller: paper, exact, single-run mean, s.d., z of the paper's value),
    ``spearman_exact``, ``spearman_single_run_mean``, ``spearman_per_seed`` (one per realisation: the
    ranking a single fixed run gives) and the same for the tilting RQ values.
    """
    names = list(TABLE5)
    paper = [TABLE5[n]["ride_quality_degradation_pct"] for n in names]
    exact = [res.metrics[n].ride_quality_degradation_pct for n in names]
    r = [res.realisations[n] for n in names]
    single = [x.mean_degradation_pct for x in r]
    per_seed = [_spearman(paper, [x.degradation_pct[k] for x in r]) for k in range(len(r[0].seeds))]
    rows = []
    for n, p, e, x in zip(names, paper, exact, r):
        sd = x.std_degradation_pct
        rows.append({"controller": n, "paper rqd [%]": p, "exact rqd [%]": e, "single-run mean [%]":
                     x.mean_degradation_pct, "single-run s.d. [%]": sd,
                     "paper z vs single runs": (p - x.mean_degradation_pct) / sd if sd > 0 else float("nan")})
    paper_rq = [TABLE5[n]["ride_quality_pct_g"] for n in names]
    return {
        "rows": rows,
        "spearman_exact": _spearman(paper, exact),
        "spearman_single_run_mean": _spearman(paper, single),
        "spearman_per_seed": per_seed,
        "spearman_rq_exact": _spearman(paper_rq, [res.metrics[n].ride_quality_pct_g for n in names]),
    }


def constraints_table(res: StudyResults) -> list[dict[str, object]]:
    """Table 3 constraints evaluated at the printed controllers (exact-spectral rqd and the single-run mean)."""
    out = []
    for name in TABLE4_CONTROLLERS:
        d = res.metrics[name].as_dict()
        gm = 10 ** (d["gain_margin_db"] / 20.0)
        c = TABLE3_CONSTRAINTS.get(name, {})
        checks = []
        values = {"gm": gm, "pm": d["phase_margin_deg"], "rqd": d["ride_quality_degradation_pct"],
                  "ms": d["sensitivity_peak"], "rs": d["robust_stability_peak"]}
        for k, bound in c.items():
            ok = values[k] >= bound if k in ("gm", "pm") else values[k] <= bound
            sym = ">=" if k in ("gm", "pm") else "<="
            verdict = "yes" if ok else ("on the bound (within 1 %)" if abs(values[k] / bound - 1) <= 0.01 else "NO")
            checks.append(f"{k} {values[k]:.4g} {sym} {bound:g}: {verdict}")
        out.append({"controller": name, "GM [-]": gm, "PM [deg]": d["phase_margin_deg"],
                    "||S||inf": d["sensitivity_peak"],
                    "||W_delta T||inf": d["robust_stability_peak"], "rqd exact [%]": d["ride_quality_degradation_pct"],
                    "rqd single-run mean [%]": res.realisations[name].mean_degradation_pct,
                    "Table 3 constraints": "; ".join(checks) if checks else "-"})
    return out
