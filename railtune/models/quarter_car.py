"""Quarter-car model of a railway vehicle's vertical secondary suspension (fo-skyhook-2018 §3.1, Fig. 1).

A body of mass m on the secondary spring k_s. The passive vehicle adds a damper c_s in series with the
damper end stiffness k_d (Fig. 1(a)); active schemes drop the damper and apply an ideal actuator force
f_a between bogie (track) and body (Fig. 1(b), (c); "ideal force actuator", §4).

States are chosen relative to the track so the deterministic gradient input (a ramp in track velocity)
gives a bounded state response:

* ``d`` = z_m − z_r  [m] (minus the suspension deflection),
* ``zm_dot`` = ż_m  [m/s],
* passive only: ``e`` = z_d − z_r [m], the stretch of the end spring (z_d the damper/end-spring node).

Input ``zr_dot`` is the track vertical velocity ż_r [m/s]; actively controlled plants add ``f_a`` [N].
Outputs: ``zm_ddot`` (body acceleration z̈_m [m/s²]), ``deflection`` (z_r − z_m [m]), ``zm_dot``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from railtune.lti import StateSpace
from railtune.lti.plant import foreign_kind
from railtune.models.base import Signal, Vehicle, controller_response
from railtune.params import param

__all__ = ["QuarterCar", "QUARTER_CAR_DEFAULTS"]

_SOURCE = "fo-skyhook-2018 §3.1 (Li & Goodall 1999)"


@dataclass(frozen=True)
class QuarterCar(Vehicle):
    """Quarter-car parameters [SI].

    Parameters
    ----------
    m : float
        Body mass [kg] (paper: 30 t).
    k_s : float
        Secondary suspension stiffness [N/m] (700 kN/m).
    c_s : float
        Passive secondary damper [N s/m] (50 kN s/m), passive vehicle only.
    k_d : float
        Damper end stiffness in series with c_s [N/m] (7 MN/m), passive vehicle only.
    """

    kind: ClassVar[str] = "quarter-car"
    title: ClassVar[str] = "quarter car: body on the secondary suspension (vertical)"
    actuators: ClassVar[tuple[Signal, ...]] = (Signal("f_a", "N", "actuator force between bogie and body"),)
    measurements: ClassVar[tuple[Signal, ...]] = (Signal("zm_ddot", "m/s^2", "body vertical acceleration"),
                                                   Signal("zm_dot", "m/s", "body vertical velocity (absolute)"))
    disturbances: ClassVar[tuple[Signal, ...]] = (Signal("zr_dot", "m/s", "track (bogie) vertical velocity"),)
    performance: ClassVar[tuple[Signal, ...]] = (Signal("zm_ddot", "m/s^2", "body vertical acceleration"),
                                                  Signal("deflection", "m", "suspension deflection z_r - z_m"),
                                                  Signal("zm_dot", "m/s", "body vertical velocity"))
    legacy_sign_convention: ClassVar[str] = "-K"
    sign_at: ClassVar[str] = "output"
    default_measurement: ClassVar[str] = "zm_ddot"

    # validity limits, not design ranges (k_s = 1e300 N/m made the H2 Lyapunov equation singular, m = 5e-324 kg
    # overflowed the model)
    m: float = param(30e3, "kg", "body mass", source=_SOURCE, low=1.0, high=1e6)
    k_s: float = param(700e3, "N/m", "secondary suspension stiffness", source=_SOURCE, low=0.0, low_open=True,
                       high=1e10)
    c_s: float = param(50e3, "N s/m", "passive secondary damper (passive vehicle only)", source=_SOURCE, low=0.0,
                       low_open=True, high=1e9)
    k_d: float = param(7e6, "N/m", "damper end stiffness in series with c_s (passive vehicle only)", source=_SOURCE,
                       low=0.0, low_open=True, high=1e11)

    def replace(self, **changes: float) -> QuarterCar:
        """A copy with some parameters changed (validated; unknown names raise :class:`ParameterError`)."""
        return super().replace(**changes)  # type: ignore[return-value]

    @property
    def natural_frequency(self) -> float:
        """Body bounce frequency sqrt(k_s/m) of the undamped active plant [rad/s]."""
        return float(np.sqrt(self.k_s / self.m))

    def active_plant(self) -> StateSpace:
        """Body on k_s with an ideal actuator: m z̈_m = −k_s (z_m − z_r) + f_a (paper eq. (1), (2)).

        Inputs ``zr_dot`` [m/s], ``f_a`` [N]; outputs ``zm_ddot``, ``deflection``, ``zm_dot``.
        """
        m, k = self.m, self.k_s
        A = np.array([[0.0, 1.0], [-k / m, 0.0]])
        B = np.array([[-1.0, 0.0], [0.0, 1.0 / m]])
        C = np.array([[-k / m, 0.0], [-1.0, 0.0], [0.0, 1.0]])
        D = np.array([[0.0, 1.0 / m], [0.0, 0.0], [0.0, 0.0]])
        return StateSpace(A, B, C, D, ("zr_dot", "f_a"), ("zm_ddot", "deflection", "zm_dot"),
                          ("d", "zm_dot"))

    def passive(self) -> StateSpace:
        """Passive suspension, Fig. 1(a): k_s in parallel with c_s in series with k_d.

        The damper/end-spring node is massless: c_s (ż_m − ż_d) = k_d (z_d − z_r). Input ``zr_dot``.
        """
        m, k, c, kd = self.m, self.k_s, self.c_s, self.k_d
        A = np.array([[0.0, 1.0, 0.0],
                      [-k / m, 0.0, -kd / m],
                      [0.0, 1.0, -kd / c]])
        B = np.array([[-1.0], [0.0], [-1.0]])
        C = np.array([[-k / m, 0.0, -kd / m], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
        D = np.zeros((3, 1))
        return StateSpace(A, B, C, D, ("zr_dot",), ("zm_ddot", "deflection", "zm_dot"), ("d", "zm_dot", "e"))

    def state_space(self) -> StateSpace:
        """The open-loop plant with the ideal actuator (:meth:`active_plant`)."""
        return self.active_plant()

    def close(self, controller, outputs: tuple[str, ...] | None = None) -> StateSpace:
        """The closed loop from ``zr_dot`` with ``f_a = −K(s)·y`` (y: the controller's measured signal, ``zm_ddot``
        or ``zm_dot``); ``None``/``"passive"`` gives the passive vehicle (:meth:`passive`).

        Outputs ``zm_ddot``, ``deflection``, ``zm_dot`` and the actuator force ``f_a``. The vehicle applies the
        minus sign (:meth:`railtune.models.base.Vehicle.close`); a controller without ``sign_convention`` is
        read as before, its ``state_space()`` realising −K.
        """
        return super().close(controller, outputs)

    def controller_response(self, controller):
        """ω ↦ K(jω): the controller's own ``freqresp`` (exact for fractional families; any shape of ω), else
        that of its realisation (:func:`railtune.models.base.controller_response`)."""
        fr = getattr(controller, "freqresp", None)
        if callable(fr) and foreign_kind(controller) is None:
            return fr
        return controller_response(controller, self.legacy_sign_convention)

    def loop_transfer(self, controller):
        """L(jω) = K(jω)·G(jω), G the plant from f_a to the controller's measured signal (eq. (2)).

        Returns a vectorised function of ω [rad/s]; ordinary negative feedback (f_a = −K y), so the
        sensitivity to plant variations is S = 1/(1 + L) (Table 2/3 ‖S‖∞ column).
        """
        sig = self.measured_signal(controller)
        K = self.controller_response(controller)
        m, k = self.m, self.k_s

        def L(w: np.ndarray) -> np.ndarray:
            s = 1j * np.asarray(w, float)
            G = s ** 2 / (m * s ** 2 + k) if sig == "zm_ddot" else s / (m * s ** 2 + k)
            return K(w) * G

        return L

    def sensitivity(self, controller):
        """S(jω) = 1/(1 + K G) = D_G/(D_G + K N_G) with G = N_G/D_G of eq. (2), as a function of ω [rad/s].

        Written over the plant's denominator so it is finite at the undamped body mode, where G has poles
        on the imaginary axis (S → 0 there).
        """
        sig = self.measured_signal(controller)
        K = self.controller_response(controller)
        m, k = self.m, self.k_s

        def S(w: np.ndarray) -> np.ndarray:
            s = 1j * np.asarray(w, float)
            den = m * s ** 2 + k
            num = s ** 2 if sig == "zm_ddot" else s
            return den / (den + K(w) * num)

        return S


#: fo-skyhook-2018 §3.1 (the parameter set of Li & Goodall 1999): SI units.
QUARTER_CAR_DEFAULTS = {p.name: p.default for p in QuarterCar.parameters()}
