"""Figures: Agg backend, deterministic PNG bytes, figures closed after saving."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest

from railtune.errors import ParameterError
from railtune.report import new_figure, save_figure, style


def _plot() -> matplotlib.figure.Figure:
    with style():
        fig, ax = new_figure()
        t = np.linspace(0.0, 2.0, 200)
        ax.plot(t, np.sin(2 * np.pi * t), label="passive")
        ax.plot(t, 0.5 * np.sin(2 * np.pi * t), label="skyhook")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("acceleration [m/s$^2$]")
        ax.legend()
    return fig


def test_agg_backend() -> None:
    assert matplotlib.get_backend().lower() == "agg"


def test_png_byte_identical(tmp_path: Path) -> None:
    a = save_figure(_plot(), tmp_path / "a.png").read_bytes()
    b = save_figure(_plot(), tmp_path / "b.png").read_bytes()
    assert a.startswith(b"\x89PNG\r\n\x1a\n")
    assert a == b
    assert b"Software" not in a and b"matplotlib" not in a.lower()


def test_pyplot_figure_is_closed(tmp_path: Path) -> None:
    with style():
        fig = plt.figure()
        fig.gca().plot([0, 1], [0, 1])
    assert plt.fignum_exists(fig.number)
    save_figure(fig, tmp_path / "p.png")
    assert not plt.fignum_exists(fig.number)


def test_rejects_wrong_suffix(tmp_path: Path) -> None:
    with pytest.raises(ParameterError):
        save_figure(_plot(), tmp_path / "a.jpg")
    assert list(tmp_path.iterdir()) == []


def test_style_is_scoped() -> None:
    before = matplotlib.rcParams["axes.spines.top"]
    with style({"lines.linewidth": 3.0}):
        assert matplotlib.rcParams["lines.linewidth"] == 3.0
        assert matplotlib.rcParams["axes.spines.top"] is False
    assert matplotlib.rcParams["axes.spines.top"] == before


def test_unstable_and_infeasible_regions_are_hatched_and_labelled():
    """Issue 20: a contour map marks its unstable and infeasible regions explicitly (hatched, outlined, named in
    the legend) instead of leaving them blank; an empty region adds nothing."""
    import numpy as np

    from railtune.report.figures import REGIONS, mark_regions, new_figure

    x, y = np.linspace(0, 1, 30), np.linspace(0, 2, 20)
    X, Y = np.meshgrid(x, y)
    fig, ax = new_figure()
    ax.contourf(x, y, np.where(X + Y < 1.5, X * Y, np.nan))
    handles = mark_regions(ax, x, y, {"unstable": X + Y >= 1.5, "infeasible": X > 0.8 * (X + Y < 1.5)},
                           {"infeasible": "max deflection > 60 mm"})
    assert [h.get_label() for h in handles] == ["unstable (no metrics)", "max deflection > 60 mm"]
    assert [h.get_hatch() for h in handles] == [REGIONS["unstable"][0], REGIONS["infeasible"][0]]
    legend = ax.get_legend()
    assert legend is not None and [t.get_text() for t in legend.get_texts()] == [h.get_label() for h in handles]
    hatched = [c for c in ax.collections if any(getattr(c, "hatches", None) or [])]
    assert len(hatched) == 2
    fig2, ax2 = new_figure()
    assert mark_regions(ax2, x, y, {"unstable": np.zeros_like(X, bool)}) == [] and ax2.get_legend() is None


def test_a_surface_map_hatches_its_unstable_region_on_the_floor():
    """Issue 20 for surface maps (Fig. 11): the unstable region is hatched on the 3-D axes' floor, outlined and
    named, and the surface's own z-limits are kept (the hatching must not push the floor down)."""
    import numpy as np

    from railtune.report.figures import REGIONS, mark_regions, new_figure

    x, y = np.linspace(0, 1, 12), np.linspace(1, 2, 10)
    X, Y = np.meshgrid(x, y)
    unstable = X + Y > 2.4
    fig, ax = new_figure(subplot_kw={"projection": "3d"})
    ax.plot_surface(X, Y, np.ma.masked_where(unstable, 5.0 + X * Y), linewidth=0)
    zlim = ax.get_zlim()
    handles = mark_regions(ax, x, y, {"unstable": unstable})
    assert [h.get_label() for h in handles] == ["unstable (no metrics)"]
    assert ax.get_zlim() == zlim
    hatched = [c for c in ax.collections if any(getattr(c, "hatches", None) or [])]
    assert len(hatched) == 1 and hatched[0].hatches == [REGIONS["unstable"][0]]
    # on the floor: every 3-D vertex of the hatched region at the lower z-limit (matplotlib is pinned in the lock;
    # its 3-D contour set keeps them in _3dverts_codes)
    z = np.concatenate([np.asarray(verts)[:, 2] for verts, _ in hatched[0]._3dverts_codes])
    assert z.size and np.all(z == zlim[0])


def test_the_ternary_map_marks_its_unstable_points(tmp_path, monkeypatch):
    """Fig. 13's ternary diagrams mark unstable grid points (grey ×, in the legend) instead of leaving them out."""
    import numpy as np
    import pandas as pd

    from railtune.design.sweep import GridAxis
    from railtune.studies.papers.fo_skyhook_2018 import grid_figures
    from railtune.studies.papers.fo_skyhook_2018.grids import SchemeGrid

    axes = (GridAxis("w_fc", 1.0, 2.0, 3), GridAxis("zeta", 0.5, 0.9, 2), GridAxis("n", 0.6, 1.0, 3))
    W, Z, N = np.meshgrid(*(a.values for a in axes), indexing="ij")
    stable = (W + N).ravel() < 2.9
    frame = pd.DataFrame({"w_fc": W.ravel(), "zeta": Z.ravel(), "n": N.ravel(), "stable": stable,
                          "ride_quality_pct_g": np.where(stable, 2.0 + W.ravel(), np.nan),
                          "max_deflection_mm": np.where(stable, 50.0 + N.ravel(), np.nan)})
    drawn = []
    real = grid_figures.save_figure

    def keep(fig, path, **kw):
        drawn.append(fig)
        return real(fig, path, close=False, **kw)

    monkeypatch.setattr(grid_figures, "save_figure", keep)
    grid_figures.figure13(SchemeGrid("tifCsky", "fo-self-zero-skyhook", frame, axes), tmp_path / "a.png",
                          tmp_path / "b.png")
    assert len(drawn) == 2 and 0 < (~stable).sum() < stable.size
    for fig in drawn:
        legend = fig.axes[0].get_legend()
        assert legend is not None and [t.get_text() for t in legend.get_texts()] == ["unstable (no metrics)"]
