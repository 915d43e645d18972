"""Training, validation-based model selection and inference.

Checkpoints are :mod:`kinodyn.learn.checkpoints`; the ConvLSTM's image sequences
:mod:`kinodyn.learn.sequences`.

The test set has no way in: :func:`train_classifier` sees training and validation tensors only,
and the kept epoch is chosen on validation macro-F1 (or is simply the last epoch). The released
code chose the epoch with the best *test* F1, which lets the test set pick the model.
"""

from __future__ import annotations

import contextlib
import logging
import math
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn
from torch.nn import functional

from kinodyn.learn.models import build_model, eval_mode
from kinodyn.numerics import bfloat16_warning
from kinodyn.pipeline.progress import Progress

logger = logging.getLogger(__name__)

SELECTIONS: tuple[str, ...] = ("validation", "last")
#: Arithmetic of the training steps: plain float32, or bfloat16 autocast (mixed precision).
PRECISIONS: tuple[str, ...] = ("float32", "bfloat16")
EpochRecord = dict[str, float | int | None]


def split_validation_trials(
    trials: Sequence[str], fraction: float, seed: int
) -> tuple[list[str], list[str]]:
    """Hold out whole trials for validation: ``(train_trials, validation_trials)``, each sorted.

    The distinct trial names are sorted, shuffled by ``seed`` and ``round(fraction * n)``
    of them (at least one, at most n - 1) become validation trials; the result depends only on
    the set of names, the fraction and the seed.
    """
    names = sorted(set(trials))
    if len(names) < 2:
        raise ValueError(f"need at least 2 distinct trials to hold one out, got {len(names)}")
    if not 0.0 < fraction < 1.0:
        raise ValueError(f"validation fraction must be in (0, 1), got {fraction}")
    n_validation = min(max(1, round(fraction * len(names))), len(names) - 1)
    order = np.random.default_rng(seed).permutation(len(names))
    validation = sorted(names[i] for i in order[:n_validation])
    train = sorted(names[i] for i in order[n_validation:])
    return train, validation


@dataclass(frozen=True)
class TrainConfig:
    """``selection``: ``"validation"`` keeps the epoch of best validation macro-F1 (the first
    one on ties), ``"last"`` keeps the last epoch. ``precision``: ``"bfloat16"`` runs each
    training step's forward pass under ``torch.autocast`` in bfloat16 (weights, gradients and
    Adam's state stay float32); validation, like all inference, is float32."""

    learning_rate: float
    epochs: int
    batch_size: int = 32
    seed: int = 0
    selection: str = "validation"
    precision: str = "float32"

    def __post_init__(self) -> None:
        if self.selection not in SELECTIONS:
            raise ValueError(
                f"selection must be one of {', '.join(SELECTIONS)}, got {self.selection!r}"
            )
        if self.precision not in PRECISIONS:
            raise ValueError(
                f"precision must be one of {', '.join(PRECISIONS)}, got {self.precision!r}"
            )
        if self.epochs < 1 or self.batch_size < 1 or not self.learning_rate > 0:
            raise ValueError(
                f"need epochs >= 1, batch_size >= 1 and learning_rate > 0, got epochs="
                f"{self.epochs}, batch_size={self.batch_size}, learning_rate={self.learning_rate}"
            )


@dataclass(frozen=True)
class TrainResult:
    """``state_dict`` of the selected epoch (detached copies); ``history`` one record per epoch
    (``epoch`` 1-based, ``train_loss``, ``val_loss``, ``val_f1_<class>``, ``val_macro_f1``,
    ``seconds``; without validation data ``val_loss`` and ``val_macro_f1`` are None and there
    is no ``val_f1_<class>``); ``selected_epoch`` 1-based."""

    state_dict: dict[str, torch.Tensor]
    history: list[EpochRecord]
    selected_epoch: int


@contextlib.contextmanager
def deterministic_algorithms() -> Iterator[None]:
    """Turn on ``torch.use_deterministic_algorithms(True)``; restore the previous setting."""
    was_enabled = torch.are_deterministic_algorithms_enabled()
    was_warn_only = torch.is_deterministic_algorithms_warn_only_enabled()
    torch.use_deterministic_algorithms(True)
    try:
        yield
    finally:
        torch.use_deterministic_algorithms(was_enabled, warn_only=was_warn_only)


def seeded_model(
    name: str, n_features: int, block_size: int, n_classes: int = 2, seed: int = 0
) -> nn.Module:
    """:func:`kinodyn.learn.models.build_model` with its initialisation drawn from ``seed``.

    The global torch RNG is left as it was.
    """
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        return build_model(name, n_features, block_size, n_classes)


def warn_if_precision_is_slow(precisions: Sequence[str]) -> str | None:
    """Log, in one warning line, why bfloat16 training is slow on this machine (no native
    bfloat16, or the numerics pinned to AVX2) when any of ``precisions`` is bfloat16; the
    run goes on (a bfloat16 run can still be audited here, only slowly). Returns the line."""
    if "bfloat16" not in precisions:
        return None
    warning = bfloat16_warning()
    if warning is not None:
        logger.warning("%s", warning)
    return warning


def training_autocast(precision: str, device: torch.device) -> contextlib.AbstractContextManager:
    """The autocast context of a training step: none for float32, bfloat16 autocast otherwise."""
    if precision == "float32":
        return contextlib.nullcontext()
    return torch.autocast(device.type, dtype=torch.bfloat16)


def predict_logits(model: nn.Module, x: torch.Tensor, batch_size: int = 256) -> torch.Tensor:
    """Logits ``(N, C)`` of inputs ``x`` ``(N, ...)``, in eval mode without gradients.

    Batches of 256 keep a batch's activations in cache: EventNetCLSTM's validation pass took
    1.8 s in batches of 4096 and 1.1 s in batches of 256 (1800 samples, one thread).

    The model's train/eval mode is restored afterwards.
    """
    with eval_mode(model), torch.no_grad():
        if len(x) == 0:
            raise ValueError("predict_logits needs at least one input")
        return torch.cat([model(x[start : start + batch_size]) for start in
                          range(0, len(x), batch_size)])


def per_class_f1(labels: np.ndarray, predicted: np.ndarray, n_classes: int) -> list[float]:
    """F1 of each class 0 .. n_classes - 1 (0.0 where a class is neither true nor predicted)."""
    scores = []
    for klass in range(n_classes):
        true_positive = int(np.sum((predicted == klass) & (labels == klass)))
        false_positive = int(np.sum((predicted == klass) & (labels != klass)))
        false_negative = int(np.sum((predicted != klass) & (labels == klass)))
        denominator = 2 * true_positive + false_positive + false_negative
        scores.append(2 * true_positive / denominator if denominator else 0.0)
    return scores


def _detached_copy(model: nn.Module) -> dict[str, torch.Tensor]:
    return {name: value.detach().clone() for name, value in model.state_dict().items()}


# One function, on purpose: the epoch loop, the validation pass and the checkpointing share the
# generator and the autocast context, and their order fixes every byte of the checkpoints.
def validation_record(logits: torch.Tensor, labels: torch.Tensor) -> EpochRecord:
    """An epoch's validation numbers from float32 ``logits`` ``(N, C)`` and ``labels``
    ``(N,)``: ``val_loss``, ``val_f1_<class>`` and ``val_macro_f1``."""
    logits, labels = logits.cpu(), labels.cpu()
    f1 = per_class_f1(labels.numpy(), logits.argmax(1).numpy(), logits.shape[1])
    record: EpochRecord = {"val_loss": functional.cross_entropy(logits, labels).item()}
    record.update({f"val_f1_{klass}": score for klass, score in enumerate(f1)})
    record["val_macro_f1"] = float(np.mean(f1))
    return record


def epoch_note(record: EpochRecord) -> str:
    """An epoch's progress note: its train loss and validation macro-F1 (where there is one)."""
    note = f"train_loss {record['train_loss']:.4f}"
    macro_f1 = record.get("val_macro_f1")
    return note + (f" val_macro_f1 {macro_f1:.4f}" if macro_f1 is not None else "")


def _fit_epoch(model: nn.Module, optimiser: torch.optim.Optimizer, train_x: torch.Tensor,
               train_y: torch.Tensor, order: torch.Tensor, config: TrainConfig) -> float:
    """One epoch of Adam steps over ``train_x[order]`` in batches of ``config.batch_size``
    (the model in train mode); returns the summed (not averaged) training loss."""
    model.train()
    loss_sum = torch.zeros((), dtype=torch.float64)
    for start in range(0, len(order), config.batch_size):
        batch = order[start : start + config.batch_size]
        optimiser.zero_grad(set_to_none=True)
        with training_autocast(config.precision, train_x.device):
            logits = model(train_x[batch])
        loss = functional.cross_entropy(logits.float(), train_y[batch])
        loss.backward()
        optimiser.step()
        loss_sum += loss.detach() * len(batch)
    return float(loss_sum.item())


def train_classifier(
    model: nn.Module,
    train_x: torch.Tensor,
    train_y: torch.Tensor,
    val_x: torch.Tensor | None,
    val_y: torch.Tensor | None,
    config: TrainConfig,
    *,
    name: str = "model",
) -> TrainResult:
    """Train ``model`` in place with Adam and cross-entropy; keep the selected epoch.

    ``train_x`` ``(N, ...)`` float32 and ``train_y`` ``(N,)`` int64 are preloaded tensors; each
    epoch visits them in a fresh permutation from a ``torch.Generator`` seeded with
    ``config.seed``, in batches of ``config.batch_size``. ``val_x``/``val_y`` are held-out
    *validation* data (never the test set), evaluated after each epoch; they are required for
    ``selection="validation"``. Deterministic algorithms are on during training, so the same
    initial weights and seed give byte-identical results. On return the model holds the selected
    epoch's weights and its train/eval mode is restored. Progress (one line per epoch outside
    a terminal) names the run ``name``.
    """
    if len(train_x) != len(train_y) or len(train_x) == 0:
        raise ValueError(
            f"train_x and train_y must be non-empty and equally long, got {len(train_x)} and "
            f"{len(train_y)}"
        )
    has_validation = val_x is not None and val_y is not None
    if (val_x is None) != (val_y is None):
        raise ValueError("give both val_x and val_y, or neither")
    if config.selection == "validation" and not has_validation:
        raise ValueError('selection="validation" needs validation data (val_x, val_y)')
    if has_validation:
        assert val_x is not None and val_y is not None
        if len(val_x) != len(val_y) or len(val_x) == 0:
            raise ValueError(
                f"val_x and val_y must be non-empty and equally long, got {len(val_x)} and "
                f"{len(val_y)}"
            )

    was_training = model.training
    generator = torch.Generator().manual_seed(config.seed)
    optimiser = torch.optim.Adam(model.parameters(), lr=config.learning_rate)
    n_samples = len(train_x)
    history: list[EpochRecord] = []
    best_state: dict[str, torch.Tensor] | None = None
    best_f1 = -math.inf
    selected_epoch = config.epochs
    try:
        with deterministic_algorithms(), Progress(f"train {name}: epoch", config.epochs,
                                                  logger) as progress:
            for epoch in range(1, config.epochs + 1):
                started = time.perf_counter()
                order = torch.randperm(n_samples, generator=generator)
                loss_sum = _fit_epoch(model, optimiser, train_x, train_y, order, config)
                record: EpochRecord = {"epoch": epoch, "train_loss": loss_sum / n_samples}
                if has_validation:
                    assert val_x is not None and val_y is not None
                    record.update(validation_record(predict_logits(model, val_x), val_y))
                else:
                    record.update(val_loss=None, val_macro_f1=None)
                record["seconds"] = time.perf_counter() - started
                history.append(record)
                progress.done(epoch_note(record))
                if config.selection == "validation":
                    macro_f1 = record["val_macro_f1"]
                    assert macro_f1 is not None
                    if macro_f1 > best_f1:
                        best_f1, selected_epoch = macro_f1, epoch
                        best_state = _detached_copy(model)
        if best_state is None:
            best_state = _detached_copy(model)
        else:
            model.load_state_dict(best_state)
    finally:
        model.train(was_training)
    logger.info("kept epoch %d (selection=%s)", selected_epoch, config.selection)
    return TrainResult(best_state, history, selected_epoch)
