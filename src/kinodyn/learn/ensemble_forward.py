"""Batched forward passes of K same-shaped networks whose parameters are stacked on a member axis.

Each function takes the members' parameters as ``{name: (K, *shape)}`` (the names and shapes of
the network's own ``state_dict``) and inputs ``(K, B, ...)``, and returns logits
``(K, B, n_classes)``: member k's logits are its network's logits of its own batch ``x[k]``
(the same function; only the float rounding differs).
"""

from __future__ import annotations

import functools

import torch
from torch.nn import functional

from kinodyn.learn.models import EVENTNET_C_WIDTH_LOSS

Parameters = dict[str, torch.Tensor]

#: Width of conv2 . conv1 seen as one convolution: (5 - 1) + (3 - 1) + 1.
_C_FUSED_KERNEL = EVENTNET_C_WIDTH_LOSS + 1


@functools.cache
def _shift_index(out_channels: int, in_channels: int, k1: int, k2: int) -> torch.Tensor:
    """Gather index building, from conv1's ``[weight (a, c, i) flattened, bias (a), 0]`` row,
    the ``(a * k2 + j, c * (k1 + k2 - 1) + t)`` matrix of ``w1[a, c, t - j]`` (0 outside the
    kernel) with one more column, ``b1[a]`` (``out_channels`` is conv1's, ``a``)."""
    width = k1 + k2 - 1
    zero = out_channels * in_channels * k1 + out_channels
    index = torch.full((out_channels, k2, in_channels * width + 1), zero, dtype=torch.int64)
    for a in range(out_channels):
        for j in range(k2):
            for c in range(in_channels):
                for i in range(k1):
                    index[a, j, c * width + i + j] = (a * in_channels + c) * k1 + i
            index[a, j, -1] = out_channels * in_channels * k1 + a
    return index.reshape(-1)


def _fused_first_layers(p: Parameters) -> tuple[torch.Tensor, torch.Tensor]:
    """conv2 . conv1 as one (1, 7) convolution: weight ``(K, 64, 3 * 7)``, bias ``(K, 64)``.

    EventNetC has no nonlinearity between conv1 and conv2 (docs/pipeline.md), so the two are one
    linear map: ``W[o, c, t] = sum_{a, j + i = t} w2[o, a, j] w1[a, c, i]`` and
    ``b = b2 + sum_{a, j} w2[o, a, j] b1[a]``: one gather of conv1's parameters into the shifted
    ``(a * 3 + j, c * 7 + t | bias)`` matrix and one batched product with conv2's weight
    ``(o, a * 3 + j)``. Autograd gives each layer its own gradient.
    """
    w1, b1, w2 = p["conv1.weight"], p["conv1.bias"], p["conv2.weight"]
    members, mid_channels, in_channels, _, k1 = w1.shape
    out_channels, k2 = w2.shape[1], w2.shape[-1]
    row = torch.cat([w1.reshape(members, -1), b1, b1.new_zeros(members, 1)], dim=1)
    index = _shift_index(mid_channels, in_channels, k1, k2).to(row.device)
    shifted = row[:, index].view(members, mid_channels * k2, -1)
    fused = torch.bmm(w2.reshape(members, out_channels, mid_channels * k2), shifted)
    return fused[:, :, :-1], p["conv2.bias"] + fused[:, :, -1]


def _fused_head(p: Parameters, positions: int) -> tuple[torch.Tensor, torch.Tensor]:
    """classifier . conv3 as one linear map of the LeakyReLU output laid out ``(L, W, 64)``:
    weight ``(K, n_classes, L * W * 64)``, bias ``(K, n_classes)``.

    conv3 is a (1, 1) convolution with no nonlinearity after it, so
    ``WH[o, p, a] = sum_j wc[o, j, p] w3[j, a]`` (``p`` the position ``l * W + w``, ``j`` conv3's
    128 channels in the classifier's channel-major flattening) and
    ``bH = bc + sum_{j, p} wc[o, j, p] b3[j]``.
    """
    w3, b3 = p["conv3.weight"].flatten(2), p["conv3.bias"]  # (K, 128, 64), (K, 128)
    wc, bc = p["classifier.weight"], p["classifier.bias"]  # (K, C, 128 * P), (K, C)
    members, n_classes = wc.shape[:2]
    wc = wc.reshape(members, n_classes, w3.shape[1], positions)
    weight = torch.einsum("kcjp,kja->kcpa", wc, w3).reshape(members, n_classes, -1)
    bias = bc + torch.einsum("kcjp,kj->kc", wc, b3)
    return weight, bias


def eventnet_c_features(p: Parameters, x: torch.Tensor) -> torch.Tensor:
    """LeakyReLU(conv2(conv1(x))) of each member, ``(K, B, L, M - 6, 64)`` channels last.

    ``x`` ``(K, B, 3, L, M)``: a width unfold into ``(K, B * L * (M - 6), 3 * 7)`` patches and
    one batched matrix product with the fused (1, 7) kernel.
    """
    members, batch, channels, height, width = x.shape
    out_width = width - _C_FUSED_KERNEL + 1
    patches = (x.unfold(-1, _C_FUSED_KERNEL, 1).permute(0, 1, 3, 4, 2, 5)
               .reshape(members, batch * height * out_width, channels * _C_FUSED_KERNEL))
    weight, bias = _fused_first_layers(p)
    hidden = torch.baddbmm(bias.unsqueeze(1), patches, weight.transpose(1, 2))
    return functional.leaky_relu(hidden).reshape(members, batch, height, out_width, -1)


def eventnet_c_logits(p: Parameters, x: torch.Tensor) -> torch.Tensor:
    """Logits ``(K, B, n_classes)`` of K EventNetC members; ``x`` ``(K, B, 3, L, M)``.

    About a tenth of the arithmetic of the layer-by-layer network (conv2 . conv1 and
    classifier . conv3 fused, see above); the Grad-CAM layer's activations are not formed.
    """
    features = eventnet_c_features(p, x)
    members, batch, height, out_width, _ = features.shape
    weight, bias = _fused_head(p, height * out_width)
    return torch.baddbmm(bias.unsqueeze(1), features.reshape(members, batch, -1),
                         weight.transpose(1, 2))
