"""Interoperability: python-control systems in and out, pandas DataFrames of results.

* :func:`to_control` — a railtune :class:`~railtune.lti.StateSpace`, closed loop or controller (anything
  with ``state_space()``: skyhook family with a rational approximant, PID, FO-PID, Zpk) → a
  ``control.StateSpace`` with the signal names kept.
* :func:`plant_from` — a python-control ``StateSpace``/``TransferFunction``, zero-pole-gain data
  ``(zeros, poles, gain)`` (or a dict with those keys, or a :class:`~railtune.fractional.Zpk`) or
  ``(num, den)`` polynomials → a railtune :class:`~railtune.lti.StateSpace` (ZPK data is realised as a
  cascade of first/second-order sections, never an expanded polynomial).
* :func:`results_frame` — one tidy DataFrame of a :class:`~railtune.design.MultiStartResult` (one row per
  local optimum), a sweep (mapping of equally shaped arrays, e.g. from
  :func:`railtune.metrics.batch_quarter_car.assess_quarter_car_batch` together with its grid), a list of
  metric dicts, or a metrics object with ``as_dict()``.

``control`` and ``pandas`` are imported lazily.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from railtune.errors import ParameterError, ParameterTypeError
from railtune.lti import StateSpace
from railtune.lti.plant import as_siso_plant, as_statespace, foreign_kind

__all__ = ["to_control", "plant_from", "results_frame", "control_loop_metrics"]


def to_control(obj: Any):
    """``obj`` as a python-control ``StateSpace`` (continuous time, names kept).

    Accepts a railtune :class:`StateSpace` (a plant or a closed loop such as ``QuarterCar().close(c)``),
    an object with ``state_space()`` (controllers; fractional ones need a rational ``approx``) or with
    ``to_ss()`` (:class:`~railtune.fractional.Zpk`), or a python-control system (returned as a state space).
    """
    import control

    if isinstance(obj, StateSpace):
        return obj.to_control()
    if isinstance(obj, control.InputOutputSystem):
        return control.ss(obj)
    for attr in ("state_space", "to_ss"):
        method = getattr(obj, attr, None)
        if callable(method):
            ss = method()
            if isinstance(ss, StateSpace):
                return ss.to_control()
    raise ParameterTypeError("obj", obj, "a railtune StateSpace, a controller with state_space(), a Zpk or a "
                             "python-control system")


def plant_from(obj: Any, input: str = "u", output: str = "y") -> StateSpace:
    """A railtune :class:`StateSpace` from a python-control system or ZPK / polynomial data.

    Parameters
    ----------
    obj :
        python-control ``StateSpace`` or ``TransferFunction`` (continuous time; its signal names are
        kept, several inputs/outputs allowed); ``(zeros, poles, gain)`` with roots in rad/s and the leading
        coefficient ``gain``; a dict ``{"zeros": ..., "poles": ..., "gain": ...}``; a
        :class:`~railtune.fractional.Zpk`; or ``{"num": [...], "den": [...]}`` polynomial coefficients
        (highest power first; low orders only).
    input, output : str
        Signal names for ZPK/polynomial data (python-control systems keep their own).

    SISO data is parsed by the one plant normalisation, :func:`railtune.lti.plant.as_siso_plant`.
    """
    if isinstance(obj, StateSpace):
        return obj
    if foreign_kind(obj) is not None:                    # python-control / scipy.signal: any I/O count
        return as_statespace(obj, "plant")
    ss = as_siso_plant(obj).ss
    return ss.rename(inputs={ss.inputs[0]: input}, outputs={ss.outputs[0]: output})


def _multistart_frame(result: Any):
    import pandas as pd

    names = list(result.names) or [f"x{i}" for i in range(len(result.optima[0].x) if result.optima else 0)]
    rows = []
    best = result.best
    for k, o in enumerate(result.optima):
        row: dict[str, Any] = {"start": k}
        row.update({f"start_{n}": float(v) for n, v in zip(names, o.start)})
        row.update({n: float(v) for n, v in zip(names, o.x)})
        row["objective"] = float(o.objective)
        row.update({f"slack_{m}": float(s) for m, s in o.slacks.items()})
        row.update({"feasible": bool(o.feasible), "best": o is best, "success": bool(o.success),
                    "nit": int(o.nit), "nfev": int(o.nfev), "message": str(o.message)})
        rows.append(row)
    return pd.DataFrame(rows)


def results_frame(obj: Any, **columns: Any):
    """A pandas DataFrame of railtune results (module docstring); ``columns`` are added as constant columns.

    * :class:`~railtune.design.MultiStartResult` (or an object with a ``multistart`` attribute, e.g. a
      tilt design result): one row per local optimum — start, solution (named by the design variables),
      objective, constraint slacks, ``feasible``, ``best``, solver status and counts;
    * a mapping of arrays (a sweep: grid axes and metric arrays of one broadcast shape, e.g.
      ``{**grid, **assess_quarter_car_batch(...)}``): one row per point; keys starting with ``_`` are
      diagnostics and are dropped;
    * a sequence of dicts (or of objects with ``as_dict()``): one row each;
    * one object with ``as_dict()`` (e.g. :class:`~railtune.metrics.QuarterCarMetrics`): one row.
    """
    import pandas as pd

    from railtune.design.multistart import MultiStartResult

    ms = getattr(obj, "multistart", None)
    if isinstance(ms, MultiStartResult):
        obj = ms
    if isinstance(obj, MultiStartResult):
        frame = _multistart_frame(obj)
    elif isinstance(obj, Mapping):
        data = {str(k): np.asarray(v) for k, v in obj.items() if not str(k).startswith("_")}
        if not data:
            raise ParameterError("results", dict(obj), "a non-empty mapping of arrays")
        try:
            shape = np.broadcast_shapes(*(a.shape for a in data.values()))
        except ValueError:
            raise ParameterError("results", {k: a.shape for k, a in data.items()},
                                 "arrays of one broadcastable shape") from None
        frame = pd.DataFrame({k: np.broadcast_to(a, shape).ravel() for k, a in data.items()})
    elif hasattr(obj, "as_dict"):
        frame = pd.DataFrame([obj.as_dict()])
    elif isinstance(obj, Sequence) and not isinstance(obj, str):
        rows = [r.as_dict() if hasattr(r, "as_dict") else r for r in obj]
        if not all(isinstance(r, Mapping) for r in rows):
            raise ParameterTypeError("results", obj, "a sequence of dicts or of objects with as_dict()")
        frame = pd.DataFrame([dict(r) for r in rows])
    else:
        raise ParameterTypeError("results", obj, "a MultiStartResult, a mapping of arrays, a sequence of dicts or "
                                 "an object with as_dict()")
    for name, value in columns.items():
        frame[name] = value
    return frame


def control_loop_metrics(controller: Any, plant: Any, weight: Any = None, omega: np.ndarray | None = None
                         ) -> dict[str, float | bool]:
    """Loop metrics of u = −K y around the SISO ``plant`` computed by python-control and SciPy alone: a route
    that shares nothing with railtune's evaluators, for cross-checks (the CF design scorecard uses it).

    ``controller``, ``plant`` and ``weight`` are anything :func:`to_control` accepts (or python-control
    systems). Closed-loop stability from the poles of ``control.feedback(K G, 1)``; gain and phase margins
    from ``control.stability_margins`` (its selection: the gain margin closest to 0 dB, the phase margin
    smallest in magnitude); ‖S‖∞ and ‖W T‖∞ as the maxima of ``control.frequency_response`` over the log grid
    ``omega`` [rad/s] (default 10⁻⁴…10⁵ rad/s, 200 points per decade), the three highest grid maxima refined
    by SciPy's bounded scalar search on the system's own evaluation (``sys(jω)``).
    """
    import control
    from scipy.optimize import minimize_scalar

    K = to_control(controller)
    G = to_control(plant)
    L = control.ss(control.series(G, K))
    Wc = None if weight is None else control.ss(to_control(weight))
    w = np.logspace(-4, 5, 1801) if omega is None else np.asarray(omega, float)
    poles = control.poles(control.feedback(L, 1))
    gm, pm, _, _, _, _ = control.stability_margins(L)
    Lw = np.asarray(control.frequency_response(L, w).complex).ravel()
    Ww = None if Wc is None else np.asarray(control.frequency_response(Wc, w).complex).ravel()

    def peak(mags: np.ndarray, at: Any) -> float:
        best = float(np.max(mags))
        interior = np.nonzero((mags[1:-1] >= mags[:-2]) & (mags[1:-1] >= mags[2:]))[0] + 1
        for k in interior[np.argsort(-mags[interior])][:3]:
            res = minimize_scalar(lambda lw: -at(math.exp(lw)), bounds=(math.log(w[k - 1]), math.log(w[k + 1])),
                                  method="bounded", options={"xatol": 1e-10})
            best = max(best, -float(res.fun))
        return best

    def s_at(x: float) -> float:
        return abs(1.0 / (1.0 + complex(L(1j * x))))

    def wt_at(x: float) -> float:
        v = complex(L(1j * x))
        return abs(complex(Wc(1j * x)) * v / (1.0 + v))

    out: dict[str, float | bool] = {
        "closed_loop_stable": bool(np.all(poles.real < 0.0)),
        "gain_margin": float(gm),
        "gain_margin_db": float(20.0 * np.log10(gm)) if np.isfinite(gm) and gm > 0 else float("inf"),
        "phase_margin_deg": float(pm),
        "sensitivity_peak": peak(np.abs(1.0 / (1.0 + Lw)), s_at),
    }
    if Wc is not None:
        out["robust_stability_peak"] = peak(np.abs(Ww * Lw / (1.0 + Lw)), wt_at)
    return out
