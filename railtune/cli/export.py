"""``railtune export c``: a designed controller as self-contained C99 code at a sample rate (issue 17).

    railtune export c --model tilt --controller table4 --set row=CF8 --fs 500 --out build/cf8
    railtune export c --model quarter-car --controller self-zero-skyhook --set c_t=79.61e3 w_fc=1.59 \\
        --fs 200 --method tustin --prewarp-hz 5 --out build/iCsky
    railtune export c --study examples/studies/tilt-precedence.toml --name cf8 --fs 500 --out build/cf8
    railtune export fmu --model quarter-car --controller skyhook --set c_t=80e3 --fs 200 --out build/sky-fmu
    railtune export c --model side-view --controller modal-skyhook --set c_theta=2e7 --fs 200 --out build/modal

The command parses and hands over: :func:`railtune.spec.assessment` builds the controller exactly as
``railtune assess`` does (same names, ranges and errors), :func:`railtune.implementation.digital.digital_controller`
discretises it, :func:`railtune.implementation.ccode.c_sources` writes the files; the folder (``controller.h``,
``controller.c``, ``controller_check.c``, ``test_vectors.csv``, ``manifest.json``) is written atomically.
A multi-channel controller (the side view's modal skyhook: both body velocities into both forces) is discretised
entry by entry (:func:`railtune.implementation.digital_mimo.digital_matrix`) and written by
:func:`railtune.implementation.ccode_mimo.matrix_c_sources`: one C controller per nonzero entry
(``<prefix>_k<i>_<j>.h``/``.c``) joined by ``<prefix>_step(&s, y, u)``.
``export fmu`` writes ``<prefix>.fmu`` (:func:`railtune.implementation.fmu.export_fmu`: FMI 2.0 co-simulation,
built from the same C for this platform, the sources inside), ``test_vectors.csv`` and ``manifest.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import warnings
from pathlib import Path
from typing import Any

from railtune.cli.args import parse_assignments
from railtune.errors import ParameterError
from railtune.implementation.ccode import c_sources
from railtune.implementation.ccode_mimo import matrix_c_sources
from railtune.implementation.digital import SampleRateWarning, digital_controller
from railtune.implementation.digital_mimo import (
    digital_matrix,
    fixed_point_matrix,
    is_multichannel,
    per_channel_matrix,
)
from railtune.implementation.fixedarith import FixedPointController, fixed_point
from railtune.implementation.fmu import export_fmu
from railtune.implementation.roundoff import (
    fixed_point_ride_quality,
    side_view_fixed_point_ride_quality,
    smallest_arithmetic_word,
    smallest_side_view_arithmetic_word,
)
from railtune.implementation.sampled import sampled_metrics
from railtune.implementation.sampled_side_view import sampled_side_view_metrics
from railtune.metrics.registry import evaluation_of
from railtune.metrics.side_view import SideViewEvaluator
from railtune.report import atomic_output_dir, build_manifest, write_manifest
from railtune.spec import assessment

__all__ = ["export_command", "TARGETS"]

#: What ``railtune export`` writes (its parser is in :mod:`railtune.cli.main`, so start-up imports nothing here).
TARGETS = ("c", "fmu")


def export_command(args: argparse.Namespace) -> tuple[list[Path], list[str], list[str]]:
    """Write the export; returns the files written, the warnings and the notes to show."""
    if args.target not in TARGETS:
        raise ParameterError("target", args.target, "one of " + ", ".join(TARGETS))
    params = parse_assignments(args.set)
    if args.study is not None:
        if args.controller is not None or params:
            raise ParameterError("--study", args.study, "either --study FILE [--name NAME] or --controller/--set")
        controller, vehicle, design, scenario = _from_study(args.study, args.name)
        source = {"study": str(args.study), "name": args.name}
    else:
        if args.controller is None:
            raise ParameterError("--controller", None, "a controller family, or --study FILE")
        a = assessment(args.model, args.controller, params, source="cli")
        a.refuse_implementation("no implementation values in --set for an export (the rate and method are --fs, "
                                "--method, --prewarp-hz; the ride quality with the rounding noise is at delay 0 "
                                "without an anti-aliasing filter)")
        controller, vehicle, scenario = a.controller, a.vehicle, a.scenario
        design = f"{a.kind} / {a.family.name}: {a.family.describe(a.family.values(a.controller_params))}"
        source = {"model": a.kind, "controller": a.family.name, "parameters": params}
    if controller is None:
        raise ParameterError("--controller", args.controller, "a family with a controller (not the passive vehicle)")
    notes: list[str] = []
    multichannel = is_multichannel(controller)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SampleRateWarning)
        if multichannel:                                 # a transfer matrix (modal skyhook): entry by entry
            dc: Any = digital_matrix(controller, args.fs, args.method, args.prewarp_hz,
                                     provenance={"railtune design": design})
        else:
            dc = digital_controller(controller, args.fs, args.method, args.prewarp_hz,
                                    legacy=vehicle.legacy_sign_convention, provenance={"railtune design": design})
    evaluation = evaluation_of(vehicle).name
    if args.both_bogies:                                 # the SISO K on both channels, one controller
        if multichannel or evaluation != "side-view":
            raise ParameterError("--both-bogies", True, "a local (SISO) controller on the side view (modal skyhook "
                                 "is a two-channel controller already)")
        multichannel = True
        dc = per_channel_matrix(dc, vehicle.local_measurements(controller), vehicle.signal_names("actuators"))
    meta = {"design": design, "vehicle": vehicle.title}
    fixed: Any = None
    rounding: dict[str, Any] | None = None
    auto = args.fixed == "auto"
    args.fixed = _word_bits(args, evaluation, vehicle, controller, dc, scenario, notes)
    if args.fixed is not None:
        if multichannel:
            fixed = fixed_point_matrix(dc, args.fixed, args.full_scale, args.horizon_s)
            per_command: Any = zip([f" {n}" for n in dc.outputs], fixed.error_bound, fixed.output_range,
                                   fixed.noise_rms)
        else:
            fixed = fixed_point(dc, args.fixed, args.full_scale, args.horizon_s)
            per_command = [("", fixed.error_bound, fixed.output_range, fixed.noise_rms)]
        notes += [f"fixed point {args.fixed} bits: error bound {b:.4g} on the command{name} ({100.0 * b / r:.3g} % "
                  f"of its worst-case range {r:.4g}), rounding noise r.m.s. {e:.4g}" for name, b, r, e in per_command]
        band = getattr(scenario, "rq_band", None)
        if evaluation in ("vertical", "side-view") and band is not None:
            raise ParameterError("rq_band", band, "no band for the fixed-point ride quality (the sampled-data ride "
                                 "quality is unbounded: exact)")
        if evaluation in ("vertical", "side-view"):            # what the rounding noise does to ride quality
            if evaluation == "vertical":
                irregularity = scenario.irregularity() if scenario is not None else None
                rounding = fixed_point_ride_quality(vehicle, controller, dc, fixed, irregularity=irregularity)
                where = [("", "")]
            else:
                ev = SideViewEvaluator(vehicle, scenario)
                rounding = side_view_fixed_point_ride_quality(ev, controller, dc, fixed)
                where = [("", " at the centre"), ("_front", " over the front bogie"), ("_rear", " over the rear bogie")]
            if rounding["stable"]:
                for key, at in where:
                    notes.append(f"ride quality{at} with it at {dc.fs:g} Hz: "
                                 f"{rounding[f'ride_quality{key}_pct_g']:.4g} %g "
                                 f"({rounding[f'ride_quality{key}_quantised_pct_g']:.4g} with the quantised "
                                 "coefficients alone, the rounding noise's part "
                                 f"{rounding[f'ride_quality{key}_roundoff_pct_g']:.3g} %g)")
            else:
                notes.append(f"with these quantised coefficients the sampled loop at {dc.fs:g} Hz is not "
                             "asymptotically stable (a pole on or outside the unit circle): no ride quality; a "
                             "longer word or another sample rate")
    elif args.full_scale != 1.0:
        raise ParameterError("--full-scale", args.full_scale, "given together with --fixed W")
    elif args.horizon_s is not None:
        raise ParameterError("--horizon-s", args.horizon_s, "given together with --fixed W")
    if multichannel:
        files = matrix_c_sources(dc, meta, args.prefix, fixed=fixed)
        notes.append(f"{len(dc.inputs)} measurements ({', '.join(dc.inputs)}) -> {len(dc.outputs)} commands "
                     f"({', '.join(dc.outputs)}): {len(dc.entries)} nonzero entries, one C controller each "
                     f"({args.prefix}_k<i>_<j>), joined by {args.prefix}_step(&s, y, u)")
    else:
        if evaluation == "side-view":                    # a local controller: the same K at each bogie
            pairs = [f"y = {y} -> u = {force}" for y, force in
                     zip(vehicle.local_measurements(controller), vehicle.signal_names("actuators"))]
            meta["channels"] = "one instance per bogie, " + "; ".join(pairs)
            notes.append(f"the side view runs this controller once per bogie: {'; '.join(pairs)}")
        files = c_sources(dc, meta, args.prefix, fixed=fixed)
    if args.target == "fmu":
        files = {"test_vectors.csv": files["test_vectors.csv"]}
    config = {"target": args.target, **source, "fs_hz": dc.fs, "method": dc.method, "prewarp_hz": dc.prewarp_hz,
              "prefix": args.prefix}
    if multichannel:
        config.update(inputs=list(dc.inputs), outputs=list(dc.outputs),
                      entries=[{"output": i, "input": j, "sections": e.sos.tolist()} for i, j, e in dc.entries])
    else:
        config["sections"] = dc.sos.tolist()
    if fixed is not None:
        config["fixed"] = (_fixed_config(fixed, args.horizon_s) if not multichannel else
                           {"word_bits": fixed.word_bits, "full_scale": fixed.full_scale, "horizon_s": args.horizon_s,
                            "error_bound": fixed.error_bound.tolist(), "noise_rms": fixed.noise_rms.tolist(),
                            "output_range": fixed.output_range.tolist(),
                            "entries": [{"output": i, "input": j, **_fixed_config(fp, args.horizon_s)}
                                        for (i, j, _), fp in zip(dc.entries, fixed.entries)]})
        if rounding is not None:
            config["fixed"]["sampled_ride_quality"] = rounding
        if auto:                                         # how the word was chosen
            config["fixed"]["auto_tolerance"] = 0.01 if args.tolerance is None else args.tolerance
    final = Path(args.out)
    written = [*files, "manifest.json"]
    with atomic_output_dir(final) as tmp:
        for name, text in files.items():
            (tmp / name).write_text(text, encoding="utf-8")
        if args.target == "fmu":
            export_fmu(dc, tmp / f"{args.prefix}.fmu", meta, args.prefix, fixed)
            written.append(f"{args.prefix}.fmu")
        write_manifest(tmp / "manifest.json", build_manifest(f"export-{args.target}", json.loads(json.dumps(config)),
                                                             0))
    return sorted(final / n for n in written), [str(w.message) for w in caught], notes


def _word_bits(args: argparse.Namespace, evaluation: str, vehicle: Any, controller: Any, dc: Any, scenario: Any,
               notes: list[str]) -> int | None:
    """``--fixed``: the word W, or with ``auto`` the smallest arithmetic word in [8, 32] keeping the sampled ride
    quality (every position of the side view) within ``--tolerance`` of floating point, rounding noise included
    (:func:`~railtune.implementation.roundoff.smallest_arithmetic_word`, its side-view twin); None without it."""
    tolerance = args.tolerance
    if args.fixed != "auto":
        if tolerance is not None:
            raise ParameterError("--tolerance", tolerance, "given together with --fixed auto")
        if args.fixed is None:
            return None
        try:
            return int(args.fixed)
        except ValueError:
            raise ParameterError("--fixed", args.fixed, "an integer word length W in [8, 32], or auto") from None
    tolerance = 0.01 if tolerance is None else tolerance
    if not (math.isfinite(tolerance) and 0.0 < tolerance < 1.0):
        raise ParameterError("--tolerance", tolerance, "a relative tolerance in (0, 1), e.g. 0.01")
    if evaluation == "vertical":
        irregularity = scenario.irregularity() if scenario is not None else None
        reference = sampled_metrics(vehicle, controller, dc.fs, dc.method, 0, irregularity, prewarp_hz=dc.prewarp_hz,
                                    only=("ride_quality_pct_g",))
        word, _ = smallest_arithmetic_word(vehicle, controller, dc, args.full_scale, reference["ride_quality_pct_g"],
                                           tolerance, irregularity)
    elif evaluation == "side-view":
        ev = SideViewEvaluator(vehicle, scenario)
        reference = sampled_side_view_metrics(ev, controller, dc.fs, dc.method, 0, dc.prewarp_hz, only=("rq",))
        word, _ = smallest_side_view_arithmetic_word(ev, controller, dc, args.full_scale, tuple(
            reference[k] for k in ("ride_quality_pct_g", "ride_quality_front_pct_g", "ride_quality_rear_pct_g")),
            tolerance)
    else:
        raise ParameterError("--fixed", "auto", "a word W in [8, 32] for this vehicle (the smallest word is searched "
                             "by the ride quality with the rounding noise: the vertical vehicles and the side view)")
    if not reference.get("stable", True):
        raise ParameterError("--fs", dc.fs, "a rate at which the floating-point sampled loop is stable (the "
                             "reference of --fixed auto)")
    if word is None:
        raise ParameterError("--fixed", "auto", f"a word in [8, 32] keeping the ride quality within "
                             f"{100 * tolerance:g} % at {dc.fs:g} Hz for |y| <= {args.full_scale:g}: none does "
                             "(another full scale, rate or tolerance)")
    notes.append(f"smallest arithmetic word keeping the ride quality within {100 * tolerance:g} % of floating point "
                 f"at {dc.fs:g} Hz (rounding noise included): {word} bits")
    return word


def _fixed_config(fixed: FixedPointController, horizon_s: float | None) -> dict[str, Any]:
    """The manifest's record of a SISO fixed-point realisation."""
    return {"word_bits": fixed.word_bits, "full_scale": fixed.full_scale, "horizon_s": horizon_s,
            "frac_in": fixed.frac_in, "frac_out": list(fixed.frac_out), "frac_s1": list(fixed.frac_s1),
            "frac_s2": list(fixed.frac_s2), "coefficients": fixed.coefficients.integers.tolist(),
            "coefficient_frac_bits": [list(f) for f in fixed.coefficients.frac_bits],
            "error_bound": fixed.error_bound, "noise_rms": fixed.noise_rms, "output_range": fixed.output_range}


def _from_study(path: str, name: str | None) -> tuple[Any, Any, str, Any]:
    """(controller, vehicle, description, scenario) of controller ``name`` of a study file (the only one if not
    named); the scenario (speed, track, band) of a vertical or side-view study, else None."""
    # here, not at the top: the study-file machinery (with the report's matplotlib) costs ~0.6 s of start-up, and
    # only --study needs it
    from railtune.studies.files import load_study
    from railtune.studies.files.kinds import study_kind_for
    from railtune.studies.files.vertical_run import study_setting

    study = load_study(path)
    kind = study_kind_for(study.kind) if study.kind != "paper" else None
    if kind is None or kind.controllers is None:
        raise ParameterError("--study", path, "a study of a vehicle kind with controllers (not kind = \"paper\")")
    built = kind.controllers(study)
    if not built:
        raise ParameterError("--study", path, "a study with a complete controller to export")
    if name is None:
        if len(built) > 1:
            raise ParameterError("--name", None, "one of " + ", ".join(built) + " (the study has several)")
        name = next(iter(built))
    if name not in built:
        raise ParameterError("--name", name, "one of " + ", ".join(built))
    controller, vehicle = built[name]
    scenario = study_setting(study.config, study.kind)[1] if evaluation_of(vehicle).name in (
        "vertical", "side-view") else None
    return controller, vehicle, f"study {study.name} ({study.kind}), controller {name}", scenario
