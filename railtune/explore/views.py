"""What the explorer draws for a design point, by evaluation: loop, sensitivity, poles, deterministic response,
acceleration PSD, approximant error and the bands over perturbed plants — arrays only, no plotting.

Every curve comes from the same objects the metrics do: the vehicle's loop plant and the controller's response
(exact for fractional families, :func:`railtune.models.base.controller_response`), the vehicle's closed loop
(:meth:`~railtune.models.base.Vehicle.close`) and the evaluator's scenario (gradient, curve, irregularity).

* loop L = K G on ω [rad/s] (magnitude [dB], phase [deg] unwrapped) and |S| = |1/(1 + L)|, with its band over a
  study's perturbed plants (vertical and side view: its ``[robustness]`` parameters ± its spread on a 3 × 3 grid);
* poles of the closed loop (a fractional controller evaluated exactly: those of its Oustaloup approximant of the
  same order, labelled so);
* vertical vehicles: the suspension deflection on the gradient entry [mm] (exact piecewise-linear response) and
  the body-acceleration PSD [(m/s²)²/Hz] on the track, ``H = P_a,zr − P_a,u K P_y,zr / (1 + K P_y,u)`` from the
  open-loop responses (exact for irrational K too); the passive vehicle beside both;
* tilt: the passenger lateral acceleration on the curve [%g] and the roll-gyro rate, the passenger lateral-
  acceleration PSD on the lateral irregularity, the non-tilting vehicle beside it, and |S| over the Table 7 plant
  cases P1–P4 as a band;
* side view: the front loop broken at its actuator with the rear closed, the front secondary deflection on the
  gradient entry (every wheelset delayed exactly, :func:`railtune.lti.delayed.delayed_knots`), and the floor PSD
  at the body centre split into its rigid and bending parts (:meth:`railtune.metrics.side_view.SideViewEvaluator.psd`);
* beside the closed-loop poles, the zeros of L = K G (the controller's and the loop plant's).

What depends on the vehicle and scenario alone is computed once per plant (:meth:`ExploreSession.memo`): a
controller move recomputes only the controller's side. A curve that does not apply (the passive vehicle has no
loop; an unstable point has no response) is absent, never NaN: the page shows "unstable" instead.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from railtune.lti.delayed import delayed_knots
from railtune.lti.minimal import minimal_zpk
from railtune.lti.timeresp import pwl_response, siso_response
from railtune.metrics.quarter_car_metrics import closed_loop_is_stable
from railtune.models.base import controller_realisation, controller_response
from railtune.robustness.quarter_car import perturbed_vehicles
from railtune.robustness.tilt import PLANT_IDS, perturbed_vehicle

__all__ = ["design_curves", "LOOP_W_RAD_S", "PSD_F_HZ"]

#: The loop figures' frequencies [rad/s] and the PSD's [Hz].
LOOP_W_RAD_S = np.logspace(-2, 3, 321)
PSD_F_HZ = np.logspace(-1, np.log10(30.0), 241)
_PCT_G = 100.0 / 9.81


def _finite(d: dict[str, Any]) -> dict[str, Any]:
    """``d`` without the curves that are not finite everywhere (an unbounded response is left out, not NaN)."""
    out = {}
    for k, v in d.items():
        if isinstance(v, np.ndarray) and v.dtype.kind in "fc" and not np.all(np.isfinite(v)):
            continue
        out[k] = v
    return out


def _loop(L: np.ndarray) -> dict[str, np.ndarray]:
    with np.errstate(divide="ignore", invalid="ignore"):
        return {"w": LOOP_W_RAD_S, "loop_mag_db": 20.0 * np.log10(np.abs(L)),
                "loop_phase_deg": np.degrees(np.unwrap(np.angle(L))), "sens_mag": np.abs(1.0 / (1.0 + L))}


def _rational(session: Any, controller: Any) -> tuple[Any, str]:
    """``controller`` when it has a realisation, else its Oustaloup approximant of the same order (and a note)."""
    if getattr(controller, "is_rational", True):
        return controller, ""
    a = session.assessment()
    order = int(a.controller_params.get("approx_order", 3))
    approx = a.family.make({**a.controller_params, "approx": "oustaloup"}, a.vehicle)
    return approx, f"Oustaloup approximant (order {order}) of the exact fractional controller"


def _approximant_error(session: Any, controller: Any) -> dict[str, np.ndarray]:
    """|K̂/K − 1| [%] and the phase error [deg] of the rational approximant a fractional controller runs as."""
    exact = getattr(controller, "exact_freqresp", None)
    if exact is None:
        return {}
    approx, _ = _rational(session, controller)
    w = LOOP_W_RAD_S
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.asarray(approx.freqresp(w), complex) / np.asarray(exact(w), complex)
    return _finite({"approx_w": w, "approx_mag_err_pct": 100.0 * np.abs(ratio - 1.0),
                    "approx_phase_err_deg": np.degrees(np.angle(ratio))})


def _poles(loop: Any) -> dict[str, np.ndarray]:
    p = loop.poles()
    return {"pole_re": p.real.copy(), "pole_im": p.imag.copy()}


def _loop_zeros(controller: Any, plant_zeros: np.ndarray, legacy: str = "K") -> dict[str, np.ndarray]:
    """The zeros of L = K G (the controller's and the loop plant's, each of its minimal realisation): where the
    closed-loop poles go as the gain grows (the root locus), drawn beside the poles."""
    z = np.concatenate([minimal_zpk(controller_realisation(controller, legacy))[0], np.asarray(plant_zeros, complex)])
    return {"zero_re": z.real.copy(), "zero_im": z.imag.copy()}


# ---------------------------------------------------------------------- vertical vehicles
def _vertical_plant(session: Any) -> dict[str, Any]:
    """What a vertical point's figures need from the vehicle and scenario alone (computed once per plant)."""
    a = session.assessment()
    ev = session.evaluator()
    f = PSD_F_HZ
    passive = a.vehicle.close(None)
    t = np.linspace(0.0, ev.gradient.transition_time + 8.0, 400)
    H0 = passive.select(inputs="zr_dot", outputs="zm_ddot").freqresp(2.0 * np.pi * f)[:, 0, 0]
    S_v = ev.irregularity.velocity_psd(f)
    return {"psd_f": f, "S_v": S_v, "psd_passive": np.abs(H0) ** 2 * S_v, "t": t, "knots": ev.gradient.velocity_knots(),
            "deflection_passive_mm": 1e3 * pwl_response(passive.select(inputs="zr_dot", outputs="deflection"),
                                                         *ev.gradient.velocity_knots(), t)[0][:, 0],
            "passive_poles": passive.poles()}


def _perturbed(session: Any) -> list[Any]:
    """The study's perturbed vehicles: ± its ``[robustness]`` spread on its two parameters, a 3 × 3 grid (the
    nominal at its centre left out); none without a spread."""
    vehicle = session.assessment().vehicle
    names = tuple(session.perturbed)
    if session.spread <= 0.0 or not set(names) <= {p.name for p in vehicle.parameters()}:
        return []
    return perturbed_vehicles(vehicle, names, n=9, spread=session.spread, sampling="grid")[1:]


def _band_label(session: Any) -> str:
    return f"|S| over {', '.join(session.perturbed)} ± {100 * session.spread:g} % (3 × 3 grid)"


def _vertical(session: Any) -> dict[str, Any]:
    a = session.assessment()
    vehicle, c = a.vehicle, a.controller
    plant = session.memo("vertical", lambda: _vertical_plant(session))
    out: dict[str, Any] = {k: plant[k] for k in ("psd_f", "psd_passive", "t", "deflection_passive_mm")}
    if c is None:
        out["pole_re"], out["pole_im"] = plant["passive_poles"].real, plant["passive_poles"].imag
        return out
    measured = vehicle.measured_signal(c)
    K = controller_response(c, vehicle.legacy_sign_convention)
    G = session.memo(f"G:{measured}", lambda: vehicle.loop_plant(measured).response(LOOP_W_RAD_S))
    Kw = K(LOOP_W_RAD_S)
    out.update(_loop(Kw * G))
    plants = session.memo(f"band:{measured}", lambda: [v.loop_plant(measured).response(LOOP_W_RAD_S)
                                                        for v in _perturbed(session)])
    bands = [np.abs(1.0 / (1.0 + Kw * Gp)) for Gp in plants]
    if bands:
        out["sens_band_low"], out["sens_band_high"] = np.min(bands, axis=0), np.max(bands, axis=0)
        out["band_label"] = _band_label(session)
    rational, note = _rational(session, c)
    loop = vehicle.close(rational)
    out.update(_poles(loop))
    out.update(_loop_zeros(rational, session.memo(f"Gz:{measured}", lambda: vehicle.loop_plant(measured).zeros()),
                           vehicle.legacy_sign_convention))
    out["poles_note"] = note
    out.update(_approximant_error(session, c))
    if not session.stable():
        return _finite(out)
    outs = list(dict.fromkeys(["zm_ddot", measured]))
    Hr = session.memo(f"P:{measured}", lambda: vehicle.state_space().select(
        inputs=["zr_dot", vehicle.actuators[0].name], outputs=outs).freqresp(2.0 * np.pi * PSD_F_HZ))
    m = outs.index(measured)
    Kp = K(2.0 * np.pi * PSD_F_HZ)                  # K in the positive convention: u = −K y
    H = Hr[:, 0, 0] - Hr[:, 0, 1] * Kp * Hr[:, m, 0] / (1.0 + Kp * Hr[:, m, 1])
    out["psd"] = np.abs(H) ** 2 * plant["S_v"]
    if closed_loop_is_stable(loop):
        out["deflection_mm"] = 1e3 * pwl_response(loop.select(inputs="zr_dot", outputs="deflection"),
                                                  *plant["knots"], plant["t"])[0][:, 0]
        out["response_note"] = note
    return _finite(out)


# ---------------------------------------------------------------------- tilt
def _tilt_plant(session: Any) -> dict[str, Any]:
    """What a tilt point's figures need from the vehicle and scenario alone (computed once per plant)."""
    a = session.assessment()
    ev = session.evaluator()
    f = PSD_F_HZ
    P = a.vehicle.state_space(tilting=True).select(inputs=["y0", "delta_ti"], outputs=["y_ecd", "accel_passenger"])
    Hp = P.freqresp(2.0 * np.pi * f)
    S_y = ev.irregularity.displacement_psd(f)
    t0, accel0, _ = ev.curve_signals(None)
    return {"Hp": Hp, "S_y": S_y, "psd_passive": np.abs(Hp[:, 1, 0]) ** 2 * S_y, "t0": t0, "accel0": accel0,
            "G": ev.loop_plant.response(LOOP_W_RAD_S), "G_zeros": ev.loop_plant.zeros(),
            "bands": [perturbed_vehicle(pid, a.vehicle).loop_plant(which="model").response(LOOP_W_RAD_S)
                      for pid in PLANT_IDS[1:]]}


def _tilt(session: Any) -> dict[str, Any]:
    a = session.assessment()
    ev = session.evaluator()
    c = a.controller
    plant = session.memo("tilt", lambda: _tilt_plant(session))
    out: dict[str, Any] = {"psd_f": PSD_F_HZ, "psd_passive": plant["psd_passive"]}
    command_driven = getattr(c, "command_driven", False) or c is None
    if not command_driven:
        K = controller_response(c, "K")
        Kw = K(LOOP_W_RAD_S)
        out.update(_loop(Kw * plant["G"]))
        out["loop_plant"] = ev.plant_name
        bands = [np.abs(1.0 / (1.0 + Kw * G)) for G in plant["bands"]]
        out["sens_band_low"], out["sens_band_high"] = np.min(bands, axis=0), np.max(bands, axis=0)
        out["band_label"] = "|S| over plant cases " + ", ".join(PLANT_IDS[1:]) + " (Table 7)"
        rational = _rational(session, c)[0]
        A = ev.closed_loop(controller_realisation(rational, "K"))[0]
        lam = np.linalg.eigvals(A)
        out["pole_re"], out["pole_im"] = lam.real, lam.imag
        out.update(_loop_zeros(rational, plant["G_zeros"]))
        out.update(_approximant_error(session, c))
    if not session.stable():
        return _finite(out)
    t, accel, roll = ev.curve_signals(c)
    out["t"], out["accel_pct_g"], out["roll_rate_rad_s"] = t, accel * _PCT_G, roll
    out["accel_passive_pct_g"] = np.interp(t, plant["t0"], plant["accel0"]) * _PCT_G
    if not command_driven:
        Hp = plant["Hp"]
        Kp = K(2.0 * np.pi * PSD_F_HZ)
        Ha = Hp[:, 1, 0] - Hp[:, 1, 1] * Kp * Hp[:, 0, 0] / (1.0 + Kp * Hp[:, 0, 1])
        out["psd"] = np.abs(Ha) ** 2 * plant["S_y"]
    return _finite(out)


# ---------------------------------------------------------------------- side view
def _side_view(session: Any) -> dict[str, Any]:
    a = session.assessment()
    ev = session.evaluator()
    c = a.controller
    out: dict[str, Any] = {}
    f = PSD_F_HZ
    out["psd_f"], out["psd_passive"] = f, session.memo("side-view", lambda: ev.psd(None, f)["total"])
    if c is None:
        out.update(_poles(a.vehicle.close(None)))
        return out
    rational, note = _rational(session, c)
    front = a.vehicle.loop_at_a_time(rational, "front")
    out.update(_loop(siso_response(front)(LOOP_W_RAD_S)))
    out["loop_label"] = "front loop, rear closed"
    z = minimal_zpk(front)[0]                      # the loop's own zeros (its decoupled modes removed)
    out["zero_re"], out["zero_im"] = z.real.copy(), z.imag.copy()
    bands = [np.abs(1.0 / (1.0 + siso_response(v.loop_at_a_time(rational, "front"))(LOOP_W_RAD_S)))
             for v in session.memo("perturbed", lambda: _perturbed(session))]
    if bands:
        out["sens_band_low"], out["sens_band_high"] = np.min(bands, axis=0), np.max(bands, axis=0)
        out["band_label"] = _band_label(session)
    loop = a.vehicle.close(rational)
    out.update(_poles(loop))
    out["poles_note"] = note
    out.update(_approximant_error(session, c))
    if session.stable():
        psd = ev.psd(c, f)
        out["psd"], out["psd_bending"] = psd["total"], psd["bending"]
        t, knots = session.memo("side-view-knots", lambda: _side_view_knots(ev))
        out["t"] = t
        out["deflection_mm"] = 1e3 * pwl_response(loop.select(outputs="deflection_front"), *knots, t)[0][:, 0]
        out["deflection_passive_mm"] = session.memo("side-view-passive-deflection", lambda: 1e3 * pwl_response(
            a.vehicle.close(None).select(outputs="deflection_front"), *knots, t)[0][:, 0])
        out["response_note"] = "front secondary deflection; " + note if note else "front secondary deflection"
    return _finite(out)


def _side_view_knots(ev: Any) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """The gradient entry at every wheelset, each delayed exactly (still piecewise linear), and the times."""
    knots = delayed_knots(*ev.scenario.gradient_profile().velocity_knots(), ev.delays)
    return np.linspace(0.0, float(knots[0][-1]) + 8.0, 400), knots


_VIEWS = {"vertical": _vertical, "tilt": _tilt, "side-view": _side_view}


def design_curves(session: Any) -> dict[str, Any]:
    """The figures' data of ``session``'s point (module docstring), by its vehicle's evaluation."""
    return _VIEWS[session.assessment().evaluation.name](session)
