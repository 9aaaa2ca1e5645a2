"""Reproduction scorecards: one row per published number, compared with ours.

A :class:`ScoreRow` records where a number comes from (``table``, ``row``, ``quantity``, ``unit``), the
value printed in the paper, the value we compute, the tolerance and a status:

``match``          |ours - paper| <= tolerance
``mismatch``       outside the tolerance
``erratum``        the printed value is known to be wrong (the note says why / what is right)
``unreproducible`` the paper does not give enough to compute it (the note says what is missing)

The usual tolerance is half a unit in the last digit the paper prints, :func:`printed_tolerance`.
A :class:`Scorecard` is an immutable sequence of rows that writes itself as CSV (byte-for-byte
deterministic), Markdown or a pandas DataFrame.
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from decimal import Decimal
from pathlib import Path
from typing import TYPE_CHECKING, Any, overload

from railtune.errors import ParameterError, ParameterTypeError, check_nonnegative, check_real
from railtune.report._text import FLOAT_FORMAT, format_number, md_table
from railtune.report.output import write_text_atomic

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "STATUSES",
    "COLUMNS",
    "ScoreRow",
    "Scorecard",
    "compare",
    "printed_tolerance",
    "printed_digits",
    "format_to_digits",
]

#: Every status a row can have, in the order used by :meth:`Scorecard.summary`.
STATUSES: tuple[str, ...] = ("match", "mismatch", "erratum", "unreproducible")
#: Statuses set by hand, which need a note giving the reason.
EXPLICIT_STATUSES: tuple[str, ...] = ("erratum", "unreproducible")
#: Columns of the CSV / DataFrame, in order (``note`` comes last).
COLUMNS: tuple[str, ...] = ("table", "row", "quantity", "unit", "paper", "ours", "deviation", "tolerance", "status")
_ALL_COLUMNS = (*COLUMNS, "note")
_NUMERIC = frozenset({"paper", "ours", "deviation", "tolerance"})

_PRINTED = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


def _printed_decimal(printed: Any) -> Decimal:
    if not isinstance(printed, str):
        raise ParameterTypeError("printed", printed, "the number as printed, a str such as '3.37'")
    text = printed.strip().replace("\u2212", "-")
    if not _PRINTED.fullmatch(text):
        raise ParameterError("printed", printed, "a decimal number as printed, such as '3.37', '60' or '1.2e-3'")
    return Decimal(text)


def printed_tolerance(printed: str) -> float:
    """Half a unit in the last digit of a number as printed: ``"3.37"`` -> 0.005, ``"60"`` -> 0.5.

    Accepts an optional sign (also the Unicode minus ``\u2212``), a decimal point and an exponent
    (``"1.2e-3"`` -> 5e-5). Trailing zeros count as printed digits (``"156.0"`` -> 0.05); an integer
    such as ``"60"`` is taken to be exact to the unit. Raises :class:`ParameterError` for anything
    that is not a plain finite decimal number.
    """
    exponent = _printed_decimal(printed).as_tuple().exponent
    assert isinstance(exponent, int)  # finite by the regular expression
    return float(Decimal(5).scaleb(exponent - 1))


def printed_digits(printed: str) -> tuple[int, int, bool]:
    """(power of ten of the last printed digit, significant digits printed, written with an exponent):
    ``"3.37"`` -> (-2, 3, False), ``"60"`` -> (0, 2, False), ``"2.5e-7"`` -> (-8, 2, True)."""
    parts = _printed_decimal(printed).as_tuple()
    assert isinstance(parts.exponent, int)
    digits = "".join(map(str, parts.digits)).lstrip("0")
    return parts.exponent, max(len(digits), 1), "e" in printed.lower()


def format_to_digits(value: float | None, printed: str, extra: int = 1) -> str:
    """``value`` to the digits of ``printed`` plus ``extra`` more: ``(3.3712, "3.37")`` -> ``"3.371"``.

    Fixed-point when the paper prints fixed-point (at most 8 decimals), else scientific with the paper's
    significant digits plus ``extra``; empty for ``None``, ``nan``/``inf`` as such.
    """
    if value is None:
        return ""
    if not math.isfinite(value):
        return format_number(value)
    value = float(value) if value != 0 else 0.0          # no "-0.00e+00"
    last, significant, scientific = printed_digits(printed)
    decimals = max(0, extra - last)
    if scientific or decimals > 8:
        return format(float(value), f".{significant + extra - 1}e")
    text = format(float(value), f".{decimals}f")
    return "0" + text[2:] if text.startswith("-0") and not text.strip("-0.") else text


def _inferred_printed(value: float) -> str:
    """The paper's number as printed, when only its float is known: as the CSV writes it (10 significant
    digits, so a value computed from the printed one, ``25.4e3 * 1e-3``, reads ``25.4``); ``60.0`` is ``"60"`` (an
    integer-valued float gives no evidence of a printed decimal)."""
    return format_number(value)


def _optional_real(name: str, value: Any) -> float | None:
    if value is None:
        return None
    if isinstance(value, float) and math.isnan(value):
        return None
    return check_real(name, value)


def _text(name: str, value: Any) -> str:
    if not isinstance(value, str):
        raise ParameterTypeError(name, value, "a str")
    return value


@dataclass(frozen=True)
class ScoreRow:
    """One published number compared with ours. Build it with :func:`compare` rather than by hand.

    ``paper``, ``ours`` and ``tolerance`` are finite floats or ``None`` (a NaN is stored as ``None``).
    ``status`` is one of :data:`STATUSES`; ``erratum`` and ``unreproducible`` need a non-empty ``note``.
    """

    table: str
    row: str
    quantity: str
    unit: str
    paper: float | None
    ours: float | None
    tolerance: float | None
    status: str
    note: str = ""
    printed: str = ""

    def __post_init__(self) -> None:
        for name in ("table", "row", "quantity", "unit", "status", "note", "printed"):
            _text(name, getattr(self, name))
        if self.printed:
            _printed_decimal(self.printed)
        object.__setattr__(self, "paper", _optional_real("paper", self.paper))
        object.__setattr__(self, "ours", _optional_real("ours", self.ours))
        tolerance = _optional_real("tolerance", self.tolerance)
        if tolerance is not None:
            check_nonnegative("tolerance", tolerance)
        object.__setattr__(self, "tolerance", tolerance)
        if self.status not in STATUSES:
            raise ParameterError("status", self.status, "one of " + ", ".join(STATUSES))
        if self.status in EXPLICIT_STATUSES and not self.note.strip():
            raise ParameterError("note", self.note, f"a non-empty reason when status is {self.status!r}")

    @property
    def deviation(self) -> float | None:
        """``ours - paper``, or ``None`` when either is missing."""
        if self.paper is None or self.ours is None:
            return None
        return self.ours - self.paper

    def display(self) -> dict[str, str]:
        """``paper``, ``ours``, ``deviation`` and ``tolerance`` as a reader sees them: the paper's value as
        printed (``printed``, else as the CSV writes it), ours and the deviation to the paper's digits plus one,
        the tolerance to two significant digits. Full precision stays in the CSV."""
        if self.paper is None:
            ours = format_number(self.ours, ".5g")
            return {"paper": "", "ours": ours, "deviation": "", "tolerance": format_number(self.tolerance, ".2g")}
        text = self.printed or _inferred_printed(self.paper)
        return {"paper": text, "ours": format_to_digits(self.ours, text),
                "deviation": format_to_digits(self.deviation, text),
                "tolerance": format_number(self.tolerance, ".2g")}

    def as_dict(self) -> dict[str, Any]:
        """The row as a dict with the CSV columns (including ``deviation`` and ``note``) in order."""
        return {column: getattr(self, column) for column in _ALL_COLUMNS}


def _within(paper: float, ours: float, tolerance: float) -> bool:
    """|ours - paper| <= tolerance, forgiving the rounding error of the subtraction itself.

    Without the slack, ``3.375`` against ``3.37`` +- 0.005 would depend on how the two decimals happen
    to round to binary; with it the boundary is inclusive, as intended.
    """
    slack = 4.0 * math.ulp(max(abs(paper), abs(ours), tolerance))
    return abs(ours - paper) <= tolerance + slack


def compare(
    table: str,
    row: str,
    quantity: str,
    unit: str,
    paper: float | None,
    ours: float | None,
    tolerance: float | None,
    note: str = "",
    status: str | None = None,
    printed: str = "",
) -> ScoreRow:
    """Make a :class:`ScoreRow`, setting ``status`` from the comparison.

    Without ``status``, ``paper``, ``ours`` and ``tolerance`` must all be given (finite, tolerance
    >= 0) and the status is ``match`` when |ours - paper| <= tolerance, else ``mismatch``.
    With ``status="erratum"`` or ``status="unreproducible"`` that status is kept whatever the numbers
    (any of which may then be ``None``), and ``note`` must give the reason. ``printed`` is the paper's value
    as the paper prints it (its digits set how the report shows the row; see :meth:`ScoreRow.display`).
    Raises :class:`ParameterError` otherwise.
    """
    if status is not None:
        if status not in EXPLICIT_STATUSES:
            raise ParameterError(
                "status", status, "None (decided by comparison) or one of " + ", ".join(EXPLICIT_STATUSES)
            )
        if not isinstance(note, str) or not note.strip():
            raise ParameterError("note", note, f"a non-empty reason when status is {status!r}")
        return ScoreRow(table, row, quantity, unit, paper, ours, tolerance, status, note, printed)
    values = {
        "paper": _optional_real("paper", paper),
        "ours": _optional_real("ours", ours),
        "tolerance": _optional_real("tolerance", tolerance),
    }
    for name, value in values.items():
        if value is None:
            raise ParameterError(
                name, value, "a finite number (or pass status='unreproducible' with a note saying why it is missing)"
            )
    p, o, t = values["paper"], values["ours"], values["tolerance"]
    assert p is not None and o is not None and t is not None
    t = check_nonnegative("tolerance", t)
    decided = "match" if _within(p, o, t) else "mismatch"
    return ScoreRow(table, row, quantity, unit, p, o, t, decided, note, printed)


class Scorecard(Sequence[ScoreRow]):
    """An immutable sequence of :class:`ScoreRow`; ``+`` concatenates, slicing gives a Scorecard."""

    __slots__ = ("_rows",)

    def __init__(self, rows: Iterable[ScoreRow] = ()) -> None:
        rows = tuple(rows)
        for index, item in enumerate(rows):
            if not isinstance(item, ScoreRow):
                raise ParameterTypeError(f"rows[{index}]", item, "a ScoreRow")
        self._rows: tuple[ScoreRow, ...] = rows

    @property
    def rows(self) -> tuple[ScoreRow, ...]:
        """The rows as a tuple."""
        return self._rows

    def __len__(self) -> int:
        return len(self._rows)

    @overload
    def __getitem__(self, index: int) -> ScoreRow: ...
    @overload
    def __getitem__(self, index: slice) -> Scorecard: ...
    def __getitem__(self, index: int | slice) -> ScoreRow | Scorecard:
        if isinstance(index, slice):
            return Scorecard(self._rows[index])
        return self._rows[index]

    def __iter__(self) -> Iterator[ScoreRow]:
        return iter(self._rows)

    def __add__(self, other: object) -> Scorecard:
        if isinstance(other, Scorecard):
            return Scorecard(self._rows + other._rows)
        if isinstance(other, tuple | list):
            return Scorecard(self._rows + tuple(other))
        return NotImplemented

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Scorecard):
            return self._rows == other._rows
        return NotImplemented

    def __hash__(self) -> int:
        return hash(self._rows)

    def __repr__(self) -> str:
        return f"Scorecard({len(self)} rows: {self.summary()})"

    def summary(self) -> dict[str, int]:
        """Number of rows per status, every status present (zeros included), in :data:`STATUSES` order."""
        counts = dict.fromkeys(STATUSES, 0)
        for row in self._rows:
            counts[row.status] += 1
        return counts

    def to_frame(self) -> pd.DataFrame:
        """A pandas DataFrame with columns ``table,row,quantity,unit,paper,ours,deviation,tolerance,status,note``.

        Missing numbers are NaN in float64 columns.
        """
        import pandas as pd

        data: dict[str, list[Any]] = {column: [] for column in _ALL_COLUMNS}
        for row in self._rows:
            for column, value in row.as_dict().items():
                data[column].append(value)
        frame = pd.DataFrame({column: pd.Series(values, dtype=object) for column, values in data.items()})
        for column in _NUMERIC:
            frame[column] = pd.to_numeric(frame[column].astype("float64"))
        for column in _ALL_COLUMNS:
            if column not in _NUMERIC:
                frame[column] = frame[column].astype(str)
        return frame[list(_ALL_COLUMNS)]

    def _formatted(self, float_format: str) -> list[list[str]]:
        out = []
        for row in self._rows:
            record = row.as_dict()
            out.append(
                [
                    format_number(record[column], float_format) if column in _NUMERIC else record[column]
                    for column in _ALL_COLUMNS
                ]
            )
        return out

    def to_csv(self, float_format: str = FLOAT_FORMAT) -> str:
        """The CSV text: header ``table,row,quantity,unit,paper,ours,deviation,tolerance,status,note``.

        Floats are written with ``format(value, float_format)`` (10 significant digits by default),
        missing values as empty cells, ``\\n`` line endings, minimal quoting: the same rows always
        give the same bytes.
        """
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n", quoting=csv.QUOTE_MINIMAL)
        writer.writerow(_ALL_COLUMNS)
        writer.writerows(self._formatted(float_format))
        return buffer.getvalue()

    def write_csv(self, path: str | os.PathLike[str], float_format: str = FLOAT_FORMAT) -> Path:
        """Write :meth:`to_csv` to ``path`` (UTF-8, atomically); return the path."""
        return write_text_atomic(path, self.to_csv(float_format))

    def to_markdown(self, float_format: str = FLOAT_FORMAT, shown: bool = False) -> str:
        """A GitHub-flavoured Markdown table of all columns, numbers right-aligned, ending with a newline;
        ``shown``: the numbers as a reader sees them (:meth:`ScoreRow.display`) instead of ``float_format``."""
        rows = self._formatted(float_format)
        if shown:
            numeric = [i for i, c in enumerate(_ALL_COLUMNS) if c in _NUMERIC]
            for cells, row in zip(rows, self._rows):
                display = row.display()
                for i in numeric:
                    cells[i] = display[_ALL_COLUMNS[i]]
        return md_table(_ALL_COLUMNS, rows, [c in _NUMERIC for c in _ALL_COLUMNS])
