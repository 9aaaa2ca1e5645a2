"""Fractional-order operators: exact responses, rational approximants, reference simulation, stability.

* :mod:`~railtune.fractional.operators` — exact (jω)^ν (eq. (11)) and (N/D)^α at s = jω (eq. (20)).
* :mod:`~railtune.fractional.oustaloup` — Oustaloup and refined Oustaloup approximants of s^ν.
* :mod:`~railtune.fractional.rational` — rational approximants of (N/D)^α (shifted Oustaloup factors).
* :mod:`~railtune.fractional.simulation` — Grünwald–Letnikov time simulation, Mittag-Leffler function.
* :mod:`~railtune.fractional.stability` — w = s^(1/v) stability test of commensurate systems (App. C).

Approximants are :class:`Zpk` objects (roots, never expanded polynomials); ``Zpk.to_ss()`` gives a
:class:`railtune.lti.StateSpace`.
"""

from railtune.fractional.operators import fractional_power_response, tf_power_response, zpk_power_response
from railtune.fractional.oustaloup import oustaloup, refined_oustaloup, split_order
from railtune.fractional.rational import BandMargins, tf_power_oustaloup, zpk_power_oustaloup
from railtune.fractional.simulation import GLResult, gl_derivative, gl_simulate, gl_weights, mittag_leffler
from railtune.fractional.stability import CommensurateStability, commensurate_stability
from railtune.fractional.zpk import Zpk

__all__ = [
    "Zpk",
    "fractional_power_response", "zpk_power_response", "tf_power_response",
    "oustaloup", "refined_oustaloup", "split_order",
    "zpk_power_oustaloup", "tf_power_oustaloup", "BandMargins",
    "gl_weights", "gl_derivative", "gl_simulate", "GLResult", "mittag_leffler",
    "CommensurateStability", "commensurate_stability",
]
