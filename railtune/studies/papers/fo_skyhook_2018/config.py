"""The fo-skyhook-2018 scenario and run settings (:class:`StudyConfig`, the paper's defaults).

Every number of the study comes from the general code path: :func:`railtune.metrics.assess_quarter_car`
through :meth:`StudyConfig.assess`, and :class:`railtune.design.quarter_car.QuarterCarProblem`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from railtune.metrics import assess_quarter_car
from railtune.models import QuarterCar
from railtune.track import GradientProfile, VerticalIrregularity

__all__ = ["StudyConfig"]


@dataclass(frozen=True)
class StudyConfig:
    """Scenario and run settings (paper defaults)."""

    vehicle: QuarterCar = field(default_factory=QuarterCar)
    gradient: GradientProfile = field(default_factory=GradientProfile)
    irregularity: VerticalIrregularity = field(default_factory=VerticalIrregularity)
    c_t_manual: float = 190e3
    zeta_butterworth: float = 0.707
    deflection_limit_mm: float = 60.0
    n_starts: int = 10
    seed: int = 2018

    def assess(self, controller) -> dict:
        return assess_quarter_car(self.vehicle, controller, self.gradient, self.irregularity).as_dict()
