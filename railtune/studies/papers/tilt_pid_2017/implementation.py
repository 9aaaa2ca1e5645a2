"""Beyond the paper: what CF7 and CF8 need on a control unit (issue 17, "done when" item 3).

tilt-pid-2017 closes on "implementation on rail vehicle simulation software" as the authors' current work. For
the printed Table 4 controllers CF7 and CF8 on the study's scenario (Table 5's curve, the study's weighting and
irregularity): the lowest standard sample rate from which P_CT (standing) and ride quality of the sampled-data
loop both stay within 1 % of the continuous design (:func:`railtune.implementation.sampled_tilt.lowest_tilt_rate`:
ZOH, y_ecd sampled before the update, Tustin, no computation delay), the margins of the digital loop at that
rate, and the smallest coefficient word at that rate that keeps both within 1 %
(:func:`~railtune.implementation.sampled_tilt.smallest_tilt_word`: per-section Q formats).
"""

from __future__ import annotations

import warnings

import pandas as pd

from railtune.controllers.registry import make_controller
from railtune.implementation.digital import SampleRateWarning
from railtune.implementation.sampled_tilt import lowest_tilt_rate, sampled_tilt_metrics, smallest_tilt_word
from railtune.metrics.tilt_evaluator import evaluator
from railtune.report import Paragraph, Section, TableBlock
from railtune.studies.papers.tilt_pid_2017.config import StudyConfig

__all__ = ["implementation_table", "implementation_row", "implementation_section", "SCHEMES", "TOLERANCE"]

#: The schemes of the section (the paper's printed Table 4 rows).
SCHEMES = ("CF7", "CF8")
#: Relative tolerance on P_CT (standing) and ride quality.
TOLERANCE = 0.01


def implementation_table(cfg: StudyConfig, map_fn=None) -> pd.DataFrame:
    """One row per scheme of :data:`SCHEMES` (module docstring); ``map_fn`` (an executor's map) runs them."""
    return pd.DataFrame(list((map_fn or map)(implementation_row, [(cfg, s) for s in SCHEMES])))


def implementation_row(job: tuple) -> dict:
    """The row of one scheme: ``job`` = (cfg, scheme)."""
    cfg, scheme = job
    ev = evaluator(cfg.vehicle, cfg.curve, cfg.irregularity, cfg.weighting, dt=cfg.dt)
    ctrl = make_controller("table4", {"row": scheme})
    cont = ev.assess(ctrl).as_dict()
    lowest, values = lowest_tilt_rate(ev, ctrl, cont, tolerance=TOLERANCE)
    row = {"scheme": scheme, "pct_standing (continuous)": cont["pct_standing"],
           "ride_quality_pct_g (continuous)": cont["ride_quality_pct_g"], "lowest fs within 1 % [Hz]": lowest,
           "P_CT change at that fs [%]": None, "ride quality change at that fs [%]": None,
           "gain margin at that fs [dB] (continuous)": None, "phase margin at that fs [deg] (continuous)": None,
           "smallest word at that fs [bits]": None, "P_CT change at that word [%]": None,
           "ride quality change at that word [%]": None}
    if lowest is None:
        return row
    v = values[lowest]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SampleRateWarning)
        loop = sampled_tilt_metrics(ev, ctrl, lowest, only=("loop",))
    row.update({"P_CT change at that fs [%]": 100 * (v["pct_standing"] / cont["pct_standing"] - 1),
                "ride quality change at that fs [%]": 100 * (v["ride_quality_pct_g"] / cont["ride_quality_pct_g"] - 1),
                "gain margin at that fs [dB] (continuous)": f"{loop['gain_margin_db']:.3f} "
                                                            f"({cont['gain_margin_db']:.3f})",
                "phase margin at that fs [deg] (continuous)": f"{loop['phase_margin_deg']:.2f} "
                                                              f"({cont['phase_margin_deg']:.2f})"})
    word, wv = smallest_tilt_word(ev, ctrl, lowest, cont, tolerance=TOLERANCE)
    if word is not None:
        row.update({"smallest word at that fs [bits]": word,
                    "P_CT change at that word [%]": 100 * (wv["pct_standing"] / cont["pct_standing"] - 1),
                    "ride quality change at that word [%]": 100 * (wv["ride_quality_pct_g"]
                                                                   / cont["ride_quality_pct_g"] - 1)})
    return row


def implementation_section(frame: pd.DataFrame, csv_name: str) -> Section:
    """The report section (module docstring)."""
    about = ("The paper ends on implementation as the authors' current work. Here the printed CF7 and CF8 run as "
             "digital controllers: y_ecd sampled every T, K(z) by Tustin, the command held (ZOH), every metric of "
             "the sampled-data loop computed exactly (the curve by superposition on a grid of whole fractions of "
             "T, ride quality by the uniform-sampling lemma with the aliases, margins on the unit circle). Each "
             "row gives the lowest standard rate keeping P_CT (standing) and ride quality within 1 % of the "
             "continuous design, and at that rate the smallest coefficient word (per-section Q formats) doing the "
             "same. Both PIDs have their derivative filter at 1000 rad/s (159 Hz): below 318 Hz Tustin maps it "
             "with warping, which the metrics show to be harmless here.")
    return Section("Beyond the paper - CF7 and CF8 on the train", [
        Paragraph(about), TableBlock(frame, f"tables/{csv_name}", float_format=".4g")])
