"""Beyond the paper: EN 12299 mean comfort N_MV of every Table 4 controller beside its ride quality.

The paper's ride quality is the Sperling-weighted (B_y) r.m.s. passenger lateral acceleration over 0.1–20 Hz;
EN 12299's N_MV weights it with W_d and takes the 95th percentile of 5-s r.m.s. values (from the spectrum,
Gaussian χ² rule; docs/conventions.md "EN 12299 comfort"). The end view has no vertical or longitudinal motion,
so N_MV = 6 a_YP95^Wd of the stochastic response to the lateral irregularity. No scorecard cell changes.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from railtune.comfort.en12299 import comfort_class
from railtune.metrics.tilt_evaluator import evaluator
from railtune.studies.papers.tilt_pid_2017.compute import StudyResults

__all__ = ["comfort_frame"]


def comfort_frame(res: StudyResults) -> pd.DataFrame:
    """One row per Table 4 controller and the non-tilting vehicle: ride quality [%g], its degradation, N_MV and
    its class."""
    cfg = res.config
    ev = evaluator(cfg.vehicle, cfg.curve, cfg.irregularity, cfg.weighting, dt=cfg.dt)
    rows = [{"controller": "non-tilting", "ride_quality_pct_g": res.nontilting_exact_pct_g,
             "ride_quality_degradation_pct": 0.0, "n_mv": ev.n_mv(lambda w: np.zeros(np.shape(w), complex))}]
    for name, m in res.metrics.items():
        rows.append({"controller": name, "ride_quality_pct_g": m.ride_quality_pct_g,
                     "ride_quality_degradation_pct": m.ride_quality_degradation_pct, "n_mv": m.n_mv})
    for row in rows:
        row["comfort_class"] = comfort_class(row["n_mv"])
    return pd.DataFrame(rows)
