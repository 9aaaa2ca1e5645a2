"""Exact evaluation of quarter-car loops with irrational (fractional-order) controllers.

With the body acceleration fed back through K(s) (f_a = −K z̈_m) the closed loop of eq. (2) is

    χ(s) = m s² + k_s + K(s) s²,   H_acc(s) = k_s s / χ(s)  (ż_r → z̈_m),   H_def(s) = (m + K(s)) s / χ(s)

(eqs. (14), (15), (17)). None of these is rational, so:

* stability — argument principle on χ along the imaginary axis: χ is analytic in Re s > 0 (K's branch
  points and HPF poles lie in Re s ≤ 0), χ(0) = k_s and χ ~ m s² at infinity, so the number of zeros in the
  right half plane is Z = 1 − Δarg χ(jω)|₀^∞ / π. Stable iff Z = 0 (the unwrapped phase is tracked on an
  adaptively refined grid, steps < π/8);
* ride quality — composite Gauss–Legendre quadrature (log f) of S₀|H_acc(j2πf)|² on [f_lo, f_hi], refined
  adaptively where a lightly damped resonance is narrower than a panel, plus the asymptotic tails
  (|H| → k_s/(m ω) above, |H| → ω below), with the quadrature error estimate plus a bound on the tail error
  returned;
* min damping — the zeros of χ on the principal sheet, found by Newton's method on the exact χ from the
  poles of a converged wide-band approximant (approximant poles that are only the rational picture of the
  branch cut do not converge and are discarded);
* max deflection — from a sequence of wide-band Oustaloup approximants of increasing density and, for
  tifCsky, band margins (:data:`DEFLECTION_SEQUENCES`): the finer value is returned with the difference
  between the two (at least :data:`DEFLECTION_RELATIVE_FLOOR` of it) as its error estimate;
  :mod:`railtune.fractional.simulation` (Grünwald–Letnikov) and an exact inverse Laplace transform validate
  this in the tests. No low-order approximant is used silently;
* ‖S‖∞ — peak of the exact S(jω) = (m s² + k_s)/χ(s).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from railtune.comfort.en12299 import N_MV_GRID_HZ, n_mv_from_psd
from railtune.comfort.ride_quality import to_pct_g
from railtune.comfort.weighting import weighting_filter
from railtune.controllers.fractional_skyhook import Approximation
from railtune.errors import ParameterError
from railtune.fractional import BandMargins
from railtune.lti import peak_abs_output
from railtune.lti.peaks import response_peak
from railtune.lti.quadrature import gauss_legendre_log, log_panel_edges, refine_log_panels
from railtune.metrics.quarter_car_metrics import UNSTABLE, QuarterCarMetrics, vertical_loop_metrics
from railtune.models import QuarterCar
from railtune.track import GradientProfile, VerticalIrregularity

__all__ = ["ExactDiagnostics", "assess_exact", "rhp_zero_count", "exact_ride_quality", "ride_quality_from_response",
           "exact_poles", "newton_zeros", "converged_deflection", "deflection_error_estimate",
           "grows_without_bound"]

#: Approximant sequences for the converged deflection, per family: tpCsky and tiCsky widen the band at
#: about five pole/zero pairs per decade. tifCsky's shifted factors (s − r)^(−α) carry about α·10^(−margin) at
#: |s − r| ≈ |Re r|, where the loop responds, whatever the order (railtune.fractional.rational), so its
#: sequence grows the band margins with the order; the s^α factor's lower margin stays at 3 decades (below
#: 1e-5 rad/s nothing moves the deflection, and wider margins there or everywhere push κ of the closed loop's
#: eigenvectors above DEFLECTION_COND_LIMIT at some points). Checked against an exact inverse Laplace transform
#: (de Hoog, 25-35 digits) at 24 random tifCsky points (tests/data/fractional-exact-reference.json): the two
#: members are within 8.0e-5 and 9.3e-6 of it (relative; the margin-2 sequence before was 7.7e-3 low). Also
#: checked against Grünwald–Letnikov and wider/denser approximants in tests/test_fractional_exact.py.
_WIDE = (Approximation("oustaloup", 40, (1e-4, 1e4)), Approximation("oustaloup", 50, (1e-5, 1e5)))
DEFLECTION_SEQUENCES = {
    "fo-skyhook": _WIDE,
    "fo-integrator-skyhook": _WIDE,
    "fo-self-zero-skyhook": (Approximation("oustaloup", 24, (1e-2, 1e2), margins=BandMargins(3.0, 4.0, 4.0, 4.0)),
                             Approximation("oustaloup", 30, (1e-2, 1e2), margins=BandMargins(3.0, 5.0, 5.0, 4.0))),
}
#: Least relative error estimate of a converged deflection: where the two members agree closer than this, the
#: exact references above still differ from the finer one by up to 1.0e-5 (tpCsky), 8.9e-6 (tiCsky) and 9.3e-6
#: (tifCsky) — the approximants' remaining band limitation and the modal response's round-off — so the
#: difference alone would understate the error.
DEFLECTION_RELATIVE_FLOOR = 2e-5


@dataclass(frozen=True)
class ExactDiagnostics:
    """How the exact metrics were obtained, with error estimates."""

    rhp_zeros: int
    ride_quality_abs_error_pct_g: float
    deflection_abs_error_mm: float
    poles: tuple[complex, ...]


def _chi(vehicle: QuarterCar, controller, s: np.ndarray) -> np.ndarray:
    return vehicle.m * s ** 2 + vehicle.k_s + controller.exact_response_s(s) * s ** 2


def _chi_jw(vehicle: QuarterCar, controller, w: np.ndarray) -> np.ndarray:
    s = 1j * w
    return vehicle.m * s ** 2 + vehicle.k_s + controller.exact_freqresp(w) * s ** 2


def rhp_zero_count(vehicle: QuarterCar, controller, w_lo: float = 1e-6, w_hi: float = 1e6) -> int:
    """Zeros of χ(s) in Re s > 0 by the argument principle (module docstring)."""
    w = np.logspace(np.log10(w_lo), np.log10(w_hi), 3201)
    chi = ph = None
    for _ in range(12):
        chi = _chi_jw(vehicle, controller, w)
        ph = np.unwrap(np.angle(chi))
        big = np.nonzero(np.abs(np.diff(ph)) > np.pi / 8)[0]
        if big.size == 0:
            break       # chi and ph are those of the final grid
        mids = np.sqrt(w[big] * w[big + 1])
        w = np.sort(np.concatenate([w, mids]))
        chi = ph = None
    if chi is None:     # refined on the last pass: evaluate on the final grid
        chi = _chi_jw(vehicle, controller, w)
    if np.min(np.abs(chi)) < 1e-12 * vehicle.k_s:
        return 1   # a zero on the imaginary axis: not asymptotically stable
    if ph is None:
        ph = np.unwrap(np.angle(chi))
    delta = ph[-1] - ph[0]
    z = 1.0 - delta / np.pi
    return int(round(z))


def exact_n_mv(vehicle: QuarterCar, controller, psd_level: float, wb: str = "en12299_wb") -> float:
    """EN 12299 N_MV of the body vertical acceleration from the exact fractional response z̈_m/ż_r = k_s jω/χ(jω)
    on the uniform grid :data:`~railtune.comfort.en12299.N_MV_GRID_HZ` (χ² rule for the 5-s P95)."""
    f = N_MV_GRID_HZ[1:]
    w = 2 * np.pi * f
    G = psd_level * np.abs(vehicle.k_s * 1j * w / _chi_jw(vehicle, controller, w)) ** 2 \
        * np.abs(weighting_filter(wb).freqresp(w)[:, 0, 0]) ** 2
    return n_mv_from_psd(N_MV_GRID_HZ, z=np.concatenate([[0.0], G]))


#: Relative accuracy [-] of the exact ride quality: a panel whose 20- and 10-node values differ by more than its
#: share of it (on the variance, 2× this) is refined adaptively (:func:`railtune.lti.quadrature.refine_log_panels`).
#: A closed-loop pole damped a few per cent makes a resonance narrower than a panel, which both fixed rules can
#: miss alike: with 4 panels a decade alone the ride quality was 7.6 % off at ζ = 1.25 % and 5.3 % off at 0.74 %,
#: its estimate 60 times too small (an independent scipy.quad reference at 78 random points, 2026-12-24).
RIDE_QUALITY_RTOL = 1e-7


def ride_quality_from_response(h2, k_s: np.ndarray, m: np.ndarray, psd_level: float, f_lo: float = 1e-4,
                               f_hi: float = 1e4, panels_per_decade: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """(ride quality [%g], error bound [%g]) per point from ``h2(f, rows)`` = |z̈_m/ż_r|²(j2πf) (rows × f) for a
    white one-sided track-velocity PSD ``psd_level`` [m²/s² per Hz]: the single-point and batched exact paths.

    Composite Gauss–Legendre in log f on [f_lo, f_hi] (``panels_per_decade`` panels, 20 nodes each), each panel's
    error estimated by the difference to the 10-node rule on it; panels where that exceeds their share of
    :data:`RIDE_QUALITY_RTOL` are refined by halving until it does not. Beyond the band the asymptotic tails
    (|H| → ω below, k_s/(m ω) above), with a bound on their error from the deviation of |H|² from its asymptote
    at the band edges.
    """
    f20, w20 = gauss_legendre_log(f_lo, f_hi, 20, panels_per_decade)
    f10, w10 = gauss_legendre_log(f_lo, f_hi, 10, panels_per_decade)
    every = np.arange(k_s.size)
    H20, H10 = h2(f20, every), h2(f10, every)
    total = H20 @ w20
    err = np.abs(total - H10 @ w10)
    tail_hi = (k_s / m) ** 2 / (4 * np.pi ** 2 * f_hi)
    tail_lo = 4 * np.pi ** 2 * f_lo ** 3 / 3
    edge = h2(np.array([f_hi, f_lo]), every)
    dev_hi = np.abs(edge[:, 0] / ((k_s / m) ** 2 / (2 * np.pi * f_hi) ** 2) - 1.0)
    dev_lo = np.abs(edge[:, 1] / (2 * np.pi * f_lo) ** 2 - 1.0)
    # per panel: points whose panels disagree beyond their share are refined there (the others keep their
    # values bit for bit)
    panels20 = (H20 * w20).reshape(k_s.size, -1, 20).sum(axis=2)
    diff = np.abs(panels20 - (H10 * w10).reshape(k_s.size, -1, 10).sum(axis=2))
    npan = panels20.shape[1]
    tol = 2.0 * RIDE_QUALITY_RTOL * (total + tail_hi + tail_lo)
    bad = diff > (tol / npan)[:, None]
    edges = log_panel_edges(f_lo, f_hi, panels_per_decade)
    for i in np.nonzero(bad.any(axis=1))[0]:
        sel = bad[i]
        refined, refined_err = refine_log_panels(functools.partial(_row_response, h2, np.array([i])), edges[:-1][sel],
                                                 edges[1:][sel], panels20[i, sel], tol[i] * float(sel.sum()) / npan, 20)
        total[i] = float(panels20[i, ~sel].sum()) + refined
        err[i] = float(diff[i, ~sel].sum()) + refined_err
    var = psd_level * (total + tail_hi + tail_lo)
    var_err = psd_level * (err + dev_hi * tail_hi + dev_lo * tail_lo)
    sigma = np.sqrt(var)
    return to_pct_g(sigma), to_pct_g(var_err / (2 * sigma))


def _row_response(h2, rows: np.ndarray, f: np.ndarray) -> np.ndarray:
    return h2(f, rows)[0]


def exact_ride_quality(vehicle: QuarterCar, controller, psd_level: float, f_lo: float = 1e-4,
                       f_hi: float = 1e4, panels_per_decade: int = 4) -> tuple[float, float]:
    """(ride quality [%g], error bound [%g]) of one design point (:func:`ride_quality_from_response`)."""
    k, m = vehicle.k_s, vehicle.m

    def h2(f: np.ndarray, rows: np.ndarray) -> np.ndarray:
        w = 2 * np.pi * np.asarray(f, float)
        return np.abs(k * 1j * w / _chi_jw(vehicle, controller, w))[None, :] ** 2

    rq, err = ride_quality_from_response(h2, np.array([k]), np.array([m]), psd_level, f_lo, f_hi, panels_per_decade)
    return float(rq[0]), float(err[0])


def _with_approx(controller, approx: Approximation):
    return dataclasses.replace(controller, approx=approx)


def converged_deflection(vehicle: QuarterCar, controller, gradient: GradientProfile,
                         error_estimate: bool = True) -> tuple[float, float, object, tuple[float, ...]]:
    """(max deflection [mm], error estimate [mm] (nan if not asked), approximant closed loop, lobes [mm])."""
    tk, uk = gradient.velocity_knots()
    vals = []
    lobes: tuple[float, ...] = ()
    loop = None
    sequence = DEFLECTION_SEQUENCES[controller.name]
    # without the error estimate (optimisers) only the finest member is evaluated: the value an optimiser
    # constrains is then the value reported for its optimum, which is re-assessed with the estimate
    for approx in (sequence if error_estimate else sequence[-1:]):
        loop = vehicle.close(_with_approx(controller, approx))
        try:    # peak_abs_output checks stability from the loop's poles itself: no second eigendecomposition here
            res = peak_abs_output(loop.select(outputs="deflection"), tk, uk, 0)
        except ParameterError as err:
            if err.name != "sys":
                raise
            raise ParameterError("approximant", approx, "a stable approximant of a stable exact loop") from None
        vals.append(res.peak * 1e3)
        lobes = tuple(v * 1e3 for v in res.lobes)
    return vals[-1], (deflection_error_estimate(vals[-2], vals[-1]) if error_estimate else float("nan")), loop, lobes


def deflection_error_estimate(coarse_mm, fine_mm):
    """Error estimate [mm] of the finer member of a deflection sequence: the difference to the coarser one,
    at least :data:`DEFLECTION_RELATIVE_FLOOR` of the value (scalars or arrays)."""
    return np.maximum(np.abs(np.subtract(fine_mm, coarse_mm)), DEFLECTION_RELATIVE_FLOOR * np.abs(fine_mm))


def grows_without_bound(low_frequency_exponent: float | np.ndarray) -> np.ndarray:
    """Whether the gradient-entry deflection of a loop with K(s) ∝ s^β as s → 0 grows without bound: β < −1
    (:func:`deflection_unbounded`; the side view's suspensions carry the same H_def ∝ s^(1 + β) at s → 0)."""
    return np.less(1.0 + np.asarray(low_frequency_exponent, float), 0.0)


def deflection_unbounded(vehicle: QuarterCar, controller) -> bool:
    """True when the deflection after the gradient entry grows without bound.

    The input is a ramp of track velocity held at a constant: the deflection settles iff H_def(s) =
    (m + K(s)) s/χ(s) stays bounded as s → 0 (final value theorem). With K(s) ∝ s^β there (χ(0) = k_s), H_def ∝
    s^(1 + β): unbounded iff β < −1 — tpCsky with n < 1, growing like t^(1/n − 1), however slowly (n = 0.976
    grows like t^0.024). A controller without ``low_frequency_exponent`` is judged from |H_def(jω)| still
    growing over 1e-12…1e-8 rad/s, which misses such slow growth.
    """
    beta = getattr(controller, "low_frequency_exponent", None)
    if beta is not None:
        return bool(grows_without_bound(beta))
    w = np.array([1e-12, 1e-10, 1e-8])
    s = 1j * w
    h = np.abs((vehicle.m + controller.exact_freqresp(w)) * s / _chi_jw(vehicle, controller, w))
    return bool(h[0] > 1.5 * h[2] and h[0] > h[1] > h[2])


def newton_zeros(chi, guesses: np.ndarray, tol: float = 1e-10, converged=None, keep=None) -> np.ndarray:
    """Zeros of an analytic ``chi`` (a vectorised function of complex s) reached by Newton's method (central-
    difference derivative) from the upper-half-plane ``guesses``: a start counts when its steps shrink below
    ``tol`` (relative), ``converged(s)`` holds (e.g. a residual test), it stayed within half its own size of the
    start and ``keep(s)`` holds; duplicates are dropped and conjugates added after each zero."""
    found: list[complex] = []
    for s0 in guesses:
        if s0.imag < 0:
            continue
        s = complex(s0)
        ok = False
        for _ in range(60):
            f = chi(np.array([s]))[0]
            h = 1e-7 * max(1.0, abs(s))
            pair = chi(np.array([s + h, s - h]))
            df = (pair[0] - pair[1]) / (2 * h)
            if df == 0 or not np.isfinite(df):
                break
            step = f / df
            s = s - step
            if abs(step) < tol * max(1.0, abs(s)):
                ok = converged is None or converged(s)
                break
        if ok and abs(s - s0) < 0.5 * max(1.0, abs(s0)) and (keep is None or keep(s)) and \
                not any(abs(s - q) < 1e-6 * max(1, abs(q)) for q in found):
            found.append(s)
    out = []
    for s in found:
        out.append(s)
        if abs(s.imag) > 1e-9:
            out.append(s.conjugate())
    return np.array(out, complex)


def exact_poles(vehicle: QuarterCar, controller, guesses: np.ndarray, tol: float = 1e-10) -> np.ndarray:
    """Zeros of χ(s) on the principal sheet reached by Newton's method from ``guesses`` (deduplicated)."""
    def chi(s: np.ndarray) -> np.ndarray:
        return _chi(vehicle, controller, s)

    return newton_zeros(chi, guesses, tol, converged=lambda s: abs(chi(np.array([s]))[0]) < 1e-8 * vehicle.k_s)


def assess_exact(vehicle: QuarterCar, controller, gradient: GradientProfile, irregularity: VerticalIrregularity,
                 only: frozenset[str] | None = None):
    """The four metrics of an exact fractional design point, with :class:`ExactDiagnostics`.

    ``only`` restricts the work to the named metrics (others ``None``); the deflection error estimate (a
    second, coarser approximant) is then skipped too — for optimisers, which re-check the optimum fully.
    """
    want = only or frozenset({"ride_quality_pct_g", "max_deflection_mm", "min_damping_pct", "sensitivity_peak"})
    if controller.alpha >= 2.0:
        # χ = m s² + k_s + K s² must stay finite at s = 0 and ~ m s² at infinity for the argument principle
        raise ParameterError("n", controller.n, "n > 0.5 (integration order 1/n < 2) for exact evaluation")
    z = rhp_zero_count(vehicle, controller)
    if z != 0:
        return UNSTABLE, ExactDiagnostics(z, float("nan"), float("nan"), ())
    rq = rq_err = defl = defl_err = zeta = ms = nmv = None
    poles = np.zeros(0, complex)
    if "ride_quality_pct_g" in want:
        rq, rq_err = exact_ride_quality(vehicle, controller, irregularity.velocity_psd_level)
    if "n_mv" in want:
        nmv = exact_n_mv(vehicle, controller, irregularity.velocity_psd_level)
    lobes = None
    loop = None
    if {"max_deflection_mm", "deflection_lobes_mm"} & want:
        if deflection_unbounded(vehicle, controller):
            # the response to the gradient's step in track velocity grows like t^(1/n − 1): no peak to find
            defl, lobes = float("inf"), (float("inf"),)
        else:
            defl, defl_err, loop, lobes = converged_deflection(vehicle, controller, gradient,
                                                               error_estimate=only is None)
    if "min_damping_pct" in want:
        if loop is None:    # Newton's starting points only: the first member, stable or not
            loop = vehicle.close(_with_approx(controller, DEFLECTION_SEQUENCES[controller.name][0]))
        approx_poles = loop.poles()
        # candidate closed-loop poles: the oscillatory ones (real approximant poles picture the branch cut)
        cands = approx_poles[np.abs(approx_poles.imag) > 1e-3 * np.abs(approx_poles)]
        poles = exact_poles(vehicle, controller, cands)
        zeta = 100.0 * float(np.min(-poles.real / np.abs(poles))) if poles.size else None
    w = np.logspace(-4, 4, 4001)
    if "sensitivity_peak" in want:
        ms = response_peak(vehicle.sensitivity(controller), w, limits=(1.0, 1.0))[0]
    loop_keys = vertical_loop_metrics(vehicle, controller, w, want)
    nan = float("nan")
    diag = ExactDiagnostics(z, nan if rq_err is None else rq_err, nan if defl_err is None else defl_err, tuple(poles))
    return QuarterCarMetrics(rq, defl, zeta, ms, True, lobes, nmv, **loop_keys), diag


def exact_time_history(vehicle: QuarterCar, controller, gradient: GradientProfile, t: np.ndarray,
                       output: str = "deflection") -> np.ndarray:
    """Output history for the gradient input from the finest approximant of the converged sequence.

    The same approximant the exact max deflection is read from (its difference to the previous one in the
    sequence is the stated error); exact at the sample times for that rational system (first-order hold).
    """
    from railtune.lti import pwl_response

    loop = vehicle.close(_with_approx(controller, DEFLECTION_SEQUENCES[controller.name][-1]))
    tk, uk = gradient.velocity_knots()
    return pwl_response(loop.select(outputs=output), tk, uk, np.asarray(t, float))[0][:, 0]
