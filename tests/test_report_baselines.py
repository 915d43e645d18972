"""The baselines in the report (kinodyn.report.baselines): a model's standing against a
baseline from its paired intervals, the baseline's predictions of a model's own samples, and
the numbers and plain words of a toy report, by hand."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from test_uncertainty import run

from kinodyn.learn.baselines import BaselinePrediction, SplitBaselines
from kinodyn.report.baselines import (
    BaselineNumbers,
    baseline_numbers,
    baseline_section,
    on_samples,
    standing,
    verdict_lines,
)
from kinodyn.report.intervals import resamplings


def record(first: float, first_excludes: bool, second: float, second_excludes: bool) -> dict:
    return {"test_f1_0": {"difference": first, "excludes_zero": first_excludes},
            "test_f1_1": {"difference": second, "excludes_zero": second_excludes}}


@pytest.mark.parametrize(("differences", "expected"), [
    ((0.1, True, 0.2, True), "beats"),
    ((0.1, True, -0.2, False), "beats"),  # above on one class, level on the other
    ((-0.1, True, 0.0, False), "falls below"),
    ((0.1, True, -0.2, True), "mixed against"),
    ((0.3, False, -0.3, False), "level with"),  # no interval excludes 0, however large
])
def test_standing_from_the_paired_intervals(differences, expected) -> None:
    assert standing(record(*differences)) == expected


def prediction(name: str, predicted: list[int]) -> BaselinePrediction:
    """Six samples, blocks 0..5, two of each trial A, B, C, labels 0, 1 in each trial (as
    test_uncertainty.run numbers its samples)."""
    return BaselinePrediction(name, np.array(["A", "A", "B", "B", "C", "C"]), np.arange(6),
                              np.array([0, 1] * 3), np.array(predicted))


def test_the_baseline_on_a_models_own_samples_in_their_order() -> None:
    base = prediction("persistence", [0, 0, 1, 1, 0, 1])
    part = on_samples(base, np.array(["C", "A"]), np.array([5, 0]))
    assert part.trial.tolist() == ["C", "A"] and part.block.tolist() == [5, 0]
    assert part.predicted.tolist() == [1, 0] and part.label.tolist() == [1, 0]
    with pytest.raises(ValueError, match="persistence: 1 samples it has no prediction of"):
        on_samples(base, np.array(["A", "A"]), np.array([0, 2]))  # B's


def test_a_perfect_model_beats_a_wrong_baseline_and_is_level_with_an_equal_one() -> None:
    label, trial = [0, 1] * 3, ["A", "A", "B", "B", "C", "C"]
    runs = {"c1": [run("c1", s, label, label, trial) for s in (0, 1)]}
    samples = resamplings(runs, 200, 0)
    scores = {"c1": {"test_f1_0": {"mean": 1.0}, "test_f1_1": {"mean": 1.0}}}
    baselines = {"random": SplitBaselines("random", prediction("persistence", [1, 0] * 3),
                                          prediction("block_summaries", label))}
    numbers = baseline_numbers(baselines, runs, samples, scores)
    assert numbers.table.to_dict(orient="records") == [
        {"baseline": "persistence", "split": "random", "test F1 C=0": "0.00 [0.00, 0.00]",
         "test F1 C=1": "0.00 [0.00, 0.00]", "test samples": 6},
        {"baseline": "block summaries (boosted trees)", "split": "random",
         "test F1 C=0": "1.00 [1.00, 1.00]", "test F1 C=1": "1.00 [1.00, 1.00]",
         "test samples": 6}]
    versus = numbers.metrics["versus"]["c1"]
    assert versus["persistence"]["test_f1_1"] == {"difference": 1.0, "ci95": [1.0, 1.0],
                                                  "excludes_zero": True}
    assert versus["persistence"]["standing"] == "beats"
    assert versus["block_summaries"]["test_f1_0"] == {"difference": 0.0, "ci95": [0.0, 0.0],
                                                      "excludes_zero": False}
    assert versus["block_summaries"]["standing"] == "level with"
    assert numbers.metrics["splits"]["random"]["persistence"]["test_f1_0"] == {
        "value": 0.0, "ci95": [0.0, 0.0]}
    lines = verdict_lines(numbers, {"c1": "EventNetC1"})
    assert lines[0].startswith("**Does any model beat persistence?** Yes: EventNetC1 beats it "
                               "on both classes. (Persistence: each sample predicted as the "
                               "state of its own block")
    assert lines[1].startswith("**Does any model beat block summaries (boosted trees)?** No: "
                               "EventNetC1 is level with it. (Block summaries")


def test_the_verdict_groups_the_models_by_standing_and_class() -> None:
    versus = {"c1": {"persistence": {**record(0.1, True, 0.0, False), "standing": "beats"}},
              "c2": {"persistence": {**record(0.1, True, 0.2, True), "standing": "beats"}},
              "clstm": {"persistence": {**record(0.1, True, 0.0, False), "standing": "beats"}},
              "gen_zucchini": {"persistence": {**record(0.0, False, -0.2, True),
                                               "standing": "falls below"}},
              "gen_carrot": {"persistence": {**record(0.1, True, -0.2, True),
                                             "standing": "mixed against"}}}
    numbers = BaselineNumbers(pd.DataFrame(), pd.DataFrame(), {"splits": {}, "versus": versus})
    titles = {"c1": "C1", "c2": "C2", "clstm": "CLSTM", "gen_zucchini": "Gen",
              "gen_carrot": "Gen carrot"}
    (line,) = verdict_lines(numbers, titles)
    assert line.startswith("**Does any model beat persistence?** Yes: C1 and CLSTM beat it on "
                           "C=0; C2 beats it on both classes; Gen falls below it on C=1; "
                           "Gen carrot is above it on one class and below it on the other. (")


def test_the_oracle_is_a_ceiling_a_model_reaches_when_level_with_it() -> None:
    label, trial = [0, 1] * 3, ["A", "A", "B", "B", "C", "C"]
    runs = {"p": [run("p", s, label, label, trial) for s in (0, 1)]}
    scores = {"p": {"test_f1_0": {"mean": 1.0}, "test_f1_1": {"mean": 1.0}}}
    baselines = {"random": SplitBaselines("random", prediction("persistence", [1, 0] * 3),
                                          prediction("block_summaries", [1, 0] * 3),
                                          prediction("hidden_state", label))}
    numbers = baseline_numbers(baselines, runs, resamplings(runs, 200, 0), scores)
    assert numbers.table["baseline"].tolist()[-1] == "hidden-state oracle (SIMULATED)"
    assert numbers.metrics["versus"]["p"]["hidden_state"]["standing"] == "level with"
    lines = verdict_lines(numbers, {"p": "EventNetP"})
    assert lines[2].startswith("**Does any model reach the hidden-state oracle (SIMULATED)?** "
                               "Yes: EventNetP is level with it. (")
    text = "\n".join(baseline_section(numbers, 200))
    assert ("no image. What no image model can be expected to beat: **hidden-state oracle "
            "(SIMULATED)**, the same trees on what only the simulator knows") in text
    # without the oracle, the section names only the two floors
    floors = {"random": SplitBaselines("random", baselines["random"].persistence,
                                       baselines["random"].block_summaries)}
    plain = "\n".join(baseline_section(baseline_numbers(floors, runs, resamplings(runs, 200, 0),
                                                        scores), 200))
    assert "oracle" not in plain and "no image. Both predict the models' test samples" in plain
    assert "Each predicts the models' test samples (one per labelled block) of the same split; "\
        "none has a seed." in text
