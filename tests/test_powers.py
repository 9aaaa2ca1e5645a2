"""railtune.lti.powers: q^k by doubling against exact powers (property-based, derandomised)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from railtune.lti.powers import powers

EPS = np.finfo(float).eps


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.floats(1e-3, 1.0), st.floats(-np.pi, np.pi), st.integers(1, 5000))
def test_powers_match_exact_powers_within_k_eps(radius: float, angle: float, T: int) -> None:
    """|P[k] − q^k| ≤ 4 k ε |q|^k (the running product's bound, which doubling keeps) with q^k = r^k e^{ikθ} exact
    to rounding, and P[0] = 1, P[1] = q exactly."""
    q = radius * np.exp(1j * angle)
    P = powers(np.array([q]), T)[:, 0]
    k = np.arange(T)
    exact = radius ** k * np.exp(1j * angle * k)
    assert P[0] == 1.0 and (T < 2 or P[1] == q)
    err = np.abs(P - exact)
    assert np.all(err <= 4.0 * (k + 1) * EPS * np.abs(exact) + 1e-300)


def test_powers_layout_and_empty() -> None:
    q = np.array([[0.5, 0.9j], [-0.3, 1.0]])
    P = powers(q, 7)
    assert P.shape == (7, 2, 2)
    np.testing.assert_allclose(P, q[None] ** np.arange(7)[:, None, None], rtol=1e-14)
    assert powers(q, 0).shape == (0, 2, 2)
