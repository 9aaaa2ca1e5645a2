"""The paper registry: each paper package declares itself once (``PAPER``) and the registry lists them."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from railtune.errors import ParameterError
from railtune.studies.papers import Paper
from railtune.studies.registry import PAPERS, STUDIES, reproduce


def test_studies_are_the_declared_papers_in_order():
    assert list(STUDIES) == ["fo-skyhook-2018", "tilt-pid-2017"]
    assert [p.name for p in PAPERS] == list(STUDIES)
    for paper in PAPERS:
        assert isinstance(paper, Paper) and paper.title
        assert STUDIES[paper.name] is paper.run


def test_a_paper_name_is_the_output_folder_of_its_runner():
    from railtune.studies.papers import fo_skyhook_2018, tilt_pid_2017
    from railtune.studies.papers.fo_skyhook_2018.run import NAME as FO_NAME
    from railtune.studies.papers.tilt_pid_2017.run import NAME as TILT_NAME

    assert fo_skyhook_2018.PAPER.name == FO_NAME
    assert tilt_pid_2017.PAPER.name == TILT_NAME


def test_the_registry_does_not_import_the_runners():
    """Listing the papers imports only their packages; a runner is imported when its study is run."""
    code = ("import sys, railtune.studies.registry; "
            "print(sorted(m for m in sys.modules if m.startswith('railtune.studies.papers.') and m.endswith('.run')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=Path(__file__).resolve().parents[1]).stdout
    assert out.strip() == "[]"


def test_an_unknown_study_is_refused(tmp_path: Path):
    with pytest.raises(ParameterError, match="fo-skyhook-2018, tilt-pid-2017"):
        reproduce("no-such-paper", tmp_path)
    assert not any(tmp_path.iterdir())
