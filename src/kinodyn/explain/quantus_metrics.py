"""Standard explanation metrics from kept libraries, not hand-written: the sparseness of a map
(Quantus ``Sparseness``, the Gini index of Chalasani et al. 2020) and the infidelity of a map
(captum ``infidelity``, Yeh et al. 2019: how well the map, dotted with a perturbation,
predicts the change of the target logit).

Why not more of Quantus 0.6.0 (README, "Which explanation to believe"): its pixel-flipping
curve loops in Python per sample (23 s for 256 samples of one method on this machine: the
benchmark's whole budget); ``return_auc_per_sample`` calls ``np.trapz``, gone from NumPy 2;
ROAD's ``noisy_linear_imputation`` indexes an ``(H * W)`` mask with ``(C * H * W)`` indices and
fails on 3-channel images. captum's infidelity, vectorised, takes the perturbation curve's
place.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np
import torch
from captum.metrics import infidelity as captum_infidelity
from torch import nn

from kinodyn.learn.models import eval_mode

#: ``inputs (n, 3, L, M) -> (perturbation I, inputs - I)``, both ``(n, 3, L, M)``.
Perturbation = Callable[[torch.Tensor], tuple[torch.Tensor, torch.Tensor]]


def sparseness(maps: np.ndarray) -> float:
    """Mean Gini index of ``|map|`` over samples (Quantus ``Sparseness``, not normalised):
    ``maps`` ``(N, L, M)``, N >= 2 (Quantus refuses a batch of one); 0 for a uniform map,
    ``1 - 1/n`` for one non-zero cell of n."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import quantus  # late: slow to import, and only this function needs it
    array = np.asarray(maps, dtype=np.float64)[:, None]
    scores = quantus.Sparseness(normalise=False, disable_warnings=True)(
        model=None, x_batch=np.zeros_like(array), y_batch=np.zeros(len(array)), a_batch=array,
        device="cpu", channel_first=True)
    return float(np.mean(scores))


def cell_noise(std: float, seed: int) -> Perturbation:
    """Gaussian noise of ``std`` per cell, the same on the cell's 3 channels (the maps are per
    cell), drawn from a generator seeded with ``seed``."""
    generator = torch.Generator().manual_seed(seed)

    def perturb(inputs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        noise = torch.randn(len(inputs), 1, *inputs.shape[-2:], generator=generator) * std
        noise = noise.expand_as(inputs)
        return noise, inputs - noise

    return perturb


def infidelity(model: nn.Module, images: torch.Tensor, targets: np.ndarray, maps: np.ndarray,
               perturb: Perturbation, n_perturb_samples: int = 8,
               normalize: bool = True) -> float:
    """Mean captum infidelity ``E[(I . a - (f(x) - f(x - I)))^2]`` of the target logit, the
    map ``(N, L, M)`` shared by the 3 channels of ``images`` ``(N, 3, L, M)``. ``normalize``
    rescales the map by its best factor first (so the map's scale does not count; an all-zero
    map gets factor 0 and predicts no change); lower is more faithful. The model's mode is
    restored."""
    attributions = torch.from_numpy(np.asarray(maps, dtype=np.float32))[:, None]
    attributions = attributions.expand_as(images).contiguous()
    with eval_mode(model):
        values = captum_infidelity(model, perturb, images, attributions,
                                   target=torch.as_tensor(targets, dtype=torch.long),
                                   n_perturb_samples=n_perturb_samples, normalize=normalize)
    return float(values.mean())
