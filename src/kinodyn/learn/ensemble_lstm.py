"""Batched forward pass of K EventNetCLSTM members (see :mod:`kinodyn.learn.ensemble_forward`).

States are laid out ``(K, C, B, L, M)`` (channels before the batch), so that a gate
convolution, a (1, k) kernel with size-preserving padding, is one batched matrix product
``(K, G, C * k) @ (K, C * k, B * L * M)`` of the members' weights with the width patches of
``cat(x, h)``, whose result ``(K, G, B * L * M)`` splits into the four gates as contiguous
blocks; under bfloat16 autocast the product runs in bfloat16 like the network's ``conv2d``.
"""

from __future__ import annotations

from collections.abc import Callable

import torch
from torch.nn import functional

from kinodyn.learn.ensemble_forward import Parameters
from kinodyn.learn.models import EventNetCLSTM


class _WidthPatches(torch.autograd.Function):
    """``(K, C, B, L, M)`` -> the ``(K, B * L * M, C * k)`` patches of a (1, k) kernel with
    ``padding`` zero columns each side (channel-major, ``c * k + t``: a conv weight
    ``(G, C, 1, k)`` flattened). Its backward is ``F.fold`` (col2im): ``unfold``'s own backward
    took 20 ms a call here, adding the k shifted slices 3 ms each."""

    @staticmethod
    def forward(ctx, inputs: torch.Tensor, kernel: int, padding: int) -> torch.Tensor:
        ctx.kernel, ctx.padding, ctx.input_shape = kernel, padding, inputs.shape
        members, channels, batch, height, width = inputs.shape
        patches = functional.pad(inputs, (padding, padding)).unfold(-1, kernel, 1)
        return patches.permute(0, 2, 3, 4, 1, 5).reshape(members, batch * height * width,
                                                         channels * kernel)

    @staticmethod
    def backward(ctx, grad: torch.Tensor):  # type: ignore[override]
        members, channels, batch, height, width = ctx.input_shape
        kernel, padding = ctx.kernel, ctx.padding
        columns = (grad.reshape(members * batch, height * width, channels * kernel)
                   .transpose(1, 2).contiguous())  # (K B, C k, L M), as F.unfold gives them
        images = functional.fold(columns, (height, width), (1, kernel), padding=(0, padding))
        return (images.view(members, batch, channels, height, width).transpose(1, 2), None,
                None)


def _gates(weight: torch.Tensor, bias: torch.Tensor, inputs: torch.Tensor,
           padding: int) -> torch.Tensor:
    """The gate convolution of ``inputs`` ``(K, C', B, L, M)`` with ``weight``
    ``(K, G, C', 1, k)`` and ``bias`` ``(K, G)``: ``(K, G, B * L * M)``."""
    members, n_gates = weight.shape[:2]
    patches = _WidthPatches.apply(inputs, weight.shape[-1], padding)
    return torch.baddbmm(bias.unsqueeze(2), weight.reshape(members, n_gates, -1),
                         patches.transpose(1, 2))


def _cell(p: Parameters, layer: int, x: torch.Tensor, hidden_channels: int, padding: int,
          state: tuple[torch.Tensor, torch.Tensor] | None) -> tuple[torch.Tensor, torch.Tensor]:
    """One ConvLSTM step of every member (:class:`kinodyn.learn.models.ConvLSTMCell`): ``x``
    ``(K, C_in, B, L, M)``, state and result (h, c) ``(K, C_hidden, B * L * M)``."""
    weight, bias = p[f"cells.{layer}.gates.weight"], p[f"cells.{layer}.gates.bias"]
    n, shape = hidden_channels, x.shape
    if state is None:  # zero state: the input channels of gates i, o, g (ConvLSTMCell.first_step)
        rows = torch.cat([torch.arange(0, n), torch.arange(2 * n, 4 * n)]).to(x.device)
        weight = weight.index_select(1, rows).split([shape[1], weight.shape[2] - shape[1]],
                                                    dim=2)[0]
        sigmoids, candidate = _gates(weight, bias.index_select(1, rows), x,
                                     padding).split([2 * n, n], dim=1)
        input_gate, output_gate = torch.sigmoid(sigmoids).split(n, dim=1)
        cell = input_gate * torch.tanh(candidate)
        return output_gate * torch.tanh(cell), cell
    hidden, cell = state
    inputs = torch.cat([x.to(hidden.dtype), hidden.view(shape[0], n, *shape[2:])], dim=1)
    sigmoids, candidate = _gates(weight, bias, inputs, padding).split([3 * n, n], dim=1)
    input_gate, forget_gate, output_gate = torch.sigmoid(sigmoids).split(n, dim=1)
    cell = forget_gate * cell + input_gate * torch.tanh(candidate)
    return output_gate * torch.tanh(cell), cell


def eventnet_clstm_forward(n_layers: int, hidden_channels: int,
                           padding: int) -> Callable[[Parameters, torch.Tensor], torch.Tensor]:
    """The batched forward of EventNetCLSTM members of this shape: ``(params, x)`` with ``x``
    ``(K, B, T, 3, L, M)`` (oldest image first) -> logits ``(K, B, n_classes)``."""

    def forward(p: Parameters, x: torch.Tensor) -> torch.Tensor:
        members, batch, steps = x.shape[:3]
        states: list[tuple[torch.Tensor, torch.Tensor] | None] = [None] * n_layers
        for step in range(steps):
            layer_input = x[:, :, step].transpose(1, 2)  # (K, 3, B, L, M)
            for layer in range(n_layers):
                states[layer] = _cell(p, layer, layer_input, hidden_channels, padding,
                                      states[layer])
                hidden = states[layer][0]  # type: ignore[index]
                layer_input = hidden.view(members, hidden_channels, batch, *x.shape[-2:])
        # the classifier reads each sample's (C_hidden, L, M), channel-major
        features = layer_input.transpose(1, 2).reshape(members, batch, -1)
        return torch.baddbmm(p["classifier.bias"].unsqueeze(1), features,
                             p["classifier.weight"].transpose(1, 2))

    return forward


def batched_forward_of(model: torch.nn.Module
                       ) -> Callable[[Parameters, torch.Tensor], torch.Tensor] | None:
    """The batched forward of ``model``'s shape if it is an EventNetCLSTM, else None."""
    if not isinstance(model, EventNetCLSTM):
        return None
    paddings = {cell.gates.padding for cell in model.cells}
    kernels = {cell.gates.kernel_size for cell in model.cells}
    if len(paddings) != 1 or len(kernels) != 1 or next(iter(kernels))[0] != 1:
        return None
    padding = next(iter(paddings))
    return eventnet_clstm_forward(len(model.cells), model.hidden_channels, int(padding[1]))
