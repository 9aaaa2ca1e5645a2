"""Figures of fo-skyhook-2018 §6–7 (Figs 8, 9, 14, 15) from computed data."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from railtune.lti import pwl_response
from railtune.metrics.fractional_exact import exact_time_history
from railtune.report.figures import new_figure, save_figure

__all__ = ["deflection", "figure8", "figure9", "figure14", "figure15"]


def deflection(cfg, controller, t: np.ndarray) -> np.ndarray:
    """Suspension deflection [mm] for the gradient input: exact (rational) or converged (fractional exact)."""
    if controller is not None and not controller.is_rational:
        return exact_time_history(cfg.vehicle, controller, cfg.gradient, t) * 1e3
    loop = cfg.vehicle.close(controller).select(outputs="deflection")
    tk, uk = cfg.gradient.velocity_knots()
    return pwl_response(loop, tk, uk, t)[0][:, 0] * 1e3


def _deflection_plot(cfg, cases: list[tuple[str, object]], path: Path, title: str, t_end: float = 12.0) -> Path:
    t = np.linspace(0.0, t_end, 2401)
    fig, ax = new_figure(figsize=(6.4, 4.2))
    for name, ctrl in cases:
        ax.plot(t, deflection(cfg, ctrl, t), label=name, lw=1.2)
    ax.axhline(cfg.deflection_limit_mm, color="k", ls="--", lw=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("suspension deflection z_r − z_m [mm]")
    ax.set_title(title)
    ax.legend(fontsize=7, ncol=2)
    return save_figure(fig, path)


def figure8(cfg, controllers: list[tuple[str, object]], path: Path) -> Path:
    """Fig. 8: effect of the fractional integration order on pure skyhook (exact fractional responses)."""
    return _deflection_plot(cfg, controllers, path, "Fig. 8 — tpCsky, k_t = 190e3, varying n (exact)")


def figure9(cfg, controllers: list[tuple[str, object]], path: Path) -> Path:
    """Fig. 9: tpCsky deflection against the conventional schemes."""
    return _deflection_plot(cfg, controllers, path, "Fig. 9 — tpCsky vs conventional skyhook")


def figure14(cfg, controllers: list[tuple[str, object]], path_a: Path, path_b: Path) -> tuple[Path, Path]:
    """Fig. 14: |ż_r → z̈_m| of the practical schemes (a) and their deflection responses (b)."""
    w = np.logspace(-2, 2, 800)
    k, m = cfg.vehicle.k_s, cfg.vehicle.m
    fig, ax = new_figure(figsize=(6.4, 4.2))
    for name, ctrl in controllers:
        s = 1j * w
        K = ctrl.freqresp(w)
        H = k * s / (m * s ** 2 + k + K * s ** 2)
        ax.loglog(w / (2 * np.pi), np.abs(H), label=name, lw=1.2)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("|z̈_m / ż_r| [1/s]")
    ax.set_title("Fig. 14(a) — ride-quality transfer function")
    ax.legend(fontsize=8)
    pa = save_figure(fig, path_a)
    pb = _deflection_plot(cfg, controllers, path_b, "Fig. 14(b) — deflection, practical schemes")
    return pa, pb


def figure15(vehicles, frame: pd.DataFrame, path_a: Path, path_b: Path, path_c: Path) -> tuple[Path, Path, Path]:
    """Fig. 15: perturbed plants G = s²/(m s² + k_s) (a) and box plots of deflection (b) and ride quality (c)."""
    w = np.logspace(-1, 1.3, 600)
    fig, ax = new_figure(figsize=(6.0, 4.0))
    for i, v in enumerate(vehicles):
        s = 1j * w
        G = s ** 2 / (v.m * s ** 2 + v.k_s)
        ax.loglog(w, np.abs(G), color="k" if i == 0 else "0.7", lw=1.8 if i == 0 else 0.5, zorder=2 if i == 0 else 1)
    ax.set_xlabel("ω [rad/s]")
    ax.set_ylabel("|G(jω)| [1/kg]")
    ax.set_title("Fig. 15(a) — design plant, nominal (black) and perturbed")
    pa = save_figure(fig, path_a)
    out = [pa]
    schemes = list(dict.fromkeys(frame["scheme"]))
    for path, key, label in ((path_b, "max_deflection_mm", "max suspension deflection [mm]"),
                             (path_c, "ride_quality_pct_g", "ride quality [%g]")):
        fig, ax = new_figure(figsize=(6.0, 4.0))
        data = [frame.loc[(frame["scheme"] == s) & frame["stable"].astype(bool), key].astype(float).to_numpy()
                for s in schemes]
        ax.boxplot(data, tick_labels=schemes)
        if key == "max_deflection_mm":
            ax.axhline(60.0, color="r", ls="--", lw=0.8)
        ax.set_ylabel(label)
        ax.set_title(f"Fig. 15 — {label.split(' [')[0]} over {len(vehicles)} plants")
        out.append(save_figure(fig, path))
    return out[0], out[1], out[2]
