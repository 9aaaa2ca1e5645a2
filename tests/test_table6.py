"""tilt-pid-2017 Table 6: loop metrics of the ten Table 4 controllers on the design plant eq. (6).

Definitions (shared/reference/tilt-design-plant.md): GM at the phase crossover nearest 0 dB, PM the
smallest over gain crossovers, "CL B/W" = ω_B where |S| first reaches 1/√2, ‖S‖∞. Tolerances follow from
rounding the printed Table 4 coefficients by half their last digit: GM ±0.1 dB, PM ±2°, ω_B ±5 %, Ms ±3 %.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from railtune.controllers.pid import PID
from railtune.models.tilt import tilt_design_plant, tilt_loop_metrics
from railtune.studies.papers.tilt_pid_2017.data import TABLE4_CONTROLLERS, TABLE6_MARGINS

TOLERANCE = {"gain_margin_db": ("abs", 0.1), "phase_margin_deg": ("abs", 2.0),
             "bandwidth_rad_s": ("rel", 0.05), "sensitivity_peak": ("rel", 0.03)}

# Paper errata (tilt-design-plant.md): cells the printed controllers cannot reproduce, with the value they do
# give (computed independently in the reference file) and the reason. CF2's ω_B is an erratum too, but its
# paper value happens to lie inside the ±5 % tolerance, so it is counted among the matching cells and
# checked separately below.
ERRATA = {
    ("CF1", "gain_margin_db"): (1.573, "Ms 6.16 requires GM ≥ Ms/(Ms−1) = 1.19 (1.5 dB); 1.45 dB is impossible. "
                                       "The computed 1.573 dB is the GM ≥ 1.2 bound of the CF1 constraint"),
    ("CF2", "gain_margin_db"): (1.577, "CF2 equals CF1 to 4 significant figures (Table 5 gives them identical "
                                       "performance); its GM sits on the same GM ≥ 1.2 bound as CF1's"),
    ("CF2", "phase_margin_deg"): (15.11, "same controller as CF1: its PM cannot differ from CF1's 15°"),
    ("CF2", "sensitivity_peak"): (6.180, "same controller as CF1: ‖S‖∞ cannot differ from CF1's 6.16"),
}

@pytest.fixture(scope="module")
def metrics() -> dict[str, dict]:
    return {name: tilt_loop_metrics(PID.from_transfer_function(num, den))
            for name, (num, den) in TABLE4_CONTROLLERS.items()}


def _close(value: float, target: float, quantity: str) -> bool:
    kind, tol = TOLERANCE[quantity]
    return abs(value - target) <= (tol if kind == "abs" else tol * abs(target))


CELLS = [(name, q) for name in TABLE6_MARGINS for q in TOLERANCE]


def test_cell_count():
    assert len(CELLS) == 40 and len([c for c in CELLS if c not in ERRATA]) == 36


@pytest.mark.parametrize("name, quantity", [c for c in CELLS if c not in ERRATA])
def test_table6_cell_matches_paper(metrics, name, quantity):
    paper = TABLE6_MARGINS[name][quantity]
    ours = metrics[name][quantity]
    assert metrics[name]["closed_loop_stable"]
    assert _close(ours, paper, quantity), f"{name} {quantity}: ours {ours:.4g}, paper {paper}"


@pytest.mark.parametrize("name, quantity", list(ERRATA))
def test_table6_errata_cell(metrics, name, quantity):
    """The paper's value is not reproduced (reason in ERRATA); our value equals the reference computation."""
    expected, reason = ERRATA[(name, quantity)]
    ours = metrics[name][quantity]
    assert not _close(ours, TABLE6_MARGINS[name][quantity], quantity), reason
    assert ours == pytest.approx(expected, rel=2e-3), reason


def test_cf2_bandwidth_erratum_inside_tolerance(metrics):
    """Paper 4.16 rad/s for a controller identical to CF1 (3.95): ours 3.962, −4.8 % — inside ±5 % only."""
    ours = metrics["CF2"]["bandwidth_rad_s"]
    assert ours == pytest.approx(3.962, rel=2e-3)
    assert ours == pytest.approx(metrics["CF1"]["bandwidth_rad_s"], rel=1e-3)
    assert abs(ours / TABLE6_MARGINS["CF2"]["bandwidth_rad_s"] - 1) > 0.04


def test_cf1_and_cf2_are_the_same_controller(metrics):
    for q in TOLERANCE:
        assert metrics["CF1"][q] == pytest.approx(metrics["CF2"][q], rel=3e-3), q


def test_constraints_sit_on_their_bounds(metrics):
    """Table 3 constraints are active at the optimum: GM 1.2 (CF1/2), 1.45 (CF4/5), ‖S‖∞ 2 (CF7)."""
    gm = {n: 10 ** (m["gain_margin_db"] / 20) for n, m in metrics.items()}
    assert gm["CF1"] == pytest.approx(1.2, abs=0.005) and gm["CF2"] == pytest.approx(1.2, abs=0.005)
    assert gm["CF4"] == pytest.approx(1.45, abs=0.005) and gm["CF5"] == pytest.approx(1.45, abs=0.005)
    assert metrics["CF7"]["sensitivity_peak"] == pytest.approx(2.0, abs=0.02)


def test_cf8_robust_stability_bound(metrics):
    """CF8 (Table 3): ‖W_δ T‖∞ ≤ 1 with W_δ of eq. (15); computed 0.992, and only CF8 satisfies it."""
    assert metrics["CF8"]["robust_stability_peak"] == pytest.approx(0.992, abs=0.002)
    others = [n for n, m in metrics.items() if n != "CF8" and m["robust_stability_peak"] <= 1.0]
    assert others == []


@pytest.mark.parametrize("name", ["CF4", "Z-N PID (De-tuned)"])
def test_margins_cross_check_python_control(metrics, name):
    """Same GM/PM/Ms from python-control's stability_margins.

    Evaluated on frequency-response data of the cascade realisation: python-control's state-space path
    converts this 13th-order loop to polynomials and overflows (a RuntimeWarning, an error here).
    """
    pid = PID.from_transfer_function(*TABLE4_CONTROLLERS[name])
    L = tilt_design_plant().to_control() * control.tf(*pid.transfer_function())
    w = np.logspace(-2, 3, 20001)
    gm, pm, sm, _, _, _ = control.stability_margins(control.frd(L, w))
    assert 20 * np.log10(gm) == pytest.approx(metrics[name]["gain_margin_db"], abs=1e-3)
    assert pm == pytest.approx(metrics[name]["phase_margin_deg"], abs=1e-3)
    assert 1 / sm == pytest.approx(metrics[name]["sensitivity_peak"], rel=1e-4)
    assert np.abs(1 / (1 + L(1j * w))).max() == pytest.approx(metrics[name]["sensitivity_peak"], rel=1e-4)
