"""The paper's networks: the convolutional EventNetC and the recurrent EventNetCLSTM.

Images are ``(B, 3, L, M)``: 3 colour channels, ``L`` features (rows), ``M`` timesteps
(``block_size`` columns). Both networks return raw logits ``(B, n_classes)``.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import torch
from torch import nn
from torch.nn import functional

from kinodyn.names.architectures import InputKind, architecture

ModelInputKind = InputKind


@contextlib.contextmanager
def eval_mode(model: nn.Module) -> Iterator[None]:
    """``model`` in eval mode inside the block; its previous train/eval mode restored after."""
    was_training = model.training
    model.eval()
    try:
        yield
    finally:
        model.train(was_training)


#: Width lost by EventNetC's unpadded convolutions: (5 - 1) + (3 - 1) + (1 - 1).
EVENTNET_C_WIDTH_LOSS = 6


class EventNetC(nn.Module):
    """Conv(1,5) -> Conv(1,3) -> LeakyReLU -> Conv(1,1) -> Linear, stride 1, no padding.

    Input ``(B, 3, n_features, block_size)``; the last conv layer's output, the Grad-CAM layer,
    is ``(B, 128, n_features, block_size - 6)``; output logits ``(B, n_classes)``.
    There is no nonlinearity after ``conv1`` nor after ``conv3`` (as in the paper).
    """

    def __init__(self, n_features: int = 9, block_size: int = 10, n_classes: int = 2) -> None:
        super().__init__()
        if block_size < EVENTNET_C_WIDTH_LOSS + 1:
            raise ValueError(
                f"EventNetC needs block_size >= {EVENTNET_C_WIDTH_LOSS + 1} (its (1,5) and (1,3) "
                f"kernels remove {EVENTNET_C_WIDTH_LOSS} columns), got block_size={block_size}"
            )
        if n_features < 1 or n_classes < 2:
            raise ValueError(
                f"EventNetC needs n_features >= 1 and n_classes >= 2, got "
                f"n_features={n_features}, n_classes={n_classes}"
            )
        self.n_features = n_features
        self.block_size = block_size
        self.n_classes = n_classes
        self.conv1 = nn.Conv2d(3, 32, kernel_size=(1, 5))
        self.conv2 = nn.Conv2d(32, 64, kernel_size=(1, 3))
        self.activation = nn.LeakyReLU()
        self.conv3 = nn.Conv2d(64, 128, kernel_size=(1, 1))
        self.classifier = nn.Linear(
            128 * n_features * (block_size - EVENTNET_C_WIDTH_LOSS), n_classes
        )

    @property
    def target_layer(self) -> nn.Module:
        """The Grad-CAM layer: ``conv3``, output ``(B, 128, L, M - 6)``."""
        return self.conv3

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """``images`` ``(B, 3, L, M)`` -> logits ``(B, n_classes)``."""
        features = self.conv3(self.activation(self.conv2(self.conv1(images))))
        return self.classifier(features.flatten(1))


class ConvLSTMCell(nn.Module):
    """One ConvLSTM step: gates i, f, o, g from a single conv over ``cat(x, h)``.

    ``x`` ``(B, C_in, L, M)``, state ``h``, ``c`` ``(B, C_hidden, L, M)``; the padding must keep
    the spatial size (e.g. kernel (1, 5) with padding (0, 2)).
    """

    def __init__(
        self,
        in_channels: int,
        hidden_channels: int,
        kernel: tuple[int, int] = (1, 5),
        padding: tuple[int, int] = (0, 2),
    ) -> None:
        super().__init__()
        if any(k != 2 * p + 1 for k, p in zip(kernel, padding, strict=True)):
            raise ValueError(
                f"ConvLSTMCell needs a size-preserving padding (kernel = 2 * padding + 1), got "
                f"kernel={kernel}, padding={padding}"
            )
        self.in_channels = in_channels
        self.hidden_channels = hidden_channels
        self.gates = nn.Conv2d(
            in_channels + hidden_channels, 4 * hidden_channels, kernel_size=kernel, padding=padding
        )

    def zero_state(self, reference: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Zero ``(h, c)``, each ``(B, C_hidden, L, M)``, for ``reference`` ``(B, C, L, M)``."""
        batch, _, height, width = reference.shape
        hidden = reference.new_zeros(batch, self.hidden_channels, height, width)
        return hidden, torch.zeros_like(hidden)

    def first_step(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """:meth:`forward` from the zero state: ``x`` ``(B, C_in, L, M)`` -> (h, c).

        With ``h = c = 0`` the hidden-state half of the gate convolution and the forget gate
        contribute nothing, so only the input channels' weights of gates i, o, g are applied:
        the same function, about a third of the first step's arithmetic.
        """
        hidden_channels = self.hidden_channels
        weight = self.gates.weight[:, : self.in_channels]
        bias = self.gates.bias
        assert bias is not None
        rows = torch.cat([torch.arange(0, hidden_channels),
                          torch.arange(2 * hidden_channels, 4 * hidden_channels)])
        input_gate, output_gate, candidate = torch.chunk(
            functional.conv2d(x, weight[rows], bias[rows], padding=self.gates.padding), 3, dim=1
        )
        cell = torch.sigmoid(input_gate) * torch.tanh(candidate)
        hidden = torch.sigmoid(output_gate) * torch.tanh(cell)
        return hidden, cell

    def forward(
        self, x: torch.Tensor, state: tuple[torch.Tensor, torch.Tensor] | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """``x`` ``(B, C_in, L, M)`` and state (h, c) -> new (h, c), ``(B, C_hidden, L, M)``.

        ``state=None`` is the zero state (see :meth:`first_step`).
        """
        if state is None:
            return self.first_step(x)
        hidden, cell = state
        input_gate, forget_gate, output_gate, candidate = torch.chunk(
            self.gates(torch.cat([x, hidden], dim=1)), 4, dim=1
        )
        cell = torch.sigmoid(forget_gate) * cell + torch.sigmoid(input_gate) * torch.tanh(candidate)
        hidden = torch.sigmoid(output_gate) * torch.tanh(cell)
        return hidden, cell


class EventNetCLSTM(nn.Module):
    """Stacked ConvLSTM over the T most recent images of a trial, then a linear classifier.

    Input ``(B, T, 3, n_features, block_size)``, oldest image first; zero initial state; the
    classifier reads the last layer's hidden state at the last timestep,
    ``(B, hidden_channels, L, M)`` flattened; output logits ``(B, n_classes)``.
    """

    def __init__(
        self,
        n_features: int = 9,
        block_size: int = 10,
        n_classes: int = 2,
        hidden_channels: int = 32,
        n_layers: int = 3,
        kernel: tuple[int, int] = (1, 5),
        padding: tuple[int, int] = (0, 2),
    ) -> None:
        super().__init__()
        if n_layers < 1 or n_features < 1 or block_size < 1 or n_classes < 2:
            raise ValueError(
                f"EventNetCLSTM needs n_layers, n_features, block_size >= 1 and n_classes >= 2, "
                f"got n_layers={n_layers}, n_features={n_features}, block_size={block_size}, "
                f"n_classes={n_classes}"
            )
        self.n_features = n_features
        self.block_size = block_size
        self.n_classes = n_classes
        self.hidden_channels = hidden_channels
        self.cells = nn.ModuleList(
            ConvLSTMCell(3 if layer == 0 else hidden_channels, hidden_channels, kernel, padding)
            for layer in range(n_layers)
        )
        self.classifier = nn.Linear(hidden_channels * n_features * block_size, n_classes)

    def forward_with_hidden(
        self, sequences: torch.Tensor
    ) -> tuple[torch.Tensor, list[torch.Tensor]]:
        """``sequences`` ``(B, T, 3, L, M)`` -> (logits ``(B, n_classes)``, last-layer hidden).

        The hidden states are the last ConvLSTM layer's ``h_t``, one ``(B, C_hidden, L, M)``
        tensor per timestep, oldest first. They are the very tensors the rest of the graph uses,
        so ``torch.autograd.grad(score, hidden)`` gives d score / d h_t through every later
        timestep (stack them for a ``(B, T, C_hidden, L, M)`` view).
        """
        if sequences.dim() != 5:
            raise ValueError(
                f"EventNetCLSTM expects (B, T, 3, L, M) sequences, got shape "
                f"{tuple(sequences.shape)}"
            )
        states: list[tuple[torch.Tensor, torch.Tensor] | None] = [None] * len(self.cells)
        last_hidden: list[torch.Tensor] = []
        for step in range(sequences.shape[1]):
            layer_input = sequences[:, step]
            for layer, cell in enumerate(self.cells):
                states[layer] = cell(layer_input, states[layer])
                layer_input = states[layer][0]
            last_hidden.append(layer_input)
        return self.classifier(last_hidden[-1].flatten(1)), last_hidden

    def forward(self, sequences: torch.Tensor) -> torch.Tensor:
        """``sequences`` ``(B, T, 3, L, M)`` -> logits ``(B, n_classes)``."""
        return self.forward_with_hidden(sequences)[0]


def build_model(name: str, n_features: int, block_size: int, n_classes: int = 2) -> nn.Module:
    """A fresh, randomly initialised network by name (``eventnet_c`` or ``eventnet_clstm``).

    Initialisation uses the global torch RNG; see :func:`kinodyn.learn.training.seeded_model` for a
    seeded one.
    """
    return architecture(name, "model").model_class()(n_features, block_size, n_classes)


def model_input_kind(name: str) -> ModelInputKind:
    """``"image"`` for a ``(B, 3, L, M)`` network, ``"sequence"`` for ``(B, T, 3, L, M)``."""
    return architecture(name, "model").input_kind
