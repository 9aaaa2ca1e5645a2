"""Benchmark of the quarter-car design-point metrics: python-control vs single-point vs batched.

Run:  .venv/bin/python benchmarks/bench_quarter_car.py [--quick]

Times, for the self-zero skyhook K = c_t s/(s² + 2ζω_fc s + ω_fc²) on the paper's quarter car
(m = 30 t, k_s = 700 kN/m; gradient input 1 % at 55 m/s, 0.5 m/s²; A_r = 2.5e-7 track):

(a) a straightforward python-control implementation of ONE design point: ``control.interconnect`` for the
    closed loop, the H2 norm by ``scipy.linalg.solve_continuous_lyapunov`` (python-control's ``norm(p=2)``
    needs slycot, not installed; the scipy route is what it falls back to), the max deflection by
    ``control.forced_response`` on a 1 ms grid to 10 slowest time constants after the gradient,
    the minimum damping from ``control.damp``, and ‖S‖∞ = 1/min|1 + L| from ``control.stability_margins``
    (its stability margin; L = K G as transfer functions);
(b) ``railtune.metrics.assess_quarter_car`` (one point);
(c) ``railtune.metrics.batch_quarter_car.assess_quarter_car_batch`` per point, for a grid of
    N = 25 × 25 × 16 = 10⁴ points (c_t ∈ [50, 400] kN s/m, ω_fc ∈ [0.1, 4] rad/s, ζ ∈ [0.3, 1.5]; about a
    quarter of them unstable, which cost nearly nothing).

and prints the times, the ratios, and the max relative differences between the three on a sample of
stable grid points; then (c) for the other integer families (skyhook over 10⁴ gains, the passive vehicle
over a 100 × 100 grid of c_s × k_d), per point. Timings are the minimum over repeats, as wall and as process
CPU time (the machine may be shared: then the CPU time is the fairer cost).
"""

from __future__ import annotations

import argparse
import os
import time
import warnings

import control as ct
import numpy as np
from scipy.linalg import solve_continuous_lyapunov

from railtune.comfort.ride_quality import G as GRAVITY
from railtune.controllers.skyhook import SelfZeroSkyhook
from railtune.metrics import assess_quarter_car
from railtune.metrics.batch_quarter_car import assess_quarter_car_batch
from railtune.models import QuarterCar
from railtune.track import GradientProfile, VerticalIrregularity

KEYS = ("ride_quality_pct_g", "max_deflection_mm", "min_damping_pct", "sensitivity_peak")


def python_control_loop(m: float, k_s: float, c_t: float, w_fc: float | None = None, zeta: float | None = None
                        ) -> tuple[ct.StateSpace, ct.TransferFunction]:
    """(closed loop ż_r → (z̈_m, z_r − z_m), loop L = K G) of the self-zero skyhook K = c_t s/(s² + 2ζω_fc s + ω_fc²)
    on z̈_m, or with ``w_fc`` None the pure skyhook K = c_t on ż_m, built plainly with python-control."""
    A = np.array([[0.0, 1.0], [-k_s / m, 0.0]])
    B = np.array([[-1.0, 0.0], [0.0, 1.0 / m]])
    C = np.array([[-k_s / m, 0.0], [-1.0, 0.0], [0.0, 1.0]])
    D = np.array([[0.0, 1.0 / m], [0.0, 0.0], [0.0, 0.0]])
    plant = ct.ss(A, B, C, D, inputs=["zr_dot", "f_a"], outputs=["zm_ddot", "deflection", "zm_dot"], name="plant")
    if w_fc is None:
        ctrl = ct.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[-c_t]], inputs="zm_dot", outputs="f_a",
                     name="ctrl")
        L = ct.tf([c_t, 0.0], [m, 0.0, k_s])
    else:
        K = ct.tf([-c_t, 0.0], [1.0, 2.0 * zeta * w_fc, w_fc ** 2])      # f_a = −K z̈_m (sign inside)
        ctrl = ct.ss(K, inputs="zm_ddot", outputs="f_a", name="ctrl")
        L = ct.tf([c_t, 0.0], [1.0, 2.0 * zeta * w_fc, w_fc ** 2]) * ct.tf([1.0, 0.0, 0.0], [m, 0.0, k_s])
    cl = ct.interconnect([plant, ctrl], inputs="zr_dot", outputs=["zm_ddot", "deflection"])
    return cl, L


def python_control_point(m: float, k_s: float, c_t: float, w_fc: float, zeta: float,
                         gradient: GradientProfile, irregularity: VerticalIrregularity,
                         dt: float = 1e-3) -> dict[str, float | bool | None]:
    """The four metrics of one self-zero skyhook point with python-control (the straightforward way)."""
    cl, L = python_control_loop(m, k_s, c_t, w_fc, zeta)
    poles = cl.poles()
    if np.any(poles.real >= 0):
        return {k: None for k in KEYS} | {"stable": False}
    # ride quality: σ² = S₀/2 ‖H‖₂², ‖H‖₂² = C P Cᵀ
    acc = cl[0, 0]
    P = solve_continuous_lyapunov(acc.A, -acc.B @ acc.B.T)
    h2 = float(np.sqrt((acc.C @ P @ acc.C.T)[0, 0]))
    rq = 100.0 / GRAVITY * np.sqrt(irregularity.velocity_psd_level / 2.0) * h2
    # max deflection: forced response on a fine grid
    T_end = gradient.transition_time + 10.0 / float(np.min(-poles.real))
    t = np.arange(0.0, T_end + dt, dt)
    u = gradient.velocity(t)
    resp = ct.forced_response(cl[1, 0], t, u)
    defl = 1e3 * float(np.max(np.abs(resp.outputs)))
    _, zetas, _ = ct.damp(cl, doprint=False)
    zmin = 100.0 * float(np.min(zetas))
    # ‖S‖∞, S = 1/(1 + K G) with K = c_t s/(…) and G = s²/(m s² + k_s)
    sm = ct.stability_margins(L)[2]             # min_ω |1 + L(jω)| (stationary points of |1 + L|²)
    ms = max(1.0 / sm, 1.0)                      # |S| → 1 at ω → 0 and ω → ∞
    return {"ride_quality_pct_g": float(rq), "max_deflection_mm": defl, "min_damping_pct": zmin,
            "sensitivity_peak": ms, "stable": True}


def best_of(fn, repeats: int) -> tuple[float, float]:
    """(minimum wall time, minimum process CPU time) [s] of ``fn()`` over ``repeats`` runs.

    On a shared machine the CPU time is the fairer cost: wall time also counts waiting for a core.
    """
    wall = cpu = np.inf
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats and sample points")
    args = ap.parse_args()
    rep_pc, rep_sp, rep_b, n_sample = (3, 10, 2, 8) if args.quick else (10, 40, 10, 30)
    warnings.simplefilter("ignore")
    m, k_s = 30e3, 700e3
    grad, irr = GradientProfile(), VerticalIrregularity()
    veh = QuarterCar(m=m, k_s=k_s)
    c_t0, w_fc0, zeta0 = 190e3, 2.0, 0.707

    t_pc, c_pc = best_of(lambda: python_control_point(m, k_s, c_t0, w_fc0, zeta0, grad, irr), rep_pc)
    ctrl0 = SelfZeroSkyhook(c_t0, w_fc0, zeta0)
    t_sp, c_sp = best_of(lambda: assess_quarter_car(veh, ctrl0, grad, irr), rep_sp)

    c_t, w_fc, zeta = np.meshgrid(np.linspace(50e3, 400e3, 25), np.linspace(0.1, 4.0, 25),
                                  np.linspace(0.3, 1.5, 16), indexing="ij")
    params = {"c_t": c_t, "w_fc": w_fc, "zeta": zeta}
    N = c_t.size
    assess_quarter_car_batch({"m": m, "k_s": k_s}, "self-zero-skyhook", params, grad, irr)     # warm-up
    t_b, c_b = best_of(lambda: assess_quarter_car_batch({"m": m, "k_s": k_s}, "self-zero-skyhook", params,
                                                        grad, irr), rep_b)
    res = assess_quarter_car_batch({"m": m, "k_s": k_s}, "self-zero-skyhook", params, grad, irr)

    try:
        load = "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        load = "load average n/a"
    print(f"grid: N = {N} points, {int(res['stable'].sum())} stable; "
          f"fallbacks: H2 {int(res['_fallback_h2'].sum())}, peak {int(res['_fallback_peak'].sum())}; "
          f"{os.cpu_count()} CPUs, {load}")
    print("                                         wall (min)      CPU (min)")
    print(f"(a) python-control, one point      : {t_pc * 1e3:9.2f} ms   {c_pc * 1e3:9.2f} ms")
    print(f"(b) assess_quarter_car, one point  : {t_sp * 1e3:9.2f} ms   {c_sp * 1e3:9.2f} ms")
    print(f"(c) batched, per point (N = {N}) : {t_b / N * 1e6:9.2f} µs   {c_b / N * 1e6:9.2f} µs"
          f"   (total {t_b:.3f} s wall)")
    for label, (a, b, c) in (("wall", (t_pc, t_sp, t_b / N)), ("CPU ", (c_pc, c_sp, c_b / N))):
        print(f"ratios ({label}): (a)/(b) = {a / b:7.1f}x   (b)/(c) = {b / c:7.1f}x   (a)/(c) = {a / c:9.1f}x")

    # issue 20's kernel target (<= 5 us a point) holds for every integer family: the other two on 10^4-point grids
    others = {"skyhook (c_t 10-400 kN s/m, 10^4)": ({"m": m, "k_s": k_s}, "skyhook",
                                                   {"c_t": np.linspace(10e3, 400e3, N)}),
              "passive (c_s 20-150 kN s/m x k_d 1-20 MN/m, 100 x 100)": (
                  {"m": m, "k_s": k_s, "c_s": np.linspace(20e3, 150e3, 100)[:, None],
                   "k_d": np.linspace(1e6, 20e6, 100)[None, :]}, "passive", {})}
    for label, (vp, fam, pp) in others.items():
        assess_quarter_car_batch(vp, fam, pp, grad, irr)
        t_o, c_o = best_of(lambda vp=vp, fam=fam, pp=pp: assess_quarter_car_batch(vp, fam, pp, grad, irr), rep_b)
        print(f"(c) batched, {label}: {t_o / N * 1e6:7.2f} µs wall, {c_o / N * 1e6:7.2f} µs CPU per point")

    rng = np.random.default_rng(0)
    stable_idx = np.flatnonzero(res["stable"])
    unstable_idx = np.flatnonzero(~res["stable"])
    sample = np.concatenate([rng.choice(stable_idx, n_sample, replace=False),
                             rng.choice(unstable_idx, min(3, unstable_idx.size), replace=False)])
    diff = {("a", "c"): dict.fromkeys(KEYS, 0.0), ("b", "c"): dict.fromkeys(KEYS, 0.0),
            ("a", "b"): dict.fromkeys(KEYS, 0.0)}
    stable_agree = True
    for flat in sample:
        i = np.unravel_index(flat, c_t.shape)
        vals = {"a": python_control_point(m, k_s, c_t[i], w_fc[i], zeta[i], grad, irr),
                "b": assess_quarter_car(veh, SelfZeroSkyhook(c_t[i], w_fc[i], zeta[i]), grad, irr).as_dict(),
                "c": {k: float(res[k][i]) for k in KEYS} | {"stable": bool(res["stable"][i])}}
        stable_agree &= vals["a"]["stable"] == vals["b"]["stable"] == vals["c"]["stable"]
        if not vals["c"]["stable"]:
            continue
        for (p, q), d in diff.items():
            for k in KEYS:
                x, y = vals[p][k], vals[q][k]
                d[k] = max(d[k], abs(x - y) / abs(y))
    print(f"accuracy on {sample.size} sampled points ({n_sample} stable); stable flags agree: {stable_agree}")
    print("max relative difference   " + "  ".join(f"{k:>20s}" for k in KEYS))
    for (p, q), d in diff.items():
        print(f"  ({p}) vs ({q})              " + "  ".join(f"{d[k]:20.2e}" for k in KEYS))


if __name__ == "__main__":
    main()
