"""Measured floor accelerations from CSV files into :class:`~railtune.comfort.time_history.ComfortAccumulator`.

A file is read in blocks of rows (bounded memory for any length) and checked as it goes; each problem is one
:class:`~railtune.errors.ParameterError` naming the file, the column and where:

* the named columns exist (a header may carry a unit in brackets, ``az [g]``; the column is then ``az``);
* units: ``m/s2`` or ``g`` for accelerations (from ``units`` or the headers; headers that disagree with each other
  or with ``units`` are refused as mixed units), ``rad/s`` or ``deg/s`` for the roll rate;
* time strictly increasing, no gaps (a step more than 1.5 times the nominal one), no NaN or infinite values;
* sampling rate: the nominal rate is the median step of the first block; at least 40 Hz (W_b reaches 20 Hz),
  with a warning below 200 Hz. Times that are not uniform to 1e-6 of a step, or a rate that is not an integer
  number of Hz, are resampled by linear interpolation onto a uniform grid at the rounded rate (warning);
* length: at least one 5-s window (else refused); under 5 min a warning (EN 12299 evaluates 5-min zones).
"""

from __future__ import annotations

import contextlib
import os
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from railtune.comfort.ride_quality import G
from railtune.comfort.time_history import CHANNELS, ComfortAccumulator, ComfortResult
from railtune.errors import ParameterError, check_choice

__all__ = ["ACCEL_UNITS", "ROLL_UNITS", "MIN_RATE_HZ", "comfort_from_csv", "split_unit"]

ACCEL_UNITS = ("m/s2", "g")
ROLL_UNITS = ("rad/s", "deg/s")
MIN_RATE_HZ = 40
_WARN_RATE_HZ = 200
_GAP_FACTOR = 1.5
_UNIFORM_TOL = 1e-6
_UNIT_ALIASES = {"m/s2": "m/s2", "m/s^2": "m/s2", "m/s²": "m/s2", "ms-2": "m/s2", "m s-2": "m/s2", "g": "g",
                 "rad/s": "rad/s", "deg/s": "deg/s", "°/s": "deg/s"}
_UNIT_RE = re.compile(r"^\s*(.*?)\s*[\[(]\s*([^\])]*?)\s*[\])]\s*$")


def split_unit(header: str) -> tuple[str, str | None]:
    """``"az [m/s^2]"`` → ``("az", "m/s2")``; a header without brackets → ``(header, None)``."""
    m = _UNIT_RE.match(header)
    if not m:
        return header.strip(), None
    unit = m.group(2).strip()
    return m.group(1), _UNIT_ALIASES.get(unit.lower(), unit)


@dataclass(frozen=True)
class _Columns:
    names: dict[str, str]          # role (time, channel or roll_rate) → header in the file
    scale: dict[str, float]        # role → factor to SI


def _resolve(path: Path, header: Sequence[str], wanted: Mapping[str, str], units: str | None,
             roll_units: str) -> tuple[_Columns, list[str]]:
    by_name: dict[str, tuple[str, str | None]] = {}
    for h in header:
        base, unit = split_unit(h)
        by_name.setdefault(h.strip(), (h, unit))
        by_name.setdefault(base, (h, unit))
    names, found_units = {}, {}
    for role, col in wanted.items():
        if col not in by_name:
            raise ParameterError(f"{path.name}: column", col, "one of the header's columns: " + ", ".join(header))
        names[role], found_units[role] = by_name[col]
    accel = {r: u for r, u in found_units.items() if r in CHANNELS and u is not None}
    distinct = sorted(set(accel.values()))
    if len(distinct) > 1 or any(u not in ACCEL_UNITS for u in distinct):
        shown = ", ".join(f"{names[r]}" for r in accel)
        raise ParameterError(f"{path.name}: units", shown, "one acceleration unit for every column (m/s2 or g), "
                             "not mixed units")
    if units is not None and distinct and distinct[0] != units:
        raise ParameterError(f"{path.name}: units", f"--units {units} but header {distinct[0]}",
                             "the same unit on the command line and in the header")
    unit = units or (distinct[0] if distinct else "m/s2")
    scale = {r: (G if unit == "g" else 1.0) for r in names if r in CHANNELS}
    notes = [f"accelerations in {unit}" + (" (from the header)" if units is None and distinct else "")]
    if "roll_rate" in names:
        ru = found_units.get("roll_rate") or roll_units
        ru = check_choice(f"{path.name}: roll-rate unit", ru, ROLL_UNITS)
        scale["roll_rate"] = np.pi / 180.0 if ru == "deg/s" else 1.0
    scale["time"] = 1.0
    return _Columns(names, scale), notes


def _blocks(path: Path, cols: _Columns, chunk_rows: int) -> Iterator[tuple[int, dict[str, np.ndarray]]]:
    usecols = list(dict.fromkeys(cols.names.values()))
    try:
        with pd.read_csv(path, usecols=usecols, chunksize=chunk_rows, dtype=float, skipinitialspace=True) as reader:
            row = 0
            for chunk in reader:
                out = {role: chunk[h].to_numpy(float) * cols.scale[role] for role, h in cols.names.items()}
                yield row, out
                row += len(chunk)
    except ValueError as exc:   # a non-numeric cell
        raise ParameterError(f"{path.name}: values", str(exc).splitlines()[0][:120], "numbers in every column") \
            from None


def _check_finite(path: Path, cols: _Columns, row0: int, block: Mapping[str, np.ndarray]) -> None:
    for role, v in block.items():
        bad = ~np.isfinite(v)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            run = int(np.argmin(bad[i:])) if not bad[i:].all() else int(bad[i:].size)
            raise ParameterError(f"{path.name}: column {cols.names[role]}",
                                 f"{int(bad.sum())} NaN/inf values, the first run of {run} from data row "
                                 f"{row0 + i + 1}", "finite numbers (fill or cut the gap before evaluating)")


def comfort_from_csv(path: str | os.PathLike[str], time: str, channels: Mapping[str, str],
                     roll_rate: str | None = None, units: str | None = None, roll_units: str = "rad/s",
                     chunk_rows: int = 200_000, **options) -> ComfortResult:
    """EN 12299 indices of one CSV file (module docstring).

    ``channels`` maps channel names (:data:`~railtune.comfort.time_history.CHANNELS`: ``xp``, ``yp``, ``zp``,
    ``ya``, ``za``, ``xd``) to column names; ``options`` go to :class:`ComfortAccumulator` (``transitions``,
    ``wb``, ``method``, ``percentile_method``, ``pde_constants``, ``lateral_prefilter``)."""
    if not channels:
        raise ParameterError("channels", "none", "at least one of --x, --y, --z")
    if units is not None:
        units = check_choice("--units", units, ACCEL_UNITS)
    roll_units = check_choice("--roll-units", roll_units, ROLL_UNITS)
    p = Path(path)
    if not p.is_file():
        raise ParameterError("file", str(p), "an existing CSV file")
    try:
        header = list(pd.read_csv(p, nrows=0).columns)
    except (pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise ParameterError(f"{p.name}", type(exc).__name__, "a CSV file with a header row") from None
    wanted = {"time": time, **dict(channels)}
    if roll_rate is not None:
        wanted["roll_rate"] = roll_rate
    cols, notes = _resolve(p, header, wanted, units, roll_units)
    warnings: list[str] = []
    chans = [c for c in CHANNELS if c in channels]
    with contextlib.closing(_blocks(p, cols, chunk_rows)) as blocks:   # closes the file when a check fails
        acc = _feed_all(p, cols, blocks, chans, options, warnings)
    try:
        return acc.result(warnings=[*notes, *warnings])
    except ParameterError as exc:
        if exc.name == "duration":
            raise ParameterError(f"{p.name}: duration", exc.value, exc.valid) from None
        raise


def _feed_all(p: Path, cols: _Columns, blocks, chans: list[str], options: dict,
              warnings: list[str]) -> ComfortAccumulator:
    """Check and feed every block; resampling notes are appended to ``warnings``."""
    acc: ComfortAccumulator | None = None
    fs, dt, t_first = 0, 1.0, 0.0
    uniform = True
    carry: dict[str, float] | None = None          # last sample, for interpolation across blocks
    next_k = 0                                      # index of the next uniform output sample
    for row0, block in blocks:
        _check_finite(p, cols, row0, block)
        t = block["time"]
        full_t = t if carry is None else np.concatenate([[carry["time"]], t])
        first_row = row0 + (1 if carry is None else 0)      # data row (1-based) of full_t[0]
        if full_t.size < 2:
            raise ParameterError(f"{p.name}: rows", int(full_t.size), "at least 2 samples")
        steps = np.diff(full_t)
        if np.any(steps <= 0):
            i = int(np.flatnonzero(steps <= 0)[0])
            raise ParameterError(f"{p.name}: column {cols.names['time']}", f"{full_t[i + 1]:g} after "
                                 f"{full_t[i]:g} (data row {first_row + i + 1})", "strictly increasing times")
        if acc is None:
            rate = 1.0 / float(np.median(steps))
            if rate < MIN_RATE_HZ:
                raise ParameterError(f"{p.name}: sampling rate", f"{rate:.4g} Hz", f">= {MIN_RATE_HZ} Hz")
            fs = int(round(rate))
            dt = 1.0 / fs
            if rate < _WARN_RATE_HZ:
                warnings.append(f"sampling rate {rate:.4g} Hz < {_WARN_RATE_HZ} Hz: the digital weightings lose "
                                "accuracy towards Nyquist (docs/conventions.md, EN 12299 weightings)")
            t_first = float(t[0])
            acc = ComfortAccumulator(fs, chans, **options)
        if np.any(steps > _GAP_FACTOR * dt):
            i = int(np.flatnonzero(steps > _GAP_FACTOR * dt)[0])
            raise ParameterError(f"{p.name}: column {cols.names['time']}", f"a gap of {steps[i]:.6g} s after "
                                 f"t = {full_t[i]:.6g} s (data row {first_row + i})",
                                 f"steps of {dt:.6g} s (none over {_GAP_FACTOR:g} steps; split the file there)")
        # uniform already: feed as is; else interpolate onto t_first + k dt
        grid_t = t_first + (next_k + np.arange(t.size)) * dt
        if uniform and np.max(np.abs(t - grid_t)) <= _UNIFORM_TOL * dt:
            acc.feed({c: block[c] for c in chans}, roll_rate=block.get("roll_rate"))
            next_k += t.size
        else:
            if uniform:
                uniform = False
                warnings.append(f"times are not uniform at {fs} Hz: resampled by linear interpolation")
            src = {k: (v if carry is None else np.concatenate([[carry[k]], v])) for k, v in block.items()}
            k_end = int(np.floor((float(t[-1]) - t_first) / dt + 1e-9))
            tk = t_first + np.arange(next_k, k_end + 1) * dt
            out = {k: np.interp(tk, src["time"], v) for k, v in src.items() if k != "time"}
            acc.feed({c: out[c] for c in chans}, roll_rate=out.get("roll_rate"))
            next_k = k_end + 1
        carry = {k: float(v[-1]) for k, v in block.items()}
    if acc is None:
        raise ParameterError(f"{p.name}: rows", 0, "at least 2 samples")
    return acc
