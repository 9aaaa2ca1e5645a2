"""The spec layer: user input (command line, study file, Python) → validated vehicle, scenario, controller.

* :func:`assessment` — a design point from a vehicle kind, a family and flat named values
  (:mod:`railtune.spec.assessment`);
* :mod:`railtune.spec.names` — one name per concept, the old names as aliases.

Front ends parse and hand over to these functions; they build no domain objects themselves.
"""

from railtune.spec.assessment import Assessment, ParamTable, assessment, build_vehicle, coerce, family_for, split
from railtune.spec.names import ALIASES, canonical

__all__ = ["Assessment", "ParamTable", "assessment", "build_vehicle", "coerce", "family_for", "split", "ALIASES",
           "canonical"]
