"""The standard metrics of the ground-truth benchmark (docs/pipeline.md item 18), from kept
libraries (:mod:`kinodyn.explain.quantus_metrics`): not scored against the truth (they measure
how a map relates to the model, not to the known cause), reported and discussed beside the
verdict."""

from __future__ import annotations

import numpy as np
import torch

from kinodyn.explain.groundtruth import method_maps
from kinodyn.explain.quantus_metrics import (
    cell_noise,
    efficient_mprt,
    infidelity,
    max_sensitivity,
    random_logit,
    sparseness,
    uniform_noise,
)
from kinodyn.learn.training import predict_logits
from kinodyn.pipeline.params import ExplainBenchmarkParams

#: Perturbations per sample of max-sensitivity (each costs one explanation of the samples).
SENSITIVITY_PERTURBATIONS = 4


def method_standard_metrics(model: torch.nn.Module, images: torch.Tensor,
                            predicted: np.ndarray, maps: np.ndarray, method: str,
                            neutral: torch.Tensor, settings: ExplainBenchmarkParams,
                            seed: int) -> dict[str, float]:
    """Quantus' sparseness of the maps ``(n, L, M)`` of ``images`` ``(n, 3, L, M)``, Random
    Logit (lower: the map depends on the class explained) and eMPRT (higher: the map depends
    on the learned weights), captum's infidelity of the predicted class's logit under Gaussian
    noise of 0.1 per cell (lower: more faithful) and captum's max-sensitivity under uniform
    noise of 0.02 per element (lower: steadier)."""
    rng = np.random.default_rng(seed)

    def explain(x: torch.Tensor) -> torch.Tensor:
        return torch.from_numpy(method_maps(model, x, [method], neutral, settings.ig_steps,
                                            rng)[method])

    def explain_class(candidate: torch.nn.Module, inputs: np.ndarray,
                      targets: np.ndarray) -> np.ndarray:
        return method_maps(candidate, torch.as_tensor(inputs), [method], neutral,
                           settings.ig_steps, rng, torch.as_tensor(targets))[method]

    array = images.numpy()
    return {"sparseness": sparseness(maps),
            "random_logit": random_logit(model, explain_class, array, predicted, 2, seed),
            "emprt": efficient_mprt(model, explain_class, array, predicted, seed),
            "infidelity": infidelity(model, images, predicted, maps, cell_noise(0.1, seed)),
            "max_sensitivity": max_sensitivity(explain, images, uniform_noise(0.02, seed),
                                               SENSITIVITY_PERTURBATIONS)}


def standard_metrics(model: torch.nn.Module, images: torch.Tensor,
                     maps: dict[str, np.ndarray], neutral: torch.Tensor,
                     settings: ExplainBenchmarkParams, seed: int) -> dict[str, dict[str, float]]:
    """Every method's standard metrics on ``images`` ``(n, 3, L, M)``, the first ``n`` of the
    samples ``maps`` (``(N, L, M)`` each, N >= n) explain."""
    predicted = predict_logits(model, images).argmax(1).numpy()
    return {m: method_standard_metrics(model, images, predicted, v[: len(images)], m, neutral,
                                       settings, seed) for m, v in maps.items()}
