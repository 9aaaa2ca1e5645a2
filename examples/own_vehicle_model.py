"""Your own vehicle model: a two-mass vertical vehicle (body on the secondary suspension, bogie on the primary)
declared in this file and run through railtune's public API — assessment, a sweep, a constrained design and a
Monte Carlo robustness study — exactly as the built-in quarter car is.

    python examples/own_vehicle_model.py --out results/examples [--quick]

Writes ``own_vehicle_model_assessment.csv``, ``own_vehicle_model_sweep.csv``, ``own_vehicle_model_optima.csv``
and ``own_vehicle_model_robustness.csv``.

The same file is a plugin: :func:`register` adds the vehicle to railtune's registry, so that an installed
package declaring the entry point ::

    [project.entry-points."railtune.plugins"]
    body_bogie = "own_vehicle_model:register"

makes ``railtune assess body-bogie --controller skyhook --set c_t=150e3`` and study files with
``kind = "body-bogie"`` work (``docs/extending.md``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from railtune.design.multistart import Constraint
from railtune.design.quarter_car import QuarterCarProblem, Variable
from railtune.lti.statespace import StateSpace
from railtune.metrics.quarter_car_evaluator import VerticalEvaluator
from railtune.models.base import Signal, Vehicle
from railtune.params import param
from railtune.robustness.quarter_car import perturbed_vehicles, plant_monte_carlo

__all__ = ["BodyBogie", "register"]

#: Where the default values come from: illustrative values of a passenger coach, per bogie (half the body).
SOURCE = "illustrative: a passenger coach per bogie (half body), typical primary/secondary values"


@dataclass(frozen=True)
class BodyBogie(Vehicle):
    """Body (mass ``m_b``) on the secondary suspension (``k_s``, ``c_s``) on a bogie (mass ``m_g``) on the
    primary suspension (``k_p``, ``c_p``) on the track; the actuator force ``f_a`` acts between bogie and body,
    in parallel with the secondary suspension.

    Equations of motion (z upward, z_r the track, d_p = z_g − z_r, d_s = z_b − z_g)::

        m_b z̈_b = −k_s d_s − c_s (ż_b − ż_g) + f_a
        m_g z̈_g = +k_s d_s + c_s (ż_b − ż_g) − k_p d_p − c_p (ż_g − ż_r) − f_a

    With a very stiff primary and a light bogie the body sees the track directly: the model tends to the
    quarter car of fo-skyhook-2018 eq. (1) (the test of this example checks it).
    """

    kind: ClassVar[str] = "body-bogie"
    title: ClassVar[str] = "body and bogie, primary and secondary suspension (vertical; example plugin)"
    actuators: ClassVar[tuple[Signal, ...]] = (Signal("f_a", "N", "actuator force between bogie and body"),)
    measurements: ClassVar[tuple[Signal, ...]] = (Signal("zm_ddot", "m/s^2", "body vertical acceleration"),
                                                   Signal("zm_dot", "m/s", "body vertical velocity (absolute)"))
    disturbances: ClassVar[tuple[Signal, ...]] = (Signal("zr_dot", "m/s", "track vertical velocity"),)
    performance: ClassVar[tuple[Signal, ...]] = (Signal("zm_ddot", "m/s^2", "body vertical acceleration"),
                                                  Signal("deflection", "m", "secondary deflection z_g - z_b"),
                                                  Signal("zm_dot", "m/s", "body vertical velocity"))
    default_measurement: ClassVar[str] = "zm_ddot"

    m_b: float = param(30e3, "kg", "body mass (per bogie)", source=SOURCE, low=0.0, low_open=True)
    m_g: float = param(3e3, "kg", "bogie mass", source=SOURCE, low=0.0, low_open=True)
    k_s: float = param(700e3, "N/m", "secondary stiffness", source=SOURCE, low=0.0, low_open=True)
    c_s: float = param(30e3, "N s/m", "secondary passive damper (kept in parallel with the actuator)",
                       source=SOURCE, low=0.0)
    k_p: float = param(5e6, "N/m", "primary stiffness", source=SOURCE, low=0.0, low_open=True)
    c_p: float = param(50e3, "N s/m", "primary damper", source=SOURCE, low=0.0)

    def state_space(self) -> StateSpace:
        """Inputs ``f_a`` [N], ``zr_dot`` [m/s]; outputs ``zm_ddot``, ``deflection``, ``zm_dot``; states
        d_p, d_s [m], ż_b, ż_g [m/s]."""
        mb, mg, ks, cs, kp, cp = self.m_b, self.m_g, self.k_s, self.c_s, self.k_p, self.c_p
        body = [0.0, -ks / mb, -cs / mb, cs / mb]                         # z̈_b over (d_p, d_s, ż_b, ż_g)
        A = np.array([[0.0, 0.0, 0.0, 1.0],
                      [0.0, 0.0, 1.0, -1.0],
                      body,
                      [-kp / mg, ks / mg, cs / mg, -(cs + cp) / mg]])
        B = np.array([[0.0, -1.0],
                      [0.0, 0.0],
                      [1.0 / mb, 0.0],
                      [-1.0 / mg, cp / mg]])
        C = np.array([body, [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]])
        D = np.array([[1.0 / mb, 0.0], [0.0, 0.0], [0.0, 0.0]])
        return StateSpace(A, B, C, D, ("f_a", "zr_dot"), ("zm_ddot", "deflection", "zm_dot"),
                          ("d_p", "d_s", "zb_dot", "zg_dot"))


def register() -> None:
    """The plugin's entry point: declare the vehicle (every vertical controller family fits it)."""
    from railtune.models.registry import VEHICLES, register_vehicle

    if BodyBogie.kind not in VEHICLES:
        register_vehicle(BodyBogie)


def main() -> None:
    import pandas as pd
    from _common import parse

    from railtune.controllers.registry import make_controller
    from railtune.interop import results_frame
    from railtune.metrics.scenario import VerticalScenario

    out, quick = parse(__doc__.splitlines()[0])
    vehicle = BodyBogie()
    scenario = VerticalScenario(speed=55.0, A_r=2.5e-7)
    ev = VerticalEvaluator.from_scenario(vehicle, scenario)

    # assessment: passive and two skyhook schemes
    schemes = {"passive": None, "skyhook": make_controller("skyhook", {"c_t": 150e3}),
               "self-zero skyhook": make_controller("self-zero-skyhook", {"c_t": 150e3, "w_fc": 1.0})}
    rows = [{"scheme": k, **ev.assess(c).as_dict()} for k, c in schemes.items()]

    # sweep: the self-zero skyhook over (c_t, w_fc), point by point through the one batched dispatch
    n = 4 if quick else 12
    c_t, w_fc = np.meshgrid(np.linspace(50e3, 300e3, n), np.linspace(0.3, 3.0, n), indexing="ij")
    sweep = ev.assess_points("self-zero-skyhook", {"c_t": c_t.ravel(), "w_fc": w_fc.ravel()}, {"zeta": 0.707})
    sweep_frame = pd.DataFrame({"c_t": c_t.ravel(), "w_fc": w_fc.ravel(), **sweep})

    # design: best ride quality with the secondary deflection within 60 mm
    problem = QuarterCarProblem("self-zero-skyhook", (Variable("c_t", 50e3, 400e3), Variable("w_fc", 0.3, 3.0)),
                                {"zeta": 0.707}, objective="ride_quality_pct_g",
                                constraints=(Constraint("max_deflection_mm", upper=60.0),), vehicle=vehicle,
                                gradient=ev.gradient, irregularity=ev.irregularity)
    result = problem.solve(n_starts=2 if quick else 6, seed=1)
    optima = results_frame(result)
    designed = {}
    if result.best is not None:
        designed["designed"] = problem.controller(result.best.x)
        rows.append({"scheme": "self-zero skyhook (designed)", **problem.assess(result.best.x)})

    # robustness: body mass and secondary stiffness within ±20 %
    vehicles = perturbed_vehicles(vehicle, ("m_b", "k_s"), 9 if quick else 100, 0.2, seed=3)
    robust = plant_monte_carlo({"skyhook": schemes["skyhook"], **designed}, vehicles, ev.gradient, ev.irregularity,
                               columns=("m_b", "k_s"))

    for name, frame in (("assessment", pd.DataFrame(rows)), ("sweep", sweep_frame), ("optima", optima),
                        ("robustness", robust)):
        frame.to_csv(out / f"own_vehicle_model_{name}.csv", index=False, float_format="%.6g", lineterminator="\n")
    print(pd.DataFrame(rows).to_string(index=False))


if __name__ == "__main__":
    main()
