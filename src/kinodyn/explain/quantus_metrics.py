"""Standard explanation metrics from kept libraries, not hand-written: the sparseness of a map
(Quantus ``Sparseness``, the Gini index of Chalasani et al. 2020), the infidelity of a map
(captum ``infidelity``, Yeh et al. 2019: how well the map, dotted with a perturbation,
predicts the change of the target logit) and its max-sensitivity (captum ``sensitivity_max``,
Yeh et al. 2019: the largest relative change of the map under a small input perturbation).

Why not more of Quantus 0.6.0 (README, "Which explanation to believe"): its pixel-flipping
curve loops in Python per sample (23 s for 256 samples of one method on this machine: the
benchmark's whole budget); ``return_auc_per_sample`` calls ``np.trapz``, gone from NumPy 2;
ROAD's ``noisy_linear_imputation`` indexes an ``(H * W)`` mask with ``(C * H * W)`` indices and
fails on 3-channel images. captum's infidelity, vectorised, takes the perturbation curve's
place; Quantus' ``MaxSensitivity`` loops per sample too (0.8 s for 16 samples of HiResCAM),
captum's ``sensitivity_max`` batches the perturbed inputs.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np
import torch
from captum.metrics import infidelity as captum_infidelity
from captum.metrics import sensitivity_max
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


def max_sensitivity(explain: Callable[[torch.Tensor], torch.Tensor], images: torch.Tensor,
                    perturb: Callable[[torch.Tensor], torch.Tensor],
                    n_perturb_samples: int = 4) -> float:
    """Mean over samples of captum's ``max ||e(x + d) - e(x)|| / ||e(x)||`` (Frobenius norms)
    over ``n_perturb_samples`` perturbations ``x + d = perturb(x)``; ``explain`` maps
    ``(n, 3, L, M)`` images to ``(n, L, M)`` maps. Lower: a steadier explanation."""

    def explanation(inputs: tuple[torch.Tensor, ...] | torch.Tensor) -> tuple[torch.Tensor]:
        # captum iterates over what the first call returns: a tuple, as its attribute() gives
        return (explain(inputs[0] if isinstance(inputs, tuple) else inputs),)

    def perturbed(inputs: torch.Tensor, _radius: float) -> torch.Tensor:
        return perturb(inputs)

    values = sensitivity_max(explanation, images, perturb_func=perturbed,
                             n_perturb_samples=n_perturb_samples)
    return float(values.mean())


def uniform_noise(radius: float, seed: int) -> Callable[[torch.Tensor], torch.Tensor]:
    """``x + d``, ``d`` uniform in [-radius, radius] per element, from a generator seeded with
    ``seed``."""
    generator = torch.Generator().manual_seed(seed)

    def perturb(inputs: torch.Tensor) -> torch.Tensor:
        noise = torch.rand(inputs.shape, generator=generator) * (2 * radius) - radius
        return inputs + noise

    return perturb
