"""The ``railtune`` command.

    railtune assess quarter-car --controller self-zero-skyhook --set c_t=79.61e3 w_fc=1.59 [--json]
    railtune assess tilt --controller pid --set kp=0.2 ti=0.4 td=0.1 [--json]
    railtune sweep quarter-car --controller self-zero-skyhook --grid c_t=40e3:300e3:25 w_fc=0.3:3:25 --out DIR
    railtune reproduce fo-skyhook-2018|tilt-pid-2017|all --out results
    railtune run STUDY.toml --out DIR [--quick]
    railtune compare-scorecards OLD NEW [--rtol 1e-6]
    railtune describe [KIND] [--controller FAMILY]     # vehicles, scenarios, families, their parameters
    railtune describe --markdown                       # all of them as Markdown (docs/parameters.md)
    railtune plugins                                   # installed plugins (entry points railtune.plugins)
    railtune comfort RUN.csv --time t --x ax --y ay --z az [--json] [--out DIR]   # EN 12299 of measured data
    railtune comfort --model side-view --controller skyhook --set c_t=190e3 --duration 600 --seed 1   # of a model
    railtune --no-plugins ...                          # do not load plugins (also RAILTUNE_DISABLE_PLUGIN_AUTOLOAD=1)
    railtune --version

Bad input exits with status 2 and one line naming the parameter, its value and the valid range.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import warnings
from collections.abc import Sequence

from railtune.cli.args import parse_assignments
from railtune.cli.comfort import add_comfort_parser
from railtune.cli.explore import add_explore_parser
from railtune.errors import RailtuneError, RailtuneWarning
from railtune.progress import quiet

__all__ = ["main", "parse_assignments"]


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as one line and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise _UsageError(message)


class _UsageError(Exception):
    pass


def _version() -> str:
    from importlib import metadata

    try:
        return metadata.version("railtune")
    except metadata.PackageNotFoundError:      # pragma: no cover - running from an uninstalled tree
        return "unknown (not installed)"


def _build_parser() -> _Parser:
    p = _Parser(prog="railtune", description="Design, tune and assess active railway suspension controllers.")
    p.add_argument("--version", action="version", version=f"railtune {_version()}",
                   help="print the installed railtune version and exit")
    p.add_argument("--quiet", action="store_true",
                   help="no progress bars, anywhere on the line (they are drawn only on a terminal anyway; also "
                        "RAILTUNE_QUIET=1)")
    p.add_argument("--no-plugins", action="store_true",
                   help="do not load plugins from installed packages (entry points railtune.plugins)")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    a = sub.add_parser("assess", help="evaluate one design point")
    a.add_argument("model", help="a vehicle kind: quarter-car, tilt or a plugin's (railtune describe lists them)")
    a.add_argument("--controller", required=True,
                   help="a controller family of the vehicle (railtune describe KIND lists them)")
    # action="extend": repeated flags (--set a=1 --set b=2) accumulate instead of the last one winning
    a.add_argument("--set", nargs="*", action="extend", default=[], metavar="NAME=VALUE",
                   help="model, track and controller parameters (the flag may be repeated)")
    a.add_argument("--json", action="store_true", help="print one JSON object")
    w = sub.add_parser("sweep", help="evaluate a grid of design points (CSV + figure)")
    w.add_argument("model", help="a vehicle kind of the vertical evaluation: quarter-car or a plugin's")
    w.add_argument("--controller", required=True)
    w.add_argument("--grid", nargs="+", action="extend", default=[], metavar="NAME=START:STOP:COUNT")
    w.add_argument("--set", nargs="*", action="extend", default=[], metavar="NAME=VALUE")
    w.add_argument("--out", required=True)
    w.add_argument("--dask", default=None, metavar="tcp://HOST:PORT",
                   help="Dask scheduler (default: $RAILTUNE_DASK, else local cores)")
    w.add_argument("--workers", type=int, default=None, help="local worker processes (default: all cores)")
    r = sub.add_parser("reproduce", help="reproduce a paper's tables and figures")
    r.add_argument("study", help="fo-skyhook-2018, tilt-pid-2017 or all")
    r.add_argument("--out", default="results", help="output folder (default: results)")
    r.add_argument("--seed", type=int, default=None, help="seed of the multi-start optimisations")
    r.add_argument("--quick", action="store_true", help="small grids and few starts (tests)")
    r.add_argument("--dask", default=None, metavar="tcp://HOST:PORT",
                   help="Dask scheduler (default: $RAILTUNE_DASK, else local cores)")
    r.add_argument("--workers", type=int, default=None, help="local worker processes (default: all cores)")
    rs = sub.add_parser("run", help="run a study file (TOML): own vehicle, controllers, design, sweep, robustness")
    rs.add_argument("study_file", metavar="STUDY.toml", help="the study file (docs/study-files.md)")
    rs.add_argument("--out", default="results", help="output folder; writes OUT/<study name>/ (default: results)")
    rs.add_argument("--quick", action="store_true", help="small settings: 1 start, 9 plants, 3 points per sweep axis")
    rs.add_argument("--dask", default=None, metavar="tcp://HOST:PORT",
                    help="Dask scheduler for the study's solves (default: $RAILTUNE_DASK, else local cores)")
    rs.add_argument("--workers", type=int, default=None,
                    help="local worker processes for the study's solves (default: all cores)")
    c = sub.add_parser("compare-scorecards", help="list the scorecard cells that differ between two results folders "
                       "(exit 1 when any differ)")
    c.add_argument("old", help="results folder (or folder of scorecard CSVs) to compare against")
    c.add_argument("new", help="results folder (or folder of scorecard CSVs) to check")
    c.add_argument("--rtol", type=float, default=1e-6, help="relative tolerance on 'ours' (default 1e-6)")
    d = sub.add_parser("describe", help="list vehicles, scenarios and controller families with their parameters")
    d.add_argument("model", nargs="?", default=None, help="a vehicle kind (default: list them all)")
    d.add_argument("--controller", default=None, help="also the parameters of this family")
    d.add_argument("--markdown", action="store_true",
                   help="every vehicle, scenario, family and metric as Markdown (docs/parameters.md)")
    sub.add_parser("plugins", help="list the plugins loaded from installed packages")
    add_comfort_parser(sub)
    add_export_parser(sub)
    add_explore_parser(sub)
    return p


def add_export_parser(sub) -> None:
    e = sub.add_parser("export", help="a designed controller for the train: C99 code (init/step/reset, test "
                       "vectors, check program) or an FMI 2.0 co-simulation FMU built from it")
    e.add_argument("target", help="what to write: c, fmu")
    e.add_argument("--model", default="quarter-car", help="vehicle kind the controller is designed for "
                   "(quarter-car, tilt, side-view; default quarter-car)")
    e.add_argument("--controller", default=None, help="controller family (railtune describe KIND)")
    e.add_argument("--study", default=None, metavar="FILE", help="instead of --controller: a study file's controller")
    e.add_argument("--name", default=None, help="with --study: which [controllers.NAME] (default: the only one)")
    e.add_argument("--set", nargs="*", action="extend", default=[], metavar="NAME=VALUE",
                   help="controller (and vehicle) parameters, as railtune assess")
    e.add_argument("--fs", type=float, required=True, help="sample rate [Hz]")
    e.add_argument("--method", default="tustin", help="discretisation: tustin (default), zoh, matched")
    e.add_argument("--prewarp-hz", type=float, default=None, help="Tustin prewarp frequency [Hz] (default none)")
    e.add_argument("--prefix", default="controller", help="C identifier prefix and file stem; the FMU's model "
                   "identifier (default controller)")
    e.add_argument("--fixed", default=None, metavar="W", help="fixed-point C: W-bit words (8-32), l1-scaled"
                   " Q formats per section, 64-bit accumulators, the error bound in the header (default: double);"
                   " auto: the smallest W keeping the ride quality with the rounding noise within --tolerance")
    e.add_argument("--both-bogies", action="store_true", help="side view, a local controller: one two-channel "
                   "controller for both bogies (y[2] -> u[2]) instead of one SISO controller run once per bogie")
    e.add_argument("--tolerance", type=float, default=None, help="with --fixed auto: the relative tolerance on the "
                   "ride quality (default 0.01)")
    e.add_argument("--full-scale", type=float, default=1.0, metavar="Y", help="with --fixed: the measurement's range"
                   " |y| <= Y in its unit (default 1)")
    e.add_argument("--horizon-s", type=float, default=None, metavar="T", help="with --fixed: the longest run [s] the"
                   " scaling must hold for (needed when the controller integrates)")
    e.add_argument("--out", required=True, help="output folder (written atomically)")


def _compare(args: argparse.Namespace) -> int:
    from railtune.errors import check_positive
    from railtune.report.compare import compare_scorecards

    changes = compare_scorecards(args.old, args.new, rtol=check_positive("--rtol", args.rtol))
    for ch in changes:
        print(ch)
    print(f"{len(changes)} cell(s) differ")
    return 1 if changes else 0


def _run(args: argparse.Namespace) -> int:
    from railtune.studies.files import run_study_file

    # the local cores unless told otherwise ($RAILTUNE_DASK or --dask: a cluster)
    workers = args.workers if args.workers is not None or args.dask else os.cpu_count() or 1
    for path in run_study_file(args.study_file, args.out, quick=args.quick, dask=args.dask, workers=workers):
        print(f"wrote {path}")
    return 0


def _json_value(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _assess(args: argparse.Namespace) -> int:
    from railtune.cli.assess import assess_command

    result = assess_command(args.model, args.controller, parse_assignments(args.set))
    if args.json:
        print(json.dumps({k: _json_value(v) for k, v in result.items()}))
    else:
        width = max(len(k) for k in result)
        for k, v in result.items():
            shown = "null" if v is None else (f"{v:.6g}" if isinstance(v, float) else str(v).lower())
            print(f"{k:<{width}}  {shown}")
    return 0


def _comfort(args: argparse.Namespace) -> int:
    from railtune.cli.comfort import comfort_command

    results, written = comfort_command(args)
    if args.json:
        print(json.dumps(results[0] if len(results) == 1 else results))
    else:
        for r in results:
            print(f"{r['file']}: N_MV {r['n_mv']:.3f} ({r['classification']})"
                  + "".join(f", {k} {r[k]:.3f}" for k in ("n_vd", "n_va", "cc_x_max", "cc_y_max", "cc_z_max",
                                                          "p_de_max") if isinstance(r[k], float))
                  + (f", P_CT standing {r['p_ct']['standing']:.2f} %" if r["p_ct"] else "")
                  + (f", spectral N_MV {r['n_mv_spectral']:.3f}" if isinstance(r.get("n_mv_spectral"), float) else ""))
            for w in r["warnings"]:
                print(f"  note: {w}")
    for path in written:
        print(f"wrote {path}", file=sys.stderr if args.json else sys.stdout)
    return 0


def _export(args: argparse.Namespace) -> int:
    from railtune.cli.export import export_command

    written, warned, notes = export_command(args)
    for note in warned:
        print(f"railtune: warning: {note}", file=sys.stderr)
    for note in notes:
        print(f"railtune: {note}")
    for path in written:
        print(f"wrote {path}")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    # here, as every command's own imports: railtune.parallel alone is ~10 ms of each command's start-up
    from railtune.parallel import engine
    from railtune.studies.registry import reproduce

    with engine(args.dask, args.workers):
        paths = reproduce(args.study, args.out, seed=args.seed, quick=args.quick)
    for path in paths:
        print(f"wrote {path}")
    return 0


def _one_line_warnings(message, category, filename, lineno, file=None, line=None) -> None:
    """The package's own warnings as ``railtune: warning: …`` (one line, no source line); others as Python
    shows them."""
    if issubclass(category, RailtuneWarning):
        print(f"railtune: warning: {message}", file=sys.stderr)
    else:
        _python_showwarning(message, category, filename, lineno, file, line)


_python_showwarning = warnings.showwarning


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    # --quiet anywhere on the line (before or after the subcommand): no progress bars
    silent = "--quiet" in argv
    with warnings.catch_warnings(), quiet(silent):
        warnings.showwarning = _one_line_warnings
        warnings.simplefilter("default", RailtuneWarning)      # printed, whatever filters the caller set
        return _main([a for a in argv if a != "--quiet"])


def _main(argv: Sequence[str] | None) -> int:
    parser = _build_parser()
    try:
        args = parser.parse_args(argv)
        if args.no_plugins:
            from railtune.registry import DISABLE_ENV

            os.environ[DISABLE_ENV] = "1"
        if args.command == "describe":
            from railtune.cli.describe import describe_text, reference_markdown

            sys.stdout.write(reference_markdown() if args.markdown else describe_text(args.model, args.controller))
            return 0
        if args.command == "plugins":
            from railtune.cli.describe import plugins_text

            sys.stdout.write(plugins_text())
            return 0
        if args.command == "assess":
            return _assess(args)
        if args.command == "run":
            return _run(args)
        if args.command == "reproduce":
            return _reproduce(args)
        if args.command == "compare-scorecards":
            return _compare(args)
        if args.command == "comfort":
            return _comfort(args)
        if args.command == "export":
            return _export(args)
        if args.command == "explore":
            from railtune.cli.explore import explore_server

            explore_server(args, parse_assignments(args.set)).run(open_browser=not args.no_browser)
            return 0
        if args.command == "sweep":
            from railtune.cli.sweep import sweep_command

            for path in sweep_command(args.model, args.controller, args.grid, parse_assignments(args.set), args.out,
                                      dask=args.dask, workers=args.workers):
                print(f"wrote {path}")
            return 0
    except _UsageError as exc:
        print(f"railtune: error: {exc}", file=sys.stderr)
        return 2
    except RailtuneError as exc:
        print(f"railtune: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("railtune: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug, not bad input: one line, exit 1 (RAILTUNE_DEBUG=1 shows the traceback)
        if os.environ.get("RAILTUNE_DEBUG"):
            raise
        print(f"railtune: internal error ({type(exc).__name__}): {exc} — please report it; "
              "RAILTUNE_DEBUG=1 shows the traceback", file=sys.stderr)
        return 1
    return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
