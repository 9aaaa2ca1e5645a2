"""Whole commands as a user runs them (issue 20's targets): start-up, imports, work and files, in one run.

    .venv/bin/python benchmarks/bench_commands.py [--repeat 5] [--reproduce]

Times (minimum wall time over ``--repeat`` runs of a fresh ``python -m railtune`` process, railtune's bytecode
compiled first as ``make`` does):

(a) ``railtune assess quarter-car --controller self-zero-skyhook --set w_fc=1 --json`` (target ≤ 0.4 s);
(b) ``railtune sweep quarter-car --controller self-zero-skyhook`` over c_t × ω_fc × ζ = 25 × 25 × 16 = 10⁴
    points, writing sweep.csv and the contour figure (target ≤ 0.6 s);
(c) with ``--reproduce``: ``railtune reproduce all`` once (``make reproduce`` with the environment in place;
    target ≤ 60 s).

Beside (a) and (b), the same work done the straightforward python-control way (``bench_quarter_car.py``'s
``python_control_point``) in the same run: (a) one point as a whole script in a fresh process (imports of
python-control and SciPy included, JSON printed); (b) a sample of 40 stable grid points in this process,
extrapolated to the 10⁴ (stated as such), plus that script's start-up. The ratio is printed.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from bench_quarter_car import python_control_point  # noqa: E402

from railtune.track import GradientProfile, VerticalIrregularity  # noqa: E402

ENV = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
ASSESS = ["assess", "quarter-car", "--controller", "self-zero-skyhook", "--set", "w_fc=1", "--json"]
GRID = ["c_t=50e3:400e3:25", "w_fc=0.1:4:25", "zeta=0.3:1.5:16"]


def command_time(args: list[str], repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "railtune", *args], env=ENV, check=True, stdout=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - t)
    return best


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--reproduce", action="store_true", help="also time `railtune reproduce all` once")
    args = ap.parse_args()
    # railtune's bytecode as `make` leaves it (and as a regular install has it): where PYTHONDONTWRITEBYTECODE is
    # set, an editable install would otherwise compile every module at each start
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(Path(__file__).parent.parent / "railtune")],
                   check=True)
    start = command_time(["--version"], args.repeat)
    grad, irr = GradientProfile(), VerticalIrregularity()
    here = str(Path(__file__).parent)
    script = (f"import json, sys; sys.path.insert(0, {here!r}); from bench_quarter_car import python_control_point; "
              "from railtune.track import GradientProfile, VerticalIrregularity; print(json.dumps("
              "python_control_point(30e3, 700e3, 190e3, 1.0, 0.707, GradientProfile(), VerticalIrregularity())))")
    pc_one = float("inf")
    for _ in range(args.repeat):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", script], env=ENV, check=True, stdout=subprocess.DEVNULL)
        pc_one = min(pc_one, time.perf_counter() - t)
    t_assess = command_time(ASSESS, args.repeat)
    print(f"interpreter + `railtune --version`:          {start:6.2f} s")
    print(f"(a) railtune assess quarter-car --json:       {t_assess:6.2f} s   python-control, one point as a script: "
          f"{pc_one:6.2f} s   ratio {pc_one / t_assess:.1f}x")
    rng = np.random.default_rng(0)
    sample = [(rng.uniform(50e3, 400e3), rng.uniform(0.1, 4.0), rng.uniform(0.3, 1.5)) for _ in range(60)]
    t = time.perf_counter()
    done = 0
    for c_t, w, z in sample:
        if python_control_point(30e3, 700e3, c_t, w, z, grad, irr)["stable"]:
            done += 1
        if done == 40:
            break
    per_point = (time.perf_counter() - t) / max(done, 1)
    with tempfile.TemporaryDirectory() as out:
        t_sweep = command_time(["sweep", "quarter-car", "--controller", "self-zero-skyhook", "--grid", *GRID,
                                "--out", out, "--quiet"], args.repeat)
    pc_sweep = pc_one + per_point * 10_000
    print(f"(b) railtune sweep, 10^4 points, csv+figure:  {t_sweep:6.2f} s   python-control: {pc_sweep:6.0f} s "
          f"(extrapolated from {done} stable points, {per_point * 1e3:.0f} ms each)   ratio {pc_sweep / t_sweep:.0f}x")
    if args.reproduce:
        with tempfile.TemporaryDirectory() as out:
            t = time.perf_counter()
            subprocess.run([sys.executable, "-m", "railtune", "reproduce", "all", "--out", out, "--quiet"], env=ENV,
                           check=True, stdout=subprocess.DEVNULL)
            print(f"(c) railtune reproduce all:                   {time.perf_counter() - t:6.1f} s")


if __name__ == "__main__":
    main()
