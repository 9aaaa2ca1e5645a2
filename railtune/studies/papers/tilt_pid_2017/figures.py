"""Figures of tilt-pid-2017 from computed data: Figs 4, 5, 6, 7, 12, 13, the degradation ranking, and the
design study's Figs 14–15.

Figs 4–13 and the ranking take the :class:`~.compute.StudyResults` of :func:`~.compute.compute`, the output
path(s) and the PNG resolution ``dpi``; :func:`figure14` and :func:`figure15` take the frames of
:func:`.design.robustness_data` and a path. Nothing here computes a metric.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from railtune.report.figures import DEFAULT_DPI, new_figure, save_figure, style
from railtune.studies.papers.tilt_pid_2017.compute import StudyResults
from railtune.studies.papers.tilt_pid_2017.config import NONTILTING
from railtune.studies.papers.tilt_pid_2017.tables import ranking

__all__ = ["figure4", "figure5", "figure6", "figure7", "figure12", "figure13", "figure_ranking", "figure14",
           "figure15", "SHORT"]

#: Short legend names.
SHORT = {"Z-N PID (Original)": "Z-N original", "Z-N PID (De-tuned)": "Z-N detuned"}


def _short(name: str) -> str:
    return SHORT.get(name, name)


def _db(x: np.ndarray) -> np.ndarray:
    return 20.0 * np.log10(np.abs(x))


def figure4(res: StudyResults, path: Path, dpi: float = DEFAULT_DPI) -> Path:
    """Fig. 4: pole-zero map of the design plant eq. (6), full and zoomed near the imaginary axis."""
    z, p, _ = res.plant_zpk
    with style():
        fig, axes = new_figure(1, 2, figsize=(9.0, 4.0))
        for ax, (xl, yl), title in ((axes[0], (None, None), "eq. (6): all poles and zeros"),
                                    (axes[1], ((-45.0, 35.0), (-12.0, 12.0)), "zoom: slow modes and NMP zeros")):
            ax.plot(p.real, p.imag, "x", color="#cc4125", ms=8, mew=1.6, label="poles")
            ax.plot(z.real, z.imag, "o", mfc="none", color="#0b5394", ms=7, mew=1.4, label="zeros")
            rhp = z[z.real > 0]
            ax.plot(rhp.real, rhp.imag, "o", color="#0b5394", ms=7, label="NMP zeros (+6.02, +29.36)")
            ax.axvline(0.0, color="k", lw=0.8)
            ax.axhline(0.0, color="k", lw=0.5)
            if xl is not None:
                ax.set_xlim(*xl)
                ax.set_ylim(*yl)
            ax.set_xlabel("real axis [rad/s]")
            ax.set_ylabel("imaginary axis [rad/s]")
            ax.set_title(title)
        axes[0].legend(loc="upper left")
        fig.suptitle("Fig. 4 - pole-zero map of the design plant delta_ti -> y_ecd")
        return save_figure(fig, path, dpi=dpi)


def figure5(res: StudyResults, path_ab: Path, path_c: Path, dpi: float = DEFAULT_DPI) -> tuple[Path, Path]:
    """Fig. 5: (a)-(b) |L|, |S|, |T| of the two Z-N loops; (c) their deterministic lateral acceleration."""
    names = ("Z-N PID (Original)", "Z-N PID (De-tuned)")
    f = res.freq
    with style():
        fig, axes = new_figure(1, 2, figsize=(9.0, 3.8), sharey=True)
        for ax, name, tag in zip(axes, names, "ab"):
            ax.semilogx(f.omega, _db(f.loop(name)), label="|L| = |K G|")
            ax.semilogx(f.omega, _db(f.sensitivity(name)), label="|S|")
            ax.semilogx(f.omega, _db(f.complementary(name)), label="|T|")
            ax.axhline(0.0, color="k", lw=0.6)
            ax.set_ylim(-60.0, 30.0)
            ax.set_xlabel("frequency [rad/s]")
            ax.set_title(f"({tag}) {_short(name)}")
        axes[0].set_ylabel("magnitude [dB]")
        axes[0].legend()
        fig.suptitle("Fig. 5(a)-(b) - Z-N PID loops on eq. (6)")
        ab = save_figure(fig, path_ab, dpi=dpi)
    c = _accel_figure(res, names, path_c, "Fig. 5(c) - lateral acceleration, deterministic curve (Z-N)", dpi=dpi)
    return ab, c


def _accel_axes(ax, res: StudyResults, names: tuple[str, ...], ideal: bool = True) -> None:
    g = res.config.vehicle.g
    nt = res.curves[NONTILTING]
    ax.plot(nt.t, 100.0 * nt.accel / g, color="0.55", lw=1.0, label="non-tilting")
    if ideal:
        ax.plot(nt.t, 100.0 * nt.ideal_accel / g, "k--", lw=0.9, label="ideal 60 % tilt")
    for name in names:
        cr = res.curves[name]
        ax.plot(cr.t, 100.0 * cr.accel / g, label=_short(name))
    cv = res.config.curve
    for t0, t1 in (cv.transition_window("entry"), cv.transition_window("exit")):
        ax.axvspan(t0, t1, color="0.9", zorder=0)
    ax.set_xlim(0.0, float(nt.t[nt.run_end_index]))
    ax.set_xlabel("time [s]")
    ax.set_ylabel("passenger lateral accel. [%g]")


def _accel_figure(res: StudyResults, names: tuple[str, ...], path: Path, title: str, dpi: float = DEFAULT_DPI) -> Path:
    with style():
        fig, ax = new_figure(figsize=(6.4, 3.8))
        _accel_axes(ax, res, names)
        ax.set_title(title)
        ax.legend(ncol=2)
        return save_figure(fig, path, dpi=dpi)


def figure6(res: StudyResults, path: Path, dpi: float = DEFAULT_DPI) -> Path:
    """Fig. 6: Bode plots of the PID controllers, (a) CF1-CF3, (b) CF4-CF8."""
    f = res.freq
    groups = (("CF1", "CF2", "CF3"), ("CF4", "CF5", "CF6", "CF7", "CF8"))
    with style():
        fig, axes = new_figure(2, 2, figsize=(9.0, 5.6), sharex=True)
        for col, (names, tag) in enumerate(zip(groups, "ab")):
            for name in names:
                K = f.controllers[name]
                axes[0, col].semilogx(f.omega, _db(K), label=name)
                axes[1, col].semilogx(f.omega, np.degrees(np.angle(K)), label=name)
            axes[0, col].set_title(f"({tag}) " + ", ".join(names))
            axes[1, col].set_xlabel("frequency [rad/s]")
            axes[0, col].legend()
        axes[0, 0].set_ylabel("|K| [dB]")
        axes[1, 0].set_ylabel("phase K [deg]")
        fig.suptitle("Fig. 6 - Table 4 PID controllers")
        return save_figure(fig, path, dpi=dpi)


def _nichols(ax, res: StudyResults, names: tuple[str, ...]) -> None:
    f = res.freq
    lo = 0.0
    for name in names:
        L = f.loop(name)
        phase = np.degrees(np.unwrap(np.angle(L)))
        mag = _db(L)
        keep = mag > -40.0
        ax.plot(phase[keep], mag[keep], label=_short(name))
        lo = min(lo, float(phase[keep].min()))
    for k in range(0, 6):
        x = -180.0 - 360.0 * k
        if x >= lo - 360.0:
            ax.plot(x, 0.0, "r+", ms=10, mew=1.6)
    ax.set_xlabel("open-loop phase [deg]")
    ax.set_ylabel("open-loop gain [dB]")
    ax.set_ylim(-40.0, 40.0)


def figure7(res: StudyResults, path_ace: Path, path_bdf: Path, dpi: float = DEFAULT_DPI) -> tuple[Path, Path]:
    """Fig. 7: (a)(c)(e) deterministic lateral acceleration, (b)(d)(f) Nichols plots of L(jω), for the
    groups CF1-CF2, CF3-CF5, CF6-CF8 (red + = critical points)."""
    groups = (("CF1", "CF2"), ("CF3", "CF4", "CF5"), ("CF6", "CF7", "CF8"))
    with style():
        fig, axes = new_figure(3, 1, figsize=(6.4, 8.4), sharex=True)
        for ax, names, tag in zip(axes, groups, "ace"):
            _accel_axes(ax, res, names)
            ax.set_title(f"({tag}) " + ", ".join(names))
            ax.legend(ncol=3, fontsize=7)
        for ax in axes[:-1]:
            ax.set_xlabel("")
        fig.suptitle("Fig. 7(a)(c)(e) - lateral acceleration, deterministic curve")
        ace = save_figure(fig, path_ace, dpi=dpi)
    with style():
        fig, axes = new_figure(1, 3, figsize=(11.0, 3.8), sharey=True)
        for ax, names, tag in zip(axes, groups, "bdf"):
            _nichols(ax, res, names)
            ax.set_title(f"({tag}) " + ", ".join(names))
            ax.legend()
        for ax in axes[1:]:
            ax.set_ylabel("")
        fig.suptitle("Fig. 7(b)(d)(f) - Nichols plots of the compensated open loop L = K G")
        bdf = save_figure(fig, path_bdf, dpi=dpi)
    return ace, bdf


def figure12(res: StudyResults, path: Path, dpi: float = DEFAULT_DPI) -> Path:
    """Fig. 12: sensitivity magnitude |S(jω)| of CF4-CF8 (and the 6 dB line of the CF7/CF8 bound)."""
    f = res.freq
    with style():
        fig, ax = new_figure(figsize=(6.4, 3.8))
        for name in ("CF4", "CF5", "CF6", "CF7", "CF8"):
            ms = res.metrics[name].sensitivity_peak
            ax.semilogx(f.omega, _db(f.sensitivity(name)), label=f"{name}: ||S|| = {ms:.3f}")
        ax.axhline(20.0 * np.log10(2.0), color="k", ls="--", lw=0.8, label="||S|| = 2 (6 dB)")
        ax.set_xlim(0.05, 100.0)
        ax.set_ylim(-40.0, 15.0)
        ax.set_xlabel("frequency [rad/s]")
        ax.set_ylabel("|S| [dB]")
        ax.set_title("Fig. 12 - sensitivity magnitude, CF4-CF8")
        ax.legend()
        return save_figure(fig, path, dpi=dpi)


def figure13(res: StudyResults, path: Path, dpi: float = DEFAULT_DPI) -> Path:
    """Fig. 13: |T(jω)| with the robust-stability bound 1/|W_δ| of eq. (15), and ‖W_δ T‖ (CF8 ≤ 1)."""
    f = res.freq
    names = ("Z-N PID (De-tuned)", "CF6", "CF7", "CF8")
    with style():
        fig, axes = new_figure(1, 2, figsize=(9.5, 3.8))
        axes[0].semilogx(f.omega, _db(1.0 / f.w_delta), "k--", lw=1.2, label="1/|W_delta| (eq. (15))")
        for name in names:
            axes[0].semilogx(f.omega, _db(f.complementary(name)), label=_short(name))
            axes[1].semilogx(f.omega, np.abs(f.w_delta * f.complementary(name)),
                             label=f"{_short(name)}: {res.metrics[name].robust_stability_peak:.3f}")
        axes[1].axhline(1.0, color="k", ls="--", lw=0.8)
        axes[0].set_ylim(-40.0, 15.0)
        axes[0].set_ylabel("|T| [dB]")
        axes[1].set_ylabel("|W_delta T| [-]")
        for ax in axes:
            ax.set_xlim(0.05, 200.0)
            ax.set_xlabel("frequency [rad/s]")
            ax.legend()
        axes[0].set_title("complementary sensitivity and the bound")
        axes[1].set_title("robust stability: ||W_delta T||inf <= 1")
        fig.suptitle("Fig. 13 - complementary sensitivity with the multiplicative uncertainty bound")
        return save_figure(fig, path, dpi=dpi)


def figure_ranking(res: StudyResults, path: Path, dpi: float = DEFAULT_DPI) -> Path:
    """Ride-quality degradation: paper vs ours (exact spectral, single-run mean ± s.d.) per controller."""
    rk = ranking(res)
    rows = rk["rows"]
    paper = np.array([r["paper rqd [%]"] for r in rows])
    exact = np.array([r["exact rqd [%]"] for r in rows])
    mean = np.array([r["single-run mean [%]"] for r in rows])
    sd = np.array([r["single-run s.d. [%]"] for r in rows])
    with style():
        fig, ax = new_figure(figsize=(6.4, 4.4))
        ax.errorbar(paper, mean, yerr=sd, fmt="o", ms=4, capsize=3,
                    label=f"single 1200 m runs: mean +- s.d. ({len(res.config.seeds)} seeds), "
                          f"Spearman {rk['spearman_single_run_mean']:.3f}")
        ax.plot(paper, exact, "s", ms=5, label=f"exact spectral, Spearman {rk['spearman_exact']:.3f}")
        for r, x, y in zip(rows, paper, exact):
            ax.annotate(_short(r["controller"]), (x, y), textcoords="offset points", xytext=(4, 3), fontsize=7)
        lim = (min(paper.min(), exact.min(), (mean - sd).min()) - 3.0, max(exact.max(), (mean + sd).max()) + 3.0)
        ax.plot(lim, lim, color="0.6", lw=0.8, label="ours = paper")
        ax.axhline(7.5, color="#cc4125", ls=":", lw=0.9, label="7.5 % bound")
        ax.set_xlabel("paper: ride quality degradation [%] (Table 5)")
        ax.set_ylabel("ours: ride quality degradation [%]")
        ax.set_title("Ride-quality degradation: ranking comparison with Table 5")
        ax.legend(fontsize=7, loc="upper left")
        return save_figure(fig, path, dpi=dpi)


def figure14(open_loops: pd.DataFrame, path: str | Path) -> Path:
    """Fig. 14: Nichols plots of the compensated open loops L = K G_p for P0–P4, one panel per controller."""
    ctrls = list(dict.fromkeys(open_loops["controller"]))
    with style():
        ncol = 2
        nrow = max(1, math.ceil(len(ctrls) / ncol))
        fig, axes = new_figure(nrow, ncol, figsize=(8.0, 3.2 * nrow), squeeze=False)
        for ax, name in zip(axes.ravel(), ctrls):
            sub = open_loops[open_loops["controller"] == name]
            for pid in dict.fromkeys(sub["plant"]):
                s = sub[sub["plant"] == pid]
                ph = s["phase_deg"].to_numpy()
                ph = ph - 360.0 * np.round((ph[0] + 90.0) / 360.0)       # start near −90° (integrator)
                ax.plot(ph, s["mag_db"], label=pid, lw=1.1)
            ax.plot([-180.0], [0.0], "k+", ms=10, mew=1.5)
            ax.set_title(name)
            ax.set_xlabel("open-loop phase [deg]")
            ax.set_ylabel("open-loop gain [dB]")
            ax.set_ylim(-40, 40)
            ax.legend(loc="upper right")
        for ax in axes.ravel()[len(ctrls):]:
            ax.set_visible(False)
        fig.suptitle("Compensated open loops K(jw) G_p(jw) for plants P0-P4 (Nichols)")
        return save_figure(fig, path)


def figure15(fragility: pd.DataFrame, path: str | Path) -> Path:
    """Fig. 15: P_CT standing (left axis) and peak passenger acceleration (right axis) against ride-quality
    degradation for the nominal and perturbed (CP1–CP4) controllers, one panel per controller."""
    ctrls = list(dict.fromkeys(fragility["controller"]))
    with style():
        ncol = 2
        nrow = max(1, math.ceil(len(ctrls) / ncol))
        fig, axes = new_figure(nrow, ncol, figsize=(8.0, 3.2 * nrow), squeeze=False)
        for ax, name in zip(axes.ravel(), ctrls):
            s = fragility[(fragility["controller"] == name) & fragility["stable"]]
            x = s["ride_quality_degradation_pct"].to_numpy()
            ax.plot(x, s["pct_standing"], "o", color="C0", label="P_CT standing")
            for xi, yi, lab in zip(x, s["pct_standing"], s["perturbation"]):
                ax.annotate(lab, (xi, yi), textcoords="offset points", xytext=(3, 3), fontsize=7)
            ax.set_xlabel("ride quality degradation [%]")
            ax.set_ylabel("P_CT standing [%]", color="C0")
            ax2 = ax.twinx()
            ax2.plot(x, s["peak_lateral_accel_pct_g"], "s", color="C1", mfc="none", label="peak accel.")
            ax2.set_ylabel("peak passenger accel. [%g]", color="C1")
            ax2.grid(False)
            ax.set_title(name)
        for ax in axes.ravel()[len(ctrls):]:
            ax.set_visible(False)
        fig.suptitle("Deterministic-stochastic trade-off under controller perturbations CP1-CP4 (nominal plant)")
        return save_figure(fig, path)
