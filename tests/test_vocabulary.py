"""The typed params vocabulary: the composed params read once, with exact values."""

from __future__ import annotations

import copy
from dataclasses import MISSING, fields

import pytest
from conftest import PROJECT_ROOT

from kinodyn.config import compose_params
from kinodyn.errors import ConfigError
from kinodyn.pipeline.params import (
    AggregateParams,
    BootstrapParams,
    DatasetParams,
    DiffParams,
    EncodeParams,
    ExplainBenchmarkParams,
    GradcamParams,
    LabelParams,
    ModelParams,
    SimulationParams,
    TrainParams,
    TransitionParams,
    TrustParams,
    read_params,
)

CUTTING = compose_params(PROJECT_ROOT / "conf", ["dataset=cutting"])
#: The simulation section (conf/config.yaml): the dataset and the robot fitted on real data.
CALIBRATED = SimulationParams(seed=0, n_trials=48, held_out="felt", kp=1.0, command_delay_s=0.05,
                              velocity_lag_s=0.06, tracking_damping=400.0, viscous_friction=60.0,
                              force_noise_n=(0.0119, 0.0578, 0.0119),
                              force_noise_slope=(-1.7, -1.75, -2.35),
                              position_noise_m=(2.5e-07, 3.0e-07, 4.5e-07), force_bias_n=0.45,
                              row_period_s=(0.0044, 0.0050), row_period_spread=0.2,
                              row_period_time_s=1.0, tick_clock_s=0.003, missed_tick=0.045)


def test_cutting_params_read_into_the_vocabulary() -> None:
    params = read_params(CUTTING)
    assert params.encode == EncodeParams(colormap="seismic", block_size=10)
    assert params.label == LabelParams(feature="p_z", threshold=5e-5, horizon=3,
                                       heldout_horizon=2)
    assert params.train == TrainParams(seeds=(0, 1, 2), batch_size=32, selection="refit",
                                       validation_fraction=0.2, workers=2)
    assert params.gradcam == GradcamParams(methods=("paper", "hirescam"), batch_size=256)
    assert params.simulation == CALIBRATED
    assert list(params.models or {}) == ["c1", "c2", "clstm", "gen_zucchini", "gen_potato",
                                         "gen_carrot"]
    assert (params.models or {})["c1"] == ModelParams(architecture="eventnet_c", split="random",
                                                      learning_rate=1e-3, epochs=25,
                                                      precision="float32")
    dataset = params.dataset
    assert (dataset.name, dataset.simulated, dataset.objects) == (
        "cutting", False, ("zucchini", "potato", "carrot"))
    assert (dataset.unknown_object_fold, dataset.generalization_split) == ("zucchini",
                                                                           "zucchini_out")
    assert dataset.layout.names == ("p_x", "p_y", "p_z", "F_x", "F_y", "F_z", "u_x", "u_y",
                                    "u_z")
    assert params.raw is CUTTING


def test_horizon_of_a_split() -> None:
    label = read_params(CUTTING).label
    assert label.horizon_of("random") == 3
    assert label.horizon_of("zucchini_out") == 2
    assert label.horizon_of("loo_potato") == 2
    assert label.max_horizon == 3


def test_values_are_frozen() -> None:
    params = read_params(CUTTING)
    with pytest.raises(AttributeError):
        params.encode.block_size = 7  # type: ignore[misc]


def test_reading_checks_first() -> None:
    bad = copy.deepcopy(CUTTING)
    bad["encode"]["block_size"] = 6
    with pytest.raises(ConfigError, match="encode.block_size must be an integer >= 7"):
        read_params(bad)


def test_pushing_is_simulated_with_its_own_horizons() -> None:
    params = read_params(compose_params(PROJECT_ROOT / "conf", ["dataset=pushing"]))
    assert params.dataset.simulated is True
    assert params.label == LabelParams(feature="p_y", threshold=8e-5, horizon=5,
                                       heldout_horizon=5)
    assert params.simulation == CALIBRATED


def test_trust_and_aggregate_sections_of_cutting() -> None:
    params = read_params(CUTTING)
    assert params.trust == TrustParams(
        models=("c1", "c2"), reduction_reference="c1",
        reduced=("reduced_net1", "reduced_net2", "reduced_net3"), max_samples=512,
        max_rank_correlation=0.5, label_randomisation_epochs=5,
        label_randomisation_samples=4000)
    assert params.aggregate == AggregateParams(
        threshold=0.7, compared=("c1", "c2", "clstm"),
        heldout=("gen_zucchini", "gen_potato", "gen_carrot"),
        transition=TransitionParams(trial="auto", block="auto", offsets=(-4, -1, 0, 1)),
        paper_f1={"c1": {"train": (0.85, 0.82), "test": (0.85, 0.85)},
                  "c2": {"train": (0.85, 0.82), "test": (0.84, 0.85)},
                  "clstm": {"train": (0.87, 0.82), "test": (0.83, 0.84)},
                  "gen_zucchini": {"train": (0.85, 0.82), "test": (0.91, 0.55)}},
        bootstrap=BootstrapParams(resamples=2000, seed=0))


def test_a_chosen_transition_block_is_an_integer() -> None:
    chosen = compose_params(PROJECT_ROOT / "conf", ["dataset=cutting",
                                                    "aggregate.transition.block=12"])
    transition = read_params(chosen).aggregate.transition  # type: ignore[union-attr]
    assert transition.block == 12 and transition.trial == "auto"


def test_sections_a_stage_does_not_read_may_be_absent() -> None:
    partial = {key: value for key, value in copy.deepcopy(CUTTING).items()
               if key not in ("trust", "aggregate", "gradcam", "simulation")}
    params = read_params(partial)
    assert (params.trust, params.aggregate, params.gradcam, params.simulation) == (
        None, None, None, None)



def _leaf_keys(node: dict, prefix: str = "") -> set[str]:
    """Dotted keys of a composed section's leaves (the paper's F1 table and a bag dataset's
    topic mapping are one leaf each)."""
    keys: set[str] = set()
    for key, value in node.items():
        if isinstance(value, dict) and key not in ("paper_f1", "topics"):
            keys |= _leaf_keys(value, f"{prefix}{key}.")
        else:
            keys.add(f"{prefix}{key}")
    return keys


def _field_keys(cls: type, section: str, composed: dict | None = None) -> set[str]:
    """Dotted keys (inside ``section``) that the fields of ``cls`` read; with ``composed``
    (the section's mapping), less the :data:`OPTIONAL_KEYS` that it leaves out."""
    keys: set[str] = set()
    for spec in fields(cls):
        at = spec.metadata["at"] or spec.name
        if composed is not None and at not in composed and f"{section}.{at}" in OPTIONAL_KEYS:
            assert spec.metadata["default"] is not MISSING, at
            continue
        nested = spec.metadata["section"]  # aggregate.transition and .bootstrap, dataset.bag
        keys |= ({f"{at}.{k}" for k in _field_keys(nested, f"{section}.{at}")} if nested
                 else {at})
    return keys


#: The keys a composition may leave out (their fields' defaults apply): a bag dataset's, which
#: the CSV datasets have not (so that their params, and every stage's, stay as they were).
OPTIONAL_KEYS = frozenset({"dataset.source", "dataset.bag"})


@pytest.mark.parametrize("dataset", ["cutting", "pushing", "pushing_joints", "smoke",
                                     "smoke_bags"])
def test_every_composed_key_is_one_field_and_every_field_a_composed_key(dataset) -> None:
    """The vocabulary and the composition name the same parameters: no key that no field reads
    (a typo in conf/, or a parameter read behind the vocabulary's back) and no field that
    conf/ does not set."""
    raw = compose_params(PROJECT_ROOT / "conf", [f"dataset={dataset}"])
    sections = {"dataset": DatasetParams, "encode": EncodeParams, "label": LabelParams,
                "train": TrainParams, "gradcam": GradcamParams, "simulation": SimulationParams,
                "trust": TrustParams, "aggregate": AggregateParams, "diff": DiffParams,
                "explain_benchmark": ExplainBenchmarkParams}
    assert set(raw) == {*sections, "models", "overrides"}
    for name, cls in sections.items():
        assert _leaf_keys(raw[name]) == _field_keys(cls, name, raw[name]), name
    for key, model in raw["models"].items():
        assert set(model) == _field_keys(ModelParams, f"models.{key}"), key
