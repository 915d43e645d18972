"""The report's summary (kinodyn.report.summary): Table I against the paper and the lead time
in one sentence each, from hand-made numbers."""

from __future__ import annotations

from types import SimpleNamespace

from kinodyn.report.summary import lead_line, reference_line, table_line


def test_the_paper_values_inside_and_outside_the_intervals() -> None:
    scores = {"c1": {"test_f1_0": {"mean": 0.82, "ci95": [0.73, 0.89]},
                     "test_f1_1": {"mean": 0.84, "ci95": [0.76, 0.87]}},
              "gen_zucchini": {"test_f1_0": {"mean": 0.93, "ci95": [0.92, 0.94]},
                               "test_f1_1": {"mean": 0.55, "ci95": [0.46, 0.64]}},
              "p": {"test_f1_0": {"mean": 0.96, "ci95": [0.95, 0.98]},
                    "test_f1_1": {"mean": 0.61, "ci95": [0.42, 0.69]}}}
    numbers = SimpleNamespace(model_runs=dict.fromkeys(scores), metrics={"scores": scores})
    paper = {"c1": {"test": (0.85, 0.85)}, "gen_zucchini": {"test": (0.91, 0.55)}}
    assert table_line(numbers, paper) == (
        "**Table I against the paper.** 3 of the paper's 4 test F1 values lie inside this "
        "report's trial-level 95 % intervals; not EventNetGen (zucchini out)'s C=0 (0.91; here "
        "0.93 [0.92, 0.94]).\n")
    assert table_line(numbers, {"p": {"test": (0.97, 0.95)}}) == (
        "**Table I against the paper.** 1 of the paper's 2 test F1 values lies inside this "
        "report's trial-level 95 % intervals; not EventNetP's C=1 (0.95; here 0.61 [0.42, "
        "0.69]).\n")
    assert table_line(numbers, {}) is None  # a dataset the paper has no numbers for


def test_the_lead_of_every_row_that_warned() -> None:
    lead_time = {"EventNetC1": {"lead_blocks_median": 2.0, "lead_seconds_median": 0.081,
                                "warned": 6.6666667, "with_onset": 9},
                 "baseline: block summaries (boosted trees)": {"lead_blocks_median": None,
                                                                "warned": 0, "with_onset": 9}}
    assert lead_line(lead_time) == ("**Lead time** (median over the test trials' warned "
                                    "onsets, every seed): EventNetC1 2.0 blocks (0.081 s; 6.67 "
                                    "of 9 onsets warned).\n")
    assert lead_line({}) is None


def test_the_agreement_with_the_exact_reference_per_method_and_model() -> None:
    trust = {
        "c1": {"runs": ["c1-s0", "c1-s1"], "methods": ["Grad-CAM", "HiResCAM", "Occlusion"],
               "grad-cam_vs_occlusion_top_feature_agreement": {"mean": 0.354,
                                                               "ci95": [0.25, 0.455]},
               "hirescam_vs_occlusion_top_feature_agreement": {"mean": 0.52}},
        "c2": {"runs": ["c2-s0"], "methods": ["Grad-CAM", "HiResCAM", "Occlusion"],
               "grad-cam_vs_occlusion_top_feature_agreement": {"mean": None}},
        "reduced_net1": {"test_f1_0": 0.8, "test_f1_1": 0.7}}
    assert reference_line(trust) == (
        "**Against the exact reference on this dataset's models** (the trust study, every "
        "seed): how often a method's top row is row occlusion's, the exact per-row contribution "
        "to the logit for EventNetC (seed mean [95 % interval over test trials and seeds]): "
        "Grad-CAM EventNetC1 35% [25%, 46%]; HiResCAM EventNetC1 52%.\n")
    assert reference_line({"reduced_net1": {"test_f1_0": 0.8}}) is None
    assert reference_line(None) is None
