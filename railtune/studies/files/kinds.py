"""Study kinds: which schema checks a study file and which runner runs it, by the vehicle's evaluation.

``[study] kind`` names a registered vehicle kind (``"quarter-car"``, ``"tilt"``, a plugin's) or ``"paper"``.
A vehicle kind is studied with the schema registered for the kind itself or, failing that, for its evaluation
(every vertical vehicle gets the vertical schema: its [vehicle] keys are its own parameters). A plugin with a
vehicle the built-in schemas do not fit registers its own with :func:`register_study_kind`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from railtune.registry import Registry

__all__ = ["StudyKind", "STUDY_KINDS", "register_study_kind", "study_kind_for", "vehicle_kinds"]


@dataclass(frozen=True)
class StudyKind:
    """A schema (``normalise(data, checker, kind) -> config``) and a runner (``run(study, tmp, quick) ->
    report sections``) for the vehicles of one kind or one evaluation."""

    name: str
    normalise: Callable[..., dict[str, Any]]
    run: Callable[[Any, Path, bool], list]
    description: str = ""
    #: ``controllers(study) -> {name: (controller, vehicle)}``: the study's own controllers, built as its run
    #: builds them (``railtune export c --study``); ``None`` when the kind offers none
    controllers: Callable[[Any], dict[str, tuple[Any, Any]]] | None = None


def _builtins() -> None:
    from railtune.studies.files import tilt, tilt_run, vertical, vertical_run

    register_study_kind(StudyKind("vertical", vertical.normalise, vertical_run.run_vertical,
                                  "any vertical vehicle: assessment, design, sweep, robustness",
                                  vertical_run.study_controllers))
    register_study_kind(StudyKind("side-view", vertical.normalise, vertical_run.run_vertical,
                                  "the side view: the vertical schema with the side-view evaluation's scenario and "
                                  "metrics (per bogie)", vertical_run.study_controllers))
    register_study_kind(StudyKind("tilt", tilt.normalise, tilt_run.run_tilt,
                                  "the tilting end view: controllers, design, Table 7 robustness",
                                  tilt_run.study_controllers))


#: Study schemas and runners by vehicle kind or evaluation.
STUDY_KINDS: Registry[StudyKind] = Registry("study kind", _builtins, error_name="study.kind")


def register_study_kind(kind: StudyKind, replace: bool = False) -> StudyKind:
    """Register ``kind`` under its name (a vehicle kind or an evaluation name)."""
    return STUDY_KINDS.register(kind.name, kind, replace=replace)


def vehicle_kinds() -> tuple[str, ...]:
    """The vehicle kinds a study file can name (those with a schema)."""
    from railtune.models.registry import VEHICLES

    return tuple(k for k in VEHICLES.names() if study_kind_for(k) is not None)


def study_kind_for(vehicle_kind: str) -> StudyKind | None:
    """The schema of vehicles of ``vehicle_kind``: registered for the kind, else for its evaluation."""
    from railtune.models.registry import VEHICLES

    if vehicle_kind in STUDY_KINDS:
        return STUDY_KINDS[vehicle_kind]
    if vehicle_kind not in VEHICLES:
        return None
    evaluation = getattr(VEHICLES[vehicle_kind], "evaluation", None)
    return STUDY_KINDS[evaluation] if evaluation in STUDY_KINDS else None
