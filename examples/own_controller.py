"""Your own controller: a band-limited skyhook K(s) = c_t w_h/(s + w_h) on the body velocity, plugged into
the quarter car next to the pure skyhook, and handed to python-control.

A controller is any object with ``state_space()`` realising K(s) itself (input: the measured signal ``zm_dot``
or ``zm_ddot``; output ``f_a``; the vehicle applies the feedback's sign, f_a = -K y), ``sign_convention = "K"``,
``freqresp(w)`` (K(jw), the same positive convention) and ``is_rational = True``.

    python examples/own_controller.py --out results/examples [--quick]

Writes ``own_controller.csv``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from _common import parse

from railtune.controllers import PureSkyhook
from railtune.interop import to_control
from railtune.lti import StateSpace
from railtune.metrics import assess_quarter_car
from railtune.models import QuarterCar


@dataclass(frozen=True)
class BandLimitedSkyhook:
    """f_a = −c_t w_h/(s + w_h) ż_m: a skyhook damper c_t [N s/m] rolled off above w_h [rad/s]."""

    c_t: float
    w_h: float
    is_rational = True
    measured = "zm_dot"
    sign_convention = "K"      # state_space() realises K; the vehicle applies f_a = −K ż_m

    def state_space(self) -> StateSpace:
        # K(s) = c_t w_h/(s + w_h):  x' = −w_h x + w_h ż_m,  output c_t x
        return StateSpace([[-self.w_h]], [[self.w_h]], [[self.c_t]], [[0.0]], ("zm_dot",), ("f_a",), ("K.x",))

    def freqresp(self, omega: np.ndarray) -> np.ndarray:
        s = 1j * np.asarray(omega, float)
        return self.c_t * self.w_h / (s + self.w_h)


def main() -> None:
    out, quick = parse(__doc__.splitlines()[0])
    vehicle = QuarterCar()
    cutoffs = [2.0, 20.0] if quick else [1.0, 2.0, 5.0, 10.0, 20.0, 50.0]
    rows = [{"controller": "pure skyhook", "w_h": np.inf, **assess_quarter_car(vehicle, PureSkyhook(190e3)).as_dict()}]
    for w_h in cutoffs:
        rows.append({"controller": "band-limited skyhook", "w_h": w_h,
                     **assess_quarter_car(vehicle, BandLimitedSkyhook(190e3, w_h)).as_dict()})
    frame = pd.DataFrame(rows)
    frame.to_csv(out / "own_controller.csv", index=False, float_format="%.6g", lineterminator="\n")
    loop = to_control(vehicle.close(BandLimitedSkyhook(190e3, 10.0)))    # a python-control StateSpace
    print(frame.to_string(index=False))
    print("closed loop in python-control:", loop.ninputs, "input,", loop.noutputs, "outputs,", loop.nstates, "states")


if __name__ == "__main__":
    main()
