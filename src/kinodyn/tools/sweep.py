"""Hydra multirun entry point: every job is one DVC experiment with the job's overrides.

Run from the project root, e.g.::

    python -m kinodyn.sweep --multirun hydra/launcher=joblib hydra.launcher.n_jobs=2 \\
        'train.seeds=[0],[1]' encode.colormap=seismic,viridis

Each job calls ``dvc exp run --temp -S <override> ...`` (DVC composes params.yaml from conf/
with the same overrides), so its params, metrics and plots are in ``dvc exp show``, ``dvc exp
diff`` and ``python -m kinodyn.diff``, and its outputs in the DVC cache. Any Hydra launcher
works: ``basic`` (sequential), ``joblib`` (processes here), ``submitit_local``, or on a cluster
``submitit_slurm`` / ``ray`` (each job then needs the repository and DVC cache on shared disk;
``submitit_slurm`` is tested against a real one-node SLURM in tests/test_slurm.py).
"""

from __future__ import annotations

import hashlib
import json
import logging
import re
import subprocess
import time
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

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


def dvc_exp_command(overrides: list[str]) -> list[str]:
    command = ["dvc", "exp", "run", "--temp", "--name", experiment_name(overrides)]
    for override in overrides:
        command += ["-S", override]
    return command


@hydra.main(config_path=str(PROJECT_ROOT / "conf"), config_name="config", version_base="1.3")
def job(config: DictConfig) -> str:
    """One sweep job: validate the composed config, then run it as a DVC experiment."""
    from omegaconf import OmegaConf

    from kinodyn.pipeline.schema import validate_params

    validate_params(OmegaConf.to_container(config, resolve=True))  # fail before any compute
    overrides = [o for o in HydraConfig.get().overrides.task if not o.startswith("hydra")]
    command = dvc_exp_command(overrides)
    logger.info("%s", " ".join(command))
    for attempt in range(LOCK_ATTEMPTS):
        result = subprocess.run(command, cwd=PROJECT_ROOT, capture_output=True, text=True)
        if result.returncode == 0 or LOCK_BUSY not in result.stdout + result.stderr:
            break
        # another job holds the repository's lock while it starts its temp experiment
        logger.warning("%s: DVC lock busy, retrying (%d)", experiment_name(overrides),
                       attempt + 1)
        time.sleep(LOCK_WAIT_S * (attempt + 1))
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed:\n{result.stdout[-2000:]}"
                           f"{result.stderr[-2000:]}")
    return experiment_name(overrides)


if __name__ == "__main__":
    job()
