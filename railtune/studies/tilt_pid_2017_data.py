"""Compatibility shim: the published tilt-pid-2017 values live in :mod:`railtune.studies.papers.tilt_pid_2017.data`.

Kept only because ``railtune.studies.toml_tilt`` imports ``TABLE4_CONTROLLERS`` from here; new code imports
the paper package.
"""

from __future__ import annotations

from railtune.studies.papers.tilt_pid_2017.data import TABLE4_CONTROLLERS, TABLE6_MARGINS, ZN_ULTIMATE

__all__ = ["TABLE4_CONTROLLERS", "TABLE6_MARGINS", "ZN_ULTIMATE"]
