"""Published values of fo-skyhook-2018 (Zolotas & Goodall, VSD 2018), with their printed digits.

Tables 2 and 3 as printed (the tolerances are derived from their digits, :mod:`railtune.studies.papers.tolerance`),
the §4.1 text's digits, the printed optim-A/B designs, the gain scale c̄_t and the §7 robustness counts.
"""

from __future__ import annotations

__all__ = ["QUANTITIES", "TABLE2", "TABLE3", "TEXT_DIGITS", "OPTIM_PRINTED", "CT_BAR", "ROBUSTNESS_PAPER"]

#: (key in the metrics, scorecard quantity, unit)
QUANTITIES = (("ride_quality_pct_g", "ride quality", "%g"),
              ("max_deflection_mm", "max suspension deflection", "mm"),
              ("min_damping_pct", "min closed-loop damping", "%"),
              ("sensitivity_peak", "sensitivity peak ||S||inf", "abs"))

#: Table 2 as printed (ride qual. %g, max defl. mm, min ζ %, ‖S‖∞). "" = not printed.
TABLE2 = {
    "Passive": ("3.37", "33.8", "17.3", ""),
    "pCsky (man.)": ("1.10", "156.0", "66.0", "1.00"),
    "pCsky (mod.)": ("2.12", "60.0", "17.7", "1.00"),
    "tpCsky (optim.)": ("2.11", "60.0", "16.7", "1.02"),
}
#: Table 3 as printed.
TABLE3 = {
    "iCsky (man.)": ("1.270", "89.0", "23.9", "2.22"),
    "iCsky (optim.-A)": ("1.843", "60.0", "26.9", "1.40"),
    "iCsky (optim.-B)": ("1.808", "60.0", "31.4", "1.52"),
    "tiCsky": ("1.733", "60.0", "24.3", "1.65"),
    "tifCsky": ("1.706", "60.0", "25.6", "1.84"),
}
#: §4.1 prints the pCsky (man.) deflection and damping as "156mm" and "66% damping"; Table 2 appends ".0".
TEXT_DIGITS = {("pCsky (man.)", "max_deflection_mm"): "156", ("pCsky (man.)", "min_damping_pct"): "66"}
#: Printed design values: optim-A eq. (6), optim-B eq. (7); c_t = 190e3·ω_ig with ω_ig printed to 3 decimals.
OPTIM_PRINTED = {
    "iCsky (optim.-A)": {"w_fc": ("1.59", 1.59), "w_ig": ("0.419", 0.419), "zeta": ("0.707", 0.707)},
    "iCsky (optim.-B)": {"w_fc": ("1.87", 1.87), "w_ig": ("0.417", 0.417), "zeta": ("0.55", 0.55)},
}
CT_BAR = 190e3   # c̄_t [N s/m]: c_t = c̄_t·ω_ig (paper eqs. (6), (7))

#: §7: plants (of 101) keeping max deflection <= 60 mm.
ROBUSTNESS_PAPER = {"tifCsky": 52, "tiCsky": 40, "iCsky (optim.-B)": 48, "iCsky (optim.-A)": 51}
