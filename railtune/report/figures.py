"""Matplotlib helpers: headless (Agg) rendering, one house style, byte-stable PNG files.

Importing this module selects the non-interactive Agg backend (before pyplot is imported), so figures
can be made on a server or in CI without a display.

PNG output is deterministic: :func:`save_figure` drops the ``Software`` text chunk (which carries the
matplotlib version) and fixes the resolution, so the same figure gives the same bytes on every run
with the same matplotlib/FreeType. Use :func:`new_figure` (a plain :class:`~matplotlib.figure.Figure`
not registered with pyplot, so it cannot leak) inside :func:`style` for the house look.
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from railtune.errors import ParameterError, ParameterTypeError, check_positive  # noqa: E402
from railtune.report.output import write_bytes_atomic  # noqa: E402

__all__ = ["STYLE", "DEFAULT_DPI", "style", "new_figure", "figure_png_bytes", "save_figure", "mark_regions", "REGIONS"]

DEFAULT_DPI = 150

#: The house style: rcParams applied by :func:`style`. Only fonts shipped with matplotlib are used,
#: so rendering does not depend on the fonts installed on the machine.
STYLE: dict[str, Any] = {
    "font.family": "DejaVu Sans",
    "font.size": 9.0,
    "axes.titlesize": 10.0,
    "axes.labelsize": 9.0,
    "axes.grid": True,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.prop_cycle": matplotlib.cycler(
        color=["#0b5394", "#cc4125", "#6aa84f", "#e69138", "#674ea7", "#45818e", "#999999"]
    ),
    "grid.alpha": 0.35,
    "grid.linewidth": 0.6,
    "legend.fontsize": 8.0,
    "legend.frameon": False,
    "lines.linewidth": 1.4,
    "figure.figsize": (6.4, 4.0),
    "figure.dpi": 100.0,
    "savefig.dpi": DEFAULT_DPI,
    "savefig.facecolor": "white",
    "mathtext.fontset": "dejavusans",
    "svg.hashsalt": "railtune",
    "path.simplify": True,
}

_PNG_METADATA: dict[str, str | None] = {"Software": None}


@contextlib.contextmanager
def style(overrides: Mapping[str, Any] | None = None) -> Iterator[None]:
    """Apply :data:`STYLE` (plus ``overrides``) to everything created and saved inside the block."""
    params = dict(STYLE)
    if overrides:
        params.update(overrides)
    with matplotlib.rc_context(params):
        yield


def new_figure(
    nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float] | None = None,
    layout: str | None = "constrained", **subplot_kw: Any
) -> tuple[Figure, Any]:
    """A ``(figure, axes)`` pair like ``plt.subplots`` but not registered with pyplot, with constrained layout
    (``layout=None``: a fixed layout, set it with ``fig.subplots_adjust``; much cheaper to draw).

    Create it inside :func:`style` to get the house look. ``axes`` is a single Axes for 1x1, else an
    array. Extra keyword arguments go to ``Figure.subplots``.
    """
    fig = Figure(figsize=figsize, layout=layout)
    axes = fig.subplots(nrows, ncols, **subplot_kw)
    return fig, axes


def figure_png_bytes(
    fig: Figure, *, dpi: float = DEFAULT_DPI, metadata: Mapping[str, str | None] | None = None
) -> bytes:
    """Render ``fig`` to PNG bytes deterministically (no ``Software`` chunk, fixed dpi)."""
    if not isinstance(fig, Figure):
        raise ParameterTypeError("fig", fig, "a matplotlib Figure")
    dpi = check_positive("dpi", dpi)
    info = dict(_PNG_METADATA)
    if metadata:
        info.update(metadata)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, metadata=info)
    return buffer.getvalue()


def save_figure(
    fig: Figure,
    path: str | os.PathLike[str],
    *,
    dpi: float = DEFAULT_DPI,
    metadata: Mapping[str, str | None] | None = None,
    close: bool = True,
) -> Path:
    """Write ``fig`` as a PNG to ``path`` atomically and deterministically, then close the figure.

    ``metadata`` adds PNG text chunks (e.g. ``{"Title": ...}``); keep it free of times and versions to
    keep the bytes stable. The figure is closed (also on error) unless ``close=False``.
    Returns the path written.
    """
    try:
        if Path(os.fspath(path)).suffix.lower() != ".png":
            raise ParameterError("path", os.fspath(path), "a file name ending in .png")
        return write_bytes_atomic(path, figure_png_bytes(fig, dpi=dpi, metadata=metadata))
    finally:
        if close and isinstance(fig, Figure):
            # figures from new_figure are not pyplot's; one a caller made with pyplot is released from it (pyplot
            # is not imported here: 0.14 s of every command's start-up)
            pyplot = sys.modules.get("matplotlib.pyplot")
            if pyplot is not None:
                pyplot.close(fig)


#: How :func:`mark_regions` draws each kind of region: hatch, edge colour, legend label.
REGIONS: dict[str, tuple[str, str, str]] = {
    "unstable": ("///", "#555555", "unstable (no metrics)"),
    "infeasible": ("\\\\", "#cc4125", "infeasible"),
}


def mark_regions(ax: Any, x: Any, y: Any, masks: Mapping[str, Any], labels: Mapping[str, str] | None = None,
                 loc: str = "best") -> list[Any]:
    """Hatch and label the regions of a contour map instead of leaving them blank (issue 20): ``masks`` maps a
    kind of :data:`REGIONS` (``"unstable"``, ``"infeasible"``) to a boolean grid of the map's shape (rows along
    ``y``, columns along ``x``) or to ``(field, bound)``: where the field exceeds the bound, bounded by its
    interpolated isoline (a deflection limit) rather than by grid cells. ``labels`` overrides a kind's legend
    text (``"max deflection > 60 mm"``). Each non-empty region is hatched, outlined and named in a legend;
    returns the legend handles. On a 3-D axes (a surface map) the regions are hatched on its floor, under the
    surface's holes (call it after the surface is drawn: the floor is the z-axis's lower limit then)."""
    handles = []
    zlim = ax.get_zlim() if getattr(ax, "name", "") == "3d" else None
    floor = {} if zlim is None else {"zdir": "z", "offset": zlim[0]}
    for kind, mask in masks.items():
        hatch, colour, label = REGIONS[kind]
        if isinstance(mask, tuple):
            field, bound = np.ma.masked_invalid(np.asarray(mask[0], float)), float(mask[1])
            if field.count() == 0 or not float(field.max()) > bound:
                continue
            levels = [bound, max(float(field.max()), bound) * (1 + 1e-9) + 1e-300]
            everywhere = float(field.min()) > bound
        else:
            m = np.asarray(mask, bool)
            if not m.any():
                continue
            field, levels, bound, everywhere = m.astype(float), [0.5, 1.5], 0.5, bool(m.all())
        with matplotlib.rc_context({"hatch.color": colour, "hatch.linewidth": 0.6}):
            ax.contourf(x, y, field, levels=levels, colors="none", hatches=[hatch], **floor)
        if not everywhere:
            ax.contour(x, y, field, levels=[bound], colors=[colour], linewidths=0.8, **floor)
        handles.append(Patch(facecolor="none", edgecolor=colour, hatch=hatch,
                             label=(labels or {}).get(kind, label)))
    if zlim is not None:
        ax.set_zlim(zlim)         # the floor stays where the surface put it (the hatching would widen the limits)
    if handles:
        ax.legend(handles=[*ax.get_legend_handles_labels()[0], *handles], loc=loc, fontsize=7,
                  frameon=True, framealpha=0.85)
    return handles
