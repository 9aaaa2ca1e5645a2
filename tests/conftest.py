"""Test-session settings shared by every test module.

* BLAS runs single-threaded (set before NumPy loads, as ``make test`` and ``import railtune`` arrange):
  multi-threaded reductions round differently from run to run, which the optimisers amplify.
* Hypothesis runs derandomized (a fixed sequence of examples per test, derived from the test's name) and
  without the example database, so a test run is reproducible on any machine: CI never fails on a case a
  previous run happened to find. Explore with fresh random examples: ``HYPOTHESIS_PROFILE=explore make test``.
"""

from __future__ import annotations

import os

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
