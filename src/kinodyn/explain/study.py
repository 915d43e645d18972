"""The trust stage's study of one dataset: can the Grad-CAM explanations be trusted?

For each analysed model, at every seed it is trained with: sanity checks (cascading parameter
randomisation, a label-randomised retrain), a second opinion (Integrated Gradients and row
occlusion via captum, per feature row), and the deletion test for every method, with each
explained sample's trial, block, top row per method and deletion drops, so that the report can
give every statement as a seed mean with a trial-level interval. The model reduction study
(ReducedNet1-3 trained on the same split as the reference's first seed) is scored and explained
beside it. All numbers go to one JSON document that the aggregate stage turns into report
sections.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

from kinodyn.evaluation import NO_FEATURE, f1_per_class, feature_utilisation
from kinodyn.explain.attributions import (
    gradcam_rows,
    hirescam_rows,
    integrated_gradients_rows,
    neutral_image,
    occlusion_rows,
)
from kinodyn.explain.deletion import deletion_test
from kinodyn.explain.gradcam import grad_cam
from kinodyn.explain.maps import display_maps, expected_identity, load_model
from kinodyn.explain.rows import compare_methods, top_feature_shares
from kinodyn.explain.sanity import (
    cascading_randomisation,
    label_randomisation_check,
    layers_top_down,
    randomisation_frame,
)
from kinodyn.learn.experiment import (
    RunSpec,
    every_training_sample,
    protocol_sides,
    run_specs,
    side_inputs,
    side_labels,
)
from kinodyn.learn.reduced import build_reduced
from kinodyn.learn.training import (
    TrainConfig,
    predict_logits,
    train_classifier,
)
from kinodyn.names.protocols import loop_selection
from kinodyn.pipeline.artifacts import read_npz, read_parquet
from kinodyn.pipeline.parallel import parallel_map
from kinodyn.pipeline.params import Params, TrustParams

logger = logging.getLogger(__name__)


def json_ready(value: Any) -> Any:
    """``value`` with every NaN or infinite float replaced by None (JSON has no NaN), and
    numpy scalars made plain Python numbers."""
    if isinstance(value, dict):
        return {key: json_ready(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(item) for item in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def _subset(n: int, limit: int, seed: int) -> np.ndarray:
    """A sorted, seeded choice of at most ``limit`` of ``n`` sample positions."""
    if n <= limit:
        return np.arange(n)
    return np.sort(np.random.default_rng(seed).choice(n, size=limit, replace=False))


def analyse_model(spec: RunSpec, checkpoint: Any, encoded: dict[str, np.ndarray],
                  labels: pd.DataFrame, settings: TrustParams,
                  feature_names: Sequence[str]) -> dict[str, Any]:
    """Sanity checks, second opinion and deletion test of one trained CNN run.

    ``encoded`` holds the split's ``train_images`` / ``test_images`` ``(B, 3, L, M)``. The
    explained samples are at most ``settings.max_samples`` test samples (a choice seeded by the
    run's seed); ``samples`` lists each one's ``trial`` and ``block``, and each ``deletion``
    entry its per-sample ``top_rows`` (argmax of the method's row scores, ties to the lowest
    row), ``top_drops`` and ``random_drops``, in that order.
    """
    torch.set_num_threads(1)
    model, _ = load_model(checkpoint, expected_identity(
        spec, int(encoded["test_images"].shape[3])))
    test = side_inputs(encoded["test_images"], side_labels(labels, spec.split, "test"),
                       spec.architecture)
    train = side_inputs(encoded["train_images"], side_labels(labels, spec.split, "train"),
                        spec.architecture)
    chosen = _subset(len(test.y), settings.max_samples, spec.seed)
    images = torch.from_numpy(test.x[chosen])
    neutral = neutral_image(torch.from_numpy(train.x))
    target = predict_logits(model, images).argmax(1)
    rows = {
        "Grad-CAM": gradcam_rows(model, images, target),
        "HiResCAM": hirescam_rows(model, images, target),
        "Integrated Gradients": integrated_gradients_rows(model, images, target,
                                                          baseline=neutral),
        "Occlusion": occlusion_rows(model, images, target, neutral),
    }
    agreement = []
    names = list(rows)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            result = compare_methods(rows[a], rows[b])
            agreement.append({"methods": f"{a} vs {b}", **result})
    deletion = []
    for name, ranked in rows.items():
        result = deletion_test(model, images, ranked, neutral, seed=spec.seed)
        deletion.append({"method": name, "top_row_drop": result.top_drop,
                         "random_row_drop": result.random_drop, "n": result.n,
                         "top_rows": result.top_rows.tolist(),
                         "top_drops": result.top_drops.tolist(),
                         "random_drops": result.random_drops.tolist()})
    # a sample whose scores are all zero (an empty Grad-CAM map) has no top row
    top_shares = {name: top_feature_shares(np.where(r.max(1) > 0, r.argmax(1), NO_FEATURE),
                                           len(feature_names)) for name, r in rows.items()}
    cascade = randomisation_frame(cascading_randomisation(
        model, images, layers_top_down(model), seed=spec.seed,
        max_rank_correlation=settings.max_rank_correlation))
    fit = _subset(len(train.y), settings.label_randomisation_samples, spec.seed)
    label_check = label_randomisation_check(
        spec.architecture, torch.from_numpy(train.x[fit]), torch.from_numpy(train.y[fit]),
        images, TrainConfig(learning_rate=spec.learning_rate,
                            epochs=settings.label_randomisation_epochs,
                            batch_size=spec.batch_size, seed=spec.init_seed, selection="last"),
        seed=spec.init_seed, reference=model,
        max_rank_correlation=settings.max_rank_correlation)
    comparison = label_check.comparison
    return {
        "run": spec.run_id, "seed": spec.seed, "n_explained": int(len(chosen)),
        "samples": {"trial": test.trial[chosen].tolist(),
                    "block": test.block[chosen].tolist()},
        "method_agreement": agreement,
        "top_feature_shares": {name: dict(zip(feature_names, map(float, s), strict=True))
                               for name, s in top_shares.items()},
        "deletion": deletion,
        "cascading_randomisation": cascade.to_dict(orient="records"),
        "cascade_passes": bool(cascade["passes"].iloc[-1]),
        "label_randomisation": {
            "judged_spearman": comparison.judged_spearman,
            "top_feature_agreement": comparison.top_feature_agreement,
            "share_distance": comparison.share_distance,
            "true_label_train_accuracy": label_check.true_label_train_accuracy,
            "permuted_label_train_accuracy": label_check.permuted_label_train_accuracy,
            "passes": label_check.passes},
    }


def reduced_network_result(reference: RunSpec, encoded: dict[str, np.ndarray],
                           labels: pd.DataFrame, name: str,
                           feature_names: Sequence[str]) -> dict[str, Any]:
    """Train the reduced network ``name`` as ``reference`` was trained (same split, validation
    trials, learning rate, epochs, selection); its test F1 and Grad-CAM utilisation per outcome.

    The trust stage runs one per reduced network, in parallel processes."""
    torch.set_num_threads(1)
    frames = encoded["train_images"]
    test = side_inputs(encoded["test_images"], side_labels(labels, reference.split, "test"),
                       reference.architecture)
    fit, validation, _ = protocol_sides(reference, encoded, labels)
    n_features, block_size = frames.shape[2], frames.shape[3]
    model, result = _train_reduced(name, reference, fit, validation, n_features, block_size)
    cam = grad_cam(model, torch.from_numpy(test.x), model.target_layer)
    predicted = cam.predicted.numpy()
    maps = display_maps(cam.signed.numpy(), (n_features, block_size))
    utilisation = feature_utilisation(maps, test.y, predicted, feature_names)
    f1 = f1_per_class(test.y, predicted)
    logger.info("%s: test F1 %.3f / %.3f (epoch %d)", name, f1[0], f1[1],
                result.selected_epoch)
    return {
        "model": name, "selected_epoch": result.selected_epoch,
        "parameters": int(sum(p.numel() for p in model.parameters())),
        "test_f1_0": f1[0], "test_f1_1": f1[1],
        "utilisation": {o: dict(zip(g["feature"], map(float, g["share"]), strict=True))
                        for o, g in utilisation.groupby("outcome", sort=False)}}


def _train_reduced(name: str, reference: RunSpec, fit: Any, validation: Any, n_features: int,
                   block_size: int) -> tuple[torch.nn.Module, Any]:
    """The reduced network ``name`` trained under the reference's protocol (a refit trains
    again on fit + validation for the chosen number of epochs, from the same weights)."""
    def seeded() -> torch.nn.Module:
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(reference.init_seed)
            return build_reduced(name, n_features, block_size)

    config = TrainConfig(learning_rate=reference.learning_rate, epochs=reference.epochs,
                         batch_size=reference.batch_size, seed=reference.init_seed,
                         selection=loop_selection(reference.selection))
    model = seeded()
    result = train_classifier(model, torch.from_numpy(fit.x), torch.from_numpy(fit.y),
                              torch.from_numpy(validation.x), torch.from_numpy(validation.y),
                              config)
    if reference.selection != "refit":
        return model, result
    model = seeded()
    every = every_training_sample(fit, validation)
    train_classifier(model, torch.from_numpy(every.x), torch.from_numpy(every.y), None, None,
                     dataclasses.replace(
        config, epochs=result.selected_epoch, selection="last"))
    return model, result


def _analyse_one(spec: RunSpec, images: Path, labels: Path, models: Path,
                 settings: TrustParams, feature_names: tuple[str, ...]) -> dict[str, Any]:
    return analyse_model(spec, spec.run.checkpoint(models), read_npz(images / f"{spec.split}.npz"),
                         read_parquet(labels), settings, feature_names)


def _reduce_one(spec: RunSpec, images: Path, labels: Path, name: str,
                feature_names: tuple[str, ...]) -> dict[str, Any]:
    return reduced_network_result(spec, read_npz(images / f"{spec.split}.npz"),
                                  read_parquet(labels), name, feature_names)


def _call(function: Any, arguments: tuple[Any, ...]) -> dict[str, Any]:
    return function(*arguments)


def trust_study(params: Params, images: Path, labels: Path, models: Path) -> dict[str, Any]:
    """The trust stage's study: each model of ``trust.models`` analysed at every seed
    (``models.<key>``: one study per seed, in the params' seed order), and the reduced networks
    trained as ``trust.reduction_reference``'s first seed (when it is analysed), in
    ``train.workers`` processes. The reduced networks train for as long as their reference:
    they are scheduled first."""
    settings, train = params.trust, params.train
    assert settings is not None and train is not None  # the stage's params (dvc.yaml)
    feature_names = params.dataset.layout.block_names
    every_seed: dict[str, list[RunSpec]] = {}
    for spec in run_specs(params):
        every_seed.setdefault(spec.model, []).append(spec)
    analysed = list(settings.models)
    reference = settings.reduction_reference
    reduced = list(settings.reduced) if reference in analysed else []
    jobs = [(_reduce_one, (every_seed[reference][0], images, labels, name, feature_names))
            for name in reduced]
    jobs += [(_analyse_one, (spec, images, labels, models, settings, feature_names))
             for key in analysed for spec in every_seed[key]]
    results = parallel_map(_call, jobs, train.workers)
    networks, studies = results[: len(reduced)], iter(results[len(reduced):])
    by_model = {key: [next(studies) for _ in every_seed[key]] for key in analysed}
    return {"settings": asdict(settings), "models": by_model,
            "reduction": {"reference": reference, "networks": networks} if reduced else {}}
