"""What a fixed-point controller's rounding noise does to ride quality (issue 17, item 3: the noise in the budget).

:func:`railtune.implementation.fixedarith.fixed_point` bounds the rounding error on the command and gives its
r.m.s. under the standard model (each stored value rounded, uniform over one LSB, independent: Oppenheim &
Schafer, *Discrete-Time Signal Processing*, 3rd ed., §6.9). Here that noise drives the sampled-data loop:
the controller is realised as the sections the fixed-point code runs (:func:`section_cascade`), every rounding
point a white input of its LSB²/12 inside it, so the loop acts on the noise as on the running code's (an
integrating controller's rounding is corrected by the loop, not accumulated); the body acceleration's
time-averaged variance follows exactly (discrete Lyapunov at the instants, Gauss–Legendre
over the hold interval, as the track's part in :mod:`railtune.implementation.sampled`). The track and the
rounding are independent, so ride quality with the fixed-point controller is √(σ²_track + σ²_rounding), the
track's part computed with the quantised coefficients. Checked in the tests against the frequency-domain form
(the held command's aliases summed, the hold's tail in closed form) to 1e-9.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from railtune.comfort.ride_quality import to_pct_g
from railtune.errors import ParameterError
from railtune.implementation.digital import DigitalController
from railtune.implementation.digital_mimo import DigitalMatrix, FixedPointMatrix, fixed_point_matrix
from railtune.implementation.fixedarith import FixedPointController, fixed_point, node_variances
from railtune.implementation.harmonic import gauss_legendre_01
from railtune.implementation.sampled import (
    SampledLoop,
    hold_average,
    ride_variance,
    sampled_loop,
    steady_covariance,
    white_track,
)
from railtune.implementation.sampled_side_view import SampledSideView, floor_rms, sampled_side_view_loop
from railtune.lti.statespace import StateSpace
from railtune.lti.timeresp import zoh_matrices
from railtune.track import VerticalIrregularity

__all__ = ["section_cascade", "roundoff_variance", "fixed_point_ride_quality",
           "smallest_arithmetic_word", "side_view_roundoff_variance", "side_view_fixed_point_ride_quality",
           "matrix_cascade", "RoundingBlock", "smallest_side_view_arithmetic_word"]


def section_cascade(sos: np.ndarray) -> tuple[StateSpace, np.ndarray, np.ndarray]:
    """K(z) of the sections ``sos`` as the fixed-point code runs them (transposed direct form II in series:
    :mod:`railtune.implementation.fixedarith`), with its rounding points as inputs: (K, E, F) with
    x_c' = A x_c + B y + E e and K's output + F e, e = [input sample, then per section its output and two
    states] — each rounding where the stored value is made, the rounded output feeding its section's states."""
    sos = np.asarray(sos, float)
    S = sos.shape[0]
    nc, m = 2 * S, 1 + 3 * S
    width = nc + 1 + m                                   # linear forms over [x_c, y, e]

    def unit(k: int) -> np.ndarray:
        v = np.zeros(width)
        v[k] = 1.0
        return v

    v = unit(nc) + unit(nc + 1)                           # the sample, rounded
    rows = np.zeros((nc, width))
    for i, (b0, b1, b2, _, a1, a2) in enumerate(sos):
        e = nc + 2 + 3 * i
        out = b0 * v + unit(2 * i) + unit(e)              # out = b0 v + s1, rounded
        rows[2 * i] = b1 * v - a1 * out + unit(2 * i + 1) + unit(e + 1)
        rows[2 * i + 1] = b2 * v - a2 * out + unit(e + 2)
        v = out
    K = StateSpace(rows[:, :nc], rows[:, nc:nc + 1], v[None, :nc], np.array([[v[nc]]]))
    return K, rows[:, nc + 1:], v[nc + 1:]


def roundoff_variance(loop: SampledLoop, E: np.ndarray, F: np.ndarray, variances: np.ndarray,
                      order: int = 24) -> float:
    """The time-averaged variance of the body acceleration [(m/s²)²] from rounding noise inside the controller:
    ``loop`` built with the controller realised as :func:`section_cascade` (``realisation=``), independent white
    sources of ``variances`` entering its states through ``E`` and its output through ``F``. The sources are in
    the loop, so a controller's integrator is corrected by the loop as the running code's is. Steady covariance
    at the instants from a discrete Lyapunov equation, then averaged over the hold interval as the track's part;
    independent of the track's noise, so the two variances add."""
    n, N = loop.n, loop.Abig.shape[0]
    nc = E.shape[0]
    Ge = -np.asarray(F, float)                           # u = −(C_c x_c + D_c ỹ + F e)
    B = np.zeros((N, Ge.size))
    B[:n] = np.outer(loop.Gam[:, 0], Ge)                 # the command through the hold, and as the held u
    B[n] = Ge
    B[n + 1:n + 1 + nc] += E                             # the controller's states (ξ = [x, u_prev, x_c, …])
    Sigma = steady_covariance(loop.Abig, (B * variances) @ B.T)
    d_var = float(np.sum(Ge * Ge * variances))
    return hold_average(loop, Sigma, loop.F, order, lambda tau, g: g * g * d_var)


def fixed_point_ride_quality(vehicle: Any, controller: Any, digital: DigitalController, fixed: FixedPointController,
                             delay: int = 0, irregularity: VerticalIrregularity | None = None,
                             order: int = 24) -> dict[str, Any]:
    """Ride quality [%g] of ``controller`` run as the fixed-point ``fixed`` (made from ``digital``) on a vertical
    ``vehicle``: ``ride_quality_pct_g`` with the rounding noise, ``ride_quality_quantised_pct_g`` without it (the
    quantised coefficients only), ``ride_quality_roundoff_pct_g`` the noise's part alone; ``stable`` False (and
    None values) when the quantised loop is unstable."""
    irregularity = white_track(vehicle, irregularity)
    quantised = dataclasses.replace(digital, sos=fixed.sos, discrete=None)
    K, E, F = section_cascade(fixed.sos)
    loop = sampled_loop(vehicle, controller, digital.fs, digital.method, delay, digital.prewarp_hz,
                        digital=quantised, realisation=K)
    keys = ("ride_quality_pct_g", "ride_quality_quantised_pct_g", "ride_quality_roundoff_pct_g")
    if not loop.stable():
        return {"stable": False, **dict.fromkeys(keys)}
    track = ride_variance(loop, irregularity.velocity_psd_level / 2.0, order)
    noise = roundoff_variance(loop, E, F, node_variances(fixed), order)
    if not (track >= 0.0 and noise >= 0.0):             # a covariance: negative only if the solve failed
        raise ParameterError("word_bits", fixed.word_bits, "a controller whose sampled loop has a steady covariance",
                             f"the variances came out {track:.3g} and {noise:.3g}")
    values = (math.sqrt(track + noise), math.sqrt(track), math.sqrt(noise))
    return {"stable": True, **{k: to_pct_g(v) for k, v in zip(keys, values)}}


def smallest_arithmetic_word(vehicle: Any, controller: Any, digital: DigitalController, full_scale: float,
                             reference: float, tolerance: float = 0.01,
                             irregularity: VerticalIrregularity | None = None,
                             words: range = range(8, 33)) -> tuple[int | None, float | None]:
    """The smallest word of ``words`` whose fixed-point controller (:func:`railtune.implementation.fixedarith.
    fixed_point` for measurements |y| ≤ ``full_scale``) keeps the ride quality, rounding noise and quantised
    coefficients included, within ``tolerance`` (relative) of ``reference`` (the floating-point sampled value
    [%g]); with that ride quality. Words the arithmetic refuses (a pole quantised onto the unit circle, an
    accumulator overflow) or that leave the loop unstable are skipped; ``(None, None)`` when none qualifies."""
    for word in words:
        try:
            fixed = fixed_point(digital, word, full_scale)
        except ParameterError:
            continue
        m = fixed_point_ride_quality(vehicle, controller, digital, fixed, irregularity=irregularity)
        if m["stable"] and abs(m["ride_quality_pct_g"] / reference - 1.0) <= tolerance:
            return word, m["ride_quality_pct_g"]
    return None, None


#: One entry of a controller matrix realised for the rounding analysis: (output index, input index, E, F, the
#: rounding variances) of its :func:`section_cascade`; the entries' states follow one another in this order.
RoundingBlock = tuple[int, int, np.ndarray, np.ndarray, np.ndarray]


def matrix_cascade(fixed: FixedPointController | FixedPointMatrix, n_inputs: int = 2
                   ) -> tuple[StateSpace, list[RoundingBlock]]:
    """K(z) (outputs × inputs) as the fixed-point code runs it and its rounding blocks: a SISO ``fixed`` copied
    at each of ``n_inputs`` channels (one per bogie), or each entry of a :class:`FixedPointMatrix` — the entries'
    :func:`section_cascade` side by side, entry (i, j) reading y_j and adding into u_i."""
    if isinstance(fixed, FixedPointController):
        K1, E, F = section_cascade(fixed.sos)
        parts = [(i, i, K1, E, F, node_variances(fixed)) for i in range(n_inputs)]
        shape = (n_inputs, n_inputs)
    else:
        parts = [(i, j, *section_cascade(fp.sos), node_variances(fp))
                 for (i, j, _), fp in zip(fixed.matrix.entries, fixed.entries)]
        shape = fixed.matrix.shape
    nc = sum(K.nstates for _, _, K, _, _, _ in parts)
    A, B, C, D = np.zeros((nc, nc)), np.zeros((nc, shape[1])), np.zeros((shape[0], nc)), np.zeros(shape)
    at = 0
    for i, j, K, _, _, _ in parts:
        s = slice(at, at + K.nstates)
        A[s, s], B[s, j], C[i, s] = K.A, K.B[:, 0], K.C[0]
        D[i, j] += K.D[0, 0]
        at += K.nstates
    return StateSpace(A, B, C, D), [(i, j, E, F, v) for i, j, _, E, F, v in parts]


def side_view_roundoff_variance(loop: SampledSideView, E: np.ndarray | list[RoundingBlock],
                                F: np.ndarray | None = None, variances: np.ndarray | None = None,
                                order: int = 24) -> np.ndarray:
    """The time-averaged variance of each floor acceleration of ``loop`` [(m/s²)²] (centre, front, rear, the
    bending part) from rounding noise inside the controller: ``E``, ``F`` and ``variances`` of one SISO copy at
    each bogie (each realised as :func:`section_cascade`, the copies' sources independent), or ``E`` the list of
    :func:`matrix_cascade`'s blocks (entries reading the same measurement share its rounding, as the code rounds it
    once per entry to the same format). The MIMO form of :func:`roundoff_variance` — steady covariance at the
    instants, then (1/T)∫₀ᵀ [M(τ) Σ M(τ)ᵀ + g(τ) D g(τ)ᵀ] dτ by Gauss–Legendre, M(τ) = C_z [e^{Aτ}, 0] + g(τ) F_loop,
    g(τ) = C_z Γ(τ) + D_z, D the held commands' own noise covariance."""
    blocks = E if isinstance(E, list) else [(i, i, E, F, variances) for i in range(2)]
    n, N, T = loop.A.shape[0], loop.Abig.shape[0], loop.T
    nu = loop.Bu.shape[1]
    columns, shared, count = [], {}, 0
    for _, j, Eb, _, _ in blocks:                        # source 0 of a cascade is its input sample's rounding
        m = Eb.shape[1]
        if j in shared:
            columns.append([shared[j], *range(count, count + m - 1)])
            count += m - 1
        else:
            shared[j] = count
            columns.append(list(range(count, count + m)))
            count += m
    Ge = np.zeros((nu, count))                           # u_i = −Σ_j (C_ij x_ij + D_ij ỹ_j + F_ij e_ij)
    B = np.zeros((N, count))
    var = np.zeros(count)
    at = n + nu                                          # ξ = [x, u_prev, the entries' states, …]
    for (i, _, Eb, Fb, vb), cols in zip(blocks, columns):
        Ge[i, cols] -= np.asarray(Fb, float)
        B[at:at + Eb.shape[0], cols] += Eb
        var[cols] = vb
        at += Eb.shape[0]
    B[:n] = loop.Gam @ Ge                                # the commands through the hold, and as the held u
    B[n:n + nu] = Ge
    Sigma = steady_covariance(loop.Abig, (B * var) @ B.T)
    D = (Ge * var) @ Ge.T
    x, w = gauss_legendre_01(order)
    total = np.zeros(loop.Cz.shape[0])
    for xq, wq in zip(x, w):
        Et, Gt = zoh_matrices(loop.A, loop.Bu, xq * T)
        g = loop.Cz @ Gt + loop.Dz
        M = g @ loop.F
        M[:, :n] += loop.Cz @ Et
        total += wq * (np.einsum("ri,ij,rj->r", M, Sigma, M) + np.einsum("ri,ij,rj->r", g, D, g))
    return total


def side_view_fixed_point_ride_quality(evaluator: Any, controller: Any, digital: DigitalController | DigitalMatrix,
                                       fixed: FixedPointController | FixedPointMatrix, delay: int = 0
                                       ) -> dict[str, Any]:
    """Ride quality [%g] at the body centre and over each bogie of ``controller`` run as the fixed-point ``fixed``
    (made from ``digital``): a SISO family at each bogie, or a controller matrix (modal skyhook) as
    :func:`~railtune.implementation.digital_mimo.fixed_point_matrix` — ``ride_quality{,_front,_rear}_pct_g``
    with the rounding noise, ``…_quantised_pct_g`` the quantised coefficients only, ``…_roundoff_pct_g`` the
    noise's part alone (the track's part by :func:`railtune.implementation.sampled_side_view.floor_rms`, delays
    exact); ``stable`` False (and None values) when the quantised loop is unstable."""
    if evaluator.scenario.rq_band is not None:
        raise ParameterError("rq_band", evaluator.scenario.rq_band, "no band for the fixed-point ride quality (the "
                             "sampled-data ride quality is unbounded: exact)")
    K, blocks = matrix_cascade(fixed)                  # the code's K(z) for both bogies, whatever its layout
    loop = sampled_side_view_loop(evaluator, controller, digital.fs, digital.method, delay, digital.prewarp_hz,
                                  realisation=K)
    names = [f"ride_quality{p}" for p in ("", "_front", "_rear")]
    if not loop.stable():
        return {"stable": False, **{f"{k}{s}_pct_g": None for k in names for s in ("", "_quantised", "_roundoff")}}
    track = floor_rms(loop, evaluator)[0][:3] ** 2
    noise = side_view_roundoff_variance(loop, blocks)[:3]
    if not (np.all(track >= 0.0) and np.all(noise >= 0.0)):
        raise ParameterError("word_bits", fixed.word_bits, "a controller whose sampled loop has a steady covariance",
                             f"the rounding variances came out {noise.tolist()}")
    out: dict[str, Any] = {"stable": True}
    for k, t, e in zip(names, track, noise):
        out[f"{k}_pct_g"], out[f"{k}_quantised_pct_g"] = to_pct_g(math.sqrt(t + e)), to_pct_g(math.sqrt(t))
        out[f"{k}_roundoff_pct_g"] = to_pct_g(math.sqrt(e))
    return out


def smallest_side_view_arithmetic_word(evaluator: Any, controller: Any, digital: DigitalController | DigitalMatrix,
                                       full_scale: float, reference: tuple[float, float, float],
                                       tolerance: float = 0.01, words: range = range(8, 33)
                                       ) -> tuple[int | None, dict[str, Any] | None]:
    """The side view's :func:`smallest_arithmetic_word`: the smallest word of ``words`` whose fixed-point
    controller (a SISO family at each bogie, or a controller matrix entry by entry, for measurements
    |y| ≤ ``full_scale``) keeps the ride quality at the centre and over both bogies, rounding noise and quantised
    coefficients included, within ``tolerance`` of ``reference`` (the floating-point sampled values [%g], in that
    order), with :func:`side_view_fixed_point_ride_quality`'s values; ``(None, None)`` when none qualifies."""
    realise = fixed_point_matrix if isinstance(digital, DigitalMatrix) else fixed_point
    keys = ("ride_quality_pct_g", "ride_quality_front_pct_g", "ride_quality_rear_pct_g")
    for word in words:
        try:
            fixed = realise(digital, word, full_scale)
        except ParameterError:
            continue
        m = side_view_fixed_point_ride_quality(evaluator, controller, digital, fixed)
        if m["stable"] and all(abs(m[k] / r - 1.0) <= tolerance for k, r in zip(keys, reference)):
            return word, m
    return None, None
