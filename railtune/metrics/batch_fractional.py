"""Batched evaluation of fractional skyhook families through their rational approximants.

Oustaloup approximants of all design points are built at once, as arrays
(:func:`railtune.controllers.fractional_skyhook.approximant_batch`: corner frequencies, shifted factors
and gains vectorised; no per-point Python), realised as one stacked cascade
(:class:`railtune.lti.zpk_batch.SectionedZpkBatch`), closed with :func:`close_active_loop_batch` and
measured by the batched kernels. K(jω) for the sensitivity peak is evaluated from the stacked roots, never
from expanded polynomials. Points whose approximant has another structure — the refined Oustaloup
filter, tiCsky at n = 1 (no fractional part) — are built one by one and batched by order.
Exact (irrational) evaluation is not batched here — use the single-point path.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from railtune.controllers.fractional_skyhook import fractional_quarter_car_batch, vectorised_points
from railtune.controllers.registry import QUARTER_CAR_FAMILIES, make_controller
from railtune.errors import ParameterError
from railtune.metrics.batch_quarter_car import (
    BatchFamily,
    ClosedLoopBatch,
    assess_quarter_car_batch,
)
from railtune.track import GradientProfile, VerticalIrregularity

__all__ = ["fractional_batch_family", "assess_fractional_batch"]

FRACTIONAL_FAMILIES = ("fo-skyhook", "fo-integrator-skyhook", "fo-self-zero-skyhook")


def fractional_batch_family(family: str, approx: Mapping[str, object]) -> BatchFamily:
    """A batch family for ``family`` evaluated through the rational approximant ``approx``.

    ``approx``: ``{"approx": "oustaloup"|"refined-oustaloup", "approx_order": N, "band": "LO:HI"}`` (and, for
    fo-self-zero-skyhook, ``"approx_margin"``: the family's settings).
    """
    if family not in FRACTIONAL_FAMILIES:
        raise ParameterError("family", family, "one of " + ", ".join(FRACTIONAL_FAMILIES))
    if approx.get("approx", "exact") == "exact":
        raise ParameterError("approx", "exact", "a rational approximation for batched evaluation")
    fam = QUARTER_CAR_FAMILIES[family]
    numeric = {k: v for k, v in fam.parameters.items() if k not in fam.settings}
    settings = {k: approx[k] for k in fam.settings if k in approx}

    def build(m, k_s, c_s, k_d, params) -> ClosedLoopBatch:
        return fractional_quarter_car_batch(family, m, k_s, c_s, k_d, params, settings)

    return BatchFamily(family, build, numeric)


def assess_fractional_batch(vehicle_params, family: str, params: Mapping[str, np.ndarray], approx: Mapping[str, object],
                            gradient: GradientProfile | None = None,
                            irregularity: VerticalIrregularity | None = None) -> dict[str, np.ndarray]:
    """:func:`assess_quarter_car_batch` for a fractional family through the approximant ``approx``."""
    fam = fractional_batch_family(family, approx)
    arrays = {k: np.asarray(v, float) for k, v in params.items()}
    veh = {k: np.asarray(v, float) for k, v in (vehicle_params or {}).items()}
    shape = np.broadcast_shapes(*(a.shape for a in arrays.values()), *(a.shape for a in veh.values()))
    flat = {k: np.broadcast_to(a, shape).ravel() for k, a in arrays.items()}
    vflat = {k: np.broadcast_to(a, shape).ravel() for k, a in veh.items()}
    size = int(np.prod(shape)) if shape else 1
    defaults = {k: v for k, v in fam.parameters.items() if v is not None}
    full = {**{k: np.full(size, float(v)) for k, v in defaults.items()}, **flat}
    spec = make_controller(family, {**approx, **{k: float(v[0]) for k, v in full.items()}}).approx if size else None
    # approximants of different order (e.g. n = 1 makes tiCsky's fractional part vanish) are batched apart;
    # the orders of the points built one by one come from their own approximants
    fast = vectorised_points(family, spec, full) if size else np.zeros(0, bool)
    orders = np.full(size, -1)
    for i in np.nonzero(~fast)[0]:
        orders[i] = make_controller(family, {**approx, **{k: float(v[i]) for k, v in full.items()}}).zpk().poles.size
    out: dict[str, np.ndarray] = {}
    for order in np.unique(orders):
        idx = np.nonzero(orders == order)[0]
        part = assess_quarter_car_batch({k: v[idx] for k, v in vflat.items()}, family,
                                        {k: v[idx] for k, v in flat.items()}, gradient, irregularity,
                                        families={family: fam})
        for k, v in part.items():
            if k not in out:
                out[k] = np.zeros(size, dtype=v.dtype)
            out[k][idx] = v
    return {k: v.reshape(shape) for k, v in out.items()}
