"""``[implementation]`` of a vertical, side-view or tilt study: the study's controllers as digital controllers
(issue 17).

    [implementation]
    fs = [100, 200, 500]     # sample rate(s) [Hz]: one number or a list
    c2d = "tustin"           # tustin | zoh | matched
    delay = 0                # computation delay [samples], 0 or 1
    prewarp_hz = 0.0         # Tustin prewarp frequency (0: none)
    aa_hz = 0.0              # anti-aliasing Butterworth before the sampler: cut-off [Hz] (0: none) ...
    aa_order = 2             # ... and order (1-8)
    tolerance = 0.01         # relative tolerance of the searches below
    lowest_rate = true       # the lowest standard rate keeping the key metrics within tolerance
    smallest_word = true     # at that rate, the smallest coefficient word doing the same

For every scheme with a feedback controller (the passive vehicle and command-driven tilt schemes have none) and
every rate: the continuous metrics, the sampled-data metrics and their relative change
(:mod:`railtune.implementation.sampled`, :mod:`railtune.implementation.sampled_tilt`), in
``tables/implementation.csv``. The key metrics of the searches: ride quality for a vertical vehicle (and the
coefficient word by |K(e^{jωT})| within the tolerance, :func:`railtune.implementation.fixedpoint.smallest_word`;
a controller matrix's — modal skyhook — every entry's);
P_CT (standing) and ride quality for the tilt vehicle (the word by those metrics,
:func:`railtune.implementation.sampled_tilt.smallest_tilt_word`).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

import pandas as pd

from railtune.implementation.digital import C2D_METHODS, SampleRateWarning, digital_controller
from railtune.implementation.digital_mimo import digital_matrix, is_multichannel
from railtune.implementation.fixedpoint import smallest_word
from railtune.implementation.sampled import assess_sampled, lowest_sample_rate
from railtune.implementation.sampled_side_view import (
    SIDE_VIEW_SAMPLED_KEYS,
    assess_sampled_side_view,
    lowest_side_view_rate,
)
from railtune.implementation.sampled_tilt import assess_sampled_tilt, lowest_tilt_rate, smallest_tilt_word
from railtune.metrics.tilt_precedence import is_command_driven
from railtune.report import Paragraph, Section, TableBlock
from railtune.studies.files.checks import MISSING, Checker

__all__ = ["normalise_implementation", "implementation_frame", "implementation_section", "KEYS", "COMPARED"]

KEYS = ("fs", "c2d", "delay", "prewarp_hz", "aa_hz", "aa_order", "tolerance", "lowest_rate", "smallest_word")
#: The metrics listed per evaluation (the first ones are the searches' key metrics).
COMPARED = {"vertical": ("ride_quality_pct_g", "max_deflection_mm", "min_damping_pct", "sensitivity_peak"),
            "side-view": ("ride_quality_pct_g", "ride_quality_front_pct_g", "ride_quality_rear_pct_g",
                          "max_deflection_front_mm", "max_deflection_rear_mm", "min_damping_pct", "sensitivity_peak",
                          "actuator_force_rms_kn"),
            "tilt": ("pct_standing", "ride_quality_pct_g", "peak_lateral_accel_pct_g", "gain_margin_db",
                     "phase_margin_deg", "sensitivity_peak")}
_KEY_METRICS = {"vertical": ("ride_quality_pct_g",), "tilt": ("pct_standing", "ride_quality_pct_g"),
                "side-view": SIDE_VIEW_SAMPLED_KEYS}


def normalise_implementation(data: Mapping[str, Any], ck: Checker) -> dict[str, Any] | None:
    """The checked ``[implementation]`` section (module docstring), ``None`` when absent."""
    if "implementation" not in data:
        return None
    t = ck.table("implementation", data, "implementation")
    ck.keys("implementation", t, KEYS)
    raw = t.get("fs", MISSING)
    rates: list[float] = []
    if isinstance(raw, list):
        if not raw:
            ck.add("implementation.fs", raw, "a sample rate [Hz] > 0 or a non-empty list of them")
        for i, _ in enumerate(raw):
            v = ck.number(f"implementation.fs[{i}]", dict(enumerate(raw)), i, None, low=0.0, low_open=True,
                          high=1e6, unit="Hz")
            if v is not None:
                rates.append(v)
    else:
        v = ck.number("implementation.fs", t, "fs", low=0.0, low_open=True, high=1e6, unit="Hz")
        rates = [v] if v is not None else []
    return {"fs": sorted(set(rates)),
            "c2d": ck.choice("implementation.c2d", t, "c2d", C2D_METHODS, "tustin"),
            "delay": ck.integer("implementation.delay", t, "delay", 0, 0, 1),
            "prewarp_hz": ck.number("implementation.prewarp_hz", t, "prewarp_hz", 0.0, low=0.0, unit="Hz"),
            "aa_hz": ck.number("implementation.aa_hz", t, "aa_hz", 0.0, low=0.0, unit="Hz"),
            "aa_order": ck.integer("implementation.aa_order", t, "aa_order", 2, 1, 8),
            "tolerance": ck.number("implementation.tolerance", t, "tolerance", 0.01, low=0.0, high=1.0,
                                   low_open=True, high_open=True),
            "lowest_rate": ck.boolean("implementation.lowest_rate", t, "lowest_rate", True),
            "smallest_word": ck.boolean("implementation.smallest_word", t, "smallest_word", True)}


def _search(evaluation: str, ev: Any, ctrl: Any, cont: dict[str, Any], cfg: Mapping[str, Any]
            ) -> tuple[float | None, int | None]:
    tol = cfg["tolerance"]
    if not cfg["lowest_rate"]:
        return None, None
    how = {"method": cfg["c2d"], "delay": cfg["delay"], "aa_hz": cfg["aa_hz"], "aa_order": cfg["aa_order"]}
    if evaluation == "tilt":
        lowest, _ = lowest_tilt_rate(ev, ctrl, cont, tolerance=tol, **how)
        word = smallest_tilt_word(ev, ctrl, lowest, cont, tolerance=tol, **how)[0] \
            if lowest is not None and cfg["smallest_word"] else None
        return lowest, word
    if evaluation == "side-view":
        lowest, _ = lowest_side_view_rate(ev, ctrl, cont, tolerance=tol, **how)
    else:
        lowest, _ = lowest_sample_rate(ev.vehicle, ctrl, cont["ride_quality_pct_g"], tolerance=tol,
                                       irregularity=ev.irregularity, gradient=ev.gradient, **how)
    word = None
    if lowest is not None and cfg["smallest_word"]:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SampleRateWarning)
            if is_multichannel(ctrl):                   # a transfer matrix: every entry within the tolerance
                entries = [dc for _, _, dc in digital_matrix(ctrl, lowest, cfg["c2d"]).entries]
            else:
                entries = [digital_controller(ctrl, lowest, cfg["c2d"], legacy=ev.vehicle.legacy_sign_convention)]
        word = max(smallest_word(dc, tol).word_bits for dc in entries)
    return lowest, word


def implementation_frame(cfg: Mapping[str, Any], schemes: Mapping[str, Any], evaluation: str,
                         ev: Any) -> pd.DataFrame:
    """One row per (scheme, rate): continuous and sampled metrics, their change, the searches' results."""
    sampled_of = {"tilt": assess_sampled_tilt, "side-view": assess_sampled_side_view}.get(evaluation, assess_sampled)
    rows = []
    for name, ctrl in schemes.items():
        if ctrl is None or is_command_driven(ctrl):
            continue
        cont = ev.assess(ctrl).as_dict()
        lowest, word = _search(evaluation, ev, ctrl, cont, cfg)
        for fs in cfg["fs"]:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", SampleRateWarning)
                s = sampled_of(ev, ctrl, fs, cfg["c2d"], cfg["delay"], cfg["prewarp_hz"], cfg["aa_hz"],
                               cfg["aa_order"]).as_dict()
            row: dict[str, Any] = {"scheme": name, "fs_hz": fs, "c2d": cfg["c2d"], "delay": cfg["delay"],
                                   "aa_hz": cfg["aa_hz"], "stable": bool(s["stable"])}
            for k in COMPARED[evaluation]:
                c, v = cont.get(k), s.get(k)
                row[f"{k} (continuous)"] = c
                row[k] = v
                row[f"{k} change [%]"] = None if v is None or not c else 100.0 * (v / c - 1.0)
            row[f"lowest fs within {100 * cfg['tolerance']:g} % [Hz]"] = lowest
            row["smallest word at that fs [bits]"] = word
            rows.append(row)
    return pd.DataFrame(rows)


def implementation_section(frame: pd.DataFrame, cfg: Mapping[str, Any], evaluation: str) -> Section:
    key = " and ".join(_KEY_METRICS[evaluation])
    about = (f"The controllers as digital controllers: {cfg['c2d']} K(z), the command held (ZOH), the measurement "
             "sampled before the update" + (f" through a Butterworth of order {cfg['aa_order']} at "
                                             f"{cfg['aa_hz']:g} Hz" if cfg["aa_hz"] else "")
             + f", {cfg['delay']} sample(s) of computation delay, every metric of the "
             f"sampled-data loop computed exactly. The lowest standard rate keeps {key} within "
             f"{100 * cfg['tolerance']:g} % of the continuous design at every rate above it; the word is the smallest "
             "coefficient word (per-section Q formats) at that rate doing the same"
             + (" for |K(e^jwT)|" if evaluation != "tilt" else "") + ".")
    return Section("Implementation - sample rate and word length", [
        Paragraph(about), TableBlock(frame, "tables/implementation.csv", float_format=".5g")])
