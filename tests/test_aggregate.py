"""Aggregation on hand-made runs: exact scores, the transition choice, byte-stable reports."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import PROJECT_ROOT

from kinodyn.config import compose_params
from kinodyn.learn.experiment import RunSpec
from kinodyn.names.features import PAPER_FEATURES
from kinodyn.pipeline.artifacts import read_json, write_json
from kinodyn.pipeline.params import read_params
from kinodyn.report.aggregate import write_report
from kinodyn.report.metrics import (
    choose_transition,
    score_table,
    utilisation_of,
)
from kinodyn.report.runs import RunResult, SideResult


def side(labels, predicted, main_rows, trial="t/01"):
    n = len(labels)
    maps = np.zeros((n, 9, 10), dtype=np.float32)
    maps[np.arange(n), main_rows, 3] = 1.0
    return SideResult(label=np.array(labels), predicted=np.array(predicted), maps=maps,
                      trial=np.array([trial] * n), block=np.arange(n),
                      image_index=np.arange(n))


def run(model, seed, test_predicted, architecture="eventnet_c"):
    labels = [0, 0, 0, 1, 1, 1, 1, 0]
    spec = RunSpec(model=model, seed=seed, architecture=architecture, split="random",
                   learning_rate=1e-3, epochs=1, batch_size=32, selection="validation",
                   validation_fraction=0.2)
    return RunResult(spec, {"train": side(labels, labels, [2] * 8),
                            "test": side(labels, test_predicted, [2, 2, 8, 8, 8, 8, 5, 2])})


def test_score_table_exact_f1():
    # seed 0: pred 0,0,1,1,1,0,1,0 vs true 0,0,0,1,1,1,1,0 -> class 0: TP 3, FP 1, FN 1 -> 0.75;
    # class 1: TP 3, FP 1, FN 1 -> 0.75. seed 1 predicts perfectly: 1.0 / 1.0.
    runs = [run("c1", 0, [0, 0, 1, 1, 1, 0, 1, 0]), run("c1", 1, [0, 0, 0, 1, 1, 1, 1, 0])]
    table, metrics = score_table(runs, {"c1": {"test": [0.85, 0.85]}})
    assert metrics["c1"]["test_f1_0"]["per_seed"] == [0.75, 1.0]
    assert metrics["c1"]["test_f1_0"]["mean"] == 0.875
    assert metrics["c1"]["test_f1_1"]["std"] == pytest.approx(np.std([0.75, 1.0], ddof=1))
    assert table.loc[0, "test F1 C=0"] == "0.88 ± 0.18 (0.85)"
    assert table.loc[0, "train F1 C=0"] == "1.00 ± 0.00"
    # confusion, seed mean: TP (3+4)/2, TN (3+4)/2, FP (1+0)/2, FN (1+0)/2 -> printed rounded
    assert metrics["c1"]["test_confusion_per_seed"] == [
        {"TP": 3, "TN": 3, "FP": 1, "FN": 1}, {"TP": 4, "TN": 4, "FP": 0, "FN": 0}]


def test_utilisation_is_the_seed_mean_share():
    runs = [run("c1", 0, [0, 0, 1, 1, 1, 0, 1, 0]), run("c1", 1, [0, 0, 0, 1, 1, 1, 1, 0])]
    utilisation, totals = utilisation_of(runs, "test", PAPER_FEATURES)
    share = utilisation.set_index(["outcome", "feature"])["share"]
    # seed 0 TP = samples 0, 1, 7 (rows 2, 2, 2) -> dp_z 1.0; seed 1 TP = 0, 1, 2, 7 -> rows
    # 2, 2, 8, 2 -> dp_z 0.75, u_z 0.25. Mean: dp_z 0.875, u_z 0.125.
    assert share[("TP", "dp_z")] == 0.875 and share[("TP", "u_z")] == 0.125
    assert totals == {"TP": 4, "TN": 4, "FP": 0, "FN": 0}  # (3+4)/2 = 3.5 rounds to 4


def test_transition_is_the_first_covered_zero_to_one_switch():
    first = run("c1", 0, [0] * 8)
    # labels 0,0,0,1,1,1,1,0: the only 0 -> 1 switch is at block 3; offsets -1, 0, +1 covered
    assert choose_transition({"c1": first}, [-1, 0, 1], "auto", "auto") == ("t/01", 3)
    with pytest.raises(ValueError, match="no transition"):
        choose_transition({"c1": first}, [-4, 0], "auto", "auto")  # b - 4 < 0 not covered


# the cutting composition with the hand-made runs' settings: two seeds, C1 and C2 compared
PARAMS = read_params(compose_params(PROJECT_ROOT / "conf", [
    "dataset=cutting", "dataset.name=toy", "train.seeds=[0,1]", "aggregate.compared=[c1,c2]",
    "aggregate.heldout=[]", "aggregate.transition.offsets=[-1,0,1]", "~aggregate.paper_f1"]))


def test_report_is_byte_stable(tmp_path):
    runs = [run(m, s, [0, 0, 1, 1, 1, 0, 1, 0] if s == 0 else [0, 0, 0, 1, 1, 1, 1, 0])
            for m in ("c1", "c2") for s in (0, 1)]
    params = PARAMS
    visual = {"random": np.full((8, 3, 9, 10), 0.5, dtype=np.float32)}
    curves = {f"{m}-s{s}": [{"epoch": 1, "train_loss": 0.5, "val_loss": 0.4, "val_macro_f1": 0.8,
                             "selected": 1}] for m in ("c1", "c2") for s in (0, 1)}
    outputs = []
    for name in ("a", "b"):
        metrics = write_report(runs, params, visual, curves, tmp_path / name)
        # the stage's own writer (allow_nan=False), not json.dumps, which lets NaN through
        write_json(tmp_path / f"metrics_{name}.json", metrics)
        files = sorted(p for p in (tmp_path / name).rglob("*") if p.is_file())
        outputs.append({p.relative_to(tmp_path / name).as_posix(): p.read_bytes()
                        for p in files}
                       | {"metrics": (tmp_path / f"metrics_{name}.json").read_bytes()})
    assert outputs[0] == outputs[1]
    assert set(outputs[0]) >= {"report.md", "figures/transition.png",
                               "figures/utilisation_test.png", "figures/training_c1.png"}
    report = outputs[0]["report.md"].decode()
    assert "| EventNetC1 | random | 2 | 1.00 ± 0.00 | 1.00 ± 0.00 | 0.88 ± 0.18 |" in report
    # one test trial, so only the seeds resample: F1_0 of seed 0 is 0.75, of seed 1 is 1.0,
    # a resample's mean is 0.75, 0.875 or 1.0 -> the interval is [0.75, 1.0]
    assert "| 0.88 ± 0.18 | [0.75, 1.00] | [0.75, 1.00] | 4 / 4 / 0 / 0 | 8 |" in report
    scores = read_json(tmp_path / "metrics_a.json")["scores"]["c1"]
    assert scores["test_f1_0"]["ci95"] == scores["test_f1_1"]["ci95"] == [0.75, 1.0]


def test_perfect_models_have_undefined_distances_not_nan(tmp_path):
    # both models predict every test sample right in every seed: no FP and no FN sample, so
    # the Jensen-Shannon distance of those outcomes is undefined -> null in the metrics JSON
    # (write_json refuses NaN), "n/a" in the report. TP (samples 3-6 -> rows 8, 8, 8, 5) and
    # TN (samples 0-2, 7 -> rows 2, 2, 8, 2) are equal for both models: distance 0.
    labels = [0, 0, 0, 1, 1, 1, 1, 0]
    runs = [run(m, s, labels) for m in ("c1", "c2") for s in (0, 1)]
    visual = {"random": np.full((8, 3, 9, 10), 0.5, dtype=np.float32)}
    metrics = write_report(runs, PARAMS, visual, {}, tmp_path / "report")
    write_json(tmp_path / "metrics.json", metrics)
    assert read_json(tmp_path / "metrics.json")["comparison"]["distance"] == [
        {"models": "EventNetC1 vs EventNetC2", "TP": 0.0, "TN": 0.0, "FP": None, "FN": None}]
    report = (tmp_path / "report" / "report.md").read_text()
    assert "| EventNetC1 vs EventNetC2 | 0.00 | 0.00 | n/a | n/a |" in report


def test_the_authors_protocol_is_marked_optimistic(tmp_path):
    runs = [run(m, s, [0, 0, 0, 1, 1, 1, 1, 0]) for m in ("c1", "c2") for s in (0, 1)]
    params = read_params(compose_params(PROJECT_ROOT / "conf", [
        "+experiment=authors_protocol", "train.seeds=[0,1]", "aggregate.compared=[c1,c2]",
        "aggregate.heldout=[]", "aggregate.transition.offsets=[-1,0,1]"]))
    visual = {"random": np.full((8, 3, 9, 10), 0.5, dtype=np.float32)}
    metrics = write_report(runs, params, visual, {}, tmp_path / "report")
    report = (tmp_path / "report" / "report.md").read_text()
    assert report.startswith("# Kinodynamic images: results on the real "
                             "cutting_authors_protocol data\n\n> **OPTIMISTIC.** Each run kept "
                             "the epoch of best macro-F1 on the *test* trials")
    assert "**Model selection (OPTIMISTIC).**" in report
    assert metrics["OPTIMISTIC"].startswith("the test set chose each run's epoch")


def test_dvc_plots_of_the_compared_models(tmp_path):
    runs = [run(m, s, [0, 0, 1, 1, 1, 0, 1, 0]) for m in ("c1", "c2") for s in (0, 1)]
    visual = {"random": np.full((8, 3, 9, 10), 0.5, dtype=np.float32)}
    write_report(runs, PARAMS, visual, {}, tmp_path / "report")
    plots = tmp_path / "report" / "plots"
    assert sorted(p.relative_to(plots).as_posix() for p in plots.rglob("*.json")) == [
        "confusion/c1.json", "confusion/c2.json", "utilisation/c1.json", "utilisation/c2.json"]
    # seed 0 of c1: true 0,0,0,1,1,1,1,0 predicted 0,0,1,1,1,0,1,0
    confusion = read_json(plots / "confusion" / "c1.json")
    assert confusion[2] == {"actual": "continues", "predicted": "inhibited"}
    assert confusion[5] == {"actual": "inhibited", "predicted": "continues"}
    assert len(confusion) == 8
    bars = {r["feature"]: r["share"] for r in read_json(plots / "utilisation" / "c1.json")}
    assert len(bars) == 4 * 9  # every outcome x feature row
    # both seeds: TP = samples 0, 1, 7 -> rows 2, 2, 2; TN = samples 3, 4, 6 -> rows 8, 8, 5
    assert bars["TP: Δp_z"] == 1.0 and bars["TP: u_z"] == 0.0
    assert bars["TN: u_z"] == pytest.approx(2 / 3) and bars["TN: F_z"] == pytest.approx(1 / 3)
