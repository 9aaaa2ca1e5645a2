"""Study files: load, validate and run a TOML study (``railtune run STUDY.toml --out DIR``).

A study file describes a user's own study — a vehicle of any registered kind, controllers, a design problem,
a sweep, a robustness set, the outputs wanted — or names one of the papers (``kind = "paper"``). The
schema is documented in ``docs/study-files.md``; in short::

    [study]
    name = "my-study"            # names the output folder out/<name>/
    kind = "quarter-car"         # a vehicle kind ("quarter-car", "tilt", a plugin's) or "paper"
    seed = 0

Validation reports every problem at once: :func:`load_study` raises one :class:`StudyFileError` (a
:class:`~railtune.errors.ParameterError`) whose message lists each problem with its key path
(``vehicle.m``), the value found, what was expected and the line; malformed TOML raises
:class:`StudySyntaxError` with the parser's message and line.

A run (:func:`run_study`) writes ``out/<name>/`` atomically: ``tables/*.csv``, ``figures/*.png``, a
self-contained ``report.html``, ``report.md``, ``manifest.json`` (the study file text, the normalised
config, package versions, seed, git commit) and a copy of the study file, ``study.toml``. The same study
file and seed give byte-identical files. ``kind = "paper"`` runs exactly
:func:`railtune.studies.registry.reproduce`, so its tables are those of ``railtune reproduce``.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from railtune.errors import ParameterError, ParameterTypeError
from railtune.parallel import engine
from railtune.report import (
    CodeBlock,
    KeyValueBlock,
    Paragraph,
    Section,
    atomic_output_dir,
    build_manifest,
    write_manifest,
    write_reports,
)
from railtune.studies.files.checks import Checker, Problem, StudyFileError, StudySyntaxError
from railtune.studies.files.common import QUICK_LIMITS, write_frame
from railtune.studies.files.kinds import study_kind_for, vehicle_kinds
from railtune.studies.files.lines import key_lines
from railtune.studies.files.verdict import VERDICT_TITLE

__all__ = ["Study", "StudyFileError", "StudySyntaxError", "Problem", "load_study", "parse_study", "run_study",
           "run_study_file", "write_frame", "QUICK_LIMITS"]

NAME_PATTERN = r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}"


@dataclass(frozen=True)
class Study:
    """A validated study: its name, kind, seed, normalised config, the file's text and where it came from."""

    name: str
    kind: str
    seed: int | None
    config: dict[str, Any]
    text: str
    source: str


def parse_study(text: str, source: str = "<study>") -> Study:
    """Validate study-file ``text``; raise :class:`StudyFileError` listing every problem."""
    if not isinstance(text, str):
        raise ParameterTypeError("text", text, "the study file's text (str)")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        message = str(exc)
        m = re.search(r"\s*\(at line (\d+), column (\d+)\)", message)
        line = int(m.group(1)) if m else None
        if m:
            message = f"{message[:m.start()]}{message[m.end():]} (column {m.group(2)})"
        raise StudySyntaxError(source, message, line) from None
    origin = Path(source)
    ck = Checker(key_lines(text), str(origin.resolve().parent) if origin.is_file() else None)
    config = normalise(data, ck)
    if ck.problems:
        problems = sorted(ck.problems, key=lambda p: (p.line if p.line is not None else 10 ** 9, p.path))
        raise StudyFileError(source, problems)
    st = config["study"]
    return Study(st["name"], st["kind"], st.get("seed"), config, text, source)


def load_study(path: str | os.PathLike[str]) -> Study:
    """Read and validate the study file at ``path`` (UTF-8 TOML)."""
    file = Path(os.fspath(path))
    try:
        text = file.read_text(encoding="utf-8")
    except OSError as exc:
        raise ParameterError("study", str(file), "a readable study file (TOML)", str(exc)) from None
    except UnicodeDecodeError:
        raise ParameterError("study", str(file), "a UTF-8 text file (TOML)") from None
    return parse_study(text, str(file))


def _papers() -> tuple[str, ...]:
    from railtune.studies.registry import STUDIES

    return tuple(STUDIES)


def normalise(data: dict[str, Any], ck: Checker) -> dict[str, Any]:
    """Check ``data`` (parsed TOML): the [study] section here, the rest by the schema of the study's kind."""
    st = ck.table("study", data, "study", required=True)
    kind = ck.choice("study.kind", st, "kind", (*vehicle_kinds(), "paper"))
    study = {"name": ck.string("study.name", st, "name", pattern=NAME_PATTERN,
                               expect="a name of letters, digits, '.', '_' or '-' (it names the output folder)"),
             "kind": kind,
             "title": ck.string("study.title", st, "title", default=""),
             "description": ck.string("study.description", st, "description", default="")}
    if kind == "paper":
        ck.keys("study", st, ("name", "kind", "seed", "title", "description", "paper", "quick"))
        study["paper"] = ck.choice("study.paper", st, "paper", _papers())
        study["seed"] = ck.integer("study.seed", st, "seed", default=None)
        study["quick"] = ck.boolean("study.quick", st, "quick", False)
        ck.keys("", data, ("study",), what="a study of kind = \"paper\" (only [study])")
        return {"study": study}
    ck.keys("study", st, ("name", "kind", "seed", "title", "description"))
    study["seed"] = ck.integer("study.seed", st, "seed", default=0)
    if not isinstance(kind, str):           # missing or not a known kind: reported, nothing more to check
        return {"study": study}
    return {"study": study, **study_kind_for(kind).normalise(data, ck, kind)}


def run_study(study: Study, out: str | os.PathLike[str], quick: bool = False, dask: str | None = None,
              workers: int | None = None) -> list[Path]:
    """Run ``study`` into ``out/<study.name>/`` atomically; returns the written files, sorted.

    ``quick`` caps the work for smoke tests (:data:`QUICK_LIMITS`); for ``kind = "paper"`` it is the
    reproduction's own ``quick`` (also set by ``quick = true`` in the file). ``dask`` (a scheduler address) or
    ``workers`` (local processes) run the study's independent solves — multi-start designs, robust designs,
    Pareto fronts, Monte Carlo sets — on that engine (:func:`railtune.parallel.engine`); with neither, in this
    process. The results are the same on every engine.
    """
    if not isinstance(study, Study):
        raise ParameterTypeError("study", study, "a Study (from load_study or parse_study)")
    if dask is not None or workers is not None:
        with engine(dask, workers):
            return run_study(study, out, quick)
    final = Path(os.fspath(out)) / study.name
    if study.kind == "paper":
        return _run_paper(study, final, quick)
    with atomic_output_dir(final) as tmp:
        (tmp / "tables").mkdir()
        (tmp / "figures").mkdir()
        (tmp / "study.toml").write_text(study.text, encoding="utf-8")
        body = study_kind_for(study.kind).run(study, tmp, quick)
        manifest = build_manifest(study.name, study.config, study.seed,
                                  extra={"study_file": study.text, "quick": bool(quick),
                                         "quick_limits": QUICK_LIMITS if quick else None})
        write_manifest(tmp / "manifest.json", manifest)
        st = study.config["study"]
        title = st["title"] or f"railtune — study {study.name}"
        about = (st["description"] + " " if st["description"] else "") + (
            f"A {study.kind} study run from a study file (seed {study.seed}"
            + (", quick settings" if quick else "") + "). Tables are in tables/, figures in figures/.")
        first = [s for s in body if s.title == VERDICT_TITLE]          # a design's verdict opens the report
        sections = [*first, Section("About", [Paragraph(about)]), *(s for s in body if s.title != VERDICT_TITLE),
                    Section("Study file", [CodeBlock(study.text, "study.toml")]),
                    Section("Manifest", [KeyValueBlock({k: str(v) for k, v in manifest.items()
                                                        if k not in ("config", "extra")}, "manifest.json")])]
        write_reports(tmp, title, sections)
    return sorted(p for p in final.rglob("*") if p.is_file())


def _run_paper(study: Study, final: Path, quick: bool) -> list[Path]:
    """``kind = "paper"``: exactly :func:`reproduce`, moved into ``final``, manifest extended."""
    from railtune.studies.registry import reproduce

    st = study.config["study"]
    paper = st["paper"]
    quick = bool(quick or st["quick"])
    with atomic_output_dir(final) as tmp:
        scratch = tmp / ".reproduce"
        reproduce(paper, scratch, seed=study.seed, quick=quick)
        produced = scratch / paper
        for item in sorted(produced.iterdir()):
            os.rename(item, tmp / item.name)
        shutil.rmtree(scratch)
        paper_manifest = json.loads((tmp / "manifest.json").read_text(encoding="utf-8"))
        manifest = build_manifest(study.name, paper_manifest.get("config", {}), paper_manifest.get("seed"),
                                  extra={"study_file": study.text, "study_config": study.config, "paper": paper,
                                         "runner": "railtune.studies.registry.reproduce", "quick": quick})
        write_manifest(tmp / "manifest.json", manifest)
        (tmp / "study.toml").write_text(study.text, encoding="utf-8")
    return sorted(p for p in final.rglob("*") if p.is_file())


def run_study_file(path: str | os.PathLike[str], out: str | os.PathLike[str] = "results",
                   quick: bool = False, dask: str | None = None, workers: int | None = None) -> list[Path]:
    """Load, validate and run the study file at ``path`` into ``out/<name>/`` (``railtune run``)."""
    return run_study(load_study(path), out, quick=quick, dask=dask, workers=workers)
