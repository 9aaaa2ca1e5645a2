"""Progress bars (issue 20, CLI): drawn through tqdm on a terminal only — in a pseudo-terminal the bars of a
sweep and of a study's multi-start appear on stderr; with ``--quiet`` (anywhere on the line), with stderr not
a terminal, and in worker processes, nothing; stdout and the files written are the same either way."""

from __future__ import annotations

import fcntl
import os
import pty
import select
import struct
import subprocess
import sys
import termios
from pathlib import Path

import pytest

FRONT = str(Path(__file__).parents[1] / "examples" / "studies" / "skyhook-robust-front.toml")
SWEEP = ["sweep", "quarter-car", "--controller", "self-zero-skyhook", "--grid", "c_t=2e4:3e5:60", "w_fc=0.2:6:50",
         "--workers", "1"]


def _on_a_terminal(args: list[str]) -> tuple[int, str, str]:
    """Run ``python args`` with stderr on a 100-column pseudo-terminal: (exit status, stdout, terminal text)."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    env = {**os.environ, "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1"}
    env.pop("RAILTUNE_QUIET", None)
    proc = subprocess.Popen([sys.executable, *args], stdout=subprocess.PIPE, stderr=slave, env=env)
    os.close(slave)
    chunks = []
    while True:
        ready, _, _ = select.select([master], [], [], 0.2)
        if ready:
            try:
                data = os.read(master, 65536)
            except OSError:                              # the child closed the terminal
                break
            if not data:
                break
            chunks.append(data)
        elif proc.poll() is not None:
            break
    with proc.stdout:
        out = proc.stdout.read().decode()
    proc.wait(timeout=300)
    os.close(master)
    return proc.returncode, out, b"".join(chunks).decode(errors="replace")


@pytest.mark.parametrize("where", ["before", "after"])
def test_sweep_bar_on_a_terminal_and_none_with_quiet(tmp_path: Path, where: str) -> None:
    code, out, tty = _on_a_terminal(["-m", "railtune", *SWEEP, "--out", str(tmp_path / "a")])
    assert code == 0 and "sweep:" in tty and "/3000 [" in tty and "point/s" in tty
    quiet = ["--quiet", *SWEEP] if where == "before" else [*SWEEP, "--quiet"]
    code_q, out_q, tty_q = _on_a_terminal(["-m", "railtune", *quiet, "--out", str(tmp_path / "b")])
    assert code_q == 0 and tty_q.strip() == ""
    assert out_q.replace("/b/", "/a/") == out                   # the same "wrote ..." lines
    assert (tmp_path / "a" / "sweep.csv").read_bytes() == (tmp_path / "b" / "sweep.csv").read_bytes()


def test_a_study_run_shows_its_multi_start_and_nothing_off_a_terminal(tmp_path: Path) -> None:
    code, _, tty = _on_a_terminal(["-m", "railtune", "run", FRONT, "--quick", "--workers", "1", "--out",
                                   str(tmp_path / "a")])
    assert code == 0 and "multi-start:" in tty and "start/s" in tty
    plain = subprocess.run([sys.executable, "-m", "railtune", "run", FRONT, "--quick", "--workers", "1", "--out",
                            str(tmp_path / "b")], capture_output=True, text=True, timeout=300,
                           env={**os.environ, "MPLBACKEND": "Agg"})
    assert plain.returncode == 0 and plain.stderr == ""


def test_worker_processes_never_draw(tmp_path: Path) -> None:
    script = tmp_path / "probe.py"
    script.write_text("import sys\n"
                      "from railtune.parallel import LocalExecutor\n"
                      "from railtune.progress import enabled\n"
                      "def probe(_):\n"
                      "    return enabled()\n"
                      "if __name__ == '__main__':\n"
                      "    with LocalExecutor(2) as ex:\n"
                      "        print('main', enabled(), 'workers', ex.map(probe, [0, 1]), file=sys.stderr)\n")
    code, _, tty = _on_a_terminal([str(script)])
    assert code == 0 and "main True workers [False, False]" in tty


def test_a_study_job_on_a_thread_keeps_the_runs_quiet_setting():
    """The paper studies run their parts as jobs on threads (submit_in_context): a pool thread starts from an empty
    context, so without the copy ``--quiet`` (a context variable) would not reach the jobs' progress bars."""
    from concurrent.futures import ThreadPoolExecutor

    from railtune import progress
    from railtune.parallel import submit_in_context

    with ThreadPoolExecutor(max_workers=1) as threads, progress.quiet():
        assert threads.submit(progress._QUIET.get).result() is False          # what a plain submit sees
        assert submit_in_context(threads, progress._QUIET.get).result() is True
