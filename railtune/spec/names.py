"""One name per concept across the CLI, the study files and the Python API, and the old names kept as aliases.

The first wave's front ends named some things differently; each now has one canonical name, and the old one
keeps working (a public contract: scripts and study files use it):

==========================  =====================  ==================================================
canonical                   alias(es)              meaning
==========================  =====================  ==================================================
``rq_band``                 ``band_hz``            ride-quality band LO:HI [Hz] (scenario)
``pct_transition``          ``transition``         transition P_CT and the jerk are read on (tilt)
``theta0_ddot``             ``include_theta0_ddot``  keep the cant-acceleration terms (tilt vehicle)
``plant_case``              ``plant``              Table 7 plant case P0–P4 (tilt vehicle option)
``loop_plant``              ``plant`` (design)     the plant of the loop metrics: auto, design, model
``speed`` (scenario)        ``[vehicle] speed``    the run's speed; a vehicle with a speed takes it
==========================  =====================  ==================================================

"Plant" alone means the vehicle's open-loop model (:meth:`railtune.models.base.Vehicle.state_space`).
"""

from __future__ import annotations

__all__ = ["ALIASES", "canonical"]

#: alias → canonical name.
ALIASES: dict[str, str] = {
    "band_hz": "rq_band",
    "transition": "pct_transition",
    "include_theta0_ddot": "theta0_ddot",
    "plant": "plant_case",
}


def canonical(name: str) -> str:
    """The canonical name of ``name`` (itself when it is not an alias)."""
    return ALIASES.get(name, name)
