"""fo-skyhook-2018 Tables 2 and 3, conventional rows, computed and compared with the printed values.

Each row is evaluated at the paper's printed parameters (tolerances from their digits,
:mod:`railtune.studies.papers.tolerance`) or at our re-optimised designs (:mod:`.designs`); the fractional
rows are :mod:`.fractional`'s.
"""

from __future__ import annotations

from railtune._scipy_lazy import brentq
from railtune.controllers import PureSkyhook, SelfZeroSkyhook
from railtune.report.scorecard import Scorecard, ScoreRow, compare, printed_tolerance
from railtune.studies.papers.fo_skyhook_2018.config import StudyConfig
from railtune.studies.papers.fo_skyhook_2018.data import CT_BAR, OPTIM_PRINTED, QUANTITIES, TABLE2, TABLE3
from railtune.studies.papers.fo_skyhook_2018.designs import Designs, optim_problems
from railtune.studies.papers.fo_skyhook_2018.scorecard_rows import _rows, reoptimised_rows
from railtune.studies.papers.tolerance import propagated_rounding

__all__ = ["table2", "table3"]


def _sz(cfg: StudyConfig, p: dict) -> dict:
    return cfg.assess(SelfZeroSkyhook(CT_BAR * p["w_ig"], p["w_fc"], p["zeta"]))


def table2(cfg: StudyConfig, designs: Designs) -> Scorecard:
    """Table 2 conventional rows (the tpCsky row belongs to the fractional part)."""
    rows: list[ScoreRow] = []
    passive = cfg.assess(None)
    rows += _rows("Table 2", "Passive", TABLE2["Passive"], passive, statuses={"ride_quality_pct_g": "unreproducible"},
                  notes={"ride_quality_pct_g": (
                      "Exact (unbounded) H2 gives 3.450 %g while deflection and damping match: the end-stiffness "
                      "path rolls off as 1/f, so the printed 3.37 needs an unstated band limit (~160-200 Hz) or "
                      "k_d ~ 6.27 MN/m. Not tuned to; the band is an explicit option (band_hz).")})
    rows += _rows("Table 2", "pCsky (man.)", TABLE2["pCsky (man.)"], cfg.assess(PureSkyhook(cfg.c_t_manual)))
    ct60 = designs.ct60
    rows += _rows("Table 2", "pCsky (mod.)", TABLE2["pCsky (mod.)"], cfg.assess(PureSkyhook(ct60)),
                  notes={"min_damping_pct": f"evaluated at c_t60 = {ct60 / 1e3:.3f} kN s/m solved from the 60 mm "
                                            "limit (pure skyhook zeta = c_t/(2 sqrt(k_s m)) exactly, so the printed "
                                            "17.7 % is inconsistent with the printed c_t60 = 51.1)"})
    rows.append(compare("Table 2 (text)", "pCsky (mod.)", "c_t60 (gain for 60 mm)", "kN s/m", 51.1, ct60 / 1e3,
                        printed_tolerance("51.1"),
                        note="§4.1: c_t60 = 51.1 kN s/m. The paper's deflection reads 0.03-0.1 % above the exact "
                             "value (its 60.0 mm at 51.1 is our 59.94 mm; same sign at optim-A/B), which moves c_t60."))
    at_printed = cfg.assess(PureSkyhook(51.1e3))
    rows.append(compare("Table 2 (text)", "pCsky (mod.) at printed c_t = 51.1", "max suspension deflection", "mm",
                        60.0, at_printed["max_deflection_mm"], printed_tolerance("60.0") + propagated_rounding(
                            lambda p: cfg.assess(PureSkyhook(p["c_t"])), {"c_t": 51.1e3}, {"c_t": 50.0}
                        )["max_deflection_mm"]))
    return Scorecard(rows)


def _printed_corner_tolerance(cfg: StudyConfig, name: str) -> tuple[dict, dict]:
    printed = OPTIM_PRINTED[name]
    nominal = {k: v[1] for k, v in printed.items()}
    halves = {k: printed_tolerance(v[0]) for k, v in printed.items()}
    if name.endswith("-A)"):
        halves.pop("zeta")     # ζ = 0.707 is a fixed choice of the scheme, not a printed result
    return _sz(cfg, nominal), propagated_rounding(lambda p: _sz(cfg, p), nominal, halves)


def table3(cfg: StudyConfig, designs: Designs, map_fn=None) -> Scorecard:
    """Table 3 conventional (iCsky) rows: manual design, optim-A/B at printed and re-optimised values.

    ``map_fn`` runs the re-optimised rows' profile solves in parallel (same numbers)."""
    rows: list[ScoreRow] = []
    w_man = designs.wfc_manual
    man = cfg.assess(SelfZeroSkyhook(cfg.c_t_manual, w_man, cfg.zeta_butterworth))
    where = _where_attained(cfg, w_man)
    reason = (f"omega_fc of the manual design is not printed; the defining point (min peak deflection at c_t = "
              f"190 kN s/m, zeta = 0.707) is omega_fc = {w_man:.4f} rad/s with exact min deflection "
              f"{man['max_deflection_mm']:.2f} mm, above the printed 89.0 (no omega_fc attains it). The other printed "
              f"values are attained at omega_fc = " + ", ".join(f"{k} {v:.4f}" for k, v in where.items()) +
              " rad/s: consistent with a coarse search near 1.70.")
    rows += _rows("Table 3", "iCsky (man.)", TABLE3["iCsky (man.)"], man,
                  statuses={k: "unreproducible" for k, _, _ in QUANTITIES}, notes={k: reason for k, _, _ in QUANTITIES})
    for name in ("iCsky (optim.-A)", "iCsky (optim.-B)"):
        ours, spread = _printed_corner_tolerance(cfg, name)
        rows += _rows("Table 3", f"{name} at printed parameters", TABLE3[name], ours, extra_tol=spread)
        printed = {("c_t" if k == "w_ig" else k): (v[1] * (CT_BAR if k == "w_ig" else 1.0),
                                                    printed_tolerance(v[0]) * (CT_BAR if k == "w_ig" else 1.0))
                   for k, v in OPTIM_PRINTED[name].items() if not (k == "zeta" and name.endswith("-A)"))}
        rows += reoptimised_rows("Table 3", name, optim_problems(cfg)[name], designs.optima[name], printed,
                                 TABLE3[name], map_fn=map_fn)
    return Scorecard(rows)


def _where_attained(cfg: StudyConfig, w_man: float) -> dict[str, float]:
    """ω_fc (below the manual optimum) at which each printed iCsky (man.) value is attained, where one is."""
    out = {}
    for (key, qty, _), text in zip(QUANTITIES, TABLE3["iCsky (man.)"]):
        if key == "max_deflection_mm":
            continue
        def f(w: float, key=key, text=text) -> float:
            return cfg.assess(SelfZeroSkyhook(cfg.c_t_manual, w, cfg.zeta_butterworth))[key] - float(text)
        try:
            out[qty.split()[0] if key != "sensitivity_peak" else "Ms"] = brentq(f, 0.8 * w_man, 1.2 * w_man, xtol=1e-6)
        except ValueError:
            pass
    return out
