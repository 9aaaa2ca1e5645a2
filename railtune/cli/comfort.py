"""``railtune comfort FILE.csv [FILE.csv ...] --time t --x ax --y ay --z az [...] [--json] [--out DIR]``.

Parses the command line and hands over: :func:`railtune.comfort.measured.comfort_from_csv` reads and checks
each file and computes the EN 12299 indices; :func:`railtune.studies.comfort_outputs.write_comfort_outputs`
writes a results folder (one sub-folder per file when several are given).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from railtune.errors import ParameterError

__all__ = ["add_comfort_parser", "comfort_command"]

#: CLI flag → channel of :data:`railtune.comfort.time_history.CHANNELS`.
CHANNEL_FLAGS = {"x": "xp", "y": "yp", "z": "zp", "seat_y": "ya", "seat_z": "za", "back_x": "xd"}


def add_comfort_parser(sub) -> None:
    c = sub.add_parser("comfort", help="EN 12299 comfort indices (N_MV, N_VA, N_VD, C_C, P_DE, P_CT) of measured "
                       "accelerations in CSV files")
    c.add_argument("files", nargs="+", metavar="FILE.csv", help="CSV file(s) with a header row")
    c.add_argument("--time", required=True, metavar="COL", help="time column [s]")
    c.add_argument("--x", metavar="COL", help="floor longitudinal acceleration (W_d)")
    c.add_argument("--y", metavar="COL", help="floor lateral acceleration (W_d)")
    c.add_argument("--z", metavar="COL", help="floor vertical acceleration (W_b)")
    c.add_argument("--seat-y", metavar="COL", help="seat-pan lateral acceleration (N_VA)")
    c.add_argument("--seat-z", metavar="COL", help="seat-pan vertical acceleration (N_VA)")
    c.add_argument("--back-x", metavar="COL", help="seat-back longitudinal acceleration (N_VA, W_c)")
    c.add_argument("--roll-rate", metavar="COL", help="body roll rate, for P_CT with --transition")
    c.add_argument("--roll-units", default="rad/s", help="rad/s (default) or deg/s")
    c.add_argument("--transition", action="append", default=[], metavar="START:END",
                   help="a curve transition [s] for P_CT (repeatable)")
    c.add_argument("--units", default=None, help="m/s2 or g (default: from the headers, else m/s2)")
    c.add_argument("--wb", default="en", help="W_b variant: en (EN-labelled codes, default) or iso (ISO 2631-4/8041)")
    c.add_argument("--weighting-method", default="matched", help="digital weightings: matched (default) or bilinear")
    c.add_argument("--percentile", default="linear", help="percentile rule: linear (default), higher or nearest")
    c.add_argument("--pde-constants", nargs=3, type=float, default=None, metavar=("A", "B", "C"),
                   help="P_DE constants (default 16.62 27.01 37.0, recalled)")
    c.add_argument("--json", action="store_true", help="print the indices as JSON (a list for several files)")
    c.add_argument("--out", default=None, metavar="DIR", help="write a results folder (report, tables, figures)")


def _transition(text: str) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in text.split(":"))
    except ValueError:
        raise ParameterError("--transition", text, "START:END in seconds") from None
    return a, b


def comfort_command(args: argparse.Namespace) -> tuple[list[dict], list[Path]]:
    """(one JSON object per file, files written)."""
    from railtune.comfort.en12299 import PDE_CONSTANTS
    from railtune.comfort.measured import comfort_from_csv
    from railtune.studies.comfort_outputs import comfort_json, write_comfort_outputs

    channels = {ch: getattr(args, flag) for flag, ch in CHANNEL_FLAGS.items() if getattr(args, flag)}
    wb = {"en": "en12299_wb", "iso": "en12299_wb_iso"}.get(args.wb)
    if wb is None:
        raise ParameterError("--wb", args.wb, "en or iso")
    options = {"wb": wb, "method": args.weighting_method, "percentile_method": args.percentile,
               "pde_constants": tuple(args.pde_constants) if args.pde_constants else PDE_CONSTANTS,
               "transitions": [_transition(t) for t in args.transition]}
    results, written = [], []
    several = len(args.files) > 1
    stems = [Path(f).stem for f in args.files]
    if several and len(set(stems)) < len(stems):
        raise ParameterError("files", ", ".join(args.files), "files with distinct names (one sub-folder each)")
    for f in args.files:
        r = comfort_from_csv(f, args.time, channels, roll_rate=args.roll_rate, units=args.units,
                             roll_units=args.roll_units, **options)
        results.append(comfort_json(r, str(f)))
        if args.out:
            out = Path(args.out) / Path(f).stem if several else Path(args.out)
            config = {"file": str(f), "time": args.time, "channels": channels, "roll_rate": args.roll_rate,
                      "units": args.units, "roll_units": args.roll_units, **options}
            written += write_comfort_outputs(r, out, str(f), config)
    return results, written
