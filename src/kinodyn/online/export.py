"""ONNX export of a trained run, for a controller without Python (docs/online.md).

``<out>.onnx`` takes one float32 input ``images``: ``(B, 3, L, M)`` for EventNetC, ``(B, 3, 3,
L, M)`` for EventNetCLSTM (blocks k-2, k-1, k, oldest first) and returns ``logits`` ``(B, 2)``;
EventNetC's graph also returns ``gradcam`` and ``hirescam`` ``(B, L, M - 6)``, the signed
Grad-CAM and HiResCAM maps of the predicted class, and, where the run was loaded with its
training images, ``occlusion`` ``(B, L)``: the drop of the predicted class's logit when each row
is replaced by the run's neutral image (row occlusion). Beside it, ``<out>.json`` holds what turns
rows into that input: the feature rows, the relative rows, the block size, the training scaler
(``scale``, ``offset``: x * scale + offset) and the colour table (``rgb`` ``(N + 3, 3)``: N
colours, then under, over, bad) with matplotlib's index arithmetic
(:func:`kinodyn.data.encoding.color_indices`).

EventNetC's Grad-CAM is exported in closed form: its classifier is linear in the last conv's
activations ``A`` ``(K, L, w)``, so d logit_c / d A_k is the classifier's row c reshaped, and
Grad-CAM's weight ``w_ck`` its mean over (L, w): a fixed ``(C, K)`` matrix. The map
``sum_k w_ck A_k`` is then one product, which ONNX can hold (it has no autograd); HiResCAM's
``sum_k (d logit_c / d A_k) * A_k`` is the classifier's row c times ``A``, summed over the
channels, so its cells add up to the logit less the bias. Every kernel is one row high, so
row r of ``A`` depends on row r of the image alone, and replacing that row by the neutral
image's changes the logit by row r of ``sum_k (d logit_c / d A_k) * (A_k - A_k(neutral))``:
row occlusion in closed form, exact. ``tests/test_online.py`` checks the three against
:func:`kinodyn.explain.gradcam.grad_cam`, :func:`~kinodyn.explain.gradcam.hires_cam` and
:func:`~kinodyn.explain.attributions.occlusion_rows`. The ConvLSTM's maps run through time
and are not exported.
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from kinodyn.learn.experiment import SEQUENCE_LENGTH
from kinodyn.learn.models import EventNetC
from kinodyn.online.run import TrainedRun
from kinodyn.pipeline.artifacts import atomic_path, write_json

logger = logging.getLogger(__name__)

#: The ONNX operator set the export targets.
OPSET = 18
#: The loggers of the exporter's libraries: torch.onnx warns that torchvision's operators are
#: skipped, onnxscript and onnx_ir log each optimisation pass at INFO (about 15 lines of one
#: success). During the export only their errors show.
EXPORTER_LOGGERS = ("torch.onnx", "onnxscript", "onnx_ir")


@contextmanager
def quiet_exporter() -> Iterator[None]:
    """Only errors of :data:`EXPORTER_LOGGERS` during the block; the Python warnings it raises
    (the exporter's FutureWarnings on torch's own internals) are logged at DEBUG instead of
    printed. An exception still propagates: a failed export is never quiet."""
    loggers = [logging.getLogger(name) for name in EXPORTER_LOGGERS]
    levels = [each.level for each in loggers]
    for each in loggers:
        each.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            yield
    finally:
        for each, level in zip(loggers, levels, strict=True):
            each.setLevel(level)
    for warning in caught:
        logger.debug("during the export: %s: %s", warning.category.__name__, warning.message)


class GradCamHead(nn.Module):
    """EventNetC with its closed-form Grad-CAM and HiResCAM: ``images`` ``(B, 3, L, M)`` ->
    ``(logits (B, C), Grad-CAM and HiResCAM signed maps of the argmax class (B, L, M - 6))``,
    and with a ``neutral`` image ``(3, L, M)`` also row occlusion ``(B, L)`` (module doc)."""

    def __init__(self, model: EventNetC, neutral: torch.Tensor | None = None) -> None:
        super().__init__()
        self.model = model
        rows = model.classifier.weight.detach()  # (C, K * L * w)
        k = model.conv3.out_channels
        self.register_buffer("gradients", rows.reshape(rows.shape[0], k, -1))  # (C, K, L * w)
        self.register_buffer("weights", self.gradients.mean(dim=2))  # (C, K)
        self.occludes = neutral is not None
        if neutral is not None:
            self.register_buffer("neutral", neutral.detach().to(torch.float32)[None].clone())

    def activation(self, images: torch.Tensor) -> torch.Tensor:
        """The last conv's activations ``A`` ``(B, K, L, M - 6)``."""
        model = self.model
        return model.conv3(model.activation(model.conv2(model.conv1(images))))

    def forward(self, images: torch.Tensor) -> tuple[torch.Tensor, ...]:
        activation = self.activation(images)
        logits = self.model.classifier(activation.flatten(1))
        predicted = logits.argmax(dim=1)
        gradcam = torch.einsum("bk,bkhw->bhw", self.weights[predicted], activation)
        gradients = self.gradients[predicted].reshape(activation.shape)  # d logit / d A
        hirescam = (gradients * activation).sum(dim=1)
        if not self.occludes:
            return logits, gradcam, hirescam
        change = activation - self.activation(self.neutral)
        return logits, gradcam, hirescam, (gradients * change).sum(dim=(1, 3))


def input_shape(trained: TrainedRun) -> tuple[int, ...]:
    """The exported input's shape for one sample (batch 1)."""
    image = (3, len(trained.params.dataset.layout), trained.block_size)
    return (1, SEQUENCE_LENGTH, *image) if trained.architecture == "eventnet_clstm" else (1, *image)


def export_graph(trained: TrainedRun) -> tuple[nn.Module, list[str]]:
    """The module exported and its output names."""
    if isinstance(trained.model, EventNetC):
        outputs = ["logits", "gradcam", "hirescam"]
        if trained.neutral is not None:
            outputs.append("occlusion")
        return GradCamHead(trained.model, trained.neutral).eval(), outputs
    return trained.model, ["logits"]


def sidecar(trained: TrainedRun, outputs: list[str]) -> dict[str, Any]:
    """What a controller needs beside the graph to build its input from rows (module doc)."""
    layout, scaler, table = trained.params.dataset.layout, trained.scaler, trained.table
    return {
        "run": trained.run, "architecture": trained.architecture, "split": trained.split,
        "input": {"name": "images", "shape": list(input_shape(trained)), "dtype": "float32"},
        "outputs": outputs, "features": list(layout.block_names),
        "symbols": list(layout.symbols), "relative_rows": list(layout.relative_rows),
        "block_size": trained.block_size,
        "scaler": {**scaler.to_json(), "scale": scaler.scale.tolist(),
                   "offset": scaler.offset.tolist()},
        "colormap": {"name": table.name, "n_colors": table.n_colors, "rgb": table.rgb.tolist()},
        "classes": {"0": "motion continues", "1": "motion inhibited H blocks ahead"},
        "horizon": trained.params.label.horizon_of(trained.split),
    }


def export_onnx(trained: TrainedRun, out: Path) -> tuple[Path, Path]:
    """Write ``out`` (``.onnx``) and its ``.json`` sidecar; returns both paths."""
    module, outputs = export_graph(trained)
    example = torch.zeros(input_shape(trained), dtype=torch.float32)
    with atomic_path(out) as tmp, torch.no_grad(), quiet_exporter():
        program = torch.onnx.export(  # torch.export-based (the legacy exporter is deprecated)
            module, (example,), input_names=["images"], output_names=outputs,
            dynamic_shapes=({0: torch.export.Dim("batch")},), opset_version=OPSET,
            dynamo=True, verbose=False)
        assert program is not None
        program.save(str(tmp))
    meta = out.with_suffix(".json")
    write_json(meta, sidecar(trained, outputs))
    logger.info("wrote %s and %s", out, meta)
    return out, meta


def onnx_session(path: Path) -> Any:
    """An onnxruntime session on one thread (the robot's budget is one core)."""
    import onnxruntime

    options = onnxruntime.SessionOptions()
    options.intra_op_num_threads = 1
    options.inter_op_num_threads = 1
    return onnxruntime.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])


def onnx_logits(session: Any, inputs: np.ndarray) -> np.ndarray:
    """``logits`` ``(N, 2)`` float32 of ``inputs`` (the exported input's shape, any N)."""
    return session.run(["logits"], {"images": np.ascontiguousarray(inputs, dtype=np.float32)})[0]
