"""``railtune assess tilt``: one tilt design point (tilt-pid-2017 Tables 5–6) from CLI parameters.

    railtune assess tilt --controller pid --set kp=0.1947 ti=0.2064 td=0.1032 [speed=58 N=1000] [--json]
    railtune assess tilt --controller zn-detuned [--set plant=P1]
    railtune assess tilt --controller table4 --set row=CF8

The tilt vehicle's case of :func:`railtune.cli.assess.assess_command`: the families (``railtune describe
tilt``) and their parameters come from the registry, the scenario parameters (curve, irregularity,
weighting, compensation, ``pct_transition``, ``dt``) from :class:`railtune.metrics.scenario.TiltScenario`, the
vehicle options (``plant`` P0–P4 or the perturbation factors, ``theta0_ddot``) from
:class:`railtune.models.tilt.TiltEndView`. The result is exactly :data:`railtune.metrics.tilt.TILT_METRIC_KEYS`
(``None`` where a metric does not apply or the closed loop is unstable; never NaN/inf).
"""

from __future__ import annotations

from collections.abc import Mapping

from railtune.cli.assess import assess_command

__all__ = ["assess_tilt_command"]


def assess_tilt_command(controller: str, params: Mapping[str, float | str]) -> dict[str, float | bool | None]:
    """Metrics of one tilt design point as the JSON-ready dict of ``railtune assess tilt``."""
    return assess_command("tilt", controller, params)
