"""Every explanation method as a cell map at input resolution, and its scores against known
true cells (docs/pipeline.md item 18).

Methods (``explain_benchmark.methods``): the class-activation maps of :mod:`kinodyn.explain.
gradcam` (``paper``, ``hirescam``, ``released``; the last conv's ``(L, M - 6)`` maps upsampled
along width to ``(L, M)``), captum's Integrated Gradients (``integrated_gradients``; baseline
the mean training image, summed over the colour channels) and occlusion (``occlusion``: captum
``Occlusion`` of one cell, all 3 channels, replaced by the mean training image; the drop of the
target logit). ``random`` is the baseline: uniform random maps. Every map explains the
predicted class and is signed (positive: evidence for it).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from captum.attr import IntegratedGradients, Occlusion
from torch import nn

from kinodyn.evaluation import main_feature
from kinodyn.explain.gradcam import image_cam, upsample_width
from kinodyn.learn.models import eval_mode
from kinodyn.names.methods import method_named

#: The share of cells kept, k = 1, 2, ..., 100 %.
KEPT_PERCENTS = np.arange(1, 101)


def _cam(model: nn.Module, images: torch.Tensor, method: str,
         target: torch.Tensor | None = None) -> torch.Tensor:
    maps = image_cam(model, images, method_named(method), target=target)[0]
    return upsample_width(maps, tuple(images.shape[-2:]))


def _predicted(model: nn.Module, images: torch.Tensor) -> torch.Tensor:
    with eval_mode(model), torch.no_grad():
        return model(images).argmax(dim=1)


def input_attributions(model: nn.Module, images: torch.Tensor, method: str,
                       neutral: torch.Tensor, ig_steps: int,
                       target: torch.Tensor | None = None) -> torch.Tensor:
    """Integrated Gradients (summed over the channels) or one-cell occlusion (the target
    logit's drop when the cell's 3 channels are neutral) of ``target`` ``(N,)`` (None: the
    predicted class): ``images`` ``(N, 3, L, M)``, ``neutral`` ``(3, L, M)`` -> ``(N, L, M)``."""
    target = _predicted(model, images) if target is None else target
    baselines = neutral.expand_as(images).contiguous()
    with eval_mode(model):
        if method == "integrated_gradients":
            return IntegratedGradients(model).attribute(
                images, baselines=baselines, target=target, n_steps=ig_steps).sum(dim=1).detach()
        with torch.no_grad():
            attributions = Occlusion(model).attribute(
                images, sliding_window_shapes=(3, 1, 1), baselines=baselines, target=target,
                perturbations_per_eval=16)
    # captum gives every channel of the occluded cell the cell's whole drop: read one
    return attributions[:, 0].detach()


def method_maps(model: nn.Module, images: torch.Tensor, methods: Sequence[str],
                neutral: torch.Tensor, ig_steps: int, rng: np.random.Generator,
                target: torch.Tensor | None = None) -> dict[str, np.ndarray]:
    """Each method's signed cell map ``(N, L, M)`` float64 of ``images`` ``(N, 3, L, M)``
    for the class ``target`` ``(N,)`` (None: the predicted class)."""
    maps: dict[str, np.ndarray] = {}
    for method in methods:
        kind = method_named(method).kind
        if kind == "baseline":
            maps[method] = rng.random((len(images), *images.shape[-2:]))
        elif kind == "input":
            maps[method] = input_attributions(model, images, method, neutral, ig_steps,
                                              target).to(torch.float64).numpy()
        else:
            maps[method] = _cam(model, images, method, target).to(torch.float64).numpy()
    return maps


def top_row_precision(maps: np.ndarray, row: int) -> float:
    """Share of the samples whose main feature (:func:`~kinodyn.evaluation.main_feature`
    of the ReLU'd map ``(N, L, M)``) is ``row``; a map with no positive cell names none."""
    return float((main_feature(np.maximum(maps, 0.0)) == row).mean())


def _ranked(maps: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Per sample, the flat cell indices from the highest value down ``(N, L * M)``; ties are
    ordered by one seeded random permutation (not by position, which would favour row 0)."""
    flat = maps.reshape(len(maps), -1)
    tiebreak = rng.permutation(flat.shape[1])
    return np.stack([np.lexsort((tiebreak, -sample)) for sample in flat])


def area_under_precision_recall(maps: np.ndarray, truth: np.ndarray,
                                rng: np.random.Generator) -> dict[str, float]:
    """Ismail et al. (2020): keep each sample's top k % cells, k = 1..100; precision = true
    cells kept / cells kept, recall = true cells kept / true cells. Returns the mean over
    samples of the mean over k of each (``aup``, ``aur``: the areas under the curves on
    k in (0, 1], by the right Riemann sum of step 1 %).

    ``maps`` ``(N, L, M)``, ``truth`` ``(L, M)`` bool with at least one true cell.
    """
    n_cells = truth.size
    n_true = int(truth.sum())
    if n_true == 0:
        raise ValueError("truth has no true cell")
    hits = truth.reshape(-1)[_ranked(maps, rng)].cumsum(axis=1)  # (N, L * M)
    kept = kept_cells(n_cells)  # ceil(k % of the cells), exact in integers
    found = hits[:, kept - 1]  # (N, 100)
    return {"aup": float((found / kept).mean()), "aur": float((found / n_true).mean())}


def row_occlusion(model: nn.Module, images: torch.Tensor, neutral: torch.Tensor,
                  target: torch.Tensor | None = None) -> np.ndarray:
    """The exact per-row reference: the drop of the ``target`` logit (None: the predicted
    class) when one row's 3 channels and every column are replaced by ``neutral``'s.
    ``images`` ``(N, 3, L, M)``, ``neutral`` ``(3, L, M)`` -> ``(N, L)`` float64.

    Exact for EventNetC (:class:`~kinodyn.learn.models.EventNetC`): every kernel is one row
    high (``(1, 5)``, ``(1, 3)``, ``(1, 1)``), the LeakyReLU acts cell by cell, and the classifier
    is linear, so each logit is ``b + sum_r g_r(x_r)``, ``g_r`` a nonlinear function of row
    ``r`` alone. The drop of row ``r`` is then exactly ``g_r(x_r) - g_r(neutral_r)`` (no
    interaction with the other rows' values), the rows' drops are the rows' Shapley values and
    sum to ``logit(x) - logit(neutral)`` (up to float32 rounding). Exact for the logit, not for
    the probability: the softmax couples the two logits, so for the ``released`` variant (which
    explains the probability) it is the logit's reference all the same.
    """
    with eval_mode(model), torch.no_grad():
        target = model(images).argmax(dim=1) if target is None else target
        index = target[:, None]
        base = model(images).gather(1, index)[:, 0]
        drops = []
        for row in range(images.shape[2]):
            occluded = images.clone()
            occluded[:, :, row, :] = neutral[:, row, :]
            drops.append(base - model(occluded).gather(1, index)[:, 0])
    return torch.stack(drops, dim=1).to(torch.float64).numpy()


def row_agreement(maps: np.ndarray, reference: np.ndarray) -> float:
    """Share of the samples whose main feature (of the ReLU'd map ``(N, L, M)``) is the row of
    the largest reference drop (``reference`` ``(N, L)``, :func:`row_occlusion`); chance
    (a uniformly random map) is exactly ``1 / L``."""
    main = main_feature(np.maximum(maps, 0.0))
    return float((main == reference.argmax(axis=1)).mean())


def kept_cells(n_cells: int) -> np.ndarray:
    """Cells kept at k = 1..100 % of ``n_cells``: ``ceil(k n / 100)``, ``(100,)`` int."""
    return -(-KEPT_PERCENTS * n_cells // 100)


def precision_recall_bounds(truth: np.ndarray) -> dict[str, dict[str, float]]:
    """Chance and ceiling of :func:`area_under_precision_recall` for ``truth`` ``(L, M)`` bool
    (``T`` true cells of ``n``; ``kept_k`` cells kept at k %), exact, not simulated.

    *Chance* (a uniformly random ranking; ties, broken at random, are one): the true cells among
    the first ``kept_k`` are hypergeometric, mean ``kept_k T / n``, so the expected precision is
    ``T / n`` at every k (AUP chance ``T / n``) and the expected recall ``kept_k / n`` (AUR
    chance: its mean over k, a little above 0.5 because of the ceiling). *Ceiling* (the true
    cells ranked first): ``min(kept_k, T)`` found, AUP ceiling the mean of
    ``min(kept_k, T) / kept_k``, AUR ceiling the mean of ``min(kept_k, T) / T``."""
    n_cells, n_true = truth.size, int(truth.sum())
    kept = kept_cells(n_cells)
    best = np.minimum(kept, n_true)
    return {"chance": {"aup": n_true / n_cells, "aur": float((kept / n_cells).mean())},
            "ceiling": {"aup": float((best / kept).mean()), "aur": float((best / n_true).mean())}}
