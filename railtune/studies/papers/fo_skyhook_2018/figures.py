"""Figures of fo-skyhook-2018 §4 (Figs 3, 4, 5(a)–(b)) from computed data."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from railtune.controllers import PureSkyhook, SelfZeroSkyhook, routh_hurwitz_wfc_max
from railtune.lti import pwl_response
from railtune.metrics.batch_quarter_car import assess_quarter_car_batch
from railtune.report.figures import mark_regions, new_figure, save_figure
from railtune.studies.papers.fo_skyhook_2018.config import StudyConfig
from railtune.studies.papers.fo_skyhook_2018.data import CT_BAR
from railtune.studies.papers.fo_skyhook_2018.designs import Designs

__all__ = ["figure3", "figure4", "figure5", "deflection_history"]


def deflection_history(cfg: StudyConfig, controller, t: np.ndarray) -> np.ndarray:
    """Suspension deflection z_r − z_m [mm] for the gradient input, exact (FOH) at times t [s]."""
    loop = cfg.vehicle.close(controller).select(outputs="deflection")
    tk, uk = cfg.gradient.velocity_knots()
    return pwl_response(loop, tk, uk, t)[0][:, 0] * 1e3


def _self_zero_batch(cfg: StudyConfig, c_t, w_fc) -> dict[str, np.ndarray]:
    """iCsky metrics on a broadcast (c_t, ω_fc) grid at ζ = 0.707 by the batched kernel (a figure's grid:
    the same metrics as :meth:`StudyConfig.assess` point by point, to ~1e-14 relative, ~100x faster)."""
    c_t, w_fc = np.broadcast_arrays(np.asarray(c_t, float), np.asarray(w_fc, float))
    res = assess_quarter_car_batch(cfg.vehicle, "self-zero-skyhook",
                                   {"c_t": c_t, "w_fc": w_fc, "zeta": np.full(c_t.shape, cfg.zeta_butterworth)},
                                   cfg.gradient, cfg.irregularity)
    return {k: np.asarray(res[k], float).reshape(c_t.shape) for k in ("ride_quality_pct_g", "max_deflection_mm",
                                                                      "min_damping_pct")}


def figure3(cfg: StudyConfig, designs: Designs, path: Path, points: int = 60) -> Path:
    """Fig. 3: ride quality vs max deflection along ω_fc for iCsky (man.), the min-deflection point marked."""
    hi = routh_hurwitz_wfc_max(cfg.c_t_manual, cfg.vehicle.m, cfg.vehicle.k_s, cfg.zeta_butterworth)
    w = np.linspace(0.15, 0.97 * hi, points)
    pts = _self_zero_batch(cfg, cfg.c_t_manual, w)
    rq, md = pts["ride_quality_pct_g"], pts["max_deflection_mm"]
    best = cfg.assess(SelfZeroSkyhook(cfg.c_t_manual, designs.wfc_manual, cfg.zeta_butterworth))
    fig, ax = new_figure(figsize=(6.0, 4.2))
    sc = ax.scatter(md, rq, c=w, cmap="viridis", s=14)
    ax.plot(md, rq, color="0.6", lw=0.8, zorder=0)
    ax.plot(best["max_deflection_mm"], best["ride_quality_pct_g"], "r*", ms=12,
            label=f"min peak deflection: ω_fc = {designs.wfc_manual:.3f} rad/s\n"
                  f"{best['max_deflection_mm']:.2f} mm, {best['ride_quality_pct_g']:.3f} %g")
    fig.colorbar(sc, ax=ax, label="ω_fc [rad/s]")
    ax.set_xlabel("max suspension deflection [mm]")
    ax.set_ylabel("ride quality [%g]")
    ax.set_title("Fig. 3 — iCsky (man.) trade-off, c_t = 190 kN s/m, ζ = 0.707")
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def figure4(cfg: StudyConfig, designs: Designs, path: Path, t_end: float = 12.0) -> Path:
    """Fig. 4: deflection responses of the conventional schemes to the 1 % gradient."""
    t = np.linspace(0.0, t_end, 2401)
    cases = [("Passive", None), ("pCsky (man.)", PureSkyhook(cfg.c_t_manual)),
             ("pCsky (mod.)", PureSkyhook(designs.ct60)),
             ("iCsky (man.)", SelfZeroSkyhook(cfg.c_t_manual, designs.wfc_manual, cfg.zeta_butterworth))]
    for name, res in designs.optima.items():
        if res.best is not None:
            p = dict(zip(res.names, res.best.x))
            cases.append((f"{name} (ours)", SelfZeroSkyhook(CT_BAR * p["w_ig"], p["w_fc"],
                                                          p.get("zeta", cfg.zeta_butterworth))))
    fig, ax = new_figure(figsize=(6.4, 4.2))
    for name, ctrl in cases:
        ax.plot(t, deflection_history(cfg, ctrl, t), label=name, lw=1.2)
    ax.axhline(cfg.deflection_limit_mm, color="k", ls="--", lw=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("suspension deflection z_r − z_m [mm]")
    ax.set_title("Fig. 4 — deflection, 1 % gradient at 55 m/s (0.5 m/s² transition)")
    ax.legend(fontsize=7, ncol=2)
    return save_figure(fig, path)


def figure5(cfg: StudyConfig, designs: Designs, path_a: Path, path_b: Path, n: int = 30) -> tuple[Path, Path]:
    """Fig. 5(a)–(b): iCsky optim-A contours over (ω_fc, c_t): deflection & min damping, ride quality."""
    w = np.linspace(0.6, 2.6, n)
    c = np.linspace(40e3, 140e3, n)
    grid = _self_zero_batch(cfg, c[:, None], w[None, :])    # rows: c_t, columns: ω_fc; NaN where unstable
    RQ, MD, Z = grid["ride_quality_pct_g"], grid["max_deflection_mm"], grid["min_damping_pct"]
    res = designs.optima.get("iCsky (optim.-A)")
    opt = None
    if res is not None and res.best is not None:
        opt = (res.best.x[0], CT_BAR * res.best.x[1] / 1e3)
    out = []
    for path, field, label in ((path_a, Z, "min closed-loop damping [%]"), (path_b, RQ, "ride quality [%g]")):
        fig, ax = new_figure(figsize=(6.0, 4.4))
        cs = ax.contour(w, c / 1e3, field, levels=12, cmap="viridis", linewidths=0.9)
        ax.clabel(cs, fontsize=7, fmt="%.3g")
        d = ax.contour(w, c / 1e3, MD, levels=[cfg.deflection_limit_mm], colors="r", linewidths=1.8)
        ax.clabel(d, fmt="%.0f mm", fontsize=8)
        if opt is not None:
            ax.plot(*opt, "k*", ms=11, label=f"optimum ω_fc {opt[0]:.3f} rad/s, c_t {opt[1]:.2f} kN s/m")
            ax.legend(fontsize=8, loc="upper right")
        mark_regions(ax, w, c / 1e3, {"unstable": np.isnan(RQ), "infeasible": (MD, cfg.deflection_limit_mm)},
                     {"infeasible": f"max deflection > {cfg.deflection_limit_mm:g} mm"}, loc="upper right")
        ax.set_xlabel("HPF cut-off ω_fc [rad/s]")
        ax.set_ylabel("controller gain c_t [kN s/m]")
        ax.set_title(f"Fig. 5 — iCsky (optim.-A), ζ = 0.707: {label} and 60 mm isoline", fontsize=9)
        out.append(save_figure(fig, path))
    return out[0], out[1]
