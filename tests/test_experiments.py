"""What users run, on a throwaway copy with the real dvc and the tiny simulated dataset.

The own experiment commands of docs/experiments.md (exp run, exp show, kinodyn diff) are run as
written by tests/test_readme_experiments.py."""

from __future__ import annotations

import json
import platform
import re
import subprocess
import time

import pytest
from conftest import KINODYN, BuiltProject, commit, git
from pipeline_copy import copy_project, dvc, ran_stages

from kinodyn.numerics import cpu_flags, x86_avx2
from kinodyn.tools.sweep import experiment_name

SMOKE = "dataset=smoke"
# The tests that change the project (experiments, remotes) take their own copy of the smoke
# baseline (conftest.smoke_copy); those that only read it share it (conftest.smoke_baseline).


@pytest.mark.slow
def test_queued_two_experiment_sweep_completes(smoke_copy):
    project = smoke_copy
    dvc(project, "exp", "run", "--queue", "-S", SMOKE, "-S", "train.seeds=[7],[8]")
    dvc(project, "queue", "start", "-j", "2")
    deadline = time.monotonic() + 600
    while time.monotonic() < deadline:
        status = dvc(project, "queue", "status")
        if "Running" not in status and "Queued" not in status:
            break
        time.sleep(5)
    assert status.count("Success") >= 2, status
    table = dvc(project, "exp", "show", "--md", "--keep", "train.seeds")
    assert "[7]" in table and "[8]" in table


@pytest.mark.slow
@pytest.mark.parametrize(("launcher", "seeds"), [
    # joblib, two jobs at once, is the sweeps' own launcher: tests/test_sweep_report.py runs
    # it on smoke data and reads both jobs' experiments from dvc exp show (CI time, #16)
    (["hydra/launcher=submitit_local"], (21, 22)),
])
def test_hydra_multirun_two_jobs_land_in_dvc_exp_show(smoke_copy, launcher, seeds):
    project = smoke_copy
    sweep = f"train.seeds=[{seeds[0]}],[{seeds[1]}]"
    result = subprocess.run([KINODYN, "sweep", "--multirun", *launcher,
                             SMOKE, sweep], cwd=project, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    names = dvc(project, "exp", "list", "--name-only").split()
    for seed in seeds:
        name = experiment_name([SMOKE, f"train.seeds=[{seed}]"])
        assert name.startswith(f"sweep-dataset-smoke-train.seeds-{seed}-") and name in names
    shown = json.loads(dvc(project, "exp", "show", "--json"))
    params = [rev["data"]["params"]["params.yaml"]["data"]["train"]["seeds"]
              for entry in shown for experiment in entry.get("experiments") or []
              if experiment["name"].startswith("sweep-") for rev in experiment["revs"]]
    assert [seeds[0]] in params and [seeds[1]] in params


@pytest.mark.slow
def test_horizon_experiment_on_the_default_dataset_leaves_ingest(tmp_path):
    """`dvc exp run -S label.horizon=4` on the default (pushing) data, up to the label stage."""
    project = copy_project(tmp_path / "repo", None)
    dvc(project, "repro", "label")
    # --allow-empty: where the committed dvc.lock is this very run's, nothing has changed
    commit(project, "data stages", "--allow-empty")
    output = dvc(project, "exp", "run", "-S", "label.horizon=4", "label")
    assert "Stage 'simulate' didn't change" in output
    assert "Stage 'ingest' didn't change" in output
    assert ran_stages(output) == {"label"}


@pytest.mark.slow
def test_a_teammate_pulls_the_results_instead_of_recomputing(smoke_copy, tmp_path):
    """`dvc push` to the default remote (its path set per clone, as docs/experiments.md says),
    a fresh clone, `dvc pull`: every output is back, `dvc status` is clean, `dvc repro` runs
    nothing."""
    storage = tmp_path / "storage"
    dvc(smoke_copy, "remote", "modify", "--local", "shared", "url", str(storage))
    assert "Everything is up to date" not in dvc(smoke_copy, "push")
    clone = tmp_path / "clone"
    git(tmp_path, "clone", "-q", str(smoke_copy), str(clone))
    dvc(clone, "remote", "modify", "--local", "shared", "url", str(storage))
    dvc(clone, "pull")
    assert "Data and pipelines are up to date" in dvc(clone, "status")
    output = dvc(clone, "repro")
    assert ran_stages(output) == set(), output
    assert "didn't change, skipping" in output


@pytest.mark.slow
def test_experiments_travel_through_a_git_remote(smoke_copy, tmp_path):
    """`dvc exp push` to a bare git repository (and its outputs to the DVC remote); a fresh
    clone's `dvc exp pull` lists the experiment with its params and metrics."""
    storage, bare = tmp_path / "storage", tmp_path / "team.git"
    dvc(smoke_copy, "remote", "modify", "--local", "shared", "url", str(storage))
    git(tmp_path, "init", "-q", "--bare", str(bare))
    git(smoke_copy, "remote", "add", "team", str(bare))
    git(smoke_copy, "push", "-q", "team", "HEAD:refs/heads/main")
    dvc(smoke_copy, "exp", "run", "--temp", "--name", "shared-seed", "-S", SMOKE,
        "-S", "train.seeds=[31]")
    dvc(smoke_copy, "exp", "push", "team", "shared-seed")
    clone = tmp_path / "clone"
    git(tmp_path, "clone", "-q", "--branch", "main", str(bare), str(clone))
    dvc(clone, "remote", "modify", "--local", "shared", "url", str(storage))
    dvc(clone, "exp", "pull", "origin", "shared-seed")  # the clone's name for the bare repo
    shown = json.loads(dvc(clone, "exp", "show", "--json"))
    (experiment,) = [e for entry in shown for e in entry.get("experiments") or []
                     if e["name"] == "shared-seed"]
    data = experiment["revs"][0]["data"]
    assert data["params"]["params.yaml"]["data"]["train"]["seeds"] == [31]
    metrics = data["metrics"]["reports/smoke/metrics.json"]["data"]
    assert 0.0 <= metrics["scores"]["p"]["test_f1_0"]["mean"] <= 1.0


@pytest.mark.slow
def test_progress_lines_in_the_repro_log(smoke_baseline: BuiltProject):
    """Outside a terminal every finished epoch is one line naming its runs, with the time
    left; `dvc repro` shows the stages' lines."""
    log = smoke_baseline.repro_log
    lines = re.findall(r"train ([^:\n]+): epoch (\d+)/(\d+) .*\(\d+ s, about \d+ s left\)", log)
    assert lines, log[-3000:]
    runs = {name for group, _, _ in lines for name in group.split(", ")}
    assert {"p-s0", "p-s1", "p-s2"} <= runs
    assert any(done == total for _, done, total in lines)


@pytest.mark.slow
def test_dvc_sees_the_dvclive_curves(smoke_baseline: BuiltProject):
    """`dvc plots show` renders the dvclive curves; `dvc exp show` lists its metrics."""
    plots = json.loads(dvc(smoke_baseline.root, "plots", "show", "--json"))["data"]
    curve = "reports/smoke/live/plots/metrics/p-s0/val_macro_f1.tsv"
    assert curve in plots, sorted(plots)
    values = json.dumps(plots[curve])
    assert '"step"' in values and '"val_macro_f1"' in values
    # the report's confusion and utilisation bars (stage aggregate) are DVC plots too
    assert {"reports/smoke/plots/confusion/p.json",
            "reports/smoke/plots/utilisation/p.json"} <= set(plots), sorted(plots)
    shown = json.loads(dvc(smoke_baseline.root, "exp", "show", "--json"))
    workspace = next(entry for entry in shown if entry["rev"] == "workspace")
    live = workspace["data"]["metrics"]["reports/smoke/live/metrics.json"]["data"]
    assert live["p-s0"]["selected_epoch"] >= 1
    assert 0.0 <= live["p-s0"]["val_macro_f1"] <= 1.0


@pytest.mark.slow
def test_every_stage_of_dvc_repro_runs_with_the_pins(smoke_baseline: BuiltProject):
    """Each stage that `dvc repro` started logged the numerics its libraries report: on an
    x86-64 CPU with AVX2 the AVX2 kernels and one thread per library, whatever the shell set."""
    log = smoke_baseline.repro_log
    started = re.findall(r"Running stage '(\w+)'", log)
    lines = re.findall(r"kinodyn\.numerics INFO (numerics .*)", log)
    assert len(lines) == len(started) > 0, log[-3000:]
    if x86_avx2(platform.machine(), cpu_flags()):
        assert all(line.startswith("numerics pinned, ISA pinned: ATen capability AVX2, torch "
                                   "threads 1, openblas 1 (Haswell)") for line in lines), lines
