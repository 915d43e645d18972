"""Reduced variants of EventNetC (model reduction, as in the authors' README).

All three take images ``(B, 3, L, M)`` (``L = n_features`` rows, ``M = block_size`` columns),
use stride 1 and no padding, and return raw logits ``(B, n_classes)``. Each exposes its last
convolution as ``target_layer`` so :func:`kinodyn.explain.gradcam.grad_cam` works unchanged:

* ``reduced_net1`` (:class:`ReducedNet1`): EventNetC with half the channels,
  Conv(3->16, (1,5)) -> Conv(16->32, (1,3)) -> LeakyReLU -> Conv(32->64, (1,1)) -> Linear;
  Grad-CAM layer ``conv3``, output ``(B, 64, L, M - 6)``.
* ``reduced_net2`` (:class:`ReducedNet2`): no third conv,
  Conv(3->32, (1,5)) -> Conv(32->64, (1,3)) -> LeakyReLU -> Linear;
  Grad-CAM layer ``conv2`` (its output before the LeakyReLU), ``(B, 64, L, M - 6)``.
* ``reduced_net3`` (:class:`ReducedNet3`): a single Conv(3->16, (1,5)) -> Linear, so the whole
  network is affine in its input; Grad-CAM layer ``conv1``, ``(B, 16, L, M - 4)``.

They are registered (:mod:`kinodyn.names.architectures`) with role ``reduced``: not for
:func:`kinodyn.learn.models.build_model`; use :func:`build_reduced`.
"""

from __future__ import annotations

import torch
from torch import nn

from kinodyn.names.architectures import architecture, names


def _check_sizes(name: str, n_features: int, block_size: int, n_classes: int,
                 width_loss: int) -> None:
    if block_size < width_loss + 1:
        raise ValueError(
            f"{name} needs block_size >= {width_loss + 1} (its kernels remove {width_loss} "
            f"columns), got block_size={block_size}"
        )
    if n_features < 1 or n_classes < 2:
        raise ValueError(
            f"{name} needs n_features >= 1 and n_classes >= 2, got n_features={n_features}, "
            f"n_classes={n_classes}"
        )


class ReducedNet1(nn.Module):
    """EventNetC with half the channels: Conv(1,5) 16 -> Conv(1,3) 32 -> LeakyReLU ->
    Conv(1,1) 64 -> Linear.

    Input ``(B, 3, L, M)``; Grad-CAM layer ``conv3`` output ``(B, 64, L, M - 6)``; logits
    ``(B, n_classes)``. No nonlinearity after ``conv1`` nor after ``conv3`` (as EventNetC).
    """

    width_loss = 6

    def __init__(self, n_features: int = 9, block_size: int = 10, n_classes: int = 2) -> None:
        super().__init__()
        _check_sizes(type(self).__name__, n_features, block_size, n_classes, self.width_loss)
        self.n_features = n_features
        self.block_size = block_size
        self.n_classes = n_classes
        self.conv1 = nn.Conv2d(3, 16, kernel_size=(1, 5))
        self.conv2 = nn.Conv2d(16, 32, kernel_size=(1, 3))
        self.activation = nn.LeakyReLU()
        self.conv3 = nn.Conv2d(32, 64, kernel_size=(1, 1))
        self.classifier = nn.Linear(64 * n_features * (block_size - self.width_loss), n_classes)

    @property
    def target_layer(self) -> nn.Module:
        """The Grad-CAM layer: ``conv3``, output ``(B, 64, L, M - 6)``."""
        return self.conv3

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """``images`` ``(B, 3, L, M)`` -> logits ``(B, n_classes)``."""
        features = self.conv3(self.activation(self.conv2(self.conv1(images))))
        return self.classifier(features.flatten(1))


class ReducedNet2(nn.Module):
    """EventNetC without its third conv: Conv(1,5) 32 -> Conv(1,3) 64 -> LeakyReLU -> Linear.

    Input ``(B, 3, L, M)``; Grad-CAM layer ``conv2`` output (before the LeakyReLU)
    ``(B, 64, L, M - 6)``; logits ``(B, n_classes)``.
    """

    width_loss = 6

    def __init__(self, n_features: int = 9, block_size: int = 10, n_classes: int = 2) -> None:
        super().__init__()
        _check_sizes(type(self).__name__, n_features, block_size, n_classes, self.width_loss)
        self.n_features = n_features
        self.block_size = block_size
        self.n_classes = n_classes
        self.conv1 = nn.Conv2d(3, 32, kernel_size=(1, 5))
        self.conv2 = nn.Conv2d(32, 64, kernel_size=(1, 3))
        self.activation = nn.LeakyReLU()
        self.classifier = nn.Linear(64 * n_features * (block_size - self.width_loss), n_classes)

    @property
    def target_layer(self) -> nn.Module:
        """The Grad-CAM layer: ``conv2``, output ``(B, 64, L, M - 6)`` (before the LeakyReLU)."""
        return self.conv2

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """``images`` ``(B, 3, L, M)`` -> logits ``(B, n_classes)``."""
        features = self.activation(self.conv2(self.conv1(images)))
        return self.classifier(features.flatten(1))


class ReducedNet3(nn.Module):
    """One Conv(1,5) of 16 channels -> Linear: an affine model of the image.

    Input ``(B, 3, L, M)``; Grad-CAM layer ``conv1`` output ``(B, 16, L, M - 4)``; logits
    ``(B, n_classes)``.
    """

    width_loss = 4

    def __init__(self, n_features: int = 9, block_size: int = 10, n_classes: int = 2) -> None:
        super().__init__()
        _check_sizes(type(self).__name__, n_features, block_size, n_classes, self.width_loss)
        self.n_features = n_features
        self.block_size = block_size
        self.n_classes = n_classes
        self.conv1 = nn.Conv2d(3, 16, kernel_size=(1, 5))
        self.classifier = nn.Linear(16 * n_features * (block_size - self.width_loss), n_classes)

    @property
    def target_layer(self) -> nn.Module:
        """The Grad-CAM layer: ``conv1``, output ``(B, 16, L, M - 4)``."""
        return self.conv1

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """``images`` ``(B, 3, L, M)`` -> logits ``(B, n_classes)``."""
        return self.classifier(self.conv1(images).flatten(1))


#: Name -> class of the reduced networks (all take ``(B, 3, L, M)`` images), as registered.
REDUCED_MODELS: dict[str, type[nn.Module]] = {
    name: architecture(name, "reduced").model_class() for name in names("reduced")}


def build_reduced(name: str, n_features: int, block_size: int, n_classes: int = 2) -> nn.Module:
    """A fresh reduced network by name (``reduced_net1``, ``reduced_net2``, ``reduced_net3``).

    Initialisation uses the global torch RNG (wrap in ``torch.random.fork_rng`` and seed it for
    a reproducible one, as :func:`kinodyn.learn.training.seeded_model` does).
    """
    return architecture(name, "reduced").model_class()(n_features, block_size, n_classes)
