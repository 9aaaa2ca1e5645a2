"""Study files (``railtune run STUDY.toml --out DIR``): load, validate and run a TOML study.

:mod:`.engine` reads the file and dispatches on ``[study] kind`` to the schema and runner of the vehicle's
evaluation (:mod:`.kinds`): :mod:`.vertical` / :mod:`.vertical_run` for every vertical vehicle,
:mod:`.tilt` / :mod:`.tilt_run` for the tilting end view, the paper reproductions for ``kind = "paper"``.
:mod:`.checks` collects every problem with its key path and line; :mod:`.common` holds what the kinds share.
"""

from railtune.studies.files.checks import Problem, StudyFileError, StudySyntaxError
from railtune.studies.files.common import QUICK_LIMITS, write_frame
from railtune.studies.files.engine import Study, load_study, parse_study, run_study, run_study_file
from railtune.studies.files.kinds import STUDY_KINDS, StudyKind, register_study_kind

__all__ = ["Study", "StudyFileError", "StudySyntaxError", "Problem", "load_study", "parse_study", "run_study",
           "run_study_file", "write_frame", "QUICK_LIMITS", "STUDY_KINDS", "StudyKind", "register_study_kind"]
