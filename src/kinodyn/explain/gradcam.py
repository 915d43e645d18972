"""Grad-CAM (Selvaraju et al.) for the kinodynamic-image networks, batched.

:func:`grad_cam` returns the *signed* class-activation map ``sum_k w_k A_k`` of a layer's
activations ``A`` ``(K, h, w)``, with ``w_k`` the spatial mean of d score / d A_k. It applies no
ReLU and no upsampling; the paper's display map is the explicit chain
``normalise_per_sample(upsample_width(relu(signed), (L, M)))``.

The released code differs twice (see :func:`released_grad_cam`): it differentiates the softmax
probability instead of the logit and sums ``ReLU(w_k A_k)`` over channels instead of taking the
ReLU of the sum. It is offered for comparison, never as the default.

HiResCAM (Draelos & Carin 2020, :func:`hires_cam`) multiplies the gradient and the activation
cell by cell, ``sum_k dS/dA_k * A_k``, instead of averaging the gradient over positions. When
the layer feeds a linear classifier through a flatten (EventNetC's ``conv3``), dS/dA is the
classifier's weight row, so the map of class c sums exactly to ``logit_c - bias_c``: the model's
own decomposition of its logit over the cells (docs/pipeline.md item 17).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import torch
from torch import nn
from torch.nn import functional

from kinodyn.learn.models import eval_mode
from kinodyn.names.methods import ExplanationMethod

logger = logging.getLogger(__name__)

Score = Literal["logit", "probability"]
SCORES: tuple[str, ...] = ("logit", "probability")


@dataclass(frozen=True)
class GradCamResult:
    """``signed`` ``(N, h, w)`` (``(N, T, h, w)`` for sequences) = ``sum_k w_k A_k``;
    ``logits`` ``(N, C)``; ``predicted`` ``(N,)`` argmax class; ``target`` ``(N,)`` the class
    whose score was differentiated."""

    signed: torch.Tensor
    logits: torch.Tensor
    predicted: torch.Tensor
    target: torch.Tensor


@dataclass(frozen=True)
class ReleasedGradCamResult:
    """The released code's map: ``maps`` ``(N, h, w)`` = ``sum_k ReLU(w_k A_k)`` (non-negative);
    ``logits``, ``predicted``, ``target`` as in :class:`GradCamResult`."""

    maps: torch.Tensor
    logits: torch.Tensor
    predicted: torch.Tensor
    target: torch.Tensor


def _target_classes(
    target: int | torch.Tensor | None, n_samples: int
) -> torch.Tensor | None:
    if target is None:
        return None
    target = torch.as_tensor(target, dtype=torch.long)
    if target.dim() == 0:
        return target.expand(n_samples).clone()
    if target.shape != (n_samples,):
        raise ValueError(f"target must be an int or a ({n_samples},) tensor, got {target.shape}")
    return target


def _selected_score(
    logits: torch.Tensor, target: torch.Tensor | None, score: str
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Sum over the batch of each sample's target score, the predicted and the target classes.

    Samples are independent, so the gradient of this sum w.r.t. one sample's activations is the
    gradient of that sample's own score.
    """
    if score not in SCORES:
        raise ValueError(f"score must be one of {', '.join(SCORES)}, got {score!r}")
    predicted = logits.detach().argmax(dim=1)
    chosen = predicted if target is None else target.to(logits.device)
    if chosen.numel() and (chosen.min() < 0 or chosen.max() >= logits.shape[1]):
        raise ValueError(f"target classes must be in 0 .. {logits.shape[1] - 1}")
    scores = logits if score == "logit" else torch.softmax(logits, dim=1)
    return scores.gather(1, chosen[:, None]).sum(), predicted, chosen


def _channel_terms(
    model: nn.Module,
    inputs: torch.Tensor,
    layer: nn.Module,
    target: int | torch.Tensor | None,
    score: str,
    batch_size: int,
    combine: Callable[[torch.Tensor, torch.Tensor], torch.Tensor],
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """Run a CAM on ``layer``; ``combine`` maps the gradient d score / d A and the activation
    ``A``, both ``(n, K, h, w)``, to the ``(n, h, w)`` map.

    One forward and one backward per batch. The forward hook replaces the layer's output by a
    detached leaf that requires grad, so the backward pass stops at the layer (nothing upstream
    and no parameter gradient is computed). Returns maps, logits, predicted and target.
    """
    if len(inputs) == 0:
        raise ValueError("Grad-CAM needs at least one input")
    targets = _target_classes(target, len(inputs))
    captured: list[torch.Tensor] = []

    def capture(_module: nn.Module, _args: object, output: torch.Tensor) -> torch.Tensor:
        if not isinstance(output, torch.Tensor) or output.dim() != 4:
            raise TypeError(
                f"Grad-CAM layer must output a (B, K, h, w) tensor, got "
                f"{getattr(output, 'shape', type(output))}"
            )
        activation = output.detach().requires_grad_(True)
        captured.append(activation)
        return activation

    maps, logits_parts, predicted_parts, target_parts = [], [], [], []
    handle = layer.register_forward_hook(capture)
    try:
        with eval_mode(model), torch.enable_grad():
            for start in range(0, len(inputs), batch_size):
                captured.clear()
                logits = model(inputs[start : start + batch_size])
                if len(captured) != 1:
                    raise RuntimeError(
                        f"the Grad-CAM layer ran {len(captured)} times in one forward pass; "
                        f"it must run exactly once"
                    )
                activation = captured[0]
                batch_target = None if targets is None else targets[start : start + batch_size]
                selected, predicted, chosen = _selected_score(logits, batch_target, score)
                (gradient,) = torch.autograd.grad(selected, activation)
                maps.append(combine(gradient, activation.detach()))
                logits_parts.append(logits.detach())
                predicted_parts.append(predicted)
                target_parts.append(chosen)
    finally:
        handle.remove()
        captured.clear()
    return (torch.cat(maps), torch.cat(logits_parts), torch.cat(predicted_parts),
            torch.cat(target_parts))


def _grad_cam_terms(gradient: torch.Tensor, activation: torch.Tensor) -> torch.Tensor:
    """``w_k A_k`` ``(n, K, h, w)``, ``w_k`` the spatial mean of the gradient of channel k."""
    return gradient.mean(dim=(-2, -1), keepdim=True) * activation


def _sum_over_channels(gradient: torch.Tensor, activation: torch.Tensor) -> torch.Tensor:
    return _grad_cam_terms(gradient, activation).sum(dim=-3)


def _sum_of_relu_over_channels(gradient: torch.Tensor, activation: torch.Tensor) -> torch.Tensor:
    return _grad_cam_terms(gradient, activation).clamp_min(0).sum(dim=-3)


def _hires_terms(gradient: torch.Tensor, activation: torch.Tensor) -> torch.Tensor:
    """HiResCAM: ``sum_k dS/dA_k * A_k`` cell by cell, ``(..., K, h, w)`` -> ``(..., h, w)``."""
    return (gradient * activation).sum(dim=-3)


def grad_cam(
    model: nn.Module,
    inputs: torch.Tensor,
    layer: nn.Module,
    target: int | torch.Tensor | None = None,
    score: Score = "logit",
    batch_size: int = 2048,
) -> GradCamResult:
    """Signed Grad-CAM of ``layer`` for ``inputs`` ``(N, ...)``: ``signed`` ``(N, h, w)``.

    ``layer`` must run once per forward pass and output ``(B, K, h, w)`` (EventNetC:
    ``model.target_layer``, ``(B, 128, L, M - 6)``). ``target`` None differentiates each
    sample's predicted class, an int or an ``(N,)`` tensor a given class. ``score`` ``"logit"``
    (the paper) or ``"probability"`` (softmax, the released code). The model runs in eval mode
    and its mode is restored; ``inputs`` and parameter gradients are left untouched.
    """
    maps, logits, predicted, chosen = _channel_terms(
        model, inputs, layer, target, score, batch_size, _sum_over_channels
    )
    return GradCamResult(maps, logits, predicted, chosen)


def released_grad_cam(
    model: nn.Module,
    inputs: torch.Tensor,
    layer: nn.Module,
    target: int | torch.Tensor | None = None,
    score: Score = "probability",
    batch_size: int = 2048,
) -> ReleasedGradCamResult:
    """The released code's variant: ``maps`` ``(N, h, w)`` = ``sum_k ReLU(w_k A_k)``, with
    ``w_k`` from the softmax probability by default. Arguments as :func:`grad_cam`."""
    maps, logits, predicted, chosen = _channel_terms(
        model, inputs, layer, target, score, batch_size, _sum_of_relu_over_channels
    )
    return ReleasedGradCamResult(maps, logits, predicted, chosen)


def hires_cam(
    model: nn.Module,
    inputs: torch.Tensor,
    layer: nn.Module,
    target: int | torch.Tensor | None = None,
    score: Score = "logit",
    batch_size: int = 2048,
) -> GradCamResult:
    """Signed HiResCAM of ``layer``: ``signed`` ``(N, h, w)`` = ``sum_k dS/dA_k * A_k``.

    Arguments and guarantees as :func:`grad_cam` (one forward and one backward per batch, the
    model's mode restored, no parameter gradient). For EventNetC's ``conv3`` and the logit
    score, ``signed[n].sum() == logits[n, target] - classifier.bias[target]`` (up to float
    rounding): the classifier is linear in the flattened activation.
    """
    maps, logits, predicted, chosen = _channel_terms(
        model, inputs, layer, target, score, batch_size, _hires_terms
    )
    return GradCamResult(maps, logits, predicted, chosen)


def image_cam(
    model: nn.Module,
    inputs: torch.Tensor,
    method: ExplanationMethod,
    target: int | torch.Tensor | None = None,
    batch_size: int = 2048,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """One class-activation method of the registry on EventNetC's ``target_layer``: its raw
    map ``(N, L, M - 6)``, the logits ``(N, C)`` and the predicted class ``(N,)`` of ``inputs``
    ``(N, 3, L, M)`` (:func:`released_grad_cam` for the released variant, else
    :func:`hires_cam` or :func:`grad_cam` by the method's weighting, at their own score)."""
    layer = model.target_layer
    if method.released:
        released = released_grad_cam(model, inputs, layer, target=target, batch_size=batch_size)
        return released.maps, released.logits, released.predicted
    explainer = hires_cam if method.weighting == "hirescam" else grad_cam
    result = explainer(model, inputs, layer, target=target, batch_size=batch_size)
    return result.signed, result.logits, result.predicted


def grad_cam_sequence(
    model: nn.Module,
    sequences: torch.Tensor,
    target: int | torch.Tensor | None = None,
    score: Score = "logit",
    batch_size: int = 2048,
    method: Literal["gradcam", "hirescam"] = "gradcam",
) -> GradCamResult:
    """Signed Grad-CAM of a recurrent model's last-layer hidden state at every timestep.

    ``method`` ``"hirescam"`` gives HiResCAM per frame instead, ``sum_k dS/dh_t,k * h_t,k``
    cell by cell. Only the last frame's map is the model's decomposition: the classifier reads
    ``h_T`` alone, linearly, so the last frame's HiResCAM (logit score) sums to ``logit -
    bias``; an earlier ``h_t`` reaches the logit through the recurrence's gates, which are not
    linear, so its map sums to no such quantity (docs/pipeline.md item 17).

    ``model`` must have ``forward_with_hidden(x) -> (logits (B, C), [h_t (B, K, L, M)] * T)``
    (as :class:`kinodyn.learn.models.EventNetCLSTM`); ``sequences`` ``(N, T, 3, L, M)``. For each
    timestep t the weights are the spatial mean of d score / d h_t (through every later
    timestep), so ``signed`` is ``(N, T, L, M)``; the paper displays its mean over T.
    Mode, inputs and parameter gradients are handled as in :func:`grad_cam`.
    """
    if method not in ("gradcam", "hirescam"):
        raise ValueError(f"method must be gradcam or hirescam, got {method!r}")
    combine = _hires_terms if method == "hirescam" else _sum_over_channels
    return GradCamResult(*_sequence_terms(model, sequences, target, score, batch_size, combine))


def _sequence_terms(
    model: nn.Module,
    sequences: torch.Tensor,
    target: int | torch.Tensor | None,
    score: str,
    batch_size: int,
    combine: Callable[[torch.Tensor, torch.Tensor], torch.Tensor],
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """:func:`_channel_terms` for a recurrent model, per timestep: maps ``(N, T, ...)`` of
    ``combine(d score / d h_t, h_t)``, logits, predicted and target; one forward and one
    backward per batch."""
    if len(sequences) == 0:
        raise ValueError("Grad-CAM needs at least one input")
    forward_with_hidden = getattr(model, "forward_with_hidden", None)
    if forward_with_hidden is None:
        raise TypeError(f"{type(model).__name__} has no forward_with_hidden(x) method")
    targets = _target_classes(target, len(sequences))
    maps, logits_parts, predicted_parts, target_parts = [], [], [], []
    with eval_mode(model), torch.enable_grad():
        for start in range(0, len(sequences), batch_size):
            logits, hidden = forward_with_hidden(sequences[start : start + batch_size])
            batch_target = None if targets is None else targets[start : start + batch_size]
            selected, predicted, chosen = _selected_score(logits, batch_target, score)
            gradients = torch.autograd.grad(selected, hidden, allow_unused=True)
            step_maps = []
            for state, gradient in zip(hidden, gradients, strict=True):
                # a step the output does not read has a zero gradient, so zero maps
                step_gradient = torch.zeros_like(state) if gradient is None else gradient
                step_maps.append(combine(step_gradient, state.detach()))
            maps.append(torch.stack(step_maps, dim=1))
            logits_parts.append(logits.detach())
            predicted_parts.append(predicted)
            target_parts.append(chosen)
    return (torch.cat(maps), torch.cat(logits_parts), torch.cat(predicted_parts),
            torch.cat(target_parts))


def _both_terms(gradient: torch.Tensor, activation: torch.Tensor) -> torch.Tensor:
    """Grad-CAM's and HiResCAM's maps of one gradient, stacked: ``(..., 2, h, w)``."""
    return torch.stack([_sum_over_channels(gradient, activation),
                        _hires_terms(gradient, activation)], dim=-3)


def grad_cam_and_hires_cam(
    model: nn.Module,
    inputs: torch.Tensor,
    layer: nn.Module | None = None,
    batch_size: int = 2048,
) -> tuple[GradCamResult, GradCamResult]:
    """:func:`grad_cam` and :func:`hires_cam` (logit score, predicted class) from ONE forward
    and backward pass: they differ only in how the same gradient meets the activation.

    ``inputs`` ``(N, 3, L, M)`` with ``layer`` (EventNetC's ``target_layer``), or sequences
    ``(N, T, 3, L, M)`` with ``layer`` None (:func:`grad_cam_sequence`, both per frame).
    """
    if layer is None:
        maps, logits, predicted, chosen = _sequence_terms(model, inputs, None, "logit",
                                                          batch_size, _both_terms)
        pair = (maps[:, :, 0], maps[:, :, 1])
    else:
        maps, logits, predicted, chosen = _channel_terms(model, inputs, layer, None, "logit",
                                                         batch_size, _both_terms)
        pair = (maps[:, 0], maps[:, 1])
    return (GradCamResult(pair[0], logits, predicted, chosen),
            GradCamResult(pair[1], logits, predicted, chosen))


def relu(maps: torch.Tensor) -> torch.Tensor:
    """Negative map values set to zero (any shape)."""
    return maps.clamp_min(0)


def upsample_width(maps: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
    """Bilinear upsampling of ``(..., h, w)`` maps along width to ``size`` = (L, M).

    ``align_corners=False``; ``h`` must already equal ``L``; maps already of that size are
    returned unchanged. Output ``(..., L, M)``.
    """
    height, width = maps.shape[-2:]
    if height != size[0]:
        raise ValueError(f"upsample_width keeps the height: maps have {height} rows, size {size}")
    if width == size[1]:
        return maps
    flat = maps.reshape(-1, 1, height, width)
    resized = functional.interpolate(flat, size=size, mode="bilinear", align_corners=False)
    return resized.reshape(*maps.shape[:-2], *size)


def normalise_per_sample(maps: torch.Tensor) -> torch.Tensor:
    """Min-max normalise each sample of ``(N, ...)`` maps to [0, 1] over all its values.

    A constant map becomes all zeros.
    """
    flat = maps.reshape(len(maps), -1)
    low = flat.min(dim=1, keepdim=True).values
    span = flat.max(dim=1, keepdim=True).values - low
    safe_span = torch.where(span > 0, span, torch.ones_like(span))
    return ((flat - low) / safe_span).reshape(maps.shape)
