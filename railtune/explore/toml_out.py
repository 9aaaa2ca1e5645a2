"""A design point as a study file (TOML): what the explorer's "save design" writes and ``railtune run`` reads.

The sections are those of the study-file schemas (:mod:`railtune.studies.files.vertical`,
:mod:`railtune.studies.files.tilt`): vertical and side-view studies take ``[vehicle]``, ``[track]`` and
``[controller]``; tilt studies ``[vehicle]`` (speed, plant case), ``[track]`` (the curve), ``[assessment]`` and one
``[controllers.explored]``. Every value is written, defaults included, so the file does not depend on the
defaults of the version that reads it. The study's goals are kept as comments (a ``[design]`` needs variables).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import tomli_w

__all__ = ["study_text"]

#: tilt scenario values that live in ``[assessment]`` (the rest of the scenario is the curve, ``[track]``)
_TILT_ASSESSMENT = ("weighting", "compensation", "pct_transition", "dt")


def _present(values: Mapping[str, Any]) -> dict[str, Any]:
    """The values TOML can hold (``None``: not set, left out; tuples as arrays)."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in values.items() if v is not None}


def study_text(name: str, kind: str, family: str, values: Mapping[str, Mapping[str, Any]], title: str = "",
               goals: Sequence[Mapping[str, Any]] = ()) -> str:
    """The study file of one design point: ``values`` by owner (``vehicle``, ``options``, ``scenario``,
    ``controller``: complete, as the explorer holds them), written by tomli-w (floats read back bit for bit)."""
    lines = ["# A design point saved by railtune explore.", "#", f"#   railtune run {name}.toml --out results"]
    for g in goals:
        bounds = [f"{g['metric']} >= {g['lower']:g}" if g.get("lower") is not None else "",
                  f"{g['metric']} <= {g['upper']:g}" if g.get("upper") is not None else ""]
        lines.append("# goal: " + " and ".join(b for b in bounds if b))
    scenario = dict(values.get("scenario", {}))
    controller = {"family": family, **values.get("controller", {})}
    doc: dict[str, Any] = {"study": {"name": name, "kind": kind, "title": title or f"{family} on the {kind} vehicle"}}
    if kind == "tilt":
        doc["vehicle"] = _present({"speed": scenario.pop("speed", None), **values.get("vehicle", {}),
                                   **values.get("options", {})})
        doc["track"] = _present({k: v for k, v in scenario.items() if k not in _TILT_ASSESSMENT})
        doc["assessment"] = _present({k: v for k, v in scenario.items() if k in _TILT_ASSESSMENT})
        doc["controllers"] = {"explored": _present(controller)}
    else:
        doc["vehicle"] = _present({**values.get("vehicle", {}), **values.get("options", {})})
        doc["track"] = _present(scenario)
        doc["controller"] = _present(controller)
    return "\n".join(lines) + "\n\n" + tomli_w.dumps(doc)
