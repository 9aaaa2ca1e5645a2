"""Scorecard rows, comparison, printed tolerances and the CSV/Markdown/DataFrame writers."""

from __future__ import annotations

import csv
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from railtune.errors import ParameterError, ParameterTypeError
from railtune.report import COLUMNS, Scorecard, ScoreRow, compare, printed_tolerance

EXPECTED_COLUMNS = ["table", "row", "quantity", "unit", "paper", "ours", "deviation", "tolerance", "status", "note"]


def _card() -> Scorecard:
    return Scorecard(
        [
            compare("Table 2", "passive", "RMS acc.", "m/s^2", 0.337, 0.3372, printed_tolerance("0.337")),
            compare("Table 2", "skyhook", "RMS acc.", "m/s^2", 0.1, 0.3, 0.001, note='see, "quoted" | piped'),
            compare(
                "Table 3", "tilt", "delay", "s", 2.5, 2.0, None, status="erratum", note="printed 2.5, text says 2.0"
            ),
            compare(
                "Fig. 4", "H-inf", "peak", "dB", None, None, None, status="unreproducible", note="weights not given"
            ),
        ]
    )


@pytest.mark.parametrize(
    ("printed", "expected"),
    [
        ("3.37", 0.005),
        ("156.0", 0.05),
        ("60", 0.5),
        ("0.337", 0.0005),
        ("-0.12", 0.005),
        ("\u22120.12", 0.005),
        ("+7", 0.5),
        (".5", 0.05),
        ("12.", 0.5),
        ("1.2e-3", 5e-5),
        ("1E3", 500.0),
        (" 3.37 ", 0.005),
    ],
)
def test_printed_tolerance(printed: str, expected: float) -> None:
    assert printed_tolerance(printed) == pytest.approx(expected, rel=1e-15)


@pytest.mark.parametrize("printed", ["", "abc", "1,5", "nan", "inf", "1_000", "3.3.7", "e5", "--1"])
def test_printed_tolerance_rejects(printed: str) -> None:
    with pytest.raises(ParameterError):
        printed_tolerance(printed)


def test_printed_tolerance_rejects_non_str() -> None:
    with pytest.raises(ParameterTypeError):
        printed_tolerance(3.37)  # type: ignore[arg-type]


@given(st.integers(min_value=-(10**6), max_value=10**6), st.integers(min_value=0, max_value=8))
def test_printed_tolerance_property(mantissa: int, decimals: int) -> None:
    text = f"{mantissa / 10**decimals:.{decimals}f}"
    assert printed_tolerance(text) == pytest.approx(0.5 * 10.0**-decimals, rel=1e-12)


def test_compare_match_and_mismatch() -> None:
    assert compare("T", "r", "q", "u", 3.37, 3.374, 0.005).status == "match"
    assert compare("T", "r", "q", "u", 3.37, 3.38, 0.005).status == "mismatch"
    # the boundary (half a unit in the last digit) is inclusive on both sides despite binary rounding
    assert compare("T", "r", "q", "u", 3.37, 3.375, 0.005).status == "match"
    assert compare("T", "r", "q", "u", 3.37, 3.365, 0.005).status == "match"
    assert compare("T", "r", "q", "u", 60, 60.6, printed_tolerance("60")).status == "mismatch"


def test_deviation() -> None:
    row = compare("T", "r", "q", "u", 2.0, 2.5, 0.1)
    assert row.deviation == pytest.approx(0.5)
    assert compare("T", "r", "q", "u", 2.0, None, None, status="unreproducible", note="x").deviation is None
    assert compare("T", "r", "q", "u", None, 1.0, None, status="erratum", note="x").deviation is None


@pytest.mark.parametrize("status", ["erratum", "unreproducible"])
@pytest.mark.parametrize("note", ["", "   "])
def test_compare_requires_reason_for_explicit_status(status: str, note: str) -> None:
    with pytest.raises(ParameterError, match="note"):
        compare("T", "r", "q", "u", 1.0, 2.0, 0.1, note=note, status=status)


@pytest.mark.parametrize("status", ["match", "mismatch", "wrong", ""])
def test_compare_rejects_other_explicit_status(status: str) -> None:
    with pytest.raises(ParameterError, match="status"):
        compare("T", "r", "q", "u", 1.0, 2.0, 0.1, note="why", status=status)


@pytest.mark.parametrize(("paper", "ours", "tol"), [(None, 1.0, 0.1), (1.0, None, 0.1), (1.0, 1.0, None)])
def test_compare_without_status_needs_all_numbers(paper, ours, tol) -> None:
    with pytest.raises(ParameterError):
        compare("T", "r", "q", "u", paper, ours, tol)


def test_compare_rejects_bad_numbers() -> None:
    with pytest.raises(ParameterError):
        compare("T", "r", "q", "u", 1.0, 1.0, -0.1)
    with pytest.raises(ParameterError):
        compare("T", "r", "q", "u", 1.0, math.inf, 0.1)
    with pytest.raises(ParameterTypeError):
        compare("T", "r", "q", "u", "1.0", 1.0, 0.1)  # type: ignore[arg-type]


def test_scorerow_validates_directly() -> None:
    with pytest.raises(ParameterError):
        ScoreRow("T", "r", "q", "u", 1.0, 1.0, 0.1, "erratum")
    with pytest.raises(ParameterError):
        ScoreRow("T", "r", "q", "u", 1.0, 1.0, 0.1, "ok")
    row = ScoreRow("T", "r", "q", "u", 1, float("nan"), 0.1, "unreproducible", "nan result")
    assert row.paper == 1.0 and isinstance(row.paper, float) and row.ours is None
    with pytest.raises(AttributeError):
        row.paper = 2.0  # type: ignore[misc]


def test_scorecard_is_immutable_sequence() -> None:
    card = _card()
    assert len(card) == 4 and card[0].row == "passive"
    assert isinstance(card[1:], Scorecard) and len(card[1:]) == 3
    assert len(card + card) == 8 and card == Scorecard(list(card))
    with pytest.raises(TypeError):
        card[0] = card[1]  # type: ignore[index]
    assert not hasattr(card, "append")
    with pytest.raises(ParameterTypeError):
        Scorecard([object()])  # type: ignore[list-item]


def test_summary_counts() -> None:
    assert _card().summary() == {"match": 1, "mismatch": 1, "erratum": 1, "unreproducible": 1}
    assert Scorecard().summary() == {"match": 0, "mismatch": 0, "erratum": 0, "unreproducible": 0}


def test_to_frame_columns() -> None:
    frame = _card().to_frame()
    assert list(frame.columns) == EXPECTED_COLUMNS
    assert tuple(frame.columns[:9]) == COLUMNS
    assert frame["paper"].dtype == "float64" and math.isnan(frame["paper"].iloc[3])
    assert frame["deviation"].iloc[1] == pytest.approx(0.2)


def test_csv_columns_order_and_cells(tmp_path) -> None:
    path = _card().write_csv(tmp_path / "scorecard.csv")
    with open(path, newline="", encoding="utf-8") as handle:
        rows = list(csv.reader(handle))
    assert rows[0] == EXPECTED_COLUMNS
    assert rows[1][:9] == ["Table 2", "passive", "RMS acc.", "m/s^2", "0.337", "0.3372", "0.0002", "0.0005", "match"]
    assert rows[2][6] == "0.2"  # 0.3 - 0.1 written without binary noise
    assert rows[2][9] == 'see, "quoted" | piped'
    assert rows[4][4:8] == ["", "", "", ""]  # None -> empty cell
    assert b"\r" not in path.read_bytes()


def test_csv_byte_identical(tmp_path) -> None:
    a = _card().write_csv(tmp_path / "a.csv").read_bytes()
    b = _card().write_csv(tmp_path / "b.csv").read_bytes()
    assert a == b


def test_markdown_table() -> None:
    text = _card().to_markdown()
    lines = text.splitlines()
    assert text.endswith("\n") and len(lines) == 2 + 4
    assert lines[0] == "| " + " | ".join(EXPECTED_COLUMNS).replace("_", "\\_") + " |"
    assert lines[1] == "|---|---|---|---|---:|---:|---:|---:|---|---|"
    assert all(line.count(" | ") == 9 for line in lines[2:])
    assert "\\|" in lines[3]  # the pipe in the note is escaped


# ------------------------------------------------------------------ issue 20: the paper's digits plus one
def test_printed_digits_and_format_to_digits():
    from railtune.report.scorecard import format_to_digits, printed_digits

    assert printed_digits("3.37") == (-2, 3, False)
    assert printed_digits("60") == (0, 2, False)
    assert printed_digits("2.5e-7") == (-8, 2, True)
    assert printed_digits("0.0040") == (-4, 2, False)
    assert printed_digits("\u22121.5") == (-1, 2, False)
    assert format_to_digits(3.37123, "3.37") == "3.371"
    assert format_to_digits(61.26, "60") == "61.3"
    assert format_to_digits(2.5312e-7, "2.5e-7") == "2.53e-07"
    assert format_to_digits(1e-5, "0.00000001") == "1.0e-05"          # > 8 decimals: scientific, 1 digit + 1
    assert format_to_digits(-0.00001, "3.37") == "0.000"              # no "-0.000"
    assert format_to_digits(-0.0, "2.5e-7") == "0.00e+00"             # nor "-0.00e+00"
    assert format_to_digits(None, "3.37") == "" and format_to_digits(math.inf, "3.37") == "inf"
    with pytest.raises(ParameterError, match="printed"):
        printed_digits("3,37")


@given(st.floats(-1e6, 1e6, allow_nan=False), st.sampled_from(["3.37", "60", "0.825", "156.0", "12", "0.0040"]))
def test_format_to_digits_is_the_value_rounded_one_digit_past_the_paper(value, printed):
    from railtune.report.scorecard import format_to_digits, printed_digits

    text = format_to_digits(value, printed)
    last = printed_digits(printed)[0] - 1
    assert abs(float(text) - value) <= 0.5 * 10.0 ** last * (1 + 1e-9) + 1e-9 * abs(value)
    decimals = len(text.split(".")[1]) if "." in text else 0
    assert decimals == max(0, -last)


def test_row_display_uses_the_printed_text_or_the_shortest_repr():
    row = compare("T", "r", "q", "-", 0.33, 0.33123, 0.005, printed="0.330")
    assert row.printed == "0.330"
    assert row.display() == {"paper": "0.330", "ours": "0.3312", "deviation": "0.0012", "tolerance": "0.005"}
    inferred = compare("T", "r", "q", "-", 60.0, 61.26, 0.5)
    assert inferred.display() == {"paper": "60", "ours": "61.3", "deviation": "1.3", "tolerance": "0.5"}
    computed = compare("T", "r", "q", "-", 25.4e3 * 1e-3, 25.41, 0.05)       # 25.400000000000002 as a float
    assert computed.display()["paper"] == "25.4" and computed.display()["ours"] == "25.41"
    missing = compare("T", "r", "q", "-", None, 1.234567, None, status="unreproducible", note="why")
    assert missing.display() == {"paper": "", "ours": "1.2346", "deviation": "", "tolerance": ""}
    assert "printed" not in row.as_dict() and "0.330" not in Scorecard([row]).to_csv()   # the CSV is unchanged
    with pytest.raises(ParameterError, match="printed"):
        compare("T", "r", "q", "-", 0.33, 0.33, 0.005, printed="about 0.33")
