"""The ground-truth benchmark of the explanation methods (stage explain_benchmark,
docs/pipeline.md item 18): two tasks built from simulated pushing trials whose cause is known,
a model trained on each, and every method scored against the truth
(:mod:`kinodyn.explain.groundtruth`).

*Planted cause*: the labels are drawn at random and written into one row and time window as a
zigzag ``(+a, -a, +a, ...)`` whose sign is the label (``a`` = ``amplitude`` x the row's standard
deviation over the training blocks); every other row is the simulated trial's, independent of
the label. *Shortcut*: the pushing labels of the trials (items 4-6) and one extra row, constant
``0.5 +- contrast``, equal to the label in ``agreement`` of the training samples and random at
test.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from kinodyn.data.blocks import relative_blocks
from kinodyn.data.encoding import color_table, encode_images
from kinodyn.data.labels import binary_labels, inhibited_blocks
from kinodyn.data.scaling import fit_minmax
from kinodyn.data.simulator import (
    ADDED_MASSES_G,
    BOX_MASS_KG,
    SURFACE_NAMES,
    draw_trial,
    simulate_specs,
)
from kinodyn.explain.attributions import neutral_image
from kinodyn.explain.groundtruth import (
    area_under_precision_recall,
    method_maps,
    top_row_precision,
)
from kinodyn.explain.quantus_metrics import (
    cell_noise,
    efficient_mprt,
    infidelity,
    max_sensitivity,
    random_logit,
    sparseness,
    uniform_noise,
)
from kinodyn.learn.training import TrainConfig, predict_logits, seeded_model, train_classifier
from kinodyn.names.features import PAPER_FEATURES
from kinodyn.pipeline.params import ExplainBenchmarkParams

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class Blocks:
    """Scaled relative blocks ``values`` ``(N, M, L)`` (min-max fitted on the training trials),
    the pushing labels ``(N,)`` and ``train`` ``(N,)`` bool (the block's trial trains)."""

    values: np.ndarray
    labels: np.ndarray
    train: np.ndarray


def simulated_blocks(settings: ExplainBenchmarkParams, block_size: int) -> Blocks:
    """Simulate ``n_trials`` pushing trials (trial i: combination i, seed ``[seed, i]``), cut
    them into relative blocks of ``block_size`` and label them with the pushing rule; the last
    ``test_trials`` trials test."""
    specs = [draw_trial(BOX_MASS_KG + ADDED_MASSES_G[i % 4] / 1000.0, SURFACE_NAMES[i % 5],
                        [settings.seed, i]) for i in range(settings.n_trials)]
    result = simulate_specs(specs)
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


def planted_task(blocks: Blocks, settings: ExplainBenchmarkParams,
                 rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Scaled values ``(N, M, L)`` with the zigzag planted, random labels ``(N,)`` and the true
    cells ``(L, M)`` bool."""
    row = PAPER_FEATURES.row(settings.planted_row)
    start, width = settings.planted_start, settings.planted_width
    labels = rng.integers(0, 2, len(blocks.labels))
    spread = float(blocks.values[blocks.train][:, :, row].std())
    zigzag = np.where(np.arange(width) % 2 == 0, 1.0, -1.0)
    values = blocks.values.copy()
    sign = (2 * labels - 1).astype(np.float64)
    values[:, start : start + width, row] += (settings.amplitude * spread * sign[:, None]
                                              * zigzag[None, :])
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


def _train(images: np.ndarray, labels: np.ndarray, settings: ExplainBenchmarkParams,
           block_size: int) -> torch.nn.Module:
    model = seeded_model("eventnet_c", images.shape[2], block_size, seed=settings.seed)
    train_classifier(model, torch.from_numpy(images), torch.from_numpy(labels.astype(np.int64)),
                     None, None, TrainConfig(learning_rate=settings.learning_rate,
                                             epochs=settings.epochs, batch_size=64,
                                             seed=settings.seed, selection="last"))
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


#: Samples (the first of those explained) whose max-sensitivity is measured: each costs
#: ``SENSITIVITY_PERTURBATIONS`` explanations more.
SENSITIVITY_SAMPLES = 64
SENSITIVITY_PERTURBATIONS = 4


def standard_metrics(model: torch.nn.Module, images: torch.Tensor, predicted: np.ndarray,
                     maps: np.ndarray, method: str, neutral: torch.Tensor,
                     settings: ExplainBenchmarkParams) -> dict[str, float]:
    """Quantus' sparseness of the maps ``(N, L, M)``, Random Logit (lower: the map depends on
    the class explained) and eMPRT (higher: the map depends on the learned weights), captum's
    infidelity of the predicted class's logit under Gaussian noise of 0.1 per cell (lower:
    more faithful) and captum's max-sensitivity under uniform noise of 0.02 per element
    (lower: steadier), on the first :data:`SENSITIVITY_SAMPLES` samples."""
    rng = np.random.default_rng(settings.seed)

    def explain(x: torch.Tensor) -> torch.Tensor:
        return torch.from_numpy(method_maps(model, x, [method], neutral, settings.ig_steps,
                                            rng)[method])

    def explain_class(candidate: torch.nn.Module, inputs: np.ndarray,
                      targets: np.ndarray) -> np.ndarray:
        return method_maps(candidate, torch.as_tensor(inputs), [method], neutral,
                           settings.ig_steps, rng, torch.as_tensor(targets))[method]

    few = images[:SENSITIVITY_SAMPLES]
    array = images.numpy()
    return {"sparseness": sparseness(maps),
            "random_logit": random_logit(model, explain_class, array, predicted, 2,
                                         settings.seed),
            "emprt": efficient_mprt(model, explain_class, array, predicted, settings.seed),
            "infidelity": infidelity(model, images, predicted, maps,
                                     cell_noise(0.1, settings.seed)),
            "max_sensitivity": max_sensitivity(explain, few, uniform_noise(0.02, settings.seed),
                                               SENSITIVITY_PERTURBATIONS)}


def run_benchmark(settings: ExplainBenchmarkParams, block_size: int,
                  colormap: str) -> dict[str, Any]:
    """Both tasks, their models and every method's scores (a JSON-ready mapping)."""
    started = time.perf_counter()
    torch.set_num_threads(1)
    rng = np.random.default_rng(settings.seed)
    table = color_table(colormap)
    blocks = simulated_blocks(settings, block_size)
    test_index = np.flatnonzero(~blocks.train)
    # planted cause
    values, labels, truth = planted_task(blocks, settings, rng)
    images = encode_images(values, table)
    model = _train(images[blocks.train], labels[blocks.train], settings, block_size)
    accuracy = _accuracy(model, images[test_index], labels[test_index])
    explained = _explained(test_index, settings, rng)
    neutral = neutral_image(torch.from_numpy(images[blocks.train]))
    maps = method_maps(model, torch.from_numpy(images[explained]), settings.methods, neutral,
                       settings.ig_steps, rng)
    explained_images = torch.from_numpy(images[explained])
    predicted = predict_logits(model, explained_images).argmax(1).numpy()
    planted = {m: {"top_row_precision": top_row_precision(v, truth.any(axis=1).argmax()),
                   **area_under_precision_recall(v, truth, rng),
                   **standard_metrics(model, explained_images, predicted, v, m, neutral,
                                       settings)}
               for m, v in maps.items()}
    # shortcut
    marker_row = len(PAPER_FEATURES)
    train_marker = _marker(blocks.labels, settings.agreement, rng)
    shortcut_images = encode_images(with_marker(blocks.values, train_marker, settings.contrast),
                                    table)
    shortcut_model = _train(shortcut_images[blocks.train], blocks.labels[blocks.train],
                            settings, block_size)
    test_labels = blocks.labels[test_index]
    as_train = _accuracy(shortcut_model, shortcut_images[test_index], test_labels)
    random_marker = rng.integers(0, 2, len(blocks.labels))
    random_images = encode_images(with_marker(blocks.values, random_marker, settings.contrast),
                                  table)
    at_random = _accuracy(shortcut_model, random_images[test_index], test_labels)
    shortcut_neutral = neutral_image(torch.from_numpy(shortcut_images[blocks.train]))
    shortcut_maps = method_maps(shortcut_model, torch.from_numpy(random_images[explained]),
                                settings.methods, shortcut_neutral, settings.ig_steps, rng)
    shortcut = {m: {"detection_rate": top_row_precision(v, marker_row)}
                for m, v in shortcut_maps.items()}
    result = {
        "planted": {"row": settings.planted_row,
                    "window": [settings.planted_start,
                               settings.planted_start + settings.planted_width],
                    "test_accuracy": accuracy, "n_test": int(len(test_index)),
                    "n_explained": int(len(explained)), "methods": planted},
        "shortcut": {"marker_row": marker_row, "agreement": settings.agreement,
                     "test_accuracy_marker_as_train": as_train,
                     "test_accuracy_marker_random": at_random,
                     "accuracy_drop": as_train - at_random,
                     "test_label_share_1": float(test_labels.mean()),
                     "methods": shortcut},
    }
    logger.info("explain benchmark: planted-cause test accuracy %.3f; shortcut accuracy %.3f "
                "with the marker as in training, %.3f with a random marker (drop %.3f); %.1f s",
                accuracy, as_train, at_random, as_train - at_random,
                time.perf_counter() - started)
    return result
