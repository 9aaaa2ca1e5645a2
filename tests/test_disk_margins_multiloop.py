"""The multiloop disk margin (issue 15's goal library, the side view's two loops): μ of two complex scalar blocks
in closed form against a numerical D-scaling, and the side view's value against its loop-at-a-time margins."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar

from railtune.lti.margins import two_block_mu
from railtune.spec import assessment

entries = st.tuples(st.floats(-5, 5), st.floats(-5, 5))


@given(st.lists(entries, min_size=4, max_size=4))
def test_two_block_mu_is_the_best_diagonal_scaling(vals: list[tuple[float, float]]) -> None:
    M = np.array([complex(a, b) for a, b in vals]).reshape(2, 2)
    mu = float(two_block_mu(M))

    def scaled(t: float) -> float:
        D = np.diag([np.exp(t), 1.0])
        return float(np.linalg.svd(D @ M @ np.linalg.inv(D), compute_uv=False)[0])

    ts = np.linspace(-12, 12, 2001)
    best = min(scaled(t) for t in ts)
    t0 = ts[int(np.argmin([scaled(t) for t in ts]))]
    best = min(best, minimize_scalar(scaled, bounds=(t0 - 0.02, t0 + 0.02), method="bounded",
                                     options={"xatol": 1e-12}).fun)
    assert mu <= best * (1 + 1e-9) + 1e-12                     # the closed form is the infimum
    assert mu >= best * (1 - 1e-6) - 1e-9 or np.min(np.abs(M[[0, 1], [1, 0]])) < 1e-9
    assert mu >= max(abs(np.linalg.eigvals(M))) * (1 - 1e-9) - 1e-12    # μ ≥ spectral radius
    assert mu <= np.linalg.svd(M, compute_uv=False)[0] * (1 + 1e-12) + 1e-12


def test_side_view_multiloop_margin_is_below_each_loop_alone() -> None:
    a = assessment("side-view", "self-zero-skyhook", {"c_t": 60e3, "w_fc": 1.5})
    m = a.assess().as_dict()
    multi, single = m["disk_margin_multiloop_alpha"], m["disk_margin_alpha"]
    assert 0 < multi <= single * (1 + 1e-9)
    # the loop broken at both actuators, on a dense grid with the closed-form μ: the refined peak is at least as high
    L = a.vehicle.loop_at_actuators(a.controller)
    w = np.logspace(-3, 3, 40_000)
    S = np.linalg.inv(np.eye(2) + L.freqresp(w))
    dense = 1.0 / two_block_mu(S - 0.5 * np.eye(2)).max()
    assert multi <= dense * (1 + 1e-9) and multi == pytest.approx(dense, rel=1e-5)
