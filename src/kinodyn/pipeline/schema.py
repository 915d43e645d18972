"""Typed checks of the composed parameters, run before any stage computes anything.

Each violation is one :class:`~kinodyn.errors.ConfigError` line naming the key, the
value and what is allowed.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

from kinodyn.errors import ConfigError
from kinodyn.names.architectures import names
from kinodyn.names.features import PAPER_FEATURES, FeatureLayout, layout_from_params
from kinodyn.names.methods import ALL_METHODS, CAM_METHODS
from kinodyn.names.protocols import PROTOCOLS
from kinodyn.pipeline.rules import check_block_size, colormap, integer_at_least

_DATASET_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*")
PRECISIONS: tuple[str, ...] = ("float32", "bfloat16")


def _get(params: dict[str, Any], dotted: str) -> Any:
    node: Any = params
    for key in dotted.split("."):
        if not isinstance(node, dict) or key not in node:
            raise ConfigError(f"{dotted}: missing from params.yaml (compose it from conf/)")
        node = node[key]
    return node


def _integer(params: dict[str, Any], key: str, minimum: int) -> int:
    return integer_at_least(key, _get(params, key), minimum)


def _number(params: dict[str, Any], key: str, check: Callable[[float], bool], rule: str) -> float:
    value = _get(params, key)
    if not isinstance(value, int | float) or isinstance(value, bool) or not check(float(value)):
        raise ConfigError(f"{key} must be {rule}, got {value!r}")
    return float(value)


def _choice(params: dict[str, Any], key: str, allowed: tuple[str, ...] | list[str]) -> str:
    value = _get(params, key)
    if value not in allowed:
        raise ConfigError(f"{key} must be one of {', '.join(allowed)}, got {value!r}")
    return value


def validate_params(params: dict[str, Any]) -> None:
    """Check every section that is present; raise ConfigError on the first violation."""
    layout, splits = _check_dataset(params)
    colormap(_get(params, "encode.colormap"))
    check_block_size(_get(params, "encode.block_size"))
    label_feature = _get(params, "label.feature")
    if label_feature not in layout.names:
        raise ConfigError(f"label.feature must be one of dataset.features' names "
                          f"({', '.join(layout.names)}), got {label_feature!r}")
    _number(params, "label.threshold", lambda v: v >= 0, "a number >= 0")
    _integer(params, "label.horizon", 1)
    _integer(params, "label.heldout_horizon", 1)
    if "models" in params:
        _check_models(params, splits)
    if "trust" in params:
        _check_trust(params)
    if "train" in params:
        seeds = _get(params, "train.seeds")
        if not isinstance(seeds, list) or not seeds or not all(
                isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds):
            raise ConfigError(f"train.seeds must be a non-empty list of integers >= 0, "
                              f"got {seeds!r}")
        _integer(params, "train.batch_size", 1)
        _integer(params, "train.workers", 1)
        _choice(params, "train.selection", PROTOCOLS)
        _number(params, "train.validation_fraction", lambda v: 0 < v < 1, "in (0, 1)")
    if "gradcam" in params:
        _check_gradcam(params)
    if "explain_benchmark" in params:
        _check_explain_benchmark(params)
    if "aggregate" in params:
        _number(params, "aggregate.threshold", lambda v: 0 <= v <= 1, "in [0, 1]")
        _integer(params, "aggregate.bootstrap.resamples", 1)
        _integer(params, "aggregate.bootstrap.seed", 0)
    if "diff" in params:
        _number(params, "diff.tolerance", lambda v: v >= 0, "a number >= 0")
    if "simulation" in params:
        _integer(params, "simulation.seed", 0)
        _integer(params, "simulation.n_trials", 3)
        _number(params, "simulation.kp", lambda v: v > 0, "a number > 0")
        _number(params, "simulation.command_delay_s",
                lambda v: v >= 0 and abs(v * 200 - round(v * 200)) < 1e-9,
                "a multiple of 0.005 s (one controller tick) >= 0")
        for key in ("force_noise_n", "force_bias_n"):
            _number(params, f"simulation.{key}", lambda v: v >= 0, "a number >= 0")
        _number(params, "simulation.force_noise_rho", lambda v: 0 <= v < 1, "in [0, 1)")


def _check_dataset(params: dict[str, Any]) -> tuple[FeatureLayout, list[str]]:
    """The dataset section; returns its feature layout and the names of its splits."""
    name = _get(params, "dataset.name")
    if not isinstance(name, str) or not _DATASET_NAME.fullmatch(name):
        raise ConfigError(f"dataset.name must be a letter or digit followed by letters, digits, "
                          f"_ or - (it names reports/<name>/), got {name!r}")
    layout = layout_from_params(_get(params, "dataset.features"))
    objects = _get(params, "dataset.objects")
    if not isinstance(objects, list) or len(set(objects)) != len(objects) or not all(
            isinstance(o, str) and o for o in objects):
        raise ConfigError(f"dataset.objects must be a list of distinct names ([] for a dataset "
                          f"without leave-one-object-out folds), got {objects!r}")
    fold = _get(params, "dataset.unknown_object_fold")
    if objects and fold not in objects:
        raise ConfigError(f"dataset.unknown_object_fold must be one of dataset.objects "
                          f"({', '.join(objects)}), got {fold!r}")
    generalization = _get(params, "dataset.generalization_split")
    if generalization is not None and (not isinstance(generalization, str) or generalization in (
            "random", *(f"loo_{o}" for o in objects))):
        raise ConfigError(f"dataset.generalization_split must be null (no generalization_train/ "
                          f"and generalization_test/ folders) or a split name other than random "
                          f"and loo_<object>, got {generalization!r}")
    return layout, ["random", *([generalization] if generalization else []),
                    *(f"loo_{o}" for o in objects)]


def _check_models(params: dict[str, Any], splits: list[str]) -> None:
    """Each configured model: a registered architecture, a split of the dataset, its settings."""
    models = params["models"]
    if not isinstance(models, dict) or not models:
        raise ConfigError("models must map at least one model key to its settings")
    for key in models:
        _choice(params, f"models.{key}.architecture", names("model"))
        _choice(params, f"models.{key}.split", splits)
        _number(params, f"models.{key}.learning_rate", lambda v: v > 0, "a number > 0")
        _integer(params, f"models.{key}.epochs", 1)
        _choice(params, f"models.{key}.precision", PRECISIONS)


def _names(params: dict[str, Any], key: str, allowed: tuple[str, ...] | list[str]) -> list[str]:
    value = _get(params, key)
    if not isinstance(value, list) or any(item not in allowed for item in value):
        raise ConfigError(f"{key} must be a list of names from {', '.join(allowed)}, "
                          f"got {value!r}")
    return value


def _check_trust(params: dict[str, Any]) -> None:
    """trust.models and trust.reduction_reference name configured models (keys of
    ``models``), trust.reduced registered reduced networks."""
    models = list(_get(params, "models")) if "models" in params else []
    analysed = _names(params, "trust.models", models)
    if _names(params, "trust.reduced", names("reduced")):
        # the reduced networks repeat the training of an analysed model, compared with it
        _choice(params, "trust.reduction_reference", analysed)
    _integer(params, "trust.max_samples", 1)
    _number(params, "trust.max_rank_correlation", lambda v: -1 <= v <= 1, "in [-1, 1]")
    _integer(params, "trust.label_randomisation_epochs", 1)
    _integer(params, "trust.label_randomisation_samples", 1)


def _check_gradcam(params: dict[str, Any]) -> None:
    """gradcam.methods: distinct class-activation methods, the first the paper's figures'."""
    methods = _names(params, "gradcam.methods", CAM_METHODS)
    if not methods or len(set(methods)) != len(methods):
        raise ConfigError(f"gradcam.methods must be a non-empty list of distinct names "
                          f"from {', '.join(CAM_METHODS)}, got {methods!r}")
    _integer(params, "gradcam.batch_size", 1)


def _check_explain_benchmark(params: dict[str, Any]) -> None:
    """The benchmark's sizes, its label rule and planted window on the paper's features."""
    key = "explain_benchmark"
    _integer(params, f"{key}.seed", 0)
    n_trials = _integer(params, f"{key}.n_trials", 2)
    test_trials = _integer(params, f"{key}.test_trials", 1)
    if test_trials >= n_trials:
        raise ConfigError(f"{key}.test_trials must be below {key}.n_trials ({n_trials}), "
                          f"got {test_trials}")
    _integer(params, f"{key}.epochs", 1)
    _number(params, f"{key}.learning_rate", lambda v: v > 0, "a number > 0")
    _choice(params, f"{key}.label.feature", PAPER_FEATURES.names)
    _number(params, f"{key}.label.threshold", lambda v: v >= 0, "a number >= 0")
    _integer(params, f"{key}.label.horizon", 1)
    _choice(params, f"{key}.planted.row", PAPER_FEATURES.names)
    start = _integer(params, f"{key}.planted.start", 0)
    width = _integer(params, f"{key}.planted.width", 1)
    block_size = _get(params, "encode.block_size")
    if start + width > block_size:
        raise ConfigError(f"{key}.planted.start + width must be <= encode.block_size "
                          f"({block_size}), got {start} + {width}")
    _number(params, f"{key}.planted.amplitude", lambda v: v > 0, "a number > 0")
    _number(params, f"{key}.shortcut.agreement", lambda v: 0.5 <= v <= 1, "in [0.5, 1]")
    _number(params, f"{key}.shortcut.contrast", lambda v: 0 < v <= 0.5, "in (0, 0.5]")
    _integer(params, f"{key}.max_samples", 1)
    _integer(params, f"{key}.ig_steps", 1)
    methods = _names(params, f"{key}.methods", ALL_METHODS)
    if not methods or len(set(methods)) != len(methods):
        raise ConfigError(f"{key}.methods must be a non-empty list of distinct names from "
                          f"{', '.join(ALL_METHODS)}, got {methods!r}")
