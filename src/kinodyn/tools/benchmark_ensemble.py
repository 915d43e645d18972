"""The benchmark's seed measurements: EventNetC epochs inside a vectorised ensemble, and the
three-seed pipelines (``kinodyn benchmark [--pipeline]``, :mod:`kinodyn.tools.benchmark`).
"""

from __future__ import annotations

import logging
import statistics
import time
from pathlib import Path
from typing import Any

import torch

from kinodyn.learn.ensemble import Member, train_ensemble
from kinodyn.learn.experiment import RunSpec
from kinodyn.learn.training import TrainConfig, seeded_model
from kinodyn.tools import measure

logger = logging.getLogger("kinodyn.benchmark")

#: The target of one member's EventNetC1 epoch inside a three-seed ensemble.
MEMBER_EPOCH_TARGET_S = 0.40
THREE_SEEDS_TARGET_S, FRESH_CLONE_TARGET_S = 240.0, 180.0


def _c_members(x: torch.Tensor, y: torch.Tensor, models: list[tuple[str, float]],
               seeds: list[int], block_size: int) -> list[Member]:
    """One EventNetC member per (model key, learning rate) and seed, with that run's initial
    weights and batch-order seed (:attr:`RunSpec.init_seed`), all on the same ``x``, ``y``."""
    members = []
    for key, learning_rate in models:
        for seed in seeds:
            init_seed = RunSpec(model=key, seed=seed, architecture="eventnet_c", split="random",
                                learning_rate=learning_rate, epochs=1, batch_size=32,
                                selection="last", validation_fraction=0.2).init_seed
            members.append(Member(
                seeded_model("eventnet_c", x.shape[2], block_size, seed=init_seed).to(x.device),
                x, y, None,
                None, TrainConfig(learning_rate=learning_rate, epochs=1, seed=init_seed,
                                  selection="last")))
    return members


def member_epoch_seconds(x: torch.Tensor, y: torch.Tensor, models: list[tuple[str, float]],
                         seeds: list[int], block_size: int, repeats: int) -> float:
    """Median wall seconds of one ensemble epoch divided by its number of members, after one
    warm-up epoch."""
    members = _c_members(x, y, models, seeds, block_size)
    times = []
    for repeat in range(repeats + 1):
        started = time.perf_counter()
        train_ensemble(members)
        if repeat:
            times.append((time.perf_counter() - started) / len(members))
    return statistics.median(times)


def ensemble_benchmarks(x: torch.Tensor, y: torch.Tensor, block_size: int,
                        repeats: int) -> list[dict[str, Any]]:
    """EventNetC1's epoch per member in a three-seed ensemble (the target), and per member in
    the cutting train stage's ensemble (C1, C2 and the three Gen models, 3 seeds each)."""
    three = member_epoch_seconds(x, y, [("c1", 1e-3)], [0, 1, 2], block_size, repeats)
    stage = member_epoch_seconds(x, y, [("c1", 1e-3), ("c2", 5e-4), ("gen_zucchini", 1e-3),
                                        ("gen_potato", 1e-3), ("gen_carrot", 1e-3)],
                                 [0, 1, 2], block_size, repeats)
    return [
        measure.target_row("EventNetC1 epoch per member, three seeds in one ensemble", three,
                           "s/epoch", MEMBER_EPOCH_TARGET_S, "at most",
                           f"{len(x)} samples, batch 32, 1 thread; ensemble epoch / 3; "
                           "median after a warm-up epoch"),
        measure.info_row("EventNetC epoch per member, 15-member ensemble (the cutting train "
                         "stage's)", stage, "s/epoch",
                         "C1, C2, Gen x 3, seeds 0-2; same samples for every member"),
    ]


def seed_pipelines(project: Path, data: Path, cutting: list[str],
                   default: list[str]) -> list[dict[str, Any]]:
    """``dvc repro`` from an empty cache in throwaway copies: the real-data pipeline with every
    stage (trust included) and params' 3 seeds (``cutting`` overrides), and the default dataset
    as a fresh clone runs it (``default`` overrides; ``[]`` for the real measurement)."""
    import tempfile

    rows = []
    with tempfile.TemporaryDirectory() as folder:
        copy = measure.benchmark_copy(project, data, cutting, Path(folder) / "three_seeds")
        seconds, _ = measure.run_measured(["dvc", "repro"], copy)
        rows.append(measure.target_row(
            "three seeds: real-data pipeline, every stage (trust included), empty cache",
            seconds, "s", THREE_SEEDS_TARGET_S, "at most",
            f"overrides {' '.join(cutting)}; train.seeds as params"))
        copy = measure.benchmark_copy(project, data, default, Path(folder) / "fresh_clone")
        seconds, _ = measure.run_measured(["dvc", "repro"], copy)
        rows.append(measure.target_row("fresh clone: dvc repro of the default dataset, empty cache",
                               seconds, "s", FRESH_CLONE_TARGET_S, "at most",
                         f"the tracked files copied, no dvc.lock, no cache; overrides "
                         f"{' '.join(default) or 'none'}"))
    return rows

