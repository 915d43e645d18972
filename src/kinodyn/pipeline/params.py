"""The pipeline's parameters, one typed vocabulary: each parameter is a field of a frozen
dataclass, with the rule its value must follow beside it.

:func:`read_params` reads the composed params (params.yaml, written by ``kinodyn config`` or by
DVC from conf/) section by section into :class:`Params`: every field's value is looked up at
its key, checked by its rule and converted, so a stage gets ``params.encode.block_size`` as an
int and ``params.dataset.layout`` as a :class:`~kinodyn.names.features.FeatureLayout`, never a
key to look up. A violation is one :class:`~kinodyn.errors.ConfigError` line naming the key,
the value and what is allowed, raised before any stage computes anything; the rules that span
sections follow the sections. ``raw`` keeps the composed mapping (the provenance's digest).

Plain rules (:mod:`kinodyn.pipeline.rules`) rather than OmegaConf structured configs: DVC
composes conf/ on ``dvc exp run`` without loading this package, and OmegaConf would turn
``"10"`` into ``10``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import Any, TypeVar

import yaml

from kinodyn.errors import ConfigError
from kinodyn.names.architectures import names
from kinodyn.names.features import PAPER_FEATURES, FeatureLayout, layout_from_params
from kinodyn.names.methods import ALL_METHODS, CAM_METHODS
from kinodyn.names.protocols import PROTOCOLS
from kinodyn.pipeline.rules import (
    Rule,
    as_is,
    check_block_size,
    colormap_name,
    dataset_name,
    integer,
    low_high,
    names_from,
    number,
    object_fold,
    objects,
    one_of,
    optional,
    per_axis,
    seeds,
    strings,
    text,
)

T = TypeVar("T")

PRECISIONS: tuple[str, ...] = ("float32", "bfloat16")


def setting(rule: Rule, at: str | None = None, default: Any = MISSING) -> Any:
    """A field read from ``at`` (dotted, inside its section; default: the field's name) and
    checked by ``rule``; where the key may be absent, ``default`` is what the rule reads."""
    return field(metadata={"rule": rule, "at": at, "default": default, "section": None})


def subsection(cls: type, default: Any = MISSING) -> Any:
    """A field that is a section of its own, read as ``cls`` from the key of the field's name;
    where the key may be absent, ``default`` is the field's value."""
    return field(metadata={"rule": None, "at": None, "default": default, "section": cls})


#: The ``rosbags.typesys.Stores`` a bag without its own message definitions is read with.
TYPESTORES: tuple[str, ...] = ("ros1_noetic", "ros2_foxy", "ros2_galactic", "ros2_humble",
                               "ros2_iron", "ros2_jazzy", "ros2_kilted")
#: How a bag dataset's trials are cut from its bags (kinodyn.data.bagsource).
TRIAL_CUTS: tuple[str, ...] = ("one_per_bag", "windows")
#: Where a dataset's trials come from: CSV trial folders, or bags (``dataset.bag``).
SOURCES: tuple[str, ...] = ("csv", "bag")


def topic_fields(key: str, value: Any) -> dict[str, tuple[str, str]]:
    """``{feature name: {topic: /a/topic, field: a.field.path}}`` as ``{name: (topic,
    field)}``."""
    if not isinstance(value, Mapping) or not value:
        raise ConfigError(f"{key} must map each feature's name to {{topic: /a/topic, field: "
                          f"a.field.path}}, got {value!r}")
    read = {}
    for name, entry in value.items():
        if (not isinstance(entry, Mapping) or set(entry) != {"topic", "field"}
                or not all(isinstance(entry[k], str) and entry[k] for k in entry)
                or not entry["topic"].startswith("/")):
            raise ConfigError(f"{key}.{name} must be {{topic: /a/topic, field: a.field.path}} "
                              f"(a topic name starting with /), got {entry!r}")
        read[str(name)] = (entry["topic"], entry["field"])
    return read


# -- the sections ---------------------------------------------------------------------------

@dataclass(frozen=True, kw_only=True)
class BagParams:
    """``dataset.bag`` (``dataset.source: bag``; :mod:`kinodyn.data.bags`): each feature's topic
    and field path, the oldest a topic's sample may be at a row's stamp (seconds), the
    message types a bag without its own definitions is read with, and how trials are cut from
    the bags (one per bag, or the descriptions' time windows: kinodyn.data.bagsource)."""

    topics: dict[str, tuple[str, str]] = setting(topic_fields)
    trials: str = setting(one_of(TRIAL_CUTS), default="one_per_bag")
    max_age_s: float = setting(number(lambda v: v > 0, "a number > 0 (seconds)"))
    typestore: str = setting(one_of(TYPESTORES))


@dataclass(frozen=True, kw_only=True)
class DatasetParams:
    name: str = setting(dataset_name)
    simulated: bool = setting(lambda key, value: bool(value), default=False)
    raw_dir: str = setting(text)
    descriptions: str = setting(text)
    objects: tuple[str, ...] = setting(objects)  # () for no leave-one-object-out folds
    unknown_object_fold: str | None = setting(object_fold)
    generalization_split: str | None = setting(as_is)  # None: no generalization folders
    layout: FeatureLayout = setting(lambda key, value: layout_from_params(value), "features")
    # absent for CSV trial folders (the authors' format); bag: ROS bags, read as ``bag`` says
    source: str = setting(one_of(SOURCES), default="csv")
    bag: BagParams | None = subsection(BagParams, default=None)

    @property
    def splits(self) -> tuple[str, ...]:
        """The dataset's split names: random, the generalization split, each loo_<object>."""
        return ("random", *([self.generalization_split] if self.generalization_split else ()),
                *(f"loo_{o}" for o in self.objects))


@dataclass(frozen=True, kw_only=True)
class EncodeParams:
    colormap: str = setting(colormap_name)
    block_size: int = setting(lambda key, value: check_block_size(value, key))


@dataclass(frozen=True, kw_only=True)
class LabelParams:
    feature: str = setting(text)
    threshold: float = setting(number(lambda v: v >= 0, "a number >= 0"))
    horizon: int = setting(integer(1))
    heldout_horizon: int = setting(integer(1))

    def horizon_of(self, split: str) -> int:
        """H of a split: ``horizon`` for the random split, ``heldout_horizon`` otherwise."""
        return self.horizon if split == "random" else self.heldout_horizon

    @property
    def max_horizon(self) -> int:
        return max(self.horizon, self.heldout_horizon)


@dataclass(frozen=True, kw_only=True)
class ModelParams:
    architecture: str = setting(one_of(names("model")))
    split: str = setting(text)  # one of the dataset's splits (checked with the dataset)
    learning_rate: float = setting(number(lambda v: v > 0, "a number > 0"))
    epochs: int = setting(integer(1))
    precision: str = setting(one_of(PRECISIONS))


@dataclass(frozen=True, kw_only=True)
class TrainParams:
    seeds: tuple[int, ...] = setting(seeds)
    batch_size: int = setting(integer(1))
    selection: str = setting(one_of(PROTOCOLS))
    validation_fraction: float = setting(number(lambda v: 0 < v < 1, "in (0, 1)"))
    workers: int = setting(integer(1))


@dataclass(frozen=True, kw_only=True)
class GradcamParams:
    methods: tuple[str, ...] = setting(names_from(CAM_METHODS, distinct=True))  # first: figures'
    batch_size: int = setting(integer(1))


@dataclass(frozen=True, kw_only=True)
class ExplainBenchmarkParams:
    """``explain_benchmark``: the ground-truth benchmark's seeds, sizes, label rule, planted
    windows, shortcut and reliance gate (docs/pipeline.md item 18)."""

    seeds: tuple[int, ...] = setting(seeds)
    n_trials: int = setting(integer(2))
    test_trials: int = setting(integer(1))
    epochs: int = setting(integer(1))
    learning_rate: float = setting(number(lambda v: v > 0, "a number > 0"))
    label_feature: str = setting(one_of(PAPER_FEATURES.names), "label.feature")
    label_threshold: float = setting(number(lambda v: v >= 0, "a number >= 0"), "label.threshold")
    label_horizon: int = setting(integer(1), "label.horizon")
    planted_row: str = setting(one_of(PAPER_FEATURES.names), "planted.row")
    planted_start: int = setting(integer(0), "planted.start")
    planted_width: int = setting(integer(1), "planted.width")
    edge_start: int = setting(integer(0), "planted.edge_start")
    edge_width: int = setting(integer(1), "planted.edge_width")
    amplitude: float = setting(number(lambda v: v > 0, "a number > 0"), "planted.amplitude")
    agreement: float = setting(number(lambda v: 0.5 <= v <= 1, "in [0.5, 1]"),
                               "shortcut.agreement")
    contrast: float = setting(number(lambda v: 0 < v <= 0.5, "in (0, 0.5]"), "shortcut.contrast")
    min_accuracy_drop: float = setting(number(lambda v: 0 <= v <= 1, "in [0, 1]"),
                                       "shortcut.min_accuracy_drop")
    max_samples: int = setting(integer(2))
    standard_samples: int = setting(integer(2))
    ig_steps: int = setting(integer(1))
    methods: tuple[str, ...] = setting(names_from(ALL_METHODS, distinct=True))


@dataclass(frozen=True, kw_only=True)
class TrustParams:
    """``trust``: the models analysed (at every seed) and the reduced networks."""

    models: tuple[str, ...] = setting(strings)  # keys of ``models`` (checked with them)
    reduction_reference: str = setting(as_is)
    reduced: tuple[str, ...] = setting(names_from(names("reduced")))
    max_samples: int = setting(integer(1))
    max_rank_correlation: float = setting(number(lambda v: -1 <= v <= 1, "in [-1, 1]"))
    label_randomisation_epochs: int = setting(integer(1))
    label_randomisation_samples: int = setting(integer(1))


@dataclass(frozen=True, kw_only=True)
class TransitionParams:
    """``aggregate.transition``: the sample of the transition figure (``"auto"``: chosen)."""

    trial: str = setting(text)
    block: int | str = setting(lambda key, value: value if value == "auto" else int(value))
    offsets: tuple[int, ...] = setting(lambda key, value: tuple(int(o) for o in value))


@dataclass(frozen=True, kw_only=True)
class BootstrapParams:
    """``aggregate.bootstrap``: the cluster bootstrap of the report's intervals."""

    resamples: int = setting(integer(1))
    seed: int = setting(integer(0))


def paper_f1(key: str, value: Any) -> dict[str, dict[str, tuple[float, float]]]:
    """``{model: {side: (F1 of C = 0, F1 of C = 1)}}``; absent: no published scores."""
    return {model: {side: (float(f1[0]), float(f1[1])) for side, f1 in sides.items()}
            for model, sides in (value or {}).items()}


@dataclass(frozen=True, kw_only=True)
class AggregateParams:
    """``aggregate``: what the report compares, and the paper's Table I beside it
    (``paper_f1[model][side]`` = (F1 of C = 0, F1 of C = 1))."""

    threshold: float = setting(number(lambda v: 0 <= v <= 1, "in [0, 1]"))
    compared: tuple[str, ...] = setting(strings)
    heldout: tuple[str, ...] = setting(strings)
    transition: TransitionParams = subsection(TransitionParams)
    paper_f1: dict[str, dict[str, tuple[float, float]]] = setting(paper_f1, default=None)
    bootstrap: BootstrapParams = subsection(BootstrapParams)


@dataclass(frozen=True, kw_only=True)
class SimulationParams:
    """``simulation``: the dataset (seed, trials, held-out surface) and the robot fitted on the
    real trials (``kinodyn calibrate``; :class:`kinodyn.data.simulator.PushParams` says what
    each is): Kp (1/s), the command's pure delay and the end effector's velocity lag (s), its
    yielding to a load (N s/m) and the box's viscous friction (N s/m), the force sensor's noise
    per axis (N) and its spectrum's slope, the position noise per axis (m) and the force bias
    across trials (N)."""

    seed: int = setting(integer(0))
    n_trials: int = setting(integer(3))
    held_out: str = setting(text)
    kp: float = setting(number(lambda v: v > 0, "a number > 0"))
    command_delay_s: float = setting(number(lambda v: v >= 0 and abs(v * 200 - round(v * 200))
                                            < 1e-9, "a multiple of 0.005 s (one controller "
                                            "tick) >= 0"))
    velocity_lag_s: float = setting(number(lambda v: v > 0, "a number > 0"))
    tracking_damping: float = setting(number(lambda v: v >= 0, "a number >= 0"))
    viscous_friction: float = setting(number(lambda v: v >= 0, "a number >= 0"))
    force_noise_n: tuple[float, float, float] = setting(per_axis(lambda v: v >= 0, ">= 0"))
    force_noise_slope: tuple[float, float, float] = setting(per_axis(lambda v: v <= 0, "<= 0"))
    position_noise_m: tuple[float, float, float] = setting(per_axis(lambda v: v >= 0, ">= 0"))
    force_bias_n: float = setting(number(lambda v: v >= 0, "a number >= 0"))
    row_period_s: tuple[float, float] = setting(low_high(lambda v: v > 0, "> 0"))
    row_period_spread: float = setting(number(lambda v: v >= 0, "a number >= 0"))
    row_period_time_s: float = setting(number(lambda v: v > 0, "a number > 0"))
    tick_clock_s: float = setting(number(lambda v: v > 0 and abs(v * 1000 - round(v * 1000))
                                         < 1e-9, "a multiple of 0.001 s > 0"))
    missed_tick: float = setting(number(lambda v: 0 <= v < 1, "in [0, 1)"))


@dataclass(frozen=True, kw_only=True)
class DiffParams:
    """``diff``: how far a metric may move in ``kinodyn diff`` and CI, with the same numerics
    and across numerics (kinodyn.numerics.record)."""

    tolerance: float = setting(number(lambda v: v >= 0, "a number >= 0"))
    numerics_tolerance: float | None = setting(
        optional(number(lambda v: v >= 0, "a number >= 0")), default=None)


@dataclass(frozen=True, kw_only=True)
class Params:
    """Every section a stage reads; a section absent from the composition is None."""

    dataset: DatasetParams
    encode: EncodeParams
    label: LabelParams
    models: dict[str, ModelParams] | None
    train: TrainParams | None
    gradcam: GradcamParams | None
    simulation: SimulationParams | None
    trust: TrustParams | None
    aggregate: AggregateParams | None
    raw: dict[str, Any]
    explain_benchmark: ExplainBenchmarkParams | None = None
    diff: DiffParams | None = None


# -- reading --------------------------------------------------------------------------------

def _at(node: Any, dotted: str, key: str, default: Any = MISSING) -> Any:
    for part in dotted.split("."):
        if not isinstance(node, Mapping) or part not in node:
            if default is not MISSING:
                return default
            raise ConfigError(f"{key}: missing from params.yaml (compose it from conf/)")
        node = node[part]
    return node


def read_section(cls: type[T], node: Any, prefix: str) -> T:
    """The section at ``prefix`` of the params (its mapping ``node``) as ``cls``: each field
    from its key, checked by its rule."""
    values = {}
    for spec in fields(cls):  # type: ignore[arg-type]
        at = spec.metadata["at"] or spec.name
        key = f"{prefix}.{at}"
        if spec.metadata["section"] is not None:
            found = _at(node, at, key, spec.metadata["default"])
            values[spec.name] = (found if found is spec.metadata["default"] else
                                 read_section(spec.metadata["section"], found, key))
        else:
            values[spec.name] = spec.metadata["rule"](key, _at(node, at, key,
                                                               spec.metadata["default"]))
    return cls(**values)


def _models(raw: dict[str, Any], dataset: DatasetParams) -> dict[str, ModelParams]:
    models = raw["models"]
    if not isinstance(models, dict) or not models:
        raise ConfigError("models must map at least one model key to its settings")
    read = {key: read_section(ModelParams, value, f"models.{key}")
            for key, value in models.items()}
    for key, model in read.items():
        one_of(dataset.splits)(f"models.{key}.split", model.split)
    return read


def _check_dataset(dataset: DatasetParams) -> None:
    if (dataset.source == "bag") != (dataset.bag is not None):
        raise ConfigError("dataset.bag is where a bag dataset's features are (dataset.source: "
                          f"bag) and only there; dataset.source is {dataset.source!r} and "
                          f"dataset.bag {'absent' if dataset.bag is None else 'set'}")
    if dataset.bag is not None and set(dataset.bag.topics) != set(dataset.layout.names):
        missing = sorted(set(dataset.layout.names) - set(dataset.bag.topics))
        unknown = sorted(set(dataset.bag.topics) - set(dataset.layout.names))
        raise ConfigError(f"dataset.bag.topics must name each of dataset.features' names once: "
                          f"missing {missing}, unknown {unknown}")
    if dataset.objects and dataset.unknown_object_fold not in dataset.objects:
        raise ConfigError(f"dataset.unknown_object_fold must be one of dataset.objects "
                          f"({', '.join(dataset.objects)}), got {dataset.unknown_object_fold!r}")
    generalization = dataset.generalization_split
    if generalization is not None and (not isinstance(generalization, str) or generalization in (
            "random", *(f"loo_{o}" for o in dataset.objects))):
        raise ConfigError(f"dataset.generalization_split must be null (no generalization_train/ "
                          f"and generalization_test/ folders) or a split name other than random "
                          f"and loo_<object>, got {generalization!r}")


def _check_trust(trust: TrustParams, models: dict[str, ModelParams] | None) -> None:
    """trust.models and trust.reduction_reference name configured models (keys of
    ``models``); the reduced networks repeat the training of an analysed model."""
    names_from(tuple(models or ()))("trust.models", list(trust.models))
    if trust.reduced:
        one_of(trust.models)("trust.reduction_reference", trust.reduction_reference)


def _check_explain_benchmark(settings: ExplainBenchmarkParams, block_size: int) -> None:
    key = "explain_benchmark"
    if settings.test_trials >= settings.n_trials:
        raise ConfigError(f"{key}.test_trials must be below {key}.n_trials "
                          f"({settings.n_trials}), got {settings.test_trials}")
    for at, start, width in (("", settings.planted_start, settings.planted_width),
                             ("edge_", settings.edge_start, settings.edge_width)):
        if start + width > block_size:
            raise ConfigError(f"{key}.planted.{at}start + {at}width must be <= "
                              f"encode.block_size ({block_size}), got {start} + {width}")


def _optional(raw: dict[str, Any], name: str, cls: type[T]) -> T | None:
    return read_section(cls, raw[name], name) if name in raw else None


def read_params(raw: dict[str, Any]) -> Params:
    """Check ``raw`` (the composed params) and read it into :class:`Params`; the first
    violation is a ConfigError."""
    dataset = read_section(DatasetParams, _at(raw, "dataset", "dataset"), "dataset")
    _check_dataset(dataset)
    encode = read_section(EncodeParams, _at(raw, "encode", "encode"), "encode")
    label = read_section(LabelParams, _at(raw, "label", "label"), "label")
    if label.feature not in dataset.layout.names:
        raise ConfigError(f"label.feature must be one of dataset.features' names "
                          f"({', '.join(dataset.layout.names)}), got {label.feature!r}")
    models = _models(raw, dataset) if "models" in raw else None
    trust = _optional(raw, "trust", TrustParams)
    if trust is not None:
        _check_trust(trust, models)
    explain_benchmark = _optional(raw, "explain_benchmark", ExplainBenchmarkParams)
    if explain_benchmark is not None:
        _check_explain_benchmark(explain_benchmark, encode.block_size)
    return Params(
        dataset=dataset, encode=encode, label=label, models=models,
        train=_optional(raw, "train", TrainParams),
        gradcam=_optional(raw, "gradcam", GradcamParams),
        simulation=_optional(raw, "simulation", SimulationParams),
        trust=trust, aggregate=_optional(raw, "aggregate", AggregateParams), raw=raw,
        explain_benchmark=explain_benchmark, diff=_optional(raw, "diff", DiffParams))


def validate_params(raw: dict[str, Any]) -> None:
    """Check every section that is present (:func:`read_params`, the result dropped)."""
    read_params(raw)


def load_params(path: str | Path = "params.yaml", validate: bool = True) -> dict[str, Any]:
    """Parse params.yaml with the safe loader and, unless ``validate`` is False, check it; a
    file that is not UTF-8 YAML is one :class:`ConfigError` line with where it breaks."""
    try:
        with open(path, encoding="utf-8") as handle:
            params = yaml.safe_load(handle)
    except UnicodeDecodeError as error:
        raise ConfigError(f"{path}: not UTF-8 (byte {error.start})") from None
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = getattr(error, "problem", None) or "not YAML"
        raise ConfigError(f"{path}: not YAML{where}: {problem}; `kinodyn config --reset` "
                          "writes it anew") from None
    if not isinstance(params, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level")
    if validate:
        validate_params(params)
    return params
