"""Test-session settings shared by every test module.

* BLAS runs single-threaded (set before NumPy loads, as ``make test`` and ``import railtune`` arrange):
  multi-threaded reductions round differently from run to run, which the optimisers amplify.
* Hypothesis runs derandomized (a fixed sequence of examples per test, derived from the test's name) and
  without the example database, so a test run is reproducible on any machine: CI never fails on a case a
  previous run happened to find. Explore with fresh random examples: ``HYPOTHESIS_PROFILE=explore make test``.
"""

from __future__ import annotations

import fcntl
import os
import shutil
from pathlib import Path

import pytest

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from hypothesis import settings  # noqa: E402 - after the BLAS settings

settings.register_profile("ci", derandomize=True, database=None, deadline=None)
settings.register_profile("explore", derandomize=False, database=None, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

#: Test modules of minutes or tens of seconds (paper reproductions, their byte-identity and kill tests, study
#: runs, fuzzed runs): collected first, so pytest-xdist starts them first and the two workers do not end with one
#: of them alone after the thousand short tests are done.
SLOW_FIRST = ("test_scorecard_snapshot.py", "test_reproducibility.py", "test_study_files.py", "test_tilt_study.py",
              "test_fuzz_study.py", "test_n_mv_models.py", "test_parallel.py", "test_progress.py")


def pytest_collection_modifyitems(config, items):  # noqa: ARG001 - pytest's hook signature
    rank = {name: i for i, name in enumerate(SLOW_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(SLOW_FIRST)))   # stable: order kept within groups


# ------------------------------------------------------------------------------ one quick tilt run per session
#: The seed of the quick tilt-pid-2017 reproduction shared by test_tilt_study, test_reproducibility and
#: test_study_files: the study's own default (the shipped study file's), so the study-file comparison shares it too.
SHARED_TILT_SEED = 2017


@pytest.fixture(scope="session")
def shared_quick_tilt(tmp_path_factory, worker_id) -> Path:
    """``reproduce("tilt-pid-2017", OUT, seed=SHARED_TILT_SEED, quick=True)`` computed once per test session,
    whichever pytest-xdist worker asks first (the others wait on a file lock, then read it): the quick run costs
    ~25 s and several modules test its outputs. Returns OUT; the run is in ``OUT / "tilt-pid-2017"``. Read only:
    a test that writes there copies it first."""
    root = tmp_path_factory.getbasetemp() if worker_id == "master" else tmp_path_factory.getbasetemp().parent
    out = root / f"shared-quick-tilt-{SHARED_TILT_SEED}"
    with open(root / "shared-quick-tilt.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not (root / f"shared-quick-tilt-{SHARED_TILT_SEED}.done").exists():
            from railtune.studies.registry import reproduce

            shutil.rmtree(out, ignore_errors=True)
            reproduce("tilt-pid-2017", out, seed=SHARED_TILT_SEED, quick=True)
            (root / f"shared-quick-tilt-{SHARED_TILT_SEED}.done").touch()
    return out
