"""Benchmark of ``railtune comfort`` on a 10-minute, 3-axis, 1 kHz CSV file (issue 14: < 5 s, bounded memory).

Run:  .venv/bin/python benchmarks/bench_comfort.py [--minutes 10] [--fs 1000]

Times, on one synthetic file (band-limited random floor accelerations plus gravity on z):

(a) a straightforward implementation: the whole file read by ``pandas.read_csv``, each weighting as one
    transfer function (``scipy.signal.bilinear`` of the expanded polynomials from python-control's
    ``control.tf`` product of the four factors) filtered by ``scipy.signal.lfilter``, 5-s windows by reshape,
    the 95th percentiles and N_MV;
(b) ``railtune.comfort.measured.comfort_from_csv`` (blocks of 200 000 rows, matched SOS filters), indices
    only;
(c) the whole command ``railtune comfort FILE --out DIR`` in a fresh process (start-up, imports, report and
    figures included).

Prints the times, the ratio (a)/(b), the N_MV of both (they differ by the bilinear transform's error, not by
more than 0.5 %), and the peak Python memory (tracemalloc) of (a) and (b).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).parent))
from bench_quarter_car import best_of  # noqa: E402


def make_file(path: Path, minutes: float, fs: int) -> None:
    from scipy import signal

    n = int(minutes * 60 * fs)
    rng = np.random.default_rng(12299)
    b, a = signal.butter(2, [0.5, 20.0], btype="band", fs=fs)
    cols = {"t": np.arange(n) / fs}
    for name, scale, offset in (("ax", 0.3, 0.0), ("ay", 0.6, 0.0), ("az", 0.9, 9.81)):
        cols[name] = offset + scale * signal.lfilter(b, a, rng.standard_normal(n))
    pd.DataFrame(cols).to_csv(path, index=False, float_format="%.6g")


def straightforward(path: Path) -> float:
    import control
    from scipy import signal

    from railtune.comfort.en12299 import n_mv
    from railtune.comfort.weighting import en12299_sections

    df = pd.read_csv(path)
    fs = round(1.0 / np.median(np.diff(df["t"].to_numpy()[:1000])))
    p95 = []
    for col, name in (("ax", "wd"), ("ay", "wd"), ("az", "wb")):
        H = control.tf([1.0], [1.0])
        for z, p, k in en12299_sections(name):
            H = H * control.tf(k * np.real(np.poly(z)) if len(z) else [k], np.real(np.poly(p)))
        bd, ad = signal.bilinear(H.num[0][0], H.den[0][0], fs)
        x = df[col].to_numpy()
        y = signal.lfilter(bd, ad, x - x[0])
        w = int(5 * fs)
        rms = np.sqrt((y[: y.size // w * w].reshape(-1, w) ** 2).mean(axis=1))
        p95.append(np.percentile(rms[:60], 95))
    return n_mv(*p95)


def ours(path: Path) -> float:
    from railtune.comfort.measured import comfort_from_csv

    return comfort_from_csv(path, "t", {"xp": "ax", "yp": "ay", "zp": "az"}).zones[0].n_mv


def peak_memory(fn, *args) -> tuple[float, int]:
    tracemalloc.start()
    value = fn(*args)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return value, peak


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--fs", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "run.csv"
        make_file(path, args.minutes, args.fs)
        print(f"file: {args.minutes:g} min, 3 axes, {args.fs} Hz, {path.stat().st_size / 1e6:.1f} MB")
        nmv_a, mem_a = peak_memory(straightforward, path)
        nmv_b, mem_b = peak_memory(ours, path)
        wall_a, cpu_a = best_of(lambda: straightforward(path), args.repeats)
        wall_b, cpu_b = best_of(lambda: ours(path), args.repeats)
        exe = Path(sys.executable).parent / "railtune"

        def command() -> None:
            subprocess.run([str(exe), "comfort", str(path), "--time", "t", "--x", "ax", "--y", "ay", "--z", "az",
                            "--out", str(Path(d) / "out")], check=True, capture_output=True)

        t0 = time.perf_counter()
        command()
        wall_c = time.perf_counter() - t0
        print(f"(a) straightforward (pandas + python-control tf + lfilter): {wall_a:.3f} s wall, {cpu_a:.3f} s CPU, "
              f"peak {mem_a / 1e6:.0f} MB, N_MV {nmv_a:.4f}")
        print(f"(b) railtune comfort_from_csv (blocks, SOS):               {wall_b:.3f} s wall, {cpu_b:.3f} s CPU, "
              f"peak {mem_b / 1e6:.0f} MB, N_MV {nmv_b:.4f}")
        print(f"    ratio (a)/(b): {wall_a / wall_b:.2f}× wall, {cpu_a / cpu_b:.2f}× CPU; "
              f"N_MV differ by {100 * (nmv_a / nmv_b - 1):+.3f} %")
        print(f"(c) whole command with --out (fresh process, report and figures): {wall_c:.2f} s (target < 5 s)")


if __name__ == "__main__":
    main()
