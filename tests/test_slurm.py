"""Hydra's submitit_slurm launcher against a real single-node SLURM started by the test.

The cluster (tests/slurm_cluster.py) is Debian's slurm-wlm and munge on localhost; CI installs
them (.ci/run). Without them the test is skipped, saying which program is missing.
"""

from __future__ import annotations

import json
import os
import re
import subprocess

import pytest
from conftest import KINODYN
from pipeline_copy import dvc
from slurm_cluster import local_cluster, missing_programs, survivors

from kinodyn.tools.sweep import dvc_exp_command, experiment_name

SMOKE = "dataset=smoke"
SEEDS = (41, 42)
needs_slurm = pytest.mark.skipif(
    bool(missing_programs()),
    reason=f"SLURM/munge not installed (no {', '.join(missing_programs())}): "
           "apt-get install slurm-wlm munge")


@pytest.mark.slow
@needs_slurm
def test_the_cluster_runs_a_batch_job_and_leaves_no_daemon(tmp_path):
    output = tmp_path / "job.out"
    with local_cluster() as cluster:
        assert cluster.run("sinfo", "--noheader", "--format=%P %t %c").split() == [
            f"{cluster.partition}*", "idle", str(os.cpu_count())]
        submitted = cluster.run("sbatch", "--wait", f"--output={output}", "--wrap",
                                "echo job $SLURM_JOB_ID on $SLURM_JOB_PARTITION")
        root = cluster.root
    (job_id,) = re.findall(r"Submitted batch job (\d+)", submitted)
    assert output.read_text() == f"job {job_id} on {cluster.partition}\n"
    assert not survivors(root) and not root.exists()


@pytest.mark.slow
@needs_slurm
def test_a_daemon_that_fails_to_start_is_named_with_its_log():
    """slurmd cannot make its spool folder: the error names it and quotes its log."""
    with pytest.raises(RuntimeError) as failure:
        with local_cluster(extra_conf="SlurmdSpoolDir=/proc/no-such-spool"):
            pass
    message = str(failure.value)
    assert message.startswith("slurmd exited with status 1 while waiting for idle node in "
                              "sinfo; its log ends:\n"), message
    assert "fatal: mkdir(/proc/no-such-spool): No such file or directory" in message


def launcher_overrides(partition: str, folder: str) -> list[str]:
    """What a user sets for submitit_slurm: partition, time, CPUs and memory per job."""
    return ["hydra/launcher=submitit_slurm", f"hydra.launcher.partition={partition}",
            "hydra.launcher.timeout_min=30", "hydra.launcher.cpus_per_task=1",
            "hydra.launcher.mem_gb=1", f"hydra.launcher.submitit_folder={folder}/%j"]


@pytest.mark.slow
@needs_slurm
def test_submitit_slurm_sweep_runs_each_job_under_slurm(smoke_copy, tmp_path):
    """Two jobs, each a `dvc exp run --temp` in its own SLURM batch job; both in exp show.
    The project is this test's copy of the committed smoke baseline (conftest.smoke_copy)."""
    project, folder = smoke_copy, tmp_path / "submitit"
    sweep = f"train.seeds=[{SEEDS[0]}],[{SEEDS[1]}]"
    with local_cluster() as cluster:
        result = subprocess.run(
            [KINODYN, "sweep", "--multirun",
             *launcher_overrides(cluster.partition, str(folder)),
             f"hydra.sweep.dir={tmp_path / 'multirun'}", SMOKE, sweep],
            cwd=project, env=cluster.env, capture_output=True, text=True, timeout=1500)
        if result.returncode == 0:
            cluster.wait_until_queue_empty()
        controller_log = cluster.log("slurmctld")
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    # submitit sends the sweep as one job array (`#SBATCH --array=0-1`): a folder per task
    # named by its SLURM id; in each, submitit read that id from SLURM's environment, and the
    # controller saw the task exit 0
    (submission,) = folder.glob("*/*_submission.sh")
    assert "#SBATCH --array=0-1" in submission.read_text()
    tasks = sorted(path.name for path in folder.iterdir() if re.fullmatch(r"\d+_\d+", path.name))
    array = submission.parent.name
    assert tasks == [f"{array}_0", f"{array}_1"], sorted(p.name for p in folder.iterdir())
    commands = []
    for task in tasks:
        log = (folder / task / f"{task}_0_log.out").read_text()
        assert f"JobEnvironment(job_id={task}," in log, log
        commands += re.findall(r"dvc exp run --temp .*", log)
        assert re.search(rf"_job_complete: JobId={task}\(\d+\) WEXITSTATUS 0\n",
                         controller_log), controller_log[-2000:]
    assert sorted(commands) == [" ".join(dvc_exp_command([SMOKE, f"train.seeds=[{seed}]"]))
                                for seed in SEEDS]
    names = dvc(project, "exp", "list", "--name-only").split()
    for seed in SEEDS:
        assert experiment_name([SMOKE, f"train.seeds=[{seed}]"]) in names
    shown = json.loads(dvc(project, "exp", "show", "--json"))
    seeds = sorted(rev["data"]["params"]["params.yaml"]["data"]["train"]["seeds"]
                   for entry in shown for experiment in entry.get("experiments") or []
                   if experiment["name"].startswith("sweep-") for rev in experiment["revs"])
    assert seeds == [[SEEDS[0]], [SEEDS[1]]]
