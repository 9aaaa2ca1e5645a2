"""Systems from anywhere (issue 19): railtune, python-control and SciPy systems are accepted where a plant or a
controller is expected, with the same numbers, and refused with errors that name the argument and the
property violated (improper, discrete time, not a system)."""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.signal as sig

from railtune.errors import ParameterError, ParameterTypeError
from railtune.lti.plant import as_siso_plant, as_statespace
from railtune.metrics.tilt import assess_tilt
from railtune.studies.papers.tilt_pid_2017.design import paper_pid

KEYS = ("gain_margin_db", "phase_margin_deg", "sensitivity_peak", "robust_stability_peak", "ride_quality_pct_g",
        "ride_quality_degradation_pct", "pct_standing", "peak_lateral_accel_pct_g")


@pytest.fixture(scope="module")
def cf7():
    c = paper_pid("CF7")
    return c, c.state_space(), assess_tilt(c).as_dict()


def _forms(K):
    num, den = sig.ss2tf(K.A, K.B, K.C, K.D)
    return {"python-control ss": control.ss(K.A, K.B, K.C, K.D),
            "python-control tf": control.tf(num[0], den),
            "scipy StateSpace": sig.StateSpace(K.A, K.B, K.C, K.D),
            "scipy TransferFunction": sig.TransferFunction(num[0], den)}


FORMS = ["python-control ss", "python-control tf", "scipy StateSpace", "scipy TransferFunction"]


@pytest.mark.parametrize("form", FORMS)
def test_tilt_assess_accepts_foreign_controllers(cf7, form):
    _, K, ref = cf7
    got = assess_tilt(_forms(K)[form]).as_dict()
    for key in KEYS:
        if isinstance(ref.get(key), float):
            assert got[key] == pytest.approx(ref[key], rel=1e-8), key


@pytest.mark.parametrize("make", [lambda: control.tf([0.024, 0.08, 0.889], [1.0, 0.0]),
                                  lambda: sig.lti([0.024, 0.08, 0.889], [1.0, 0.0])],
                         ids=["python-control", "scipy"])
def test_an_improper_controller_is_named_and_explained(make):
    with pytest.raises(ParameterError) as err:
        assess_tilt(make())
    msg = str(err.value)
    assert msg.startswith("controller=") and "2 zeros, 1 poles" in msg and "derivative filter" in msg


def test_discrete_and_unknown_systems_are_refused_by_name():
    with pytest.raises(ParameterError, match=r"controller\.dt=0\.01"):
        assess_tilt(control.tf([1.0], [1.0, 0.5], 0.01))
    with pytest.raises(ParameterError, match=r"plant\.dt"):
        as_siso_plant(sig.dlti([1.0], [1.0, 0.5], dt=0.1))
    with pytest.raises(ParameterTypeError, match="plant"):
        as_statespace(object(), "plant")


@pytest.mark.parametrize("plant", [sig.lti([1.0, 3.0], [1.0, 2.0, 5.0]),
                                   sig.ZerosPolesGain([-3.0], [-1 + 2j, -1 - 2j], 1.0),
                                   control.tf([1.0, 3.0], [1.0, 2.0, 5.0])],
                         ids=["scipy tf", "scipy zpk", "python-control"])
def test_plants_from_scipy_and_python_control_agree(plant):
    w = np.logspace(-2, 2, 50)
    ref = (1j * w + 3.0) / ((1j * w) ** 2 + 2.0 * 1j * w + 5.0)
    np.testing.assert_allclose(as_siso_plant(plant).response(w), ref, rtol=1e-12)
