"""A results folder for one EN 12299 evaluation (``railtune comfort … --out DIR``), written atomically.

``comfort.json`` (the indices, :meth:`ComfortResult.to_json`), ``windows.csv`` (every 5-s window's weighted
r.m.s. per channel and its zone), ``zones.csv`` (per 5-min zone: P95 and P50 per channel, N_MV, N_VA, N_VD,
class), ``continuous.csv`` (C_C(t) per channel and P_DE(t) every 0.1 s), ``psd.csv`` (Welch PSDs of the
weighted channels), figures ``continuous.png``, ``psd.png``, ``scale.png``, ``report.html``/``report.md`` and
``manifest.json``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from railtune.comfort.en12299 import COMFORT_SCALE, WINDOW_S, ZONE_WINDOWS
from railtune.comfort.time_history import CHANNELS, ComfortResult
from railtune.report import (
    FigureBlock,
    KeyValueBlock,
    Paragraph,
    Section,
    TableBlock,
    atomic_output_dir,
    build_manifest,
    write_manifest,
)
from railtune.report.figures import new_figure, save_figure, style
from railtune.report.publish import write_reports

__all__ = ["write_comfort_outputs", "comfort_json"]

_LABEL = {ch: f"{pos} {ax} ({w.split('_', 1)[1].replace('_iso', ' ISO').capitalize()})"
          for ch, (pos, ax, w) in CHANNELS.items()}


def _json_safe(v: Any) -> Any:
    if isinstance(v, float) and not np.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _json_safe(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_json_safe(x) for x in v]
    return v


def comfort_json(result: ComfortResult, source: str) -> dict:
    """The public JSON object of one evaluation (``file`` first, then the indices)."""
    return _json_safe({"file": source, **result.to_json()})


def _csv(columns: Mapping[str, np.ndarray | list]) -> str:
    return pd.DataFrame({k: np.asarray(v) for k, v in columns.items()}).to_csv(index=False, float_format="%.8g")


def _figures(result: ComfortResult, out: Path) -> list[tuple[str, str]]:
    figs = []
    with style():
        # fixed layouts (no constrained-layout solve): a third of the drawing time
        fig, ax = new_figure(figsize=(7.0, 3.2), layout=None)
        fig.subplots_adjust(left=0.1, right=0.98, bottom=0.15, top=0.96)
        for ch in ("xp", "yp", "zp"):
            if ch in result.cc:
                ax.plot(result.cc_time_s, result.cc[ch], lw=1.0, label=f"C_C{CHANNELS[ch][1]} — {_LABEL[ch]}")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("C_C(t) [m/s²] (5-s r.m.s.)")
        ax.legend(loc="upper right", fontsize=8)
        save_figure(fig, out / "continuous.png")
        figs.append(("continuous.png", "Continuous comfort C_C(t): the 5-s sliding r.m.s. of the weighted floor "
                     "accelerations, every 0.1 s."))
        fig, ax = new_figure(figsize=(7.0, 3.2), layout=None)
        fig.subplots_adjust(left=0.12, right=0.98, bottom=0.15, top=0.96)
        f = result.psd_f_hz
        keep = np.flatnonzero((f >= 0.1) & (f <= min(80.0, result.fs_hz / 2)))   # below 0.1 Hz: window leakage
        # ~1 500 log-spaced of the Welch bins are plenty on a log axis (drawing all of them costs a second)
        keep = np.unique(keep[np.searchsorted(f[keep], np.geomspace(f[keep[0]], f[keep[-1]], 1500))
                              .clip(0, keep.size - 1)]) if keep.size > 1500 else keep
        for ch, G in result.psd.items():
            ax.loglog(f[keep], np.maximum(G[keep], 1e-30), lw=1.0, label=_LABEL[ch])
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("weighted PSD [(m/s²)²/Hz]")
        ax.legend(loc="lower left", fontsize=8)
        save_figure(fig, out / "psd.png")
        figs.append(("psd.png", "Welch PSDs of the weighted accelerations (Hann, 50 % overlap)."))
        fig, ax = new_figure(figsize=(7.0, 1.9), layout=None)
        fig.subplots_adjust(left=0.03, right=0.97, bottom=0.27, top=0.97)
        lo = 0.0
        colours = ("#1a9850", "#91cf60", "#fee08b", "#fc8d59", "#d73027")
        for (hi, label), colour in zip(COMFORT_SCALE, colours):
            top = min(hi, 6.0)
            ax.axvspan(lo, top, color=colour, alpha=0.6)
            ax.text((lo + top) / 2, 0.8, label, ha="center", va="center", fontsize=7)
            lo = top
        for z in result.zones:
            x = min(z.n_mv, 6.0)
            ax.plot([x], [0.55], "kv", ms=7)
            # stagger the labels so that zones with close N_MV stay readable
            ax.text(x, 0.42 - 0.11 * (z.index % 4), f"zone {z.index + 1}: {z.n_mv:.2f}", ha="center", fontsize=7)
        ax.set_xlim(0, 6)
        ax.set_ylim(0, 1)
        ax.set_yticks([])
        ax.set_xlabel("N_MV (EN 12299 comfort scale)")
        save_figure(fig, out / "scale.png")
        figs.append(("scale.png", "N_MV of every 5-min zone on the comfort scale."))
    return figs


def write_comfort_outputs(result: ComfortResult, out: str | os.PathLike[str], source: str,
                          config: Mapping[str, Any], extra: Mapping[str, Any] | None = None) -> list[Path]:
    """Write the results folder ``out`` (module docstring) atomically; returns the files written. ``extra``
    (e.g. a model's spectral N_MV) is added to ``comfort.json`` and the verdict."""
    final = Path(out)
    data = {**comfort_json(result, source), **_json_safe(dict(extra or {}))}
    with atomic_output_dir(final) as tmp:
        (tmp / "comfort.json").write_text(json.dumps(data, indent=2) + "\n")
        n_win = result.window_start_s.size
        (tmp / "windows.csv").write_text(_csv({
            "t_start_s": result.window_start_s, "t_end_s": result.window_start_s + WINDOW_S,
            "zone": np.arange(n_win) // ZONE_WINDOWS + 1,
            **{f"{ch}_rms_m_s2": result.window_rms[ch] for ch in result.channels}}))
        zones = pd.DataFrame([{"zone": z.index + 1, "t_start_s": z.t_start_s, "t_end_s": z.t_end_s,
                               "n_windows": z.n_windows, **{f"{ch}_p95_m_s2": v for ch, v in z.p95.items()},
                               **{f"{ch}_p50_m_s2": v for ch, v in z.p50.items()}, "n_mv": z.n_mv,
                               "n_va": z.n_va, "n_vd": z.n_vd, "classification": z.classification}
                              for z in result.zones])
        (tmp / "zones.csv").write_text(zones.to_csv(index=False, float_format="%.8g"))
        cont: dict[str, Any] = {"t_s": result.cc_time_s, **{f"cc_{CHANNELS[ch][1]}_{ch}_m_s2": v
                                                           for ch, v in result.cc.items()}}
        if result.pde is not None:
            cont["p_de_pct"] = np.interp(result.cc_time_s, result.pde_time_s, result.pde)
        (tmp / "continuous.csv").write_text(_csv(cont))
        (tmp / "psd.csv").write_text(_csv({"f_hz": result.psd_f_hz,
                                           **{f"{ch}_psd_m2_s4_hz": G for ch, G in result.psd.items()}}))
        figs = _figures(result, tmp)
        indices = {k: data[k] for k in ("n_mv", "classification", "n_va", "n_vd", "cc_x_max", "cc_y_max",
                                        "cc_z_max", "p_de_max", "p_ct", "duration_s", "fs_hz", *(extra or {}))}
        verdict = (f"N_MV = {result.n_mv:.2f} ({data['classification']}) over {len(result.zones)} zone(s) of up "
                   f"to 5 min, {result.duration_s:.1f} s sampled at {result.fs_hz:g} Hz.")
        sections = [
            Section("Verdict", [Paragraph(verdict), KeyValueBlock(indices, "EN 12299 indices"),
                                FigureBlock(tmp / "scale.png", figs[2][1])]
                    + [Paragraph("Note: " + w) for w in result.warnings]),
            Section("Zones", [TableBlock(zones, "Per 5-min zone: percentiles [m/s²] and indices")]),
            Section("Continuous comfort and spectra", [FigureBlock(tmp / name, cap) for name, cap in figs[:2]]),
            Section("Options", [KeyValueBlock({"file": source, **result.options}, "How the indices were computed")]),
        ]
        write_reports(tmp, f"EN 12299 comfort: {Path(source).name}", sections)
        write_manifest(tmp / "manifest.json", build_manifest("comfort", dict(config), None))
    return sorted(p for p in final.iterdir() if p.is_file())
