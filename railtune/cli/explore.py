"""``railtune explore [quarter-car|tilt|side-view] [--study FILE] [--controller FAMILY] [--set NAME=VALUE ...]
[--port N] [--address A] [--out DIR] [--no-browser] [--keep-alive]``: the design explorer in the browser.

The command parses and hands over: :class:`railtune.explore.ExploreSession` builds and checks the point (before any
port is taken), :class:`railtune.explore.server.ExploreServer` serves it on 127.0.0.1 unless told otherwise.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from railtune.explore import EXPLORE_KINDS

__all__ = ["add_explore_parser", "explore_server"]


def add_explore_parser(sub: Any) -> None:
    x = sub.add_parser("explore", help="the interactive design explorer in the browser (a local web app)")
    x.add_argument("model", nargs="?", default=None, help="vehicle: " + ", ".join(EXPLORE_KINDS)
                   + " (default: the study's, else quarter-car)")
    x.add_argument("--study", default=None, metavar="FILE", help="start from a study file's point, goals and ranges")
    x.add_argument("--controller", default=None, help="controller family (default: self-zero-skyhook, pid)")
    x.add_argument("--set", nargs="*", action="extend", default=[], metavar="NAME=VALUE",
                   help="starting values, as railtune assess")
    x.add_argument("--port", type=int, default=None, help="TCP port (default: the first free one from 5106)")
    x.add_argument("--address", default="127.0.0.1", help="address to bind (default 127.0.0.1: this machine only)")
    x.add_argument("--out", default="explore", help="where save design and add to report write (default: explore)")
    x.add_argument("--no-browser", action="store_true", help="do not open a browser tab")
    x.add_argument("--keep-alive", action="store_true", help="keep serving after the last tab closes")


def _session_factory(model: str | None, study: str | None, controller: str | None,
                     values: Mapping[str, Any]) -> Any:
    """A maker of fresh sessions (one per browser tab) at the given starting point."""
    # here, not at the top: railtune.cli.main imports this module for its parser, and the explorer's modules
    # (spec, evaluators, Bokeh) cost 1.9 s of imports that no other command should pay (measured, -X importtime)
    from railtune.explore.session import ExploreSession

    def make() -> ExploreSession:
        if study is not None:
            s = ExploreSession.from_study(study, model)
            for k, v in values.items():
                s.set(k, v)
            return s
        return ExploreSession.start(model or "quarter-car", controller, values, source="cli")

    return make


def explore_server(args: argparse.Namespace, values: Mapping[str, Any]) -> Any:
    """The server of ``railtune explore`` (the point checked, the port chosen; not started)."""
    from railtune.explore.server import ExploreServer  # 1.9 s of imports: only for this command

    return ExploreServer(_session_factory(args.model, args.study, args.controller, values), Path(args.out),
                         args.address, args.port, args.keep_alive)
