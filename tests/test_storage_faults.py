"""Write failures midway (issue 19, concurrency and storage): the operating system refuses a write partway
through a run — here by a file-size limit (``RLIMIT_FSIZE``: every write past it fails with EFBIG, as a full
disk fails with ENOSPC) — and the run ends with one line naming the results folder and the reason, exit 2,
while the earlier results in that folder stay byte for byte what they were and no temporary is left behind.
"""

from __future__ import annotations

import errno
import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from railtune.errors import OutputError
from railtune.report.output import atomic_output_dir, write_text_atomic

STUDY = """\
[study]
name = "storage"
kind = "quarter-car"
seed = 1

[controller]
family = "skyhook"
c_t = {c_t}
"""


def _limited(limit_bytes: int | None):
    def preexec() -> None:
        if limit_bytes is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))
    return preexec


def _railtune(args: list[str], limit_bytes: int | None = None) -> subprocess.CompletedProcess:
    env = {**os.environ, "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1", "PYTHONDONTWRITEBYTECODE": "1"}
    return subprocess.run([sys.executable, "-m", "railtune", *args], capture_output=True, text=True, env=env,
                          timeout=300, preexec_fn=_limited(limit_bytes))


def _tree(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("command", ["run", "sweep"])
def test_write_failure_midway_keeps_earlier_results_and_is_one_line(tmp_path: Path, command: str) -> None:
    out = tmp_path / "out"
    if command == "run":
        study = tmp_path / "s.toml"
        study.write_text(STUDY.format(c_t=150e3))
        args, folder = ["run", str(study), "--out", str(out)], out / "storage"
    else:
        args, folder = ["sweep", "quarter-car", "--controller", "self-zero-skyhook", "--grid", "c_t=20e3:300e3:12",
                        "w_fc=0.5:3:10", "--out", str(out / "sweep")], out / "sweep"
    first = _railtune(args)
    assert first.returncode == 0, first.stderr
    before = _tree(folder)
    if command == "run":
        study.write_text(STUDY.format(c_t=250e3))        # a different result, refused midway
    else:
        args[args.index("c_t=20e3:300e3:12")] = "c_t=30e3:300e3:12"
    failed = _railtune(args, limit_bytes=3000)            # the small files pass, report.html / sweep.png do not
    assert failed.returncode == 2, (failed.stdout, failed.stderr)
    line = failed.stderr.strip()
    assert "\n" not in line and "Traceback" not in line
    assert line.startswith(f"railtune: error: could not write {folder}: File too large")
    assert line.endswith("earlier results there are intact")
    assert _tree(folder) == before                        # byte for byte the earlier run
    assert sorted(p.name for p in out.iterdir()) == [folder.name]        # no temporary left


def test_storage_errors_inside_a_result_folder_become_output_errors(tmp_path: Path) -> None:
    final = tmp_path / "result"
    with atomic_output_dir(final) as tmp:
        (tmp / "a.txt").write_text("earlier")
    for code in (errno.ENOSPC, errno.EROFS, errno.EDQUOT):
        with pytest.raises(OutputError) as info, atomic_output_dir(final) as tmp:
            (tmp / "a.txt").write_text("later")
            raise OSError(code, os.strerror(code), str(tmp / "tables" / "x.csv"))
        assert str(info.value) == (f"could not write {final}: {os.strerror(code)} ({Path('tables') / 'x.csv'}); "
                                   "earlier results there are intact")
        assert (final / "a.txt").read_text() == "earlier"
        assert sorted(p.name for p in tmp_path.iterdir()) == ["result"]
    with pytest.raises(ConnectionResetError), atomic_output_dir(final):    # not a storage error: as it was
        raise ConnectionResetError(errno.ECONNRESET, "reset")


def test_a_single_file_write_refused_by_the_system_is_an_output_error(tmp_path: Path, monkeypatch) -> None:
    target = tmp_path / "t.csv"
    write_text_atomic(target, "earlier\n")

    def refuse(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", refuse)
    with pytest.raises(OutputError, match="No space left on device"):
        write_text_atomic(target, "later\n")
    assert target.read_text() == "earlier\n" and sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]
