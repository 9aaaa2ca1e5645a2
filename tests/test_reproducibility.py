"""Reproducibility and safe outputs of ``railtune reproduce``.

* the same study, seed and options give byte-identical files (tables, manifest, figures, reports);
* a run killed with SIGKILL after it started writing leaves the previous results byte-for-byte intact,
  and the next run succeeds and removes the dead run's temporary directory;
* Ctrl-C ends a run within seconds, previous results intact.

tilt-pid-2017 ``--quick`` is used (≈ 6 s per run in-process; fo-skyhook-2018 ``--quick`` now runs its
fractional designs and Monte Carlo on a process pool and takes minutes).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import SHARED_TILT_SEED

from railtune.studies.registry import reproduce

STUDY = "tilt-pid-2017"
SEED = SHARED_TILT_SEED


def _digests(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def first_run(tmp_path_factory, shared_quick_tilt) -> tuple[Path, dict[str, str]]:
    """A copy of the session's quick run (conftest), which the tests below write over."""
    out = tmp_path_factory.mktemp("repro")
    shutil.copytree(shared_quick_tilt / STUDY, out / STUDY)
    return out, _digests(out / STUDY)


def test_same_seed_gives_byte_identical_outputs(first_run):
    out, before = first_run
    assert {"manifest.json", "tables/table5.csv", "tables/table6.csv", "report.html", "report.md"} <= set(before)
    written = reproduce(STUDY, out, seed=SEED, quick=True)
    after = _digests(out / STUDY)
    assert sorted(str(p.relative_to(out / STUDY)) for p in written) == sorted(after)
    assert after == before
    assert [p.name for p in out.iterdir()] == [STUDY]            # no temporaries left next to the result


def _run_cli(out: Path) -> list[str]:
    return [sys.executable, "-m", "railtune", "reproduce", STUDY, "--quick", "--seed", str(SEED), "--out", str(out)]


def test_killed_run_keeps_previous_results_and_next_run_succeeds(first_run, tmp_path):
    src, _ = first_run
    out = tmp_path / "results"
    shutil.copytree(src, out)
    previous = _digests(out / STUDY)
    # own session: SIGKILL goes to the run and to any worker processes it started (a batch-scheduler kill)
    proc = subprocess.Popen(_run_cli(out), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    prefix = f".{STUDY}.tmp-{proc.pid}-"
    deadline = time.monotonic() + 150.0
    started = None
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            tmps = [p for p in out.iterdir() if p.name.startswith(prefix)]
            # kill once the run has started writing into its temporary directory
            if tmps and (tmps[0] / "tables" / "table5.csv").exists():
                started = tmps[0]
                break
            time.sleep(0.01)
        assert started is not None, "the run finished or never started writing"
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    assert _digests(out / STUDY) == previous                     # previous results intact, byte for byte
    assert started.exists()                                      # the dead run's leftover is still there
    # the next run succeeds, replaces the results and cleans the leftover up
    done = subprocess.run(_run_cli(out), capture_output=True, text=True, timeout=150)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    assert not started.exists()
    assert [p.name for p in out.iterdir()] == [STUDY]
    after = _digests(out / STUDY)
    assert set(after) == set(previous)
    # tables and figures do not depend on how the run was started; the manifest records the command line
    for name in after:
        if name.startswith(("tables/", "figures/")):
            assert after[name] == previous[name], name


def test_ctrl_c_ends_a_run_within_seconds_and_keeps_previous_results(first_run, tmp_path):
    """Ctrl-C (SIGINT to the run's process group, as a terminal sends it) while the study's parts run concurrently:
    one line, exit 130 within a few seconds — the other parts and the workers are stopped, not waited for (it took
    30 s before ``concurrent_jobs`` aborted the executor) — no worker left, the previous results intact."""
    src, _ = first_run
    out = tmp_path / "results"
    shutil.copytree(src, out)
    previous = _digests(out / STUDY)
    proc = subprocess.Popen(_run_cli(out), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        time.sleep(6.0)                      # inside the concurrent design / implementation / robust part
        assert proc.poll() is None, "the run ended before it could be interrupted"
        os.killpg(proc.pid, signal.SIGINT)
        t0 = time.monotonic()
        _, err = proc.communicate(timeout=60)
        took = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
    assert proc.returncode == 130 and "railtune: interrupted" in err and "Traceback" not in err, err
    assert took < 8.0, f"the interrupted run took {took:.1f} s to end"
    with pytest.raises(ProcessLookupError):
        os.killpg(proc.pid, 0)               # no process of the run's group is left
    assert _digests(out / STUDY) == previous
