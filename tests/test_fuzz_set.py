"""Fuzzing ``railtune assess … --set NAME=VALUE`` (issue 19, item 5): any declared parameter of the vehicle, its
scenario or the family, set to any number (extremes of double precision, zero, negatives, non-finite), gives
exit 0 with finite JSON or exit 2 with one line naming the value — never an internal error, a hang or a NaN.

A scan of every numeric parameter at ±1e300, ±1e-300, 0, −1, 1e±30 (and this test's first run) found 28 failures
before this issue's bounds: 25 internal errors (overflows in the tilt, side-view and quarter-car models), 2 hangs
(a 1e-32 s gradient whose peak search never ended, one growing to 17 GB) and one error naming the wrong parameter
(m = 5e-324 kg reported as a non-finite matrix A); the parameters now carry validity bounds and the scan finds none.
This test keeps it so, with hypothesis choosing the names and values (warnings are errors, as in the whole suite)."""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from railtune.cli.main import main
from railtune.controllers.registry import FAMILIES
from railtune.metrics.registry import evaluation_of
from railtune.models.registry import vehicle_class
from railtune.params import parameters_of

CASES = {
    "quarter-car/skyhook": ("quarter-car", "skyhook", ["c_t=8e4"]),
    "quarter-car/self-zero-skyhook": ("quarter-car", "self-zero-skyhook", ["c_t=8e4", "w_fc=1.5"]),
    "tilt/pid": ("tilt", "pid", ["kp=0.2", "ti=0.4", "td=0.1"]),
    "tilt/precedence": ("tilt", "precedence", []),
    "side-view/skyhook": ("side-view", "skyhook", ["c_t=1e5"]),
}


def _names(model: str, family: str) -> list[str]:
    cls = vehicle_class(model)
    params = [*cls.parameters(), *parameters_of(evaluation_of(cls).scenario), *FAMILIES[family].params]
    return list(dict.fromkeys(p.name for p in params if p.kind in ("real", "int")))


EXTREMES = st.sampled_from(["1e300", "-1e300", "1e-300", "-1e-300", "0", "-1", "1e30", "1e-30", "nan", "inf",
                            "-inf", "5e-324", "1.7976931348623157e308"])
NUMBERS = st.floats(allow_nan=False, allow_infinity=False).map(repr)


@pytest.mark.parametrize("case", CASES)
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_set_any_number_is_an_answer_or_one_line(case, data, capsys):
    model, family, base = CASES[case]
    name = data.draw(st.sampled_from(_names(model, family)), label="name")
    value = data.draw(st.one_of(EXTREMES, NUMBERS), label="value")
    code = main(["assess", model, "--controller", family, "--set", *base, f"{name}={value}", "--json"])
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert code in (0, 2), (name, value, lines)
    if code == 2:
        assert len(lines) == 1 and lines[0].startswith("railtune: error: "), (name, value, lines)
        assert name in lines[0] or "=" in lines[0], lines[0]
    else:
        result = json.loads(out)
        bad = [k for k, v in result.items() if isinstance(v, float) and not math.isfinite(v)]
        assert not bad, (name, value, bad)
