"""Hydra multirun entry point: every job is one DVC experiment with the job's overrides.

Run from the project root, e.g.::

    kinodyn sweep --multirun hydra/launcher=joblib hydra.launcher.n_jobs=2 \\
        'train.seeds=[0],[1]' encode.colormap=seismic,viridis

Each job calls ``dvc exp run --temp -S <override> ...`` (DVC composes params.yaml from conf/
with the same overrides), so its params, metrics and plots are in ``dvc exp show``, ``dvc exp
diff`` and ``kinodyn diff``, and its outputs in the DVC cache. The job's log
(``multirun/<date>/<time>/<job>/sweep.log``) keeps DVC's stage lines (which stage ran, which
did not change, which the run-cache restored), ``dvc.log`` beside it DVC's whole output. A
real dataset's raw files (git-ignored, made by no stage) are copied into each temporary
experiment (``-C``). A job whose experiment name exists already on
the current commit runs it again under that name (DVC refuses a taken name, and its ``-f``
would also rerun every stage): the old experiment's ref is dropped first, and the run-cache
restores every stage whose inputs are unchanged, so repeating a sweep costs no training.
:func:`sweep_jobs` gives the override lists of a sweep's jobs (and so, with
:func:`experiment_name`, their experiments' names) without running it. Any Hydra launcher
works: ``basic`` (sequential), ``joblib`` (processes here), ``submitit_local``, or on a cluster
``submitit_slurm`` / ``ray`` (each job then needs the repository and DVC cache on shared disk;
``submitit_slurm`` is tested against a real one-node SLURM in tests/test_slurm.py).
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import re
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.errors import HydraException
from omegaconf import DictConfig

from kinodyn.errors import ConfigError, KinodynError
from kinodyn.failures import debugging
from kinodyn.pipeline.provenance import raw_inputs

logger = logging.getLogger("kinodyn.sweep")
PROJECT_ROOT = Path.cwd()
#: Parallel jobs start their ``dvc exp run --temp`` at once; DVC's repository lock lets one in
#: and refuses the others with this message: they wait and try again.
LOCK_BUSY = "Unable to acquire lock"
LOCK_ATTEMPTS = 5
LOCK_WAIT_S = 3.0


#: Characters of the readable part of an experiment name (the overrides, sanitised).
READABLE_LENGTH = 80


def experiment_name(overrides: list[str]) -> str:
    """A DVC-safe experiment name made of the overrides, e.g. ``sweep-train.seeds-0-8c2f…``.

    The readable part (the overrides with every run of other characters than ``A-Za-z0-9._-``
    replaced by ``-``, runs of dots by one dot, cut to :data:`READABLE_LENGTH` characters) can
    be equal for different overrides (``1e-5`` and ``1e+5``; a difference past the cut), so the
    name ends in the first 10 hex digits of the SHA-256 of the exact override list (as JSON):
    different overrides give different names. The name is a valid git ref component (no
    ``..``, no leading ``-`` or ``.``, no trailing ``.lock`` or ``.``), as DVC needs.
    """
    text = "-".join(overrides) or "defaults"
    readable = re.sub(r"\.{2,}", ".", re.sub(r"[^A-Za-z0-9._-]+", "-", text))
    readable = readable.strip("-.")[:READABLE_LENGTH].rstrip("-.")
    digest = hashlib.sha256(json.dumps(overrides).encode()).hexdigest()[:10]
    return f"sweep-{readable}-{digest}" if readable else f"sweep-{digest}"


def sweep_jobs(overrides: Sequence[str]) -> list[list[str]]:
    """The override list of every job that ``--multirun`` with ``overrides`` launches.

    Hydra's basic sweeper's own expansion (``key=a,b``: one job per value, the product over
    the keys, in the order the keys first appear), with the ``hydra`` overrides left out as
    the job leaves them out; so ``experiment_name`` of each is the name its job gives.
    """
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    task = [o for o in overrides if not o.startswith("hydra")]
    batches = BasicSweeper.split_arguments(OverridesParser.create().parse_overrides(task), None)
    return [list(job) for batch in batches for job in batch]


def experiment_ref(root: Path, name: str) -> str | None:
    """The git ref of experiment ``name`` on the current commit where it exists, else None
    (DVC keeps it as ``refs/exps/<sha[:2]>/<sha[2:]>/<name>``)."""
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                          text=True, check=True).stdout.strip()
    ref = f"refs/exps/{head[:2]}/{head[2:]}/{name}"
    found = subprocess.run(["git", "show-ref", "--verify", "--quiet", ref], cwd=root)
    return ref if found.returncode == 0 else None


#: DVC's lines that say what a stage did (the rest of its output is the stages' own).
STAGE_LINE = re.compile(r"^(Stage '|Running stage '|Ran experiment|Reproducing experiment)")


def stage_lines(output: str) -> list[str]:
    """The lines of a ``dvc exp run`` output that say which stage ran, was skipped or was
    restored from the run-cache."""
    return [line for line in output.splitlines() if STAGE_LINE.match(line)]


def dvc_exp_command(overrides: list[str], copy_paths: Sequence[str] = ()) -> list[str]:
    """``dvc exp run --temp`` of one job; ``copy_paths`` (``-C``) are the git-ignored files it
    needs that no stage makes: a real dataset's raw data (DVC builds the temporary workspace
    from the commit, which does not hold it)."""
    command = ["dvc", "exp", "run", "--temp", "--name", experiment_name(overrides)]
    for path in copy_paths:
        command += ["-C", path]
    for override in overrides:
        command += ["-S", override]
    return command


def raw_data_paths(params: dict[str, Any], root: Path) -> list[str]:
    """The raw inputs of a real (not simulated) dataset that exist under ``root``: what a
    temporary experiment must be given (the simulate stage makes a simulated dataset's)."""
    dataset = params["dataset"]
    if dataset.get("simulated", False):
        return []
    return [path for path in raw_inputs(params) if (root / path).exists()]


#: The one-line errors of this process's failed jobs, in order (:func:`job`, :func:`main`).
FAILED_JOBS: list[str] = []


@hydra.main(config_path=str(PROJECT_ROOT / "conf"), config_name="config", version_base="1.3")
def job(config: DictConfig) -> str | None:
    """One sweep job (:func:`run_job`). Its error is kept for :func:`main` to report in one
    line after the sweep (Hydra would print it over several, with its own line before it);
    with ``KINODYN_DEBUG=1`` it propagates with its traceback."""
    try:
        return run_job(config)
    except KinodynError as error:
        if debugging():
            raise
        overrides = [o for o in HydraConfig.get().overrides.task if not o.startswith("hydra")]
        FAILED_JOBS.append(f"job [{' '.join(overrides)}]: {error}")
        return None


def run_job(config: DictConfig) -> str:
    """One sweep job: validate the composed config, then run it as a DVC experiment."""
    from omegaconf import OmegaConf

    from kinodyn.pipeline.params import validate_params

    params = OmegaConf.to_container(config, resolve=True)
    validate_params(params)  # fail before any compute
    overrides = [o for o in HydraConfig.get().overrides.task if not o.startswith("hydra")]
    command = dvc_exp_command(overrides, raw_data_paths(params, PROJECT_ROOT))
    name = experiment_name(overrides)
    previous = experiment_ref(PROJECT_ROOT, name)
    if previous is not None:
        logger.info("%s exists on this commit: running it again under its name", name)
        subprocess.run(["git", "update-ref", "-d", previous], cwd=PROJECT_ROOT, check=True)
    logger.info("%s", " ".join(command))
    for attempt in range(LOCK_ATTEMPTS):
        result = subprocess.run(command, cwd=PROJECT_ROOT, capture_output=True, text=True)
        if result.returncode == 0 or LOCK_BUSY not in result.stdout + result.stderr:
            break
        # another job holds the repository's lock while it starts its temp experiment
        logger.warning("%s: DVC lock busy, retrying (%d)", name, attempt + 1)
        time.sleep(LOCK_WAIT_S * (attempt + 1))
    # the whole output beside the job's log: the stages' own lines (epochs, times) included
    log = Path(HydraConfig.get().runtime.output_dir) / "dvc.log"
    log.write_text(result.stdout + result.stderr, encoding="utf-8")
    for line in stage_lines(result.stdout + result.stderr):
        logger.info("%s", line)
    if result.returncode != 0:
        last = ([line for line in (result.stdout + result.stderr).splitlines() if line.strip()]
                or ["no output"])[-1]
        raise KinodynError(f"dvc exp run of {name} failed ({last.strip()}); its whole output: "
                           f"{log}")
    return experiment_name(overrides)



def main(argv: list[str] | None = None) -> int:
    """``kinodyn sweep [HYDRA ARGUMENTS]``: Hydra reads its arguments from ``sys.argv``."""
    sys.argv = ["kinodyn sweep", *(sys.argv[1:] if argv is None else argv)]
    # Hydra then raises its own errors (a missing conf/) instead of printing them over several
    # lines; the command line reports each in one (kinodyn.failures)
    os.environ.setdefault("HYDRA_FULL_ERROR", "1")
    FAILED_JOBS.clear()
    try:
        job()
    except HydraException as error:
        raise ConfigError(f"{error} (kinodyn sweep runs in the project folder, beside "
                          f"conf/)") from error
    if FAILED_JOBS:
        more = f" ({len(FAILED_JOBS) - 1} more failed)" if len(FAILED_JOBS) > 1 else ""
        raise KinodynError(FAILED_JOBS[0] + more)
    return 0
