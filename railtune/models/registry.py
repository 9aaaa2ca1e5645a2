"""The vehicle registry: every vehicle model by kind (``quarter-car``, ``tilt``, plugins).

    from railtune.models.registry import VEHICLES, vehicle_class, register_vehicle

    vehicle_class("quarter-car")(m=40e3)        # a validated QuarterCar
    register_vehicle(MyTwoMassVehicle)           # a Vehicle subclass with a unique ``kind``

Other packages register theirs from a ``railtune.plugins`` entry point (:mod:`railtune.registry`).
"""

from __future__ import annotations

from railtune.errors import ParameterError, ParameterTypeError
from railtune.models.base import Vehicle
from railtune.registry import Registry

__all__ = ["VEHICLES", "register_vehicle", "vehicle_class"]


def _builtin_vehicles() -> None:
    from railtune.models.fmu import FmuVehicle
    from railtune.models.quarter_car import QuarterCar
    from railtune.models.side_view import SideView
    from railtune.models.tilt import TiltEndView

    register_vehicle(QuarterCar)
    register_vehicle(TiltEndView)
    register_vehicle(SideView)
    register_vehicle(FmuVehicle)


#: Vehicle classes by kind.
VEHICLES: Registry[type[Vehicle]] = Registry("vehicle", _builtin_vehicles, error_name="model")


def register_vehicle(cls: type[Vehicle], replace: bool = False) -> type[Vehicle]:
    """Add a vehicle class under its ``kind``; its declaration is checked (a Vehicle subclass with a kind, an
    actuator, a measurement and a disturbance, and parameters that build at their defaults)."""
    if not (isinstance(cls, type) and issubclass(cls, Vehicle)):
        raise ParameterTypeError("vehicle", cls, "a subclass of railtune.models.base.Vehicle")
    for group in ("actuators", "measurements", "disturbances"):
        if not getattr(cls, group):
            raise ParameterError(f"{cls.__name__}.{group}", (), "at least one named signal")
    if not cls.kind:
        raise ParameterError(f"{cls.__name__}.kind", cls.kind, "a registry name such as 'two-mass'")
    return VEHICLES.register(cls.kind, cls, replace=replace)


def vehicle_class(kind: str) -> type[Vehicle]:
    """The vehicle class registered under ``kind`` (unknown kinds list the valid ones)."""
    return VEHICLES.get(kind)
