"""Beyond the paper: EN 12299 mean comfort N_MV of every Table 2–3 scheme beside its ride quality.

The paper scores ride quality as the r.m.s. of the unweighted body acceleration; EN 12299's N_MV weights it with
W_b and takes the 95th percentile of 5-s r.m.s. values (here from the spectrum, Gaussian χ² rule:
docs/conventions.md "EN 12299 comfort"). The vertical quarter car has no lateral or longitudinal motion, so
N_MV = 6 a_ZP95^Wb. No scorecard cell changes: this is a table of its own.
"""

from __future__ import annotations

import pandas as pd

from railtune.comfort.en12299 import comfort_class
from railtune.controllers import PureSkyhook, SelfZeroSkyhook
from railtune.metrics.quarter_car import assess_quarter_car
from railtune.studies.papers.fo_skyhook_2018.config import StudyConfig
from railtune.studies.papers.fo_skyhook_2018.designs import Designs

__all__ = ["comfort_table"]

#: The designed schemes of Tables 2–3, in the paper's order.
DESIGNED = ("tpCsky", "iCsky (optim.-A)", "iCsky (optim.-B)", "tiCsky", "tifCsky")


def comfort_table(cfg: StudyConfig, designs: Designs, controllers: dict, map_fn=None) -> pd.DataFrame:
    """One row per scheme: table, scheme, ride quality [%g], N_MV and its comfort class."""
    schemes = [("Table 2", "Passive", None), ("Table 2", "pCsky (man.)", PureSkyhook(cfg.c_t_manual)),
               ("Table 2", "pCsky (mod.)", PureSkyhook(designs.ct60)), ("Table 2", "tpCsky", controllers.get("tpCsky")),
               ("Table 3", "iCsky (man.)", SelfZeroSkyhook(cfg.c_t_manual, designs.wfc_manual, cfg.zeta_butterworth))]
    schemes += [("Table 3", name, controllers.get(name)) for name in DESIGNED[1:]]
    schemes = [s for s in schemes if s[1] == "Passive" or s[2] is not None]
    only = frozenset({"ride_quality_pct_g", "n_mv"})
    metrics = list((map_fn or map)(lambda c: assess_quarter_car(cfg.vehicle, c, cfg.gradient, cfg.irregularity,
                                                                only=only), [s[2] for s in schemes]))
    rows = []
    for (table, name, _), m in zip(schemes, metrics):
        rows.append({"table": table, "scheme": name, "ride_quality_pct_g": m.ride_quality_pct_g, "n_mv": m.n_mv,
                     "comfort_class": None if m.n_mv is None else comfort_class(m.n_mv)})
    return pd.DataFrame(rows)
