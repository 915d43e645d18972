"""Explainers: the paper's Grad-CAM display maps and two second opinions through captum
(Integrated Gradients, row occlusion), each as per-feature-row scores.

Images are ``(N, 3, L, M)`` float32 (``L`` feature rows, ``M`` timesteps); sequence models
(:class:`kinodyn.learn.models.EventNetCLSTM`) take ``(N, T, 3, L, M)`` and every function here
accepts those too. An *explainer* is any ``(model, inputs (N, ...), target (N,) or None) ->
(N, L, M)`` callable returning non-negative display maps; the default, :func:`gradcam_maps`, is
the paper's chain (:func:`kinodyn.explain.maps.display_maps`). Passing another explainer (e.g. a
stub that ignores the weights) is how the checks are themselves checked.

All functions are pure: the caller's model is never modified, its train/eval mode is
restored, no hook outlives a call.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np
import torch
from captum.attr import FeatureAblation, IntegratedGradients
from torch import nn

from kinodyn.explain.gradcam import (
    GradCamResult,
    grad_cam,
    grad_cam_sequence,
    hires_cam,
)
from kinodyn.explain.maps import display_maps
from kinodyn.explain.rows import row_scores
from kinodyn.learn.models import eval_mode
from kinodyn.learn.training import predict_logits

#: ``(model, inputs (N, ...), target (N,) int64 or None) -> display maps (N, L, M)``.
Explainer = Callable[[nn.Module, torch.Tensor, torch.Tensor | None], np.ndarray]
Aggregate = Literal["positive", "abs", "signed"]
AGGREGATES: tuple[str, ...] = ("positive", "abs", "signed")
Target = int | torch.Tensor | None


def gradcam_result(model: nn.Module, inputs: torch.Tensor, target: Target = None,
                   batch_size: int = 2048) -> GradCamResult:
    """Signed Grad-CAM and logits: ``inputs`` ``(N, 3, L, M)``: of ``model.target_layer`` from
    the logit; ``(N, T, 3, L, M)``: :func:`kinodyn.explain.gradcam.grad_cam_sequence`.
    ``target`` None explains each sample's predicted class."""
    if inputs.dim() == 5:
        return grad_cam_sequence(model, inputs, target=target, batch_size=batch_size)
    if inputs.dim() == 4:
        layer = getattr(model, "target_layer", None)
        if not isinstance(layer, nn.Module):
            raise TypeError(f"{type(model).__name__} has no target_layer module for Grad-CAM")
        return grad_cam(model, inputs, layer, target=target, batch_size=batch_size)
    raise ValueError(
        f"inputs must be (N, 3, L, M) or (N, T, 3, L, M), got {tuple(inputs.shape)}"
    )


def gradcam_maps(
    model: nn.Module, inputs: torch.Tensor, target: Target = None, batch_size: int = 2048,
    method: Literal["gradcam", "hirescam"] = "gradcam",
) -> np.ndarray:
    """The paper's Grad-CAM display maps: ``(N, L, M)`` float32 in [0, 1].

    ``inputs`` ``(N, 3, L, M)``: Grad-CAM of ``model.target_layer`` from the logit; ``inputs``
    ``(N, T, 3, L, M)``: :func:`kinodyn.explain.gradcam.grad_cam_sequence`. Then the stage's
    own chain, :func:`kinodyn.explain.maps.display_maps` (ReLU, upsample, mean over the ``T``
    frames, normalisation). ``target`` None explains each sample's predicted class.
    ``method`` ``"hirescam"``: HiResCAM's maps through the same chain.
    """
    size = (int(inputs.shape[-2]), int(inputs.shape[-1]))
    if inputs.dim() == 5:
        signed = grad_cam_sequence(model, inputs, target=target, batch_size=batch_size,
                                   method=method).signed
    elif inputs.dim() == 4:
        layer = getattr(model, "target_layer", None)
        if not isinstance(layer, nn.Module):
            raise TypeError(f"{type(model).__name__} has no target_layer module for Grad-CAM")
        explainer = hires_cam if method == "hirescam" else grad_cam
        signed = explainer(model, inputs, layer, target=target, batch_size=batch_size).signed
    else:
        raise ValueError(
            f"inputs must be (N, 3, L, M) or (N, T, 3, L, M), got {tuple(inputs.shape)}"
        )
    return display_maps(signed.detach().numpy(), size)


def gradcam_rows(model: nn.Module, inputs: torch.Tensor, target: Target = None) -> np.ndarray:
    """:func:`row_scores` of :func:`gradcam_maps`: ``(N, L)`` float64."""
    return row_scores(gradcam_maps(model, inputs, target))


def hirescam_rows(model: nn.Module, inputs: torch.Tensor, target: Target = None) -> np.ndarray:
    """:func:`row_scores` of HiResCAM's display maps (:func:`gradcam_maps`): ``(N, L)``."""
    return row_scores(gradcam_maps(model, inputs, target, method="hirescam"))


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
