"""Standard explanation metrics from kept libraries, not hand-written: the sparseness of a map
(Quantus ``Sparseness``, the Gini index of Chalasani et al. 2020), the Random Logit test
(Quantus ``RandomLogit``, Sixt et al. 2020: how similar the map of the predicted class is to the
map of the other class), the efficient model-parameter randomisation test (Quantus
``EfficientMPRT``, eMPRT of Hedström et al. 2023: the relative rise of the map's entropy when
every layer of the model is re-initialised), the infidelity of a map
(captum ``infidelity``, Yeh et al. 2019: how well the map, dotted with a perturbation,
predicts the change of the target logit) and its max-sensitivity (captum ``sensitivity_max``,
Yeh et al. 2019: the largest relative change of the map under a small input perturbation).

Why not more of Quantus 0.6.0 (docs/explanations.md): its pixel-flipping
curve loops in Python per sample (23 s for 256 samples of one method on this machine: the
benchmark's whole budget); ``return_auc_per_sample`` calls ``np.trapz``, gone from NumPy 2;
ROAD's ``noisy_linear_imputation`` indexes an ``(H * W)`` mask with ``(C * H * W)`` indices and
fails on 3-channel images. captum's infidelity, vectorised, takes the perturbation curve's
place; Quantus' ``MaxSensitivity`` loops per sample too (0.8 s for 16 samples of HiResCAM),
captum's ``sensitivity_max`` batches the perturbed inputs.
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import ModuleType
from typing import Any

import numpy as np
import torch
from captum.metrics import infidelity as captum_infidelity
from captum.metrics import sensitivity_max
from torch import nn

from kinodyn.learn.models import eval_mode

logger = logging.getLogger(__name__)

#: ``inputs (n, 3, L, M) -> (perturbation I, inputs - I)``, both ``(n, 3, L, M)``.
Perturbation = Callable[[torch.Tensor], tuple[torch.Tensor, torch.Tensor]]


def sparseness(maps: np.ndarray) -> float:
    """Mean Gini index of ``|map|`` over samples (Quantus ``Sparseness``, not normalised):
    ``maps`` ``(N, L, M)``, N >= 2 (Quantus refuses a batch of one); 0 for a uniform map,
    ``1 - 1/n`` for one non-zero cell of n."""
    quantus = _quantus()
    array = np.asarray(maps, dtype=np.float64)[:, None]
    scores = quantus.Sparseness(normalise=False, disable_warnings=True)(
        model=None, x_batch=np.zeros_like(array), y_batch=np.zeros(len(array)), a_batch=array,
        device="cpu", channel_first=True)
    return float(np.mean(scores))


#: ``(model, images (n, 3, L, M), targets (n,)) -> maps (n, L, M)``, numpy in and out (the
#: form Quantus calls an explanation function in; ``model`` may be a re-initialised copy).
ExplainFunction = Callable[[nn.Module, np.ndarray, np.ndarray], np.ndarray]


def _quantus() -> ModuleType:
    """The quantus module, imported late: slow to import, and only these metrics need it."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import quantus
    return quantus


@contextmanager
def _quiet_root_logger() -> Iterator[None]:
    """Silence INFO and below while Quantus runs (it logs its notices on the root logger)."""
    previous = logging.root.manager.disable
    logging.disable(logging.INFO)
    try:
        yield
    finally:
        logging.disable(previous)


def _channel_maps(explain: ExplainFunction) -> Callable[..., np.ndarray]:
    """``explain`` as Quantus calls it: keyword arguments, maps ``(n, 1, L, M)`` with a channel
    axis, each shifted so that its minimum is 0. Quantus refuses a batch whose maps are all
    negative (a re-initialised model's Grad-CAM can be); the two metrics below do not see the
    shift (Spearman's correlation ranks the cells; the entropy's equal-width bins span each
    map's own minimum to maximum)."""
    def explain_func(model: nn.Module, inputs: np.ndarray, targets: np.ndarray,
                     **_: Any) -> np.ndarray:
        maps = np.asarray(explain(model, inputs, np.asarray(targets)), dtype=np.float64)
        return (maps - maps.min(axis=(1, 2), keepdims=True))[:, None]

    return explain_func


def _quantus_scores(metric: Any, model: nn.Module, explain: ExplainFunction,
                    images: np.ndarray, targets: np.ndarray, softmax: bool) -> float | None:
    """The mean of ``metric``'s scores; None where Quantus refuses the maps (every map of a
    batch constant: the metric is undefined), with the reason logged."""
    wrapped = _channel_maps(explain)
    with eval_mode(model), _quiet_root_logger():
        maps = wrapped(model, images, targets)
        try:
            scores = metric(model=model, x_batch=images, y_batch=np.asarray(targets),
                            a_batch=maps, explain_func=wrapped, device="cpu",
                            channel_first=True, batch_size=len(images), softmax=softmax)
        except AssertionError as refusal:
            logger.warning("%s undefined: Quantus refuses the maps (%s)", metric.name, refusal)
            return None
    return float(np.mean(scores))


def random_logit(model: nn.Module, explain: ExplainFunction, images: np.ndarray,
                 targets: np.ndarray, n_classes: int, seed: int) -> float | None:
    """Mean Quantus ``RandomLogit`` score: per sample, the Spearman correlation between the
    map of ``targets`` ``(N,)`` and the map of a random other class (for two classes: the other
    one), ``images`` ``(N, 3, L, M)``. Lower is better: the map depends on the class explained;
    1 for a map blind to the class, -1 for a class-1 map that is the class-0 map negated;
    None when every map is constant."""
    quantus = _quantus()
    metric = quantus.RandomLogit(
        num_classes=n_classes, seed=seed, abs=False, normalise=False, disable_warnings=True,
        similarity_func=quantus.similarity_func.correlation_spearman)
    return _quantus_scores(metric, model, explain, images, targets, softmax=False)


def efficient_mprt(model: nn.Module, explain: ExplainFunction, images: np.ndarray,
                   targets: np.ndarray, seed: int, n_bins: int = 100) -> float | None:
    """Mean Quantus ``EfficientMPRT`` score: per sample, ``(H_r - H) / H``, the relative rise
    of the discrete entropy (``n_bins`` equal-width bins of the map's values) from the map of
    the trained model (``H``) to the map of the model with every layer re-initialised
    (``H_r``; Quantus re-initialises a copy, seeded with ``seed``). Higher is better: the map
    depends on what the model learned. ``images`` ``(N, 3, L, M)``, ``targets`` ``(N,)``;
    None when every map of either model is constant."""
    metric = _quantus().EfficientMPRT(
        seed=seed, abs=False, normalise=False, disable_warnings=True,
        complexity_func_kwargs={"n_bins": n_bins})
    # softmax: Quantus also takes the entropy of the model's outputs (not in the score),
    # which must be probabilities
    return _quantus_scores(metric, model, explain, images, targets, softmax=True)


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
