"""Command-line values: ``--set NAME=VALUE`` assignments (shared by every command that takes them)."""

from __future__ import annotations

from collections.abc import Sequence

from railtune.errors import ParameterError

__all__ = ["parse_assignments"]


def parse_assignments(items: Sequence[str]) -> dict[str, float | str]:
    """``["m=30e3", "band=0.1:100"]`` → ``{"m": 30000.0, "band": "0.1:100"}`` (numbers parsed, validated)."""
    out: dict[str, float | str] = {}
    for item in items:
        if "=" not in item:
            raise ParameterError("--set", item, "NAME=VALUE")
        name, _, text = item.partition("=")
        name = name.strip()
        if not name:
            raise ParameterError("--set", item, "NAME=VALUE with a non-empty NAME")
        text = text.strip()
        try:
            value: float | str = float(text)
        except ValueError:
            value = text
        out[name] = value
    return out
