"""The typed params vocabulary: the composed params read once into frozen dataclasses.

:func:`read_params` checks the whole composition (:func:`kinodyn.pipeline.schema.
validate_params`, where every check and its message live) and then reads each section into
its dataclass, so a stage gets ``params.encode.block_size`` as an int and
``params.dataset.layout`` as a :class:`~kinodyn.names.features.FeatureLayout`, never a key to
look up. ``raw`` keeps the composed mapping for what is recorded as such (the params digest of
the provenance, the report's settings).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from kinodyn.names.features import FeatureLayout, layout_from_params
from kinodyn.pipeline.schema import validate_params


@dataclass(frozen=True)
class DatasetParams:
    name: str
    simulated: bool
    raw_dir: str
    descriptions: str
    objects: tuple[str, ...]  # () for a dataset without leave-one-object-out folds
    unknown_object_fold: str | None
    generalization_split: str | None  # None: no generalization folders
    layout: FeatureLayout


@dataclass(frozen=True)
class EncodeParams:
    colormap: str
    block_size: int


@dataclass(frozen=True)
class LabelParams:
    feature: str
    threshold: float
    horizon: int
    heldout_horizon: int

    def horizon_of(self, split: str) -> int:
        """H of a split: ``horizon`` for the random split, ``heldout_horizon`` otherwise."""
        return self.horizon if split == "random" else self.heldout_horizon

    @property
    def max_horizon(self) -> int:
        return max(self.horizon, self.heldout_horizon)


@dataclass(frozen=True)
class ModelParams:
    architecture: str
    split: str
    learning_rate: float
    epochs: int
    precision: str


@dataclass(frozen=True)
class TrainParams:
    seeds: tuple[int, ...]
    batch_size: int
    selection: str
    validation_fraction: float
    workers: int


@dataclass(frozen=True)
class GradcamParams:
    methods: tuple[str, ...]  # the first is the paper's figures' method
    batch_size: int


@dataclass(frozen=True)
class ExplainBenchmarkParams:
    """conf/explain_benchmark/ (docs/pipeline.md item 18)."""

    seed: int
    n_trials: int
    test_trials: int
    epochs: int
    learning_rate: float
    label_feature: str
    label_threshold: float
    label_horizon: int
    planted_row: str
    planted_start: int
    planted_width: int
    amplitude: float
    agreement: float
    contrast: float
    max_samples: int
    ig_steps: int
    methods: tuple[str, ...]


def explain_benchmark_params(section: dict[str, Any]) -> ExplainBenchmarkParams:
    """The explain_benchmark section (checked by :func:`validate_params`) as its dataclass."""
    label, planted, shortcut = section["label"], section["planted"], section["shortcut"]
    return ExplainBenchmarkParams(
        seed=int(section["seed"]), n_trials=int(section["n_trials"]),
        test_trials=int(section["test_trials"]), epochs=int(section["epochs"]),
        learning_rate=float(section["learning_rate"]), label_feature=label["feature"],
        label_threshold=float(label["threshold"]), label_horizon=int(label["horizon"]),
        planted_row=planted["row"], planted_start=int(planted["start"]),
        planted_width=int(planted["width"]), amplitude=float(planted["amplitude"]),
        agreement=float(shortcut["agreement"]), contrast=float(shortcut["contrast"]),
        max_samples=int(section["max_samples"]), ig_steps=int(section["ig_steps"]),
        methods=tuple(section["methods"]))


@dataclass(frozen=True)
class TrustParams:
    """``trust``: the models analysed (at their first seed) and the reduced networks."""

    models: tuple[str, ...]
    reduction_reference: str
    reduced: tuple[str, ...]
    max_samples: int
    max_rank_correlation: float
    label_randomisation_epochs: int
    label_randomisation_samples: int


@dataclass(frozen=True)
class TransitionParams:
    """``aggregate.transition``: the sample of the transition figure (``"auto"``: chosen)."""

    trial: str
    block: int | str
    offsets: tuple[int, ...]


@dataclass(frozen=True)
class BootstrapParams:
    """``aggregate.bootstrap``: the cluster bootstrap of the report's intervals."""

    resamples: int
    seed: int


@dataclass(frozen=True)
class AggregateParams:
    """``aggregate``: what the report compares, and the paper's Table I beside it
    (``paper_f1[model][side]`` = (F1 of C = 0, F1 of C = 1))."""

    threshold: float
    compared: tuple[str, ...]
    heldout: tuple[str, ...]
    transition: TransitionParams
    paper_f1: dict[str, dict[str, tuple[float, float]]]
    bootstrap: BootstrapParams


@dataclass(frozen=True)
class SimulationParams:
    """``simulation``: the dataset (seed, trials, held-out surface) and the robot calibrated on
    the real trials (kinodyn.data.calibration): Kp (1/s), the command's pure delay (s), the
    force sensor's noise (N), its lag-1 autocorrelation and the per-trial bias (N)."""

    seed: int
    n_trials: int
    held_out: str
    kp: float
    command_delay_s: float
    force_noise_n: float
    force_noise_rho: float
    force_bias_n: float


@dataclass(frozen=True)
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


def _dataset(section: dict[str, Any]) -> DatasetParams:
    return DatasetParams(
        name=section["name"], simulated=bool(section.get("simulated", False)),
        raw_dir=section["raw_dir"], descriptions=section["descriptions"],
        objects=tuple(section["objects"]), unknown_object_fold=section["unknown_object_fold"],
        generalization_split=section["generalization_split"],
        layout=layout_from_params(section["features"]))


def _trust(section: dict[str, Any] | None) -> TrustParams | None:
    if section is None:
        return None
    return TrustParams(
        models=tuple(section["models"]), reduction_reference=section["reduction_reference"],
        reduced=tuple(section["reduced"]), max_samples=int(section["max_samples"]),
        max_rank_correlation=float(section["max_rank_correlation"]),
        label_randomisation_epochs=int(section["label_randomisation_epochs"]),
        label_randomisation_samples=int(section["label_randomisation_samples"]))


def _aggregate(section: dict[str, Any] | None) -> AggregateParams | None:
    if section is None:
        return None
    transition = section["transition"]
    block = transition["block"]
    return AggregateParams(
        threshold=float(section["threshold"]), compared=tuple(section["compared"]),
        heldout=tuple(section["heldout"]),
        transition=TransitionParams(trial=str(transition["trial"]),
                                    block=block if block == "auto" else int(block),
                                    offsets=tuple(int(o) for o in transition["offsets"])),
        paper_f1={model: {side: (float(f1[0]), float(f1[1])) for side, f1 in sides.items()}
                  for model, sides in section.get("paper_f1", {}).items()},
        bootstrap=BootstrapParams(resamples=int(section["bootstrap"]["resamples"]),
                                  seed=int(section["bootstrap"]["seed"])))


def _simulation(section: dict[str, Any]) -> SimulationParams:
    return SimulationParams(
        seed=int(section["seed"]), n_trials=int(section["n_trials"]),
        held_out=section["held_out"], kp=float(section["kp"]),
        command_delay_s=float(section["command_delay_s"]),
        force_noise_n=float(section["force_noise_n"]),
        force_noise_rho=float(section["force_noise_rho"]),
        force_bias_n=float(section["force_bias_n"]))


def read_params(raw: dict[str, Any]) -> Params:
    """Check ``raw`` (the composed params) and read it into :class:`Params`."""
    validate_params(raw)
    encode, label = raw["encode"], raw["label"]
    models = {key: ModelParams(architecture=m["architecture"], split=m["split"],
                               learning_rate=float(m["learning_rate"]), epochs=int(m["epochs"]),
                               precision=m["precision"])
              for key, m in raw["models"].items()} if "models" in raw else None
    train = raw.get("train")
    gradcam = raw.get("gradcam")
    simulation = raw.get("simulation")
    return Params(
        dataset=_dataset(raw["dataset"]),
        encode=EncodeParams(colormap=encode["colormap"], block_size=int(encode["block_size"])),
        label=LabelParams(feature=label["feature"], threshold=float(label["threshold"]),
                          horizon=int(label["horizon"]),
                          heldout_horizon=int(label["heldout_horizon"])),
        models=models,
        train=None if train is None else TrainParams(
            seeds=tuple(int(s) for s in train["seeds"]), batch_size=int(train["batch_size"]),
            selection=train["selection"],
            validation_fraction=float(train["validation_fraction"]),
            workers=int(train["workers"])),
        gradcam=None if gradcam is None else GradcamParams(
            methods=tuple(gradcam["methods"]), batch_size=int(gradcam["batch_size"])),
        simulation=None if simulation is None else _simulation(simulation),
        trust=_trust(raw.get("trust")),
        aggregate=_aggregate(raw.get("aggregate")),
        raw=raw,
        explain_benchmark=None if "explain_benchmark" not in raw else
        explain_benchmark_params(raw["explain_benchmark"]),
    )
