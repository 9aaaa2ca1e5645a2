"""railtune: design, tune and assess active railway suspension controllers.

Importing railtune sets ``OMP_NUM_THREADS`` and ``OPENBLAS_NUM_THREADS`` to 1 unless they are set already
(and only takes effect when NumPy is not imported yet): the hot path is many small matrices, for which BLAS
threads cost time (measured 2× under load), and multi-threaded BLAS reductions round differently from run to
run, which an optimiser can amplify into different designs. Parallelism comes from processes instead
(:mod:`railtune.parallel`).
"""

import os as _os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")
