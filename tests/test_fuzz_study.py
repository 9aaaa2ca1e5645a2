"""Fuzzed study files (issue 19, fuzzing): every example study file, mutated by hypothesis — values replaced by
random ones of any TOML type, keys deleted, unknown keys added, keys misspelt, tables replaced by values, and
the text itself truncated or with a character inserted (broken TOML) — is either a valid study or a
:class:`~railtune.studies.files.StudyFileError` (:class:`StudySyntaxError` for broken TOML) listing each
problem on one line with its key path (and line where the file has it); never another exception. A sample of
the mutants that validate is run (quick settings): an answer or one ``railtune: error:`` line, never a
traceback.
"""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path
from typing import Any

import tomli_w
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from railtune.studies.files import StudyFileError, StudySyntaxError, parse_study

EXAMPLES = sorted((Path(__file__).parents[1] / "examples" / "studies").glob("*.toml"))
TEXTS = {p.name: p.read_text() for p in EXAMPLES}
BASES = {name: tomllib.loads(text) for name, text in TEXTS.items()}

SCALARS = st.one_of(
    st.booleans(), st.integers(-10**6, 10**19), st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-1e3, 1e3), st.text(max_size=8),
    st.sampled_from(["quarter-car", "tilt", "side-view", "paper", "passive", "skyhook", "pid", "0:1", "1e3:1e1",
                     "exact", "oustaloup", "worst", "mean", "hard", "soft", "log", "P3", "ride_quality_pct_g"]))
VALUES = st.one_of(SCALARS, st.lists(SCALARS, max_size=3),
                   st.dictionaries(st.sampled_from(["low", "high", "metric", "upper", "x", "start", "count"]),
                                   SCALARS, max_size=3))


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path of the parsed TOML (tables, keys, items of arrays of tables)."""
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            out.append((*prefix, k))
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            if isinstance(v, dict):
                out += _paths(v, (*prefix, i))
    return out


def _at(node: Any, path: tuple) -> Any:
    for k in path:
        node = node[k]
    return node


@st.composite
def mutated_study(draw) -> str:
    name = draw(st.sampled_from(sorted(BASES)))
    data = copy.deepcopy(BASES[name])
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(data)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, key = _at(data, path[:-1]), path[-1]
        op = draw(st.sampled_from(["set", "set", "delete", "add", "rename"]))
        if op == "set":
            parent[key] = draw(VALUES)
        elif op == "delete":
            del parent[key]
        elif op == "add" and isinstance(parent, dict):
            parent[draw(st.sampled_from(["bogus", "seeds", "limit_mm", "n_starts", "kind", "models"]))] = draw(VALUES)
        elif op == "rename" and isinstance(parent, dict):
            parent[str(key) + draw(st.sampled_from(["s", "_", "x"]))] = parent.pop(key)
    return tomli_w.dumps(data)


@st.composite
def broken_text(draw) -> str:
    text = TEXTS[draw(st.sampled_from(sorted(TEXTS)))]
    cut = draw(st.integers(0, len(text)))
    if draw(st.booleans()):
        return text[:cut]
    return text[:cut] + draw(st.sampled_from(['"', "[", "]", "=", "\n=", "{", "'''", "\\", "\x00", "é"])) + text[cut:]


def _check(text: str) -> Any:
    try:
        return parse_study(text, "fuzz.toml")
    except StudySyntaxError as err:
        assert str(err).startswith("fuzz.toml: ") and "invalid TOML" in str(err) and "\n" not in str(err)
    except StudyFileError as err:
        lines = str(err).splitlines()
        assert err.problems and len(lines) == 1 + len(err.problems)
        for problem, line in zip(err.problems, lines[1:]):
            assert problem.path and problem.path in line and "expected" in line
    return None


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated_study())
def test_mutated_study_files_validate_or_list_their_problems(text: str) -> None:
    _check(text)


@settings(max_examples=200, deadline=None)
@given(broken_text())
def test_broken_toml_is_one_line_with_its_line(text: str) -> None:
    _check(text)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(mutated_study())
def test_a_validated_mutant_runs_or_refuses_in_one_line(text: str) -> None:
    """Mutants that pass validation, run through ``railtune run --quick``: exit 0, or 2 with one error line."""
    import contextlib
    import io
    import tempfile

    from railtune.cli.main import main

    assume(_quiet_parse(text) is not None)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "mutant.toml"
        path.write_text(text)
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(["run", str(path), "--quick", "--workers", "1", "--out", str(Path(tmp) / "out")])
    lines = [line for line in err.getvalue().strip().splitlines() if not line.startswith("railtune: warning:")]
    assert code in (0, 2), (code, lines, text)
    assert (code == 0 and not lines) or (code == 2 and len(lines) == 1 and lines[0].startswith("railtune: error:"))


def _quiet_parse(text: str) -> Any:
    try:
        return parse_study(text, "fuzz.toml")
    except StudyFileError:
        return None
