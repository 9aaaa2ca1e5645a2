"""What a fixed-point controller's rounding noise does to ride quality (issue 17, item 3: the noise in the budget).

:func:`railtune.implementation.fixedarith.fixed_point` bounds the rounding error on the command and gives its
r.m.s. under the standard model (each stored value rounded, uniform over one LSB, independent: Oppenheim &
Schafer, *Discrete-Time Signal Processing*, 3rd ed., §6.9). Here that noise drives the sampled-data loop:
every source, white with its LSB²/12, through its path of sections to the command, adds to the held command;
the body acceleration's time-averaged variance follows exactly (discrete Lyapunov at the instants, Gauss–Legendre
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

from railtune._scipy_lazy import matrix_balance, solve_discrete_lyapunov, sos2zpk
from railtune.comfort.ride_quality import to_pct_g
from railtune.implementation.digital import DigitalController
from railtune.implementation.fixedarith import FixedPointController
from railtune.implementation.sampled import SampledLoop, gauss_legendre_01, ride_variance, sampled_loop
from railtune.lti.statespace import StateSpace
from railtune.lti.timeresp import zoh_matrices
from railtune.track import VerticalIrregularity

__all__ = ["roundoff_variance", "fixed_point_ride_quality"]


def roundoff_variance(loop: SampledLoop, sources: list[tuple[float, np.ndarray]], order: int = 24) -> float:
    """The time-averaged variance of the body acceleration [(m/s²)²] from a fixed-point controller's rounding
    noise (:meth:`railtune.implementation.fixedarith.FixedPointController.noise_sources`: independent white
    sources, each through its sections to the command): the loop at the instants augmented with the sources'
    paths, u_k = F ξ_k + d_k, d the summed path outputs, its steady covariance from a discrete Lyapunov equation,
    then averaged over the hold interval as the track's part. Independent of the track's noise, so the two
    variances add."""
    T, n, N = loop.T, loop.n, loop.Abig.shape[0]
    paths = [StateSpace.from_zpk(*sos2zpk(sos)) for _, sos in sources]
    var = np.array([v for v, _ in sources])
    ne = sum(P.nstates for P in paths)
    gam = np.zeros(N)                          # where the command enters ξ: the plant through Γ, the held u
    gam[:n], gam[n] = loop.Gam[:, 0], 1.0
    Ce, De = np.zeros(ne), np.array([float(P.D[0, 0]) for P in paths])
    Ae, Be = np.zeros((ne, ne)), np.zeros((ne, len(paths)))
    k = 0
    for j, P in enumerate(paths):
        m = P.nstates
        Ae[k:k + m, k:k + m], Be[k:k + m, j], Ce[k:k + m] = P.A, P.B[:, 0], P.C[0]
        k += m
    A = np.zeros((N + ne, N + ne))
    A[:N, :N], A[:N, N:], A[N:, N:] = loop.Abig, np.outer(gam, Ce), Ae
    B = np.vstack([np.outer(gam, De), Be])
    Ab, (t, _) = matrix_balance(A, permute=False, separate=True)
    G = (B * var) @ B.T
    Sigma = t[:, None] * solve_discrete_lyapunov(Ab, G / np.outer(t, t), method="bilinear") * t[None, :]
    Fx = np.concatenate([loop.F, Ce])          # u_k = Fx ξ'_k + De e_k
    d_var = float(np.sum(De * De * var))
    cz, dz = loop.Cz[0], float(loop.Dzu[0, 0])
    x, w = gauss_legendre_01(order)
    total = 0.0
    for xi, wi in zip(x, w):
        E, Gt = zoh_matrices(loop.A, loop.Bu, xi * T)
        g = float(cz @ Gt[:, 0] + dz)
        M = g * Fx
        M[:n] += cz @ E
        total += wi * (M @ Sigma @ M + g * g * d_var)
    return float(total)


def fixed_point_ride_quality(vehicle: Any, controller: Any, digital: DigitalController, fixed: FixedPointController,
                             delay: int = 0, irregularity: VerticalIrregularity | None = None,
                             order: int = 24) -> dict[str, Any]:
    """Ride quality [%g] of ``controller`` run as the fixed-point ``fixed`` (made from ``digital``) on a vertical
    ``vehicle``: ``ride_quality_pct_g`` with the rounding noise, ``ride_quality_quantised_pct_g`` without it (the
    quantised coefficients only), ``ride_quality_roundoff_pct_g`` the noise's part alone; ``stable`` False (and
    None values) when the quantised loop is unstable."""
    irregularity = VerticalIrregularity(speed=getattr(vehicle, "speed", 55.0)) if irregularity is None \
        else irregularity
    irregularity.require_white("the sampled-data ride quality")
    quantised = dataclasses.replace(digital, sos=fixed.sos, discrete=None)
    loop = sampled_loop(vehicle, controller, digital.fs, digital.method, delay, digital.prewarp_hz,
                        digital=quantised)
    keys = ("ride_quality_pct_g", "ride_quality_quantised_pct_g", "ride_quality_roundoff_pct_g")
    if not loop.stable():
        return {"stable": False, **dict.fromkeys(keys)}
    track = max(ride_variance(loop, irregularity.velocity_psd_level / 2.0, order), 0.0)
    noise = max(roundoff_variance(loop, fixed.noise_sources(), order), 0.0)
    values = (math.sqrt(track + noise), math.sqrt(track), math.sqrt(noise))
    return {"stable": True, **{k: to_pct_g(v) for k, v in zip(keys, values)}}
