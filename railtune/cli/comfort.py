"""``railtune comfort FILE.csv [FILE.csv ...] --time t --x ax --y ay --z az [...] [--json] [--out DIR]``, and
``railtune comfort --model KIND --controller FAMILY --set ... --duration S --seed N [--json] [--out DIR]``.

Parses the command line and hands over: :func:`railtune.comfort.measured.comfort_from_csv` reads and checks
each file and computes the EN 12299 indices; a model run is built by the spec layer
(:func:`railtune.spec.assessment`) and run by :func:`railtune.metrics.simulated_comfort.simulated_comfort`;
:func:`railtune.studies.comfort_outputs.write_comfort_outputs` writes a results folder (one sub-folder per file
or floor position when there are several).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from railtune.cli.args import parse_assignments
from railtune.errors import ParameterError

__all__ = ["add_comfort_parser", "comfort_command"]

#: CLI flag → channel of :data:`railtune.comfort.time_history.CHANNELS`.
CHANNEL_FLAGS = {"x": "xp", "y": "yp", "z": "zp", "seat_y": "ya", "seat_z": "za", "back_x": "xd"}


def add_comfort_parser(sub) -> None:
    c = sub.add_parser("comfort", help="EN 12299 comfort indices (N_MV, N_VA, N_VD, C_C, P_DE, P_CT) of measured "
                       "accelerations in CSV files")
    c.add_argument("files", nargs="*", metavar="FILE.csv", help="CSV file(s) with a header row")
    c.add_argument("--time", metavar="COL", help="time column [s] (measured files)")
    c.add_argument("--model", metavar="KIND", help="instead of files: a seeded time-domain run of a vehicle model "
                   "(quarter-car, side-view, tilt)")
    c.add_argument("--controller", default="passive", help="with --model: the controller family (default passive)")
    c.add_argument("--set", nargs="*", action="extend", default=[], metavar="NAME=VALUE",
                   help="with --model: model, track and controller parameters, as railtune assess")
    c.add_argument("--duration", type=float, default=300.0, help="with --model: run length [s] (default 300)")
    c.add_argument("--seed", type=int, default=1, help="with --model: seed of the track realisation (default 1)")
    c.add_argument("--dt", type=float, default=2e-3, help="with --model: time step [s] (default 0.002)")
    c.add_argument("--track-file", metavar="CSV", help="with --model: measured track geometry instead of the spectrum")
    c.add_argument("--track-distance", default="distance", metavar="COL", help="its distance column [m]")
    c.add_argument("--track-z", default="z", metavar="COL", help="its vertical irregularity column")
    c.add_argument("--track-units", default="mm", help="mm (default) or m")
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


def _model_command(args: argparse.Namespace, options: dict) -> tuple[list[dict], list[Path]]:
    # imported here, not at the top: railtune.cli.main imports this module to add the parser, and these cost
    # 0.3-0.5 s each (pandas, scipy.signal, matplotlib; measured) that other commands must not pay
    from railtune.metrics.simulated_comfort import simulated_comfort
    from railtune.spec import assessment
    from railtune.studies.comfort_outputs import comfort_json, write_comfort_outputs
    from railtune.track import MeasuredTrack

    if args.files:
        raise ParameterError("files", ", ".join(args.files), "no files with --model (a model run or measured files)")
    a = assessment(args.model, args.controller, parse_assignments(args.set), source="cli")
    opts = {k: v for k, v in options.items() if k in ("wb", "method", "percentile_method")}
    track = (MeasuredTrack.from_csv(args.track_file, args.track_distance, args.track_z, units=args.track_units)
             if args.track_file else None)
    runs = simulated_comfort(a.evaluator(), a.controller, args.seed, args.duration, args.dt, track=track, **opts)
    results, written = [], []
    for position, (res, spectral) in runs.items():
        how = f"track {args.track_file}" if track is not None else f"seed {args.seed}"
        source = f"{args.model}/{args.controller} {position} ({how}, {args.duration:g} s)"
        data = {**comfort_json(res, source), "model": args.model, "position": position, "n_mv_spectral": spectral}
        results.append(data)
        if args.out:
            out = Path(args.out) / position if len(runs) > 1 else Path(args.out)
            config = {"model": args.model, "controller": args.controller, "set": list(args.set), "seed": args.seed,
                      "track_file": args.track_file,
                      "duration_s": args.duration, "dt_s": args.dt, "position": position, **opts}
            written += write_comfort_outputs(res, out, source, config, extra={"n_mv_spectral": spectral})
    return results, written


def comfort_command(args: argparse.Namespace) -> tuple[list[dict], list[Path]]:
    """(one JSON object per file or floor position, files written)."""
    # imported here for start-up time (see _model_command)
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
    if args.model:
        return _model_command(args, options)
    if not args.files:
        raise ParameterError("files", "none", "one or more CSV files, or --model KIND")
    if not args.time:
        raise ParameterError("--time", None, "the time column of the files")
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
