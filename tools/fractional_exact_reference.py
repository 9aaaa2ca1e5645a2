"""Exact ride quality and max deflection of fractional skyhook designs, without any rational approximant.

    pip install mpmath==1.4.1        # not in the lock: only this tool needs it
    .venv/bin/python tools/fractional_exact_reference.py       # ~3 min: tests/data/fractional-exact-reference.json

Ride quality: σ² = S₀/(2π) ∫ |k_s jω/χ(jω)|² dω by ``scipy.integrate.quad`` in ln ω over [1e-9, 1e12] rad/s
(relative tolerance 1e-13 per piece; the pieces split at each closed-loop pole's |λ| and |Im λ| — railtune's exact
poles, which only place the breaks — at √(k_s/m) and at ω_fc, so no resonance hides inside one), plus the tails
ω² below and (k_s/m)²/ω² above (their corrections are below 1e-10 of the total there).

The deflection of the quarter car (eqs. (14)-(17) of fo-skyhook-2018) under the paper's gradient entry — track
velocity rising at ACC for TR seconds, then held — is d(t) = ACC [f(t) − f(t − TR)] with f = L⁻¹{F},
F(s) = (m + K(s)) / (s χ(s)), χ = m s² + k_s + K(s) s², K the EXACT irrational controller (principal powers, the
branch of railtune's ``exact_response_s``). Its peak is found on a Dubner–Abate (trapezoidal Bromwich, FFT) scan of
d(t) over 80 s, then each of the three best local maxima is refined by a bounded scalar search on f from mpmath's
de Hoog inversion at 25 digits; the peak is checked by de Hoog at 35 digits and by Talbot at 30 digits (the
largest difference is stored as ``error_mm``).

Points (seeded, 20261224): the paper's three designs, then 30 draws per family, each parameter scaled by a
log-uniform factor in [0.5, 2] (n > 0.5); stable points with a bounded deflection are kept. Stability is taken
from railtune (an independent argument-principle and zero-finding check of the same draws agreed at every
point); boundedness from the final value theorem: H_def(s) = (m + K) s/χ → k_t s^(1 − 1/n)/k_s as s → 0 for tpCsky,
unbounded for n < 1, while tiCsky's and tifCsky's K(0) = 0 (railtune's own low-frequency test misses the
slowest of the unbounded ones, e.g. n = 0.976: an open bug).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
from scipy import integrate, optimize

from railtune.controllers.registry import make_controller
from railtune.metrics.fractional_exact import assess_exact
from railtune.models import QuarterCar
from railtune.track import GradientProfile, VerticalIrregularity

try:
    import mpmath as mp
except ImportError:     # pragma: no cover - a tool's own requirement
    sys.exit("this tool needs mpmath (pip install mpmath==1.4.1); the tests only read its stored output")

OUT = Path(__file__).resolve().parents[1] / "tests" / "data" / "fractional-exact-reference.json"
DESIGNS = {"fo-skyhook": dict(k_t=42286.7, n=1.14),
           "fo-integrator-skyhook": dict(k_t=190e3, n=0.69, w_fc=2.88, zeta=0.552),
           "fo-self-zero-skyhook": dict(k_t=190e3, n=0.71, w_fc=2.02, zeta=0.62)}
SEED, DRAWS = 20261224, 30


class Exact:
    """K(s), χ(s) and F(s) of one design, in double precision (numpy) and in mpmath."""

    def __init__(self, family: str, p: dict[str, float], m: float, k_s: float):
        self.family, self.p, self.m, self.k_s = family, p, m, k_s

    def K(self, s: np.ndarray) -> np.ndarray:
        p, a = self.p, 1.0 / self.p["n"]
        if self.family == "fo-skyhook":
            return p["k_t"] * s ** (-a)
        q = s ** 2 + 2 * p["zeta"] * p["w_fc"] * s + p["w_fc"] ** 2
        if self.family == "fo-integrator-skyhook":
            return p["k_t"] * s ** (-a) * s ** 2 / q
        r = np.roots([1.0, 2 * p["zeta"] * p["w_fc"], p["w_fc"] ** 2]).astype(complex)
        return p["k_t"] * s ** a * (s - r[0]) ** (-a) * (s - r[1]) ** (-a)

    def F(self, s: np.ndarray) -> np.ndarray:
        K = self.K(s)
        return (self.m + K) / (s * (self.m * s ** 2 + self.k_s + K * s ** 2))

    def F_mp(self, s):
        p = {k: mp.mpf(v) for k, v in self.p.items()}
        a = 1 / p["n"]
        if self.family == "fo-skyhook":
            K = p["k_t"] * mp.power(s, -a)
        elif self.family == "fo-integrator-skyhook":
            K = p["k_t"] * mp.power(s, -a) * s ** 2 / (s ** 2 + 2 * p["zeta"] * p["w_fc"] * s + p["w_fc"] ** 2)
        else:
            d = mp.sqrt(mp.mpc(p["zeta"] ** 2 - 1))
            r1, r2 = p["w_fc"] * (-p["zeta"] + d), p["w_fc"] * (-p["zeta"] - d)
            K = p["k_t"] * mp.power(s, a) * mp.power(s - r1, -a) * mp.power(s - r2, -a)
        return (self.m + K) / (s * (self.m * s ** 2 + self.k_s + K * s ** 2))


def _scan(ex: Exact, acc: float, rise: float, period: float = 400.0, n: int = 2 ** 17, shift: float = 0.06):
    """d(t) on t_j = j period/n by the trapezoidal Bromwich sum of D(s) = acc F(s)(1 − e^{−s rise})."""
    dw = 2 * np.pi / period
    s = shift + 1j * dw * np.arange(n)
    with np.errstate(all="ignore"):
        D = acc * ex.F(s) * (1 - np.exp(-s * rise))
    D[0] = 0.5 * D[0] if np.isfinite(D[0]) else 0.0
    t = np.arange(n) * period / n
    return t, np.exp(shift * t) * dw / np.pi * np.real(n * np.fft.ifft(D))


def _d_mm(ex: Exact, acc: float, rise: float, t: float, dps: int, method: str) -> float:
    mp.mp.dps = dps
    f = lambda x: mp.invertlaplace(ex.F_mp, x, method=method) if x > 0 else 0  # noqa: E731
    value = float(acc * (f(t) - f(t - rise))) * 1e3
    mp.mp.dps = 15
    return value


def exact_peak(ex: Exact, acc: float, rise: float, t_end: float = 80.0) -> dict:
    t, d = _scan(ex, acc, rise)
    keep = (t > 0.02) & (t <= t_end)
    tt, vv = t[keep], np.abs(d[keep])
    idx = np.nonzero((vv[1:-1] >= vv[:-2]) & (vv[1:-1] >= vv[2:]))[0] + 1
    dt = tt[1] - tt[0]
    best = (0.0, 0.0)
    for i in idx[np.argsort(-vv[idx])][:3]:
        r = optimize.minimize_scalar(lambda x: -abs(_d_mm(ex, acc, rise, x, 25, "dehoog")),
                                     bounds=(tt[i] - 2 * dt, tt[i] + 2 * dt), method="bounded",
                                     options={"xatol": 1e-9})
        best = max(best, (-r.fun, float(r.x)))
    peak, t_peak = best
    checks = [abs(_d_mm(ex, acc, rise, t_peak, 35, "dehoog")), abs(_d_mm(ex, acc, rise, t_peak, 30, "talbot"))]
    return {"max_deflection_mm": peak, "t_peak_s": t_peak, "error_mm": max(abs(c - peak) for c in checks),
            "scan_peak_mm": float(vv.max()) * 1e3}


def exact_ride_quality(ex: Exact, psd_level: float, poles: np.ndarray, w_fc: float | None) -> dict:
    def integrand(u: float) -> float:
        w = math.exp(u)
        s = np.array([1j * w])
        chi = ex.m * s ** 2 + ex.k_s + ex.K(s) * s ** 2
        return float(np.abs(ex.k_s * s / chi)[0] ** 2 * w)

    lo, hi = math.log(1e-9), math.log(1e12)
    marks = {math.log(abs(p.imag)) for p in poles if abs(p.imag) > 1e-9} | {math.log(abs(p)) for p in poles}
    marks |= {0.5 * math.log(ex.k_s / ex.m)} | ({math.log(w_fc)} if w_fc else set())
    edges = np.unique(np.concatenate([np.linspace(lo, hi, 43), [x for x in marks if lo < x < hi]]))
    total = error = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        value, e = integrate.quad(integrand, a, b, epsabs=0, epsrel=1e-13, limit=400)
        total, error = total + value, error + e
    total += 1e-9 ** 3 / 3 + (ex.k_s / ex.m) ** 2 / 1e12
    sigma = math.sqrt(psd_level / (2 * math.pi) * total)
    return {"ride_quality_pct_g": 100 * sigma / 9.81, "ride_quality_rel_error": error / total}


def main() -> None:
    vehicle, gradient, irregularity = QuarterCar(), GradientProfile(), VerticalIrregularity()
    tk, uk = gradient.velocity_knots()
    acc, rise = float(uk[1, 0] / tk[1]), float(tk[1])
    if tk.size != 2 or abs(acc * rise - uk[1, 0]) > 1e-15:
        sys.exit("the tool assumes the gradient entry is one ramp of track velocity, then held")
    rng = np.random.default_rng(SEED)
    points = list(DESIGNS.items())
    for _ in range(DRAWS):
        for family, design in DESIGNS.items():
            while True:
                p = {k: v * float(np.exp(rng.uniform(math.log(0.5), math.log(2.0)))) for k, v in design.items()}
                if p["n"] > 0.5:
                    break
            points.append((family, p))
    rows = []
    for family, p in points:
        controller = make_controller(family, {**p, "approx": "exact"})
        metrics, diag = assess_exact(vehicle, controller, gradient, irregularity)
        if not metrics.stable or (family == "fo-skyhook" and p["n"] < 1.0):
            continue
        ex = Exact(family, p, vehicle.m, vehicle.k_s)
        ref = {**exact_peak(ex, acc, rise),
               **exact_ride_quality(ex, irregularity.velocity_psd_level, np.array(diag.poles), p.get("w_fc"))}
        ref["min_damping_pct"] = metrics.min_damping_pct      # railtune's: to label the lightly damped points
        rows.append({"family": family, "parameters": p, "reference": ref})
        print(family, p, ref, flush=True)
    method = ("max deflection: de Hoog inverse Laplace transform of the exact F(s), 25 digits; "
              "ride quality: scipy.integrate.quad of the exact |H|^2 in ln w")
    OUT.write_text(json.dumps({"generated_by": "tools/fractional_exact_reference.py", "mpmath": mp.__version__,
                               "method": method,
                               "vehicle": {"m": vehicle.m, "k_s": vehicle.k_s},
                               "gradient_entry": {"acceleration_m_s2": acc, "rise_s": rise}, "points": rows},
                              indent=1) + "\n")
    print("wrote", OUT)


if __name__ == "__main__":
    main()
