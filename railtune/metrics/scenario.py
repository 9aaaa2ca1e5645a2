"""Scenarios: the run a vehicle is assessed on — speed, track inputs and the settings of the metrics.

A scenario is a frozen dataclass of :func:`~railtune.params.param` fields (most reuse the declarations of
the track classes they build, :func:`~railtune.params.param_field`), so its names, units and ranges are
what the CLI's ``--set``, the study files and the docs show:

* :class:`VerticalScenario` — quarter car (and vertical vehicles): a gradient entered at an acceleration
  limit (:class:`~railtune.track.GradientProfile`) and the A_r/n² irregularity
  (:class:`~railtune.track.VerticalIrregularity`), both at ``speed``; ``rq_band`` limits the ride-quality
  integral (default: none, the exact H2 norm);
* :class:`TiltScenario` — the tilt vehicle: the curve of Table 2 (:class:`~railtune.track.CurveProfile`),
  the lateral irregularity (:class:`~railtune.track.LateralIrregularity`) and the metric settings
  (weighting, tilt compensation, P_CT transition, time step).

Names: ``rq_band`` (alias ``band_hz``), ``pct_transition`` (alias ``transition``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from railtune.comfort.weighting import WEIGHTINGS
from railtune.errors import ParameterError, ParameterTypeError, check_positive
from railtune.params import param, param_field, parameters_of, validate_fields
from railtune.track import CurveProfile, GradientProfile, LateralIrregularity, VerticalIrregularity

__all__ = ["VerticalScenario", "TiltScenario", "parse_hz_band", "DT_RANGE_S"]

#: Valid time steps of the tilt curving response [s]: the P_CT jerk needs a fine grid; below 0.1 ms the
#: grid only costs time.
DT_RANGE_S = (1e-4, 0.05)


def parse_hz_band(value: Any, name: str = "rq_band") -> tuple[float, float] | None:
    """``"LO:HI"`` or a pair [Hz] → (LO, HI) with 0 < LO < HI; ``None`` stays ``None``."""
    if value is None:
        return None
    if isinstance(value, str):
        lo, sep, hi = value.partition(":")
        try:
            lo_f, hi_f = float(lo), float(hi)
        except ValueError:
            raise ParameterError(name, value, "LO:HI in Hz with 0 < LO < HI") from None
        if not sep:
            raise ParameterError(name, value, "LO:HI in Hz with 0 < LO < HI")
    else:
        try:
            lo_f, hi_f = (float(x) for x in value)
        except (TypeError, ValueError):
            raise ParameterTypeError(name, value, "LO:HI or a pair (LO, HI) in Hz") from None
    check_positive(f"{name} LO", lo_f, "Hz")
    check_positive(f"{name} HI", hi_f, "Hz")
    if hi_f <= lo_f:
        raise ParameterError(name, f"{lo_f:g}:{hi_f:g}" if not isinstance(value, str) else value,
                             "LO:HI in Hz with 0 < LO < HI")
    return lo_f, hi_f


def _band_param(default: Any, doc: str, source: str) -> Any:
    return param(default, "Hz", doc, source=source, kind="text", aliases=("band_hz",))


@dataclass(frozen=True)
class VerticalScenario:
    """Speed, vertical track inputs and ride-quality band of a vertical vehicle (fo-skyhook-2018 §3.2)."""

    speed: float = param_field(GradientProfile, "speed")
    A_r: float = param_field(VerticalIrregularity, "A_r")
    gradient: float = param_field(GradientProfile, "gradient")
    accel_limit: float = param_field(GradientProfile, "accel_limit")
    rq_band: tuple[float, float] | None = _band_param(None, "ride-quality band LO:HI (default: unbounded, exact H2)",
                                                      "railtune")
    track: str = param_field(VerticalIrregularity, "track")
    track_sidedness: str = param_field(VerticalIrregularity, "track_sidedness")

    def __post_init__(self) -> None:
        band = self.rq_band
        object.__setattr__(self, "rq_band", None)
        validate_fields(self)
        object.__setattr__(self, "rq_band", parse_hz_band(band))     # "LO:HI" or a pair

    @classmethod
    def parameters(cls) -> tuple:
        return parameters_of(cls)

    def gradient_profile(self) -> GradientProfile:
        return GradientProfile(gradient=self.gradient, accel_limit=self.accel_limit, speed=self.speed)

    def irregularity(self) -> VerticalIrregularity:
        return VerticalIrregularity(A_r=self.A_r, speed=self.speed, track=self.track,
                                    track_sidedness=self.track_sidedness)


@dataclass(frozen=True)
class TiltScenario:
    """Curve, lateral irregularity and metric settings of a tilt assessment (tilt-pid-2017 §2.2, §4)."""

    speed: float = param_field(CurveProfile, "speed")
    max_cant_deg: float = param_field(CurveProfile, "max_cant_deg")
    radius_m: float = param_field(CurveProfile, "radius_m")
    transition_m: float = param_field(CurveProfile, "transition_m")
    straight_before_m: float = param_field(CurveProfile, "straight_before_m")
    steady_m: float = param_field(CurveProfile, "steady_m")
    straight_after_m: float = param_field(CurveProfile, "straight_after_m")
    corner_rounding_m: float = param_field(CurveProfile, "corner_rounding_m")
    omega_l: float = param_field(LateralIrregularity, "omega_l")
    track: str = param_field(LateralIrregularity, "track")
    track_sidedness: str = param_field(LateralIrregularity, "track_sidedness")
    rq_band: tuple[float, float] = _band_param("0.1:20", "ride-quality band LO:HI of the lateral irregularity",
                                               "railtune (lateral.py: body modes to bogie roll)")
    weighting: str = param("sperling", "-", "weighting of the passenger acceleration for ride quality",
                           source="comfort-and-track.md (Sperling B_y: the paper's description)", kind="choice",
                           choices=WEIGHTINGS)
    compensation: float = param(0.6, "-", "tilt compensation c of the ideal response (1 - c) a_cd",
                                source="tilt-pid-2017 §3", low=0.0, high=1.0)
    pct_transition: str = param("entry", "-", "transition the P_CT and jerk are read on", source="EN 12299 P_CT",
                                kind="choice", choices=("entry", "exit", "worst"), aliases=("transition",))
    dt: float = param(0.005, "s", "time step of the curving response", source="railtune", low=DT_RANGE_S[0],
                      high=DT_RANGE_S[1])

    def __post_init__(self) -> None:
        band = self.rq_band
        object.__setattr__(self, "rq_band", "0.1:20")
        validate_fields(self)
        object.__setattr__(self, "rq_band", parse_hz_band(band))
        self.curve()                   # the curve's own cross-checks (corner rounding against the segments)

    @classmethod
    def parameters(cls) -> tuple:
        return parameters_of(cls)

    def curve(self, g: float = 9.81) -> CurveProfile:
        return CurveProfile(max_cant_deg=self.max_cant_deg, radius_m=self.radius_m, transition_m=self.transition_m,
                            straight_before_m=self.straight_before_m, steady_m=self.steady_m,
                            straight_after_m=self.straight_after_m, corner_rounding_m=self.corner_rounding_m,
                            speed=self.speed, g=g)

    def irregularity(self) -> LateralIrregularity:
        return LateralIrregularity(omega_l=self.omega_l, speed=self.speed, band_hz=self.rq_band, track=self.track,
                                   track_sidedness=self.track_sidedness)
