"""Can the Grad-CAM explanations be trusted? Sanity checks, second opinions and faithfulness.

Images are ``(N, 3, L, M)`` float32 (``L`` feature rows, ``M`` timesteps); a *feature row* is
image row ``i`` across all 3 colour channels and all ``M`` columns. Sequence models
(:class:`kinodyn.models.EventNetCLSTM`) take ``(N, T, 3, L, M)``; every function here accepts
those too, a feature row then spanning all ``T`` frames as well.

* Row-level helpers: :func:`row_scores` (``(N, L, M)`` maps -> ``(N, L)``),
  :func:`rank_correlation` (per-sample Spearman), :func:`top_feature_agreement`.
* Sanity checks (Adebayo et al., 2018): :func:`cascading_randomisation` (re-initialise the
  layers from the top down, cumulatively) and :func:`label_randomisation_check` (retrain on
  permuted labels). A trustworthy explanation must *move* when the model is destroyed.
* Second opinions through captum: :func:`integrated_gradients_rows`, :func:`occlusion_rows`,
  compared with Grad-CAM by :func:`compare_methods`.
* Faithfulness: :func:`deletion_test` (replace the top-ranked row by a neutral row and
  measure the drop of the predicted class's probability, against a random row).

An *explainer* is any ``(model, inputs (N, ...), target (N,) or None) -> (N, L, M)`` callable
returning non-negative display maps; the default, :func:`gradcam_maps`, is the paper's chain
``normalise_per_sample(upsample_width(relu(signed), (L, M)))`` (mean over frames for sequence
models). Passing another explainer (e.g. a stub that ignores the weights) is how the checks are
themselves checked.

All functions are pure: the caller's model is never modified (randomisation works on a deep
copy; training starts from fresh models), its train/eval mode is restored, no hook outlives a
call and results are deterministic given the seed.
"""

from __future__ import annotations

import copy
import dataclasses
import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pandas as pd
import torch
from captum.attr import FeatureAblation, IntegratedGradients
from scipy.stats import rankdata
from torch import nn

from kinodyn.explain.gradcam import (
    grad_cam,
    grad_cam_sequence,
    normalise_per_sample,
    relu,
    upsample_width,
)
from kinodyn.learn.models import eval_mode
from kinodyn.learn.training import TrainConfig, predict_logits, seeded_model, train_classifier
from kinodyn.report.evaluation import NO_FEATURE, main_feature

logger = logging.getLogger(__name__)

#: ``(model, inputs (N, ...), target (N,) int64 or None) -> display maps (N, L, M)``.
Explainer = Callable[[nn.Module, torch.Tensor, torch.Tensor | None], np.ndarray]
Aggregate = Literal["positive", "abs", "signed"]
AGGREGATES: tuple[str, ...] = ("positive", "abs", "signed")
Target = int | torch.Tensor | None

#: Layers of EventNetC from the top (output) down, for :func:`cascading_randomisation`.
EVENTNET_C_LAYERS_TOP_DOWN: tuple[str, ...] = ("classifier", "conv3", "conv2", "conv1")
#: Layers of the 3-layer EventNetCLSTM from the top down.
EVENTNET_CLSTM_LAYERS_TOP_DOWN: tuple[str, ...] = ("classifier", "cells.2", "cells.1", "cells.0")


# --------------------------------------------------------------------------- row-level helpers


def row_scores(maps: np.ndarray) -> np.ndarray:
    """Score of each feature row: the maximum of the map over the row's ``M`` columns.

    ``maps`` ``(N, L, M)`` (display maps, non-negative). Returns ``(N, L)`` float64. The maximum
    (not the sum) is used so that the top-scoring row is exactly
    :func:`kinodyn.evaluation.main_feature`, the paper's "main feature" (the row holding the
    map's maximum; ties to the lowest row in both).
    """
    array = np.asarray(maps, dtype=np.float64)
    if array.ndim != 3 or array.shape[2] == 0:
        raise ValueError(f"maps must be (N, L, M) with M >= 1, got shape {array.shape}")
    if array.size and not np.isfinite(array).all():
        raise ValueError("maps contain NaN or infinite values")
    return array.max(axis=2)


def _check_rows(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    first = np.asarray(a, dtype=np.float64)
    second = np.asarray(b, dtype=np.float64)
    if first.ndim != 2 or first.shape != second.shape:
        raise ValueError(
            f"row scores must be two (N, L) arrays of equal shape, got {first.shape} and "
            f"{second.shape}"
        )
    if first.size and not (np.isfinite(first).all() and np.isfinite(second).all()):
        raise ValueError("row scores contain NaN or infinite values")
    return first, second


def rank_correlation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Spearman rank correlation of each sample's row scores.

    ``a``, ``b`` ``(N, L)``. Ranks are taken per sample (ties get their average rank, as
    :func:`scipy.stats.spearmanr`), then the Pearson correlation of the ranks. Returns ``(N,)``
    float64 in [-1, 1]; NaN where either sample's scores are constant (no ranking to compare).
    Summarise with :func:`nan_mean`.
    """
    first, second = _check_rows(a, b)
    if first.shape[0] == 0:
        return np.empty(0, dtype=np.float64)
    ranks_a = rankdata(first, axis=1)
    ranks_b = rankdata(second, axis=1)
    ranks_a -= ranks_a.mean(axis=1, keepdims=True)
    ranks_b -= ranks_b.mean(axis=1, keepdims=True)
    covariance = (ranks_a * ranks_b).sum(axis=1)
    spread = np.sqrt((ranks_a**2).sum(axis=1) * (ranks_b**2).sum(axis=1))
    result = np.full(first.shape[0], np.nan)
    defined = spread > 0
    result[defined] = np.clip(covariance[defined] / spread[defined], -1.0, 1.0)
    return result


def nan_mean(values: np.ndarray) -> tuple[float, int]:
    """``(mean of the finite values, number of NaN values)`` of a 1-D array; the mean is NaN
    when no value is finite."""
    array = np.asarray(values, dtype=np.float64)
    finite = np.isfinite(array)
    mean = float(array[finite].mean()) if finite.any() else float("nan")
    return mean, int(np.count_nonzero(~finite))


def top_feature_agreement(a: np.ndarray, b: np.ndarray) -> float:
    """Fraction of samples whose top-scoring row (argmax, ties to the lowest row) agrees.

    ``a``, ``b`` ``(N, L)`` row scores, N >= 1.
    """
    first, second = _check_rows(a, b)
    if first.shape[0] == 0:
        raise ValueError("no samples to compare")
    return float(np.mean(first.argmax(axis=1) == second.argmax(axis=1)))


def top_feature_shares(top: np.ndarray, n_features: int) -> np.ndarray:
    """Share of samples whose top row is each feature: ``(L,)`` float64.

    ``top`` ``(N,)`` row indices (e.g. :func:`kinodyn.evaluation.main_feature` of the maps);
    :data:`kinodyn.evaluation.NO_FEATURE` (an empty map) counts in N but for no row, so the
    shares sum to 1 less the share of empty maps.
    """
    rows = np.asarray(top, dtype=np.int64)
    if rows.ndim != 1 or rows.size == 0:
        raise ValueError(f"top must be a non-empty (N,) array, got shape {rows.shape}")
    if rows.min() < NO_FEATURE or rows.max() >= n_features:
        raise ValueError(f"top rows must lie in 0 .. {n_features - 1} (or be NO_FEATURE)")
    return np.bincount(rows[rows != NO_FEATURE], minlength=n_features) / rows.size


def compare_methods(gradcam_rows: np.ndarray, other_rows: np.ndarray) -> dict[str, float]:
    """Agreement of two attribution methods on the same samples.

    ``gradcam_rows``, ``other_rows`` ``(N, L)`` row scores (e.g. :func:`row_scores` of Grad-CAM
    maps and :func:`integrated_gradients_rows`). Returns ``top_feature_agreement`` (fraction),
    ``mean_spearman`` (nan-mean of :func:`rank_correlation`) and ``n_undefined`` (samples whose
    correlation is NaN, as a float).
    """
    mean, undefined = nan_mean(rank_correlation(gradcam_rows, other_rows))
    return {
        "top_feature_agreement": top_feature_agreement(gradcam_rows, other_rows),
        "mean_spearman": mean,
        "n_undefined": float(undefined),
    }


# --------------------------------------------------------------------------- explainers


def gradcam_maps(
    model: nn.Module, inputs: torch.Tensor, target: Target = None, batch_size: int = 2048
) -> np.ndarray:
    """The paper's Grad-CAM display maps: ``(N, L, M)`` float32 in [0, 1].

    ``inputs`` ``(N, 3, L, M)``: Grad-CAM of ``model.target_layer`` from the logit, then
    ``normalise_per_sample(upsample_width(relu(signed), (L, M)))``. ``inputs``
    ``(N, T, 3, L, M)``: :func:`kinodyn.gradcam.grad_cam_sequence`, ReLU, mean over the ``T``
    frames, normalisation. ``target`` None explains each sample's predicted class.
    """
    size = (int(inputs.shape[-2]), int(inputs.shape[-1]))
    if inputs.dim() == 5:
        signed = grad_cam_sequence(model, inputs, target=target, batch_size=batch_size).signed
        maps = upsample_width(relu(signed), size).mean(dim=1)
    elif inputs.dim() == 4:
        layer = getattr(model, "target_layer", None)
        if not isinstance(layer, nn.Module):
            raise TypeError(f"{type(model).__name__} has no target_layer module for Grad-CAM")
        signed = grad_cam(model, inputs, layer, target=target, batch_size=batch_size).signed
        maps = upsample_width(relu(signed), size)
    else:
        raise ValueError(
            f"inputs must be (N, 3, L, M) or (N, T, 3, L, M), got {tuple(inputs.shape)}"
        )
    return normalise_per_sample(maps).numpy().astype(np.float32)


def gradcam_rows(model: nn.Module, inputs: torch.Tensor, target: Target = None) -> np.ndarray:
    """:func:`row_scores` of :func:`gradcam_maps`: ``(N, L)`` float64."""
    return row_scores(gradcam_maps(model, inputs, target))


def _predicted(model: nn.Module, inputs: torch.Tensor) -> torch.Tensor:
    return predict_logits(model, inputs).argmax(dim=1)


def _targets(model: nn.Module, inputs: torch.Tensor, target: Target) -> torch.Tensor:
    """``(N,)`` int64 classes: ``target`` broadcast, or the model's predictions for None."""
    if target is None:
        return _predicted(model, inputs)
    chosen = torch.as_tensor(target, dtype=torch.long)
    if chosen.dim() == 0:
        return chosen.expand(len(inputs)).clone()
    if chosen.shape != (len(inputs),):
        raise ValueError(f"target must be an int or a ({len(inputs)},) tensor, got {chosen.shape}")
    return chosen


def _check_inputs(inputs: torch.Tensor) -> None:
    if inputs.dim() not in (4, 5) or inputs.shape[-3] != 3 or len(inputs) == 0:
        raise ValueError(
            f"inputs must be non-empty (N, 3, L, M) or (N, T, 3, L, M), got "
            f"{tuple(inputs.shape)}"
        )


def _check_neutral(neutral: torch.Tensor, inputs: torch.Tensor) -> torch.Tensor:
    value = torch.as_tensor(neutral, dtype=inputs.dtype)
    if tuple(value.shape) != tuple(inputs.shape[-3:]):
        raise ValueError(
            f"neutral must be a (3, L, M) = {tuple(inputs.shape[-3:])} image, got "
            f"{tuple(value.shape)}"
        )
    return value


def neutral_image(images: torch.Tensor) -> torch.Tensor:
    """Default neutral image: per row and channel, the mean over samples and columns.

    ``images`` ``(N, 3, L, M)`` (or ``(N, T, 3, L, M)``, frames pooled). Returns ``(3, L, M)``
    float32, constant along each row's columns. Pass the training images to get "the average
    value of each feature"; an explicit image (e.g. the colour that encodes a scaled zero) can
    be given to every function instead.
    """
    _check_inputs(images)
    flat = images.reshape(-1, *images.shape[-3:]).to(torch.float64)
    mean = flat.mean(dim=(0, 3), keepdim=True)[0]
    return mean.expand(*images.shape[-3:]).to(torch.float32).clone()


def _row_sum(attributions: torch.Tensor, aggregate: str) -> np.ndarray:
    """``(N, ..., L, M)`` attributions -> ``(N, L)`` per-row sums under ``aggregate``."""
    if aggregate == "positive":
        values = attributions.clamp_min(0)
    elif aggregate == "abs":
        values = attributions.abs()
    else:
        values = attributions
    return values.transpose(-2, 1).flatten(2).sum(dim=2).detach().to(torch.float64).numpy()


def integrated_gradients_rows(
    model: nn.Module,
    images: torch.Tensor,
    target: Target = None,
    baseline: Literal["zeros"] | torch.Tensor = "zeros",
    n_steps: int = 32,
    aggregate: Aggregate = "positive",
    batch_size: int = 256,
) -> np.ndarray:
    """Integrated Gradients (captum) of the target logit, summed per feature row: ``(N, L)``.

    ``images`` ``(N, 3, L, M)`` (or ``(N, T, 3, L, M)``); ``target`` None explains each
    sample's predicted class; ``baseline`` ``"zeros"`` or a ``(3, L, M)`` neutral image;
    Gauss-Legendre quadrature with ``n_steps`` points. ``aggregate`` ``"positive"`` (default)
    sums only the attributions that push the target logit up over the row's channels, columns
    (and frames), the counterpart of Grad-CAM's ReLU; ``"abs"`` sums their magnitudes;
    ``"signed"`` sums them as they are (by completeness the rows then add up to
    ``logit(x) - logit(baseline)``).
    """
    _check_inputs(images)
    if aggregate not in AGGREGATES:
        raise ValueError(f"aggregate must be one of {', '.join(AGGREGATES)}, got {aggregate!r}")
    if isinstance(baseline, str):
        if baseline != "zeros":
            raise ValueError(f'baseline must be "zeros" or a (3, L, M) image, got {baseline!r}')
        reference = torch.zeros(images.shape[-3:], dtype=images.dtype)
    else:
        reference = _check_neutral(baseline, images)
    targets = _targets(model, images, target)
    method = IntegratedGradients(model)
    parts = []
    with eval_mode(model):
        for start in range(0, len(images), batch_size):
            batch = images[start : start + batch_size]
            attributions = method.attribute(
                batch,
                baselines=reference.expand_as(batch).contiguous(),
                target=targets[start : start + batch_size],
                n_steps=n_steps,
            )
            parts.append(_row_sum(attributions, aggregate))
    return np.concatenate(parts)


def _row_mask(images: torch.Tensor) -> torch.Tensor:
    """Feature mask ``(1, ..., L, M)`` int64: every cell of row i (all channels, frames) = i."""
    n_rows, n_columns = images.shape[-2:]
    rows = torch.arange(n_rows, dtype=torch.long)[:, None].expand(n_rows, n_columns)
    return rows.reshape(*([1] * (images.dim() - 2)), n_rows, n_columns).contiguous()


def occlusion_rows(
    model: nn.Module,
    images: torch.Tensor,
    target: Target,
    neutral: torch.Tensor,
    batch_size: int = 256,
) -> np.ndarray:
    """Drop of the target logit when each feature row is replaced by the neutral row: ``(N, L)``.

    captum :class:`~captum.attr.FeatureAblation` with a feature mask grouping each image row
    (all 3 channels, all ``M`` columns, all frames of a sequence). ``images`` ``(N, 3, L, M)``
    or ``(N, T, 3, L, M)``; ``target`` None explains each sample's predicted class; ``neutral``
    ``(3, L, M)`` (e.g. :func:`neutral_image` of the training images). Entry ``[n, i]`` is
    ``logit(x_n) - logit(x_n with row i neutral)``: positive where the row was evidence for the
    target class.
    """
    _check_inputs(images)
    reference = _check_neutral(neutral, images)
    targets = _targets(model, images, target)
    mask = _row_mask(images)
    n_rows = int(images.shape[-2])
    method = FeatureAblation(model)
    parts = []
    with eval_mode(model), torch.no_grad():
        for start in range(0, len(images), batch_size):
            batch = images[start : start + batch_size]
            attributions = method.attribute(
                batch,
                baselines=reference.expand_as(batch[:1]).contiguous(),
                target=targets[start : start + batch_size],
                feature_mask=mask,
                perturbations_per_eval=n_rows,
            )
            # every cell of row i holds that row's drop; read it at (first channel/frame, col 0)
            per_row = attributions.reshape(len(batch), -1, n_rows, images.shape[-1])[:, 0, :, 0]
            parts.append(per_row.to(torch.float64).numpy())
    return np.concatenate(parts)


# --------------------------------------------------------------------------- deletion test


@dataclass(frozen=True, eq=False)
class DeletionResult:
    """Deletion test of one model and one ranking method.

    ``top_drop``: mean over samples of ``p(x) - p(x with its top-ranked row neutral)``, ``p``
    the softmax probability of the class the model predicts for the intact ``x``;
    ``random_drop``: the same for a uniformly random row; ``n`` samples. ``top_rows``,
    ``random_rows`` ``(N,)`` the rows deleted; ``top_drops``, ``random_drops`` ``(N,)`` the
    per-sample drops. A faithful ranking has ``top_drop`` well above ``random_drop``.
    """

    top_drop: float
    random_drop: float
    n: int
    top_rows: np.ndarray
    random_rows: np.ndarray
    top_drops: np.ndarray
    random_drops: np.ndarray


def delete_rows(images: torch.Tensor, rows: np.ndarray, neutral: torch.Tensor) -> torch.Tensor:
    """Copy of ``images`` ``(N, 3, L, M)`` (or ``(N, T, 3, L, M)``) with row ``rows[n]`` of
    sample n replaced, in every channel, column and frame, by that row of ``neutral``
    ``(3, L, M)``."""
    _check_inputs(images)
    reference = _check_neutral(neutral, images)
    chosen = torch.as_tensor(np.asarray(rows), dtype=torch.long)
    n_rows = int(images.shape[-2])
    if chosen.shape != (len(images),) or chosen.min() < 0 or chosen.max() >= n_rows:
        raise ValueError(f"rows must be ({len(images)},) indices in 0 .. {n_rows - 1}")
    selected = torch.arange(n_rows)[None, :] == chosen[:, None]
    mask = selected.reshape(len(images), *([1] * (images.dim() - 3)), n_rows, 1)
    return torch.where(mask, reference.expand_as(images), images)


def deletion_test(
    model: nn.Module,
    images: torch.Tensor,
    ranked_rows: np.ndarray,
    neutral: torch.Tensor,
    seed: int,
) -> DeletionResult:
    """Faithfulness of a row ranking: delete the top row, then a random row, and compare.

    ``images`` ``(N, 3, L, M)`` (or ``(N, T, 3, L, M)``); ``ranked_rows`` ``(N, L)`` row scores
    of any method (top row = argmax, ties to the lowest row); ``neutral`` ``(3, L, M)``; the
    random rows are drawn uniformly from all ``L`` rows (the top row included) by
    ``numpy.random.default_rng(seed)``. See :class:`DeletionResult`.
    """
    _check_inputs(images)
    scores = np.asarray(ranked_rows, dtype=np.float64)
    n, n_rows = len(images), int(images.shape[-2])
    if scores.shape != (n, n_rows):
        raise ValueError(f"ranked_rows must be ({n}, {n_rows}), got {scores.shape}")
    top = scores.argmax(axis=1).astype(np.int64)
    random_rows = np.random.default_rng(seed).integers(0, n_rows, size=n).astype(np.int64)
    logits = predict_logits(model, images)
    predicted = logits.argmax(dim=1, keepdim=True)
    before = torch.softmax(logits.to(torch.float64), dim=1).gather(1, predicted)[:, 0]

    def drop(rows: np.ndarray) -> np.ndarray:
        after_logits = predict_logits(model, delete_rows(images, rows, neutral))
        after = torch.softmax(after_logits.to(torch.float64), dim=1).gather(1, predicted)[:, 0]
        return (before - after).numpy()

    top_drops, random_drops = drop(top), drop(random_rows)
    result = DeletionResult(float(top_drops.mean()), float(random_drops.mean()), n, top,
                            random_rows, top_drops, random_drops)
    logger.info("deletion test: top-row drop %.4f, random-row drop %.4f (n=%d)",
                result.top_drop, result.random_drop, n)
    return result


# --------------------------------------------------------------------------- sanity checks


@dataclass(frozen=True, eq=False)
class MapComparison:
    """Explanations of a reference and a changed model on the same N samples.

    ``spearman`` ``(N,)`` per-sample rank correlation of the row scores (NaN where undefined),
    ``mean_spearman`` its nan-mean and ``n_undefined`` its NaN count; ``top_feature_agreement``
    the fraction of samples with the same main feature; ``reference_shares``, ``changed_shares``
    ``(L,)`` the share of samples whose main feature is each row (utilisation over all
    samples; an all-zero map's main feature is row 0, by
    :func:`kinodyn.evaluation.main_feature`'s tie rule), ``share_distance`` their
    total-variation distance ``0.5 * sum |p - q|`` in [0, 1]; ``prediction_agreement`` the
    fraction of samples predicted the same class;
    ``changed_maps`` ``(N, L, M)`` the changed model's display maps and ``changed_predicted``
    ``(N,)`` its predictions (for :func:`kinodyn.evaluation.feature_utilisation` per outcome).

    ``judged_spearman`` decides ``passes``: the mean rank correlation over the samples whose
    reference map ranks the rows (non-constant row scores), a sample whose changed map is
    constant (e.g. all zero after Grad-CAM's ReLU: the ranking was lost) counting as 0; NaN
    when no reference map ranks the rows. ``passes``: ``judged_spearman <
    max_rank_correlation``, False when it is NaN (an explainer whose maps never rank the rows
    cannot pass).
    """

    spearman: np.ndarray
    mean_spearman: float
    n_undefined: int
    judged_spearman: float
    top_feature_agreement: float
    reference_shares: np.ndarray
    changed_shares: np.ndarray
    share_distance: float
    prediction_agreement: float
    changed_maps: np.ndarray
    changed_predicted: np.ndarray
    passes: bool


@dataclass(frozen=True, eq=False)
class RandomisationStep:
    """One step of :func:`cascading_randomisation`: ``layer`` was re-initialised at this step,
    ``randomised`` names every re-initialised layer so far (top down); ``comparison`` compares
    the original model's maps with this model's."""

    layer: str
    randomised: tuple[str, ...]
    comparison: MapComparison

    @property
    def passes(self) -> bool:
        """The explanation moved: ``comparison.judged_spearman`` below the threshold."""
        return self.comparison.passes


def _check_maps_shape(maps: np.ndarray, inputs: torch.Tensor) -> np.ndarray:
    array = np.asarray(maps, dtype=np.float64)
    expected = (len(inputs), int(inputs.shape[-2]), int(inputs.shape[-1]))
    if array.shape != expected:
        raise ValueError(f"the explainer returned maps {array.shape}, expected {expected}")
    return array


def _judged_correlation(reference_rows: np.ndarray, spearman: np.ndarray) -> float:
    """Mean of ``spearman`` ``(N,)`` over samples whose ``reference_rows`` ``(N, L)`` vary,
    NaN entries there (the changed scores are constant) counted as 0."""
    ranks = reference_rows.max(axis=1) > reference_rows.min(axis=1)
    if not ranks.any():
        return float("nan")
    return float(np.nan_to_num(spearman[ranks], nan=0.0).mean())


def _compare_maps(
    reference_maps: np.ndarray,
    changed_maps: np.ndarray,
    reference_predicted: np.ndarray,
    changed_predicted: np.ndarray,
    max_rank_correlation: float,
) -> MapComparison:
    n_features = reference_maps.shape[1]
    spearman = rank_correlation(row_scores(reference_maps), row_scores(changed_maps))
    mean, undefined = nan_mean(spearman)
    judged = _judged_correlation(row_scores(reference_maps), spearman)
    reference_top, changed_top = main_feature(reference_maps), main_feature(changed_maps)
    reference_shares = top_feature_shares(reference_top, n_features)
    changed_shares = top_feature_shares(changed_top, n_features)
    return MapComparison(
        spearman=spearman,
        mean_spearman=mean,
        n_undefined=undefined,
        judged_spearman=judged,
        top_feature_agreement=float(np.mean(reference_top == changed_top)),
        reference_shares=reference_shares,
        changed_shares=changed_shares,
        share_distance=float(0.5 * np.abs(reference_shares - changed_shares).sum()),
        prediction_agreement=float(np.mean(reference_predicted == changed_predicted)),
        changed_maps=changed_maps.astype(np.float32),
        changed_predicted=changed_predicted,
        passes=bool(judged < max_rank_correlation),  # NaN compares False
    )


def layers_top_down(model: nn.Module) -> list[str]:
    """Names of the modules that own parameters directly, last registered first.

    For the project's networks (modules registered in forward order) this is the order of
    :func:`cascading_randomisation`: EventNetC ``classifier, conv3, conv2, conv1``; a ConvLSTM
    ``classifier, cells.2.gates, cells.1.gates, cells.0.gates``.
    """
    names = [name for name, module in model.named_modules()
             if name and any(True for _ in module.parameters(recurse=False))]
    return names[::-1]


def _reinitialise(module: nn.Module, name: str) -> None:
    resettable = [m for m in module.modules() if callable(getattr(m, "reset_parameters", None))]
    if not resettable:
        raise ValueError(f"layer {name!r} has no module with reset_parameters()")
    for part in resettable:
        part.reset_parameters()


def _step_seed(seed: int, step: int) -> int:
    """Independent torch seed of randomisation step ``step`` of a cascade seeded ``seed``."""
    return int(np.random.SeedSequence([seed, step]).generate_state(1, dtype=np.uint32)[0])


def cascading_randomisation(
    model: nn.Module,
    images: torch.Tensor,
    layer_names_top_down: Sequence[str],
    seed: int,
    explainer: Explainer = gradcam_maps,
    max_rank_correlation: float = 0.5,
) -> list[RandomisationStep]:
    """Cascading model-parameter randomisation (Adebayo et al., 2018), cumulative, top down.

    ``images`` ``(N, 3, L, M)`` (``(N, T, 3, L, M)`` for a sequence model, explained through
    :func:`kinodyn.gradcam.grad_cam_sequence` with the frames averaged). On a deep copy of
    ``model`` (the caller's is untouched), step k re-initialises layer
    ``layer_names_top_down[k]`` with its own ``reset_parameters()`` (the layer's default
    initialisation) drawn from a torch seed derived from ``(seed, k)`` by
    :class:`numpy.random.SeedSequence` (the global RNG is left as it was), keeping the layers
    randomised before it, and recomputes the explanation. Every step explains the class the
    *original* model predicts, so a change of map is not a mere change of class. Returns one
    :class:`RandomisationStep` per layer; the check is passed when the explanation moves, i.e.
    when the last step (everything randomised) ``passes``: its rank correlation with the
    original row scores (``judged_spearman``, see :class:`MapComparison`) is below
    ``max_rank_correlation``.
    """
    _check_inputs(images)
    if not layer_names_top_down:
        raise ValueError("name at least one layer to randomise")
    copied = copy.deepcopy(model)
    copied.eval()
    for name in layer_names_top_down:
        copied.get_submodule(name)  # fail early on a wrong name
    targets = _predicted(copied, images)
    reference_maps = _check_maps_shape(explainer(copied, images, targets), images)
    reference_predicted = targets.numpy()
    steps: list[RandomisationStep] = []
    for index, name in enumerate(layer_names_top_down):
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(_step_seed(seed, index))
            _reinitialise(copied.get_submodule(name), name)
        maps = _check_maps_shape(explainer(copied, images, targets), images)
        comparison = _compare_maps(reference_maps, maps, reference_predicted,
                                   _predicted(copied, images).numpy(), max_rank_correlation)
        steps.append(RandomisationStep(name, tuple(layer_names_top_down[: index + 1]),
                                       comparison))
        logger.info(
            "randomised %s: mean spearman %.3f (%d undefined), top-feature agreement %.3f, "
            "share distance %.3f", name, comparison.mean_spearman, comparison.n_undefined,
            comparison.top_feature_agreement, comparison.share_distance,
        )
    return steps


def randomisation_frame(steps: Sequence[RandomisationStep]) -> pd.DataFrame:
    """One row per step: ``layer``, ``randomised`` (comma-joined), ``mean_spearman``,
    ``n_undefined``, ``judged_spearman``, ``top_feature_agreement``, ``share_distance``,
    ``prediction_agreement``, ``passes``."""
    columns = ["layer", "randomised", "mean_spearman", "n_undefined", "judged_spearman",
               "top_feature_agreement",
               "share_distance", "prediction_agreement", "passes"]
    rows = [{
        "layer": step.layer,
        "randomised": ",".join(step.randomised),
        "mean_spearman": step.comparison.mean_spearman,
        "n_undefined": step.comparison.n_undefined,
        "judged_spearman": step.comparison.judged_spearman,
        "top_feature_agreement": step.comparison.top_feature_agreement,
        "share_distance": step.comparison.share_distance,
        "prediction_agreement": step.comparison.prediction_agreement,
        "passes": step.passes,
    } for step in steps]
    return pd.DataFrame(rows, columns=columns)


@dataclass(frozen=True, eq=False)
class LabelRandomisationResult:
    """:func:`label_randomisation_check`: ``comparison`` of the true-label model's maps
    (reference) with the permuted-label model's (changed); the training accuracy of each on
    the labels it was trained on; ``permutation`` ``(N_train,)`` the label permutation."""

    comparison: MapComparison
    true_label_train_accuracy: float
    permuted_label_train_accuracy: float
    permutation: np.ndarray

    @property
    def passes(self) -> bool:
        """The explanation moved: ``comparison.judged_spearman`` below the threshold."""
        return self.comparison.passes


def _accuracy(model: nn.Module, x: torch.Tensor, y: torch.Tensor) -> float:
    return float((_predicted(model, x) == y).to(torch.float64).mean())


def label_randomisation_check(
    model: str | Callable[[], nn.Module],
    train_x: torch.Tensor,
    train_y: torch.Tensor,
    images: torch.Tensor,
    config: TrainConfig,
    seed: int = 0,
    reference: nn.Module | None = None,
    explainer: Explainer = gradcam_maps,
    n_classes: int = 2,
    max_rank_correlation: float = 0.5,
) -> LabelRandomisationResult:
    """Data-randomisation test (Adebayo et al., 2018): retrain on permuted labels, compare maps.

    ``model``: an architecture name for :func:`kinodyn.training.seeded_model` (initialised from
    ``seed``) or a factory of fresh models (called once under ``torch.manual_seed(seed)``).
    ``train_x`` ``(N_train, 3, L, M)`` (or sequences) and ``train_y`` ``(N_train,)`` int64.
    Two copies of the same initial model are trained with
    :func:`kinodyn.training.train_classifier`, ``selection="last"`` (``config``'s selection is
    overridden; nothing is validated), one on ``train_y`` and one on ``train_y`` permuted by
    ``numpy.random.default_rng(seed)``. ``reference``, if given, replaces the true-label model
    (it is not retrained nor modified). Both explain their own predicted class on ``images``
    ``(N, 3, L, M)``. Passed when the permuted-label model's explanation differs: rank
    correlation (``judged_spearman``, see :class:`MapComparison`) below
    ``max_rank_correlation``.
    """
    _check_inputs(train_x)
    _check_inputs(images)
    if len(train_x) != len(train_y):
        raise ValueError(f"{len(train_x)} training inputs for {len(train_y)} labels")
    if config.selection != "last":
        logger.info("label randomisation trains with selection='last' (config had %r)",
                    config.selection)
    last = dataclasses.replace(config, selection="last")
    if isinstance(model, str):
        initial = seeded_model(model, int(train_x.shape[-2]), int(train_x.shape[-1]), n_classes,
                               seed)
    else:
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            initial = model()
    permutation = np.random.default_rng(seed).permutation(len(train_y))
    permuted_y = train_y[torch.from_numpy(permutation)]
    if reference is None:
        true_model = copy.deepcopy(initial)
        train_classifier(true_model, train_x, train_y, None, None, last)
    else:
        true_model = reference
    permuted_model = copy.deepcopy(initial)
    train_classifier(permuted_model, train_x, permuted_y, None, None, last)

    true_predicted = _predicted(true_model, images)
    permuted_predicted = _predicted(permuted_model, images)
    true_maps = _check_maps_shape(explainer(true_model, images, true_predicted), images)
    permuted_maps = _check_maps_shape(explainer(permuted_model, images, permuted_predicted),
                                      images)
    comparison = _compare_maps(true_maps, permuted_maps, true_predicted.numpy(),
                               permuted_predicted.numpy(), max_rank_correlation)
    result = LabelRandomisationResult(
        comparison=comparison,
        true_label_train_accuracy=_accuracy(true_model, train_x, train_y),
        permuted_label_train_accuracy=_accuracy(permuted_model, train_x, permuted_y),
        permutation=permutation,
    )
    logger.info(
        "label randomisation: mean spearman %.3f, top-feature agreement %.3f, share distance "
        "%.3f, train accuracy true %.3f / permuted %.3f", comparison.mean_spearman,
        comparison.top_feature_agreement, comparison.share_distance,
        result.true_label_train_accuracy, result.permuted_label_train_accuracy,
    )
    return result
