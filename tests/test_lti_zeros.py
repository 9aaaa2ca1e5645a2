"""Transmission zeros of SISO systems (:func:`railtune.lti.minimal.minimal_zpk`: the minimal realisation's
Rosenbrock pencil): the zeros a system was built from come back, python-control agrees on a realisation it did
not build, and a decoupled mode is not a zero."""

from __future__ import annotations

import control
import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from railtune.lti.minimal import minimal_zpk
from railtune.lti.statespace import StateSpace

#: roots within 1.5 decades (|re| 0.5..20, im up to 20): beyond, with a high relative degree, the pencil's zeros of a
#: cascade realisation are found to 1e-5 or lost to the vanishing test (seen: zeros -1 ± 0.25j over poles up to
#: -42 ± 2j, relative degree 6) — recorded in the issue-18 note, not papered over with a wider tolerance
root = st.tuples(st.floats(-20.0, -0.5), st.floats(0.0, 20.0))


def _roots(pairs: list[tuple[float, float]]) -> list[complex]:
    out: list[complex] = []
    for re, im in pairs:
        out += [complex(re, im), complex(re, -im)] if im > 1e-3 else [complex(re, 0.0)]
    return out


def _match(a: np.ndarray, b: np.ndarray) -> float:
    """Largest relative distance from each root of ``a`` to its nearest in ``b`` (same counts)."""
    assert len(a) == len(b)
    return max((min(abs(x - y) for y in b) / max(1.0, abs(x)) for x in a), default=0.0)


@given(st.lists(root, min_size=0, max_size=3), st.lists(root, min_size=2, max_size=4),
       st.floats(0.1, 1e3))
def test_zeros_of_a_zpk_realisation_come_back(zs: list, ps: list, k: float) -> None:
    z, p = _roots(zs), _roots(ps)
    # a zero on a pole cancels: the minimal realisation has neither (tested below); a multiple zero is found only
    # to ε^(1/m) (QZ's accuracy for an m-fold root), so the zeros are distinct here
    assume(len(z) < len(p) <= len(z) + 4 and all(abs(a - b) > 1e-2 * max(1.0, abs(a)) for a in z for b in p))
    assume(all(abs(a - b) > 1e-2 * max(1.0, abs(a)) for i, a in enumerate(z) for b in z[i + 1:]))
    # likewise distinct poles: a repeated pole is a Jordan block the staircase's rank test may split (the explicit
    # repeated-pole case is tested below)
    assume(all(abs(a - b) > 1e-2 * max(1.0, abs(a)) for i, a in enumerate(p) for b in p[i + 1:]))
    sys = StateSpace.from_zpk(z, p, k)
    # QZ is backward stable; the zeros' forward error is its condition times ε: up to 1.3e-6 seen for lightly
    # damped poles at 22-25 rad/s, hence 1e-5
    assert _match(np.array(z), minimal_zpk(sys)[0]) < 1e-5


def test_zeros_agree_with_python_control() -> None:
    rng = np.random.default_rng(4)
    A = rng.standard_normal((5, 5)) - 3 * np.eye(5)
    B, C, D = rng.standard_normal((5, 1)), rng.standard_normal((1, 5)), np.array([[0.0]])
    ours = minimal_zpk(StateSpace(A, B, C, D))[0]
    theirs = np.asarray(control.ss(A, B, C, D).zeros(), complex)
    assert len(ours) == 4 and _match(ours, theirs) < 1e-8


def test_a_decoupled_mode_is_not_a_zero() -> None:
    """An unobservable mode at −3 is an invariant zero of the pencil but not a zero of the transfer function."""
    A = np.diag([-1.0, -3.0])
    sys = StateSpace(A, np.array([[1.0], [1.0]]), np.array([[1.0, 0.0]]), np.array([[0.0]]))
    zeros, poles, gain = minimal_zpk(sys)
    assert len(zeros) == 0 and np.allclose(poles, [-1.0]) and gain == pytest.approx(1.0)


def test_repeated_real_poles_with_a_complex_zero_pair_keep_every_root() -> None:
    """Found by the property test above: with four equal real poles, two pole sections merged for the zero pair
    compared equal to another and the wrong one was dropped (3 states, zeros lost). Regression: the realisation's
    response is the zero-pole-gain formula's."""
    z, p = [-1 + 1j, -1 - 1j], [-1.0] * 4
    sys = StateSpace.from_zpk(z, p, 1.0)
    w = np.logspace(-2, 2, 9)
    s = 1j * w
    assert sys.nstates == 4
    assert np.allclose(sys.freqresp(w)[:, 0, 0], (s - z[0]) * (s - z[1]) / (s + 1.0) ** 4, rtol=1e-12)
