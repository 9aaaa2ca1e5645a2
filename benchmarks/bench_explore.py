"""Latency of the design explorer (issue 18: ≤ 150 ms quarter car, ≤ 400 ms tilt, median of 20 slider moves,
measured in the browser), and the Python side of one move against a straightforward python-control version.

Run:  .venv/bin/python benchmarks/bench_explore.py [--moves 20]

(a) in headless Chromium (Debian's chromium + chromedriver, driven by Selenium): ``railtune explore`` started as
    a user starts it; each move sets the controller's first slider from the page (BokehJS model, as a drag does)
    (a drag: 1 % of the slider's travel per move) and the clock, ``performance.now()`` in the page, stops at the
    first animation frame after the page shows the new point (the status line the server writes last);
(b) the Python side of one move: ``ExploreSession.set`` + the metrics + every curve;
(c) a straightforward python-control version of the same quarter-car move: ``control.ss`` of the open loop,
    ``control.feedback``, ``control.frequency_response`` of L and S on the same grid, ``control.poles``,
    ``control.forced_response`` of the gradient entry, the H2 ride quality from
    ``scipy.linalg.solve_continuous_lyapunov``.

Prints the medians and the ratio (c)/(b).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from browser import Explorer, chromium, evaluations, wait_for  # noqa: E402

from railtune.explore.session import ExploreSession  # noqa: E402

MOVE_JS = """
const [name, pos, done] = arguments;
const doc = Bokeh.documents[0];
const slider = doc.get_model_by_name(name);
const status = doc.get_model_by_name('status');
const before = status.text;
const t0 = performance.now();
slider.value = pos;
const poll = () => {
    if (status.text !== before) { requestAnimationFrame(() => done(performance.now() - t0)); }
    else { requestAnimationFrame(poll); }
};
requestAnimationFrame(poll);
"""


def browser_latency(kind: str, moves: int) -> list[float]:
    s = ExploreSession.start(kind)
    c = [x for x in s.controls() if x.owner == "controller"][0]
    lo, hi = (np.log10(c.slider_low), np.log10(c.slider_high)) if c.log else (c.slider_low, c.slider_high)
    centre = 0.5 * (lo + hi)
    # a drag: 1 % of the slider's travel per move, across a fifth of it (what a hand moving a slider sends)
    positions = centre + (hi - lo) * 0.01 * np.arange(1, moves + 1)
    with tempfile.TemporaryDirectory() as tmp:
        ex = Explorer(kind, out=Path(tmp))
        driver = chromium()
        try:
            driver.get(ex.url)
            wait_for(lambda: evaluations(driver) >= 1)
            driver.set_script_timeout(30)
            out = [float(driver.execute_async_script(MOVE_JS, f"slider-{c.name}", float(p))) for p in positions]
        finally:
            driver.quit()
            ex.stop()
    return out


def python_move(kind: str, moves: int) -> list[float]:
    s = ExploreSession.start(kind)
    s.metric_rows()
    s.curves()
    c = [x for x in s.controls() if x.owner == "controller"][0]
    out = []
    for k in range(moves):
        t0 = time.perf_counter()
        s.set(c.name, c.value * (1.0 + 0.1 * np.sin(k + 1)))
        s.metric_rows()
        s.curves()
        out.append(1e3 * (time.perf_counter() - t0))
    return out


def python_control_move(moves: int) -> list[float]:
    """The quarter car with the self-zero skyhook, every figure of the page, in python-control."""
    import control
    from scipy.linalg import solve_continuous_lyapunov

    from railtune.explore.views import LOOP_W_RAD_S, PSD_F_HZ

    s = ExploreSession.start("quarter-car")
    a = s.assessment()
    ev = s.evaluator()
    P = a.vehicle.state_space()
    t = np.linspace(0.0, ev.gradient.transition_time + 8.0, 400)
    tk, uk = ev.gradient.velocity_knots()
    u = np.interp(t, tk, uk[:, 0] if np.ndim(uk) > 1 else uk)
    out = []
    rq = 0.0
    for k in range(moves):
        t0 = time.perf_counter()
        ctrl = a.family.make({**a.controller_params, "c_t": 79610.0 * (1.0 + 0.1 * np.sin(k + 1))}, a.vehicle)
        K = ctrl.state_space()
        plant = control.ss(P.A, P.B, P.C, P.D)
        iu, iy = P.inputs.index("f_a"), P.outputs.index(K.inputs[0])
        G = plant[iy, iu]
        Kc = control.ss(K.A, K.B, K.C, K.D)
        L = control.series(Kc, G)
        control.frequency_response(L, LOOP_W_RAD_S)
        control.frequency_response(control.feedback(1, L), LOOP_W_RAD_S)
        # K between every output and every input (only measured -> f_a non-zero), u = -K y
        Bf = np.zeros((K.A.shape[0], P.C.shape[0]))
        Bf[:, iy] = K.B[:, 0]
        Cf = np.zeros((P.B.shape[1], K.A.shape[0]))
        Cf[iu, :] = K.C[0, :]
        Df = np.zeros((P.B.shape[1], P.C.shape[0]))
        Df[iu, iy] = K.D[0, 0]
        cl = control.feedback(plant, control.ss(K.A, Bf, Cf, Df), sign=-1)
        control.poles(cl)
        izr = P.inputs.index("zr_dot")
        idef = P.outputs.index("deflection")
        control.forced_response(cl[idef, izr], T=t, U=u)
        acc = cl[P.outputs.index("zm_ddot"), izr]
        X = solve_continuous_lyapunov(acc.A, -acc.B @ acc.B.T)
        rq = float(np.sqrt(np.trace(acc.C @ X @ acc.C.T) * ev.irregularity.velocity_psd_level / 2.0)) * 100 / 9.81
        control.frequency_response(acc, 2 * np.pi * PSD_F_HZ)
        out.append(1e3 * (time.perf_counter() - t0))
    s.set("c_t", 79610.0 * (1.0 + 0.1 * np.sin(moves)))
    print(f"check: ride quality of the last move, python-control {rq:.6g} %g, railtune "
          f"{s.metrics()['ride_quality_pct_g']:.6g} %g")
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--moves", type=int, default=20)
    args = ap.parse_args()
    for kind, target in (("quarter-car", 150.0), ("tilt", 400.0)):
        lat = browser_latency(kind, args.moves)
        med = statistics.median(lat)
        print(f"{kind:12s} browser: median {med:6.1f} ms over {len(lat)} moves (max {max(lat):.1f} ms; "
              f"target <= {target:.0f} ms: {'met' if med <= target else 'NOT met'})")
    py = statistics.median(python_move("quarter-car", args.moves))
    pc = statistics.median(python_control_move(args.moves))
    print(f"quarter-car Python side of a move: railtune {py:.1f} ms, python-control {pc:.1f} ms, ratio {pc / py:.1f}")
    print(f"tilt        Python side of a move: railtune {statistics.median(python_move('tilt', args.moves)):.1f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
