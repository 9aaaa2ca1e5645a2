"""``railtune sweep quarter-car --controller FAMILY --grid NAME=START:STOP:COUNT ... --out DIR``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from railtune.design.sweep import columns_to_csv, evaluate_grid_columns, parse_grid
from railtune.errors import ParameterError
from railtune.metrics import METRIC_KEYS
from railtune.models.registry import vehicle_class
from railtune.progress import bar
from railtune.spec import assessment, family_for

__all__ = ["sweep_command"]


def sweep_command(model: str, controller: str, grids: list[str], params: dict, out: str,
                  dask: str | None = None, workers: int | None = None) -> list[Path]:
    """Evaluate the grid, write ``out/sweep.csv`` (and a contour/surface figure), return written paths.

    ``model``: a vehicle kind of the vertical evaluation (the quarter car, or a plugin's); the grid varies
    the family's numeric parameters and the vehicle's; everything else comes from ``--set`` through the spec
    layer (:func:`railtune.spec.assessment`), which checks the whole design point before any work."""
    from railtune.parallel import get_executor
    from railtune.report import atomic_output_dir

    if not grids:
        raise ParameterError("--grid", None, "at least one NAME=START:STOP:COUNT")
    axes = [parse_grid(g) for g in grids]
    if "rq_band" in params:
        raise ParameterError("rq_band", params["rq_band"], "no band in sweeps (exact H2 only)")
    fam = family_for(model, controller)
    grid_names = [*(p.name for p in vehicle_class(model).parameters()), *fam.numeric]
    for ax in axes:
        if ax.name not in grid_names:
            raise ParameterError("--grid", ax.name, f"a numeric parameter of {model}/{controller}: "
                                 + ", ".join(grid_names))
    a = assessment(model, controller, {**params, **{ax.name: float(ax.values[0]) for ax in axes}}, source="cli")
    if a.evaluation.name not in ("vertical", "side-view"):
        raise ParameterError("model", model, "a vehicle of the vertical or side-view evaluation for a sweep "
                             "(quarter-car, side-view)")
    a.refuse_implementation("no implementation values in a sweep (it evaluates the continuous design; "
                            "`railtune assess … fs=` for one point, a study's [implementation] for its schemes)")
    other = a.evaluation.name != "vertical"
    swept = {ax.name for ax in axes}
    fixed = {k: v for k, v in a.controller_params.items() if k not in swept}
    scenario = a.scenario
    n_points = int(np.prod([ax.count for ax in axes]))
    with get_executor(dask, workers if workers else (1 if n_points <= 20000 else None)) as ex, \
            bar(n_points, "sweep", "point") as progress:
        columns = evaluate_grid_columns(controller, axes, fixed, a.vehicle, scenario.gradient_profile(),
                                        scenario.irregularity(), map_fn=ex.map,
                                        progress=lambda done, total: progress.update(done - progress.n),
                                        scenario=scenario if other else None)
    final = Path(out)
    written = []
    with atomic_output_dir(final) as tmp:
        cols = [ax.name for ax in axes] + list(a.evaluation.metric_keys if other else METRIC_KEYS)
        (tmp / "sweep.csv").write_text(columns_to_csv({k: columns[k] for k in cols}, "%.10g"))
        if len(axes) in (2, 3):
            _figure(columns, axes, tmp / "sweep.png")
    for name in ("sweep.csv", "sweep.png"):
        if (final / name).exists():
            written.append(final / name)
    return written


def _figure(columns: dict[str, np.ndarray], axes, path: Path) -> None:
    # here, not at the top: matplotlib (~0.17 s) is loaded only when a sweep of 2 or 3 axes draws its map
    # (railtune.report loads its figure helpers on first use; a background import was tried and lost: the
    # grid's kernels hold the GIL between NumPy calls, and the two threads took longer than one after the other)
    from railtune.report.figures import mark_regions, new_figure, save_figure

    a, b = axes[0], axes[1]
    if len(axes) == 2:
        slices = [columns]
        titles = [""]
    else:
        c = axes[2]
        picks = [c.count // 2]      # the middle slice of the third parameter (the CSV has all of them)
        values = c.values
        slices = []
        for i in picks:
            rows = np.isclose(columns[c.name], values[i])
            slices.append({k: v[rows] for k, v in columns.items()})
        titles = [f"{c.name} = {values[i]:.4g}" for i in picks]
    # a fixed layout: constrained layout costs ~0.2 s here, a third of the whole command for 10⁴ points
    fig, axs = new_figure(2, len(slices), figsize=(4.2 * len(slices), 7.0), squeeze=False, layout=None)
    fig.subplots_adjust(left=0.2, right=0.86, bottom=0.08, top=0.95, hspace=0.3)
    for j, (df, title) in enumerate(zip(slices, titles)):
        for i, key in enumerate(("ride_quality_pct_g", "max_deflection_mm")):
            ax = axs[i][j]
            Z = np.asarray(df[key], float).reshape(a.count, b.count)
            # colour levels up to the 95th percentile: near the stability boundary metrics blow up and
            # would otherwise flatten the rest of the map into one colour (white: unstable / not applicable)
            finite = Z[np.isfinite(Z)]
            levels: int | np.ndarray = 14
            if finite.size > 1:
                lo, hi = float(finite.min()), float(np.percentile(finite, 95))
                if hi > lo:
                    levels = np.linspace(lo, hi, 15)
            cs = ax.contourf(b.values, a.values, Z, levels=levels, cmap="viridis", extend="max")
            fig.colorbar(cs, ax=ax, label=key)
            unstable = ~np.asarray(df["stable"], bool).reshape(a.count, b.count)
            mark_regions(ax, b.values, a.values, {"unstable": unstable}, loc="upper right")
            ax.set_xlabel(b.name)
            ax.set_ylabel(a.name)
            ax.set_title(f"{key} {title}".strip(), fontsize=9)
    save_figure(fig, path)
