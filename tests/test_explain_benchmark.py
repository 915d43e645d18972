"""The ground-truth benchmark (docs/pipeline.md item 18): its scores on hand-built maps and
models, its tasks, the report's computed recommendation and (slow) the stage's own numbers."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch import nn

from kinodyn.explain.groundtruth import (
    area_under_precision_recall,
    method_maps,
    top_row_precision,
)
from kinodyn.explain.groundtruth_tasks import (
    Blocks,
    _marker,
    planted_task,
    run_benchmark,
    with_marker,
)
from kinodyn.explain.quantus_metrics import (
    cell_noise,
    infidelity,
    max_sensitivity,
    sparseness,
    uniform_noise,
)
from kinodyn.pipeline.params import ExplainBenchmarkParams
from kinodyn.report.believe import drawn_method, ground_truth_table, recommended

SETTINGS = ExplainBenchmarkParams(
    seed=0, n_trials=6, test_trials=2, epochs=4, learning_rate=1e-3, label_feature="p_y",
    label_threshold=8e-5, label_horizon=5, planted_row="F_y", planted_start=3, planted_width=4,
    amplitude=1.0, agreement=0.95, contrast=0.5, max_samples=512, ig_steps=16,
    methods=("paper", "hirescam", "released", "integrated_gradients", "occlusion", "random"))


def test_top_row_precision_counts_main_features_and_empty_maps_name_none() -> None:
    maps = np.array([[[0.0, 0.1], [0.2, 0.9]],     # main feature: row 1
                     [[0.5, 0.0], [0.1, 0.4]],     # row 0
                     [[-1.0, -2.0], [-0.5, -3.0]]])  # no positive cell: none
    assert top_row_precision(maps, 1) == pytest.approx(1 / 3)
    assert top_row_precision(maps, 0) == pytest.approx(1 / 3)


def test_area_under_precision_recall_hand_computed() -> None:
    """4 cells, one true. Ranked first: kept = 1, 2, 3, 4 cells for k in 1-25, 26-50, 51-75,
    76-100 %, so AUP = (1 + 1/2 + 1/3 + 1/4) / 4 and AUR = 1. Ranked last: found only when all
    4 are kept (k = 76..100): AUP = 25 * 1/4 / 100, AUR = 25 / 100."""
    truth = np.array([[True, False], [False, False]])
    rng = np.random.default_rng(0)
    first = area_under_precision_recall(np.array([[[4.0, 3.0], [2.0, 1.0]]]), truth, rng)
    assert first["aup"] == pytest.approx((1 + 1 / 2 + 1 / 3 + 1 / 4) / 4)
    assert first["aur"] == pytest.approx(1.0)
    last = area_under_precision_recall(np.array([[[-1.0, 3.0], [2.0, 1.0]]]), truth, rng)
    assert last["aup"] == pytest.approx(0.0625)
    assert last["aur"] == pytest.approx(0.25)
    with pytest.raises(ValueError, match="no true cell"):
        area_under_precision_recall(np.zeros((1, 2, 2)), np.zeros((2, 2), bool), rng)


class Linear(nn.Module):
    """logit_1 = sum of w * x over every input cell, logit_0 = 0."""

    def __init__(self, weight: torch.Tensor) -> None:
        super().__init__()
        self.weight = nn.Parameter(weight)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        one = (x * self.weight).flatten(1).sum(1)
        return torch.stack([torch.zeros_like(one), one], dim=1)


def test_integrated_gradients_and_occlusion_of_a_linear_model_are_weight_times_input() -> None:
    """For a linear logit both equal sum_c w_c (x_c - baseline_c) per cell: here w = 1 on
    channel 0, 2 on channel 1, 0 on channel 2, x = 1, baseline 0 -> 3 in every cell."""
    weight = torch.zeros(3, 2, 3)
    weight[0], weight[1] = 1.0, 2.0
    model = Linear(weight)
    images = torch.ones(2, 3, 2, 3)
    maps = method_maps(model, images, ["integrated_gradients", "occlusion", "random"],
                       torch.zeros(3, 2, 3), 8, np.random.default_rng(0))
    np.testing.assert_allclose(maps["integrated_gradients"], np.full((2, 2, 3), 3.0), rtol=1e-5)
    np.testing.assert_allclose(maps["occlusion"], np.full((2, 2, 3), 3.0), rtol=1e-6)
    assert maps["random"].shape == (2, 2, 3)
    with pytest.raises(ValueError, match="unknown explanation method 'guided': one of paper, "):
        method_maps(model, images, ["guided"], torch.zeros(3, 2, 3), 8,
                    np.random.default_rng(0))


def test_planted_task_writes_a_signed_zigzag_of_the_rows_spread() -> None:
    rng = np.random.default_rng(1)
    values = rng.random((40, 10, 9))
    blocks = Blocks(values, np.zeros(40, np.int64), np.arange(40) < 30)
    planted, labels, truth = planted_task(blocks, SETTINGS, np.random.default_rng(2))
    row = 4  # F_y
    spread = values[:30, :, row].std()
    delta = planted - values
    sign = 2 * labels - 1
    np.testing.assert_allclose(delta[:, 3:7, row],
                               spread * sign[:, None] * np.array([1, -1, 1, -1])[None, :])
    delta[:, 3:7, row] = 0
    assert not delta.any()  # every other cell untouched
    assert truth.sum() == 4 and truth[row, 3:7].all()
    assert 0 < labels.mean() < 1


def test_marker_row_and_its_agreement() -> None:
    labels = np.array([0, 1, 1, 0])
    marked = with_marker(np.zeros((4, 10, 9)), labels, 0.25)
    assert marked.shape == (4, 10, 10)
    np.testing.assert_array_equal(marked[:, 0, 9], [0.25, 0.75, 0.75, 0.25])
    assert (marked[:, :, 9] == marked[:, :1, 9]).all()  # constant over the block
    many = np.random.default_rng(0).integers(0, 2, 20000)
    agree = (_marker(many, 0.95, np.random.default_rng(1)) == many).mean()
    assert agree == pytest.approx(0.95, abs=0.01)


def _benchmark(scores: dict[str, tuple[float, float, float, float]]) -> dict:
    return {"planted": {"methods": {m: {"top_row_precision": s[0], "aup": s[1], "aur": s[2]}
                                    for m, s in scores.items()}},
            "shortcut": {"methods": {m: {"detection_rate": s[3]} for m, s in scores.items()}}}


def test_the_recommendation_is_computed_from_the_numbers() -> None:
    benchmark = _benchmark({"random": (1.0, 1.0, 1.0, 1.0), "paper": (0.4, 0.1, 0.5, 0.0),
                            "released": (0.8, 0.2, 0.6, 0.2), "hirescam": (0.6, 0.2, 0.6, 0.2)})
    table = ground_truth_table(benchmark)
    assert list(table["method"]) == ["paper", "hirescam", "released", "random"]  # baseline last
    assert table["score"].tolist() == pytest.approx([0.25, 0.4, 0.45, 1.0])
    assert recommended(table) == "released"  # the random baseline never is
    assert drawn_method(benchmark, ("paper", "hirescam")) == "hirescam"
    assert drawn_method(benchmark, ("paper",)) is None


@pytest.mark.slow
def test_benchmark_is_solvable_and_the_shortcut_is_used() -> None:
    result = run_benchmark(SETTINGS, 10, "seismic")
    assert result["planted"]["test_accuracy"] >= 0.95
    assert result["shortcut"]["accuracy_drop"] >= 0.1
    methods = result["planted"]["methods"]
    assert methods["hirescam"]["top_row_precision"] > methods["random"]["top_row_precision"]


def test_quantus_sparseness_is_the_gini_index_hand_computed() -> None:
    """Gini of sorted a_1..a_n: sum (2i - n - 1) a_i / (n sum a): one cell of four -> 3/4;
    (1, 2, 3, 4) -> (-3 - 2 + 3 + 12) / 40 = 1/4; their mean 1/2. Quantus adds 1e-7 to the
    sum."""
    one = np.array([[0.0, 0.0], [0.0, 1.0]])
    assert sparseness(np.stack([one, one])) == pytest.approx(0.75, abs=1e-6)
    ramp = np.array([[1.0, 2.0], [3.0, 4.0]])
    assert sparseness(np.stack([one, ramp])) == pytest.approx(0.5, abs=1e-6)


def test_captum_infidelity_of_a_linear_model_hand_computed() -> None:
    """logit_1 = sum_c sum_cells w_cell x, w = (1, 2, 3, 4) on every channel. Perturbation I = 1
    everywhere: f(x) - f(x - I) = 3 (1 + 2 + 3 + 4) = 30. The map w gives I . a = 30 (each
    cell's value on its 3 channels): infidelity 0. A zero map gives (0 - 30)^2 = 900; the map
    w / 2 gives (15 - 30)^2 = 225 unless normalised (then its scale is fitted: 0)."""
    cell = torch.tensor([[1.0, 2.0], [3.0, 4.0]])
    model = Linear(cell[None].repeat(3, 1, 1))
    images = torch.rand(2, 3, 2, 2, generator=torch.Generator().manual_seed(0))

    def ones(inputs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return torch.ones_like(inputs), inputs - 1

    w = np.repeat(cell.numpy()[None], 2, 0)
    targets = np.array([1, 1])
    assert infidelity(model, images, targets, w, ones, 2, False) == pytest.approx(0.0, abs=1e-6)
    assert infidelity(model, images, targets, 0 * w, ones, 2, False) == pytest.approx(900.0)
    assert infidelity(model, images, targets, w / 2, ones, 2, False) == pytest.approx(225.0)
    assert infidelity(model, images, targets, w / 2, ones, 2, True) == pytest.approx(0.0,
                                                                                  abs=1e-6)
    # a zero map has no scale to fit: factor 0, it predicts no change
    assert infidelity(model, images, targets, 0 * w, ones, 2, True) == pytest.approx(900.0)
    assert model.training  # mode restored
    noise, perturbed = cell_noise(0.1, 0)(images)
    assert torch.equal(noise[:, 0], noise[:, 2]) and torch.allclose(perturbed, images - noise)


def test_believe_section_states_the_computed_recommendation(tmp_path) -> None:
    from kinodyn.names.features import PAPER_FEATURES
    from kinodyn.report.believe import (
        BelieveInputs,
        ReportView,
        believe_metrics,
        believe_section,
    )

    benchmark = _benchmark({"paper": (0.4, 0.1, 0.5, 0.0), "hirescam": (0.6, 0.2, 0.6, 0.2),
                            "occlusion": (0.9, 0.2, 0.7, 0.3), "random": (0.1, 0.0, 0.5, 0.1)})
    benchmark["planted"].update(row="F_y", window=[3, 7], test_accuracy=0.99, n_test=100,
                                n_explained=50)
    benchmark["shortcut"].update(agreement=0.95, test_accuracy_marker_as_train=0.9,
                                 test_accuracy_marker_random=0.6, accuracy_drop=0.3)
    trust = {"models": {"c1": {
        "method_agreement": [{"methods": "Grad-CAM vs Occlusion", "top_feature_agreement": 0.4},
                             {"methods": "Grad-CAM vs HiResCAM", "top_feature_agreement": 0.5}],
        "deletion": [{"method": "Grad-CAM", "top_row_drop": 0.15, "random_row_drop": 0.03}]}}}
    inputs = BelieveInputs(benchmark, ("paper",), None, None)
    view = ReportView({}, PAPER_FEATURES, [], None, [], None)
    text = "\n".join(believe_section(inputs, trust, view, tmp_path))
    assert "**The numbers recommend Occlusion**: the highest score, 0.525, against 0.250" in text
    assert "| Grad-CAM | 0.400 | 0.100 | 0.500 | 0.000 | 0.250 |" in text  # paper's row first
    assert "| EventNetC1 | Grad-CAM | 0.150 | 0.030 | 0.400 |" in text
    assert "Fig. 5 is not redrawn: `gradcam.methods` lists no method besides" in text
    metrics = believe_metrics(inputs)
    assert metrics["recommended"] == "occlusion" and metrics["shortcut_accuracy_drop"] == 0.3


def test_captum_max_sensitivity_hand_computed() -> None:
    """e(x) = 2 x (channel 0), x = 1, d = 0.1 everywhere: ||2 d|| / ||2 x|| = 0.1 for every
    perturbation; an explanation that ignores x does not move: 0."""
    images = torch.ones(2, 3, 2, 2)

    def shift(x: torch.Tensor) -> torch.Tensor:
        return x + 0.1

    assert max_sensitivity(lambda x: 2 * x[:, 0], images, shift, 3) == pytest.approx(0.1)
    assert max_sensitivity(lambda x: torch.ones(len(x), 2, 2), images, shift, 3) == 0.0
    noisy = uniform_noise(0.02, 0)(images)
    assert (noisy - images).abs().max() <= 0.02 and not torch.equal(noisy, images)


def test_quantus_random_logit_hand_computed() -> None:
    """Two classes, so the 'random other class' is the other one. A map that is the class-0
    map negated for class 1 correlates -1 with it (Spearman); a class-blind map 1."""
    from kinodyn.explain.quantus_metrics import random_logit

    # (L, M) = (2, 4): Quantus matches the map's axes to the image's by size, so M != 3
    model = nn.Sequential(nn.Flatten(), nn.Linear(3 * 2 * 4, 2))
    images = np.random.default_rng(0).random((4, 3, 2, 4)).astype(np.float32)
    targets = np.array([0, 1, 1, 0])
    base = np.arange(8, dtype=np.float64).reshape(2, 4)

    def signed(_model, inputs, classes):
        return np.stack([base * (2 * c - 1) for c in classes])

    def blind(_model, inputs, classes):
        return np.stack([base for _ in classes])

    assert random_logit(model, signed, images, targets, 2, seed=0) == pytest.approx(-1.0)
    assert random_logit(model, blind, images, targets, 2, seed=0) == pytest.approx(1.0)
    assert model.training  # the caller's mode is restored


def test_quantus_efficient_mprt_hand_computed() -> None:
    """With 2 bins: the trained model's map has 3 cells at 0 and 1 at 1 (entropy
    H(3/4, 1/4) = 0.5623 nats), the re-initialised copy's 2 and 2 (ln 2 = 0.6931):
    the relative rise (0.6931 - 0.5623) / 0.5623 = 0.2326 for every sample."""
    from kinodyn.explain.quantus_metrics import efficient_mprt

    model = nn.Sequential(nn.Flatten(), nn.Linear(3 * 2 * 2, 2))
    images = np.random.default_rng(0).random((3, 3, 2, 2)).astype(np.float32)
    trained, randomised = np.array([[0.0, 0.0], [0.0, 1.0]]), np.array([[0.0, 1.0], [0.0, 1.0]])

    def explain(candidate, inputs, classes):
        return np.stack([trained if candidate is model else randomised for _ in classes])

    low = -(0.75 * np.log(0.75) + 0.25 * np.log(0.25))
    expected = (np.log(2) - low) / low
    assert expected == pytest.approx(0.2326, abs=1e-4)
    score = efficient_mprt(model, explain, images, np.zeros(3, dtype=np.int64), seed=0,
                           n_bins=2)
    assert score == pytest.approx(expected)
