"""Published controllers, as printed: tilt-pid-2017 Table 4 (Hassan, Zolotas & Margetts 2017, ``shared/papers``).

Data, like a vehicle's published parameter set: the ``table4`` controller family and the tilt study read
them from here. Read a row with :func:`table4_pid` (:meth:`railtune.controllers.pid.PID.from_transfer_function`
fits kp, ti, td, N to the printed coefficients).
"""

from __future__ import annotations

from railtune.controllers.pid import PID
from railtune.errors import check_choice

__all__ = ["TABLE4_CONTROLLERS", "TABLE4_ROWS", "table4_pid"]

TABLE4_CONTROLLERS: dict[str, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
    "Z-N PID (Original)": ((8.377, 80.57, 194.7), (0.4129, 412.9, 0.0)),
    "Z-N PID (De-tuned)": ((4.188, 40.38, 194.7), (0.2064, 206.4, 0.0)),
    "CF1": ((4.254, 20.56, 186.3), (0.1093, 109.3, 0.0)),
    "CF2": ((4.253, 20.55, 186.3), (0.1093, 109.3, 0.0)),
    "CF3": ((5.305, 43.43, 243.6), (0.1773, 177.3, 0.0)),
    "CF4": ((2.468, 6.957, 93.67), (0.07328, 73.28, 0.0)),
    "CF5": ((3.828, 18.97, 145.5), (0.1294, 129.4, 0.0)),
    "CF6": ((2.675, 8.778, 92.37), (0.09404, 94.04, 0.0)),
    "CF7": ((2.098, 7.161, 80.63), (0.08781, 87.81, 0.0)),
    "CF8": ((1.328, 2.533, 44.84), (0.05548, 55.48, 0.0)),
}
"""Table 4: K_PID(s) = (num[0] s² + num[1] s + num[2]) / (den[0] s² + den[1] s + den[2])."""

#: The row names of the CLI and study files (``--controller table4 --set row=CF8``) → Table 4's names.
TABLE4_ROWS: dict[str, str] = {
    "zn-original": "Z-N PID (Original)", "zn-detuned": "Z-N PID (De-tuned)",
    **{f"CF{i}": f"CF{i}" for i in range(1, 9)},
}


def table4_pid(row: str) -> PID:
    """The Table 4 controller ``row`` (a key of :data:`TABLE4_ROWS` or a Table 4 name) as a :class:`PID`."""
    name = TABLE4_ROWS.get(row, row)
    check_choice("row", name if name in TABLE4_CONTROLLERS else row, (*TABLE4_ROWS, *TABLE4_CONTROLLERS))
    return PID.from_transfer_function(*TABLE4_CONTROLLERS[name])
