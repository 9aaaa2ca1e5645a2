"""A vertical vehicle from the user's own FMU: ``railtune assess fmu --set fmu=car.fmu f_a=F ...`` (issue 17, item 6).

The industry exchanges vehicle models as FMUs (SIMPACK, Simulink, Dymola export them). :class:`FmuVehicle` takes
an FMI 2.0 model-exchange FMU, linearises it at its initial state
(:func:`railtune.models.fmu_linearise.linearise_fmu`: the FMU's directional derivatives when it provides them,
else central differences) and is then assessed, designed, swept and studied like a built-in vertical vehicle
(the vertical evaluation: ride quality on the A_r/n² track, deflection on a gradient, damping, ‖S‖∞).

The user names the FMU variables that play the vertical evaluation's signals (each parameter's default is the
railtune name itself, so an FMU that uses those names needs no mapping):

* ``f_a`` — the input that is the actuator force [N] (the controller drives it, u = −K y);
* ``zr_dot`` — the input that is the track vertical velocity [m/s] (the irregularity and the gradient enter
  here);
* ``zm_ddot`` — the body vertical acceleration [m/s²] (ride quality; the acceleration measurement);
* ``deflection`` — the suspension deflection [m] (the gradient's peak);
* ``zm_dot`` — the body vertical velocity [m/s], the measurement of velocity-feedback families ("" when the FMU
  has none: those families are then refused by name).

``start`` sets the FMU's parameters before it is initialised (``"m=40e3; k_s=7e5"``), so a sweep or a study
can vary them. Every other FMU input is held at its start value. Sign conventions are the FMU's: railtune's
metrics use |deflection| and the acceleration's spectrum, and K sees the measurement as the FMU defines it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from railtune.errors import ParameterError
from railtune.lti.statespace import StateSpace
from railtune.models.base import Signal, Vehicle
from railtune.models.fmu_linearise import DEFAULT_STEP, METHODS, FmuLinearisation, linearise_fmu, parse_start_values
from railtune.params import REQUIRED, param

__all__ = ["FmuVehicle"]

_SOURCE = "the user's FMU (FMI 2.0 model exchange)"


def _signal(default: str, what: str) -> str:
    return param(default, "-", f"the FMU variable that is {what}", source=_SOURCE, kind="text")


@dataclass(frozen=True)
class FmuVehicle(Vehicle):
    """A vertical vehicle from a model-exchange FMU (module docstring)."""

    kind: ClassVar[str] = "fmu"
    title: ClassVar[str] = "a vertical vehicle from a model-exchange FMU, linearised at its initial state"
    actuators: ClassVar[tuple[Signal, ...]] = (Signal("f_a", "N", "actuator force (the FMU input named by f_a)"),)
    measurements: ClassVar[tuple[Signal, ...]] = (Signal("zm_ddot", "m/s^2", "body vertical acceleration"),
                                                   Signal("zm_dot", "m/s", "body vertical velocity"))
    disturbances: ClassVar[tuple[Signal, ...]] = (Signal("zr_dot", "m/s", "track vertical velocity"),)
    performance: ClassVar[tuple[Signal, ...]] = (Signal("zm_ddot", "m/s^2", "body vertical acceleration"),
                                                  Signal("deflection", "m", "suspension deflection"))
    default_measurement: ClassVar[str] = "zm_ddot"
    file_parameters: ClassVar[tuple[str, ...]] = ("fmu",)

    fmu: str = param(REQUIRED, "-", "path of the FMI 2.0 model-exchange FMU", source=_SOURCE, kind="text")
    f_a: str = _signal("f_a", "the actuator force input [N]")
    zr_dot: str = _signal("zr_dot", "the track vertical velocity input [m/s]")
    zm_ddot: str = _signal("zm_ddot", "the body vertical acceleration [m/s^2]")
    deflection: str = _signal("deflection", "the suspension deflection [m]")
    zm_dot: str = _signal("zm_dot", "the body vertical velocity [m/s] ('' when the FMU has none)")
    start: str = param("", "-", "start values of the FMU's parameters, 'NAME=VALUE; ...'", source=_SOURCE,
                       kind="text")
    linearisation: str = param("auto", "-", "how the Jacobian is found: the FMU's directional derivatives, central "
                               "differences, or auto (directional when provided)", source="railtune",
                               kind="choice", choices=METHODS)
    fd_step: float = param(DEFAULT_STEP, "-", "relative step of the central differences (cube root of eps)",
                           source="Nocedal & Wright 2006 §8.1", low=0.0, high=0.1, low_open=True)

    def __post_init__(self) -> None:
        super().__post_init__()
        self.linearised()                   # load and check the FMU now, so bad names fail where they are given

    def linearised(self) -> FmuLinearisation:
        """The FMU's linear model (cached per file and settings)."""
        outputs = {"zm_ddot": self.zm_ddot, "deflection": self.deflection}
        if self.zm_dot:
            outputs["zm_dot"] = self.zm_dot
        return linearise_fmu(self.fmu, {"zr_dot": self.zr_dot, "f_a": self.f_a}, outputs,
                             parse_start_values(self.start), self.linearisation, self.fd_step)

    def measured_signal(self, controller) -> str:
        sig = super().measured_signal(controller)
        if sig == "zm_dot" and not self.zm_dot:
            raise ParameterError("zm_dot", self.zm_dot, "the FMU variable of the body velocity (this controller "
                                 "measures it)")
        return sig

    def state_space(self) -> StateSpace:
        """The linearised FMU: inputs ``zr_dot``, ``f_a``; outputs ``zm_ddot``, ``deflection`` (and ``zm_dot``);
        states named after the FMU's."""
        lin = self.linearised()
        return StateSpace(lin.A, lin.B, lin.C, lin.D, lin.inputs, lin.outputs, lin.states)
