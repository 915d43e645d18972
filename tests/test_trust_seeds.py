"""The trust study over every seed: seed means, per-seed values and intervals over trials and
seeds, from two hand-made seed studies of three samples each (kinodyn.report.trust_seeds), and
how the trust and "Which explanation to believe" sections print them."""

from __future__ import annotations

import numpy as np
import pytest

from kinodyn.names.features import PAPER_FEATURES
from kinodyn.report.trust import trust_sections
from kinodyn.report.trust_seeds import model_trust_metrics, stated, trust_metrics
from kinodyn.report.uncertainty import Resampling


def _study(seed: int, trial: list[str], grad_cam: list[int], occlusion: list[int],
           drops: tuple[list[float], list[float]], random: list[float], spearman: float | None,
           passes: bool) -> dict:
    def deletion(method: str, rows: list[int], top: list[float]) -> dict:
        return {"method": method, "top_row_drop": float(np.mean(top)),
                "random_row_drop": float(np.mean(random)), "n": len(rows), "top_rows": rows,
                "top_drops": top, "random_drops": random}

    shares = {name: {f: 0.0 for f in PAPER_FEATURES.block_names} for name in
              ("Grad-CAM", "Occlusion")}
    shares["Grad-CAM"]["dp_x"] = 1.0
    shares["Occlusion"]["dp_y"] = 0.5 + seed / 4
    return {
        "run": f"c1-s{seed}", "seed": seed, "n_explained": len(trial),
        "samples": {"trial": trial, "block": list(range(len(trial)))},
        "method_agreement": [{"methods": "Grad-CAM vs Occlusion", "top_feature_agreement": 0.0,
                              "mean_spearman": spearman, "n_undefined": float(seed)}],
        "top_feature_shares": shares,
        "deletion": [deletion("Grad-CAM", grad_cam, drops[0]),
                     deletion("Occlusion", occlusion, drops[1])],
        "cascading_randomisation": [
            {"randomised": "classifier", "judged_spearman": 0.6 + seed / 10,
             "top_feature_agreement": 0.5, "share_distance": 0.1,
             "prediction_agreement": 1.0, "passes": False},
            {"randomised": "conv1", "judged_spearman": 0.1 * seed,
             "top_feature_agreement": 0.25, "share_distance": 0.3,
             "prediction_agreement": 0.5, "passes": passes}],
        "cascade_passes": passes,
        "label_randomisation": {"judged_spearman": 0.1 + seed / 10, "top_feature_agreement": 0.2,
                                "share_distance": 0.4, "true_label_train_accuracy": 0.9,
                                "permuted_label_train_accuracy": 0.55 + seed / 20,
                                "passes": True}}


# seed 0: trials a, a, b; top rows agree on samples 0 and 2. Seed 1: trials a, b, b; they agree
# on sample 0 only. Seed means: agreement (2/3 + 1/3) / 2 = 0.5.
STUDIES = [
    _study(0, ["a", "a", "b"], [0, 1, 2], [0, 2, 2], ([0.1, 0.2, 0.3], [0.3, 0.3, 0.6]),
           [0.0, 0.0, 0.3], 0.4, True),
    _study(1, ["a", "b", "b"], [1, 1, 1], [1, 0, 0], ([0.5, 0.2, 0.2], [0.6, 0.0, 0.3]),
           [0.1, 0.2, 0.3], None, False),
]
# resample 0 draws trial a twice, resample 1 trial b twice; both keep the two seeds
RESAMPLING = Resampling(("a", "b"), np.array([[2, 0], [0, 2]]), np.array([[1, 1], [1, 1]]),
                        0.95)


def _bounds(first: float, second: float) -> list[float]:
    """The 95% percentile interval of two resampled values, as numpy interpolates it."""
    low, high = sorted((first, second))
    return [low + 0.025 * (high - low), low + 0.975 * (high - low)]


def test_every_statement_is_a_seed_mean_with_its_per_seed_values_and_interval() -> None:
    entry = model_trust_metrics(STUDIES, RESAMPLING)
    assert entry["runs"] == ["c1-s0", "c1-s1"] and entry["n_explained"] == [3, 3]
    assert entry["methods"] == ["Grad-CAM", "Occlusion"]
    assert entry["cascade_passes"] == [True, False]
    assert entry["cascade_final_spearman"] == {"mean": pytest.approx(0.05),
                                               "per_seed": [0.0, 0.1]}
    assert entry["label_randomisation_spearman"]["per_seed"] == [0.1, 0.2]
    # a seed whose correlation is undefined is left out of the mean, not counted as 0
    assert entry["grad-cam_vs_occlusion_spearman"] == {"mean": 0.4, "per_seed": [0.4, None]}
    agreement = entry["grad-cam_vs_occlusion_top_feature_agreement"]
    assert agreement["per_seed"] == pytest.approx([2 / 3, 1 / 3]) and agreement["mean"] == 0.5
    # trial a alone: seed 0 agrees on 1 of its 2 samples, seed 1 on its 1: (1/2 + 1) / 2;
    # trial b alone: seed 0 on 1 of 1, seed 1 on 0 of 2: (1 + 0) / 2
    assert agreement["ci95"] == pytest.approx(_bounds(0.75, 0.5))
    top = entry["deletion_grad-cam_top_drop"]
    assert top["per_seed"] == pytest.approx([0.2, 0.3]) and top["mean"] == pytest.approx(0.25)
    # trial a: (0.15 + 0.5) / 2; trial b: (0.3 + 0.2) / 2
    assert top["ci95"] == pytest.approx(_bounds(0.325, 0.25))
    random = entry["deletion_occlusion_random_drop"]
    assert random["mean"] == pytest.approx(0.15)
    # trial a: (0 + 0.1) / 2; trial b: (0.3 + 0.25) / 2
    assert random["ci95"] == pytest.approx(_bounds(0.05, 0.275))


def test_without_a_resampling_there_is_no_interval_and_reduced_networks_keep_their_f1() -> None:
    trust = {"models": {"c1": STUDIES},
             "reduction": {"networks": [{"model": "reduced_net1", "test_f1_0": 0.8,
                                         "test_f1_1": 0.7}]}}
    metrics = trust_metrics(trust, {}, None)
    assert "ci95" not in metrics["c1"]["deletion_grad-cam_top_drop"]
    assert metrics["reduced_net1"] == {"test_f1_0": 0.8, "test_f1_1": 0.7}
    assert stated(metrics["c1"]["deletion_grad-cam_top_drop"]) == "0.250"
    assert stated({"mean": 0.5, "ci95": [0.25, 0.75]}, 2) == "0.50 [0.25, 0.75]"
    assert stated({"mean": None, "per_seed": [None]}) == "n/a"


def test_the_trust_section_prints_seed_means_and_how_many_seeds_pass() -> None:
    trust = {"models": {"c1": STUDIES},
             "settings": {"max_rank_correlation": 0.5, "label_randomisation_epochs": 5}}
    numbers = {"c1": model_trust_metrics(STUDIES, RESAMPLING)}
    text = "\n".join(trust_sections(trust, numbers, {}, None, PAPER_FEATURES))
    assert "### EventNetC1 (runs `c1-s0`, `c1-s1`; 3 test samples each)" in text
    assert "| classifier | 0.65 | 0.50 | 0.10 | 1.00 | 0 of 2 |" in text
    assert "| conv1 | 0.05 | 0.25 | 0.30 | 0.50 | 1 of 2 |" in text
    assert "The cascading check **passes at 1 of 2 seeds**." in text
    assert ("train accuracy 0.55, 0.60 against 0.90, 0.90 on true labels, per seed): rank "
            "correlation 0.10, 0.20, top-feature agreement 0.20, 0.20; the check passes at "
            "every seed (2).") in text
    assert "| Grad-CAM vs Occlusion | 0.50 [0.51, 0.74] | 0.40 | 1 |" in text
    # Occlusion's top row: dp_y on 50% of seed 0's samples and 75% of seed 1's
    assert "| Grad-CAM | 100 | 0 | 0 |" in text and "| Occlusion | 0 | 62 | 0 |" in text
    assert "Most frequent top row: Grad-CAM Δp_x; Occlusion Δp_y." in text
    assert "| Grad-CAM | 0.250 [0.252, 0.323] | 0.150 [0.056, 0.269] |" in text
