"""Published values of Hassan, Zolotas & Margetts (2017), "Optimised PID control for tilting trains",
Systems Science & Control Engineering 5(1), 25–41 (``shared/papers/tilt-pid-2017.md``), as printed.

Table 4's controllers are published data of :mod:`railtune.controllers.published` (re-exported here); read
them with :meth:`railtune.controllers.pid.PID.from_transfer_function`. Then the printed eq. (6), the
Table 3 constraints, Table 5, Table 6, the §4.1 Ziegler–Nichols data and Tables 8–9.

Table 5 is "PID controller performance assessment with the different time-domain optimization approaches",
the Table 4 controllers on the full end-view model at 58 m/s. Keys are the Table 4 names
(:data:`TABLE4_CONTROLLERS`) and the metric names of :data:`railtune.metrics.tilt.TILT_METRIC_KEYS`. Its
stochastic cells (``ride_quality_pct_g``, ``ride_quality_degradation_pct``) cannot be reproduced digit for
digit: they come from one fixed 1200 m time realisation with an unstated weighting and band, and the four
"7.5 %" values are the optimiser's constraint on that same run (``shared/reference/comfort-and-track.md``).
Compare them by ranking only (:data:`TABLE5_STOCHASTIC_STATUS`).
"""

from __future__ import annotations

from railtune.controllers.published import TABLE4_CONTROLLERS

__all__ = ["TABLE4_CONTROLLERS", "EQ6_PRINTED", "TABLE3_CONSTRAINTS", "TABLE5", "TABLE5_NONTILTING_RQ_PCT_G",
           "TABLE5_DETERMINISTIC_KEYS", "TABLE5_STOCHASTIC_KEYS", "TABLE5_STOCHASTIC_STATUS", "TABLE6_MARGINS",
           "ZN_ULTIMATE", "TABLE8_PAPER", "TABLE9_PAPER"]

#: The printed numbers of eq. (6) in the verified arrangement: gain, real zeros (s + a), quadratic zero
#: factors (s² + b s + c), real pole, quadratic pole factors. Strings keep the printed digits.
EQ6_PRINTED: dict[str, tuple] = {
    "gain": "27531",
    "real_zeros": ("-26.18", "-40.73", "29.36", "6.02"),          # roots (signs as in (s+26.18), (s−29.36))
    "quad_zeros": (("7.65", "24.44"), ("4.825", "15870")),
    "real_poles": ("-23.2",),
    "quad_poles": (("1.38", "17.44"), ("5.11", "88.02"), ("22", "483.6"), ("29.15", "4888"),
                   ("41.73", "28440")),
}

#: Table 3 constraints per controller (GM absolute, PM deg, rqd %, Ms, ‖W_δ T‖∞); CF1/CF2 "at least
#: absolute stability" is GM ≥ 1.2, PM ≥ 20° by the paper's remark (i).
TABLE3_CONSTRAINTS: dict[str, dict[str, float]] = {
    "CF1": {"gm": 1.2, "pm": 20.0}, "CF2": {"gm": 1.2, "pm": 20.0}, "CF3": {"rqd": 7.5},
    "CF4": {"gm": 1.45, "pm": 45.0}, "CF5": {"gm": 1.45, "pm": 45.0, "rqd": 7.5},
    "CF6": {"gm": 1.45, "pm": 45.0, "rqd": 7.5}, "CF7": {"rqd": 7.5, "ms": 2.0},
    "CF8": {"rqd": 7.5, "ms": 2.0, "rs": 1.0},
}

TABLE5_DETERMINISTIC_KEYS = ("rms_lateral_deviation_pct_g", "peak_lateral_accel_pct_g", "rms_roll_deviation_rad_s",
                             "peak_roll_rate_rad_s", "peak_jerk_pct_g_s", "pct_standing", "pct_seated")
TABLE5_STOCHASTIC_KEYS = ("ride_quality_pct_g", "ride_quality_degradation_pct")

_ROWS = {   # rms dev %g, peak %g, roll rms rad/s, roll peak rad/s, jerk %g/s, P_CT st, P_CT se, RQ %g, rqd %
    "Z-N PID (Original)": (6.22, 20.797, 0.034, 0.079, 11.499, 76.192, 24.698, 2.709, -4.884),
    "Z-N PID (De-tuned)": (4.066, 17.348, 0.029, 0.091, 9.703, 65.153, 20.339, 2.936, 3.1),
    "CF1": (2.775, 15.370, 0.027, 0.119, 9.857, 66.833, 19.724, 3.642, 27.873),
    "CF2": (2.775, 15.367, 0.027, 0.119, 9.857, 66.829, 19.722, 3.642, 27.88),
    "CF3": (3.291, 16.199, 0.031, 0.108, 9.824, 66.141, 20.025, 3.062, 7.5),
    "CF4": (3.325, 15.081, 0.026, 0.099, 8.962, 58.98, 17.895, 3.373, 18.448),
    "CF5": (3.612, 16.290, 0.027, 0.099, 9.603, 63.68, 19.570, 3.062, 7.5),
    "CF6": (3.997, 16.660, 0.028, 0.090, 9.313, 62.3, 19.342, 3.062, 7.5),
    "CF7": (4.204, 16.979, 0.029, 0.090, 9.307, 63.1, 19.604, 3.061, 7.49),
    "CF8": (4.625, 17.749, 0.031, 0.088, 9.280, 64.834, 20.198, 3.031, 6.412),
}

TABLE5: dict[str, dict[str, float]] = {
    name: dict(zip(TABLE5_DETERMINISTIC_KEYS + TABLE5_STOCHASTIC_KEYS, row)) for name, row in _ROWS.items()
}
"""Table 5 cells as printed, per controller (units as in the key names)."""

TABLE5_NONTILTING_RQ_PCT_G = 2.848
"""Table 5 footnote: ride quality of the non-tilting train running at the higher speed (58 m/s) [%g]."""

TABLE5_STOCHASTIC_STATUS = (
    "unreproducible: one fixed 1200 m time realisation with unstated weighting/band; single-run s.d. is "
    "3-15 points of degradation; compare rankings (shared/reference/comfort-and-track.md)"
)

TABLE6_MARGINS: dict[str, dict[str, float]] = {
    "Z-N PID (Original)": {"gain_margin_db": 2.40, "phase_margin_deg": 80.9, "bandwidth_rad_s": 0.486,
                           "sensitivity_peak": 4.12},
    "Z-N PID (De-tuned)": {"gain_margin_db": 3.7, "phase_margin_deg": 35.0, "bandwidth_rad_s": 0.98,
                           "sensitivity_peak": 2.92},
    "CF1": {"gain_margin_db": 1.45, "phase_margin_deg": 15.0, "bandwidth_rad_s": 3.95, "sensitivity_peak": 6.16},
    "CF2": {"gain_margin_db": 1.42, "phase_margin_deg": 10.0, "bandwidth_rad_s": 4.16, "sensitivity_peak": 7.7},
    "CF3": {"gain_margin_db": 1.44, "phase_margin_deg": 21.9, "bandwidth_rad_s": 4.15, "sensitivity_peak": 6.68},
    "CF4": {"gain_margin_db": 3.22, "phase_margin_deg": 44.9, "bandwidth_rad_s": 1.2, "sensitivity_peak": 3.22},
    "CF5": {"gain_margin_db": 3.23, "phase_margin_deg": 45.1, "bandwidth_rad_s": 1.12, "sensitivity_peak": 3.23},
    "CF6": {"gain_margin_db": 4.1, "phase_margin_deg": 91.8, "bandwidth_rad_s": 0.9, "sensitivity_peak": 2.63},
    "CF7": {"gain_margin_db": 6.0, "phase_margin_deg": 91.45, "bandwidth_rad_s": 0.84, "sensitivity_peak": 2.0},
    "CF8": {"gain_margin_db": 6.01, "phase_margin_deg": 89.9, "bandwidth_rad_s": 0.71, "sensitivity_peak": 1.99},
}
"""Table 6: GM [dB], PM [deg], "CL B/W" [rad/s] (ω_B from |S|) and ‖S‖∞ as printed."""

ZN_ULTIMATE: dict[str, float] = {"k_u": 0.325, "T_u": 0.825}
"""§4.1: ultimate gain and period of eq. (6) as printed (rounded) [-], [s]."""

_U = None   # "Unstable"
TABLE8_PAPER: dict[str, dict[str, float | None]] = {
    "P0": {"Z-N Detuned": 3.1, "CF3": 7.5, "CF6": 7.5, "CF7": 7.49, "CF8": 6.41},
    "P1": {"Z-N Detuned": 9.95, "CF3": 20.55, "CF6": 13.66, "CF7": 15.45, "CF8": 11.61},
    "P2": {"Z-N Detuned": -1.33, "CF3": _U, "CF6": 50.97, "CF7": 9.07, "CF8": 12.10},
    "P3": {"Z-N Detuned": _U, "CF3": _U, "CF6": _U, "CF7": 33.65, "CF8": 40.83},
    "P4": {"Z-N Detuned": 27.87, "CF3": 135.56, "CF6": 36.36, "CF7": 40.35, "CF8": 24.96},
}
"""Table 8 as printed: ride-quality degradation [%] ("unit is %g" in the caption), ``None`` = "Unstable"."""

TABLE9_PAPER: dict[str, dict[str, float | None]] = {
    "P0": {"Z-N Detuned": 65.15, "CF3": 66.14, "CF6": 62.3, "CF7": 63.1, "CF8": 64.83},
    "P1": {"Z-N Detuned": 63.2, "CF3": 59.21, "CF6": 62.57, "CF7": 63.68, "CF8": 66.1},
    "P2": {"Z-N Detuned": 81.32, "CF3": _U, "CF6": 68.68, "CF7": 65.01, "CF8": 66.0},
    "P3": {"Z-N Detuned": _U, "CF3": _U, "CF6": _U, "CF7": 69.54, "CF8": 67.47},
    "P4": {"Z-N Detuned": 64.81, "CF3": 62.86, "CF6": 65.56, "CF7": 67.11, "CF8": 70.12},
}
"""Table 9 as printed: P_CT standing [% of passengers], ``None`` = "Unstable"."""
