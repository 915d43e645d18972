"""The cluster bootstrap: known answers on hand-made trials (docs/pipeline.md item 19)."""

from __future__ import annotations

import numpy as np
import pytest

from kinodyn.evaluation import f1_per_class, feature_utilisation
from kinodyn.learn.baselines import BaselinePrediction
from kinodyn.learn.experiment import RunSpec
from kinodyn.names.features import PAPER_FEATURES
from kinodyn.report.intervals import (
    agreement_intervals,
    baseline_difference_record,
    f1_differences,
    f1_intervals,
    resamplings,
    utilisation_intervals,
)
from kinodyn.report.metrics import comparison
from kinodyn.report.runs import RunResult, SideResult
from kinodyn.report.uncertainty import (
    draw_resampling,
    f1_from_confusion,
    interval,
    seed_mean_f1,
    trial_confusion,
)


def run(model: str, seed: int, label, predicted, trial, main_rows=None) -> RunResult:
    n = len(label)
    maps = np.zeros((n, 9, 10), dtype=np.float32)
    maps[np.arange(n), main_rows if main_rows is not None else [0] * n, 3] = 1.0
    side = SideResult(label=np.array(label), predicted=np.array(predicted), maps=maps,
                      trial=np.array(trial), block=np.arange(n), image_index=np.arange(n))
    spec = RunSpec(model=model, seed=seed, architecture="eventnet_c", split="random",
                   learning_rate=1e-3, epochs=1, batch_size=32, selection="validation",
                   validation_fraction=0.2)
    return RunResult(spec, {"train": side, "test": side})


# trial A: four samples of class 0, all right; trial B: two of class 1, one predicted 0
TWO_TRIALS = {"label": [0, 0, 0, 0, 1, 1], "predicted": [0, 0, 0, 0, 0, 1],
              "trial": ["A"] * 4 + ["B"] * 2}


def test_confusion_per_trial_and_f1_as_sklearn() -> None:
    confusion = trial_confusion(np.array(TWO_TRIALS["label"]),
                                np.array(TWO_TRIALS["predicted"]),
                                np.array(TWO_TRIALS["trial"]), ["A", "B"])
    assert confusion.tolist() == [[[4, 0], [0, 0]], [[0, 0], [1, 1]]]
    rng = np.random.default_rng(3)
    label, predicted = rng.integers(0, 2, 50), rng.integers(0, 2, 50)
    pooled = trial_confusion(label, predicted, np.array(["t"] * 50), ["t"])[0]
    assert f1_from_confusion(pooled).tolist() == pytest.approx(f1_per_class(label, predicted))
    # a class with no true and no predicted sample scores 0, as f1_per_class
    assert f1_from_confusion(np.array([[3, 0], [0, 0]])).tolist() == [1.0, 0.0]


def test_two_trials_interval_ends_by_hand() -> None:
    # resamples AA (p 1/4), AB (1/2), BB (1/4):
    #   AA: class 0 8/8 right -> F1_0 = 1; no class-1 sample -> F1_1 = 0
    #   AB: F1_0 = 2*4 / (4 true + 5 predicted) = 8/9; F1_1 = 2*1 / (2 + 1) = 2/3
    #   BB: F1_0 = 0 / (0 + 2) = 0; F1_1 = 2*2 / (4 + 2) = 2/3
    # with 2,000 draws each end holds ~500 of them: the 2.5 % and 97.5 % quantiles are the
    # extreme values, the median is AB's
    resampling = draw_resampling(TWO_TRIALS["trial"], 1, 2000, seed=0, level=0.95)
    confusion = trial_confusion(np.array(TWO_TRIALS["label"]),
                                np.array(TWO_TRIALS["predicted"]),
                                np.array(TWO_TRIALS["trial"]), resampling.trials)
    values = seed_mean_f1(confusion[None], resampling)
    low, high = interval(values, 0.95)
    assert low.tolist() == [0.0, 0.0]
    assert high.tolist() == [1.0, pytest.approx(2 / 3)]
    assert np.median(values, axis=0).tolist() == pytest.approx([8 / 9, 2 / 3])
    assert resampling.trial_weights.sum(1).tolist() == [2] * 2000


def test_one_trial_gives_intervals_of_width_zero() -> None:
    runs = [run("c1", 0, [0, 0, 1, 1, 1], [0, 1, 1, 1, 0], ["A"] * 5)]
    samples = resamplings({"c1": runs}, 500, seed=0)
    f1 = f1_per_class(np.array([0, 0, 1, 1, 1]), np.array([0, 1, 1, 1, 0]))
    # class 0: 2*1 / (2 + 2) = 0.5; class 1: 2*2 / (3 + 3) = 2/3
    assert f1 == pytest.approx((0.5, 2 / 3))
    assert f1_intervals(runs, samples["random"]) == [[pytest.approx(0.5)] * 2,
                                                     [pytest.approx(2 / 3)] * 2]


def test_identical_models_differ_by_exactly_zero() -> None:
    a = [run("c1", s, **TWO_TRIALS) for s in (0, 1, 2)]
    b = [run("c2", s, **TWO_TRIALS) for s in (0, 1, 2)]
    model_runs = {"c1": a, "c2": b}
    samples = resamplings(model_runs, 2000, seed=0)
    (record,) = f1_differences(model_runs, [("c1", "c2")], samples,
                               {"c1": (0.5, 0.5), "c2": (0.5, 0.5)})
    for k in (0, 1):
        assert record[f"test_f1_{k}"] == {"difference": 0.0, "ci95": [0.0, 0.0],
                                          "excludes_zero": False}


def test_a_model_right_on_every_trial_beats_one_wrong_on_every_trial() -> None:
    label = [0, 1, 0, 1, 0, 1]
    trial = ["A", "A", "B", "B", "C", "C"]
    right = {"c1": [run("c1", 0, label, label, trial)]}
    wrong = [run("c2", 0, label, [1, 0, 1, 0, 1, 0], trial)]
    model_runs = right | {"c2": wrong}
    (record,) = f1_differences(model_runs, [("c1", "c2")], resamplings(model_runs, 200, 0),
                               {"c1": (1.0, 1.0), "c2": (0.0, 0.0)})
    assert record["test_f1_0"] == {"difference": 1.0, "ci95": [1.0, 1.0],
                                   "excludes_zero": True}


def test_seed_resampling_spreads_the_mean_over_the_seeds() -> None:
    # one trial, two seeds: F1_0 of seed 0 is 1, of seed 1 is 0 (it predicts every sample 1);
    # a resample draws the seeds {0, 0}, {0, 1} or {1, 1}: means 1, 0.5, 0
    label = [0, 0, 1]
    runs = [run("c1", 0, label, label, ["A"] * 3), run("c1", 1, label, [1, 1, 1], ["A"] * 3)]
    samples = resamplings({"c1": runs}, 2000, seed=1)
    assert f1_intervals(runs, samples["random"])[0] == [0.0, 1.0]


def test_the_same_seed_draws_the_same_resamples() -> None:
    first = draw_resampling(["A", "B", "C"], 3, 50, seed=7, level=0.95)
    again = draw_resampling(["C", "B", "A", "A"], 3, 50, seed=7, level=0.95)
    assert first.trials == again.trials == ("A", "B", "C")
    assert np.array_equal(first.trial_weights, again.trial_weights)
    assert np.array_equal(first.seed_weights, again.seed_weights)


def test_utilisation_interval_of_one_trial_is_its_share() -> None:
    label, predicted, rows = [0, 0, 0, 1], [0, 0, 0, 1], [2, 2, 5, 8]
    runs = [run("c1", 0, label, predicted, ["A"] * 4, main_rows=rows)]
    samples = resamplings({"c1": runs}, 100, 0)
    bounds = utilisation_intervals(runs, PAPER_FEATURES, samples["random"])
    share = feature_utilisation(runs[0].sides["test"].maps, np.array(label),
                                np.array(predicted), PAPER_FEATURES.block_names)
    tp = share[share["outcome"] == "TP"].set_index("feature")["share"]
    # TP: rows 2, 2, 5 -> dp_z 2/3, F_z 1/3; TN: row 8 -> u_z 1
    assert bounds["TP"]["dp_z"] == [pytest.approx(2 / 3)] * 2 == [pytest.approx(tp["dp_z"])] * 2
    assert bounds["TP"]["F_z"] == [pytest.approx(1 / 3)] * 2
    assert bounds["TN"]["u_z"] == [1.0, 1.0]
    assert bounds["FP"]["u_z"] == [0.0, 0.0]  # no FP sample: share 0, as the point estimate


def test_agreement_interval_of_identical_runs_is_one() -> None:
    first = {"c1": run("c1", 0, **TWO_TRIALS), "c2": run("c2", 0, **TWO_TRIALS)}
    samples = resamplings({m: [r] for m, r in first.items()}, 300, 0)
    (record,) = agreement_intervals([first], [("c1", "c2")], samples["random"])
    assert record == {"models": "EventNetC1 vs EventNetC2", "prediction_agreement": [1.0, 1.0],
                      "main_feature_agreement": [1.0, 1.0]}


def baseline(name: str, label, predicted, trial) -> BaselinePrediction:
    return BaselinePrediction(name, np.array(trial), np.arange(len(label)), np.array(label),
                              np.array(predicted))


def test_a_model_predicting_as_the_baseline_differs_from_it_by_exactly_zero() -> None:
    runs = [run("c1", s, **TWO_TRIALS) for s in (0, 1, 2)]
    samples = resamplings({"c1": runs}, 2000, seed=0)
    same = baseline("persistence", **TWO_TRIALS)
    # the model's seed means are its F1: class 0 2*4 / (4 + 5) = 8/9, class 1 2*1 / (2 + 1)
    record = baseline_difference_record(runs, [same], samples["random"], (8 / 9, 2 / 3))
    for k in (0, 1):
        assert record[f"test_f1_{k}"] == {"difference": pytest.approx(0.0), "ci95": [0.0, 0.0],
                                          "excludes_zero": False}


def test_a_model_right_everywhere_beats_a_baseline_wrong_everywhere_on_every_resample() -> None:
    label = [0, 1, 0, 1, 0, 1]
    trial = ["A", "A", "B", "B", "C", "C"]
    runs = [run("c1", s, label, label, trial) for s in (0, 1)]
    wrong = baseline("persistence", label, [1, 0, 1, 0, 1, 0], trial)
    record = baseline_difference_record(runs, [wrong], resamplings({"c1": runs}, 200, 0)["random"],
                                        (1.0, 1.0))
    assert record["test_f1_0"] == {"difference": 1.0, "ci95": [1.0, 1.0], "excludes_zero": True}
    assert record["test_f1_1"] == {"difference": 1.0, "ci95": [1.0, 1.0], "excludes_zero": True}


def test_model_agreement_is_the_mean_over_paired_seeds() -> None:
    """C2's seed 1 predicts trial A's four samples the other way: against C1's seed 1 it
    agrees on 2 of 6 samples, seed 0 on all 6, so the seeds' mean is (1 + 1/3) / 2; its own two
    seeds agree on 1/3 as well."""
    flipped = {**TWO_TRIALS, "predicted": [1, 1, 1, 1, 0, 1]}
    model_runs = {"c1": [run("c1", s, **TWO_TRIALS) for s in (0, 1)],
                  "c2": [run("c2", 0, **TWO_TRIALS), run("c2", 1, **flipped)]}
    result = comparison(model_runs, ["c1", "c2"], PAPER_FEATURES)
    assert result["n_seeds"] == 2 and result["n_samples"] == 6
    assert result["agreement"]["prediction_agreement"].tolist() == [pytest.approx(2 / 3)]
    assert result["agreement"]["main_feature_agreement"].tolist() == [1.0]
    assert result["seed_baseline"].to_dict(orient="records") == [
        {"model": "EventNetC1", "seeds": "0, 1", "prediction_agreement": 1.0,
         "main_feature_agreement": 1.0},
        {"model": "EventNetC2", "seeds": "0, 1", "prediction_agreement": pytest.approx(1 / 3),
         "main_feature_agreement": 1.0}]
    seeds = [{m: runs[i] for m, runs in model_runs.items()} for i in (0, 1)]
    (record,) = agreement_intervals(seeds, [("c1", "c2")],
                                    resamplings(model_runs, 300, 0)["random"])
    # a resample drawing seed 1 twice and trial A alone agrees on nothing, seed 0 on all
    assert record["prediction_agreement"] == [0.0, 1.0]
