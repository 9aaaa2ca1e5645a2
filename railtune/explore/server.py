"""``railtune explore``: the Bokeh server of the explorer on this machine (127.0.0.1 unless told otherwise).

* the port: ``--port N`` is taken or refused naming it when it is in use; without ``--port`` the first free port
  from :data:`DEFAULT_PORT` on (the one taken is printed);
* each browser tab gets its own :class:`~railtune.explore.session.ExploreSession` (sessions share nothing);
* the server stops by itself when the last tab has been closed for :data:`IDLE_STOP_S` (``--keep-alive`` keeps it):
  closing the browser leaves no process behind;
* "save design" writes ``<out>/explored-design-N.toml``, "add to report" appends a snapshot to
  ``<out>/report.html`` (:mod:`railtune.explore.snapshots`), both written atomically.
"""

from __future__ import annotations

import errno
import socket
import webbrowser
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bokeh.application import Application
from bokeh.application.handlers.function import FunctionHandler
from bokeh.server.server import Server

from railtune.errors import ParameterError
from railtune.explore.app import ExplorerPage
from railtune.explore.session import ExploreSession
from railtune.explore.snapshots import add_snapshot
from railtune.report.output import write_text_atomic

__all__ = ["ExploreServer", "DEFAULT_PORT", "IDLE_STOP_S", "free_port", "save_design"]

DEFAULT_PORT = 5106
#: how long the server waits, once the last tab is gone, before it stops [s]
IDLE_STOP_S = 3.0
_TRIES = 50


def _port_free(address: str, port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((address, port))
        except OSError:
            return False
    return True


def free_port(address: str = "127.0.0.1", port: int | None = None) -> int:
    """``port`` if free (else an error naming it), or the first free one from :data:`DEFAULT_PORT` on."""
    if port is not None:
        if not 0 < port < 65536:
            raise ParameterError("--port", port, "a TCP port 1..65535")
        if not _port_free(address, port):
            raise ParameterError("--port", port, f"a free port: {port} is in use on {address} (leave --port out "
                                 "to take the next free one)")
        return port
    for p in range(DEFAULT_PORT, DEFAULT_PORT + _TRIES):
        if _port_free(address, p):
            return p
    raise ParameterError("--port", None, f"a free port: {DEFAULT_PORT}..{DEFAULT_PORT + _TRIES - 1} are all in use")


def save_design(session: ExploreSession, out: Path) -> str:
    """The point as the next ``explored-design-N.toml`` in ``out`` (atomic); returns its path."""
    n = 1
    while (out / f"explored-design-{n}.toml").exists():
        n += 1
    path = out / f"explored-design-{n}.toml"
    write_text_atomic(path, session.study_toml(f"explored-design-{n}"))
    return str(path)


@dataclass
class ExploreServer:
    """The explorer's server (module docstring); :meth:`run` blocks until it stops."""

    make_session: Callable[[], ExploreSession]
    out: Path
    address: str = "127.0.0.1"
    port: int | None = None
    keep_alive: bool = False
    pages: list[ExplorerPage] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.make_session()                    # a bad vehicle, family or study fails here, before any port is taken
        self.port = free_port(self.address, self.port)
        self._live = 0
        self._seen = False
        self._stop_handle: Any = None

    @property
    def url(self) -> str:
        return f"http://{self.address}:{self.port}/"

    def _document(self, doc: Any) -> None:
        page = ExplorerPage(self.make_session(), lambda s: save_design(s, self.out),
                            lambda s: add_snapshot(s, self.out))
        self.pages.append(page)
        page.build(doc)
        self._live += 1
        self._seen = True
        if self._stop_handle is not None:
            self._loop.remove_timeout(self._stop_handle)
            self._stop_handle = None
        doc.on_session_destroyed(self._session_gone)

    def _session_gone(self, context: Any) -> None:
        self._live -= 1
        if self._live <= 0 and self._seen and not self.keep_alive:
            self._stop_handle = self._loop.call_later(IDLE_STOP_S, self.stop)

    def start(self) -> None:
        """Bind and start serving (returns; :meth:`run` also runs the loop)."""
        origins = [f"{self.address}:{self.port}", f"localhost:{self.port}", f"127.0.0.1:{self.port}"]
        try:
            self.server = Server({"/": Application(FunctionHandler(self._document))}, address=self.address,
                                 port=self.port, allow_websocket_origin=origins, num_procs=1,
                                 check_unused_sessions_milliseconds=500, unused_session_lifetime_milliseconds=500,
                                 keep_alive_milliseconds=5000)
        except OSError as exc:                 # taken between the check and the bind
            if exc.errno == errno.EADDRINUSE:
                raise ParameterError("--port", self.port, f"a free port: {self.port} is in use") from None
            raise
        self._loop = self.server.io_loop
        self.server.start()

    def stop(self) -> None:
        self.server.stop()
        self._loop.stop()

    def run(self, open_browser: bool = True, announce: Callable[[str], None] = print) -> None:
        self.start()
        announce(f"railtune explore: serving {self.url} (Ctrl-C stops it; it stops by itself when the last tab closes)")
        if open_browser:
            self._loop.add_callback(lambda: webbrowser.open(self.url))
        try:
            self._loop.start()
        except KeyboardInterrupt:
            self.stop()
