"""Stage workers die with their parent: a killed stage leaves no worker writing on."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

import kinodyn
from kinodyn.pipeline.parallel import parallel_map

PARENT = textwrap.dedent("""
    import os, sys, time
    from kinodyn.pipeline.parallel import parallel_map
    import sleeper
    parallel_map(sleeper.report_and_sleep, [(0,), (1,)], 2)
""")
SLEEPER = textwrap.dedent("""
    import os, sys, time
    def report_and_sleep(i):
        # one write of at most PIPE_BUF bytes: the two workers' lines cannot interleave
        os.write(1, f"{os.getpid()}\\n".encode())
        time.sleep(120)
""")


def alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie, dead but not yet reaped, counts as gone)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_workers_die_when_the_stage_process_is_killed(tmp_path: Path) -> None:
    (tmp_path / "sleeper.py").write_text(SLEEPER)
    src = Path(kinodyn.__file__).resolve().parents[1]  # the kinodyn under test
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(src)])}
    parent = subprocess.Popen([sys.executable, "-c", PARENT], cwd=tmp_path, env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                              start_new_session=True)
    workers: list[int] = []
    try:
        assert parent.stdout is not None
        workers = [int(parent.stdout.readline()) for _ in range(2)]
        assert parent.pid not in workers and all(alive(pid) for pid in workers)
        parent.send_signal(signal.SIGKILL)  # the parent only, not its process group
        parent.wait()
        deadline = time.monotonic() + 20
        while any(alive(pid) for pid in workers) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert [pid for pid in workers if alive(pid)] == []
    finally:  # whatever happened, leave no process of this test behind
        for pid in [parent.pid, *workers]:
            if alive(pid):
                os.kill(pid, signal.SIGKILL)
        parent.wait()


def test_one_worker_runs_in_this_process() -> None:
    assert parallel_map(os.getpid, [(), ()], 1) == [os.getpid(), os.getpid()]
