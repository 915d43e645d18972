"""Batched forward pass of K EventNetCLSTM members (see :mod:`kinodyn.learn.ensemble_forward`).

States are kept channels-last, ``(K, B, L, M, C)``, so each gate convolution (a (1, 5) kernel,
size-preserving padding) is a width unfold of ``cat(x, h)`` into ``(K, B * L * M, C' * 5)``
patches and one batched matrix product with the members' ``(K, 4 C_hidden, C' * 5)`` weights;
under bfloat16 autocast that product runs in bfloat16 like the network's ``conv2d``.
"""

from __future__ import annotations

import torch
from torch.nn import functional

from kinodyn.learn.ensemble_forward import Parameters
from kinodyn.learn.models import EventNetCLSTM


def _gate_products(weight: torch.Tensor, bias: torch.Tensor, inputs: torch.Tensor,
                   padding: int) -> torch.Tensor:
    """The gate convolution of channels-last ``inputs`` ``(K, B, L, M, C')`` with ``weight``
    ``(K, G, C', 1, k)`` and ``bias`` ``(K, G)``: ``(K, B, L, M, G)`` float32.

    The patches are the ``k`` shifted copies of ``inputs`` concatenated tap-major (a ``cat``,
    whose backward is cheap, where ``unfold``'s took 20 ms a step), the weight permuted to
    match.
    """
    members, batch, height, width, channels = inputs.shape
    kernel = weight.shape[-1]
    padded = functional.pad(inputs, (0, 0, padding, padding))
    patches = torch.cat([padded[:, :, :, tap : tap + width] for tap in range(kernel)], dim=-1)
    taps_major = weight.flatten(2, 3).transpose(2, 3).reshape(members, weight.shape[1], -1)
    gates = torch.baddbmm(bias.unsqueeze(1), patches.view(members, -1, channels * kernel),
                          taps_major.transpose(1, 2))
    return gates.float().view(members, batch, height, width, -1)


def _cell(p: Parameters, layer: int, x: torch.Tensor, hidden_channels: int, padding: int,
          state: tuple[torch.Tensor, torch.Tensor] | None) -> tuple[torch.Tensor, torch.Tensor]:
    """One ConvLSTM step of every member (:class:`kinodyn.learn.models.ConvLSTMCell`); the
    gates' nonlinearities in float32."""
    weight, bias = p[f"cells.{layer}.gates.weight"], p[f"cells.{layer}.gates.bias"]
    n = hidden_channels
    if state is None:  # zero state: the input channels of gates i, o, g (ConvLSTMCell.first_step)
        rows = torch.cat([torch.arange(0, n), torch.arange(2 * n, 4 * n)]).to(x.device)
        gates = _gate_products(weight[:, rows, : x.shape[-1]], bias[:, rows], x, padding)
        sigmoids, candidate = torch.sigmoid(gates[..., : 2 * n]), torch.tanh(gates[..., 2 * n :])
        cell = sigmoids[..., :n] * candidate
        return sigmoids[..., n:] * torch.tanh(cell), cell
    hidden, cell = state
    gates = _gate_products(weight, bias, torch.cat([x, hidden.to(x.dtype)], dim=-1), padding)
    sigmoids, candidate = torch.sigmoid(gates[..., : 3 * n]), torch.tanh(gates[..., 3 * n :])
    cell = sigmoids[..., n : 2 * n] * cell + sigmoids[..., :n] * candidate
    return sigmoids[..., 2 * n :] * torch.tanh(cell), cell


def eventnet_clstm_forward(n_layers: int, hidden_channels: int, padding: int):
    """The batched forward of EventNetCLSTM members of this shape: ``(params, x)`` with ``x``
    ``(K, B, T, 3, L, M)`` (oldest image first) -> logits ``(K, B, n_classes)``."""

    def forward(p: Parameters, x: torch.Tensor) -> torch.Tensor:
        members, batch, steps = x.shape[:3]
        frames = x.permute(0, 1, 2, 4, 5, 3)  # (K, B, T, L, M, 3) channels last
        states: list[tuple[torch.Tensor, torch.Tensor] | None] = [None] * n_layers
        layer_input = frames[:, :, 0]
        for step in range(steps):
            layer_input = frames[:, :, step]
            for layer in range(n_layers):
                states[layer] = _cell(p, layer, layer_input, hidden_channels, padding,
                                      states[layer])
                layer_input = states[layer][0]
        weight, bias = p["classifier.weight"], p["classifier.bias"]  # (K, C, H * L * M)
        n_classes = weight.shape[1]
        # the classifier reads (H, L, M) channel-major; the state is (L, M, H)
        weight = (weight.view(members, n_classes, hidden_channels, -1).transpose(2, 3)
                  .reshape(members, n_classes, -1))
        return torch.baddbmm(bias.unsqueeze(1), layer_input.reshape(members, batch, -1),
                             weight.transpose(1, 2))

    return forward


def batched_forward_of(model: torch.nn.Module):
    """The batched forward of ``model``'s shape if it is an EventNetCLSTM, else None."""
    if not isinstance(model, EventNetCLSTM):
        return None
    paddings = {cell.gates.padding for cell in model.cells}
    kernels = {cell.gates.kernel_size for cell in model.cells}
    if len(paddings) != 1 or len(kernels) != 1 or next(iter(kernels))[0] != 1:
        return None
    padding = next(iter(paddings))
    return eventnet_clstm_forward(len(model.cells), model.hidden_channels, int(padding[1]))
