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
