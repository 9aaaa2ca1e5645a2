"""Atomic output: whole result directories and single files that appear complete or not at all.

A reproduction run writes many files (scorecard, manifest, figures, report). If the run fails half-way
- an exception, Ctrl-C, SIGTERM from a batch scheduler, even SIGKILL or an out-of-memory kill - the
results of the previous successful run must still be there, unchanged. Two tools give that guarantee:

* :func:`atomic_output_dir` - write everything into a fresh temporary directory next to the final one
  (same filesystem, so renames are atomic) and swap it into place only when the ``with`` block ends
  without an error.
* :func:`write_text_atomic` / :func:`write_bytes_atomic` - one file, via a temporary file in the same
  directory and :func:`os.replace`.

Temporary names embed the writer's process id: ``.<name>.tmp-<pid>-<random>`` (work in progress) and
``.<name>.old-<pid>-<random>`` (the previous result during the swap). A process killed without any
chance to clean up (SIGKILL) leaves its temporary behind; the next write of the same target removes
every such leftover whose pid is no longer running. Leftovers of live processes are never touched, so
concurrent runs do not disturb each other. (On Windows, where a pid cannot be probed safely, leftovers
are never removed automatically. A pid can be reused by an unrelated process; its leftover is then
merely kept a little longer. Pids are per host, so on a filesystem shared between hosts a leftover of a
dead run on another host is kept as well.)

The guarantee is against the *process* dying, not against power loss: files written inside the
temporary directory are not fsync-ed one by one (single files written with the helpers here are, by
default).
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
import shutil
import signal
import threading
from collections.abc import Iterator
from pathlib import Path
from types import FrameType

from railtune.errors import OutputError, ParameterError, ParameterTypeError

__all__ = ["atomic_output_dir", "write_text_atomic", "write_bytes_atomic", "clean_stale_temporaries"]

_TMP = "tmp"
_OLD = "old"
#: Tries of the swap when concurrent writers of one folder interleave their renames (:func:`_swap_into_place`).
_SWAP_ATTEMPTS = 20


def _target(path: str | os.PathLike[str], name: str = "path") -> Path:
    if not isinstance(path, str | os.PathLike):
        raise ParameterTypeError(name, path, "a path (str or os.PathLike)")
    target = Path(os.path.abspath(os.fspath(path)))
    if target.name in ("", ".", ".."):
        raise ParameterError(name, os.fspath(path), "a path naming a file or directory (not a root or '..')")
    return target


def _make_parent(target: Path, name: str) -> None:
    """Create ``target``'s parent directory; a path that cannot be created is a bad parameter."""
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ParameterError(name, str(target), "a path whose parent directory exists or can be created",
                             f"{error.strerror}: {error.filename}") from None


def _temp_name(final: Path, kind: str) -> Path:
    return final.with_name(f".{final.name}.{kind}-{os.getpid()}-{secrets.token_hex(4)}")


def _pid_alive(pid: int) -> bool:
    """Whether ``pid`` is a running process on this host (conservatively True when unsure)."""
    if os.name == "nt":  # os.kill(pid, 0) would terminate the process on Windows
        return True
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    except OSError:
        return True
    return True


def _leftovers(final: Path, kind: str) -> list[tuple[Path, int]]:
    """Temporaries of kind ``kind`` for ``final`` in its parent directory, with their writer pids."""
    prefix = f".{final.name}.{kind}-"
    found = []
    try:
        names = os.listdir(final.parent)
    except FileNotFoundError:
        return []
    for name in sorted(names):
        if not name.startswith(prefix):
            continue
        pid_text, _, token = name[len(prefix) :].partition("-")
        if not pid_text.isdigit() or not token:
            continue
        found.append((final.parent / name, int(pid_text)))
    return found


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()


def clean_stale_temporaries(final: str | os.PathLike[str]) -> list[Path]:
    """Remove temporaries of ``final`` left by dead processes; return what was removed or restored.

    If ``final`` is missing but a dead process left the previous result set aside (it was killed in the
    middle of the swap, see :func:`atomic_output_dir`), that previous result is renamed back to
    ``final`` first, so the last complete result is never lost.
    """
    final = _target(final, "final")
    handled: list[Path] = []
    stale_old = [path for path, pid in _leftovers(final, _OLD) if not _pid_alive(pid)]
    if stale_old and not os.path.lexists(final):
        restored = stale_old.pop()
        with contextlib.suppress(OSError):
            os.rename(restored, final)
            handled.append(restored)
    for path in stale_old:
        _remove(path)
        handled.append(path)
    for path, pid in _leftovers(final, _TMP):
        if not _pid_alive(pid):
            _remove(path)
            handled.append(path)
    return handled


class _Terminated(SystemExit):
    """Raised in the main thread when SIGTERM arrives inside :func:`atomic_output_dir`."""

    def __init__(self) -> None:
        super().__init__(128 + signal.SIGTERM)


@contextlib.contextmanager
def _sigterm_as_exception() -> Iterator[None]:
    """Turn SIGTERM into an exception (exit status 143) while the block runs, so cleanup code runs.

    Only done in the main thread and only when SIGTERM has its default action (a handler installed by
    the application is respected).
    """
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "SIGTERM"):
        yield
        return
    previous = signal.getsignal(signal.SIGTERM)
    if previous is not signal.SIG_DFL:
        yield
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        raise _Terminated()

    signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """Hold back SIGINT and SIGTERM while the block runs, then deliver them to the restored handlers.

    Used around the two renames of the swap so that Ctrl-C or SIGTERM cannot leave the previous result
    set aside with nothing in its place. Only possible in the main thread (elsewhere a no-op).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    numbers = [getattr(signal, name) for name in ("SIGINT", "SIGTERM") if hasattr(signal, name)]
    received: list[int] = []

    def record(signum: int, frame: FrameType | None) -> None:
        received.append(signum)

    previous = {}
    for signum in numbers:
        handler = signal.getsignal(signum)
        if handler is None:  # installed from C; leave it alone
            continue
        previous[signum] = handler
        signal.signal(signum, record)
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        for signum in dict.fromkeys(received):
            signal.raise_signal(signum)


def _swap_into_place(tmp: Path, final: Path) -> None:
    """Replace ``final`` by ``tmp``: rename the old ``final`` aside, rename ``tmp`` in, delete the old one.

    Between the two renames ``final`` does not exist (a window of two system calls, with SIGINT and
    SIGTERM held back). Another process writing ``final`` at the same time may put its result in place inside
    that window; the rename in then fails, and the swap moves that result aside too and tries again (the last
    writer wins, every result stays whole). A reader looking exactly then sees no result; a process killed exactly then
    (SIGKILL, power cut) leaves the previous result as ``.<name>.old-<pid>-*``, which the next write
    of ``final`` renames back (see :func:`clean_stale_temporaries`).
    """
    olds: list[Path] = []
    try:
        for attempt in range(_SWAP_ATTEMPTS):
            if os.path.lexists(final):
                aside = _temp_name(final, _OLD)
                try:
                    os.rename(final, aside)
                    olds.append(aside)
                except FileNotFoundError:               # another writer moved it aside first
                    pass
            try:
                os.rename(tmp, final)
                break
            except OSError as error:
                # another writer of ``final`` put its result in place between our two renames: move that one
                # aside too and try again (the last writer wins; each result is whole)
                if error.errno not in (errno.ENOTEMPTY, errno.EEXIST) or attempt == _SWAP_ATTEMPTS - 1:
                    raise
    except BaseException:
        if olds and not os.path.lexists(final):
            os.rename(olds.pop(), final)
        raise
    finally:
        for old in olds:
            _remove(old)


@contextlib.contextmanager
def atomic_output_dir(final: str | os.PathLike[str]) -> Iterator[Path]:
    """Write a result directory atomically.

    Yields a fresh, empty temporary directory ``.<name>.tmp-<pid>-<random>`` next to ``final`` (same
    parent, hence same filesystem). When the ``with`` block ends normally, the temporary directory
    replaces ``final``: an existing ``final`` is renamed aside, the temporary directory is renamed to
    ``final`` and the old one is deleted. In the window between those two renames ``final`` is briefly
    absent; if the process dies exactly then, the next call for ``final`` restores the old result.

    When the block raises (any exception, ``KeyboardInterrupt``, or SIGTERM - turned into
    ``SystemExit(143)`` while the block runs, if SIGTERM has its default action), the temporary
    directory is removed, an existing ``final`` is left untouched, and the exception propagates — a write that
    fails for want of storage or permission (disk full, read-only folder: :data:`STORAGE_ERRNOS`) as one
    :class:`~railtune.errors.OutputError` naming ``final`` and the system's reason.
    Leftovers of earlier runs that were killed outright (SIGKILL) are cleaned up on entry.

    Raises :class:`~railtune.errors.ParameterError` if ``final`` exists and is not a directory.
    """
    final = _target(final, "final")
    _make_parent(final, "final")
    clean_stale_temporaries(final)
    if os.path.lexists(final) and not final.is_dir():
        raise ParameterError("final", str(final), "a directory path (it exists and is not a directory)")
    try:
        tmp = _make_temp_dir(final)
    except OSError as error:
        raise _output_error(final, error) from None
    try:
        with _sigterm_as_exception():
            yield tmp
    except OutputError as error:           # a file inside: name the folder, and the file relative to it
        _remove(tmp)
        inner = Path(error.path)
        raise OutputError(str(final), error.reason, str(inner.relative_to(tmp) if inner.is_relative_to(tmp)
                                                        else inner)) from None
    except OSError as error:
        _remove(tmp)
        if error.errno not in STORAGE_ERRNOS:
            raise
        raise _output_error(final, error, tmp) from None
    except BaseException:
        _remove(tmp)
        raise
    with _signals_deferred():
        try:
            _swap_into_place(tmp, final)
        except OSError as error:
            _remove(tmp)
            raise _output_error(final, error) from None
        except BaseException:
            _remove(tmp)
            raise


#: The errors of a write that failed for want of storage or permission (not a bug, not bad input): a run that
#: meets one midway ends with :class:`~railtune.errors.OutputError`.
STORAGE_ERRNOS = frozenset(getattr(errno, n) for n in ("ENOSPC", "EDQUOT", "EROFS", "EACCES", "EPERM", "EFBIG", "EIO")
                           if hasattr(errno, n))


def _output_error(final: Path, error: OSError, tmp: Path | None = None) -> OutputError:
    """``final`` could not be written because of ``error``; a file of the temporary folder ``tmp`` is named
    relative to it."""
    where = ""
    if error.filename:
        path = Path(os.fspath(error.filename))
        where = str(path.relative_to(tmp) if tmp is not None and path.is_relative_to(tmp) else path)
    return OutputError(str(final), str(error.strerror or error), where)


def _make_temp_dir(final: Path) -> Path:
    while True:
        tmp = _temp_name(final, _TMP)
        try:
            os.mkdir(tmp)  # default mode (0o777 & ~umask), like any directory the user creates
        except FileExistsError:  # pragma: no cover - 32 random bits collided
            continue
        return tmp


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes, *, fsync: bool = True) -> Path:
    """Write ``data`` to ``path`` atomically: readers see the old file or the new one, never a part.

    The bytes go to ``.<name>.tmp-<pid>-<random>`` in the same directory, are flushed (and fsync-ed if
    ``fsync``), and then :func:`os.replace` moves the file into place. On any error the temporary file
    is removed and an existing ``path`` is untouched. The parent directory is created if needed.
    Returns the absolute path written.
    """
    target = _target(path)
    if not isinstance(data, bytes | bytearray | memoryview):
        raise ParameterTypeError("data", data, "bytes")
    _make_parent(target, "path")
    clean_stale_temporaries(target)
    while True:
        tmp = _temp_name(target, _TMP)
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
        except FileExistsError:  # pragma: no cover - 32 random bits collided
            continue
        except OSError as error:
            raise _output_error(target, error) from None
        break
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            if fsync:
                os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException as error:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(error, OSError) and error.errno in STORAGE_ERRNOS:
            raise _output_error(target, error) from None
        raise
    if fsync:
        _fsync_dir(target.parent)
    return target


def write_text_atomic(path: str | os.PathLike[str], text: str, *, encoding: str = "utf-8", fsync: bool = True) -> Path:
    """Write ``text`` atomically (see :func:`write_bytes_atomic`); no newline translation is done."""
    if not isinstance(text, str):
        raise ParameterTypeError("text", text, "str")
    return write_bytes_atomic(path, text.encode(encoding), fsync=fsync)


def _fsync_dir(directory: Path) -> None:
    """Make a rename in ``directory`` durable (best effort; not possible on every platform)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError as error:  # pragma: no cover - e.g. EINVAL on some filesystems
        if error.errno not in (errno.EINVAL, errno.EBADF, errno.EACCES):
            raise
    finally:
        os.close(fd)
