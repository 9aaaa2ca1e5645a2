"""Two runs into one results folder at once (issue 19, concurrency and storage): each run ends complete and
the folder then holds one run's results entirely — byte for byte what that run writes alone (the
``--out`` path aside, which the manifest and report name), never a mix of the two — and no temporary is left behind."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

STUDY = """\
[study]
name = "concurrent"
kind = "quarter-car"
seed = {seed}

[controller]
family = "skyhook"
c_t = {c_t}
"""


def _railtune(*args: str) -> subprocess.Popen:
    env = {**os.environ, "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    return subprocess.Popen([sys.executable, "-m", "railtune", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env, text=True)


def _tree(folder: Path, out: Path) -> dict[str, bytes]:
    """Every file of a results folder, with the ``--out`` path (the manifest and report name the command)
    replaced by a placeholder."""
    raw, escaped = str(out).encode(), str(out).replace("_", "\\_").encode()      # report.md escapes "_"
    return {str(p.relative_to(folder)): p.read_bytes().replace(raw, b"<OUT>").replace(escaped, b"<OUT>")
            for p in sorted(folder.rglob("*")) if p.is_file()}


def test_two_runs_into_one_folder_never_mix(tmp_path: Path) -> None:
    files, alone = [], []
    for seed, c_t in ((1, 150e3), (2, 250e3)):
        f = tmp_path / f"study-{seed}.toml"
        f.write_text(STUDY.format(seed=seed, c_t=c_t), encoding="utf-8")
        files.append(f)
        p = _railtune("run", str(f), "--out", str(tmp_path / f"alone-{seed}"))
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
        alone.append(_tree(tmp_path / f"alone-{seed}" / "concurrent", tmp_path / f"alone-{seed}"))
    # the two studies really differ, except in files that do not depend on the controller
    assert any(alone[0][k] != alone[1][k] for k in alone[0])
    out = tmp_path / "shared"
    for _ in range(3):
        procs = [_railtune("run", str(f), "--out", str(out)) for f in files]
        try:
            for p in procs:
                _, err = p.communicate(timeout=300)
                assert p.returncode == 0, err
        finally:                                      # a failed run leaves no process behind for later tests
            for p in procs:
                if p.poll() is None:
                    p.kill()
                    p.communicate()
        final = _tree(out / "concurrent", out)
        match = [k for k, a in enumerate(alone) if a == final]
        assert match, "the shared folder mixes the two runs"
        leftovers = [p.name for p in out.iterdir() if p.name != "concurrent"]
        assert not leftovers, leftovers
