"""Explaining trained runs: predictions and raw Grad-CAM maps (the gradcam stage), and the
explicit post-processing into display maps (ReLU, upsampling, frame mean, normalisation).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

from kinodyn.errors import ArtifactError, ConfigError
from kinodyn.explain.gradcam import (
    grad_cam_and_hires_cam,
    grad_cam_sequence,
    image_cam,
    normalise_per_sample,
    relu,
    upsample_width,
)
from kinodyn.learn.checkpoints import load_checkpoint
from kinodyn.learn.experiment import RunSpec, identity_of, side_inputs, side_labels
from kinodyn.learn.identity import (
    ModelIdentity,
    check_identity,
    inputs_sha256,
    read_identity,
)
from kinodyn.learn.models import model_input_kind
from kinodyn.learn.training import seeded_model
from kinodyn.names.methods import CAM_METHODS, METHODS
from kinodyn.pipeline.artifacts import read_npz, write_npz

logger = logging.getLogger(__name__)

def load_model(checkpoint: Path, expected: ModelIdentity | None = None,
               ) -> tuple[torch.nn.Module, dict[str, Any]]:
    """The trained model of a checkpoint (eval mode) and its metadata.

    Refused, with an :class:`ArtifactError` line naming the file: a file that is not a
    checkpoint (:func:`~kinodyn.learn.checkpoints.load_checkpoint`), one whose metadata is not
    a train stage's (:func:`~kinodyn.learn.identity.read_identity`: missing or mistyped
    entries, an unknown architecture), one that is not the run ``expected``
    (:func:`~kinodyn.learn.identity.check_identity`), a weight that is not finite, and tensors
    that are not its architecture's.
    """
    state_dict, metadata = load_checkpoint(checkpoint)
    found = read_identity(checkpoint, metadata)
    if expected is not None:
        check_identity(checkpoint, found, expected)
    for name, tensor in state_dict.items():
        if tensor.is_floating_point() and not bool(torch.isfinite(tensor).all()):
            count = int((~torch.isfinite(tensor)).sum())
            raise ArtifactError(f"{checkpoint}: tensor {name} holds {count} non-finite "
                                f"value{'s' if count > 1 else ''} (NaN or inf); the file is "
                                "damaged: run `dvc repro train`")
    model = seeded_model(found.architecture, len(found.features), found.block_size)
    try:
        model.load_state_dict(state_dict)
    except RuntimeError as error:
        reason = " ".join(str(error).split())
        raise ArtifactError(f"{checkpoint}: the tensors do not fit a {found.architecture} "
                            f"model ({reason})") from None
    model.eval()
    return model, metadata


def expected_identity(spec: RunSpec, block_size: int, images_dir: Path | None = None,
                      labels: pd.DataFrame | None = None) -> ModelIdentity:
    """The identity run ``spec`` must have: trained on ``images_dir``/<split>.npz and
    ``labels`` where both are given (otherwise its training inputs are not checked)."""
    inputs = (None if images_dir is None or labels is None
              else inputs_sha256(images_dir / f"{spec.split}.npz", labels))
    return identity_of(spec, block_size, inputs)


def cam_map(model: torch.nn.Module, x: torch.Tensor, method: str, sequence: bool,
            batch_size: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """One method's raw map, logits ``(N, C)`` and predicted class ``(N,)`` for ``x``.

    ``x`` ``(N, 3, L, M)`` (maps ``(N, L, M - 6)``, EventNetC's ``target_layer``) or
    ``(N, T, 3, L, M)`` for a sequence model (maps ``(N, T, L, M)``, one per frame).
    """
    if method not in CAM_METHODS:
        raise ConfigError(f"gradcam.methods must name methods of {', '.join(CAM_METHODS)}, "
                          f"got {method!r}")
    spec = METHODS[method]
    if sequence:
        result = grad_cam_sequence(model, x, score=spec.score, batch_size=batch_size,
                                   method=spec.weighting)
        return result.signed, result.logits, result.predicted
    return image_cam(model, x, spec, batch_size=batch_size)


def _family(model: torch.nn.Module, x: torch.Tensor, methods: tuple[str, ...], sequence: bool,
            batch_size: int) -> list[tuple[str, torch.Tensor, torch.Tensor, torch.Tensor]]:
    """(method, raw map, logits, predicted) of each method, in ``methods``' order; ``paper`` and
    ``hirescam`` together share one pass (:func:`grad_cam_and_hires_cam`)."""
    computed: dict[str, tuple[torch.Tensor, torch.Tensor, torch.Tensor]] = {}
    if {"paper", "hirescam"} <= set(methods):
        pair = grad_cam_and_hires_cam(model, x, None if sequence else model.target_layer,
                                      batch_size)
        for name, result in zip(("paper", "hirescam"), pair, strict=True):
            computed[name] = (result.signed, result.logits, result.predicted)
    for method in methods:
        if method not in computed:
            computed[method] = cam_map(model, x, method, sequence, batch_size)
    return [(method, *computed[method]) for method in methods]


def explain_run(
    spec: RunSpec, images_dir: Path, labels: pd.DataFrame, checkpoint: Path, out: Path,
    methods: tuple[str, ...] = ("paper",), batch_size: int = 2048,
) -> None:
    """Predictions and raw class-activation maps of one run for every train and test sample.

    ``methods`` (``gradcam.methods``, from :data:`CAM_METHODS`): ``"paper"`` the signed map
    ``sum_k w_k A_k`` from the logit (ReLU comes later, in aggregation); ``"hirescam"`` the
    signed ``sum_k dS/dA_k * A_k`` from the logit; ``"released"`` the authors' code,
    ``sum_k ReLU(w_k A_k)`` from the softmax probability (for the ConvLSTM only the probability
    score differs). Writes ``out`` (npz) with, per side: ``<side>_raw_map``, the first method's
    map (the paper's figures), and ``<side>_raw_map_<method>`` for each other one, ``(N, L, w)``
    (CNN: the last conv's ``w = M - 6`` columns) or ``(N, 3, L, M)`` (ConvLSTM: one map per
    frame), ``_logits`` ``(N, 2)``, ``_predicted``, ``_label``, ``_trial``, ``_block``,
    ``_image_index`` ``(N,)``.
    """
    if not methods or len(set(methods)) != len(methods):
        raise ConfigError(f"gradcam.methods must list distinct methods, got {list(methods)}")
    torch.set_num_threads(1)
    encoded = read_npz(images_dir / f"{spec.split}.npz")
    block_size = int(encoded["train_images"].shape[3])
    model, _ = load_model(checkpoint, expected_identity(spec, block_size, images_dir, labels))
    sequence = model_input_kind(spec.architecture) == "sequence"
    arrays: dict[str, np.ndarray] = {}
    for side in ("train", "test"):
        inputs = side_inputs(encoded[f"{side}_images"], side_labels(labels, spec.split, side),
                             spec.architecture)
        x = torch.from_numpy(inputs.x)
        for index, (method, raw_map, logits, predicted) in enumerate(
                _family(model, x, methods, sequence, batch_size)):
            if index:
                arrays[f"{side}_raw_map_{method}"] = raw_map.numpy().astype(np.float32)
            else:
                arrays[f"{side}_raw_map"] = raw_map.numpy().astype(np.float32)
                arrays[f"{side}_logits"] = logits.numpy().astype(np.float32)
                arrays[f"{side}_predicted"] = predicted.numpy().astype(np.int64)
        arrays.update({
            f"{side}_label": inputs.y, f"{side}_trial": inputs.trial,
            f"{side}_block": inputs.block, f"{side}_image_index": inputs.image_index,
        })
    write_npz(out, arrays)


def display_maps(raw_map: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """The paper's display maps from raw maps: ReLU, upsample to ``size`` = (L, M), average the
    frames of a sequence model, then min-max normalise per sample.

    ``raw_map`` ``(N, L, w)`` or ``(N, T, L, M)``; returns ``(N, L, M)`` float32 in [0, 1].
    """
    maps = upsample_width(relu(torch.from_numpy(raw_map)), size)
    if maps.dim() == 4:
        maps = maps.mean(dim=1)
    return normalise_per_sample(maps).numpy().astype(np.float32)
