"""Grid-based figures of fo-skyhook-2018: Fig. 5(c)–(d), 10, 11 and 13 (from :mod:`.grids`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from railtune.report.figures import REGIONS, mark_regions, new_figure, save_figure
from railtune.studies.papers.fo_skyhook_2018.grids import SchemeGrid, best_per_deflection

__all__ = ["figure5cd", "figure10", "figure11", "figure13"]

LEVELS = np.arange(34.0, 100.5, 0.5)


def figure5cd(grid: SchemeGrid, optimum, path_c: Path, path_d: Path) -> tuple[Path, Path]:
    """Fig. 5(c)–(d): tpCsky contours over (n, k_t) of max deflection (with min damping) and ride quality."""
    a, b = grid.axes
    df = grid.frame
    out = []
    for path, key, label in ((path_c, "min_damping_pct", "min closed-loop damping [%]"),
                             (path_d, "ride_quality_pct_g", "ride quality [%g]")):
        Z = df[key].to_numpy(float).reshape(a.count, b.count)
        MD = df["max_deflection_mm"].to_numpy(float).reshape(a.count, b.count)
        fig, ax = new_figure(figsize=(6.0, 4.4))
        cs = ax.contour(b.values / 1e3, a.values, Z, levels=12, cmap="viridis", linewidths=0.9)
        ax.clabel(cs, fontsize=7, fmt="%.3g")
        d = ax.contour(b.values / 1e3, a.values, MD, levels=[60.0], colors="r", linewidths=1.8)
        ax.clabel(d, fmt="%.0f mm", fontsize=8)
        if optimum is not None:
            ax.plot(optimum.k_t / 1e3, optimum.n, "k*", ms=11, label=f"optimum n {optimum.n:.3f}, "
                                                                    f"k_t {optimum.k_t / 1e3:.2f}e3")
            ax.legend(fontsize=8)
        mark_regions(ax, b.values / 1e3, a.values, {"unstable": ~df["stable"].to_numpy(bool).reshape(a.count, b.count),
                                                    "infeasible": (MD, 60.0)}, {"infeasible": "max deflection > 60 mm"})
        ax.set_xlabel("k_t [1e3]")
        ax.set_ylabel("n (integration order 1/n)")
        ax.set_title(f"tpCsky (Oustaloup N=3): {label}, 60 mm isoline", fontsize=9)
        out.append(save_figure(fig, path))
    return out[0], out[1]


def figure10(grids: dict[str, SchemeGrid], cf: pd.DataFrame, path_a: Path, path_b: Path) -> tuple[Path, Path]:
    """Fig. 10: best ride quality at each max-deflection level (grid search, 0.5 mm levels)."""
    out = []
    for path, names, title in ((path_a, ("pCsky", "tpCsky"), "(a) basic schemes"),
                               (path_b, ("iCsky (optim.-A)", "iCsky (optim.-B)", "tiCsky", "tifCsky"),
                                "(b) practical schemes")):
        fig, ax = new_figure(figsize=(6.2, 4.2))
        for name in names:
            ax.plot(LEVELS, best_per_deflection(grids[name].frame, LEVELS), label=name, lw=1.3)
        if path is path_b:
            ax.plot(LEVELS, best_per_deflection(cf, LEVELS), "k--", lw=1.2,
                    label="complementary filter (reconstruction)")
        ax.set_xlabel("max suspension deflection [mm]")
        ax.set_ylabel("best ride quality [%g]")
        ax.set_title(f"Fig. 10 {title}: best rq per msd")
        ax.legend(fontsize=7)
        out.append(save_figure(fig, path))
    return out[0], out[1]


def figure11(grid: SchemeGrid, path: Path) -> Path:
    """Fig. 11: tiCsky ride quality and max deflection surfaces over (ω_fc, n) at the lowest ζ of the grid."""
    a, zaxis, c = grid.axes
    df = grid.frame[np.isclose(grid.frame["zeta"], zaxis.values[0])]
    X, Y = np.meshgrid(c.values, a.values)
    fig, axs = new_figure(1, 2, figsize=(10.0, 4.4), subplot_kw={"projection": "3d"})
    keys = ("ride_quality_pct_g", "max_deflection_mm")
    for ax, key, label in zip(axs, keys, ("ride quality [%g]", "max defl. [mm]")):
        Z = df[key].to_numpy(float).reshape(a.count, c.count)
        ax.plot_surface(X, Y, np.ma.masked_invalid(Z), cmap="viridis", linewidth=0)
        unstable = ~df["stable"].to_numpy(bool).reshape(a.count, c.count)
        mark_regions(ax, c.values, a.values, {"unstable": unstable}, loc="upper left")
        ax.set_xlabel("n")
        ax.set_ylabel("ω_fc [rad/s]")
        ax.set_zlabel(label)
    fig.suptitle(f"Fig. 11 — tiCsky (k_t 190e3, ζ = {zaxis.values[0]:.3g}, Oustaloup N=3); unstable region hatched "
                 "on the floor")
    return save_figure(fig, path)


def figure13(grid: SchemeGrid, path_a: Path, path_b: Path) -> tuple[Path, Path]:
    """Fig. 13: ternary diagrams of tifCsky over the normalised (ω_fc, n, ζ): stable points coloured by the metric,
    unstable ones marked (grey ×, named in the legend) rather than left out."""
    import mpltern  # noqa: F401 - registers the "ternary" projection

    norm = []
    for ax_ in grid.axes:
        v = grid.frame[ax_.name].to_numpy(float)
        norm.append((v - ax_.start) / (ax_.stop - ax_.start) + 1e-3)
    total = sum(norm)
    tlr = np.array([x / total for x in norm])
    stable = grid.frame["stable"].to_numpy(bool)
    df = grid.frame[stable]
    _, colour, unstable_label = REGIONS["unstable"]
    out = []
    for path, key, label in ((path_a, "ride_quality_pct_g", "ride quality [%g]"),
                             (path_b, "max_deflection_mm", "max deflection [mm]")):
        fig, ax = new_figure(figsize=(5.6, 5.0), subplot_kw={"projection": "ternary"})
        sc = ax.scatter(*tlr[:, stable], c=df[key].to_numpy(float), cmap="viridis", s=14)
        if not stable.all():
            ax.scatter(*tlr[:, ~stable], marker="x", color=colour, s=14, linewidths=0.8, label=unstable_label)
            ax.legend(loc="upper left", fontsize=7, frameon=True, framealpha=0.85)
        ax.set_tlabel(f"ω_fc (norm. {grid.axes[0].start:g}-{grid.axes[0].stop:g})")
        ax.set_llabel(f"ζ (norm. {grid.axes[1].start:g}-{grid.axes[1].stop:g})")
        ax.set_rlabel(f"n (norm. {grid.axes[2].start:g}-{grid.axes[2].stop:g})")
        fig.colorbar(sc, ax=ax, label=label, shrink=0.7)
        ax.set_title(f"Fig. 13 — tifCsky: {label}", fontsize=9)
        out.append(save_figure(fig, path))
    return out[0], out[1]
