"""A real single-node SLURM on localhost, started and stopped by a test (Debian's slurm-wlm).

:func:`local_cluster` writes its own ``slurm.conf`` and munge key into a fresh folder under
/tmp, starts ``munged`` (as the munge user, its own socket), ``slurmctld`` and ``slurmd`` in the
foreground as child processes on free ports (a SLURM or munge the system runs is left alone),
waits until ``sinfo`` reports the node idle and yields the environment that points SLURM's
commands (``sbatch``, ``squeue``, ``sinfo``) at it. On leaving it cancels the cluster's jobs and
stops every daemon it started, and fails if any of them is still alive.

Settings checked on Debian 12's slurm-wlm 22.05 as root: ``ProctrackType=proctrack/linuxproc``,
``TaskPlugin=task/none``, ``SlurmdUser=root`` and no cgroup.conf (``CgroupPlugin=disabled`` is
not a valid value in 22.05: slurmd then fails to start); munged refuses to run as root.
"""

from __future__ import annotations

import contextlib
import getpass
import os
import pwd
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

MUNGE_USER = "munge"
PARTITION = "debug"
#: Memory the node offers jobs (MB): small enough for any CI machine, enough for smoke jobs.
REAL_MEMORY_MB = 4000
START_TIMEOUT_S = 60.0
STOP_TIMEOUT_S = 15.0
REQUIRED = ("munged", "slurmctld", "slurmd", "sbatch", "sinfo", "squeue", "scancel", "runuser")


def missing_programs() -> list[str]:
    """The programs (and the munge user) this cluster needs that are not installed."""
    missing = [name for name in REQUIRED
               if shutil.which(name) is None and not Path("/usr/sbin", name).is_file()]
    try:
        pwd.getpwnam(MUNGE_USER)
    except KeyError:
        missing.append(f"user {MUNGE_USER}")
    return missing


def program(name: str) -> str:
    return shutil.which(name) or str(Path("/usr/sbin", name))


def free_ports(count: int) -> list[int]:
    """``count`` TCP ports nothing listens on now (picked by the kernel)."""
    sockets = [socket.socket() for _ in range(count)]
    try:
        for sock in sockets:
            sock.bind(("127.0.0.1", 0))
        return [sock.getsockname()[1] for sock in sockets]
    finally:
        for sock in sockets:
            sock.close()


@dataclass(frozen=True)
class Cluster:
    """A running cluster: its folder, partition and the environment its commands need."""

    root: Path
    partition: str
    env: dict[str, str]

    def run(self, *command: str) -> str:
        """Run a SLURM client command against this cluster; its stdout (fails on error)."""
        result = subprocess.run(command, env=self.env, capture_output=True, text=True,
                                timeout=30)
        if result.returncode != 0:
            raise RuntimeError(f"{' '.join(command)} failed: {result.stderr.strip()}")
        return result.stdout

    def wait_until_queue_empty(self, timeout_s: float = 60.0) -> None:
        """Wait until ``squeue`` lists no job: the controller has handled every job's end.

        A client such as submitit may return as soon as a job's output exists, while the
        batch script is still finishing; only then does slurmctld log ``_job_complete``.
        """
        deadline = time.monotonic() + timeout_s
        while self.run("squeue", "--noheader", "--format=%i").strip():
            if time.monotonic() > deadline:
                raise RuntimeError(f"jobs still queued after {timeout_s:.0f} s:\n"
                                   + self.run("squeue"))
            time.sleep(0.5)

    def log(self, daemon: str) -> str:
        """The log of ``munged``, ``slurmctld`` or ``slurmd`` so far."""
        path = self.root / "log" / f"{daemon}.log"
        return path.read_text(errors="replace") if path.is_file() else ""


def node_name() -> str:
    """This machine's short host name, as slurmd and SlurmctldHost want it."""
    return socket.gethostname().split(".")[0]


def slurm_conf(root: Path, host: str, cpus: int, ports: list[int], extra: str = "") -> str:
    """The slurm.conf of a one-node cluster on 127.0.0.1 with every file under ``root``;
    ``extra`` lines go last (they override the ones above)."""
    return "\n".join([
        "ClusterName=kinodyn-test",
        f"SlurmctldHost={host}(127.0.0.1)",
        f"SlurmctldPort={ports[0]}",
        f"SlurmdPort={ports[1]}",
        f"SrunPortRange={ports[2]}-{ports[2] + 50}",
        "AuthType=auth/munge",
        "CredType=cred/munge",
        f"AuthInfo=socket={root / 'munge-socket' / 'munge.socket'}",
        "SlurmUser=root",
        "SlurmdUser=root",
        f"StateSaveLocation={root / 'state'}",
        f"SlurmdSpoolDir={root / 'spool'}",
        f"SlurmctldPidFile={root / 'run' / 'slurmctld.pid'}",
        f"SlurmdPidFile={root / 'run' / 'slurmd.pid'}",
        f"SlurmctldLogFile={root / 'log' / 'slurmctld.log'}",
        f"SlurmdLogFile={root / 'log' / 'slurmd.log'}",
        "ProctrackType=proctrack/linuxproc",
        "TaskPlugin=task/none",
        "JobAcctGatherType=jobacct_gather/none",
        "AccountingStorageType=accounting_storage/none",
        "SelectType=select/cons_tres",
        "SelectTypeParameters=CR_CPU",
        "ReturnToService=2",
        "MpiDefault=none",
        "SwitchType=switch/none",
        "SlurmctldTimeout=30",
        "SlurmdTimeout=30",
        "SlurmctldDebug=info",
        "SlurmdDebug=info",
        f"NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} RealMemory={REAL_MEMORY_MB} State=UNKNOWN",
        f"PartitionName={PARTITION} Nodes={host} Default=YES MaxTime=INFINITE State=UP",
        extra,
        "",
    ])


def prepare(root: Path, extra: str = "") -> tuple[Path, list[int]]:
    """Write slurm.conf and a munge key under ``root``; the conf path and the ports used."""
    root.chmod(0o755)  # munged (not root) must reach its own folder
    for name in ("state", "spool", "run", "log"):
        (root / name).mkdir()
    munge = root / "munge"  # the key: the munge user's alone
    munge.mkdir(mode=0o700)
    key = munge / "munge.key"
    key.write_bytes(os.urandom(1024))
    key.chmod(0o400)
    sockets = root / "munge-socket"  # the socket's folder: every user must reach it
    sockets.mkdir(mode=0o755)
    for path in (munge, key, sockets):
        shutil.chown(path, MUNGE_USER, MUNGE_USER)
    munge_log = root / "log" / "munged.log"
    munge_log.touch()
    shutil.chown(munge_log, MUNGE_USER, MUNGE_USER)
    ports = free_ports(3)
    conf = root / "slurm.conf"
    conf.write_text(slurm_conf(root, node_name(), os.cpu_count() or 1, ports, extra))
    return conf, ports


def start(name: str, command: list[str], root: Path, env: dict[str, str],
          started: dict[str, subprocess.Popen]) -> None:
    """Start one daemon in the foreground, its stdout and stderr in log/<name>.out."""
    out = (root / "log" / f"{name}.out").open("w")
    started[name] = subprocess.Popen(command, env=env, stdout=out, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, start_new_session=True)
    out.close()


def tail(root: Path, name: str, lines: int = 15) -> str:
    text = "".join(path.read_text(errors="replace")
                   for path in sorted((root / "log").glob(f"{name}.*")) if path.is_file())
    return "\n".join(text.splitlines()[-lines:])


def wait_for(what: str, ready, started: dict[str, subprocess.Popen], root: Path) -> None:
    """Poll ``ready()`` until true; fail with the log tail of a daemon that died or stalled."""
    deadline = time.monotonic() + START_TIMEOUT_S
    while time.monotonic() < deadline:
        for name, process in started.items():
            if process.poll() is not None:
                raise RuntimeError(f"{name} exited with status {process.returncode} while "
                                   f"waiting for {what}; its log ends:\n{tail(root, name)}")
        if ready():
            return
        time.sleep(0.5)
    logs = "\n".join(f"-- {name}:\n{tail(root, name)}" for name in started)
    raise RuntimeError(f"no {what} after {START_TIMEOUT_S:.0f} s; the logs end:\n{logs}")


def node_idle(env: dict[str, str]) -> bool:
    result = subprocess.run([program("sinfo"), "--noheader", "--format=%t"], env=env,
                            capture_output=True, text=True)
    return result.returncode == 0 and result.stdout.split() == ["idle"]


def stop(started: dict[str, subprocess.Popen], env: dict[str, str]) -> None:
    """Cancel this user's jobs on the cluster, then stop the daemons, newest first."""
    if "slurmctld" in started and started["slurmctld"].poll() is None:
        subprocess.run([program("scancel"), "--full", "--user", getpass.getuser()], env=env,
                       capture_output=True)
    for process in reversed(list(started.values())):
        if process.poll() is None:
            process.send_signal(signal.SIGTERM)
            try:
                process.wait(STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(STOP_TIMEOUT_S)


def survivors(root: Path) -> str:
    """``pgrep`` lines of processes whose command line names ``root`` (the daemons do)."""
    result = subprocess.run(["pgrep", "-a", "-f", str(root)], capture_output=True, text=True)
    return result.stdout.strip()


@contextlib.contextmanager
def local_cluster(extra_conf: str = "") -> Iterator[Cluster]:
    """Start munged, slurmctld and slurmd for a one-node cluster; stop them all on exit.

    ``extra_conf``: lines appended to slurm.conf. A daemon that exits or a node that is not
    idle within :data:`START_TIMEOUT_S` raises RuntimeError with the daemons' log tails.
    """
    root = Path(tempfile.mkdtemp(prefix="kinodyn-slurm-"))  # short: a socket path <= 108
    started: dict[str, subprocess.Popen] = {}
    env = dict(os.environ)
    try:
        conf, _ = prepare(root, extra_conf)
        env["SLURM_CONF"] = str(conf)
        munge, socket_path = root / "munge", root / "munge-socket" / "munge.socket"
        start("munged", [program("runuser"), "-u", MUNGE_USER, "--", program("munged"),
                         "--foreground", f"--socket={socket_path}",
                         f"--key-file={munge / 'munge.key'}",
                         f"--pid-file={munge / 'munged.pid'}",
                         f"--seed-file={munge / 'munged.seed'}",
                         f"--log-file={root / 'log' / 'munged.log'}"], root, env, started)
        wait_for("munge socket", socket_path.exists, started, root)
        start("slurmctld", [program("slurmctld"), "-D", "-f", str(conf)], root, env, started)
        start("slurmd", [program("slurmd"), "-D", "-N", node_name(), "-f", str(conf)],
              root, env, started)
        wait_for("idle node in sinfo", lambda: node_idle(env), started, root)
        yield Cluster(root, PARTITION, env)
    finally:
        stop(started, env)
        left = survivors(root)
        if left:
            raise RuntimeError(f"SLURM test daemons still running after stop:\n{left}")
        shutil.rmtree(root, ignore_errors=True)
