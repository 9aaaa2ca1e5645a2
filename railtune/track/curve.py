"""Deterministic curved track for the tilt studies: cant and curvature transitions as time signals.

tilt-pid-2017 §2.2, Table 2 and Figure 2: cant θ0 and curvature 1/R ramp *linearly* over each
transition (145 m at each end) to their steady values (6°, 1/1000 m⁻¹) and back. The split of the 1200 m
test track is not printed; the default 100 + 145 + 710 + 145 + 100 m follows
``shared/reference/tilt-vehicle-parameters.md`` (peaks and P_CT do not depend on it, r.m.s. deviations
do) and every length is a parameter.

Signals, with s = v t the distance travelled:

* θ0(t), 1/R(t): piecewise linear — exactly representable as knots for
  :func:`railtune.lti.pwl_response`;
* θ̇0(t), d(1/R)/dt: piecewise constant (± cant/curvature rate in the transitions). As knots each jump is
  a linear ramp of duration ``rate_ramp_s`` (default 1 µs) placed *just before* the transition starts
  or ends, so the rate is exact everywhere except inside those 1 µs ramps;
* θ̈0(t): a pair of impulses per transition. With sharp corners it is **left out** (held at zero): a
  linear model fed these impulses gives 80 %g spikes that no simulation in the paper shows.

Rounded corners (``corner_rounding_m`` = ℓ > 0, a length of track, τ = ℓ/v in time): the shape is the
linear one averaged over a moving window of τ seconds — the same transition times, no delay — so each
of the four corners becomes a parabolic blend over [c − τ/2, c + τ/2]: θ̇0 and d(1/R)/dt are continuous
and piecewise linear (exact as knots), θ̈0 is piecewise constant (±θ0max/(T τ) inside the blends, T the
transition time; its jumps ramp over ``rate_ramp_s``) and θ0, 1/R are quadratic inside the blends
(``BLEND_SUBKNOTS`` knots per blend: linear-interpolation error ≤ (τ/K)²/(8Tτ) of the steady value,
1.2e-4 at τ = 0.5 s, K = 16). With the θ̈0 terms of eqs. (A1)–(A4) kept this is what the tilt study
uses (ℓ = 29 m, τ = 0.5 s at 58 m/s, identified; see the tilt-pid-2017 study notes): a real transition
has no infinite cant acceleration, and the inertial kick of the body at each corner is what separates
fast from slow tilt controllers in Table 5.

Cant-deficiency acceleration (linearised, as in eq. (8)): a_cd = v²/R − g θ0; at 58 m/s and the
defaults a_cd = 2.337 m/s² (23.8 %g) and the transition lasts 145/58 = 2.50 s. With a tilt compensation
c (0.6 in the paper, §3) the *ideal* passenger acceleration is (1 − c) a_cd(t) (9.53 %g on the steady
curve) and the ideal absolute body roll is θ0 + c a_cd/g, i.e. an ideal roll rate θ̇0 + c ȧ_cd/g
(5.68 °/s in the transitions).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from railtune.errors import ParameterError, check_in_range, check_positive
from railtune.params import param, validate_fields
from railtune.track.limits import MAX_SPEED_M_S, MIN_SPEED_M_S

__all__ = ["CurveProfile", "CURVE_SIGNALS"]

#: The most time steps a curving run may take (memory: a few arrays of this length per output).
MAX_SAMPLES = 2_000_000

#: Track signals a :class:`CurveProfile` provides (names as in the tilt model's input vector, eq. (4)).
CURVE_SIGNALS = ("inv_R", "inv_R_dot", "theta0", "theta0_dot", "theta0_ddot")
#: Other end-view inputs that a curve holds at zero (tilt command and lateral irregularity).
_ZERO_SIGNALS = ("delta_ti", "y0", "y0_dot")
#: Knots per corner blend for the (quadratic) θ0 and 1/R when the corners are rounded.
BLEND_SUBKNOTS = 16
_T2 = "tilt-pid-2017 Table 2"
_SPLIT = "tilt-vehicle-parameters.md (the 1200 m split is not printed)"


def _smoothed_ramp(x: np.ndarray, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """max(x, 0) averaged over a window of width τ, and its first and second derivatives (right-continuous)."""
    x = np.asarray(x, float)
    if tau == 0.0:
        return np.maximum(x, 0.0), (x >= 0.0).astype(float), np.zeros_like(x)
    h = 0.5 * tau
    inside = (x >= -h) & (x < h)
    ramp = np.where(x >= h, x, np.where(inside, (x + h) ** 2 / (2.0 * tau), 0.0))
    rate = np.where(x >= h, 1.0, np.where(inside, (x + h) / tau, 0.0))
    accel = np.where(inside, 1.0 / tau, 0.0)
    return ramp, rate, accel


@dataclass(frozen=True)
class CurveProfile:
    """Straight – transition – steady curve – transition – straight (tilt-pid-2017 Table 2, Figure 2).

    Parameters
    ----------
    max_cant_deg : steady-curve cant θ0(max) [deg], in [0, 15] (paper 6°; the linearised model is meant
        for the usual ≤ 9° of cant).
    radius_m : steady-curve radius R [m], > 0 (paper 1000 m).
    transition_m : length of each (linear) transition [m], > 0 (paper 145 m).
    straight_before_m, straight_after_m : straight track before / after the curve [m], >= 0 (100 m).
    steady_m : length of steady curve [m], >= 0 (710 m).
    speed : vehicle speed v [m/s], > 0 (58 m/s tilting, 45 m/s non-tilting reference).
    g : gravitational acceleration [m/s²], > 0 (9.81).
    corner_rounding_m : length ℓ [m] of track over which the four corners of the transitions are rounded
        (a moving average of the linear profile over τ = ℓ/v seconds), >= 0 (0: the paper's sharp linear
        transitions); at most the shortest segment (transition, steady curve, straight after) and twice
        the straight before.
    """

    max_cant_deg: float = param(6.0, "deg", "steady-curve cant", source=_T2, low=0.0, high=15.0)
    # validity: a curvature above 1/m overflowed the inputs (1e-300 m); 1e6 m is as straight as it gets
    radius_m: float = param(1000.0, "m", "steady-curve radius", source=_T2, low=1.0, high=1e6)
    transition_m: float = param(145.0, "m", "length of each linear transition", source=_T2, low=0.0, low_open=True)
    straight_before_m: float = param(100.0, "m", "straight track before the curve", source=_SPLIT, low=0.0)
    straight_after_m: float = param(100.0, "m", "straight track after the curve", source=_SPLIT, low=0.0)
    steady_m: float = param(710.0, "m", "length of steady curve", source=_SPLIT, low=0.0)
    speed: float = param(58.0, "m/s", "vehicle speed", source=_T2, low=MIN_SPEED_M_S, high=MAX_SPEED_M_S)
    g: float = param(9.81, "m/s^2", "gravitational acceleration", source="standard", low=0.0, low_open=True)
    corner_rounding_m: float = param(0.0, "m", "length over which the transition corners are rounded (0: sharp)",
                                     source="railtune (identified on Table 5: 29 m)", low=0.0)

    def __post_init__(self) -> None:
        validate_fields(self)
        ell = self.corner_rounding_m
        segments = [x for x in (self.transition_m, self.steady_m, self.straight_after_m) if x > 0]
        limit = min(min(segments), 2.0 * self.straight_before_m)
        if ell > limit:
            raise ParameterError("corner_rounding_m", ell, f"a number in [0, {limit:g}] m",
                                 "blends of neighbouring corners must not overlap")
        object.__setattr__(self, "corner_rounding_m", ell)

    # ------------------------------------------------------------------ scalar facts
    def aligned_step(self, dt: float) -> tuple[float, bool]:
        """(h, aligned): the largest step ≤ ``dt`` [s] that divides every transition start/end time and the run
        duration (their lengths' common divisor in metres, over v), else duration/ceil(duration/dt). Rounded
        corners are never aligned: the input is then no longer four ramps of one trapezoid (and θ̈0, if kept,
        is finite), so the curve's own knots are stepped. A run of more than :data:`MAX_SAMPLES` steps of ``dt``
        is refused naming the longest segment (the grid would not fit in memory)."""
        lengths = (self.straight_before_m, self.transition_m, self.steady_m, self.straight_after_m)
        if not self.duration / dt <= MAX_SAMPLES:
            names = ("straight_before_m", "transition_m", "steady_m", "straight_after_m")
            name, value = max(zip(names, lengths), key=lambda nv: nv[1])
            raise ParameterError(name, value, f"a track of at most {MAX_SAMPLES * dt * self.speed:.4g} m in all at "
                                 f"{self.speed:g} m/s with dt = {dt:g} s (at most {MAX_SAMPLES:,} time steps)")
        fr = [Fraction(x).limit_denominator(1000) for x in lengths]
        if self.corner_rounding_m == 0 and all(abs(float(f) - x) <= 1e-12 * max(1.0, x) for f, x in zip(fr, lengths)):
            den = math.lcm(*(f.denominator for f in fr))
            g = math.gcd(*(int(f * den) for f in fr if f != 0))
            base = g / den / self.speed                       # every corner time is a multiple of base [s]
            m = max(1, math.ceil(base / dt - 1e-9))
            return base / m, True
        n_run = int(np.ceil(self.duration / dt))
        return self.duration / n_run, False

    @property
    def length_m(self) -> float:
        """Total track length [m] (1200 m by default)."""
        return self.straight_before_m + 2.0 * self.transition_m + self.steady_m + self.straight_after_m

    @property
    def duration(self) -> float:
        """Time to run the whole track [s]."""
        return self.length_m / self.speed

    @property
    def corner_rounding_s(self) -> float:
        """Width τ = ℓ/v [s] of the corner blends (0 for sharp corners)."""
        return self.corner_rounding_m / self.speed

    @property
    def transition_time(self) -> float:
        """Duration of one transition [s] (2.50 s at 58 m/s)."""
        return self.transition_m / self.speed

    @property
    def entry_start(self) -> float:
        """Time the entry transition starts [s]."""
        return self.straight_before_m / self.speed

    @property
    def entry_end(self) -> float:
        """Time the entry transition ends (steady curve starts) [s]."""
        return (self.straight_before_m + self.transition_m) / self.speed

    @property
    def exit_start(self) -> float:
        """Time the exit transition starts [s]."""
        return (self.straight_before_m + self.transition_m + self.steady_m) / self.speed

    @property
    def exit_end(self) -> float:
        """Time the exit transition ends [s]."""
        return (self.straight_before_m + 2.0 * self.transition_m + self.steady_m) / self.speed

    def transition_window(self, which: str = "entry") -> tuple[float, float]:
        """(start, end) [s] of the ``"entry"`` or ``"exit"`` transition."""
        if which == "entry":
            return self.entry_start, self.entry_end
        if which == "exit":
            return self.exit_start, self.exit_end
        raise ParameterError("which", which, "one of entry, exit")

    @property
    def max_cant(self) -> float:
        """Steady cant θ0 [rad]."""
        return float(np.deg2rad(self.max_cant_deg))

    @property
    def curvature(self) -> float:
        """Steady curvature 1/R [1/m]."""
        return 1.0 / self.radius_m

    @property
    def cant_rate(self) -> float:
        """|θ̇0| in the transitions [rad/s] (2.40 °/s at the defaults)."""
        return self.max_cant / self.transition_time

    @property
    def curvature_rate(self) -> float:
        """|d(1/R)/dt| in the transitions [1/(m s)]."""
        return self.curvature / self.transition_time

    @property
    def cant_deficiency_accel(self) -> float:
        """Steady cant-deficiency acceleration v²/R − g θ0 [m/s²] (2.337 m/s² = 23.8 %g at 58 m/s)."""
        return self.speed ** 2 * self.curvature - self.g * self.max_cant

    # ------------------------------------------------------------------ time signals
    @property
    def _corners(self) -> tuple[tuple[float, float], ...]:
        """(time, slope change of the shape [1/s]) of the four corners."""
        r = 1.0 / self.transition_time
        return ((self.entry_start, r), (self.entry_end, -r), (self.exit_start, -r), (self.exit_end, r))

    def _shape_all(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Shape (fraction of the steady curve, 0 … 1) and its first and second time derivatives."""
        t = np.asarray(t, float)
        out = [np.zeros_like(t), np.zeros_like(t), np.zeros_like(t)]
        for c, slope in self._corners:
            for k, v in enumerate(_smoothed_ramp(t - c, self.corner_rounding_s)):
                out[k] = out[k] + slope * v
        out[0] = np.clip(out[0], 0.0, 1.0)        # rounding only: the sum is exactly 0 … 1
        return out[0], out[1], out[2]

    def _shape(self, t: np.ndarray) -> np.ndarray:
        """Fraction of the steady curve reached at t (0 … 1): piecewise linear, or blended at the corners."""
        return self._shape_all(t)[0]

    def _shape_rate(self, t: np.ndarray) -> np.ndarray:
        """d(shape)/dt [1/s]: ±1/T in the transitions (right-continuous; continuous when rounded)."""
        return self._shape_all(t)[1]

    def theta0_ddot(self, t: np.ndarray) -> np.ndarray:
        """Cant acceleration θ̈0(t) [rad/s²]: zero with sharp corners (impulses left out), ±θ0max/(Tτ) in the
        blends of rounded ones."""
        return self.max_cant * self._shape_all(t)[2]

    def theta0(self, t: np.ndarray) -> np.ndarray:
        """Cant θ0(t) [rad]."""
        return self.max_cant * self._shape(t)

    def theta0_dot(self, t: np.ndarray) -> np.ndarray:
        """Cant rate θ̇0(t) [rad/s] (piecewise constant)."""
        return self.max_cant * self._shape_rate(t)

    def inv_R(self, t: np.ndarray) -> np.ndarray:
        """Curvature 1/R(t) [1/m]."""
        return self.curvature * self._shape(t)

    def inv_R_dot(self, t: np.ndarray) -> np.ndarray:
        """Curvature rate d(1/R)/dt [1/(m s)] (piecewise constant)."""
        return self.curvature * self._shape_rate(t)

    def cant_deficiency(self, t: np.ndarray) -> np.ndarray:
        """a_cd(t) = v²/R(t) − g θ0(t) [m/s²]."""
        return self.cant_deficiency_accel * self._shape(t)

    def ideal_passenger_accel(self, t: np.ndarray, compensation: float = 0.6) -> np.ndarray:
        """Ideal passenger lateral acceleration (1 − c) a_cd(t) [m/s²] for tilt compensation c (§3)."""
        c = check_in_range("compensation", compensation, 0.0, 1.0)
        return (1.0 - c) * self.cant_deficiency(t)

    def ideal_roll_rate(self, t: np.ndarray, compensation: float = 0.6) -> np.ndarray:
        """Ideal absolute body roll rate θ̇0(t) + c ȧ_cd(t)/g [rad/s] (5.68 °/s in the transitions)."""
        c = check_in_range("compensation", compensation, 0.0, 1.0)
        return (self.max_cant + c * self.cant_deficiency_accel / self.g) * self._shape_rate(t)

    # ------------------------------------------------------------------ knots
    def _shape_knots(self) -> tuple[np.ndarray, np.ndarray]:
        t = np.array([0.0, self.entry_start, self.entry_end, self.exit_start, self.exit_end, self.duration])
        s = np.array([0.0, 0.0, 1.0, 1.0, 0.0, 0.0])
        keep = np.concatenate([[True], np.diff(t) > 0.0])      # zero-length straights / steady curve
        return t[keep], s[keep]

    def knots(self, rate_ramp_s: float = 1e-6) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """(t_knots [s], {signal: values}) for every name in :data:`CURVE_SIGNALS`.

        θ0 and 1/R are exact. The piecewise-constant rates jump over ``rate_ramp_s`` [s] (> 0, below a
        hundredth of the shortest segment) ending at each transition start/end; θ̈0 is zero (impulses left
        out, see the module docstring). All signals are held at their last value after the last knot
        (the track end, where the curve is back to straight).
        """
        tb, sb = self._shape_knots()
        seg = np.diff(tb)
        eps = check_positive("rate_ramp_s", rate_ramp_s, "s")
        if eps >= 0.01 * float(seg.min()):
            raise ParameterError("rate_ramp_s", rate_ramp_s, f"a number in (0, {0.01 * float(seg.min()):g}) s",
                                 "below 1 % of the shortest track segment")
        if self.corner_rounding_s > 0.0:
            return self._rounded_knots(eps)
        jumps = [x for x in (self.entry_start, self.entry_end, self.exit_start, self.exit_end)]
        extra = [x - eps for x in jumps if x - eps > 0.0]
        t = np.union1d(tb, extra)
        shape = np.interp(t, tb, sb)
        # rate: value on [t_k, t_{k+1}) of the base segments, ramping over [jump − eps, jump]
        rate = np.zeros_like(t)
        slope = np.diff(sb) / seg
        for i, ti in enumerate(t):
            j = int(np.searchsorted(tb, ti, side="right")) - 1
            j = min(j, len(slope) - 1)
            on_jump_ramp = any(abs(ti - (x - eps)) < 1e-15 * max(1.0, x) for x in jumps)
            if on_jump_ramp:
                rate[i] = slope[j]            # value just before the jump
            else:
                rate[i] = slope[j] if ti < tb[-1] else 0.0
        values = {
            "theta0": self.max_cant * shape,
            "inv_R": self.curvature * shape,
            "theta0_dot": self.max_cant * rate,
            "inv_R_dot": self.curvature * rate,
            "theta0_ddot": np.zeros_like(t),
        }
        return t, values

    def _rounded_knots(self, eps: float) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Knots of the rounded profile: blend edges (and edge − ``eps`` for the θ̈0 jumps), BLEND_SUBKNOTS
        knots inside each blend for θ0 and 1/R, the track ends."""
        h = 0.5 * self.corner_rounding_s
        pts = [0.0, self.duration]
        for c, _ in self._corners:
            pts += list(np.linspace(c - h, c + h, BLEND_SUBKNOTS + 1))
            pts += [c - h - eps, c + h - eps]
        t = np.unique(np.clip(np.array(pts), 0.0, self.duration))
        shape, rate, accel = self._shape_all(t)
        # θ̈0 is right-continuous: the knot just before each blend edge carries the value left of the edge
        edges = np.array([c + d for c, _ in self._corners for d in (-h, h)])
        before = np.isin(np.round(t, 12), np.round(edges - eps, 12))
        accel = np.where(before, self._shape_all(t - 0.5 * eps)[2], accel)
        values = {
            "theta0": self.max_cant * shape,
            "inv_R": self.curvature * shape,
            "theta0_dot": self.max_cant * rate,
            "inv_R_dot": self.curvature * rate,
            "theta0_ddot": self.max_cant * accel,
        }
        return t, values

    def input_knots(self, inputs: Sequence[str], rate_ramp_s: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
        """(t_knots (K,), u_knots (K, len(inputs))) in the given input order, for
        :func:`railtune.lti.pwl_response` / :func:`railtune.lti.peak_abs_output`.

        Names in :data:`CURVE_SIGNALS` get the curve signal; ``delta_ti``, ``y0`` and ``y0_dot`` (the other
        inputs of the end-view model, eq. (4)) are held at zero; any other name raises
        :class:`ParameterError`. E.g. ``curve.input_knots(loop.inputs)``.
        """
        if isinstance(inputs, str):
            inputs = (inputs,)
        t, vals = self.knots(rate_ramp_s)
        cols = []
        for name in inputs:
            if name in vals:
                cols.append(vals[name])
            elif name in _ZERO_SIGNALS:
                cols.append(np.zeros_like(t))
            else:
                raise ParameterError("inputs", name, "names among " + ", ".join(CURVE_SIGNALS + _ZERO_SIGNALS))
        return t, np.stack(cols, axis=1) if cols else np.zeros((len(t), 0))
