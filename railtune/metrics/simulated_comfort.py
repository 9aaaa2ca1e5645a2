"""EN 12299 indices of a vehicle model from a seeded time-domain run, through the same streamed pipeline as
measured data (:class:`~railtune.comfort.time_history.ComfortAccumulator`), beside the exact spectral N_MV.

The vertical models give the floor vertical acceleration (channel ``zp``, W_b): the quarter car's body
(position ``body``), the side view's floor at the centre and over each bogie (``centre``, ``front``, ``rear``;
wheelbase delays exact). The tilt end view gives the passenger lateral acceleration (channel ``yp``, W_d;
position ``passenger``) on one Gaussian realisation of the lateral irregularity
(:func:`railtune.metrics.tilt_comfort.lateral_run`). The run's accelerations are sampled at 1/Δt; a rate that is
not a whole number of Hz is resampled (linear interpolation) onto the next lower integer rate.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from railtune.comfort.time_history import ComfortAccumulator, ComfortResult
from railtune.errors import ParameterError, check_int
from railtune.metrics.quarter_car_evaluator import VerticalEvaluator
from railtune.metrics.side_view import SideViewEvaluator
from railtune.metrics.tilt_comfort import lateral_run
from railtune.metrics.tilt_evaluator import TiltEvaluator
from railtune.track import MeasuredTrack

__all__ = ["SimulatedComfort", "simulated_comfort"]

_POSITIONS = {"centre": ("accel_centre", "n_mv"), "front": ("accel_front", "n_mv_front"),
              "rear": ("accel_rear", "n_mv_rear")}


class SimulatedComfort(dict):
    """position → (ComfortResult of the run, spectral N_MV at that position)."""


def _accumulate(signal: np.ndarray, dt: float, channel: str = "zp", **options: Any) -> ComfortResult:
    rate = 1.0 / dt
    fs = int(round(rate))
    if abs(fs * dt - 1.0) > 1e-9:                 # not a whole number of Hz: onto the next lower integer rate
        fs = int(np.floor(rate))
        t = np.arange(signal.size) * dt
        signal = np.interp(np.arange(int(t[-1] * fs) + 1) / fs, t, signal)
    acc = ComfortAccumulator(fs, [channel], **options)
    acc.feed({channel: signal})
    return acc.result()


def simulated_comfort(evaluator: Any, controller: Any, seed: int, duration_s: float, dt_s: float = 2e-3,
                      track: MeasuredTrack | None = None, **options: Any) -> SimulatedComfort:
    """The EN 12299 indices of each floor position of the model from one seeded run (module docstring), or from
    a run over a measured track geometry (``track``; the spectral N_MV is then the model's on its spectrum);
    ``options`` go to :class:`ComfortAccumulator` (``wb``, ``method``, ``percentile_method``)."""
    seed = check_int("seed", seed, 0)
    out = SimulatedComfort()
    if isinstance(evaluator, SideViewEvaluator):
        run = evaluator.simulate(controller, seed, duration_s, dt_s,
                                 outputs=tuple(sig for sig, _ in _POSITIONS.values()), track=track)
        spectral = evaluator.assess(controller, only=frozenset(k for _, k in _POSITIONS.values()))
        for position, (sig, key) in _POSITIONS.items():
            out[position] = (_accumulate(run[sig], run["dt"], **options), spectral.values.get(key))
        return out
    if isinstance(evaluator, VerticalEvaluator):
        run = evaluator.simulate(controller, seed, duration_s, dt_s, outputs=("zm_ddot",), track=track)
        spectral = evaluator.assess(controller, only=frozenset({"n_mv"})).n_mv
        out["body"] = (_accumulate(run["zm_ddot"], run["dt"], **options), spectral)
        return out
    if isinstance(evaluator, TiltEvaluator):
        run = lateral_run(evaluator.vehicle, controller, evaluator.irregularity, seed, duration_s, dt_s, track=track)
        spectral = evaluator.evaluate(controller, ("comfort",))
        out["passenger"] = (_accumulate(run["accel_passenger"], run["dt"], "yp", **options),
                            None if spectral is None else spectral["n_mv"])
        return out
    raise ParameterError("--model", type(evaluator).__name__, "a vehicle with a time-domain comfort run "
                         "(quarter-car, side-view, tilt or a plugin's vertical vehicle)")
