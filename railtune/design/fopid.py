"""Fractional-order PID (PI^λ D^μ) tilt controller and its constrained design — beyond tilt-pid-2017.

    K(s) = kp [1 + s^(−λ)/ti + td s^μ · N/(s + N)],

the PID of eq. (10) with the integrator and differentiator orders λ, μ free (λ = μ = 1 gives eq. (10)
exactly, derivative filter corner N = 1000 rad/s). Both operators are realised with Oustaloup's recursive
approximation (:func:`railtune.fractional.oustaloup`) of explicit ``order`` (pole/zero pairs) on an
explicit band [``omega_b``, ``omega_h``] rad/s:

* s^(−λ) = s^(−1) · s^(1−λ): the integer integrator is kept exact (``keep_integer_part``) so that the
  steady-curve effective cant deficiency is still driven to zero (the integral action of §4), and only
  the fractional remainder s^(1−λ) is approximated;
* s^μ = s^⌊μ⌋ · s^(μ−⌊μ⌋), the remainder approximated, then the first-order filter N/(s + N).

The design (:func:`fopid_problem`, :func:`solve_fopid`) minimises P_CT (standing) under the CF7 or CF8
constraints of Table 3 on the same evaluation as the PID designs (:mod:`railtune.design.tilt`):
rqd ≤ 7.5 % (exact spectral convention), ‖S‖∞ ≤ 2, and for CF8 ‖W_δ T‖∞ ≤ 1. Since the family contains
the PID (λ = μ = 1), the multi-start includes the re-optimised PID as a start, so the FO-PID optimum can
only be better or equal; :func:`compare_fopid_pid` reports whether it lowers P_CT at equal degradation
and robust-stability bounds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from railtune.design.multistart import Constraint
from railtune.design.quarter_car import Variable
from railtune.errors import ParameterError, check_in_range, check_int, check_positive, check_real
from railtune.fractional.oustaloup import oustaloup
from railtune.fractional.zpk import Zpk
from railtune.lti.statespace import StateSpace, parallel

if TYPE_CHECKING:
    from railtune.design.tilt import TiltDesignProblem, TiltDesignResult

__all__ = ["FOPID", "FOPID_PARAMS", "FOPID_VARIABLES", "fopid_from_params", "fopid_reference_point",
           "fopid_problem", "solve_fopid", "compare_fopid_pid"]

#: Parameters of the ``"fopid"`` family (kp, ti [s^λ], td [s^μ], λ, μ, N [rad/s], band [rad/s], order).
FOPID_PARAMS: tuple[str, ...] = ("kp", "ti", "td", "lam", "mu", "N", "omega_b", "omega_h", "order")

#: Default FO-PID design variables: the PID bounds of :data:`railtune.design.tilt.PID_VARIABLES` and
#: λ ∈ [0.5, 1.5], μ ∈ [0.2, 1.5].
FOPID_VARIABLES: tuple[Variable, ...] = (Variable("kp", 1e-3, 1.0), Variable("ti", 1e-3, 5.0),
                                         Variable("td", 1e-3, 2.0), Variable("lam", 0.5, 1.5),
                                         Variable("mu", 0.2, 1.5))


@dataclass(frozen=True)
class FOPID:
    """K(s) = kp [1 + s^(−λ)/ti + td s^μ N/(s + N)] with Oustaloup approximants (module docstring).

    Parameters
    ----------
    kp : proportional gain, finite.
    ti : integral "time" [s^λ], > 0.
    td : derivative "time" [s^μ], >= 0.
    lam : integrator order λ, in (0, 2).
    mu : differentiator order μ, in [0, 2).
    N : derivative filter corner [rad/s], > 0 (1000 as eq. (10)).
    omega_b, omega_h : Oustaloup band [rad/s], 0 < ω_b < ω_h (default 1e-3 … 1e3, centred on the tilt
        crossover region 0.5–5 rad/s with three decades either side).
    order : Oustaloup pole/zero pairs per operator, >= 1 (default 7: about one pair per 0.86 decade).
    """

    kp: float
    ti: float
    td: float
    lam: float = 1.0
    mu: float = 1.0
    N: float = 1000.0
    omega_b: float = 1e-3
    omega_h: float = 1e3
    order: int = 7
    _parts: tuple[Zpk, Zpk] = field(init=False, repr=False, compare=False)
    sign_convention = "K"

    def __post_init__(self) -> None:
        object.__setattr__(self, "kp", check_real("kp", self.kp))
        object.__setattr__(self, "ti", check_positive("ti", self.ti))
        td = check_real("td", self.td)
        if td < 0.0:
            raise ParameterError("td", td, "a finite number >= 0")
        object.__setattr__(self, "td", td)
        object.__setattr__(self, "lam", check_in_range("lam", self.lam, 0.0, 2.0, low_open=True, high_open=True))
        object.__setattr__(self, "mu", check_in_range("mu", self.mu, 0.0, 2.0, high_open=True))
        object.__setattr__(self, "N", check_positive("N", self.N, "rad/s"))
        object.__setattr__(self, "omega_b", check_positive("omega_b", self.omega_b, "rad/s"))
        object.__setattr__(self, "omega_h", check_real("omega_h", self.omega_h))
        if not self.omega_h > self.omega_b:
            raise ParameterError("omega_h", self.omega_h, f"a number > omega_b = {self.omega_b:g} rad/s")
        object.__setattr__(self, "order", check_int("order", self.order, 1))
        integ = oustaloup(-self.lam, self.omega_b, self.omega_h, self.order, keep_integer_part=True)
        deriv = oustaloup(self.mu, self.omega_b, self.omega_h, self.order, keep_integer_part=True)
        deriv = deriv * Zpk(np.zeros(0), np.array([-self.N]), self.N)
        if deriv.zeros.size > deriv.poles.size:
            raise ParameterError("mu", self.mu, "an order < 2 (the filtered differentiator must be proper)")
        object.__setattr__(self, "_parts", (integ, deriv))

    # ------------------------------------------------------------------ representations
    @property
    def integrator(self) -> Zpk:
        """Approximant of s^(−λ) (exact s^(−1) times Oustaloup of s^(1−λ))."""
        return self._parts[0]

    @property
    def differentiator(self) -> Zpk:
        """Approximant of s^μ times the filter N/(s + N)."""
        return self._parts[1]

    def freqresp(self, omega: np.ndarray) -> np.ndarray:
        """K(jω) of the rational approximant [1-D complex]."""
        w = np.asarray(omega, float)
        integ, deriv = self._parts
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.kp * (1.0 + integ.freqresp(w) / self.ti + self.td * deriv.freqresp(w))

    def exact_freqresp(self, omega: np.ndarray) -> np.ndarray:
        """K(jω) of the exact fractional operators (for checking the approximation)."""
        s = 1j * np.asarray(omega, float)
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.kp * (1.0 + s ** (-self.lam) / self.ti + self.td * s ** self.mu * self.N / (s + self.N))

    def state_space(self) -> StateSpace:
        """Parallel realisation kp + (kp/ti) I(s) + kp td D(s), input ``e``, output ``u``."""
        integ, deriv = self._parts
        parts = [StateSpace.gain(self.kp, inputs=("e",), outputs=("u",)),
                 (integ * (self.kp / self.ti)).to_ss(input="e", output="u")]
        if self.td > 0.0:
            parts.append((deriv * (self.kp * self.td)).to_ss(input="e", output="u"))
        out = parts[0]
        for p in parts[1:]:
            out = parallel(out, p)
        return out


def fopid_from_params(p: Mapping[str, float]) -> FOPID:
    """Builder of the ``"fopid"`` family for :class:`railtune.design.tilt.TiltDesignProblem`."""
    kw: dict[str, Any] = {k: float(v) for k, v in p.items() if k != "order"}
    if "order" in p:
        kw["order"] = int(round(float(p["order"])))
    missing = [k for k in ("kp", "ti", "td") if k not in kw]
    if missing:
        raise ParameterError("variables", sorted(p), "kp, ti and td among the FO-PID parameters")
    return FOPID(**kw)


def fopid_reference_point(problem: TiltDesignProblem) -> np.ndarray:
    """x0 of the multi-start box for an FO-PID problem: the Z-N original PID gains with λ = μ = 1."""
    from railtune.design.tilt import zn_start

    zn = zn_start(problem.plant if problem.plant is not None else problem.evaluator().plant)
    ref = {"kp": zn.kp, "ti": zn.ti, "td": zn.td, "lam": 1.0, "mu": 1.0, "N": zn.N}
    return np.array([ref[v.target] / v.scale for v in problem.variables])


def fopid_problem(cf: str = "CF7", rqd_limit: float = 7.5, order: int = 7, omega_b: float = 1e-3,
                  omega_h: float = 1e3, **kwargs: Any) -> TiltDesignProblem:
    """FO-PID design under the CF7 or CF8 constraints (Table 3): minimise P_CT (standing) s.t.
    rqd ≤ ``rqd_limit`` %, ‖S‖∞ ≤ 2 (and ‖W_δ T‖∞ ≤ 1 for CF8)."""
    from railtune.design.tilt import TiltDesignProblem

    if cf not in ("CF7", "CF8"):
        raise ParameterError("cf", cf, "CF7 or CF8")
    cons = [Constraint("ride_quality_degradation_pct", upper=float(rqd_limit)),
            Constraint("sensitivity_peak", upper=2.0)]
    if cf == "CF8":
        cons.append(Constraint("robust_stability_peak", upper=1.0))
    fixed = {"N": 1000.0, "omega_b": float(omega_b), "omega_h": float(omega_h), "order": float(order)}
    return TiltDesignProblem(objective="pct_standing", constraints=tuple(cons), controller_family="fopid",
                             variables=kwargs.pop("variables", FOPID_VARIABLES), fixed=fixed,
                             name=kwargs.pop("name", f"FO-PID {cf}"), **kwargs)


def solve_fopid(cf: str = "CF7", pid_params: Mapping[str, float] | None = None, n_starts: int = 4, seed: int = 0,
                quick: bool = False, rqd_limit: float = 7.5, map_fn: Any = None, **problem_kw: Any) -> TiltDesignResult:
    """Solve :func:`fopid_problem`. Starts: the PID optimum ``pid_params`` (kp, ti, td) with λ = μ = 1 when
    given, then seeded draws around it (×[0.7, 1.3] on the gains, λ, μ uniform in [0.7, 1.3]) clipped to
    the bounds — the paper's box [0.01 x0, 2 x0] is too wide for the sharply constrained CF7/CF8 region."""
    pb = fopid_problem(cf, rqd_limit=rqd_limit, **problem_kw)
    rng = np.random.default_rng(seed)
    lo = np.array([v.low for v in pb.variables])
    hi = np.array([v.high for v in pb.variables])
    if pid_params is not None:
        base = np.array([float(pid_params["kp"]), float(pid_params["ti"]), float(pid_params["td"]), 1.0, 1.0])
    else:
        base = pb.reference_x()
    n = min(n_starts, 2) if quick else n_starts
    starts = [np.clip(base, lo, hi)]
    draws = 0
    while len(starts) < n and draws < 50 * n:
        draws += 1
        x = np.clip(base * rng.uniform(0.7, 1.3, base.size), lo, hi)
        if pb._evaluate(x, ()) is not None:
            starts.append(x)
    return pb.solve(starts=np.array(starts), seed=seed, quick=quick, map_fn=map_fn)


def compare_fopid_pid(fo: TiltDesignResult, pid: TiltDesignResult) -> dict[str, Any]:
    """Side-by-side outcome: P_CT, rqd, ‖S‖∞, ‖W_δ T‖∞ of the best FO-PID and PID designs under the same
    constraints, and whether the FO-PID lowers P_CT (by more than 0.01 points) at equal bounds."""
    out: dict[str, Any] = {}
    for label, res in (("fopid", fo), ("pid", pid)):
        m = None if res.best is None else res.problem.metrics(res.best.x)
        out[label] = {"params": res.params, "metrics": m}
    fo_m, pid_m = out["fopid"]["metrics"], out["pid"]["metrics"]
    if fo_m is not None and pid_m is not None:
        d = fo_m["pct_standing"] - pid_m["pct_standing"]
        out["delta_pct_standing"] = d
        out["fopid_lowers_pct"] = bool(d < -0.01)
        out["relative_change"] = d / pid_m["pct_standing"]
    else:
        out["delta_pct_standing"] = math.nan
        out["fopid_lowers_pct"] = False
        out["relative_change"] = math.nan
    return out
