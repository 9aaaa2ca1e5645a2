"""ARB tilt end-view model (tilt-pid-2017 Appendix 1) against the design plant eq. (6), Table 1 and Table 7."""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest

from railtune.controllers.pid import PID
from railtune.errors import ParameterError, ParameterTypeError
from railtune.lti import connect
from railtune.models.tilt import (
    TABLE7_PERTURBATIONS,
    TILT_INPUTS,
    TILT_OUTPUTS,
    TILT_STATES,
    TiltEndView,
    minimal_zpk,
    tilt_design_plant,
    tilt_design_plant_zpk,
    w_delta,
)
from railtune.studies.papers.tilt_pid_2017.data import TABLE4_CONTROLLERS


def _max_root_error(found: np.ndarray, expected: np.ndarray) -> float:
    """Largest |found − expected|/|expected| after one-to-one nearest matching."""
    assert len(found) == len(expected)
    pool = list(found)
    worst = 0.0
    for x in expected:
        i = int(np.argmin([abs(x - y) for y in pool]))
        worst = max(worst, abs(x - pool.pop(i)) / abs(x))
    return worst


@pytest.fixture(scope="module")
def vehicle() -> TiltEndView:
    return TiltEndView()


def test_signal_names_follow_eqs_3_4(vehicle):
    sys = vehicle.state_space()
    assert sys.states == TILT_STATES and len(sys.states) == 13
    assert sys.states[:4] == ("y_v", "theta_v", "y_b", "theta_b") and sys.states[-2:] == ("y_w", "y_w_dot")
    assert sys.inputs == ("delta_ti", "inv_R", "inv_R_dot", "theta0", "theta0_dot", "theta0_ddot", "y0",
                          "y0_dot")
    assert set(("y_ecd", "accel_passenger", "theta_2sr", "roll_gyro", "theta_v", "delta_t", "y_v",
                "y_b")) <= set(sys.outputs)
    assert sys.outputs == TILT_OUTPUTS and sys.inputs == TILT_INPUTS


def test_transfer_function_equals_eq6(vehicle):
    """δ_ti → y_ecd of the full model = eq. (6): poles, zeros, gain within 0.2 % (minimal realisation)."""
    z, p, k = minimal_zpk(vehicle.state_space(), "delta_ti", "y_ecd")
    z6, p6, k6 = tilt_design_plant_zpk()
    assert len(p) == 11 and len(z) == 8           # the 5 Hz wheelset mode is not reachable from δ_ti
    assert _max_root_error(p, p6) < 2e-3
    assert _max_root_error(z, z6) < 2e-3
    assert abs(k / k6 - 1.0) < 2e-3
    assert np.sort(z[z.real > 0].real) == pytest.approx([6.02, 29.36], rel=2e-3)   # the NMP zeros
    # DC gain of eq. (6) is +0.8406 and the model agrees
    dc = vehicle.state_space().select("delta_ti", "y_ecd").dcgain()[0, 0]
    assert dc == pytest.approx(tilt_design_plant().dcgain()[0, 0], rel=2e-3)
    assert tilt_design_plant().dcgain()[0, 0] == pytest.approx(0.8406, abs=1e-4)


def test_wheelset_mode_is_a_cancelled_pole_zero_pair(vehicle):
    """Cross-check with python-control: the non-minimal channel has 2 extra zeros at the wheelset poles."""
    chan = vehicle.state_space().select("delta_ti", "y_ecd")
    zc = control.zeros(chan.to_control())
    wheelset = np.roots([1.0, vehicle.wheelset_c1, vehicle.wheelset_c0])
    assert len(zc) == 10
    for w in wheelset:
        assert np.min(np.abs(zc - w)) < 1e-6 * abs(w)
    z, _, _ = minimal_zpk(vehicle.state_space(), "delta_ti", "y_ecd")
    rest = list(zc)
    for w in wheelset:
        rest.pop(int(np.argmin(np.abs(np.array(rest) - w))))
    assert _max_root_error(np.array(rest), z) < 1e-6


def test_table1_modal_frequencies_and_damping(vehicle):
    """Table 1 (Hz, %): every row matched by one eigenvalue of A, 1 % in frequency, 0.3 points in ζ."""
    table1 = {"body lower sway": (0.67, 16.5), "body upper sway": (1.50, 27.2), "bogie lateral": (26.8, 12.4),
              "bogie roll": (11.1, 20.8), "wheelset filtering": (5.00, 20.0), "air spring": (3.70, 100.0),
              "actuator": (3.50, 50.0)}
    poles = vehicle.state_space().poles()
    poles = poles[poles.imag >= 0]
    assert len(poles) == 7
    freq = np.abs(poles) / (2 * np.pi)
    zeta = -poles.real / np.abs(poles) * 100
    for mode, (f, z) in table1.items():
        i = int(np.argmin(np.abs(freq - f) / f + np.abs(zeta - z) / 100))
        assert freq[i] == pytest.approx(f, rel=0.01), mode
        assert zeta[i] == pytest.approx(z, abs=0.3), mode


def test_non_tilting_vehicle_drops_the_command(vehicle):
    fixed = vehicle.state_space(tilting=False)
    full = vehicle.state_space()
    assert "delta_ti" not in fixed.inputs and fixed.inputs == TILT_INPUTS[1:]
    np.testing.assert_array_equal(fixed.A, full.A)
    np.testing.assert_array_equal(fixed.B, full.B[:, 1:])


def test_feedthroughs_and_zero_columns(vehicle):
    sys = vehicle.state_space()
    d = sys.D
    acc, gyro = sys.output_index("accel_passenger"), sys.output_index("roll_gyro")
    # eq. (8)'s v²/R and −gθ0 cancel those of (A1): ÿ_vm reads the suspension force, no feedthrough
    assert d[acc, sys.input_index("inv_R")] == pytest.approx(0.0, abs=1e-9)
    assert d[acc, sys.input_index("theta0")] == pytest.approx(0.0, abs=1e-12)
    assert d[gyro, sys.input_index("theta0_dot")] == 1.0
    for name in ("inv_R_dot", "y0_dot", "theta0_ddot"):        # enter no equation (θ̈0: flag off)
        j = sys.input_index(name)
        assert not np.any(sys.B[:, j]) and not np.any(sys.D[:, j])
    on = dataclasses.replace(vehicle, include_theta0_ddot=True).state_space()
    j = on.input_index("theta0_ddot")
    assert on.B[on.states.index("theta_v_dot"), j] == -1.0
    assert on.D[acc, j] == pytest.approx(-vehicle.h_g1)
    assert on.B[on.states.index("y_b_dot"), j] == pytest.approx(-vehicle.h_g2)


def test_speed_scales_curvature_only(vehicle):
    slow = vehicle.with_speed(45.0)
    a, b = vehicle.state_space(), slow.state_space()
    np.testing.assert_array_equal(a.A, b.A)
    j = a.input_index("inv_R")
    np.testing.assert_allclose(b.B[:, j], a.B[:, j] * (45.0 / 58.0) ** 2)
    assert slow.speed == 45.0 and vehicle.speed == 58.0


def test_steady_curve_gives_60_percent_compensation(vehicle):
    """With integral action y_ecd → 0: residual passenger acceleration ≈ 40 % of the cant deficiency."""
    pid = PID.from_transfer_function(*TABLE4_CONTROLLERS["CF8"])
    cl = connect([vehicle.state_space(), pid.state_space()], inputs=["inv_R", "theta0"],
                 outputs=["accel_passenger", "y_ecd"], connections={"delta_ti": "u", "e": [(-1.0, "y_ecd")]})
    assert cl.is_stable()
    inv_r, cant = 1.0 / 1000.0, np.radians(6.0)                     # Table 2 steady curve
    steady = cl.dcgain() @ np.array([inv_r, cant])
    deficiency = vehicle.speed ** 2 * inv_r - vehicle.g * cant       # 2.337 m/s²
    assert steady[1] == pytest.approx(0.0, abs=1e-9)
    assert steady[0] / deficiency == pytest.approx(0.40, abs=0.01)


def test_parameter_validation_names_the_parameter():
    with pytest.raises(ParameterError, match=r"m_v=-1\.0.*\[0\.019, 1\.9e\+10\] kg"):
        TiltEndView(m_v=-1.0)
    with pytest.raises(ParameterError, match="c_sy"):
        TiltEndView(c_sy=-5.0)
    with pytest.raises(ParameterError, match="speed"):
        TiltEndView(speed=float("nan"))
    with pytest.raises(ParameterTypeError, match="k_vr"):
        TiltEndView(k_vr="stiff")
    with pytest.raises(ParameterTypeError, match="include_theta0_ddot"):
        TiltEndView(include_theta0_ddot=1)
    with pytest.raises(ParameterError, match="body_mass_factor"):
        TiltEndView().perturbed(body_mass_factor=0.0)
    assert TiltEndView(h3=0.09).h3 == 0.09                         # heights may take either sign


def test_every_parameter_documents_unit_and_source():
    for f in dataclasses.fields(TiltEndView):
        assert f.metadata["unit"] and f.metadata["source"] and f.metadata["doc"], f.name
        assert f.name in TiltEndView.__doc__, f.name


def test_perturbed_scales_the_table7_parameters(vehicle):
    p = vehicle.perturbed(body_mass_factor=1.2, secondary_stiffness_factor=0.7, secondary_damping_factor=1.2)
    assert p.m_v == pytest.approx(1.2 * vehicle.m_v) and p.i_vr == pytest.approx(1.2 * vehicle.i_vr)
    for name in ("k_az", "k_sz", "k_rz", "k_vr"):
        assert getattr(p, name) == pytest.approx(0.7 * getattr(vehicle, name)), name
    assert p.c_rz == pytest.approx(1.2 * vehicle.c_rz)
    for name in ("k_sy", "c_sy", "m_b", "i_br", "lambda1", "lambda2"):
        assert getattr(p, name) == getattr(vehicle, name), name


def test_body_mass_moves_nmp_zeros_suspension_does_not(vehicle):
    """§5.2.1 remark, and the RHP zeros quoted in tilt-vehicle-parameters.md."""
    def rhp(v: TiltEndView) -> np.ndarray:
        z, _, _ = minimal_zpk(v.state_space(), "delta_ti", "y_ecd")
        return np.sort(z[z.real > 0].real)

    nominal = rhp(vehicle)
    assert rhp(vehicle.perturbed(body_mass_factor=1.2)) == pytest.approx([6.83, 22.07], abs=0.01)
    assert rhp(vehicle.perturbed(body_mass_factor=0.8)) == pytest.approx([5.47, 39.89], abs=0.01)
    moved = vehicle.perturbed(secondary_stiffness_factor=1.2, secondary_damping_factor=0.6)
    assert rhp(moved) == pytest.approx(nominal, rel=1e-6)


def test_table7_data_and_tables_8_9_stability_pattern(vehicle):
    """Closed loops on P0–P4 with the Table 4 controllers are unstable exactly where Tables 8–9 say so.

    P3 verdicts sit close to the boundary (gain margins ≈ 1.09 for CF7/CF8), so small model changes can
    flip them (tilt-vehicle-parameters.md).
    """
    assert set(TABLE7_PERTURBATIONS) == {"P1", "P2", "P3", "P4"}
    assert "40% (20%) decrease (increase)" in TABLE7_PERTURBATIONS["P3"]["wording"]
    unstable = {("Z-N PID (De-tuned)", "P3"), ("CF3", "P2"), ("CF3", "P3"), ("CF6", "P3")}
    plants = {"P0": vehicle} | {k: vehicle.perturbed(**{a: b for a, b in d.items() if a != "wording"})
                                for k, d in TABLE7_PERTURBATIONS.items()}
    for name in ("Z-N PID (De-tuned)", "CF3", "CF6", "CF7", "CF8"):
        K = PID.from_transfer_function(*TABLE4_CONTROLLERS[name]).state_space()
        for pid_, veh in plants.items():
            cl = connect([veh.state_space(), K], inputs=["y0"], outputs=["y_ecd"],
                         connections={"delta_ti": "u", "e": [(-1.0, "y_ecd")]})
            assert cl.is_stable() == ((name, pid_) not in unstable), (name, pid_)


def test_design_plant_realisation(vehicle):
    G = tilt_design_plant()
    assert G.inputs == ("delta_ti",) and G.outputs == ("y_ecd",) and G.nstates == 11
    z, p, k = tilt_design_plant_zpk()
    assert len(z) == 8 and len(p) == 11 and k == 27531.0
    z2, p2, k2 = minimal_zpk(G)
    assert _max_root_error(z2, z) < 1e-8 and _max_root_error(p2, p) < 1e-8 and k2 == pytest.approx(k)
    W = w_delta()
    assert W.dcgain()[0, 0] == pytest.approx(186.3 / 2555.0) and W.D[0, 0] == pytest.approx(0.5481)


def test_minimal_zpk_removes_hidden_modes():
    """(s+1)/((s+1)(s+2)) with an extra unobservable mode at −5 → 1/(s+2)."""
    from railtune.lti import StateSpace

    A = np.diag([-1.0, -2.0, -5.0])
    B = np.array([[0.0], [1.0], [1.0]])           # mode −1 uncontrollable
    C = np.array([[1.0, 3.0, 0.0]])               # mode −5 unobservable
    z, p, k = minimal_zpk(StateSpace(A, B, C, [[0.0]]))
    assert len(z) == 0 and p == pytest.approx([-2.0]) and k == pytest.approx(3.0)
