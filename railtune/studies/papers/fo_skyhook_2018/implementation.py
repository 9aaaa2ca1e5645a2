"""Beyond the paper: what each optimum design needs on a control unit (issue 17, "done when" item 3).

For every designed scheme of Tables 2–3: the lowest standard sample rate from which the sampled-data ride
quality (:func:`railtune.implementation.sampled.lowest_sample_rate`: ZOH, sampling before the update, Tustin,
no computation delay) stays within 1 % of the continuous value, and at that rate the smallest coefficient word
that keeps K(e^{jωT}) within 1 % in gain and phase (:func:`railtune.implementation.fixedpoint.smallest_word`),
and the smallest word of the whole fixed-point arithmetic (coefficients, states and the rounding noise they
carry: :func:`railtune.implementation.roundoff.smallest_arithmetic_word`) that keeps the sampled ride quality
within 1 % of its floating-point value, for measurements scaled to |z̈| ≤ :data:`ACCEL_FULL_SCALE`.
The fractional designs are exact (irrational) in the paper; on a processor they run as a rational approximant:
Oustaloup N = 5 on [1e-2, 1e2] rad/s here, whose own ride-quality error against the exact design is listed (the
reference of the 1 % is the approximant's continuous value, so the column isolates what sampling costs).
"""

from __future__ import annotations

import dataclasses
import warnings

import pandas as pd

from railtune.controllers.fractional_skyhook import Approximation
from railtune.implementation.digital import SampleRateWarning, digital_controller
from railtune.implementation.fixedpoint import smallest_word
from railtune.implementation.roundoff import smallest_arithmetic_word
from railtune.implementation.sampled import lowest_sample_rate
from railtune.metrics.quarter_car import assess_quarter_car
from railtune.studies.papers.fo_skyhook_2018.comfort import DESIGNED
from railtune.studies.papers.fo_skyhook_2018.config import StudyConfig

__all__ = ["implementation_table", "implementation_row", "APPROXIMANT", "TOLERANCE", "ACCEL_FULL_SCALE"]

#: The rational form a fractional design runs as.
APPROXIMANT = Approximation("oustaloup", 5, (1e-2, 1e2))
#: Relative tolerance on ride quality (sample rate) and on K(e^{jωT}) (word length).
TOLERANCE = 0.01
#: The body-acceleration range the fixed-point arithmetic is scaled for [m/s²]: ±5 (about ±0.5 g, well above the
#: gradient entry's and the track's body accelerations of these designs). A stated choice, not a sourced value.
ACCEL_FULL_SCALE = 5.0


def implementation_table(cfg: StudyConfig, controllers: dict, map_fn=None) -> pd.DataFrame:
    """One row per designed scheme (module docstring); ``map_fn`` (an executor's map) runs the schemes."""
    jobs = [(cfg, name, controllers[name]) for name in DESIGNED if controllers.get(name) is not None]
    return pd.DataFrame(list((map_fn or map)(implementation_row, jobs)))


def implementation_row(job: tuple) -> dict:
    """The row of one scheme: ``job`` = (cfg, name, controller)."""
    cfg, name, ctrl = job
    exact_rq = assess_quarter_car(cfg.vehicle, ctrl, cfg.gradient, cfg.irregularity).ride_quality_pct_g
    rational = dataclasses.replace(ctrl, approx=APPROXIMANT) if hasattr(ctrl, "approx") else ctrl
    cont = assess_quarter_car(cfg.vehicle, rational, cfg.gradient, cfg.irregularity).ride_quality_pct_g
    lowest, values = lowest_sample_rate(cfg.vehicle, rational, cont, tolerance=TOLERANCE,
                                        irregularity=cfg.irregularity, gradient=cfg.gradient)
    row = {"scheme": name, "form": "Oustaloup N=5 [1e-2, 1e2]" if rational is not ctrl else "rational",
           "ride_quality_pct_g (continuous)": cont, "approximant error vs exact [%]": 100 * (cont / exact_rq - 1),
           "lowest fs within 1 % [Hz]": lowest, "ride quality at that fs [%]": None,
           "smallest word at that fs [bits]": None, "smallest arithmetic word, |y| <= 5 m/s^2 [bits]": None}
    if lowest is not None:
        row["ride quality at that fs [%]"] = 100 * (values[lowest] / cont - 1)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SampleRateWarning)
            dc = digital_controller(rational, lowest, legacy=cfg.vehicle.legacy_sign_convention)
        row["smallest word at that fs [bits]"] = smallest_word(dc, TOLERANCE).word_bits
        row["smallest arithmetic word, |y| <= 5 m/s^2 [bits]"] = smallest_arithmetic_word(
            cfg.vehicle, rational, dc, ACCEL_FULL_SCALE, values[lowest], TOLERANCE, cfg.irregularity)[0]
    return row
