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


def survivors_of_killing(parent: subprocess.Popen, processes: list[int],
                         seconds: float = 20) -> list[int]:
    """Kill ``parent`` alone (SIGKILL, not its process group), reap it, and return those of
    ``processes`` still running ``seconds`` later (sooner when all have ended)."""
    parent.send_signal(signal.SIGKILL)
    parent.wait()
    deadline = time.monotonic() + seconds
    while any(alive(pid) for pid in processes) and time.monotonic() < deadline:
        time.sleep(0.1)
    return [pid for pid in processes if alive(pid)]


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
        assert survivors_of_killing(parent, workers) == []
    finally:  # whatever happened, leave no process of this test behind
        for pid in [parent.pid, *workers]:
            if alive(pid):
                os.kill(pid, signal.SIGKILL)
        parent.wait()


def test_one_worker_runs_in_this_process() -> None:
    assert parallel_map(os.getpid, [(), ()], 1) == [os.getpid(), os.getpid()]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("wrapper", [[], ["/bin/sh", "-c"], ["bash", "-c"]],
                         ids=["direct", "sh -c", "bash -c"])
def test_the_dvc_process_is_the_parent_or_the_one_above_its_shell(wrapper) -> None:
    # what DVC starts a stage with: `$SHELL -c cmd` (bash execs cmd, dash does not) or cmd
    code = "from kinodyn.pipeline.stage import dvc_process; print(dvc_process())"
    command = [sys.executable, "-c", code]
    if wrapper:
        command = [*wrapper, " ".join([sys.executable, "-c", f"'{code}'"])]
    result = subprocess.run(command, capture_output=True, text=True, check=True)
    assert int(result.stdout) == os.getpid()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_process_ends_once_the_one_it_watches_has_ended(tmp_path: Path) -> None:
    watched = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
    code = (f"import signal, time; from kinodyn.pipeline.stage import end_with; "
            f"end_with({watched.pid}, signal.SIGTERM, every_s=0.1); print('watching', "
            f"flush=True); time.sleep(120)")
    watcher = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert watcher.stdout is not None and watcher.stdout.readline() == "watching\n"
        time.sleep(0.5)
        assert watcher.poll() is None  # it runs on while the watched process does
        watched.kill()
        watched.wait()
        assert watcher.wait(timeout=20) == -signal.SIGTERM
    finally:
        for process in (watched, watcher):
            if process.poll() is None:
                process.kill()
                process.wait()
