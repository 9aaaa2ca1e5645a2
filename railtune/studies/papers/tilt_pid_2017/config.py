"""The tilt-pid-2017 scenario and run settings (:class:`StudyConfig`), the study's names, Table 4 as PIDs.

The default scenario is Table 5's: the Table 2 curve and irregularity at 58 m/s, the full end-view model
(:class:`railtune.models.tilt.TiltEndView`) with the θ̈0 terms kept and the curve's corners rounded
(:data:`TABLE5_CORNER_ROUNDING_M`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from railtune.controllers.pid import PID
from railtune.errors import ParameterError, check_int
from railtune.models.tilt import TiltEndView
from railtune.studies.papers.tilt_pid_2017.data import TABLE4_CONTROLLERS
from railtune.track.curve import CurveProfile
from railtune.track.lateral import LateralIrregularity

__all__ = ["NAME", "ZN_NAMES", "CF_NAMES", "NONTILTING", "TABLE5_CORNER_ROUNDING_M", "StudyConfig", "table4_pids"]

NAME = "tilt-pid-2017"
ZN_NAMES = ("Z-N PID (Original)", "Z-N PID (De-tuned)")
CF_NAMES = tuple(n for n in TABLE4_CONTROLLERS if n not in ZN_NAMES)
NONTILTING = "non-tilting"


#: Table 5's curving scenario: the θ̈0 (cant acceleration) terms of eqs. (A1)–(A4) kept, fed by transitions
#: whose corners are rounded over this length of track [m] (τ = 0.5 s at 58 m/s). §5 says the results come
#: from the full model "excited by all exogenous inputs" (eq. (4) includes θ̈0); a linear ramp has impulsive
#: θ̈0, so the corners must be finite. The length is not printed: identified on Table 5 (0.5 s: deviations
#: rms 3.6 %, worst 8.8 % over peak accel., jerk, P_CT of the ten rows; 0.3 s and 0.7 s are clearly worse;
#: sharp corners without θ̈0: rms 11 %, worst 24 %) and checked on Table 9, which was not used to choose it
#: (P_CT of the 21 stable cells of P0–P4: error rms 10.9 → 4.0 points, worst 19.2 → 7.6).
TABLE5_CORNER_ROUNDING_M = 29.0


@dataclass(frozen=True)
class StudyConfig:
    """Scenario and run settings (paper defaults: Table 2 curve and irregularity at 58 m/s; the curve with
    rounded corners and the θ̈0 terms kept, :data:`TABLE5_CORNER_ROUNDING_M`).

    ``weighting``: ride-quality weighting of the passenger acceleration (Sperling B_y at the c.o.g., the
    convention the paper describes). ``n_seeds`` single 1200 m realisations with seeds ``seed`` …
    ``seed + n_seeds − 1``, sampled every ``realisation_dt`` [s] (``None``: 1/(10 f_hi), 5 ms at the
    default 20 Hz band edge). ``points_per_decade``: frequency grid of the figures on [1e-2, 1e3] rad/s.
    ``dt``: time step of the curving responses [s].
    """

    vehicle: TiltEndView = field(default_factory=lambda: TiltEndView(include_theta0_ddot=True))
    curve: CurveProfile = field(default_factory=lambda: CurveProfile(corner_rounding_m=TABLE5_CORNER_ROUNDING_M))
    irregularity: LateralIrregularity = field(default_factory=LateralIrregularity)
    weighting: str = "sperling"
    n_seeds: int = 10
    realisation_length_m: float = 1200.0
    realisation_dt: float | None = None
    seed: int = 2017
    points_per_decade: int = 200
    dt: float = 0.005

    def __post_init__(self) -> None:
        check_int("n_seeds", self.n_seeds, 2)
        check_int("seed", self.seed, 0)
        check_int("points_per_decade", self.points_per_decade, 10)
        if not (self.curve.speed == self.vehicle.speed == self.irregularity.speed):
            raise ParameterError("speed", (self.vehicle.speed, self.curve.speed, self.irregularity.speed),
                                 "the same speed for vehicle, curve and irregularity")

    @property
    def seeds(self) -> tuple[int, ...]:
        """The realisation seeds: seed, seed + 1, …, seed + n_seeds − 1."""
        return tuple(range(self.seed, self.seed + self.n_seeds))


def table4_pids() -> dict[str, PID]:
    """Table 4 controllers as :class:`PID` (all fit eq. (10) with N = 1000 rad/s exactly)."""
    return {name: PID.from_transfer_function(num, den) for name, (num, den) in TABLE4_CONTROLLERS.items()}
