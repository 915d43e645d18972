"""What the benchmark tools share: a measurement's row (with or without a target), a
throwaway copy of the project, a command timed with its peak memory, and the ConvLSTM's
multiply-accumulate count (:mod:`kinodyn.tools.benchmark` and
:mod:`kinodyn.tools.benchmark_ensemble`)."""

from __future__ import annotations

import logging
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from kinodyn.learn.models import EventNetCLSTM

logger = logging.getLogger("kinodyn.benchmark")


def convlstm_forward_macs(model: EventNetCLSTM, length: int) -> int:
    """Multiply-accumulates of one EventNetCLSTM forward pass of one sequence of ``length``.

    Gate convolutions only (the rest is < 1 %): a step from a state computes 4 gates from
    input and hidden channels, the first step (zero state, :meth:`ConvLSTMCell.first_step`)
    3 gates from the input channels alone.
    """
    positions = model.n_features * model.block_size
    total = 0
    for cell in model.cells:
        kernel = math.prod(cell.gates.kernel_size)
        hidden = cell.hidden_channels
        total += cell.in_channels * 3 * hidden * kernel * positions
        total += (length - 1) * (cell.in_channels + hidden) * 4 * hidden * kernel * positions
    return total

def info_row(name: str, value: float, unit: str, note: str) -> dict[str, Any]:
    """A measurement without a target (context for the ones that have one)."""
    return {"measurement": name, "value": value, "unit": unit, "reference": None,
            "reference_kind": "", "ratio": None, "met": None, "note": note}

def benchmark_copy(project: Path, data: Path, overrides: list[str], copy: Path) -> Path:
    """A throwaway git copy of ``project``'s tracked files at ``copy``, the authors' data linked
    in, no dvc.lock (nothing is cached: DVC's cache and run-cache are the copy's own, empty),
    params composed with ``overrides``."""
    listed = subprocess.run(["git", "ls-files", "-z"], cwd=project, check=True,
                            capture_output=True).stdout.decode().split("\0")
    for name in filter(None, listed):
        target = copy / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(project / name, target)
    (copy / "data" / "raw").mkdir(parents=True, exist_ok=True)
    for name in ("cutting_datasets", "dataset_descriptions.csv"):
        (copy / "data" / "raw" / name).unlink(missing_ok=True)
        (copy / "data" / "raw" / name).symlink_to(data / name)
    (copy / "dvc.lock").unlink(missing_ok=True)
    subprocess.run([sys.executable, "-m", "kinodyn.config", *overrides], cwd=copy, check=True,
                   capture_output=True)
    for command in (["git", "init", "-q"], ["git", "add", "-A"],
                    ["git", "-c", "user.name=b", "-c", "user.email=b@b", "commit", "-qm",
                     "benchmark copy"]):
        subprocess.run(command, cwd=copy, check=True, capture_output=True)
    return copy

def run_measured(command: list[str], cwd: Path) -> tuple[float, float]:
    """Run ``command``; ``(wall seconds, peak RSS in MB)`` of it and every process it waited for.

    The peak is ``wait4``'s ``ru_maxrss``: the largest resident set of the child or of any of
    its descendants that were waited for (the stage processes under ``dvc``).
    """
    started = time.perf_counter()
    process = subprocess.Popen(command, cwd=cwd, stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE)
    assert process.stderr is not None
    errors = process.stderr.read()
    _, status, usage = os.wait4(process.pid, 0)
    seconds = time.perf_counter() - started
    process.returncode = os.waitstatus_to_exitcode(status)
    if process.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed in {cwd}:\n{errors.decode()[-3000:]}")
    return seconds, usage.ru_maxrss / 1024

def target_row(name: str, value: float, unit: str, reference: float, kind: str,
         note: str) -> dict[str, Any]:
    ratio = value / reference
    met = ratio <= 1 if kind == "at most" else ratio >= 1
    logger.info("%s: %.3g %s (%s %.3g; ratio %.2f)", name, value, unit, kind, reference, ratio)
    return {"measurement": name, "value": value, "unit": unit, "reference": reference,
            "reference_kind": kind, "ratio": ratio, "met": met, "note": note}
