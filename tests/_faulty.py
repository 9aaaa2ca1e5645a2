"""Fault injection for the tests of issue 19 (a point raising an unexpected error): a controller family and a
vehicle that behave as the pure skyhook and the quarter car except at one poisoned value, where they raise
``RuntimeError``. A module of its own so Dask workers can import it and unpickle what refers to it;
:func:`register` registers the family ``faulty-skyhook`` (the tests call it here and on every worker).
"""

from __future__ import annotations

from dataclasses import dataclass

from railtune.controllers import skyhook
from railtune.controllers.family import Family
from railtune.controllers.registry import FAMILIES, register_family
from railtune.models import QuarterCar
from railtune.params import parameters_of

POISON_C_T = 123_456.0        # N s/m: the gain at which building the controller fails
POISON_M = 31_415.0           # kg: the body mass at which closing the loop fails


def _build(p: dict, vehicle: object = None) -> skyhook.PureSkyhook:
    if p["c_t"] == POISON_C_T:
        raise RuntimeError(f"injected fault at c_t={p['c_t']}")
    return skyhook.PureSkyhook(**p)


@dataclass(frozen=True)
class FaultyCar(QuarterCar):
    """The quarter car, whose loop cannot be closed at m = POISON_M."""

    def close(self, controller, outputs=None):
        if self.m == POISON_M:
            raise RuntimeError(f"injected fault at m={self.m}")
        return super().close(controller, outputs)


def register() -> None:
    """Register ``faulty-skyhook``: only while its tests run (their fixture takes it out again, and importing
    this module registers nothing), so no other test's listing of the families — the conformance checks of every
    registered family, docs/parameters.md — ever sees it."""
    if "faulty-skyhook" not in FAMILIES:
        register_family(Family("faulty-skyhook", "pure skyhook that fails at c_t = POISON_C_T (tests)",
                               ("quarter-car",), parameters_of(skyhook.PureSkyhook), _build, measured="zm_dot"))

