"""The explorer's "add to report": each snapshot (the point's values, its metrics and its figures) is kept in
``<out>/snapshots/`` and ``<out>/report.html`` is rewritten from all of them, atomically, with a manifest.

Figures are drawn with matplotlib (the report's plotting library) from the same curves the page shows
(:func:`railtune.explore.views.design_curves`), one PNG per snapshot.
"""

from __future__ import annotations

import html
import io
import json
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from railtune.explore.session import ExploreSession, shown  # noqa: E402
from railtune.report.manifest import build_manifest, to_jsonable, write_manifest  # noqa: E402
from railtune.report.output import write_bytes_atomic, write_text_atomic  # noqa: E402

__all__ = ["add_snapshot", "snapshot_figure"]


def snapshot_figure(curves: dict[str, Any], title: str) -> bytes:
    """The point's six panels as one PNG."""
    fig, ax = plt.subplots(2, 3, figsize=(13, 7), layout="constrained")
    fig.suptitle(title)
    if "loop_mag_db" in curves:
        ax[0, 0].semilogx(curves["w"], curves["loop_mag_db"])
        ax[0, 0].axhline(0.0, color="gray", ls="--")
    ax[0, 0].set(title="loop L = K G", xlabel="ω [rad/s]", ylabel="|L| [dB]")
    if "loop_phase_deg" in curves:
        ax[1, 0].semilogx(curves["w"], curves["loop_phase_deg"])
        ax[1, 0].axhline(-180.0, color="gray", ls="--")
    ax[1, 0].set(title="phase of L", xlabel="ω [rad/s]", ylabel="∠L [deg]")
    if "sens_mag" in curves:
        if "sens_band_low" in curves:
            ax[0, 1].fill_between(curves["w"], curves["sens_band_low"], curves["sens_band_high"], alpha=0.3,
                                  color="orange", label="perturbed plants")
        ax[0, 1].semilogx(curves["w"], curves["sens_mag"], label="nominal")
        ax[0, 1].legend()
    ax[0, 1].set(title="|S|", xlabel="ω [rad/s]", xscale="log")
    if "pole_re" in curves:
        ax[1, 1].plot(curves["pole_re"], curves["pole_im"], "x")
        ax[1, 1].axvline(0.0, color="gray")
    if "zero_re" in curves:
        ax[1, 1].plot(curves["zero_re"], curves["zero_im"], "o", mfc="none", color="firebrick")
    ax[1, 1].set(title="closed-loop poles (×), zeros of L (○)", xlabel="Re [1/s]", ylabel="Im [rad/s]")
    resp, ref, label = (("accel_pct_g", "accel_passive_pct_g", "[%g]") if "accel_passive_pct_g" in curves
                        else ("deflection_mm", "deflection_passive_mm", "[mm]"))
    if ref in curves:
        ax[0, 2].plot(curves["t"], curves[ref], "--", color="gray", label="reference")
    if resp in curves:
        ax[0, 2].plot(curves["t"], curves[resp], label="design")
    ax[0, 2].set(title="deterministic response", xlabel="t [s]", ylabel=label)
    if "psd_passive" in curves:
        ax[1, 2].loglog(curves["psd_f"], curves["psd_passive"], "--", color="gray", label="reference")
    if "psd" in curves:
        ax[1, 2].loglog(curves["psd_f"], curves["psd"], label="design")
    ax[1, 2].set(title="acceleration PSD", xlabel="f [Hz]", ylabel="[(m/s²)²/Hz]")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80)
    plt.close(fig)
    return buf.getvalue()


def _page(snapshots: list[dict[str, Any]]) -> str:
    parts = ["<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>railtune explore report</title>",
             "<style>body{font:14px sans-serif;max-width:1100px;margin:auto}table{border-collapse:collapse}"
             "td,th{border-bottom:1px solid #ddd;padding:2px 8px}img{max-width:100%}</style></head><body>",
             "<h1>railtune explore: design snapshots</h1>"]
    for s in snapshots:
        parts.append(f"<section id='snapshot-{s['n']}'><h2>Snapshot {s['n']}: {html.escape(s['title'])}</h2>")
        parts.append("<table><tr><th>parameter</th><th>value</th></tr>" + "".join(
            f"<tr><td>{html.escape(k)}</td><td>{html.escape(str(v))}</td></tr>" for k, v in s["values"].items())
            + "</table>")
        parts.append("<table><tr><th>metric</th><th>value</th><th>unit</th><th>goal</th></tr>" + "".join(
            f"<tr><td>{html.escape(k)}</td><td>{html.escape(v)}</td><td>{html.escape(u)}</td><td>{g}</td></tr>"
            for k, u, v, g in s["metrics"]) + "</table>")
        parts.append(f"<figure><img src='snapshots/{s['png']}' alt='loop, sensitivity, poles, response and PSD "
                     f"of snapshot {s['n']}'><figcaption>{html.escape(s['title'])}</figcaption></figure></section>")
    return "".join(parts) + "</body></html>\n"


def add_snapshot(session: ExploreSession, out: Path) -> str:
    """Keep the point as the next snapshot and rewrite ``out/report.html``; returns the report's path."""
    folder = out / "snapshots"
    existing = sorted(folder.glob("snapshot-*.json"), key=lambda p: int(p.stem.split("-")[1])) \
        if folder.is_dir() else []
    n = len(existing) + 1
    a = session.assessment()
    title = f"{session.kind} / {session.family}: {a.family.describe(a.controller_params)}"
    png = f"snapshot-{n}.png"
    write_bytes_atomic(folder / png, snapshot_figure(session.curves(), title))
    record = {"n": n, "title": title, "kind": session.kind, "family": session.family,
              "values": {k: shown(v) if isinstance(v, float) else str(v) for k, v in session.values.items()},
              "metrics": session.metric_rows(), "png": png}
    write_text_atomic(folder / f"snapshot-{n}.json", json.dumps(record, indent=1))
    snapshots = [json.loads(p.read_text(encoding="utf-8")) for p in existing] + [record]
    path = write_text_atomic(out / "report.html", _page(snapshots))
    write_manifest(out / "manifest.json", build_manifest("explore", to_jsonable(
        {"kind": session.kind, "family": session.family, "values": session.values}), None))
    return str(path)
