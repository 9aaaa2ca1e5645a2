"""Grid evaluations behind fo-skyhook-2018's surface, contour, ternary and trade-off figures (Figs 5, 10, 11, 13)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from railtune.design.sweep import GridAxis, evaluate_grid
from railtune.metrics.batch_quarter_car import BatchFamily, ClosedLoopBatch, assess_quarter_car_batch
from railtune.studies.papers.fo_skyhook_2018.config import StudyConfig

__all__ = ["SchemeGrid", "scheme_grids", "scheme_grid", "scheme_grid_specs", "best_per_deflection",
           "complementary_filter_grid", "COMPLEMENTARY_FILTER"]

PAPER_APPROX = {"approx": "oustaloup", "approx_order": 3, "band": "0.01:100"}
#: tifCsky on grids: exact evaluation (ride quality and deflection only), point by point on the executor —
#: its stiff wide-band approximants would push the batched kernel onto its slow fallbacks.
TIF_GRID_APPROX = {"approx": "exact"}


@dataclass(frozen=True)
class SchemeGrid:
    """A scheme's grid of design points with its metrics."""

    label: str
    family: str
    frame: pd.DataFrame
    axes: tuple[GridAxis, ...]
    note: str = ""


def scheme_grids(cfg: StudyConfig, n: int, map_fn=None) -> dict[str, SchemeGrid]:
    """Design-space grids of every scheme (size ~n per axis for 2-D, ~n/2 for 3-D)."""
    return {label: scheme_grid(cfg, label, n, map_fn) for label in scheme_grid_specs(cfg, n)}


def scheme_grid(cfg: StudyConfig, label: str, n: int, map_fn=None) -> SchemeGrid:
    """One scheme's grid of :func:`scheme_grids` (schemes can so be evaluated concurrently)."""
    family, axes, fixed = scheme_grid_specs(cfg, n)[label]
    only = frozenset({"ride_quality_pct_g", "max_deflection_mm"})
    frame = evaluate_grid(family, list(axes), fixed, only=only, vehicle=cfg.vehicle, gradient=cfg.gradient,
                          irregularity=cfg.irregularity, map_fn=map_fn)
    return SchemeGrid(label, family, frame, axes)


def scheme_grid_specs(cfg: StudyConfig, n: int) -> dict[str, tuple[str, tuple[GridAxis, ...], dict]]:
    """label → (family, grid axes, fixed parameters) of every scheme's grid."""
    m3 = max(4, n // 2)
    specs = {
        "pCsky": ("skyhook", (GridAxis("c_t", 10e3, 300e3, 8 * n),), {}),
        "iCsky (optim.-A)": ("self-zero-skyhook", (GridAxis("w_fc", 0.3, 3.0, n), GridAxis("c_t", 30e3, 250e3, n)),
                             {"zeta": cfg.zeta_butterworth}),
        "iCsky (optim.-B)": ("self-zero-skyhook", (GridAxis("w_fc", 0.3, 3.0, m3), GridAxis("zeta", 0.55, 1.0, 4),
                                                   GridAxis("c_t", 30e3, 250e3, m3)), {}),
        "tpCsky": ("fo-skyhook", (GridAxis("n", 0.8, 1.5, n), GridAxis("k_t", 10e3, 150e3, n)), PAPER_APPROX),
        "tiCsky": ("fo-integrator-skyhook", (GridAxis("w_fc", 1.0, 4.5, m3), GridAxis("zeta", 0.55, 1.0, 4),
                                             GridAxis("n", 0.6, 1.1, m3)), {**PAPER_APPROX, "k_t": 190e3}),
        "tifCsky": ("fo-self-zero-skyhook", (GridAxis("w_fc", 1.25, 2.5, max(4, n // 3)),
                                             GridAxis("zeta", 0.55, 0.9, 4), GridAxis("n", 0.6, 1.1, max(4, n // 3))),
                    {**TIF_GRID_APPROX, "k_t": 190e3}),
    }
    return specs


def best_per_deflection(frame: pd.DataFrame, levels: np.ndarray) -> np.ndarray:
    """Best (lowest) ride quality among stable points with max deflection ≤ each level (Fig. 10's trend)."""
    ok = frame["stable"].to_numpy(bool)
    md = frame["max_deflection_mm"].to_numpy(float)[ok]
    rq = frame["ride_quality_pct_g"].to_numpy(float)[ok]
    out = np.full(len(levels), np.nan)
    for i, lv in enumerate(levels):
        sel = md <= lv
        if np.any(sel):
            out[i] = rq[sel].min()
    return out


def _complementary_filter_batch(m, k_s, c_s, k_d, params) -> ClosedLoopBatch:
    """Reconstructed complementary-filter skyhook (Li & Goodall 1999; structure in ``shared/reference``):
    f_a = −c_t (ż_m − LP(s) ż_r), LP = 1 − HP = (2ζω_c s + ω_c²)/(s² + 2ζω_c s + ω_c²). States
    [d = z_m − z_r, ż_m, q, q̇] with q̈ + 2ζω_c q̇ + ω_c² q = ż_r and LP ż_r = ω_c² q + 2ζω_c q̇."""
    c_t, w_c, zeta = params["c_t"], params["w_c"], params["zeta"]
    N = m.size
    a1, a0 = 2 * zeta * w_c, w_c ** 2
    A = np.zeros((N, 4, 4))
    A[:, 0, 1] = 1.0
    A[:, 1, 0] = -k_s / m
    A[:, 1, 1] = -c_t / m
    A[:, 1, 2] = c_t / m * a0
    A[:, 1, 3] = c_t / m * a1
    A[:, 2, 3] = 1.0
    A[:, 3, 2] = -a0
    A[:, 3, 3] = -a1
    B = np.zeros((N, 4))
    B[:, 0] = -1.0
    B[:, 3] = 1.0
    C_acc = A[:, 1, :].copy()
    C_defl = np.zeros((N, 4))
    C_defl[:, 0] = -1.0
    return ClosedLoopBatch(A, B, C_acc, C_defl)


COMPLEMENTARY_FILTER = BatchFamily("complementary-filter-skyhook", _complementary_filter_batch,
                                   {"c_t": None, "w_c": None, "zeta": 0.707})


def complementary_filter_grid(cfg: StudyConfig, n: int) -> pd.DataFrame:
    """Grid over (c_t, ω_c, ζ) of the reconstructed complementary-filter skyhook (batched kernel)."""
    C, W, Z = np.meshgrid(np.linspace(60e3, 400e3, n), np.linspace(0.1, 2.0, n), np.array([0.5, 0.707, 0.9]),
                          indexing="ij")
    res = assess_quarter_car_batch(cfg.vehicle, "complementary-filter-skyhook",
                                   {"c_t": C.ravel(), "w_c": W.ravel(), "zeta": Z.ravel()}, cfg.gradient,
                                   cfg.irregularity, families={"complementary-filter-skyhook": COMPLEMENTARY_FILTER})
    df = pd.DataFrame({"c_t": C.ravel(), "w_c": W.ravel(), "zeta": Z.ravel(),
                       **{k: np.asarray(v).ravel() for k, v in res.items() if not k.startswith("_")}})
    df["stable"] = df["stable"].astype(bool)
    return df
