"""The explanation methods side by side (kinodyn.report.methods) on hand-made runs: the share
of samples where a method names Grad-CAM's main feature, and the model comparison redone with
each method's maps."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from test_aggregate import run, side

from kinodyn.names.features import PAPER_FEATURES
from kinodyn.report.intervals import resamplings
from kinodyn.report.methods import (
    method_metrics,
    method_views,
    methods_section,
    paper_agreement,
    side_by_side_table,
)
from kinodyn.report.metrics import comparison
from kinodyn.report.runs import RunResult

LABELS = [0, 0, 0, 1, 1, 1, 1, 0]


def with_test_rows(result: RunResult, main_rows: list[int]) -> RunResult:
    """The run with its test maps replaced: one positive cell per sample, in ``main_rows``."""
    test = side(LABELS, result.sides["test"].predicted.tolist(), main_rows)
    return replace(result, sides={**result.sides, "test": test})


def test_agreement_with_grad_cam_and_the_comparison_per_method(tmp_path) -> None:
    # Grad-CAM: both models name rows 2, 2, 8, 8, 8, 8, 5, 2 (run()'s test maps), predictions
    # perfect (TP and TN only). The method: C1 always row 2, C2 always row 8.
    paper = {"c1": [run("c1", 0, LABELS)], "c2": [run("c2", 0, LABELS)]}
    method = {"c1": [with_test_rows(paper["c1"][0], [2] * 8)],
              "c2": [with_test_rows(paper["c2"][0], [8] * 8)]}
    views = method_views(paper, {"hirescam": method}, ["c1", "c2"], PAPER_FEATURES)
    metrics = method_metrics(views, PAPER_FEATURES)
    # C1 keeps row 2 on samples 0, 1, 7 of 8; C2 keeps row 8 on samples 2, 3, 4, 5
    assert metrics["hirescam"]["main_feature_agreement_with_grad_cam"] == {
        "c1": {"mean": 3 / 8, "per_seed": [3 / 8]}, "c2": {"mean": 4 / 8, "per_seed": [4 / 8]}}
    agreement = metrics["hirescam"]["comparison"]["agreement"][0]
    assert agreement["prediction_agreement"] == 1.0 and agreement["main_feature_agreement"] == 0.0
    # C1 names dp_z (row 2) for every TN: share 1.0 there
    assert metrics["hirescam"]["utilisation"]["c1"]["TN"]["dp_z"] == 1.0
    paper_comparison = comparison(paper, ["c1", "c2"], PAPER_FEATURES)
    table = side_by_side_table(paper_comparison, views["hirescam"].comparison, "HiResCAM")
    row = table.iloc[0]
    assert row["models"] == "EventNetC1 vs EventNetC2"
    assert row["main feature, Grad-CAM"] == 1.0 and row["main feature, HiResCAM"] == 0.0
    # same maps under Grad-CAM: distance 0; rows 2 against 8: disjoint, distance 1; no FP
    assert row["JS TP, Grad-CAM / HiResCAM"] == "0.000 / 1.000"
    assert row["JS TN, Grad-CAM / HiResCAM"] == "0.000 / 1.000"
    assert row["JS FP, Grad-CAM / HiResCAM"] == "n/a / n/a"
    lines = "\n".join(methods_section(views, paper_comparison, ["c1", "c2"], PAPER_FEATURES,
                                      None, [], None, {"hirescam": "HiResCAM"}, tmp_path))
    assert ("(seed mean, its trial-level 95 % interval where computed, and each seed): "
            "EventNetC1 0.375 (0.375), EventNetC2 0.500 (0.500)." in lines)
    assert "| EventNetC1 vs EventNetC2 | 1.000 | 0.000 | 0.000 / 1.000 |" in lines
    assert not list(tmp_path.iterdir())  # no transition given: no figure


def test_the_transition_figure_is_drawn_per_method(tmp_path) -> None:
    paper = {"c1": [run("c1", 0, LABELS)]}
    method = {"c1": [with_test_rows(paper["c1"][0], [2] * 8)]}
    visual = np.zeros((8, 3, 9, 10), dtype=np.float32)
    views = method_views(paper, {"hirescam": method}, ["c1"], PAPER_FEATURES)
    lines = methods_section(views, None, ["c1"], PAPER_FEATURES, ("t/01", 3), [-1, 0], visual,
                            {"hirescam": "HiResCAM"}, tmp_path)
    assert (tmp_path / "transition_hirescam.png").stat().st_size > 0
    assert any("figures/transition_hirescam.png" in line for line in lines)
    assert not any("model comparison" in line for line in lines)  # one model: none


def test_agreement_with_grad_cam_over_every_seed_with_its_interval() -> None:
    """Seed 0's method maps are Grad-CAM's (agreement 1), seed 1's name row 2 everywhere (3 of
    8): the mean is 11/16; one test trial, so the interval resamples the seeds alone, whose
    draws give 1, 11/16 or 3/8."""
    paper = {"c1": [run("c1", s, LABELS) for s in (0, 1)]}
    method = {"c1": [paper["c1"][0], with_test_rows(paper["c1"][1], [2] * 8)]}
    samples = resamplings(paper, 400, 0)
    agreement = paper_agreement(paper, method, samples)["c1"]
    assert agreement == {"mean": 11 / 16, "per_seed": [1.0, 3 / 8], "ci95": [3 / 8, 1.0]}
