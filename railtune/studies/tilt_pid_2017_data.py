"""Published data of Hassan, Zolotas & Margetts (2017), "Optimised PID control for tilting trains",
Systems Science & Control Engineering 5(1), 25–41 (``shared/papers/tilt-pid-2017.md``).

Values exactly as printed; Table 4's controllers are published data of :mod:`railtune.controllers.published`
(re-exported here); read them with :meth:`railtune.controllers.pid.PID.from_transfer_function`.
"""

from __future__ import annotations

from railtune.controllers.published import TABLE4_CONTROLLERS

__all__ = ["TABLE4_CONTROLLERS", "TABLE6_MARGINS", "ZN_ULTIMATE"]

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
