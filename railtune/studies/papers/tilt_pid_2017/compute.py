"""tilt-pid-2017 (Hassan, Zolotas & Margetts, SSCE 2017): the ARB tilt study's numbers, computed.

Every number comes from the general code path at the paper's printed data: the ten Table 4 controllers
(read with :meth:`PID.from_transfer_function`), the design plant eq. (6)
(:func:`railtune.models.tilt.tilt_design_plant_zpk`), the full end-view model (:class:`TiltEndView`),
the Table 2 curve and irregularity, and :func:`railtune.metrics.tilt.assess_tilt` /
:func:`railtune.metrics.tilt.ride_quality_realisations`. :func:`compute` returns the :class:`StudyResults`
that the scorecards (:mod:`.tables`) and the figures (:mod:`.figures`) take. Also here: eq. (6) rebuilt
from its printed numbers and the spread of the Ziegler–Nichols data over their rounding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railtune.controllers.pid import PID, ziegler_nichols
from railtune.controllers.ultimate import UltimateGain, ultimate_gain
from railtune.errors import ParameterError
from railtune.lti.zpk import zpk_freqresp
from railtune.metrics.tilt import (
    CurveResponse,
    RealisationRideQuality,
    TiltMetrics,
    assess_tilt,
    curve_response,
    ride_quality_realisations,
    spectral_ride_quality,
    tilt_closed_loop,
)
from railtune.models.tilt import W_DELTA_EQ15, tilt_design_plant_zpk
from railtune.report.scorecard import printed_tolerance
from railtune.studies.papers.tilt_pid_2017.config import NONTILTING, StudyConfig, table4_pids
from railtune.studies.papers.tilt_pid_2017.data import EQ6_PRINTED

__all__ = ["EQ6_HALF_UNIT_OVERRIDES", "eq6_zpk_from_printed", "ultimate_rounding_spread", "FrequencyData",
           "StudyResults", "compute"]

#: Printed-digit overrides for the tolerance: eq. (6)'s "22" is the actuator's 2ζω_a = 2·0.5·2π·3.5 =
#: 21.99 s⁻¹ (eq. (1), (A6)), known to ±0.05, not ±0.5 as an integer would be read.
EQ6_HALF_UNIT_OVERRIDES = {("quad_poles", 2, 0): 0.05}


def _eq6_numbers() -> list[tuple[tuple, str]]:
    out: list[tuple[tuple, str]] = [(("gain",), EQ6_PRINTED["gain"])]
    for group in ("real_zeros", "real_poles"):
        out += [((group, i), s) for i, s in enumerate(EQ6_PRINTED[group])]
    for group in ("quad_zeros", "quad_poles"):
        out += [((group, i, j), s) for i, pair in enumerate(EQ6_PRINTED[group]) for j, s in enumerate(pair)]
    return out


def eq6_zpk_from_printed(values: dict[tuple, float] | None = None) -> tuple[np.ndarray, np.ndarray, float]:
    """(zeros, poles, gain) of eq. (6) from :data:`EQ6_PRINTED`, with some numbers replaced by ``values``."""
    v = {key: float(s) for key, s in _eq6_numbers()}
    v.update(values or {})

    def quad(group: str) -> list[complex]:
        roots: list[complex] = []
        for i in range(len(EQ6_PRINTED[group])):
            roots += list(np.roots([1.0, v[(group, i, 0)], v[(group, i, 1)]]).astype(complex))
        return roots

    zeros = [complex(v[("real_zeros", i)]) for i in range(4)] + quad("quad_zeros")
    poles = [complex(v[("real_poles", 0)])] + quad("quad_poles")
    return np.asarray(zeros, complex), np.asarray(poles, complex), v[("gain",)]


def ultimate_rounding_spread() -> dict[str, float]:
    """First-order worst case of k_u and T_u over the rounding of eq. (6)'s printed numbers.

    Σ_i max_± |f(c_i ± h_i) − f(c)| with h_i half a unit of c_i's last printed digit
    (:data:`EQ6_HALF_UNIT_OVERRIDES` for the actuator's "22"). Returns ``{"k_u": …, "T_u": …}``.
    """
    base = ultimate_gain(eq6_zpk_from_printed())
    spread = {"k_u": 0.0, "T_u": 0.0}
    for key, text in _eq6_numbers():
        h = EQ6_HALF_UNIT_OVERRIDES.get(key, printed_tolerance(text))
        dk = dT = 0.0
        for sign in (1.0, -1.0):
            u = ultimate_gain(eq6_zpk_from_printed({key: float(text) + sign * h}))
            dk, dT = max(dk, abs(u.k_u - base.k_u)), max(dT, abs(u.T_u - base.T_u))
        spread["k_u"] += dk
        spread["T_u"] += dT
    return spread


# ---------------------------------------------------------------------- computed data


@dataclass(frozen=True)
class FrequencyData:
    """Frequency responses on ``omega`` [rad/s]: plant eq. (6), each controller K and loop L = K G, W_δ."""

    omega: np.ndarray
    plant: np.ndarray
    controllers: dict[str, np.ndarray]
    w_delta: np.ndarray

    def loop(self, name: str) -> np.ndarray:
        """L(jω) = K(jω) G(jω)."""
        return self.controllers[name] * self.plant

    def sensitivity(self, name: str) -> np.ndarray:
        """S(jω) = 1/(1 + L)."""
        return 1.0 / (1.0 + self.loop(name))

    def complementary(self, name: str) -> np.ndarray:
        """T(jω) = L/(1 + L)."""
        L = self.loop(name)
        return L / (1.0 + L)


@dataclass(frozen=True)
class StudyResults:
    """Everything the tables, the report and the figures need (computed by :func:`compute`)."""

    config: StudyConfig
    pids: dict[str, PID]
    metrics: dict[str, TiltMetrics]
    realisations: dict[str, RealisationRideQuality]
    nontilting_exact_pct_g: float
    nontilting_unweighted_pct_g: float
    ultimate: UltimateGain
    ultimate_spread: dict[str, float]
    zn_computed: dict[str, PID]
    plant_zpk: tuple[np.ndarray, np.ndarray, float]
    freq: FrequencyData
    curves: dict[str, CurveResponse]

    @property
    def nontilting_single_run_pct_g(self) -> np.ndarray:
        """Non-tilting RQ of each single run [%g] (the same realisations for every controller)."""
        return next(iter(self.realisations.values())).nontilting_pct_g


def _check_realisations(realisations: dict[str, RealisationRideQuality]) -> None:
    runs = [r.nontilting_pct_g for r in realisations.values()]
    if not all(np.array_equal(runs[0], r) for r in runs[1:]):      # pragma: no cover - same seeds everywhere
        raise ParameterError("realisations", "differing non-tilting runs", "the same seeds for every controller")


def compute(cfg: StudyConfig | None = None) -> StudyResults:
    """Run every computation of the study (Tables 5–6, §4.1, data of Figs 4–7, 12, 13)."""
    cfg = StudyConfig() if cfg is None else cfg
    pids = table4_pids()
    vehicle, curve, irr = cfg.vehicle, cfg.curve, cfg.irregularity
    metrics = {n: assess_tilt(p, vehicle, curve, irr, cfg.weighting, dt=cfg.dt) for n, p in pids.items()}
    for n, m in metrics.items():
        if not m.stable:                                          # pragma: no cover - all ten are stable
            raise ParameterError("controller", n, "a Table 4 controller giving a stable closed loop")
    seeds = cfg.seeds
    realisations = {n: ride_quality_realisations(p, vehicle, irr, cfg.weighting, seeds=seeds,
                                                 length_m=cfg.realisation_length_m, dt=cfg.realisation_dt)
                    for n, p in pids.items()}
    _check_realisations(realisations)
    passive = tilt_closed_loop(None, vehicle).select(inputs="y0", outputs="accel_passenger")
    rq0 = next(iter(metrics.values())).details["ride_quality_nontilting_pct_g"]
    rq0_none = spectral_ride_quality(passive, irr, "none")[0]
    plant = tilt_design_plant_zpk()
    ult = ultimate_gain(plant)
    zn = {"Z-N PID (Original)": ziegler_nichols(*ult, "original"),
          "Z-N PID (De-tuned)": ziegler_nichols(*ult, "detuned")}
    omega = np.logspace(-2.0, 3.0, 5 * cfg.points_per_decade + 1)
    num, den = (np.asarray(c, float) for c in W_DELTA_EQ15)
    s = 1j * omega
    freq = FrequencyData(omega, zpk_freqresp(*plant, s), {n: p.freqresp(omega) for n, p in pids.items()},
                         np.polyval(num, s) / np.polyval(den, s))
    curves = {n: curve_response(tilt_closed_loop(p, vehicle), curve, dt=cfg.dt, g=vehicle.g) for n, p in pids.items()}
    curves[NONTILTING] = curve_response(tilt_closed_loop(None, vehicle), curve, dt=cfg.dt, g=vehicle.g)
    return StudyResults(cfg, pids, metrics, realisations, rq0, rq0_none, ult, ultimate_rounding_spread(), zn, plant,
                        freq, curves)
