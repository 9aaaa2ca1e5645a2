"""Exact (irrational) fractional skyhook metrics for many design points at once.

The batched counterpart of :mod:`railtune.metrics.fractional_exact`, with the same methods and the same
numbers (tests: 1e-9 relative), vectorised over the points:

* stability — the argument principle on χ(jω) = m(jω)² + k_s + K(jω)(jω)² over one common log grid
  (3201 points on [1e-6, 1e6] rad/s); rows whose unwrapped phase still jumps by more than π/8 between
  neighbours are counted by the single-point :func:`~railtune.metrics.fractional_exact.rhp_zero_count`
  (adaptive refinement) — the fallback is reported;
* ride quality — the single-point path's function (:func:`~railtune.metrics.fractional_exact.
  ride_quality_from_response`) on a (points × nodes) array: composite Gauss–Legendre in log f (20 and 10
  nodes per panel for the error estimate, adaptive halving where they disagree, asymptotic tails);
* max deflection — the converged approximant sequence :data:`~railtune.metrics.fractional_exact.
  DEFLECTION_SEQUENCES`, each member built for all points by
  :func:`~railtune.controllers.fractional_skyhook.approximant_batch` and measured by
  :func:`~railtune.lti.batched.peak_abs_output_batch`; the finer value is returned, the difference to the
  coarser one (at least ``DEFLECTION_RELATIVE_FLOOR`` of the value) is its error estimate; unbounded
  responses (K ∝ s^β with β < −1 as s → 0) are ``inf``, without an approximant;
* min damping — Newton's method on the exact χ(s) from the oscillatory poles of the finest approximant (the
  first, for unbounded points),
  all (point, candidate) pairs at once, with the acceptance rules of
  :func:`~railtune.metrics.fractional_exact.exact_poles`;
* ‖S‖∞ — :func:`~railtune.lti.batched.sensitivity_peak_batch` on the exact loop K(jω)G(jω).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from railtune.controllers.fractional_skyhook import approximant_batch, exact_response_batch, low_frequency_exponent
from railtune.controllers.registry import QUARTER_CAR_FAMILIES, make_controller
from railtune.errors import ParameterError
from railtune.lti.batched import modal_batch, peak_abs_output_batch, sensitivity_peak_batch
from railtune.metrics.batch_quarter_car import _vehicle_arrays, close_active_loop_batch
from railtune.metrics.fractional_exact import (
    DEFLECTION_SEQUENCES,
    deflection_error_estimate,
    grows_without_bound,
    rhp_zero_count,
    ride_quality_from_response,
)
from railtune.models import QuarterCar
from railtune.track import GradientProfile, VerticalIrregularity

__all__ = ["exact_response_batch", "assess_fractional_exact_batch"]

FAMILIES = ("fo-skyhook", "fo-integrator-skyhook", "fo-self-zero-skyhook")
ALL_METRICS = frozenset({"ride_quality_pct_g", "max_deflection_mm", "min_damping_pct", "sensitivity_peak"})
#: Eigenvector condition κ_F up to which the deflection approximants' peak is taken from their modal response.
#: Their 40-50 Oustaloup pairs over many decades have κ_F ≈ 6e6-9e7 (tifCsky), above the general limits (1e6 for
#: the peak, 1e7 for the modal form), which would send every point to the per-point FOH method (31 ms of the
#: 36 ms a point cost). The modal response's round-off grows like ~0.1 ε κ_F (PEAK_COND_LIMIT's note): ≤ 2e-8
#: relative at this limit, a thousandth of the approximants' own error (the finest two differ by ~1e-3 mm of
#: ~60 mm, 2e-5 relative), which the deflection carries anyway.
DEFLECTION_COND_LIMIT = 1e9


def _chi(m: np.ndarray, k_s: np.ndarray, K: np.ndarray, s: np.ndarray) -> np.ndarray:
    return m[:, None] * s ** 2 + k_s[:, None] + K * s ** 2


def _stability(family, p, m, k_s, points) -> tuple[np.ndarray, np.ndarray]:
    """(rhp zero count, used the single-point refinement) per point."""
    w = np.logspace(-6.0, 6.0, 3201)
    s = np.broadcast_to(1j * w, (m.size, w.size))
    chi = _chi(m, k_s, exact_response_batch(family, p, s), s)
    ph = np.unwrap(np.angle(chi), axis=1)
    refine = np.any(np.abs(np.diff(ph, axis=1)) > np.pi / 8, axis=1)
    z = np.rint(1.0 - (ph[:, -1] - ph[:, 0]) / np.pi).astype(int)
    z = np.where(np.min(np.abs(chi), axis=1) < 1e-12 * k_s, 1, z)
    for i in np.nonzero(refine)[0]:
        z[i] = rhp_zero_count(points(i)[0], points(i)[1])
    return z, refine


def _ride_quality(family, p, m, k_s, psd_level) -> tuple[np.ndarray, np.ndarray]:
    """(ride quality [%g], error bound [%g]) by :func:`~railtune.metrics.fractional_exact.
    ride_quality_from_response`."""
    def h2(f: np.ndarray, rows: np.ndarray) -> np.ndarray:
        s = np.broadcast_to(2j * np.pi * f, (rows.size, f.size))
        sub = {k: v[rows] for k, v in p.items()}
        return np.abs(k_s[rows, None] * s / _chi(m[rows], k_s[rows], exact_response_batch(family, sub, s), s)) ** 2

    return ride_quality_from_response(h2, k_s, m, psd_level)


def _newton_poles(family, p, m, k_s, guesses: np.ndarray, tol: float = 1e-10) -> np.ndarray:
    """Accepted zeros of χ (NaN elsewhere) from ``guesses`` (M, G), the rules of ``exact_poles``."""
    s = guesses.astype(complex).copy()
    live = np.isfinite(s) & (s.imag >= 0)
    ok = np.zeros(s.shape, bool)
    scale = k_s[:, None] * np.ones(s.shape)
    for _ in range(60):
        if not np.any(live):
            break
        r, c = np.nonzero(live)
        sub = {k: np.asarray(v)[r] for k, v in p.items()}
        x = s[r, c]
        h = 1e-7 * np.maximum(1.0, np.abs(x))
        pts = np.stack([x, x + h, x - h], axis=1)
        chi = _chi(m[r], k_s[r], exact_response_batch(family, sub, pts), pts)
        df = (chi[:, 1] - chi[:, 2]) / (2 * h)
        bad = (df == 0) | ~np.isfinite(df)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(bad, 0.0, chi[:, 0] / np.where(bad, 1.0, df))
        x = x - step
        s[r, c] = x
        done = ~bad & (np.abs(step) < tol * np.maximum(1.0, np.abs(x)))
        if np.any(done):
            rd, cd = r[done], c[done]
            xd = x[done][:, None]
            sub = {k: np.asarray(v)[rd] for k, v in p.items()}
            res = _chi(m[rd], k_s[rd], exact_response_batch(family, sub, xd), xd)[:, 0]
            ok[rd, cd] = np.abs(res) < 1e-8 * scale[rd, cd]
        stop = bad | done
        live[r[stop], c[stop]] = False
    near = np.abs(s - guesses) < 0.5 * np.maximum(1.0, np.abs(guesses))
    return np.where(ok & near, s, np.nan)


def assess_fractional_exact_batch(vehicle_params: Mapping[str, np.ndarray] | QuarterCar | None, family: str,
                                  params: Mapping[str, np.ndarray],
                                  gradient: GradientProfile | None = None,
                                  irregularity: VerticalIrregularity | None = None,
                                  only: frozenset[str] | None = None,
                                  error_estimate: bool = True) -> dict[str, np.ndarray]:
    """The four exact metrics (and ``stable``) of a broadcast grid of fractional design points.

    Same keys and conventions as :func:`~railtune.metrics.batch_quarter_car.assess_quarter_car_batch`
    (NaN: unstable or not computed; ``inf`` max deflection: unbounded), plus the diagnostics
    ``_rhp_zeros``, ``_ride_quality_error_pct_g``, ``_deflection_error_mm`` (NaN without
    ``error_estimate``, which then uses the finest member of the deflection sequence alone, as the
    single-point path does for optimisers), ``_fallback_stability`` and ``_fallback_peak``.
    ``only`` limits the work to the named metrics.
    """
    if family not in FAMILIES:
        raise ParameterError("family", family, "one of " + ", ".join(FAMILIES))
    want = ALL_METRICS if only is None else frozenset(only)
    numeric = list(QUARTER_CAR_FAMILIES[family].numeric)
    defaults = {k: v for k, v in QUARTER_CAR_FAMILIES[family].parameters.items() if k in numeric and v is not None}
    unknown = sorted(set(params) - set(numeric))
    if unknown:
        raise ParameterError(unknown[0], params[unknown[0]], f"a parameter of {family} (" + ", ".join(numeric) + ")")
    arrays = {k: np.asarray(params.get(k, defaults.get(k)), float) for k in numeric if k in params or k in defaults}
    missing = [k for k in numeric if k not in arrays]
    if missing:
        raise ParameterError(missing[0], None, f"a value: {missing[0]} is required for {family}")
    veh = _vehicle_arrays(vehicle_params)
    shape = np.broadcast_shapes(*(a.shape for a in arrays.values()), *(veh[k].shape for k in ("m", "k_s")))
    p = {k: np.broadcast_to(a, shape).ravel().astype(float) for k, a in arrays.items()}
    m, k_s = (np.broadcast_to(veh[k], shape).ravel().astype(float) for k in ("m", "k_s"))
    N = m.size
    gradient = gradient or GradientProfile()
    irregularity = irregularity or VerticalIrregularity()
    irregularity.require_white("exact fractional evaluation")
    # every point validated as one design point would be (bounds, n > 0.5 for the argument principle)
    approximant_batch(family, p, DEFLECTION_SEQUENCES[family][0]) if N else None
    if N and np.any(1.0 / p["n"] >= 2.0):
        bad = float(p["n"][1.0 / p["n"] >= 2.0][0])
        raise ParameterError("n", bad, "n > 0.5 (integration order 1/n < 2) for exact evaluation")

    def point(i: int):
        ctrl = make_controller(family, {"approx": "exact", **{k: float(v[i]) for k, v in p.items()}})
        return QuarterCar(m=float(m[i]), k_s=float(k_s[i])), ctrl

    nan = np.full(N, np.nan)
    out = {k: nan.copy() for k in ALL_METRICS}
    z, fb_stab = _stability(family, p, m, k_s, point) if N else (np.zeros(0, int), np.zeros(0, bool))
    stable = z == 0
    out.update(stable=stable, _rhp_zeros=z, _fallback_stability=fb_stab, _ride_quality_error_pct_g=nan.copy(),
               _deflection_error_mm=nan.copy(), _fallback_peak=np.zeros(N, bool))
    idx = np.nonzero(stable)[0]
    if idx.size == 0:
        return {k: np.asarray(v).reshape(shape) for k, v in out.items()}
    ps = {k: v[idx] for k, v in p.items()}
    ms_, ks_ = m[idx], k_s[idx]
    if "ride_quality_pct_g" in want:
        rq, rq_err = _ride_quality(family, ps, ms_, ks_, irregularity.velocity_psd_level)
        out["ride_quality_pct_g"][idx], out["_ride_quality_error_pct_g"][idx] = rq, rq_err
    if {"max_deflection_mm", "min_damping_pct"} & want:
        unbounded = grows_without_bound(low_frequency_exponent(family, ps["n"]))
        bounded = np.nonzero(~unbounded)[0]
        sequence = DEFLECTION_SEQUENCES[family]
        # as the single-point path: bounded points take the whole sequence (the difference of the last two giving
        # the error estimate) or, without the estimate, the finest member alone; unbounded points have no peak
        # to find, and take Newton's starting points from the first member
        members = sequence if error_estimate else sequence[-1:]
        tk, uk = gradient.velocity_knots()
        sub = {k: v[bounded] for k, v in ps.items()}
        vals, modal = [], None
        for approx in members if bounded.size else ():
            Ak, Bk, Ck, Dk = approximant_batch(family, sub, approx).to_ss(approx.realisation)
            A, B, _, C_defl = close_active_loop_batch(ms_[bounded], ks_[bounded], Ak, Bk, Ck, Dk, measured="zm_ddot")
            modal = modal_batch(A, cond_limit=DEFLECTION_COND_LIMIT)
            if not np.all(modal.stable):
                i = int(idx[bounded[np.nonzero(~modal.stable)[0][0]]])
                raise ParameterError("approximant", approx, "a stable approximant of a stable exact loop",
                                     "design point " + ", ".join(f"{k}={v[i]:g}" for k, v in p.items()))
            pk = peak_abs_output_batch(A, B, C_defl, None, tk, uk[:, 0], modal=modal, cond_limit=DEFLECTION_COND_LIMIT)
            vals.append(1e3 * pk.peak)
            out["_fallback_peak"][idx[bounded]] |= pk.fallback
        if len(vals) > 1:
            out["_deflection_error_mm"][idx[bounded]] = deflection_error_estimate(vals[-2], vals[-1])
        if "max_deflection_mm" in want:
            out["max_deflection_mm"][idx[unbounded]] = np.inf
            if vals:
                out["max_deflection_mm"][idx[bounded]] = vals[-1]
        if "min_damping_pct" in want:
            zmin = np.full(idx.size, np.inf)
            seeds = [(bounded, modal.lam)] if modal is not None else []
            rows = np.nonzero(unbounded)[0]
            if rows.size:
                Ak, Bk, Ck, Dk = approximant_batch(family, {k: v[rows] for k, v in ps.items()}, sequence[0]).to_ss(
                    sequence[0].realisation)
                A = close_active_loop_batch(ms_[rows], ks_[rows], Ak, Bk, Ck, Dk, measured="zm_ddot")[0]
                seeds.append((rows, np.linalg.eigvals(A)))
            for rows, lam in seeds:
                cand = np.where(np.abs(lam.imag) > 1e-3 * np.abs(lam), lam, np.nan)
                poles = _newton_poles(family, {k: v[rows] for k, v in ps.items()}, ms_[rows], ks_[rows], cand)
                with np.errstate(invalid="ignore"):
                    zeta = np.where(np.isfinite(poles), -poles.real / np.abs(poles), np.inf)
                zmin[rows] = np.min(zeta, axis=1)
            out["min_damping_pct"][idx] = np.where(np.isfinite(zmin), 100.0 * zmin, np.nan)
    if "sensitivity_peak" in want:
        def L(w: np.ndarray, rows: np.ndarray) -> np.ndarray:
            s = 1j * np.asarray(w, float)
            sub = {k: v[rows] for k, v in ps.items()}
            return exact_response_batch(family, sub, s) * s ** 2 / (ms_[rows, None] * s ** 2 + ks_[rows, None])

        n_ = idx.size
        zero = np.zeros(n_, complex)
        sp = sensitivity_peak_batch(L, np.full(n_, 1e-4), np.full(n_, 1e4), None, (zero, zero),
                                    points_per_decade=500)
        out["sensitivity_peak"][idx] = sp.peak
    return {k: np.asarray(v).reshape(shape) for k, v in out.items()}
