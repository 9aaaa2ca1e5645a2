"""Beyond the paper: tilt with precedence, the industrial baseline, beside the paper's nulling controllers.

The seed (§1) calls command-driven tilt with precedence the accepted industrial practice and optimises the
simpler nulling scheme. This section puts both on the same vehicle, curve and track with the same metrics:

* the precedence filter designed with the tilt design machinery (:func:`railtune.design.tilt_precedence.
  design_precedence`: min P_CT standing s.t. rqd ≤ 7.5 %, every filter order 1–4, the CF problems' scenario),
  its gain κ then fixed on the nominal vehicle (a train does not re-calibrate on a perturbed plant); the best
  order re-tuned on Table 5's scenario is shown beside it (measured: 0.407 Hz, P_CT 43.6 % against 49.8 %);
* the following vehicle (25 m preview) and the leading vehicle (no preview, the same filter), beside Z-N
  detuned, CF7, CF8 (the printed Table 4 controllers) and our FO-PID (CF8 constraints), nominal and P1–P4,
  on Table 5's scenario; the non-tilting vehicle at 58 m/s and at its reduced 45 m/s as references;
* one sentence per metric naming the winner (computed from the table), and the published trends checked.

No published precedence-vs-nulling number for this vehicle could be read (``shared/reference/
tilt-precedence.md`` §4: not retrieved), so the section compares trends, not values.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from railtune.design.tilt_precedence import design_precedence, precedence_problem
from railtune.metrics.tilt import assess_tilt
from railtune.metrics.tilt_evaluator import evaluator
from railtune.metrics.tilt_precedence import servo_delay_s, with_fixed_kappa
from railtune.models.tilt import TiltEndView
from railtune.report import FigureBlock, Paragraph, Section, TableBlock
from railtune.report.figures import DEFAULT_DPI, new_figure, save_figure, style
from railtune.robustness.tilt import plant_robustness
from railtune.studies.papers.tilt_pid_2017.design import paper_pid
from railtune.track.curve import CurveProfile

__all__ = ["precedence_data", "precedence_section", "METRICS", "FOLLOWING", "LEADING"]

FOLLOWING, LEADING = "precedence (following)", "precedence (leading)"
NULLING = {"Z-N detuned": "Z-N PID (De-tuned)", "CF7": "CF7", "CF8": "CF8"}
#: The compared metrics: key → (label, unit).
METRICS: dict[str, tuple[str, str]] = {
    "peak_lateral_accel_pct_g": ("peak lateral acceleration", "%g"),
    "peak_jerk_pct_g_s": ("jerk (P_CT)", "%g/s"),
    "peak_roll_rate_rad_s": ("peak roll gyro", "rad/s"),
    "pct_standing": ("P_CT standing", "%"),
    "pct_seated": ("P_CT seated", "%"),
    "ride_quality_degradation_pct": ("ride-quality degradation", "%"),
}
_COLUMNS = ("scheme", "plant", "stable", *METRICS, "phase_margin_deg", "sensitivity_peak")


def precedence_data(vehicle: TiltEndView, curve: CurveProfile, quick: bool, seed: int,
                    fopid: Any = None) -> dict[str, Any]:
    """The designs, the comparison frame (scheme × plant) and the references (module docstring)."""
    design = design_precedence(n_starts=2 if quick else 4, seed=seed, quick=quick)
    # the best order re-tuned on the assessment scenario, from the CF-scenario optimum: the headroom of a
    # filter tuned where it is assessed (the comparison keeps the CF-scenario design, as for the FO-PID)
    best = design.best
    retuned = precedence_problem(design.best_order, vehicle=vehicle, curve=curve, name="retuned").solve(
        starts=np.array([[best.params["cutoff_hz"]]]), n_starts=1, seed=seed, quick=quick)
    follow = with_fixed_kappa(design.controller, vehicle)
    schemes: dict[str, Any] = {FOLLOWING: follow, LEADING: dataclasses.replace(follow, leading=True)}
    schemes.update({k: paper_pid(v) for k, v in NULLING.items()})
    if fopid is not None:
        schemes["FO-PID (CF8)"] = fopid
    frame = plant_robustness(schemes, base=vehicle, curve=curve).rename(columns={"controller": "scheme"})
    refs = []
    for speed in (vehicle.speed, 45.0):
        veh = vehicle.with_speed(speed)
        m = assess_tilt(None, veh, dataclasses.replace(curve, speed=speed)).as_dict()
        refs.append({"scheme": f"non-tilting {speed:g} m/s", "plant": "P0", "stable": True, **m})
    frame = pd.concat([pd.DataFrame(refs), frame], ignore_index=True)
    return {"design": design, "retuned": retuned, "schemes": schemes, "frame": frame[list(_COLUMNS)],
            "vehicle": vehicle, "curve": curve}


def verdicts(frame: pd.DataFrame) -> list[str]:
    """One sentence per metric: which tilting scheme wins on the nominal plant, and the worst case over P0–P4."""
    tilting = frame[~frame["scheme"].str.startswith("non-tilting")]
    nominal = tilting[tilting["plant"] == "P0"].set_index("scheme")
    out = []
    for key, (label, unit) in METRICS.items():
        col = nominal[key].astype(float)
        win = col.idxmin()
        null = col[[s for s in col.index if not s.startswith("precedence")]]
        worst = tilting.groupby("scheme")[key].max()
        out.append(f"{label}: {win} wins ({col[win]:.3g} {unit}); best nulling {null.idxmin()} "
                   f"{null.min():.3g} {unit}; following {col[FOLLOWING]:.3g}, leading {col[LEADING]:.3g}. "
                   f"Worst over P0-P4: {worst.idxmin()} is best ({worst.min():.3g} {unit}).")
    return out


def trends(frame: pd.DataFrame) -> pd.DataFrame:
    """Published trends (sources in the rows) and whether our numbers agree."""
    nom = frame[frame["plant"] == "P0"].set_index("scheme")
    p = nom["pct_standing"].astype(float)
    nulls = p[[s for s in p.index if not s.startswith(("precedence", "non-tilting"))]]
    nt45 = p[[s for s in p.index if s.startswith("non-tilting 45")]].iloc[0]
    rqd = float(nom.loc[FOLLOWING, "ride_quality_degradation_pct"])
    rows = [
        ("the leading vehicle is the hard case: no preview (seed §1; Persson, Goodall & Sasaki 2009)",
         f"P_CT leading {p[LEADING]:.1f} % vs following {p[FOLLOWING]:.1f} %", p[LEADING] > p[FOLLOWING]),
        ("precedence gives faster transitions than nulling without degrading ride quality (seed §1)",
         f"following {p[FOLLOWING]:.1f} % at rqd {rqd:.1f} % vs best nulling {nulls.min():.1f} %",
         p[FOLLOWING] < nulls.min() and rqd <= 7.5),
        ("60 % tilt at 58 m/s cannot keep transition comfort at the non-tilting 45 m/s level (seed; Goodall, "
         "Zolotas & Evans 2000)", f"best tilting {min(p[FOLLOWING], nulls.min()):.1f} % vs non-tilting 45 m/s "
         f"{nt45:.1f} %", min(p[FOLLOWING], nulls.min()) > nt45),
    ]
    return pd.DataFrame([{"published trend": t, "ours": o, "agrees": bool(a)} for t, o, a in rows])


def transition_figure(data: Mapping[str, Any], path: Path, dpi: float = DEFAULT_DPI) -> Path:
    """Passenger lateral acceleration and roll gyro on the entry transition, every scheme, nominal plant."""
    vehicle, curve = data["vehicle"], data["curve"]
    ev = evaluator(vehicle, curve)
    t0, t1 = curve.entry_start - 1.0, curve.entry_end + 3.0
    with style():
        fig, (ax_a, ax_r) = new_figure(1, 2, figsize=(10.0, 3.8))
        t, a, r = ev.curve_signals(None)
        k = (t >= t0) & (t <= t1)
        ax_a.plot(t[k], 100 * a[k] / vehicle.g, color="0.6", lw=1.0, label="non-tilting")
        ax_a.plot(t[k], 100 * ev.ideal_accel[k] / vehicle.g, "k--", lw=0.9, label="ideal 60 % tilt")
        ax_r.plot(t[k], r[k], color="0.6", lw=1.0)
        ax_r.plot(t[k], ev.ideal_roll[k], "k--", lw=0.9)
        for name, ctrl in data["schemes"].items():
            _, a, r = ev.curve_signals(ctrl)
            style_ = "-" if name.startswith("precedence") else ":"
            ax_a.plot(t[k], 100 * a[k] / vehicle.g, style_, lw=1.2, label=name)
            ax_r.plot(t[k], r[k], style_, lw=1.2)
        ax_a.set_xlabel("time [s]")
        ax_a.set_ylabel("passenger lateral acceleration [%g]")
        ax_r.set_xlabel("time [s]")
        ax_r.set_ylabel("roll gyro [rad/s]")
        ax_a.legend(fontsize=7)
        fig.suptitle("Curve entry: tilt with precedence (solid) vs nulling (dotted), nominal vehicle")
        return save_figure(fig, path, dpi=dpi)


def precedence_section(data: Mapping[str, Any], figure: Path, csv_name: str) -> Section:
    """The report section (module docstring)."""
    d = data["design"]
    c = data["schemes"][FOLLOWING]
    timing = c.timing(data["vehicle"].speed, servo_delay_s(data["vehicle"]))
    about = (f"Command-driven tilt with precedence (shared/reference/tilt-precedence.md): the cant deficiency "
             f"measured {c.preview_m:g} m ahead (bogie-plane acceleration through the wheelset kinematics), a "
             f"{c.filter_type} low pass of order {c.filter_order} at {c.cutoff_hz:.3f} Hz (tau_f "
             f"{timing.filter_delay_s:.3f} s), preview {timing.preview_s:.3f} s, command delay "
             f"{timing.command_delay_s:.3f} s, residual lag {timing.residual_lag_s:.3f} s, kappa {c.kappa:.4f} "
             "(calibrated on the nominal vehicle, then fixed), the ARB servo (A6) as the local loop. The filter was "
             "designed as CF7's trade-off (min P_CT standing, rqd <= 7.5 %) for each order; the leading vehicle "
             "keeps the same filter without preview. Loop columns: the local loop for precedence, L = K G for "
             "nulling. No published precedence-vs-nulling figure for this vehicle was reachable, so the trends "
             "below are compared, not values.")
    rows = [{"scenario": "CF problems", **r} for r in d.rows()]
    rt = data["retuned"]
    if rt.best is not None:
        rows.append({"scenario": "Table 5 (re-tuned)", "filter_order": d.best_order, "feasible": True,
                     "cutoff_hz": rt.params["cutoff_hz"], **(rt.problem.metrics(rt.x) or {})})
    design_rows = pd.DataFrame(rows)
    keep = [k for k in ("scenario", "filter_order", "feasible", "cutoff_hz", "pct_standing", "pct_seated",
                        "ride_quality_degradation_pct", "peak_lateral_accel_pct_g") if k in design_rows]
    return Section("Beyond the paper - tilt with precedence", [
        Paragraph(about),
        TableBlock(design_rows[keep], "filter designs per order on the CF problems' scenario (sharp corners, no "
                   "theta0''), and the best order re-tuned on Table 5's: what tuning where it is assessed would add",
                   float_format=".4g"),
        TableBlock(data["frame"], f"tables/{csv_name}: precedence and nulling, nominal and P1-P4 (Table 5 scenario)",
                   float_format=".4g"),
        *(Paragraph(v) for v in verdicts(data["frame"])),
        TableBlock(trends(data["frame"]), "published trends"),
        FigureBlock(figure, "Curve entry transition: passenger lateral acceleration and roll gyro"),
    ])


def write_frame(frame: pd.DataFrame, path: Path) -> None:
    path.write_text(frame.replace({np.nan: None}).to_csv(index=False, float_format="%.10g"))
