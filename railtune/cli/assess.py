"""``railtune assess KIND --controller FAMILY --set NAME=VALUE ...``: one design point of any vehicle kind.

The command parses and hands over: :func:`railtune.spec.assessment` splits the values between the vehicle, its
scenario and the controller family, builds and checks them, and the vehicle's evaluator computes the metrics.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from railtune.errors import ParameterTypeError
from railtune.spec import assessment

__all__ = ["assess_command"]


def assess_command(model: str, controller: str, params: Mapping[str, Any]) -> dict:
    """Metrics of one design point as the JSON-ready dict of ``railtune assess`` (``params``: as parsed from
    ``--set``, numbers as floats and everything else as words)."""
    if not isinstance(params, Mapping):
        raise ParameterTypeError("params", params, "a mapping of parameter names to values")
    return assessment(model, controller, params, source="cli").assess().as_dict()
