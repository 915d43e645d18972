"""Can the Grad-CAM explanations be trusted? The sanity checks (Adebayo et al., 2018).

:func:`cascading_randomisation` re-initialises the layers from the top down, cumulatively;
:func:`label_randomisation_check` retrains on permuted labels. A trustworthy explanation must
*move* when the model is destroyed. The explainers are :mod:`kinodyn.explain.attributions`,
the row-level comparisons :mod:`kinodyn.explain.rows`, the deletion test
:mod:`kinodyn.explain.deletion`.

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

import numpy as np
import pandas as pd
import torch
from torch import nn

from kinodyn.evaluation import main_feature
from kinodyn.explain.attributions import Explainer, _check_inputs, _predicted, gradcam_maps
from kinodyn.explain.rows import nan_mean, rank_correlation, row_scores, top_feature_shares
from kinodyn.learn.training import TrainConfig, seeded_model, train_classifier

logger = logging.getLogger(__name__)

#: Layers of EventNetC from the top (output) down, for :func:`cascading_randomisation`.
EVENTNET_C_LAYERS_TOP_DOWN: tuple[str, ...] = ("classifier", "conv3", "conv2", "conv1")
#: Layers of the 3-layer EventNetCLSTM from the top down.
EVENTNET_CLSTM_LAYERS_TOP_DOWN: tuple[str, ...] = ("classifier", "cells.2", "cells.1", "cells.0")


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
    ``(N,)`` its predictions (for :func:`kinodyn.evaluation.feature_utilisation` per
    outcome).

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
    :func:`kinodyn.explain.gradcam.grad_cam_sequence` with the frames averaged). On a deep copy of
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

    ``model``: an architecture name for :func:`kinodyn.learn.training.seeded_model` (initialised
    from ``seed``) or a factory of fresh models (called once under ``torch.manual_seed(seed)``).
    ``train_x`` ``(N_train, 3, L, M)`` (or sequences) and ``train_y`` ``(N_train,)`` int64.
    Two copies of the same initial model are trained with
    :func:`kinodyn.learn.training.train_classifier`, ``selection="last"`` (``config``'s selection is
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
