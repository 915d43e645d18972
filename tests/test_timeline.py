"""Lead time and false alarms (docs/pipeline.md item 20) on hand-made trials, and the report's
timeline section on a small synthetic run."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
from conftest import PROJECT_ROOT
from matplotlib.image import imread

from kinodyn.config import compose_params
from kinodyn.learn.baselines import BaselinePrediction, SplitBaselines
from kinodyn.learn.experiment import RunSpec
from kinodyn.pipeline.artifacts import write_npz
from kinodyn.pipeline.params import read_params
from kinodyn.report.runs import RunResult, SideResult
from kinodyn.report.timeline import (
    TrialLead,
    block_ends,
    lead_summary,
    lead_table,
    seeds_lead_summary,
    timeline_section,
    trial_lead,
)

BLOCK_NS = 40_000_000  # 40 ms blocks
ENDS = np.arange(12, dtype=np.int64) * BLOCK_NS + 1000
LABEL = np.array([0, 0, 0, 1, 1, 1, 0, 0, 1, 1])
PREDICTED = np.array([0, 1, 0, 0, 1, 1, 1, 0, 0, 0])


def test_block_ends_are_the_last_rows_of_the_relative_blocks() -> None:
    # 35 rows, M = 10: relative blocks 0 and 1 are raw blocks 1 and 2 (rows 10-19, 20-29)
    assert block_ends(np.arange(35) * 7, 10).tolist() == [19 * 7, 29 * 7]


def test_lead_of_a_hand_made_trial() -> None:
    lead = trial_lead(np.arange(10), LABEL, PREDICTED, 2, ENDS)
    # the label rises at sample 3: the inhibition is at block 3 + H = 5; the run of C = 1 is
    # samples 3-5, first predicted 1 among them at sample 4: lead 5 - 4 = 1 block = 40 ms;
    # alarms start at samples 1 (label 0: false) and 4; the ten blocks span 10 x 40 ms
    assert lead == TrialLead(onset=5, warned=4, lead_blocks=1.0, lead_seconds=0.04, alarms=2,
                             false_alarms=1, seconds=0.4)


def test_a_missed_onset_and_a_trial_without_one() -> None:
    missed = trial_lead(np.arange(10), LABEL, np.zeros(10, dtype=int), 2, ENDS)
    assert (missed.onset, missed.warned, missed.alarms) == (5, None, 0)
    assert math.isnan(missed.lead_blocks) and math.isnan(missed.lead_seconds)
    inhibited = trial_lead(np.arange(10), np.ones(10, dtype=int), PREDICTED, 2, ENDS)
    assert (inhibited.onset, inhibited.warned, inhibited.false_alarms) == (None, None, 0)


def test_a_late_catch_is_a_negative_lead() -> None:
    predicted = np.array([0, 0, 0, 0, 0, 0, 0, 0, 0, 0])
    label = np.array([0, 1, 1, 1, 1, 1, 1, 0, 0, 0])
    predicted[5] = 1  # onset at block 1 + 2 = 3, caught at block 5
    lead = trial_lead(np.arange(10), label, predicted, 2, ENDS)
    assert (lead.lead_blocks, lead.lead_seconds) == (-2.0, -0.08)


def test_summary_medians_quartiles_and_alarm_rate() -> None:
    leads = [trial_lead(np.arange(10), LABEL, PREDICTED, 2, ENDS),
             TrialLead(7, 4, 3.0, 0.12, 1, 0, 0.2),
             TrialLead(5, None, math.nan, math.nan, 0, 0, 0.6)]
    summary = lead_summary(leads)
    assert summary == {
        "trials": 3, "with_onset": 3, "warned": 2,
        "lead_blocks_q25": 1.5, "lead_blocks_median": 2.0, "lead_blocks_q75": 2.5,
        "lead_seconds_q25": summary["lead_seconds_q25"], "lead_seconds_median": 0.08,
        "lead_seconds_q75": summary["lead_seconds_q75"],
        "false_alarms": 1, "false_alarms_per_minute": 1 / ((0.4 + 0.2 + 0.6) / 60)}
    assert math.isclose(summary["lead_seconds_q25"], 0.06)
    assert math.isclose(summary["lead_seconds_q75"], 0.10)
    assert math.isclose(summary["false_alarms_per_minute"], 50.0)


def test_the_seeds_pooled_with_their_mean_counts() -> None:
    """Seed 0 warns 3 blocks ahead, seed 1 misses the onset and raises one false alarm: the lead
    is seed 0's alone, the counts are the seeds' means, the alarm rate over both seeds'
    minutes."""
    seed_0 = [TrialLead(7, 4, 3.0, 0.12, 1, 0, 30.0)]
    seed_1 = [TrialLead(7, None, math.nan, math.nan, 2, 1, 30.0)]
    summary = seeds_lead_summary([seed_0, seed_1])
    assert {k: summary[k] for k in ("trials", "with_onset", "warned", "false_alarms", "seeds",
                                    "lead_blocks_median", "false_alarms_per_minute")} == {
        "trials": 1, "with_onset": 1.0, "warned": 0.5, "false_alarms": 0.5, "seeds": 2,
        "lead_blocks_median": 3.0, "false_alarms_per_minute": 1.0}
    assert lead_table({"C1": summary})["warned"].tolist() == ["0.5"]


def test_timeline_section_writes_the_table_and_two_figures(tmp_path: Path) -> None:
    params = compose_params(PROJECT_ROOT / "conf", ["dataset=cutting"])
    params["aggregate"]["compared"] = ["c1"]
    names = [f["name"] for f in params["dataset"]["features"]]
    trials = ["06_05/01", "06_05/02"]
    # 12 relative blocks of M = 10 per trial: 130 rows, one every 4 ms
    rows = pd.concat([pd.DataFrame({"trial": t, "stamp_ns": np.arange(130) * 4_000_000,
                                    **{n: np.sin(np.arange(130) / (i + 3)) for i, n in
                                       enumerate(names)}}) for t in trials], ignore_index=True)
    n = 9  # H = 3: samples 0 .. 12 - 3 - 1
    label, predicted = np.tile([0, 0, 1, 1, 1, 0, 0, 0, 0], 2), np.tile([0, 1, 1, 0, 0, 0, 0,
                                                                         0, 0], 2)
    maps = np.zeros((2 * n, 9, 10), dtype=np.float32)
    maps[:, 4, 3] = 1.0  # main feature F_y everywhere
    side = SideResult(label=label, predicted=predicted, maps=maps,
                      trial=np.repeat(trials, n), block=np.tile(np.arange(n), 2),
                      image_index=np.arange(2 * n))
    spec = RunSpec("c1", 0, "eventnet_c", "random", 1e-3, 1, 32, "last", 0.2)
    logits = np.stack([np.zeros(2 * n), predicted * 2.0 - 1.0], axis=1).astype(np.float32)
    write_npz(spec.run.explanation(tmp_path / "explanations"), {"test_logits": logits})
    def baseline(name: str, guess: np.ndarray) -> BaselinePrediction:
        return BaselinePrediction(name, side.trial, side.block, label, guess)

    # persistence guessing the label itself, the block summaries never C = 1
    baselines = {"random": SplitBaselines("random", baseline("persistence", label),
                                          baseline("block_summaries", np.zeros(2 * n, int)))}
    lines, metrics = timeline_section([RunResult(spec, {"test": side, "train": side})],
                                      read_params(params), rows, tmp_path / "explanations",
                                      tmp_path / "figures", baselines)
    # onset at sample 2: block 2 + 3 = 5, first correct C = 1 at sample 2: lead 3 blocks,
    # 3 x 40 ms; one alarm per trial (sample 1, label 0: false) in 2 x 9 blocks of 40 ms:
    # 2 / (0.72 s / 60) = 166.67 per minute. Persistence as the label: the same lead, no false
    # alarm; a baseline that never says C = 1 warns of nothing
    assert lines[-4:] == [
        "| model | test trials | with an onset | warned | lead, blocks: median [IQR] | "
        "lead, s: median [IQR] | false alarms / min |\n|---|---:|---|---|---|---|---:|\n"
        "| EventNetC1 | 2 | 2 | 2 | 3.0 [3.0, 3.0] | 0.120 [0.120, 0.120] | 166.67 |\n"
        "| baseline: persistence | 2 | 2 | 2 | 3.0 [3.0, 3.0] | 0.120 [0.120, 0.120] | 0.00 |\n"
        "| baseline: block summaries (boosted trees) | 2 | 2 | 0 | n/a | n/a | 0.00 |\n",
        "\nDashed blue: the first correct C = 1 prediction; solid red: the inhibition; the "
        "bottom strip marks each block's main feature (Grad-CAM).\n",
        "![timeline of test trial 06_05/01](figures/timeline_c1-s0_06_05_01.png)",
        "![timeline of test trial 06_05/02](figures/timeline_c1-s0_06_05_02.png)"]
    assert metrics["lead_time"]["EventNetC1"]["false_alarms"] == 2
    assert math.isclose(metrics["lead_time"]["EventNetC1"]["false_alarms_per_minute"],
                        2 / (2 * 9 * 0.04 / 60))
    for trial in ("06_05_01", "06_05_02"):
        assert imread(tmp_path / "figures" / f"timeline_c1-s0_{trial}.png").shape[:2] == (800,
                                                                                          1000)


def test_a_compared_model_that_was_not_trained_is_left_out(tmp_path: Path) -> None:
    """`aggregate.compared` names clstm, but the runs hold none of it (a user removed the
    model): the section covers the models that were trained, as every other section does."""
    params = compose_params(PROJECT_ROOT / "conf", ["dataset=cutting"])
    params["aggregate"]["compared"] = ["clstm"]
    rows = pd.DataFrame({"trial": ["06_05/01"] * 30, "stamp_ns": np.arange(30) * 4_000_000})
    lines, metrics = timeline_section([], read_params(params), rows, tmp_path, tmp_path)
    assert (lines, metrics) == ([], {"lead_time": {}})
