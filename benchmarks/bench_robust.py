"""A 15-model robust tilt goal evaluation against one nominal evaluation, and against python-control.

    .venv/bin/python benchmarks/bench_robust.py [--repeat 5] [--points 20]

The model set is issue 15's: plant cases P0–P4 (Table 7) × speeds {45, 58, 65} m/s; the goals are worst-case
P_CT (standing) with GM ≥ 1.45, PM ≥ 45°, ‖S‖∞ ≤ 2 and ride-quality degradation ≤ 7.5 % on every model.

Printed: the time of one design point over the 15 models (:meth:`railtune.design.robust.RobustProblem.evaluate`),
the time of one nominal evaluation of the same metrics (P0 at 58 m/s), their ratio (issue 15 asks ≤ 15), and the
same 15-model evaluation written plainly with python-control (``bench_tilt.python_control_point`` per model:
``stability_margins`` on the model's loop, ‖S‖∞ from the frequency response on 4000 points,
``control.forced_response`` of the curve on a 5 ms grid, ride quality by trapezoidal integration) — the peak
lateral acceleration stands in for P_CT there, which python-control does not compute.
Each timing is the best of ``--repeat`` passes over ``--points`` design points near the robust optimum (new
points each pass, so no memo of a previous pass is hit).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from bench_tilt import python_control_point

from railtune.models import TiltEndView
from railtune.robustness.tilt import perturbed_vehicle
from railtune.spec.robust import robust_problem
from railtune.studies.papers.tilt_pid_2017.robust import GOALS, MODELS
from railtune.studies.papers.tilt_pid_2017.robust import PID_BOX as VARIABLES

NEAR = np.array([0.0845, 0.2225, 0.1125])          # the robust optimum of this problem (issue 15 note)


def best_of(fn, repeat: int) -> float:
    out = []
    for k in range(repeat):
        t = time.perf_counter()
        fn(k)
        out.append(time.perf_counter() - t)
    return min(out)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--points", type=int, default=20)
    args = ap.parse_args()
    robust = robust_problem("tilt", "pid", VARIABLES, GOALS, MODELS, fixed={"N": 1000.0})
    nominal = robust_problem("tilt", "pid", VARIABLES, GOALS, None, fixed={"N": 1000.0})
    rng = np.random.default_rng(0)
    passes = [[NEAR * (1 + 0.01 * rng.standard_normal(3)) for _ in range(args.points)] for _ in range(2 * args.repeat)]
    robust.evaluate(NEAR)
    nominal.evaluate(NEAR)
    t15 = best_of(lambda k: [robust.evaluate(x) for x in passes[2 * k]], args.repeat) / args.points
    t1 = best_of(lambda k: [nominal.evaluate(x) for x in passes[2 * k + 1]], args.repeat) / args.points
    pid = robust.controller(NEAR)
    vehicles = [perturbed_vehicle(p, TiltEndView(speed=v)) for p in MODELS["plant"] for v in MODELS["speed"]]
    t_ref = best_of(lambda k: [python_control_point(pid, v) for v in vehicles], max(1, args.repeat // 3))
    print(f"railtune, 15 models (P0-P4 x 45/58/65 m/s): {t15 * 1e3:8.1f} ms per design point")
    print(f"railtune, nominal model (P0, 58 m/s):       {t1 * 1e3:8.2f} ms per design point")
    print(f"15-model cost / nominal cost: {t15 / t1:.1f} (issue 15: <= 15)")
    print(f"python-control, 15 models:                  {t_ref * 1e3:8.1f} ms per design point")
    print(f"ratio: {t_ref / t15:.1f}x")
    models, _ = robust.goal_table(NEAR)
    ref = python_control_point(pid, vehicles[-1])
    row = models.iloc[-1]
    print(f"check (P4, 65 m/s): GM {ref['gm']:.4f} vs {row['gain_margin']:.4f}, PM {ref['pm']:.3f} vs "
          f"{row['phase_margin_deg']:.3f} deg, ||S|| {ref['ms']:.4f} vs {row['sensitivity_peak']:.4f}, "
          f"rqd {ref['rqd']:.3f} vs {row['ride_quality_degradation_pct']:.3f} %")


if __name__ == "__main__":
    main()
