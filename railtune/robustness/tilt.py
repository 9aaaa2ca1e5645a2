"""Robustness of tilt controllers: plant perturbations P0–P4 and controller fragility CP1–CP4
(tilt-pid-2017 §5.2, Tables 7–10, Figs 14–15).

* Plant perturbations (§5.2.1, Table 7): P0 is the nominal end-view model; P1–P4 scale parameters as
  :data:`railtune.models.tilt.TABLE7_PERTURBATIONS` via :meth:`TiltEndView.perturbed` — the reading that
  reproduces the paper's pattern of unstable cases (``shared/reference/tilt-vehicle-parameters.md``:
  body mass = m_v and i_vr together; secondary stiffness = k_az, k_sz, k_rz and the ARB k_vr; damping =
  c_rz; nominal λ1, λ2 kept). Each controller is assessed with :func:`railtune.metrics.tilt.assess_tilt`
  on the perturbed vehicle; its loop metrics use the perturbed vehicle's own δ_ti → y_ecd channel, and the
  ride-quality degradation is measured against the *same perturbed* vehicle without tilt.
  The stability verdicts on P3 sit within about ±10 % of the boundary (gain margins ≈ 1.09 for CF7/CF8).
* Controller perturbations (§5.2.2, Table 10) on the nominal plant, :data:`CONTROLLER_PERTURBATIONS`.
  Table 10 words CP1 as "20 % decrease integral gain τ_i": τ_i is the integral *time*, so it is read as
  τ_i × 0.8 (more integral action, consistent with CP1's "increase" of kp and τ_d; CP2 is the mirror).

Results are tidy :class:`pandas.DataFrame` s (one row per plant × controller or controller ×
perturbation); :func:`table8` / :func:`table9` pivot them to the paper's layout with "Unstable" cells.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from railtune.controllers.pid import PID
from railtune.errors import ParameterError, ParameterTypeError
from railtune.lti.freqresp import default_omega
from railtune.lti.zpk import zpk_freqresp
from railtune.metrics.tilt import assess_tilt
from railtune.models.base import controller_response
from railtune.models.tilt import TABLE7_PERTURBATIONS, TiltEndView, tilt_design_plant_zpk
from railtune.track.curve import CurveProfile

__all__ = ["PLANT_IDS", "CONTROLLER_PERTURBATIONS", "perturbed_vehicle", "perturb_controller", "plant_robustness",
           "table8", "table9", "controller_fragility", "compensated_open_loops", "ROBUSTNESS_COLUMNS"]

#: Plant cases of §5.2.1: nominal P0 and Table 7's P1–P4.
PLANT_IDS: tuple[str, ...] = ("P0",) + tuple(TABLE7_PERTURBATIONS)

#: Table 10 as data: wording and factors on (kp, τ_i, τ_d) of eq. (10).
CONTROLLER_PERTURBATIONS: dict[str, dict[str, Any]] = {
    "CP1": {"wording": "20% increase gain kp, 20% decrease integral gain tau_i, 20% increase derivative gain tau_d",
            "kp": 1.2, "ti": 0.8, "td": 1.2},
    "CP2": {"wording": "20% decrease gain kp, 20% increase tau_i, 20% decrease tau_d",
            "kp": 0.8, "ti": 1.2, "td": 0.8},
    "CP3": {"wording": "20% increase gain kp", "kp": 1.2, "ti": 1.0, "td": 1.0},
    "CP4": {"wording": "20% decrease gain kp", "kp": 0.8, "ti": 1.0, "td": 1.0},
}

#: Metric columns of the tidy robustness frames (``None``/NaN where the closed loop is unstable).
ROBUSTNESS_COLUMNS: tuple[str, ...] = (
    "stable", "ride_quality_pct_g", "ride_quality_nontilting_pct_g", "ride_quality_degradation_pct",
    "pct_standing", "pct_seated", "peak_lateral_accel_pct_g", "peak_jerk_pct_g_s", "peak_roll_rate_rad_s",
    "gain_margin_db", "phase_margin_deg", "sensitivity_peak", "robust_stability_peak",
)


def perturbed_vehicle(plant_id: str, base: TiltEndView | None = None) -> TiltEndView:
    """The vehicle of plant case ``plant_id`` ("P0".."P4", Table 7) derived from ``base`` (nominal)."""
    base = TiltEndView() if base is None else base
    if not isinstance(base, TiltEndView):
        raise ParameterTypeError("base", base, "a TiltEndView")
    if plant_id == "P0":
        return base
    if plant_id not in TABLE7_PERTURBATIONS:
        raise ParameterError("plant_id", plant_id, "one of " + ", ".join(PLANT_IDS))
    factors = {k: v for k, v in TABLE7_PERTURBATIONS[plant_id].items() if k != "wording"}
    return base.perturbed(**factors)


def perturb_controller(controller: PID, perturbation: str) -> PID:
    """The PID ``controller`` with Table 10's perturbation ("CP0" = unperturbed, "CP1".."CP4")."""
    if not isinstance(controller, PID):
        raise ParameterTypeError("controller", controller, "a PID (Table 10 perturbs kp, tau_i, tau_d)")
    if perturbation == "CP0":
        return controller
    if perturbation not in CONTROLLER_PERTURBATIONS:
        raise ParameterError("perturbation", perturbation, "CP0 or one of " + ", ".join(CONTROLLER_PERTURBATIONS))
    f = CONTROLLER_PERTURBATIONS[perturbation]
    return PID(kp=controller.kp * f["kp"], ti=controller.ti * f["ti"], td=controller.td * f["td"], N=controller.N)


def _row(ctrl: Any, vehicle: TiltEndView, curve: CurveProfile | None = None, **labels: Any) -> dict[str, Any]:
    m = assess_tilt(ctrl, vehicle, curve)
    d = m.as_dict()
    row: dict[str, Any] = dict(labels)
    row["stable"] = bool(m.stable)
    for k in ROBUSTNESS_COLUMNS[1:]:
        if k == "ride_quality_nontilting_pct_g":
            row[k] = m.details.get("ride_quality_nontilting_pct_g", np.nan) if m.stable else np.nan
        else:
            v = d.get(k)
            row[k] = np.nan if v is None else float(v)
    if not m.stable:
        row["closed_loop_poles_max_real"] = m.details.get("closed_loop_poles_max_real", np.nan)
    return row


def _check_controllers(controllers: Mapping[str, Any]) -> Mapping[str, Any]:
    if not isinstance(controllers, Mapping) or not controllers:
        raise ParameterTypeError("controllers", controllers, "a non-empty mapping name -> controller")
    return controllers


def plant_robustness(controllers: Mapping[str, Any], plants: Sequence[str] = PLANT_IDS,
                     base: TiltEndView | None = None, curve: CurveProfile | None = None) -> pd.DataFrame:
    """Tidy frame, one row per (plant, controller): :data:`ROBUSTNESS_COLUMNS` (§5.2.1, Tables 8–9).

    ``stable`` is the closed-loop stability around the perturbed full model; the metrics are NaN when
    unstable. ``ride_quality_degradation_pct`` is relative to the same perturbed vehicle without tilt.
    ``base`` (nominal vehicle, e.g. with ``include_theta0_ddot``) and ``curve`` set the scenario (default:
    :func:`railtune.metrics.tilt.assess_tilt`'s).
    """
    controllers = _check_controllers(controllers)
    rows = []
    for pid in plants:
        veh = perturbed_vehicle(pid, base)
        for name, ctrl in controllers.items():
            rows.append(_row(ctrl, veh, curve, plant=pid, controller=name))
    df = pd.DataFrame(rows)
    cols = ["plant", "controller", *ROBUSTNESS_COLUMNS]
    return df[cols + [c for c in df.columns if c not in cols]]


def _pivot(df: pd.DataFrame, value: str, decimals: int | None) -> pd.DataFrame:
    cells = df.apply(lambda r: "Unstable" if not r["stable"] else
                     (round(float(r[value]), decimals) if decimals is not None else float(r[value])), axis=1)
    out = df.assign(_cell=cells).pivot(index="plant", columns="controller", values="_cell")
    out = out.reindex(index=list(dict.fromkeys(df["plant"])), columns=list(dict.fromkeys(df["controller"])))
    out.columns.name = None
    return out


def table8(robustness: pd.DataFrame, decimals: int | None = 2) -> pd.DataFrame:
    """Table 8 layout (plant × controller): ride-quality degradation [%] or "Unstable"."""
    return _pivot(robustness, "ride_quality_degradation_pct", decimals)


def table9(robustness: pd.DataFrame, decimals: int | None = 2) -> pd.DataFrame:
    """Table 9 layout (plant × controller): P_CT standing [% of passengers] or "Unstable"."""
    return _pivot(robustness, "pct_standing", decimals)


def controller_fragility(controllers: Mapping[str, PID], perturbations: Iterable[str] = ("CP0", "CP1", "CP2",
                         "CP3", "CP4"), vehicle: TiltEndView | None = None,
                         curve: CurveProfile | None = None) -> pd.DataFrame:
    """Fig. 15 data (§5.2.2): one row per (controller, perturbation) on the nominal plant with
    :data:`ROBUSTNESS_COLUMNS` — the trade-off P_CT standing / peak passenger acceleration against
    ride-quality degradation; "CP0" is the nominal controller (scenario ``vehicle``, ``curve``)."""
    controllers = _check_controllers(controllers)
    veh = TiltEndView() if vehicle is None else vehicle
    rows = []
    for name, ctrl in controllers.items():
        for cp in perturbations:
            k = perturb_controller(ctrl, cp)
            row = _row(k, veh, curve, controller=name, perturbation=cp)
            row.update({"kp": k.kp, "ti": k.ti, "td": k.td})
            rows.append(row)
    df = pd.DataFrame(rows)
    cols = ["controller", "perturbation", *ROBUSTNESS_COLUMNS]
    return df[cols + [c for c in df.columns if c not in cols]]


def compensated_open_loops(controllers: Mapping[str, Any], plants: Sequence[str] = PLANT_IDS,
                           base: TiltEndView | None = None, omega: np.ndarray | None = None) -> pd.DataFrame:
    """Fig. 14 data: L(jω) = K(jω) G_p(jω) for every controller and plant case (tidy, long format:
    controller, plant, omega [rad/s], re, im, mag_db, phase_deg — phase unwrapped along ω).

    G_p is the perturbed vehicle's δ_ti → y_ecd channel (P0: the design plant eq. (6)). The default grid
    is 400 points log-spaced on [0.05, 100] rad/s (the crossover region of Fig. 14)."""
    controllers = _check_controllers(controllers)
    w = np.logspace(np.log10(0.05), 2.0, 400) if omega is None else np.asarray(omega, float).ravel()
    if w.size < 2 or np.any(w <= 0) or not np.all(np.isfinite(w)):
        raise ParameterError("omega", omega, "at least two positive finite frequencies [rad/s]")
    frames = []
    for pid in plants:
        if pid == "P0" and base is None:
            z, p, k = tilt_design_plant_zpk()
            Gw = zpk_freqresp(z, p, k, 1j * w)
        else:
            veh = perturbed_vehicle(pid, base)
            Gw = veh.state_space(tilting=True).select(inputs="delta_ti", outputs="y_ecd").freqresp(w)[:, 0, 0]
        for name, ctrl in controllers.items():
            Kw = controller_response(ctrl)(w)
            L = Kw * Gw
            frames.append(pd.DataFrame({"controller": name, "plant": pid, "omega": w, "re": L.real, "im": L.imag,
                                        "mag_db": 20.0 * np.log10(np.abs(L)),
                                        "phase_deg": np.degrees(np.unwrap(np.angle(L)))}))
    return pd.concat(frames, ignore_index=True)


def default_margin_grid() -> np.ndarray:
    """A frequency grid covering the design plant's dynamics (for callers computing their own margins)."""
    return default_omega(np.concatenate(tilt_design_plant_zpk()[:2]), points_per_decade=80)
