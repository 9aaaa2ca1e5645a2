"""ARB tilt-across-secondary railway vehicle, end view (Hassan, Zolotas & Margetts 2017, tilt-pid-2017).

Two models of the same vehicle:

* :class:`TiltEndView` — the 13-state end-view model of paper §2.1 and Appendix 1, eqs. (A1)–(A7) with
  the seed's typos corrected (``shared/reference/tilt-vehicle-parameters.md``), state vector eq. (3),
  inputs eq. (4), outputs eqs. (7)–(9).
* :func:`tilt_design_plant` — the published design transfer function eq. (6), δ_ti → y_ecd, kept as
  zero-pole-gain data in the verified numerator/denominator arrangement
  (``shared/reference/tilt-design-plant.md``).

Plus the analysis helpers that belong to this vehicle: the Table 7 plant perturbations
(:data:`TABLE7_PERTURBATIONS`), the multiplicative uncertainty bound W_δ of eq. (15) and
:func:`tilt_loop_metrics` (the stability-margin columns of Table 6). :func:`minimal_zpk` extracts the
poles, zeros and gain of one channel of a state-space model after removing uncontrollable and
unobservable modes.

Units are SI throughout (m, rad, s, kg, N); the passenger acceleration is in m/s².
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from railtune.errors import ParameterError, check_choice, check_positive
from railtune.lti.freqresp import default_omega
from railtune.lti.loop import ControllerResponse, loop_metrics
from railtune.lti.minimal import minimal_zpk
from railtune.lti.plant import SisoPlant, as_siso_plant
from railtune.lti.statespace import StateSpace
from railtune.lti.zpk import SortedZpk
from railtune.models.base import Signal, Vehicle, controller_realisation, controller_response
from railtune.params import VALIDITY_SPAN, Param, param, span
from railtune.track.limits import MAX_SPEED_M_S

__all__ = [
    "TiltEndView", "TILT_STATES", "TILT_INPUTS", "TRACK_INPUTS", "TILT_OUTPUTS", "TABLE7_PERTURBATIONS",
    "tilt_design_plant", "tilt_design_plant_zpk", "W_DELTA_EQ15", "w_delta", "tilt_loop_metrics",
    "minimal_zpk",
]

TILT_STATES = ("y_v", "theta_v", "y_b", "theta_b", "y_v_dot", "theta_v_dot", "y_b_dot", "theta_b_dot",
               "theta_r", "delta_t", "delta_t_dot", "y_w", "y_w_dot")            # eq. (3)
TILT_INPUTS = ("delta_ti", "inv_R", "inv_R_dot", "theta0", "theta0_dot", "theta0_ddot", "y0", "y0_dot")
#: The track inputs of eq. (4) (every input but the tilt command), in the model's order.
TRACK_INPUTS = TILT_INPUTS[1:]
TILT_OUTPUTS = ("y_ecd", "accel_passenger", "theta_2sr", "roll_gyro", "theta_v", "theta_b", "delta_t",
                "y_v", "y_b")


def _p(default: float, unit: str, source: str, doc: str, bound: str = "") -> Any:
    """A parameter field: ``bound`` "positive" (within :data:`~railtune.params.VALIDITY_SPAN` of the default
    either way), "nonnegative" (0 up to the span times the default) or "" (signed, within the span times
    max(|default|, 1))."""
    if bound == "positive":
        return param(default, unit, doc, source=source, **span(default))
    if bound == "nonnegative":
        return param(default, unit, doc, source=source, low=0.0, high=default * VALIDITY_SPAN)
    signed = VALIDITY_SPAN * max(abs(default), 1.0)
    return param(default, unit, doc, source=source, low=-signed, high=signed)


SEED = "seed (paper Appendix 1/3)"
IDENT = "identified from eq. (6)"
ASSUMED = "assumed"


@dataclass(frozen=True)
class TiltEndView(Vehicle):
    """Parameters of the ARB tilt end-view vehicle (paper Appendix 1 and 3) and its LTI model.

    Defaults are the project's published parameter set: the paper's Appendix 3 values ("seed"), the
    values missing from it identified by fitting the corrected equations to all poles, zeros and gains
    of the design transfer function eq. (6) ("identified from eq. (6)"), and two that no published data
    fixes ("assumed"). ``dataclasses.fields(TiltEndView)[i].metadata`` holds each field's unit, source
    and description.

    Parameters (unit, source)
    -------------------------
    m_v : half body mass [kg], seed 19 000.
    i_vr : half body roll inertia [kg m²], seed 25 000.
    m_b : bogie mass [kg], seed 2 500.
    i_br : bogie roll inertia [kg m²], seed 1 500.
    k_az : air-spring area stiffness [N/m], seed 210 000.
    k_sz : air-spring series stiffness [N/m], seed 620 000.
    k_rz : air-spring reservoir stiffness [N/m], seed 244 000.
    c_rz : air-spring reservoir damping [N s/m], seed 33 000.
    k_sy : secondary lateral stiffness [N/m], seed 260 000.
    c_sy : secondary lateral damping [N s/m], seed 33 000.
    k_vr : anti-roll-bar roll stiffness [N m/rad], identified 2.0e6.
    h1 : body c.o.g. height above the secondary lateral suspension [m], identified 0.90.
    h2 : secondary lateral suspension height above the bogie c.o.g. [m], identified 0.25.
    h3 : primary lateral suspension height in the seed's sign convention [m], identified −0.09
        (i.e. 0.09 m above the bogie c.o.g.).
    d1 : air-spring semi-spacing [m], identified 0.90.
    d2 : primary vertical semi-spacing [m], assumed 1.0 (only d2² k_pz and d2² c_pz are identifiable).
    k_pz : primary vertical stiffness per side [N/m], identified 2.0e6 (as d2² k_pz = 2.0e6 N m).
    c_pz : primary vertical damping per side [N s/m], identified 2.0e4 (as d2² c_pz = 2.0e4 N m s).
    k_py : primary lateral stiffness [N/m], identified 35e6.
    c_py : primary lateral damping [N s/m], identified 16e3.
    h_g1, h_g2 : body / bogie c.o.g. height above rail for the θ̈0 terms [m], assumed 1.65 / 0.50.
    lambda1, lambda2 : effective cant deficiency blend of eq. (7) [-], identified 0.6154 / 0.3852 (the
        text's 0.6 / 0.4 is the rounded design intent and does not reproduce eq. (6)).
    speed : forward speed v [m/s], 58 (the tilting speed of Table 2; 45 for the non-tilting reference).
    g : gravitational acceleration [m/s²], 9.81.
    actuator_c1, actuator_c0 : ARB actuator servo coefficients of eq. (A6) [1/s], [1/s²], seed 22 and
        483.6 (eq. (1) with a⁻¹ = 22 s⁻¹, a⁻¹ K_m k_a = 483.6 s⁻²: 3.5 Hz, ζ = 0.5).
    wheelset_c1, wheelset_c0 : bogie lateral kinematics filter of eq. (A7) [1/s], [1/s²], seed 12.57 and
        987 (5 Hz, ζ = 0.2).
    include_theta0_ddot : keep the θ̈0 (cant acceleration) terms of eqs. (A1)–(A4) and (8) [bool],
        default False. With linear cant transitions θ̈0 is a pair of impulses; the paper's curving results
        are reproduced with these terms left out, so the ``theta0_ddot`` input column is zero unless True.
    """

    m_v: float = _p(19_000.0, "kg", SEED, "half body mass", "positive")
    i_vr: float = _p(25_000.0, "kg m^2", SEED, "half body roll inertia", "positive")
    m_b: float = _p(2_500.0, "kg", SEED, "bogie mass", "positive")
    i_br: float = _p(1_500.0, "kg m^2", SEED, "bogie roll inertia", "positive")
    k_az: float = _p(210e3, "N/m", SEED, "air-spring area stiffness", "positive")
    k_sz: float = _p(620e3, "N/m", SEED, "air-spring series stiffness", "positive")
    k_rz: float = _p(244e3, "N/m", SEED, "air-spring reservoir stiffness", "positive")
    c_rz: float = _p(33e3, "N s/m", SEED, "air-spring reservoir damping", "positive")
    k_sy: float = _p(260e3, "N/m", SEED, "secondary lateral stiffness", "positive")
    c_sy: float = _p(33e3, "N s/m", SEED, "secondary lateral damping", "nonnegative")
    k_vr: float = _p(2.0e6, "N m/rad", IDENT, "anti-roll-bar roll stiffness", "positive")
    h1: float = _p(0.90, "m", IDENT, "body c.o.g. above secondary lateral suspension")
    h2: float = _p(0.25, "m", IDENT, "secondary lateral suspension above bogie c.o.g.")
    h3: float = _p(-0.09, "m", IDENT, "primary lateral suspension height (seed sign convention)")
    d1: float = _p(0.90, "m", IDENT, "air-spring semi-spacing", "positive")
    d2: float = _p(1.0, "m", ASSUMED, "primary vertical semi-spacing (only d2^2 k_pz, d2^2 c_pz identified)",
                   "positive")
    k_pz: float = _p(2.0e6, "N/m", IDENT, "primary vertical stiffness per side", "positive")
    c_pz: float = _p(2.0e4, "N s/m", IDENT, "primary vertical damping per side", "nonnegative")
    k_py: float = _p(35e6, "N/m", IDENT, "primary lateral stiffness", "positive")
    c_py: float = _p(16e3, "N s/m", IDENT, "primary lateral damping", "nonnegative")
    h_g1: float = _p(1.65, "m", ASSUMED, "body c.o.g. above rail (theta0_ddot term only)")
    h_g2: float = _p(0.50, "m", ASSUMED, "bogie c.o.g. above rail (theta0_ddot term only)")
    lambda1: float = _p(0.6154, "-", IDENT, "acceleration weight of eq. (7)")
    lambda2: float = _p(0.3852, "-", IDENT, "secondary roll weight of eq. (7)")
    speed: float = param(58.0, "m/s", "forward speed", source="paper Table 2 / §2.2", low=0.0, high=MAX_SPEED_M_S)
    g: float = _p(9.81, "m/s^2", "standard", "gravitational acceleration", "positive")
    actuator_c1: float = _p(22.0, "1/s", SEED, "eq. (A6) velocity coefficient", "positive")
    actuator_c0: float = _p(483.6, "1/s^2", SEED, "eq. (A6) position coefficient", "positive")
    wheelset_c1: float = _p(12.57, "1/s", SEED, "eq. (A7) velocity coefficient", "positive")
    wheelset_c0: float = _p(987.0, "1/s^2", SEED, "eq. (A7) position coefficient", "positive")
    include_theta0_ddot: bool = param(False, "-", "keep the theta0_ddot terms", source=ASSUMED, kind="bool",
                                      aliases=("theta0_ddot",))

    kind: ClassVar[str] = "tilt"
    evaluation: ClassVar[str] = "tilt"
    title: ClassVar[str] = "ARB tilt-across-secondary vehicle, end view (13 states)"
    actuators: ClassVar[tuple[Signal, ...]] = (Signal("delta_ti", "rad", "tilt command to the ARB actuator"),)
    measurements: ClassVar[tuple[Signal, ...]] = (
        Signal("y_ecd", "rad", "effective cant deficiency, eq. (7)"),
        Signal("accel_passenger", "m/s^2", "passenger lateral acceleration, eq. (8)"),
        Signal("roll_gyro", "rad/s", "absolute body roll rate"),
        Signal("theta_2sr", "rad", "secondary roll angle, eq. (9)"))
    disturbances: ClassVar[tuple[Signal, ...]] = (
        Signal("inv_R", "1/m", "track curvature"), Signal("inv_R_dot", "1/(m s)", "curvature rate"),
        Signal("theta0", "rad", "track cant"), Signal("theta0_dot", "rad/s", "cant rate"),
        Signal("theta0_ddot", "rad/s^2", "cant acceleration"), Signal("y0", "m", "lateral track irregularity"),
        Signal("y0_dot", "m/s", "lateral irregularity rate"))
    performance: ClassVar[tuple[Signal, ...]] = tuple(Signal(o, "", "") for o in (
        "y_ecd", "accel_passenger", "theta_2sr", "roll_gyro", "theta_v", "theta_b", "delta_t", "y_v", "y_b"))
    legacy_sign_convention: ClassVar[str] = "K"
    default_measurement: ClassVar[str] = "y_ecd"

    # ------------------------------------------------------------------ parameter variants
    @classmethod
    def options(cls) -> tuple[Param, ...]:
        """The plant case of Table 7 (``plant_case``, alias ``plant``) or the perturbation factors of
        :meth:`perturbed` — one or the other."""
        src = "tilt-pid-2017 Table 7 (the reading of tilt-vehicle-parameters.md)"
        return (Param("plant_case", None, "-", "plant case of Table 7 (P0 nominal)", src, kind="choice",
                      choices=("P0", *TABLE7_PERTURBATIONS), aliases=("plant",)),
                *(Param(f, 1.0, "-", doc, src, low=0.0, low_open=True) for f, doc in (
                    ("body_mass_factor", "factor on m_v and i_vr"),
                    ("secondary_stiffness_factor", "factor on k_az, k_sz, k_rz and k_vr"),
                    ("secondary_damping_factor", "factor on c_rz"))))

    def with_options(self, **options: Any) -> TiltEndView:
        """This vehicle in a plant case (``plant_case="P3"``) or with perturbation factors (not both)."""
        opts = {("plant_case" if k == "plant" else k): v for k, v in options.items()}
        super().with_options(**opts)
        given = "plant" if "plant" in options else "plant_case"
        case = opts.pop("plant_case", None)
        if case is not None:
            if opts:
                raise ParameterError(given, case, "either plant=P0..P4 or the perturbation factors, not both")
            p = self.options()[0]
            factors = {k: v for k, v in TABLE7_PERTURBATIONS.get(p.check(case, given), {}).items()
                       if k != "wording"}
        else:
            factors = opts
        return self.perturbed(**factors) if factors else self

    def with_speed(self, speed: float) -> TiltEndView:
        """The same vehicle at another forward speed [m/s]."""
        return dataclasses.replace(self, speed=speed)

    @property
    def has_design_plant(self) -> bool:
        """True when δ_ti → y_ecd is the nominal vehicle's, i.e. eq. (6): the speed does not enter that
        channel and the θ̈0 terms only add an input column."""
        return dataclasses.replace(self, speed=58.0, include_theta0_ddot=False) == TiltEndView()

    def perturbed(self, body_mass_factor: float = 1.0, secondary_stiffness_factor: float = 1.0,
                  secondary_damping_factor: float = 1.0) -> TiltEndView:
        """A perturbed plant in the reading of Table 7 that reproduces Tables 8–9.

        ``body_mass_factor`` scales m_v and i_vr together; ``secondary_stiffness_factor`` scales the
        air-spring stiffnesses k_az, k_sz, k_rz and the anti-roll-bar stiffness k_vr;
        ``secondary_damping_factor`` scales the reservoir damping c_rz. The lateral secondary k_sy, c_sy
        are not perturbed (doing so moves the non-minimum-phase zeros, contrary to paper §5.2.1).
        λ1, λ2 keep their nominal values. Factors must be > 0.
        """
        fm = check_positive("body_mass_factor", body_mass_factor)
        fk = check_positive("secondary_stiffness_factor", secondary_stiffness_factor)
        fc = check_positive("secondary_damping_factor", secondary_damping_factor)
        return dataclasses.replace(self, m_v=self.m_v * fm, i_vr=self.i_vr * fm, k_az=self.k_az * fk,
                                   k_sz=self.k_sz * fk, k_rz=self.k_rz * fk, k_vr=self.k_vr * fk,
                                   c_rz=self.c_rz * fc)

    # ------------------------------------------------------------------ loop plant
    def loop_plant(self, measurement: str | None = None, actuator: str | None = None,
                   which: str = "auto") -> SisoPlant:
        """The loop plant G of L = K G (paper Figure 3): δ_ti → y_ecd.

        ``which``: ``"design"`` — the published design transfer function eq. (6) (zero-pole-gain, as the
        paper's margins are computed); ``"model"`` — this vehicle's own channel of :meth:`state_space`;
        ``"auto"`` — eq. (6) when the channel is the nominal vehicle's (:attr:`has_design_plant`: the speed
        and the θ̈0 terms do not enter it), else the model. Other measurements always use the model.
        """
        which = check_choice("loop_plant", which, ("auto", "design", "model"))
        measurement = measurement or self.default_measurement
        if measurement == "y_ecd" and (actuator in (None, "delta_ti")) and (
                which == "design" or (which == "auto" and self.has_design_plant)):
            return _design_siso_plant()
        return super().loop_plant(measurement, actuator)

    # ------------------------------------------------------------------ model
    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D) for states :data:`TILT_STATES`, inputs :data:`TILT_INPUTS`, outputs
        :data:`TILT_OUTPUTS` — eqs. (A1)–(A7) (corrected), (7), (8), (9).

        Parameters so large (or small) that an entry overflows raise :class:`ParameterError` naming the
        parameter farthest from 1 in orders of magnitude.
        """
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            mats = self._matrices()
        for name, mat in zip("ABCD", mats):
            if not np.all(np.isfinite(mat)):
                big = max((f.name for f in dataclasses.fields(self)
                           if f.name != "include_theta0_ddot" and getattr(self, f.name) != 0.0),
                          key=lambda k: abs(np.log10(abs(getattr(self, k)))))
                raise ParameterError(big, getattr(self, big), "magnitudes for which the model matrices are finite",
                                     f"{name} overflows")
        return mats

    def _matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        n, m = len(TILT_STATES), len(TILT_INPUTS)
        X = {name: i for i, name in enumerate(TILT_STATES)}
        U = {name: i for i, name in enumerate(TILT_INPUTS)}

        def row(**coef: float) -> np.ndarray:
            r = np.zeros(n)
            for k, v in coef.items():
                r[X[k]] += v
            return r

        A = np.zeros((n, n))
        B = np.zeros((n, m))
        for q in ("y_v", "theta_v", "y_b", "theta_b", "delta_t", "y_w"):
            A[X[q], X[q + "_dot"]] = 1.0
        # secondary lateral deflection Δs = y_v − h1 θ_v − y_b − h2 θ_b and force Fs = 2k_sy Δs + 2c_sy Δ̇s
        ds = row(y_v=1.0, theta_v=-self.h1, y_b=-1.0, theta_b=-self.h2)
        ds_dot = row(y_v_dot=1.0, theta_v_dot=-self.h1, y_b_dot=-1.0, theta_b_dot=-self.h2)
        Fs = 2.0 * self.k_sy * ds + 2.0 * self.c_sy * ds_dot
        # primary lateral Δp = y_b − h3 θ_b − y_w, Fp = 2k_py Δp + 2c_py Δ̇p
        dp = row(y_b=1.0, theta_b=-self.h3, y_w=-1.0)
        dp_dot = row(y_b_dot=1.0, theta_b_dot=-self.h3, y_w_dot=-1.0)
        Fp = 2.0 * self.k_py * dp + 2.0 * self.c_py * dp_dot
        arb = row(theta_v=1.0, theta_b=-1.0, delta_t=-1.0)                 # θ_v − θ_b − δ_t
        air = 2.0 * self.d1 * self.d1 * row(theta_v=self.k_az + self.k_sz, theta_b=-self.k_az,
                                       theta_r=-self.k_sz)                  # 2d1²[k_az(θv−θb)+k_sz(θv−θr)]
        grav = self.m_v * self.g * row(y_v=1.0, y_b=-1.0)
        prim_roll = 2.0 * self.d2 * self.d2 * row(theta_b=self.k_pz, theta_b_dot=self.c_pz)
        v2 = self.speed * self.speed
        dd = 1.0 if self.include_theta0_ddot else 0.0
        # (A1) body lateral
        A[X["y_v_dot"]] = -Fs / self.m_v
        B[X["y_v_dot"], U["inv_R"]] = -v2
        B[X["y_v_dot"], U["theta0"]] = self.g
        B[X["y_v_dot"], U["theta0_ddot"]] = -self.h_g1 * dd
        # (A2) body roll
        A[X["theta_v_dot"]] = (-self.k_vr * arb + self.h1 * Fs + grav - air) / self.i_vr
        B[X["theta_v_dot"], U["theta0_ddot"]] = -dd
        # (A3) bogie lateral
        A[X["y_b_dot"]] = (Fs - Fp) / self.m_b
        B[X["y_b_dot"], U["inv_R"]] = -v2
        B[X["y_b_dot"], U["theta0"]] = self.g
        B[X["y_b_dot"], U["theta0_ddot"]] = -self.h_g2 * dd
        # (A4) bogie roll
        A[X["theta_b_dot"]] = (self.k_vr * arb + self.h2 * Fs + air - prim_roll + self.h3 * Fp) / self.i_br
        B[X["theta_b_dot"], U["theta0_ddot"]] = -dd
        # (A5) air-spring reservoir: θ̇_r = −(k_sz+k_rz)/c_rz θ_r + k_sz/c_rz θ_v + k_rz/c_rz θ_b + θ̇_b
        A[X["theta_r"]] = row(theta_r=-(self.k_sz + self.k_rz) / self.c_rz, theta_v=self.k_sz / self.c_rz,
                              theta_b=self.k_rz / self.c_rz, theta_b_dot=1.0)
        # (A6) actuator servo, eq. (1)
        A[X["delta_t_dot"]] = row(delta_t_dot=-self.actuator_c1, delta_t=-self.actuator_c0)
        B[X["delta_t_dot"], U["delta_ti"]] = self.actuator_c0
        # (A7) bogie lateral kinematics (wheelset filtering)
        A[X["y_w_dot"]] = row(y_w_dot=-self.wheelset_c1, y_w=-self.wheelset_c0)
        B[X["y_w_dot"], U["y0"]] = self.wheelset_c0

        # outputs. (8): ÿ_vm = v²/R − g(θ0 + θ_v) + ÿ_v, with ÿ_v the (A1) row; the v²/R and gθ0
        # feedthroughs of (8) cancel those of (A1) exactly (the accelerometer reads the suspension force).
        acc_C = A[X["y_v_dot"]] + row(theta_v=-self.g)
        acc_D = B[X["y_v_dot"]].copy()
        acc_D[U["inv_R"]] += v2
        acc_D[U["theta0"]] -= self.g
        t2sr = row(theta_v=1.0, theta_b=-1.0)                                   # (9)
        rows_C = {
            "y_ecd": -self.lambda1 * acc_C / self.g + self.lambda2 * t2sr,       # (7)
            "accel_passenger": acc_C,
            "theta_2sr": t2sr,
            "roll_gyro": row(theta_v_dot=1.0),
            "theta_v": row(theta_v=1.0),
            "theta_b": row(theta_b=1.0),
            "delta_t": row(delta_t=1.0),
            "y_v": row(y_v=1.0),
            "y_b": row(y_b=1.0),
        }
        C = np.vstack([rows_C[o] for o in TILT_OUTPUTS])
        D = np.zeros((len(TILT_OUTPUTS), m))
        D[TILT_OUTPUTS.index("accel_passenger")] = acc_D
        D[TILT_OUTPUTS.index("y_ecd")] = -self.lambda1 * acc_D / self.g
        D[TILT_OUTPUTS.index("roll_gyro"), U["theta0_dot"]] = 1.0               # absolute roll rate θ̇0 + θ̇_v
        return A, B + 0.0, C + 0.0, D + 0.0      # + 0.0 turns −0.0 into 0.0

    def state_space(self, tilting: bool = True) -> StateSpace:
        """The end-view model as a :class:`StateSpace` (states eq. (3), inputs eq. (4), outputs (7)–(9)).

        ``tilting=False`` gives the non-tilting vehicle: the tilt command δ_ti is held at 0 and dropped
        from the inputs (the actuator states remain, at rest). Inputs ``inv_R_dot`` and ``y0_dot`` are part
        of the paper's exogenous vector eq. (4) but enter none of eqs. (A1)–(A7): their columns are zero.
        """
        A, B, C, D = self.matrices()
        sys = StateSpace(A, B, C, D, TILT_INPUTS, TILT_OUTPUTS, TILT_STATES)
        if not tilting:
            sys = sys.select(inputs=[u for u in TILT_INPUTS if u != "delta_ti"])
        return sys

    def loop_channels(self) -> LoopChannels:
        """The model split for closing tilt loops: the tilt command δ_ti, the track inputs
        :data:`TRACK_INPUTS`, every output, and the rows y_ecd, accel_passenger, roll_gyro."""
        P = self.state_space(tilting=True)
        iu, iw = P.input_index("delta_ti"), [P.input_index(u) for u in TRACK_INPUTS]
        io = [P.output_index(o) for o in LoopChannels.rows]
        return LoopChannels(P.A, P.B[:, iu], P.B[:, iw], P.C, P.D[:, iu], P.D[:, iw], P.C[io], P.D[io, iu],
                            P.D[np.ix_(io, iw)])

    def passive(self) -> StateSpace:
        """The non-tilting vehicle (δ_ti ≡ 0) from the track inputs to every output plus ``delta_ti`` (zero):
        the same inputs and outputs as :meth:`close`."""
        sys = self.state_space(tilting=False)
        return sys.with_outputs(np.zeros((1, sys.nstates)), np.zeros((1, sys.ninputs)), "delta_ti")


@dataclass(frozen=True, eq=False)
class LoopChannels:
    """:meth:`TiltEndView.loop_channels`: A, B_u (δ_ti), B_w (track), C, D_u, D_w, and C, D_u, D_w of
    :attr:`rows`."""

    A: np.ndarray
    Bu: np.ndarray
    Bw: np.ndarray
    C: np.ndarray
    Du: np.ndarray
    Dw: np.ndarray
    Cc: np.ndarray
    Duc: np.ndarray
    Dwc: np.ndarray
    rows: ClassVar[tuple[str, ...]] = ("y_ecd", "accel_passenger", "roll_gyro")


# ---------------------------------------------------------------------- Table 7 perturbations
TABLE7_PERTURBATIONS: dict[str, dict[str, Any]] = {
    "P1": {"wording": "20% body mass increase", "body_mass_factor": 1.2},
    "P2": {"wording": "20% body mass decrease", "body_mass_factor": 0.8},
    "P3": {"wording": "20% decrease in dynamic body mass and 40% (20%) decrease (increase) in secondary "
                      "suspension damping (stiffness)",
           "body_mass_factor": 0.8, "secondary_damping_factor": 0.6, "secondary_stiffness_factor": 1.2},
    "P4": {"wording": "20% increase in dynamic body mass and 30% (20%) decrease (increase) in secondary "
                      "suspension stiffness (damping)",
           "body_mass_factor": 1.2, "secondary_stiffness_factor": 0.7, "secondary_damping_factor": 1.2},
}
"""Paper Table 7 as data: the wording, and the factors for :meth:`TiltEndView.perturbed`."""


# ---------------------------------------------------------------------- design plant eq. (6)
def _quad(b: float, c: float) -> list[complex]:
    return list(np.roots([1.0, b, c]).astype(complex))


def tilt_design_plant_zpk() -> tuple[np.ndarray, np.ndarray, float]:
    """(zeros, poles, gain) [rad/s] of eq. (6) in the verified arrangement (tilt-design-plant.md).

    G(s) = 27531 (s+26.18)(s+40.73)(s−29.36)(s−6.02)(s²+7.65s+24.44)(s²+4.825s+15870)
           / [(s+23.2)(s²+1.38s+17.44)(s²+5.11s+88.02)(s²+22s+483.6)(s²+29.15s+4888)(s²+41.73s+28440)]
    """
    zeros = [-26.18, -40.73, 29.36, 6.02] + _quad(7.65, 24.44) + _quad(4.825, 15870.0)
    poles = [-23.2] + _quad(1.38, 17.44) + _quad(5.11, 88.02) + _quad(22.0, 483.6) + _quad(29.15, 4888.0) \
        + _quad(41.73, 28440.0)
    return np.asarray(zeros, complex), np.asarray(poles, complex), 27531.0


@functools.lru_cache(maxsize=1)
def _design_siso_plant() -> SisoPlant:
    z, p, k = tilt_design_plant_zpk()
    return SisoPlant.from_zpk(z, p, k, "design plant eq. (6)")


def tilt_design_plant() -> StateSpace:
    """Eq. (6) as a cascade state-space realisation, input ``delta_ti`` [rad], output ``y_ecd`` [rad]."""
    z, p, k = tilt_design_plant_zpk()
    return StateSpace.from_zpk(z, p, k, input="delta_ti", output="y_ecd")


# ---------------------------------------------------------------------- W_δ eq. (15)
W_DELTA_EQ15: tuple[tuple[float, ...], tuple[float, ...]] = (
    (0.5481, 10.31, 143.7, 228.0, 186.3),
    (1.0, 9.505, 240.8, 454.3, 2555.0),
)
"""Multiplicative uncertainty bound W_δ(s) of eq. (15), (numerator, denominator) in descending powers."""


def w_delta() -> StateSpace:
    """W_δ(s) of eq. (15) as a state-space system (input ``y``, output ``w``)."""
    num, den = (np.asarray(c, float) for c in W_DELTA_EQ15)
    return StateSpace.from_zpk(np.roots(num), np.roots(den), num[0] / den[0], input="y", output="w")


# ---------------------------------------------------------------------- loop metrics (Table 6)
PlantLike = StateSpace | tuple


@functools.lru_cache(maxsize=1)
def w_delta_zpk() -> SortedZpk:
    """W_δ(s) of eq. (15) as zero-pole-gain data (the roots of the printed polynomials)."""
    num, den = (np.asarray(c, float) for c in W_DELTA_EQ15)
    return SortedZpk(np.roots(num), np.roots(den), float(num[0] / den[0]))


def tilt_loop_metrics(controller: Any, plant: PlantLike | None = None,
                      omega: np.ndarray | None = None) -> dict[str, float | bool]:
    """Table 6 loop metrics of L = K G with ordinary negative feedback.

    ``controller`` is a SISO :class:`StateSpace` or any object with ``state_space()`` (e.g. a PID);
    ``plant`` defaults to the design plant eq. (6) (a StateSpace or (zeros, poles, gain)). Returns
    ``gain_margin_db`` (phase crossover nearest 0 dB), ``phase_margin_deg`` (smallest over gain
    crossovers), ``bandwidth_rad_s`` (ω_B: |S| first reaches 1/√2), ``sensitivity_peak`` ‖S‖∞,
    ``robust_stability_peak`` ‖W_δ T‖∞ with W_δ of eq. (15) (the CF8 constraint, ≤ 1 for robust
    stability), and ``closed_loop_stable``. Definitions as in ``railtune.lti.margins``. The grid (given or
    default) is extended downwards while |L| ≥ 1 at its low end, so the gain crossover of a low-gain
    integrating controller is not missed.

    The responses are evaluated directly from the plant's zeros/poles (or state space) and the controller's
    state space — K(jω), G(jω), S = 1/(1 + L), W_δ T = W_δ L/(1 + L) — with ‖S‖∞ and ‖W_δ T‖∞ refined by
    the searches of :func:`railtune.lti.margins.sensitivity_peak` and :func:`railtune.lti.norms.hinf_peak`
    (the three highest grid maxima, ω = 0 and ω → ∞); stability from the poles of T = KG/(1 + KG).
    """
    K = controller_realisation(controller, "K")
    G = _design_siso_plant() if plant is None else as_siso_plant(plant)
    Kr = ControllerResponse(K)
    w = default_omega(np.concatenate([G.roots(), Kr.poles()])) if omega is None else np.asarray(omega, float)
    out = loop_metrics(K, G, w, w_delta_zpk(), Kr, k_resp=controller_response(controller, "K"))
    out.pop("gain_margin")
    return out
