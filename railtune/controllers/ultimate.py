"""Ultimate gain and period of a SISO plant under proportional feedback (Ziegler–Nichols, paper §4.1).

k_u is the lowest positive gain k at which the closed loop 1 + k G(s) = 0 loses stability; T_u = 2π/ω_u
is the period of the sustained oscillation, ω_u the −180° phase crossover where |k_u G(jω_u)| = 1.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from railtune.errors import ParameterError, ParameterTypeError, RailtuneError
from railtune.lti.freqresp import default_omega
from railtune.lti.margins import all_crossovers
from railtune.lti.plant import as_siso_plant
from railtune.lti.statespace import StateSpace

__all__ = ["UltimateGain", "ultimate_gain", "closed_loop_poles"]


class UltimateGain(NamedTuple):
    """(k_u, T_u): ultimate gain [-] and ultimate period [s]; unpacks as ``k_u, T_u = ...``."""

    k_u: float
    T_u: float

    @property
    def omega_u(self) -> float:
        """Oscillation frequency 2π/T_u [rad/s] (0 for a loss of stability through s = 0)."""
        return 2.0 * np.pi / self.T_u if np.isfinite(self.T_u) else 0.0


def _as_plant(plant: Any) -> tuple[StateSpace, Any, np.ndarray]:
    """(realisation, G(jω), grid roots) of any plant :func:`railtune.lti.plant.as_siso_plant` accepts."""
    try:
        sp = as_siso_plant(plant)
    except ParameterTypeError:
        raise ParameterError("plant", type(plant).__name__,
                             "a SISO StateSpace or a (zeros, poles, gain) tuple") from None
    if sp.ss is None:
        raise ParameterError("plant", sp.label, "a plant with a model (the ultimate gain needs closed-loop poles)")
    return sp.ss, sp.response, sp.roots()


def closed_loop_poles(plant: StateSpace, k: float) -> np.ndarray:
    """Poles of the loop u = −k y around the SISO ``plant``: eig(A − B k (1 + k D)⁻¹ C)."""
    d = 1.0 + k * plant.D[0, 0]
    if d == 0.0:
        raise ParameterError("k", k, "a gain with 1 + k D != 0 (well-posed loop)")
    return np.linalg.eigvals(plant.A - (k / d) * plant.B @ plant.C)


def ultimate_gain(plant: Any, omega: np.ndarray | None = None, verify: bool = True) -> UltimateGain:
    """(k_u, T_u) of a stable SISO ``plant`` (any form of :func:`railtune.lti.plant.as_siso_plant`) under u = −k y.

    Candidates are the phase crossovers of G (G(jω) real and negative, refined by Brent's method on the
    exact response) with k = 1/|G(jω)|, and ω = 0 when G(0) < 0 (k = −1/G(0), T_u = inf); k_u is the
    smallest. With ``verify`` the closed-loop poles are checked to be stable at 0.999 k_u and unstable at
    1.001 k_u (raises :class:`RailtuneError` otherwise, e.g. if the grid missed a crossover).
    """
    ss, resp, roots = _as_plant(plant)
    if not ss.is_stable():
        raise ParameterError("plant", "unstable open loop", "a stable plant (k_u is defined from k = 0 up)")
    w = default_omega(roots, points_per_decade=400) if omega is None else np.asarray(omega, float)
    phase, _ = all_crossovers(resp, w)
    cands = [(1.0 / abs(resp(np.array([x]))[0]), 2.0 * np.pi / x) for x in phase]
    g0 = float(ss.dcgain()[0, 0].real) if abs(np.linalg.det(ss.A)) > 0 else np.inf
    if np.isfinite(g0) and g0 < 0.0:
        cands.append((-1.0 / g0, float("inf")))
    if not cands:
        return UltimateGain(float("inf"), float("nan"))
    k_u, T_u = min(cands)
    if verify:
        below = closed_loop_poles(ss, 0.999 * k_u).real.max()
        above = closed_loop_poles(ss, 1.001 * k_u).real.max()
        if not (below < 0.0 < above):
            raise RailtuneError(f"ultimate_gain: closed-loop poles disagree with k_u={k_u:.6g} "
                                f"(max Re at 0.999 k_u: {below:.3g}, at 1.001 k_u: {above:.3g})")
    return UltimateGain(float(k_u), float(T_u))
