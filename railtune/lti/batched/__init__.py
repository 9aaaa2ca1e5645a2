"""Batched kernels over stacks of small SISO state-space systems (the design-sweep hot path).

Every kernel takes a stack of N systems ẋ = A x + B u, y = C x + D u with A (N, n, n), B (N, n), C (N, n)
and D (N,) (SISO, all of one order n) and works on all N at once with NumPy: no per-point Python objects.

The common representation is the *modal* one. With A = V diag(λ) V⁻¹ (V with unit-norm columns),
b̃ = V⁻¹B, c̃ = C V, a SISO system is fully described by its poles λ_i and residues r_i = c̃_i b̃_i:

    G(s) = Σ_i r_i / (s − λ_i) + D.

Assumption (checked per point): **A is diagonalisable with a well-conditioned eigenvector matrix**,
i.e. distinct, well-separated poles. The condition number is estimated per point as
κ_F = ‖V‖_F ‖V⁻¹‖_F (an upper bound of the 2-norm κ₂, at most n·κ₂); where it exceeds a limit (repeated
or nearly repeated poles, defective A) every kernel falls back to an exact per-point method and says so in
its result (``fallback`` masks). Unstable points (any Re λ ≥ 0) give NaN, never an exception.

Kernels (one module each; every name is re-exported here)

* :func:`modal_batch` — batched eigendecomposition and the conditioning check; :func:`min_damping_batch` —
  min_i −Re λ_i/|λ_i| (:mod:`~railtune.lti.batched.modal`); many matrices of order ≤ 4 in closed form, each row
  verified, LAPACK for the others (:mod:`~railtune.lti.batched.small_eig`);
* :func:`h2_squared_batch` — ‖G‖₂² = Σ_ij r_i r_j* / −(λ_i + λ_j*) (strictly proper, stable), fallback:
  the balanced Lyapunov equation per point (:mod:`~railtune.lti.batched.h2`);
* :func:`freqresp_siso_batch` — G(jω) = Σ r_i/(jω − λ_i) + D, fallback: a stacked linear solve
  (:mod:`~railtune.lti.batched.freq`);
* :func:`pwl_response_modal_batch` / :func:`peak_abs_output_batch` — exact response to a piecewise-linear
  input held constant after its last knot, and max_t |y(t)| with the rigorous modal decay bound for the
  search horizon and a vectorised safeguarded Newton refinement; fallback:
  :func:`railtune.lti.timeresp.peak_abs_output` per point (:mod:`~railtune.lti.batched.peak`);
* :func:`sensitivity_peak_batch` — ‖S‖∞ = sup_ω |1/(1 + L(jω))| from a vectorised loop response L,
  including the ω → 0 and ω → ∞ limits (:mod:`~railtune.lti.batched.sensitivity`).
"""

from railtune.lti.batched.freq import freqresp_siso_batch
from railtune.lti.batched.h2 import H2_REL_TOL, H2Batch, h2_squared_batch
from railtune.lti.batched.modal import (
    METHOD_FALLBACK,
    METHOD_MODAL,
    METHOD_UNSTABLE,
    ModalBatch,
    balance_batch,
    min_damping_batch,
    modal_batch,
    residues_batch,
)
from railtune.lti.batched.peak import PEAK_COND_LIMIT, PeakBatch, peak_abs_output_batch, pwl_response_modal_batch
from railtune.lti.batched.sensitivity import (
    LoopResponse,
    SensitivityBatch,
    SensitivitySquared,
    sensitivity_peak_batch,
)

__all__ = [
    "ModalBatch", "modal_batch", "residues_batch", "balance_batch",
    "H2Batch", "h2_squared_batch",
    "min_damping_batch",
    "freqresp_siso_batch",
    "pwl_response_modal_batch", "PeakBatch", "peak_abs_output_batch",
    "LoopResponse", "SensitivitySquared", "SensitivityBatch", "sensitivity_peak_batch",
    "METHOD_MODAL", "METHOD_FALLBACK", "METHOD_UNSTABLE",
    "H2_REL_TOL", "PEAK_COND_LIMIT",
]

