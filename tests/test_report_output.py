"""Atomic output directories and files: previous results survive errors, interrupts and kills."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from railtune.errors import ParameterError, ParameterTypeError
from railtune.report import atomic_output_dir, clean_stale_temporaries, write_bytes_atomic, write_text_atomic

POSIX = pytest.mark.skipif(os.name != "posix", reason="needs POSIX signals")


def _snapshot(directory: Path) -> dict[str, bytes]:
    return {str(p.relative_to(directory)): p.read_bytes() for p in sorted(directory.rglob("*")) if p.is_file()}


def _previous(final: Path) -> dict[str, bytes]:
    with atomic_output_dir(final) as out:
        (out / "scorecard.csv").write_bytes(b"a,b\n1,2\n")
        (out / "sub").mkdir()
        (out / "sub" / "fig.png").write_bytes(bytes(range(256)))
    return _snapshot(final)


def _siblings(final: Path) -> list[str]:
    return sorted(p.name for p in final.parent.iterdir() if p.name != final.name)


def _dead_pid() -> int:
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def test_success_replaces_final(tmp_path: Path) -> None:
    final = tmp_path / "results" / "study"
    before = _previous(final)
    assert before == {"scorecard.csv": b"a,b\n1,2\n", "sub/fig.png": bytes(range(256))}
    with atomic_output_dir(final) as out:
        assert out.parent == final.parent and out.name.startswith(".study.tmp-") and not any(out.iterdir())
        assert _snapshot(final) == before  # untouched while the run is in progress
        (out / "new.txt").write_text("new")
    assert _snapshot(final) == {"new.txt": b"new"}
    assert _siblings(final) == []


def test_exception_half_way_keeps_previous_results(tmp_path: Path) -> None:
    final = tmp_path / "study"
    before = _previous(final)
    with pytest.raises(RuntimeError, match="boom"):
        with atomic_output_dir(final) as out:
            (out / "scorecard.csv").write_bytes(b"partial")
            raise RuntimeError("boom")
    assert _snapshot(final) == before
    assert _siblings(final) == []


def test_keyboard_interrupt_keeps_previous_results(tmp_path: Path) -> None:
    final = tmp_path / "study"
    before = _previous(final)
    with pytest.raises(KeyboardInterrupt):
        with atomic_output_dir(final) as out:
            (out / "scorecard.csv").write_bytes(b"partial")
            raise KeyboardInterrupt
    assert _snapshot(final) == before and _siblings(final) == []


def test_failure_without_previous_leaves_nothing(tmp_path: Path) -> None:
    final = tmp_path / "study"
    with pytest.raises(ValueError):
        with atomic_output_dir(final) as out:
            (out / "x").write_text("x")
            raise ValueError
    assert list(tmp_path.iterdir()) == []


def test_final_must_be_directory(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("x")
    with pytest.raises(ParameterError):
        with atomic_output_dir(tmp_path / "file"):
            pass
    with pytest.raises(ParameterTypeError):
        with atomic_output_dir(3):  # type: ignore[arg-type]
            pass


_CHILD = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from railtune.report.output import atomic_output_dir
    with atomic_output_dir(Path(sys.argv[1])) as out:
        (out / "scorecard.csv").write_bytes(b"half-written")
        print(out, flush=True)
        time.sleep(60)
    """
)


def _start_child(final: Path) -> tuple[subprocess.Popen[str], Path]:
    child = subprocess.Popen([sys.executable, "-c", _CHILD, str(final)], stdout=subprocess.PIPE, text=True)
    assert child.stdout is not None
    line = child.stdout.readline().strip()  # the child is now half-way through writing
    assert line, "child did not start"
    return child, Path(line)


@POSIX
def test_sigkill_half_way_keeps_previous_results_and_next_run_cleans_up(tmp_path: Path) -> None:
    final = tmp_path / "study"
    before = _previous(final)
    child, tmp = _start_child(final)
    with child:
        child.kill()
        assert child.wait(timeout=10) == -signal.SIGKILL
    assert _snapshot(final) == before
    assert tmp.is_dir() and _siblings(final) == [tmp.name]  # a killed run cannot clean up after itself
    with atomic_output_dir(final) as out:
        assert not tmp.exists()  # ...but the next run removes the stale temporary of the dead pid
        (out / "ok").write_text("ok")
    assert _snapshot(final) == {"ok": b"ok"} and _siblings(final) == []


@POSIX
def test_sigterm_half_way_cleans_up(tmp_path: Path) -> None:
    final = tmp_path / "study"
    before = _previous(final)
    child, tmp = _start_child(final)
    with child:
        child.send_signal(signal.SIGTERM)
        assert child.wait(timeout=10) == 128 + signal.SIGTERM
    assert _snapshot(final) == before
    assert not tmp.exists() and _siblings(final) == []


@POSIX
def test_stale_temporaries_of_live_processes_are_kept(tmp_path: Path) -> None:
    final = tmp_path / "study"
    _previous(final)
    live = tmp_path / f".study.tmp-{os.getpid()}-abcd1234"
    dead = tmp_path / f".study.tmp-{_dead_pid()}-abcd1234"
    other = tmp_path / ".study.tmp-notapid-x"
    for path in (live, dead, other):
        path.mkdir()
    removed = clean_stale_temporaries(final)
    assert removed == [dead]
    assert live.exists() and other.exists() and not dead.exists()


@POSIX
def test_killed_during_swap_previous_result_is_restored(tmp_path: Path) -> None:
    final = tmp_path / "study"
    before = _previous(final)
    # simulate a process killed between "rename final aside" and "rename temp into place"
    pid = _dead_pid()
    aside = tmp_path / f".study.old-{pid}-0000aaaa"
    final.rename(aside)
    (tmp_path / f".study.tmp-{pid}-0000bbbb").mkdir()
    with pytest.raises(RuntimeError):
        with atomic_output_dir(final):
            assert _snapshot(final) == before  # restored on entry
            raise RuntimeError
    assert _snapshot(final) == before and _siblings(final) == []


def test_swap_failure_restores_previous(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    final = tmp_path / "study"
    before = _previous(final)
    real_rename = os.rename

    def failing_rename(src, dst):
        if Path(src).name.startswith(".study.tmp-"):
            raise OSError("disk on fire")
        return real_rename(src, dst)

    monkeypatch.setattr(os, "rename", failing_rename)
    with pytest.raises(OSError, match="disk on fire"):
        with atomic_output_dir(final) as out:
            (out / "x").write_text("x")
    monkeypatch.undo()
    assert _snapshot(final) == before and _siblings(final) == []


def test_a_concurrent_writer_inside_the_swap_window(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Another process puts its whole result in place between our two renames (the interleaving that made two
    concurrent `railtune run`s into one folder fail with ENOTEMPTY): the swap moves that result aside too and
    tries again; ours ends in place, whole, and nothing is left beside it."""
    import shutil

    final = tmp_path / "study"
    _previous(final)
    real_rename = os.rename
    other = tmp_path / "other"
    other.mkdir()
    (other / "theirs.txt").write_text("theirs")
    raced = []

    def racing_rename(src, dst):
        if Path(src).name.startswith(".study.tmp-") and not raced:   # the other writer slips in first
            raced.append(True)
            shutil.move(str(other), str(final))
        return real_rename(src, dst)

    monkeypatch.setattr(os, "rename", racing_rename)
    with atomic_output_dir(final) as out:
        (out / "ours.txt").write_text("ours")
    monkeypatch.undo()
    assert raced and sorted(p.name for p in final.iterdir()) == ["ours.txt"]
    assert _siblings(final) == []


def test_write_text_and_bytes_atomic(tmp_path: Path) -> None:
    path = tmp_path / "deep" / "a.txt"
    assert write_text_atomic(path, "héllo\nworld\n") == path
    assert path.read_bytes() == "héllo\nworld\n".encode()
    write_bytes_atomic(path, b"\x00\x01")
    assert path.read_bytes() == b"\x00\x01"
    assert sorted(p.name for p in path.parent.iterdir()) == ["a.txt"]
    with pytest.raises(ParameterTypeError):
        write_text_atomic(path, b"bytes")  # type: ignore[arg-type]
    with pytest.raises(ParameterTypeError):
        write_bytes_atomic(path, "text")  # type: ignore[arg-type]


def test_write_atomic_failure_keeps_old_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "a.txt"
    write_text_atomic(path, "old")

    def broken_fsync(fd: int) -> None:
        raise OSError("fsync failed")

    monkeypatch.setattr(os, "fsync", broken_fsync)
    with pytest.raises(OSError, match="fsync failed"):
        write_text_atomic(path, "new")
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]
