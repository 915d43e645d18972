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
    precision_recall_bounds,
    row_agreement,
    row_occlusion,
    top_row_precision,
)
from kinodyn.explain.groundtruth_tasks import (
    Blocks,
    _marker,
    planted_task,
    planted_tasks,
    relies_on_marker,
    run_benchmark,
    with_marker,
)
from kinodyn.explain.groundtruth_verdict import (
    normalised,
    t_interval,
    tiers,
    tiers_sentence,
    verdict,
)
from kinodyn.explain.quantus_metrics import (
    cell_noise,
    infidelity,
    max_sensitivity,
    sparseness,
    uniform_noise,
)
from kinodyn.learn.training import seeded_model
from kinodyn.pipeline.params import ExplainBenchmarkParams
from kinodyn.report.believe import drawn_method, recommended

SETTINGS = ExplainBenchmarkParams(
    seeds=(0,), n_trials=6, test_trials=2, epochs=4, learning_rate=1e-3, label_feature="p_y",
    label_threshold=8e-5, label_horizon=5, planted_row="F_y", planted_start=3, planted_width=4,
    edge_start=8, edge_width=2, amplitude=1.0, agreement=0.95, contrast=0.5,
    min_accuracy_drop=0.1, max_samples=128, standard_samples=16, ig_steps=16,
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


def test_planted_tasks_write_a_signed_zigzag_or_offset_of_the_rows_spread() -> None:
    rng = np.random.default_rng(1)
    values = rng.random((40, 10, 9))
    blocks = Blocks(values, np.zeros(40, np.int64), np.arange(40) < 30)
    zigzag, edge, offset = planted_tasks(SETTINGS)
    assert (zigzag.name, edge.name, offset.name) == ("zigzag", "edge", "offset")
    assert (edge.pattern, edge.start, edge.width, offset.pattern) == ("zigzag", 8, 2, "offset")
    row = 4  # F_y
    spread = values[:30, :, row].std()
    for task, columns, pattern in ((zigzag, slice(3, 7), [1, -1, 1, -1]),
                                   (edge, slice(8, 10), [1, -1]), (offset, slice(3, 7), [1] * 4)):
        planted, labels, truth = planted_task(blocks, task, np.random.default_rng(2))
        delta = planted - values
        sign = 2 * labels - 1
        np.testing.assert_allclose(delta[:, columns, row],
                                   spread * sign[:, None] * np.array(pattern)[None, :])
        delta[:, columns, row] = 0
        assert not delta.any()  # every other cell untouched
        assert truth.sum() == len(pattern) and truth[row, columns].all()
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


def test_chance_levels_and_ceilings_of_the_precision_recall_areas_hand_computed() -> None:
    """4 cells, one true: kept = 1, 2, 3, 4 cells, 25 k each. Chance: precision 1/4 at every
    k, recall kept/4: AUP 1/4, AUR (1 + 2 + 3 + 4) / 16 = 0.625. Ceiling: the ranked-first map
    of the test above, AUP (1 + 1/2 + 1/3 + 1/4) / 4, AUR 1."""
    bounds = precision_recall_bounds(np.array([[True, False], [False, False]]))
    assert bounds["chance"] == pytest.approx({"aup": 0.25, "aur": 0.625})
    assert bounds["ceiling"] == pytest.approx({"aup": (1 + 1 / 2 + 1 / 3 + 1 / 4) / 4,
                                               "aur": 1.0})
    # random maps average to the chance levels (10 x 9 cells, 4 true, as the zigzag)
    truth = np.zeros((9, 10), bool)
    truth[4, 3:7] = True
    rng = np.random.default_rng(0)
    simulated = area_under_precision_recall(rng.random((4000, 9, 10)), truth, rng)
    exact = precision_recall_bounds(truth)["chance"]
    assert exact == pytest.approx({"aup": 4 / 90, "aur": 0.51})
    assert simulated == pytest.approx(exact, abs=0.005)
    assert normalised(0.5, 0.1, 0.9) == pytest.approx(0.5)
    assert normalised(0.1, 0.1, 0.9) == 0.0 and normalised(0.9, 0.1, 0.9) == pytest.approx(1.0)


def test_row_occlusion_is_exactly_additive_over_eventnetc_rows() -> None:
    """EventNetC's kernels are one row high and its classifier linear: occluding rows 0 and 1
    together drops the logit by the sum of their drops, and all rows' drops sum to
    logit(x) - logit(neutral)."""
    model = seeded_model("eventnet_c", 9, 10, seed=0)
    generator = torch.Generator().manual_seed(0)
    images = torch.rand(5, 3, 9, 10, generator=generator)
    neutral = torch.rand(3, 9, 10, generator=generator)
    target = torch.tensor([0, 1, 1, 0, 1])
    drops = row_occlusion(model, images, neutral, target)
    assert drops.shape == (5, 9)
    with torch.no_grad():
        logits = model(images).gather(1, target[:, None])[:, 0]
        both = images.clone()
        both[:, :, :2] = neutral[:, :2]
        pair = logits - model(both).gather(1, target[:, None])[:, 0]
        everything = logits - model(neutral.expand_as(images)).gather(1, target[:, None])[:, 0]
    np.testing.assert_allclose(drops[:, 0] + drops[:, 1], pair.numpy(), atol=1e-5)
    np.testing.assert_allclose(drops.sum(axis=1), everything.numpy(), atol=1e-5)
    assert model.training  # mode restored
    maps = np.zeros((3, 2, 2))
    maps[0, 1, 0], maps[1, 0, 1], maps[2] = 1.0, 1.0, -1.0  # rows 1, 0, none
    reference = np.array([[0.0, 2.0], [0.5, 0.1], [3.0, 0.0]])  # rows 1, 0, 0
    assert row_agreement(maps, reference) == pytest.approx(2 / 3)


def test_the_reliance_gate_at_its_threshold() -> None:
    assert relies_on_marker(0.169, SETTINGS) and relies_on_marker(0.1, SETTINGS)
    assert not relies_on_marker(0.014, SETTINGS)


def test_t_interval_hand_computed() -> None:
    """(0.4, -0.1, 0.0): mean 0.1, s = sqrt(0.07), t(0.975, 2) = 4.3027: 0.1 +- 0.6573."""
    interval = t_interval([0.4, -0.1, 0.0])
    assert interval["mean"] == pytest.approx(0.1)
    assert interval["low"] == pytest.approx(0.1 - 0.6573, abs=1e-4)
    assert interval["high"] == pytest.approx(0.1 + 0.6573, abs=1e-4)
    assert t_interval([0.3]) == {"mean": 0.3, "low": None, "high": None}


def test_tiers_from_paired_intervals_hand_made() -> None:
    """HiResCAM beats Grad-CAM by 0.1 at every seed (interval [0.1, 0.1]); occlusion differs
    from Grad-CAM by (0.4, -0.1, 0.0) (interval above) and from HiResCAM by (0.3, -0.2, -0.1):
    neither excludes 0. Every method beats the random map."""
    scores = {"paper": [0.5, 0.6, 0.7], "hirescam": [0.6, 0.7, 0.8],
              "occlusion": [0.9, 0.5, 0.7], "random": [0.0, 0.0, 0.0]}
    found = tiers(scores)
    assert found == [["hirescam", "occlusion"], ["paper"], ["random"]]
    assert tiers_sentence(found, scores) == (
        "HiResCAM and Occlusion are indistinguishable from each other; HiResCAM is better "
        "than Grad-CAM and random map; Occlusion is better than random map, indistinguishable "
        "from Grad-CAM; Grad-CAM is better than random map; random map is last.")
    assert tiers({"paper": [0.5], "hirescam": [0.9]}) == [["paper", "hirescam"]]  # one seed
    # Occlusion beats Grad-CAM by (0.1, 0.1), HiResCAM does not ((0.0, 0.1)): only occlusion's
    # clause says "better"; Grad-CAM beats the released one by (0.4, 0.4)
    two = {"paper": [0.5, 0.6], "hirescam": [0.5, 0.7], "released": [0.1, 0.2],
           "occlusion": [0.6, 0.7]}
    assert tiers(two) == [["hirescam", "occlusion"], ["paper"], ["released"]]
    assert tiers_sentence(tiers(two), two) == (
        "HiResCAM and Occlusion are indistinguishable from each other; Occlusion is better "
        "than Grad-CAM and Grad-CAM (released code); HiResCAM is indistinguishable from "
        "Grad-CAM and Grad-CAM (released code); Grad-CAM is better than Grad-CAM (released "
        "code); Grad-CAM (released code) is last.")


def _benchmark(values: dict[str, list[float]], shortcut: dict[str, list[float]],
               drops: list[float]) -> dict:
    """A benchmark of ``len(drops)`` seeds whose every metric's chance is 0 and ceiling 1
    (normalised = raw): each planted metric and row agreement ``values[m][seed]``, the
    shortcut task's row agreement ``shortcut[m][seed]`` and a detection rate of 1 (every map
    names the marker everywhere, which the score must not reward), the gate at 0.1."""
    bounds = {"chance": dict.fromkeys(("top_row_precision", "aup", "aur", "row_agreement",
                                       "detection_rate"), 0.0),
              "ceiling": dict.fromkeys(("top_row_precision", "aup", "aur", "row_agreement",
                                        "detection_rate"), 1.0)}
    seeds = list(range(len(drops)))
    tasks = {name: {"row": "F_y", "window": window, **bounds, "seeds": [
        {"seed": i, "test_accuracy": 1.0, "n_explained": 8,
         "methods": {m: dict.fromkeys(("top_row_precision", "aup", "aur", "row_agreement"),
                                      v[i]) for m, v in values.items()}} for i in seeds]}
        for name, window in (("zigzag", [3, 7]), ("edge", [8, 10]), ("offset", [3, 7]))}
    tasks["shortcut"] = {"agreement": 0.95, "min_accuracy_drop": 0.1, **bounds, "seeds": [
        {"seed": i, "accuracy_drop": drop, "relies": drop >= 0.1,
         "reference_detection_rate": 0.25,
         "methods": {m: {"detection_rate": 1.0, "row_agreement": shortcut[m][i]}
                     for m in values}} for i, drop in enumerate(drops)]}
    standard = {"task": "zigzag", "n_samples": 8, "seeds": [
        {"seed": i, "methods": {m: {"infidelity": {"random": 2.0, "occlusion": 0.5}.get(m, 2.0),
                                    "emprt": 1.0, "random_logit": 0.0, "max_sensitivity": 0.1,
                                    "sparseness": 0.5} for m in values}} for i in seeds]}
    return {"seeds": seeds, "tasks": tasks, "standard": standard}


def test_the_gate_leaves_the_non_relying_seeds_out_of_the_score() -> None:
    """Seed 0's model does not rely on the marker (drop 0.05): its score is the mean of the
    three planted tasks and the reference (0.5); seed 1's adds the shortcut's agreement with
    the reference, 0.4: (4 x 0.5 + 0.4) / 5 = 0.48. The detection rate (1.0 at both seeds) is
    not scored, nor is the shortcut task's agreement part of the reference."""
    benchmark = _benchmark({"hirescam": [0.5, 0.5]}, {"hirescam": [0.0, 0.4]}, [0.05, 0.3])
    found = verdict(benchmark)
    rows = found["methods"]["hirescam"]["per_seed"]
    assert "shortcut" not in rows[0] and rows[1]["shortcut"] == 0.4
    assert [r["reference"] for r in rows] == [0.5, 0.5]
    assert [r["score"] for r in rows] == pytest.approx([0.5, 0.48])
    assert found["methods"]["hirescam"]["intervals"]["shortcut"] == {
        "mean": 0.4, "low": None, "high": None}


TOY = {"paper": [0.5, 0.6, 0.7], "hirescam": [0.6, 0.7, 0.8], "occlusion": [0.9, 0.5, 0.7],
       "random": [0.0, 0.0, 0.0]}


def test_the_recommendation_and_the_drawn_method_come_from_the_tiers() -> None:
    """The shortcut's agreement equal to the values, every seed relying: the scores are
    :data:`TOY`'s, the tiers those of the test above."""
    benchmark = _benchmark(TOY, TOY, [0.3, 0.3, 0.3])
    found = verdict(benchmark)
    assert found["tiers"] == [["hirescam", "occlusion"], ["paper"], ["random"]]
    assert recommended(found) == "hirescam"  # the first of the top tier, never the baseline
    assert recommended(found, ("occlusion", "paper")) == "occlusion"
    assert drawn_method(benchmark, ("paper", "hirescam")) == "hirescam"
    assert drawn_method(benchmark, ("hirescam", "paper")) == "paper"  # down to tier 2
    assert drawn_method(benchmark, ("paper",)) is None


@pytest.mark.slow
def test_benchmark_is_solvable_and_the_shortcut_is_used() -> None:
    result = run_benchmark(SETTINGS, 10, "seismic")
    tasks = result["tasks"]
    for name in ("zigzag", "edge", "offset"):
        assert tasks[name]["seeds"][0]["test_accuracy"] >= 0.7, name
        methods = tasks[name]["seeds"][0]["methods"]
        assert methods["hirescam"]["top_row_precision"] > methods["random"]["top_row_precision"]
    shortcut = tasks["shortcut"]["seeds"][0]
    assert shortcut["accuracy_drop"] >= 0.1 and shortcut["relies"]
    assert set(result["standard"]["seeds"][0]["methods"]) == set(SETTINGS.methods)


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


def test_believe_section_reads_top_down_from_the_numbers(tmp_path) -> None:
    from kinodyn.names.features import PAPER_FEATURES
    from kinodyn.report.believe import (
        BelieveInputs,
        ReportView,
        believe_metrics,
        believe_section,
    )

    benchmark = _benchmark(TOY, TOY, [0.3, 0.05, 0.3])
    # the trust metrics (kinodyn.report.trust_seeds); a reduced network's entry is no model's
    trust = {"c1": {
        "runs": ["c1-s0", "c1-s1"], "methods": ["Grad-CAM", "Occlusion"],
        "grad-cam_vs_occlusion_top_feature_agreement": {"mean": 0.4, "ci95": [0.25, 0.55]},
        "deletion_grad-cam_top_drop": {"mean": 0.15, "ci95": [0.1, 0.2]},
        "deletion_grad-cam_random_drop": {"mean": 0.03, "ci95": [0.02, 0.04]},
        "deletion_occlusion_top_drop": {"mean": 0.25, "ci95": [0.2, 0.3]},
        "deletion_occlusion_random_drop": {"mean": 0.03, "ci95": [0.02, 0.04]}},
        "reduced_net1": {"test_f1_0": 0.8, "test_f1_1": 0.7}}
    inputs = BelieveInputs(benchmark, ("paper",), None, None)
    view = ReportView({}, PAPER_FEATURES, [], None, [], None)
    text = "\n".join(believe_section(inputs, trust, view, tmp_path))
    verdict_at = text.index("**Verdict** (tiers from paired 95% t intervals over 3 seeds")
    assert verdict_at < text.index("| method | tier | score |") < text.index(
        "**Reliance gate**") < text.index("Standard metrics, not scored")
    assert "The first of the top tier, HiResCAM, is the one the numbers recommend" in text
    # Grad-CAM: every component 0.5, 0.6, 0.7 (seed 1's shortcut left out): 0.6 +- 0.248
    assert "| Grad-CAM | 2 | 0.600 [0.352, 0.848] |" in text
    assert "| chance | 0.000 |" in text and "| ceiling | 1.000 |" in text
    assert ("seeds 0 (drop 0.300), 2 (drop 0.300) rely; seed 1 (drop 0.050) does not, and "
            "its shortcut component is left out of the score") in text
    assert "only 25% of the samples" in text
    assert "infidelity (lower is better): Occlusion (as a multiple of the random maps': " \
           "Grad-CAM 1.00x, HiResCAM 1.00x, Occlusion 0.25x)" in text
    assert ("| EventNetC1 | Grad-CAM | 0.150 [0.100, 0.200] | 0.030 [0.020, 0.040] | "
            "0.400 [0.250, 0.550] |") in text
    assert "| EventNetC1 | Occlusion | 0.250 [0.200, 0.300] | 0.030 [0.020, 0.040] | n/a |" in text
    assert "Reduced" not in text
    assert "Fig. 5 is not redrawn: `gradcam.methods` lists no method besides" in text
    metrics = believe_metrics(inputs)
    assert metrics["recommended"] == "hirescam"
    assert metrics["tiers"] == [["hirescam", "occlusion"], ["paper"], ["random"]]
    assert metrics["reliance_gate"] == {"min_accuracy_drop": 0.1,
                                        "relying": {"0": 0.3, "2": 0.3},
                                        "not_relying": {"1": 0.05}}
    assert metrics["tasks"]["zigzag"]["chance"]["aup"] == 0.0
    assert metrics["methods"]["paper"]["intervals"]["score"]["mean"] == pytest.approx(0.6)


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
