"""The four quarter-car metrics for whole grids of design points at once (batched twin of
:func:`railtune.metrics.quarter_car.assess_quarter_car`).

A *batch family* is a function ``build(m, k_s, c_s, k_d, params) -> ClosedLoopBatch`` that returns, for N
design points (all arguments flattened (N,) arrays), the stacked closed-loop matrices from the track
velocity ż_r to the body acceleration z̈_m and to the deflection z_r − z_m, and the loop response
L(jω) = K(jω)·G(jω) used for ‖S‖∞. New families (e.g. rational approximants of fractional controllers, up
to ~15 states) plug in with :func:`register_batch_family`; :func:`close_active_loop_batch` builds the
closed loop of the active quarter car from any stacked controller realisation, so a family only has to
provide K as a state-space stack and its frequency response.

Metric definitions (identical to the single-point path):

* ride quality [%g] = 100/g · sqrt(S₀/2 · ‖H_{ż_r→z̈_m}‖₂²), S₀ the one-sided track-velocity PSD level;
* max deflection [mm] = 1e3 · max_t |z_r − z_m| for the gradient input (PWL track velocity);
* min damping [%] = 100 · min_i −Re p_i/|p_i| over the closed-loop poles;
* ‖S‖∞ = sup_ω |1/(1 + K G)|, G = s²/(m s² + k_s) (z̈_m measured) or s/(m s² + k_s) (ż_m measured),
  ω → 0 and ω → ∞ included; NaN for the passive vehicle (no loop).

Unstable points have ``stable = False`` and NaN metrics; :func:`batch_to_records` converts NaN to ``None``
for JSON, matching ``QuarterCarMetrics.as_dict()``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from railtune.comfort.ride_quality import G as GRAVITY
from railtune.controllers.registry import FAMILIES
from railtune.errors import ParameterError, ParameterTypeError
from railtune.lti.batched import (
    h2_squared_batch,
    min_damping_batch,
    modal_batch,
    peak_abs_output_batch,
    sensitivity_peak_batch,
)
from railtune.lti.shaping import shape_inputs
from railtune.metrics.quarter_car import METRIC_KEYS
from railtune.models.quarter_car import QUARTER_CAR_DEFAULTS, QuarterCar
from railtune.models.quarter_car_batch import (
    ClosedLoopBatch,
    close_active_loop_batch,
    loop_from_controller,
)
from railtune.track import GradientProfile, VerticalIrregularity

__all__ = ["ClosedLoopBatch", "BatchFamily", "BATCH_FAMILIES", "register_batch_family", "batch_family",
           "close_active_loop_batch", "loop_from_controller", "assess_quarter_car_batch", "batch_to_records"]


FamilyBuilder = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Mapping[str, np.ndarray]],
                         ClosedLoopBatch]


@dataclass(frozen=True)
class BatchFamily:
    """A batch family: its builder and its parameters (name → default, or None if required)."""

    name: str
    build: FamilyBuilder
    parameters: Mapping[str, float | None] = field(default_factory=dict)


BATCH_FAMILIES: dict[str, BatchFamily] = {}


def register_batch_family(name: str, build: FamilyBuilder, parameters: Mapping[str, float | None]) -> None:
    """Add (or replace) a batch family usable by :func:`assess_quarter_car_batch`."""
    BATCH_FAMILIES[name] = BatchFamily(name, build, dict(parameters))


# ------------------------------------------------------------------------------------------ the families
def batch_family(name: str) -> BatchFamily | None:
    """The batch family ``name``: one registered with :func:`register_batch_family`, else the quarter-car
    batched builder of the registry's family ``name`` when it has one and takes no settings (words, bands)."""
    if name in BATCH_FAMILIES:
        return BATCH_FAMILIES[name]
    if name not in FAMILIES:
        return None
    fam = FAMILIES[name]
    if "quarter-car" not in fam.batch or fam.settings:
        return None
    return BatchFamily(fam.name, fam.batch["quarter-car"], fam.parameters)


# the registry's built-in batched families, as the first wave's dict (scripts read and extend it); read
# without loading plugins, as this runs while railtune is being imported
for _name in ("passive", "skyhook", "self-zero-skyhook"):
    _fam = FAMILIES.builtin(_name)
    BATCH_FAMILIES[_name] = BatchFamily(_fam.name, _fam.batch["quarter-car"], _fam.parameters)


# ---------------------------------------------------------------------------------------------- the API
def _vehicle_arrays(vehicle_params) -> dict[str, np.ndarray]:
    if isinstance(vehicle_params, QuarterCar):
        return {k: np.asarray(getattr(vehicle_params, k), float) for k in QUARTER_CAR_DEFAULTS}
    vp = dict(vehicle_params or {})
    unknown = sorted(set(vp) - set(QUARTER_CAR_DEFAULTS))
    if unknown:
        raise ParameterError(unknown[0], vp[unknown[0]], "a vehicle parameter (" + ", ".join(QUARTER_CAR_DEFAULTS)
                             + ")")
    out = {}
    for k, d in QUARTER_CAR_DEFAULTS.items():
        a = np.asarray(vp.get(k, d), float)
        if not np.all(np.isfinite(a) & (a > 0)):
            raise ParameterError(k, vp.get(k), "finite values > 0 (SI units)")
        out[k] = a
    return out


def assess_quarter_car_batch(vehicle_params: Mapping[str, np.ndarray] | QuarterCar | None, family: str,
                             params: Mapping[str, np.ndarray] | None = None,
                             gradient: GradientProfile | None = None,
                             irregularity: VerticalIrregularity | None = None,
                             families: Mapping[str, BatchFamily] | None = None) -> dict[str, np.ndarray]:
    """The four metrics (and ``stable``) for every design point of a broadcast grid.

    Parameters
    ----------
    vehicle_params : mapping or QuarterCar or None
        ``m`` [kg], ``k_s`` [N/m] (and for the passive vehicle ``c_s`` [N s/m], ``k_d`` [N/m]): arrays
        broadcastable with each other and with ``params``; missing names take the paper defaults.
    family : str
        ``"passive"``, ``"skyhook"``, ``"self-zero-skyhook"`` or any registered batch family.
    params : mapping of str to array
        Controller parameters (broadcastable arrays; missing ones take the family defaults).
    gradient, irregularity :
        Track inputs (defaults as in the single-point path).

    Returns
    -------
    dict
        Keys ``METRIC_KEYS``: float arrays of the broadcast shape (NaN: unstable or not applicable) and
        a bool array ``stable``. Diagnostics: ``"_fallback_h2"``, ``"_fallback_peak"`` (bool arrays, points
        that used the exact per-point fallbacks).
    """
    if families is None:
        fam = batch_family(family)
        if fam is None:
            raise ParameterError("controller", family, "one of " + ", ".join(
                dict.fromkeys([*BATCH_FAMILIES, *(n for n in FAMILIES if batch_family(n) is not None)])))
    elif family not in families:
        raise ParameterError("controller", family, "one of " + ", ".join(families))
    else:
        fam = families[family]
    params = dict(params or {})
    unknown = sorted(set(params) - set(fam.parameters))
    if unknown:
        raise ParameterError(unknown[0], params[unknown[0]], f"a parameter of {family} ("
                             + (", ".join(fam.parameters) or "none") + ")")
    values = {}
    for k, d in fam.parameters.items():
        v = params.get(k, d)
        if v is None:
            raise ParameterError(k, None, f"a value: {k} is required for {family}")
        try:
            a = np.asarray(v, float)
        except (TypeError, ValueError):
            raise ParameterTypeError(k, v, "numbers (an array of floats)") from None
        if not np.all(np.isfinite(a) & (a > 0)):
            raise ParameterError(k, v, "finite values > 0")
        values[k] = a
    veh = _vehicle_arrays(vehicle_params)
    try:
        shape = np.broadcast_shapes(*(a.shape for a in veh.values()), *(a.shape for a in values.values()))
    except ValueError:
        shapes = {k: a.shape for k, a in {**veh, **values}.items()}
        raise ParameterError("params", shapes, "arrays that broadcast together") from None
    flat = {k: np.broadcast_to(a, shape).ravel().astype(float) for k, a in {**veh, **values}.items()}
    m, k_s, c_s, k_d = (flat[k] for k in ("m", "k_s", "c_s", "k_d"))
    gradient = gradient or GradientProfile()
    irregularity = irregularity or VerticalIrregularity()
    cl = fam.build(m, k_s, c_s, k_d, {k: flat[k] for k in values})
    return _metrics(cl, shape, gradient, irregularity)


def _metrics(cl: ClosedLoopBatch, shape: tuple[int, ...], gradient: GradientProfile,
             irregularity: VerticalIrregularity) -> dict[str, np.ndarray]:
    N = cl.A.shape[0]
    modal = modal_batch(cl.A)
    stable = modal.stable
    shaping = irregularity.velocity_shaping
    if shaping is None:
        h2 = h2_squared_batch(cl.A, cl.B, cl.C_acc, modal=modal)
    else:      # a coloured track: its shaping filter in series with the loop (exact, railtune.lti.shaping)
        A2, B2, C2 = shape_inputs(cl.A, cl.B[:, :, None], cl.C_acc[:, None, :], shaping)
        h2 = h2_squared_batch(A2, B2[:, :, 0], C2[:, 0, :])
    rq = 100.0 / GRAVITY * np.sqrt(irregularity.velocity_psd_level / 2.0 * h2.h2sq)
    t_knots, u_knots = gradient.velocity_knots()
    pk = peak_abs_output_batch(cl.A, cl.B, cl.C_defl, None, t_knots, u_knots[:, 0], modal=modal)
    defl = 1e3 * pk.peak
    zeta = np.where(stable, 100.0 * min_damping_batch(modal.lam), np.nan)
    ms = np.full(N, np.nan)
    if cl.loop is not None and np.any(stable):
        idx = np.nonzero(stable)[0]
        lam = modal.lam[idx]
        mag = np.abs(lam)
        mag = np.where(mag > 1e-12, mag, np.nan)
        lo, hi = np.nanmin(mag, axis=1), np.nanmax(mag, axis=1)
        lo = np.where(np.isfinite(lo), lo, 1.0)
        hi = np.where(np.isfinite(hi), hi, 1.0)
        extra = [mag, np.abs(lam.imag)]
        if cl.loop_extra_omega is not None:
            extra.append(np.asarray(cl.loop_extra_omega, float).reshape(N, -1)[idx])
        limits = None if cl.loop_limits is None else (np.asarray(cl.loop_limits[0])[idx],
                                                      np.asarray(cl.loop_limits[1])[idx])
        loop = cl.loop

        def L_sub(w: np.ndarray, rows: np.ndarray) -> np.ndarray:
            return loop(w, idx[rows])

        s2 = cl.sensitivity_sq
        s2_sub = None if s2 is None else (lambda w, rows: s2(w, idx[rows]))
        sp = sensitivity_peak_batch(L_sub, lo / 100.0, hi * 100.0, np.concatenate(extra, axis=1), limits,
                                    sensitivity_sq=s2_sub)
        ms[idx] = sp.peak
    nan = ~stable
    out = {
        "ride_quality_pct_g": np.where(nan, np.nan, rq),
        "max_deflection_mm": np.where(nan, np.nan, defl),
        "min_damping_pct": zeta,
        "sensitivity_peak": ms,
        "stable": stable.copy(),
    }
    res = {k: out[k].reshape(shape) for k in METRIC_KEYS}
    res["_fallback_h2"] = h2.fallback.reshape(shape)
    res["_fallback_peak"] = pk.fallback.reshape(shape)
    return res


def batch_to_records(result: Mapping[str, np.ndarray]) -> list[dict[str, float | bool | None]]:
    """Flatten a batch result into one JSON-ready dict per point (``METRIC_KEYS``; NaN → None)."""
    cols = {k: np.asarray(result[k]).ravel() for k in METRIC_KEYS}
    n = cols["stable"].size
    out = []
    for i in range(n):
        rec: dict[str, float | bool | None] = {}
        for k in METRIC_KEYS:
            v = cols[k][i]
            if k == "stable":
                rec[k] = bool(v)
            else:
                fv = float(v)
                rec[k] = fv if math.isfinite(fv) else None
        out.append(rec)
    return out
