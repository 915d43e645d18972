"""The ground-truth benchmark of the explanation methods (stage explain_benchmark,
docs/pipeline.md item 18): four tasks built from simulated pushing trials whose cause is known,
a model trained on each at every seed, and every method scored against the truth
(:mod:`kinodyn.explain.groundtruth`); the verdict over the seeds is
:mod:`kinodyn.explain.groundtruth_verdict`'s.

*Planted causes* (:func:`planted_tasks`): the labels are drawn at random and written into one
row and time window, every other row the simulated trial's, independent of the label
(``a`` = ``amplitude`` x the row's standard deviation over the training blocks): ``zigzag``,
``(+a, -a, +a, ...)`` of sign the label in columns 3-6 (inside the receptive field of every
``conv3`` column, and relational: no cell alone tells the label); ``edge``, the same zigzag in
the block's last two columns, which only the last two of EventNetC's four ``conv3`` columns
see (column ``j`` sees input columns ``j .. j + 6``), so a class-activation map can localise
it in time; ``offset``, ``+a`` or ``-a`` (the label's sign) over columns 3-6, a cue each cell
carries alone. *Shortcut*: the pushing labels of the trials (items 4-6) and one extra row,
constant ``0.5 +- contrast``, equal to the label in ``agreement`` of the training samples and
random at test; the *reliance gate* marks a seed whose model loses less than
``min_accuracy_drop`` of test accuracy with a random marker (it does not rely on the marker,
so whether a map names it says nothing of the map).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import torch

from kinodyn.data.blocks import relative_blocks
from kinodyn.data.encoding import color_table, encode_images
from kinodyn.data.labels import binary_labels, inhibited_blocks
from kinodyn.data.scaling import fit_minmax
from kinodyn.data.simulator import (
    ADDED_MASSES_G,
    BOX_MASS_KG,
    SHORT_REST_ROBOT,
    SURFACE_NAMES,
    draw_trial,
    simulate_specs,
)
from kinodyn.explain.attributions import neutral_image
from kinodyn.explain.groundtruth import (
    area_under_precision_recall,
    method_maps,
    precision_recall_bounds,
    row_agreement,
    row_occlusion,
    top_row_precision,
)
from kinodyn.explain.groundtruth_standard import standard_metrics
from kinodyn.explain.groundtruth_verdict import verdict
from kinodyn.learn.training import TrainConfig, predict_logits, seeded_model, train_classifier
from kinodyn.names.features import PAPER_FEATURES
from kinodyn.pipeline.params import ExplainBenchmarkParams

logger = logging.getLogger(__name__)

Pattern = Literal["zigzag", "offset"]


@dataclass(frozen=True)
class Blocks:
    """Scaled relative blocks ``values`` ``(N, M, L)`` (min-max fitted on the training trials),
    the pushing labels ``(N,)`` and ``train`` ``(N,)`` bool (the block's trial trains)."""

    values: np.ndarray
    labels: np.ndarray
    train: np.ndarray


@dataclass(frozen=True)
class PlantedTask:
    """One planted cause: ``pattern`` in ``row``'s columns ``start .. start + width - 1``,
    of amplitude ``amplitude`` x the row's training spread."""

    name: str
    pattern: Pattern
    row: str
    start: int
    width: int
    amplitude: float


def planted_tasks(settings: ExplainBenchmarkParams) -> tuple[PlantedTask, ...]:
    """The three planted causes (``zigzag``, ``edge``, ``offset``; see the module)."""
    row, amplitude = settings.planted_row, settings.amplitude
    return (PlantedTask("zigzag", "zigzag", row, settings.planted_start,
                        settings.planted_width, amplitude),
            PlantedTask("edge", "zigzag", row, settings.edge_start, settings.edge_width,
                        amplitude),
            PlantedTask("offset", "offset", row, settings.planted_start,
                        settings.planted_width, amplitude))


def simulated_blocks(settings: ExplainBenchmarkParams, block_size: int, seed: int) -> Blocks:
    """Simulate ``n_trials`` pushing trials (trial i: combination i, seed ``[seed, i]``), cut
    them into relative blocks of ``block_size`` and label them with the pushing rule; the last
    ``test_trials`` trials test. The robot is :data:`kinodyn.data.simulator.SHORT_REST_ROBOT`,
    whatever the pushing dataset's: the benchmark's tasks, and so its numbers, stay put when
    the dataset is recalibrated."""
    specs = [draw_trial(BOX_MASS_KG + ADDED_MASSES_G[i % 4] / 1000.0, SURFACE_NAMES[i % 5],
                        [seed, i], SHORT_REST_ROBOT) for i in range(settings.n_trials)]
    result = simulate_specs(specs, params=SHORT_REST_ROBOT)
    layout = PAPER_FEATURES
    label_row = layout.row(settings.label_feature)
    values, labels, train = [], [], []
    for i in range(settings.n_trials):
        features = np.concatenate([result["p"][i], result["f_s"][i], result["f_r"][i]], axis=1)
        relative = relative_blocks(features, block_size, layout.relative_rows)
        label = binary_labels(inhibited_blocks(relative, label_row, settings.label_threshold),
                              settings.label_horizon)
        values.append(relative[: len(label)])
        labels.append(label)
        train.append(np.full(len(label), i < settings.n_trials - settings.test_trials))
    blocks, is_train = np.concatenate(values), np.concatenate(train)
    scaler = fit_minmax(blocks[is_train].reshape(-1, len(layout)), layout.block_names)
    return Blocks(scaler.transform(blocks), np.concatenate(labels), is_train)


def planted_task(blocks: Blocks, task: PlantedTask,
                 rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Scaled values ``(N, M, L)`` with ``task``'s pattern planted, random labels ``(N,)`` and
    the true cells ``(L, M)`` bool."""
    row = PAPER_FEATURES.row(task.row)
    start, width = task.start, task.width
    labels = rng.integers(0, 2, len(blocks.labels))
    spread = float(blocks.values[blocks.train][:, :, row].std())
    pattern = (np.where(np.arange(width) % 2 == 0, 1.0, -1.0) if task.pattern == "zigzag"
               else np.ones(width))
    values = blocks.values.copy()
    sign = (2 * labels - 1).astype(np.float64)
    values[:, start : start + width, row] += (task.amplitude * spread * sign[:, None]
                                              * pattern[None, :])
    truth = np.zeros((values.shape[2], values.shape[1]), dtype=bool)
    truth[row, start : start + width] = True
    return values, labels, truth


def with_marker(values: np.ndarray, marker: np.ndarray, contrast: float) -> np.ndarray:
    """``values`` ``(N, M, L)`` with one more feature, last: ``0.5 + contrast`` where
    ``marker`` is 1, ``0.5 - contrast`` where 0, over the whole block: ``(N, M, L + 1)``."""
    level = 0.5 + contrast * (2 * marker.astype(np.float64) - 1)
    column = np.broadcast_to(level[:, None, None], (len(values), values.shape[1], 1))
    return np.concatenate([values, column], axis=2)


def _marker(labels: np.ndarray, agreement: float, rng: np.random.Generator) -> np.ndarray:
    """The label where a uniform draw falls below ``agreement``, its opposite elsewhere."""
    return np.where(rng.random(len(labels)) < agreement, labels, 1 - labels)


def relies_on_marker(accuracy_drop: float, settings: ExplainBenchmarkParams) -> bool:
    """The reliance gate: the shortcut model relies on the marker when its test accuracy drops
    by at least ``min_accuracy_drop`` with a random marker."""
    return accuracy_drop >= settings.min_accuracy_drop


def _train(images: np.ndarray, labels: np.ndarray, settings: ExplainBenchmarkParams,
           block_size: int, seed: int) -> torch.nn.Module:
    model = seeded_model("eventnet_c", images.shape[2], block_size, seed=seed)
    train_classifier(model, torch.from_numpy(images), torch.from_numpy(labels.astype(np.int64)),
                     None, None, TrainConfig(learning_rate=settings.learning_rate,
                                             epochs=settings.epochs, batch_size=64,
                                             seed=seed, selection="last"))
    return model


def _accuracy(model: torch.nn.Module, images: np.ndarray, labels: np.ndarray) -> float:
    predicted = predict_logits(model, torch.from_numpy(images)).argmax(1).numpy()
    return float((predicted == labels).mean())


def _explained(test: np.ndarray, settings: ExplainBenchmarkParams,
               rng: np.random.Generator) -> np.ndarray:
    """Indices of the test samples explained: at most ``max_samples``, a seeded choice."""
    if len(test) <= settings.max_samples:
        return test
    return np.sort(rng.choice(test, settings.max_samples, replace=False))


@dataclass(frozen=True)
class Explained:
    """A task's model, its explained images ``(n, 3, L, M)``, the neutral image ``(3, L, M)``,
    every method's map ``(n, L, M)`` and row occlusion's drops ``(n, L)``."""

    model: torch.nn.Module
    images: torch.Tensor
    neutral: torch.Tensor
    maps: dict[str, np.ndarray]
    reference: np.ndarray


def _explain(model: torch.nn.Module, images: np.ndarray, train: np.ndarray,
             explained: np.ndarray, settings: ExplainBenchmarkParams,
             rng: np.random.Generator) -> Explained:
    neutral = neutral_image(torch.from_numpy(images[train]))
    chosen = torch.from_numpy(images[explained])
    maps = method_maps(model, chosen, settings.methods, neutral, settings.ig_steps, rng)
    return Explained(model, chosen, neutral, maps, row_occlusion(model, chosen, neutral))


def _planted_seed(blocks: Blocks, task: PlantedTask, settings: ExplainBenchmarkParams,
                  table: np.ndarray, block_size: int, seed: int,
                  rng: np.random.Generator) -> tuple[dict[str, Any], Explained]:
    """One planted task at one seed: its model's accuracy and every method's scores."""
    test_index = np.flatnonzero(~blocks.train)
    values, labels, truth = planted_task(blocks, task, rng)
    images = encode_images(values, table)
    model = _train(images[blocks.train], labels[blocks.train], settings, block_size, seed)
    accuracy = _accuracy(model, images[test_index], labels[test_index])
    explained = _explained(test_index, settings, rng)
    result = _explain(model, images, blocks.train, explained, settings, rng)
    row = PAPER_FEATURES.row(task.row)
    methods = {m: {"top_row_precision": top_row_precision(v, row),
                   **area_under_precision_recall(v, truth, rng),
                   "row_agreement": row_agreement(v, result.reference)}
               for m, v in result.maps.items()}
    return {"seed": seed, "test_accuracy": accuracy, "n_test": int(len(test_index)),
            "n_explained": int(len(explained)),
            "reference_top_row_precision": float((result.reference.argmax(1) == row).mean()),
            "methods": methods}, result


def _shortcut_seed(blocks: Blocks, settings: ExplainBenchmarkParams, table: np.ndarray,
                   block_size: int, seed: int, rng: np.random.Generator) -> dict[str, Any]:
    """The shortcut task at one seed: accuracies, the gate and the detection rates (maps of
    the test samples with a random marker)."""
    test_index = np.flatnonzero(~blocks.train)
    marker_row = len(PAPER_FEATURES)
    train_marker = _marker(blocks.labels, settings.agreement, rng)
    images = encode_images(with_marker(blocks.values, train_marker, settings.contrast), table)
    model = _train(images[blocks.train], blocks.labels[blocks.train], settings, block_size,
                   seed)
    test_labels = blocks.labels[test_index]
    as_train = _accuracy(model, images[test_index], test_labels)
    random_marker = rng.integers(0, 2, len(blocks.labels))
    random_images = encode_images(with_marker(blocks.values, random_marker, settings.contrast),
                                  table)
    at_random = _accuracy(model, random_images[test_index], test_labels)
    random_images[blocks.train] = images[blocks.train]  # the neutral image: training's
    explained = _explained(test_index, settings, rng)
    result = _explain(model, random_images, blocks.train, explained, settings, rng)
    methods = {m: {"detection_rate": top_row_precision(v, marker_row),
                   "row_agreement": row_agreement(v, result.reference)}
               for m, v in result.maps.items()}
    drop = as_train - at_random
    return {"seed": seed, "test_accuracy_marker_as_train": as_train,
            "test_accuracy_marker_random": at_random, "accuracy_drop": drop,
            "relies": relies_on_marker(drop, settings),
            "test_label_share_1": float(test_labels.mean()), "n_explained": int(len(explained)),
            "reference_detection_rate": float((result.reference.argmax(1) == marker_row).mean()),
            "methods": methods}


def _task_bounds(truth: np.ndarray) -> dict[str, dict[str, float]]:
    """Chance and ceiling of every planted-task metric (``truth`` ``(L, M)``, one true row)."""
    bounds = precision_recall_bounds(truth)
    n_rows = truth.shape[0]
    return {"chance": {"top_row_precision": 1 / n_rows, **bounds["chance"],
                       "row_agreement": 1 / n_rows},
            "ceiling": {"top_row_precision": 1.0, **bounds["ceiling"], "row_agreement": 1.0}}


def run_benchmark(settings: ExplainBenchmarkParams, block_size: int,
                  colormap: str) -> dict[str, Any]:
    """Every task at every seed, the models and every method's scores, the chance levels and
    ceilings, the standard metrics (zigzag task, the first ``standard_samples`` explained):
    a JSON-ready mapping; the verdict (:func:`~kinodyn.explain.groundtruth_verdict.verdict`)
    is the report's, only logged here."""
    started = time.perf_counter()
    torch.set_num_threads(1)
    table = color_table(colormap)
    n_rows = len(PAPER_FEATURES)
    tasks: dict[str, Any] = {}
    for task in planted_tasks(settings):
        truth = np.zeros((n_rows, block_size), dtype=bool)
        truth[PAPER_FEATURES.row(task.row), task.start : task.start + task.width] = True
        tasks[task.name] = {"pattern": task.pattern, "row": task.row,
                            "window": [task.start, task.start + task.width],
                            **_task_bounds(truth), "seeds": []}
    tasks["shortcut"] = {"marker_row": n_rows, "agreement": settings.agreement,
                         "min_accuracy_drop": settings.min_accuracy_drop,
                         "chance": {"detection_rate": 1 / (n_rows + 1),
                                    "row_agreement": 1 / (n_rows + 1)},
                         "ceiling": {"detection_rate": 1.0, "row_agreement": 1.0}, "seeds": []}
    standard = []
    for seed in settings.seeds:
        rng = np.random.default_rng(seed)
        blocks = simulated_blocks(settings, block_size, seed)
        for task in planted_tasks(settings):
            record, result = _planted_seed(blocks, task, settings, table, block_size, seed, rng)
            tasks[task.name]["seeds"].append(record)
            if task.name == "zigzag":
                standard.append({"seed": seed, "methods": standard_metrics(
                    result.model, result.images[: settings.standard_samples], result.maps,
                    result.neutral, settings, seed)})
        tasks["shortcut"]["seeds"].append(
            _shortcut_seed(blocks, settings, table, block_size, seed, rng))
        logger.info("explain benchmark, seed %d: planted accuracies %s; shortcut drop %.3f; "
                    "%.1f s so far", seed, ", ".join(
                        f"{n} {tasks[n]['seeds'][-1]['test_accuracy']:.3f}"
                        for n in ("zigzag", "edge", "offset")),
                    tasks["shortcut"]["seeds"][-1]["accuracy_drop"],
                    time.perf_counter() - started)
    result = {"seeds": list(settings.seeds), "n_rows": n_rows, "tasks": tasks,
              "standard": {"task": "zigzag", "n_samples": settings.standard_samples,
                           "seeds": standard}}
    logger.info("explain benchmark: %s (%.1f s)", verdict(result)["sentence"],
                time.perf_counter() - started)
    return result
