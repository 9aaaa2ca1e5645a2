"""``railtune export c``: a designed controller as self-contained C99 code at a sample rate (issue 17).

    railtune export c --model tilt --controller table4 --set row=CF8 --fs 500 --out build/cf8
    railtune export c --model quarter-car --controller self-zero-skyhook --set c_t=79.61e3 w_fc=1.59 \\
        --fs 200 --method tustin --prewarp-hz 5 --out build/iCsky

The command parses and hands over: :func:`railtune.spec.assessment` builds the controller exactly as
``railtune assess`` does (same names, ranges and errors), :func:`railtune.implementation.digital.digital_controller`
discretises it, :func:`railtune.implementation.ccode.c_sources` writes the files; the folder (``controller.h``,
``controller.c``, ``controller_check.c``, ``test_vectors.csv``, ``manifest.json``) is written atomically.
"""

from __future__ import annotations

import argparse
import json
import warnings
from pathlib import Path

from railtune.cli.args import parse_assignments
from railtune.errors import ParameterError
from railtune.implementation.ccode import c_sources
from railtune.implementation.digital import SampleRateWarning, digital_controller
from railtune.report import atomic_output_dir, build_manifest, write_manifest
from railtune.spec import assessment

__all__ = ["export_command", "TARGETS"]

#: What ``railtune export`` writes (its parser is in :mod:`railtune.cli.main`, so start-up imports nothing here).
TARGETS = ("c",)


def export_command(args: argparse.Namespace) -> tuple[list[Path], list[str]]:
    """Write the export; returns the files written and the warnings to show."""
    if args.target not in TARGETS:
        raise ParameterError("target", args.target, "one of " + ", ".join(TARGETS))
    params = parse_assignments(args.set)
    a = assessment(args.model, args.controller, params, source="cli")
    if a.controller is None:
        raise ParameterError("--controller", args.controller, "a family with a controller (not the passive vehicle)")
    provenance = {"railtune design": f"{a.kind} / {a.family.name}: {a.family.describe(a.controller_params)}"}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SampleRateWarning)
        dc = digital_controller(a.controller, args.fs, args.method, args.prewarp_hz,
                                legacy=a.vehicle.legacy_sign_convention, provenance=provenance)
    files = c_sources(dc, {"design": provenance["railtune design"], "vehicle": a.vehicle.title}, args.prefix)
    config = {"target": args.target, "model": a.kind, "controller": a.family.name, "parameters": params,
              "fs_hz": dc.fs, "method": dc.method, "prewarp_hz": dc.prewarp_hz, "prefix": args.prefix,
              "sections": dc.sos.tolist()}
    final = Path(args.out)
    with atomic_output_dir(final) as tmp:
        for name, text in files.items():
            (tmp / name).write_text(text, encoding="utf-8")
        write_manifest(tmp / "manifest.json", build_manifest("export-c", json.loads(json.dumps(config)), 0))
    return sorted(final / n for n in (*files, "manifest.json")), [str(w.message) for w in caught]
