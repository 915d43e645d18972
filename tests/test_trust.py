"""Trust analyses of Grad-CAM: row helpers, randomisation checks, captum second opinions,
deletion test, reduced networks.

Most tests use a hand-weighted EventNetC that reads only feature row 4 (F_y) of colour
channel 0. With every parameter zero except

* ``conv1.weight[0, 0, 0, 2] = 1``  -> conv1 channel 0 at (i, j) = x0[i, j + 2],
* ``conv2.weight[0, 0, 0, 1] = 1``  -> conv2 channel 0 at (i, j) = x0[i, j + 3] (>= 0, so the
  LeakyReLU is the identity),
* ``conv3.weight[0, 0, 0, 0] = 1``  -> A_0(i, j) = x0[i, j + 3], j = 0..3; A_k = 0 for k > 0,
* classifier: +1 (class 1) / -1 (class 0) on the 4 positions of A_0's row 4,

the logits are ``(-s, s)`` with ``s = sum_{j=3..6} x0[4, j]``; images in [0, 1] with s > 0 are
predicted class 1 with probability ``sigmoid(2 s)``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from scipy.stats import spearmanr
from torch import nn

from kinodyn.evaluation import main_feature
from kinodyn.explain.attributions import (
    gradcam_maps,
    gradcam_rows,
    integrated_gradients_rows,
    neutral_image,
    occlusion_rows,
)
from kinodyn.explain.deletion import delete_rows, deletion_test
from kinodyn.explain.gradcam import (
    grad_cam,
    grad_cam_sequence,
    normalise_per_sample,
    upsample_width,
)
from kinodyn.explain.rows import (
    compare_methods,
    nan_mean,
    rank_correlation,
    row_scores,
    top_feature_agreement,
    top_feature_shares,
)
from kinodyn.explain.sanity import (
    EVENTNET_C_LAYERS_TOP_DOWN,
    cascading_randomisation,
    label_randomisation_check,
    layers_top_down,
    randomisation_frame,
)
from kinodyn.learn.models import EventNetC, EventNetCLSTM
from kinodyn.learn.reduced import (
    REDUCED_MODELS,
    ReducedNet1,
    ReducedNet2,
    ReducedNet3,
    build_reduced,
)
from kinodyn.learn.training import TrainConfig, seeded_model, train_classifier

torch.set_num_threads(1)

L, M, ROW = 9, 10, 4


def hand_model() -> EventNetC:
    """EventNetC reading only row 4 of channel 0 (see the module docstring)."""
    model = EventNetC(L, M)
    with torch.no_grad():
        for parameter in model.parameters():
            parameter.zero_()
        model.conv1.weight[0, 0, 0, 2] = 1.0
        model.conv2.weight[0, 0, 0, 1] = 1.0
        model.conv3.weight[0, 0, 0, 0] = 1.0
        weight = torch.zeros(2, 128, L, M - 6)
        weight[1, 0, ROW, :] = 1.0
        weight[0, 0, ROW, :] = -1.0
        model.classifier.weight.copy_(weight.flatten(1))
    return model


def row4_images(n: int = 32, seed: int = 0, bright_row4: bool = True) -> torch.Tensor:
    """``(n, 3, 9, 10)`` images; channels 1, 2 uniform in [0, 1]. ``bright_row4``: channel 0 is
    in [0.4, 0.5] except row 4, in [0.55, 0.6] (row 4 is the brightest row of channel 0);
    otherwise channel 0 is in [0.6, 1.0] except row 4, in [0.3, 0.4] (row 4 the dimmest)."""
    generator = torch.Generator().manual_seed(seed)
    images = torch.rand(n, 3, L, M, generator=generator)
    if bright_row4:
        images[:, 0] = 0.4 + 0.1 * torch.rand(n, L, M, generator=generator)
        images[:, 0, ROW] = 0.55 + 0.05 * torch.rand(n, M, generator=generator)
    else:
        images[:, 0] = 0.6 + 0.4 * torch.rand(n, L, M, generator=generator)
        images[:, 0, ROW] = 0.3 + 0.1 * torch.rand(n, M, generator=generator)
    return images


def row4_sum(images: torch.Tensor) -> np.ndarray:
    """s = sum_{j=3..6} x0[4, j] of each image, ``(N,)`` float64."""
    return images[:, 0, ROW, 3:7].to(torch.float64).sum(dim=1).numpy()


def sigmoid(value: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-value))


def state_copy(model: nn.Module) -> dict[str, torch.Tensor]:
    return {name: value.clone() for name, value in model.state_dict().items()}


# --------------------------------------------------------------------------- row helpers


def test_row_scores_are_row_maxima_and_their_argmax_is_the_main_feature() -> None:
    maps = np.array([[[0.0, 1.0, 0.5], [0.2, 0.2, 0.9]]])
    np.testing.assert_array_equal(row_scores(maps), [[1.0, 0.9]])
    # ties: rows 1 and 2 share the maximum -> both pick the lowest row, 1
    tied = np.array([[[0.0, 0.1], [0.7, 0.2], [0.3, 0.7]]])
    assert row_scores(tied).argmax(axis=1).tolist() == main_feature(tied).tolist() == [1]
    rng = np.random.default_rng(0)
    random_maps = rng.integers(0, 4, size=(50, 9, 10)).astype(np.float64)  # many ties
    assert row_scores(random_maps).argmax(axis=1).tolist() == main_feature(random_maps).tolist()
    with pytest.raises(ValueError):
        row_scores(np.ones((2, 3)))


def test_rank_correlation_exact_values_and_constant_rows() -> None:
    a = np.array([[1.0, 2.0, 3.0, 4.0], [1.0, 2.0, 3.0, 4.0], [1.0, 1.0, 2.0, 3.0],
                  [5.0, 5.0, 5.0, 5.0]])
    b = np.array([[1.0, 3.0, 2.0, 4.0], [4.0, 3.0, 2.0, 1.0], [1.0, 2.0, 3.0, 4.0],
                  [1.0, 2.0, 3.0, 4.0]])
    result = rank_correlation(a, b)
    # 1 - 6 * sum d^2 / (n (n^2 - 1)) = 1 - 6 * 2 / 60 = 0.8 ; reversed -> -1
    # ties: ranks (1.5, 1.5, 3, 4) vs (1, 2, 3, 4): centred dot 4.5, norms sqrt(4.5) sqrt(5)
    np.testing.assert_allclose(result[:3], [0.8, -1.0, 4.5 / math.sqrt(4.5 * 5.0)], atol=1e-12)
    assert math.isnan(result[3])
    for row in range(3):
        assert result[row] == pytest.approx(spearmanr(a[row], b[row]).statistic, abs=1e-12)
    mean, undefined = nan_mean(result)
    assert mean == pytest.approx((0.8 - 1.0 + 4.5 / math.sqrt(22.5)) / 3)
    assert undefined == 1
    all_nan_mean, all_nan_count = nan_mean(np.array([np.nan, np.nan]))
    assert math.isnan(all_nan_mean) and all_nan_count == 2
    with pytest.raises(ValueError):
        rank_correlation(a, b[:, :3])


def test_top_feature_agreement_shares_and_compare_methods() -> None:
    a = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    b = np.array([[0.0, 2.0, 1.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]])
    assert top_feature_agreement(a, b) == pytest.approx(2 / 3)
    # a tie goes to the lowest row: argmax of (1, 1, 0) is row 0, as for (1, 0, 0)
    assert top_feature_agreement(np.array([[1.0, 1.0, 0.0]]), np.array([[1.0, 0.0, 0.0]])) == 1
    np.testing.assert_array_equal(top_feature_shares(np.array([1, 0, 2, 2]), 4),
                                  [0.25, 0.25, 0.5, 0.0])
    result = compare_methods(a, b)
    assert result["top_feature_agreement"] == pytest.approx(2 / 3)
    expected = np.nanmean(rank_correlation(a, b))
    assert result["mean_spearman"] == pytest.approx(expected)
    assert result["n_undefined"] == 0.0


# --------------------------------------------------------------------------- second opinions


def test_gradcam_ig_and_occlusion_all_put_row_4_on_top_exactly() -> None:
    model, images = hand_model(), row4_images()
    s = row4_sum(images)
    model.train()  # the mode must come back as it was
    # Grad-CAM: w_0 = 4 / 36 and only A_0 is non-zero, so the display map is the normalised,
    # upsampled x0[:, 3:7] of every row
    maps = gradcam_maps(model, images)
    expected = normalise_per_sample(upsample_width(images[:, 0, :, 3:7], (L, M))).numpy()
    np.testing.assert_allclose(maps, expected, atol=1e-5)
    cam = row_scores(maps)
    assert (cam.argmax(axis=1) == ROW).all()
    # IG of a linear logit is exact: attribution x0[4, j] on row 4 columns 3..6, 0 elsewhere
    exact = np.zeros((len(images), L))
    exact[:, ROW] = s
    for aggregate in ("positive", "abs", "signed"):
        ig = integrated_gradients_rows(model, images, aggregate=aggregate)
        np.testing.assert_allclose(ig, exact, atol=1e-5)
    # occlusion with a zero neutral: the class-1 logit s drops to 0 for row 4, 0 elsewhere
    occlusion = occlusion_rows(model, images, None, torch.zeros(3, L, M))
    np.testing.assert_allclose(occlusion, exact, atol=1e-5)
    # with the mean image as neutral the drop of row 4 is s - 4 * mean(x0[4])
    neutral = neutral_image(images)
    mean_row4 = images[:, 0, ROW].to(torch.float64).mean().item()
    occlusion_mean = occlusion_rows(model, images, 1, neutral)
    np.testing.assert_allclose(occlusion_mean[:, ROW], s - 4 * mean_row4, atol=1e-5)
    np.testing.assert_allclose(np.delete(occlusion_mean, ROW, axis=1), 0.0, atol=1e-6)
    assert model.training
    ig_rows = integrated_gradients_rows(model, images)
    assert compare_methods(cam, ig_rows)["top_feature_agreement"] == 1.0
    assert compare_methods(cam, occlusion)["top_feature_agreement"] == 1.0


def test_integrated_gradients_with_a_neutral_baseline_is_complete() -> None:
    model, images = hand_model(), row4_images(8)
    baseline = torch.full((3, L, M), 0.25)
    signed = integrated_gradients_rows(model, images, target=1, baseline=baseline,
                                       aggregate="signed")
    # completeness: the rows add up to logit_1(x) - logit_1(baseline) = s - 4 * 0.25
    np.testing.assert_allclose(signed.sum(axis=1), row4_sum(images) - 1.0, atol=1e-5)
    # target 0 has logit -s: every attribution is negative, so "positive" gives 0 everywhere
    positive = integrated_gradients_rows(model, images, target=0, baseline=baseline)
    np.testing.assert_allclose(positive, 0.0, atol=1e-7)
    with pytest.raises(ValueError):
        integrated_gradients_rows(model, images, aggregate="mean")  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        integrated_gradients_rows(model, images, baseline=torch.zeros(3, L, M - 1))


def test_neutral_image_and_delete_rows_exact() -> None:
    images = torch.zeros(2, 3, 2, 3)
    images[0, 0, 1] = torch.tensor([1.0, 2.0, 3.0])
    images[1, 0, 1] = torch.tensor([3.0, 4.0, 5.0])
    images[:, 2, 0] = 6.0
    neutral = neutral_image(images)
    assert neutral.shape == (3, 2, 3)
    np.testing.assert_allclose(neutral[0, 1].numpy(), [3.0, 3.0, 3.0])  # mean of 1..5
    np.testing.assert_allclose(neutral[2, 0].numpy(), [6.0, 6.0, 6.0])
    np.testing.assert_allclose(neutral[1].numpy(), 0.0)
    deleted = delete_rows(images, np.array([1, 0]), neutral)
    torch.testing.assert_close(deleted[0, :, 1], neutral[:, 1])
    torch.testing.assert_close(deleted[0, :, 0], images[0, :, 0])
    torch.testing.assert_close(deleted[1, :, 0], neutral[:, 0])
    torch.testing.assert_close(deleted[1, :, 1], images[1, :, 1])
    assert images[0, 0, 1, 0] == 1.0  # the input is not modified


# --------------------------------------------------------------------------- deletion test


def test_deleting_the_top_row_drops_the_probability_far_more_than_a_random_row() -> None:
    model, images = hand_model(), row4_images()
    s = row4_sum(images)
    result = deletion_test(model, images, gradcam_rows(model, images), torch.zeros(3, L, M),
                           seed=3)
    # top row = 4 -> logits (0, 0) -> p = 0.5: the drop is sigmoid(2 s) - 0.5, s >= 2.2
    expected_top = sigmoid(2 * s) - 0.5
    assert result.n == 32 and (result.top_rows == ROW).all()
    np.testing.assert_allclose(result.top_drops, expected_top, atol=1e-6)
    assert result.top_drop > sigmoid(4.4) - 0.5 > 0.48
    # a random row costs that drop only where it happens to be row 4, nothing elsewhere
    expected_rows = np.random.default_rng(3).integers(0, L, size=32)
    np.testing.assert_array_equal(result.random_rows, expected_rows)
    expected_random = np.where(expected_rows == ROW, expected_top, 0.0)
    np.testing.assert_allclose(result.random_drops, expected_random, atol=1e-6)
    assert result.random_drop == pytest.approx(expected_random.mean(), abs=1e-6)
    assert result.random_drop < 0.25 * result.top_drop


def test_gradcam_is_row_agnostic_where_ig_occlusion_and_deletion_are_not() -> None:
    """The finding behind these checks: EventNetC's convolutions are shared by all rows and
    Grad-CAM's weights average the gradient over all positions, so a row that the classifier
    ignores still lights up when its own activations are large. Here channel 0 of row 4 is the
    dimmest; the model reads only row 4, yet Grad-CAM names the brightest other row."""
    model, images = hand_model(), row4_images(bright_row4=False)
    s = row4_sum(images)
    cam = gradcam_rows(model, images)
    brightest = upsample_width(images[:, 0, :, 3:7], (L, M)).amax(dim=2).argmax(dim=1)
    assert cam.argmax(axis=1).tolist() == brightest.tolist()
    assert (cam.argmax(axis=1) != ROW).all()
    ig = integrated_gradients_rows(model, images)
    occlusion = occlusion_rows(model, images, None, torch.zeros(3, L, M))
    assert (ig.argmax(axis=1) == ROW).all() and (occlusion.argmax(axis=1) == ROW).all()
    assert compare_methods(cam, ig)["top_feature_agreement"] == 0.0
    neutral = torch.zeros(3, L, M)
    cam_deletion = deletion_test(model, images, cam, neutral, seed=0)
    ig_deletion = deletion_test(model, images, ig, neutral, seed=0)
    assert cam_deletion.top_drop == pytest.approx(0.0, abs=1e-7)  # a row the model ignores
    np.testing.assert_allclose(ig_deletion.top_drops, sigmoid(2 * s) - 0.5, atol=1e-6)
    assert ig_deletion.top_drop > sigmoid(2.4) - 0.5 > 0.4  # s >= 1.2


# --------------------------------------------------------------------------- randomisation


def test_cascading_randomisation_destroys_the_explanation() -> None:
    model, images = hand_model(), row4_images()
    model.train()
    before = state_copy(model)
    rng_state = torch.random.get_rng_state()
    steps = cascading_randomisation(model, images, list(EVENTNET_C_LAYERS_TOP_DOWN), seed=2)
    assert [step.layer for step in steps] == ["classifier", "conv3", "conv2", "conv1"]
    assert steps[-1].randomised == ("classifier", "conv3", "conv2", "conv1")
    last = steps[-1].comparison
    assert last.n_undefined == 0
    assert last.mean_spearman < 0.5
    assert last.top_feature_agreement < 0.5
    np.testing.assert_array_equal(last.reference_shares, np.eye(L)[ROW])  # all row 4 before
    assert last.share_distance == pytest.approx(1.0 - last.changed_shares[ROW])
    assert last.share_distance > 0.5
    assert steps[-1].passes
    assert last.changed_maps.shape == (32, L, M)
    # the caller's model, its mode and the global RNG are untouched; the result is repeatable
    assert model.training
    for name, value in model.state_dict().items():
        torch.testing.assert_close(value, before[name], rtol=0, atol=0)
    assert torch.equal(torch.random.get_rng_state(), rng_state)
    again = cascading_randomisation(model, images, list(EVENTNET_C_LAYERS_TOP_DOWN), seed=2)
    np.testing.assert_array_equal(again[-1].comparison.changed_maps, last.changed_maps)
    frame = randomisation_frame(steps)
    assert frame["layer"].tolist() == list(EVENTNET_C_LAYERS_TOP_DOWN)
    assert frame["passes"].tolist() == [step.passes for step in steps]


def test_gradcam_of_this_model_is_blind_to_classifier_randomisation() -> None:
    """Only A_0 is non-zero, so with a random classifier the map is ReLU(w_0 A_0): the same
    normalised map (correlation 1) if w_0 > 0, an empty one if w_0 < 0, whatever the seed.
    The cascade must go on to the convolutions to move the explanation."""
    model, images = hand_model(), row4_images()
    for seed in range(6):
        steps = cascading_randomisation(model, images, list(EVENTNET_C_LAYERS_TOP_DOWN), seed)
        first = steps[0].comparison.spearman
        assert np.all(first == 1.0) or np.all(np.isnan(first)), seed
        assert steps[-1].passes, seed


def test_weight_independent_explainers_fail_the_randomisation_check() -> None:
    model, images = hand_model(), row4_images()

    def constant(_model: nn.Module, inputs: torch.Tensor, _t: torch.Tensor | None) -> np.ndarray:
        return np.ones((len(inputs), L, M), dtype=np.float32)

    def input_only(_model: nn.Module, inputs: torch.Tensor,
                   _t: torch.Tensor | None) -> np.ndarray:
        return inputs[:, 0].numpy()  # an "edge detector": the image itself

    layers = list(EVENTNET_C_LAYERS_TOP_DOWN)
    for step in cascading_randomisation(model, images, layers, 0, explainer=constant):
        assert step.comparison.n_undefined == 32
        assert math.isnan(step.comparison.judged_spearman)
        assert not step.passes
    for step in cascading_randomisation(model, images, layers, 0, explainer=input_only):
        np.testing.assert_allclose(step.comparison.spearman, 1.0)
        assert step.comparison.top_feature_agreement == 1.0
        assert step.comparison.share_distance == 0.0
        assert not step.passes


def test_cascade_and_attributions_support_the_convlstm() -> None:
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        model = EventNetCLSTM(L, M, hidden_channels=4, n_layers=2)
    sequences = torch.rand(6, 3, 3, L, M, generator=torch.Generator().manual_seed(1))
    assert layers_top_down(model) == ["classifier", "cells.1.gates", "cells.0.gates"]
    maps = gradcam_maps(model, sequences)
    signed = grad_cam_sequence(model, sequences).signed
    np.testing.assert_allclose(maps, normalise_per_sample(signed.clamp_min(0).mean(dim=1)),
                               atol=1e-6)
    steps = cascading_randomisation(model, sequences, ["classifier", "cells.1", "cells.0"], 0)
    assert [step.layer for step in steps] == ["classifier", "cells.1", "cells.0"]
    assert steps[-1].comparison.changed_maps.shape == (6, L, M)
    assert integrated_gradients_rows(model, sequences, n_steps=4).shape == (6, L)
    occlusion = occlusion_rows(model, sequences, None, neutral_image(sequences))
    assert occlusion.shape == (6, L)
    assert deletion_test(model, sequences, occlusion, neutral_image(sequences), 0).n == 6


def row4_task(n: int, seed: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Uniform images labelled 1 when the mean of channel 0 on row 4 exceeds 0.5."""
    images = torch.rand(n, 3, L, M, generator=torch.Generator().manual_seed(seed))
    return images, (images[:, 0, ROW].mean(dim=1) > 0.5).long()


def test_label_randomisation_moves_gradcam_but_not_a_weight_independent_map() -> None:
    train_x, train_y = row4_task(64, 0)
    config = TrainConfig(learning_rate=1e-3, epochs=10, seed=0)  # selection is forced "last"
    result = label_randomisation_check("eventnet_c", train_x, train_y, train_x[:32], config)
    assert result.true_label_train_accuracy > 0.9
    assert sorted(result.permutation.tolist()) == list(range(64))
    assert result.passes
    assert result.comparison.judged_spearman < 0.5
    again = label_randomisation_check("eventnet_c", train_x, train_y, train_x[:32], config)
    np.testing.assert_array_equal(again.comparison.spearman, result.comparison.spearman)

    def input_only(_model: nn.Module, inputs: torch.Tensor,
                   _t: torch.Tensor | None) -> np.ndarray:
        return inputs[:, 0].numpy()

    stub = label_randomisation_check(lambda: build_reduced("reduced_net3", L, M), train_x,
                                     train_y, train_x[:32], config, explainer=input_only)
    np.testing.assert_allclose(stub.comparison.spearman, 1.0)
    assert not stub.passes


def test_trained_eventnet_c_on_a_row_4_task_gradcam_misses_row_4_ig_finds_it() -> None:
    """A trained EventNetC whose labels depend on row 4 only: IG names row 4 for >= 90% of
    held-out samples, Grad-CAM for fewer than half; deleting IG's top row costs more
    probability than deleting Grad-CAM's, which costs more than a random row."""
    train_x, train_y = row4_task(128, 0)
    test_x, _ = row4_task(64, 1)
    model = seeded_model("eventnet_c", L, M, seed=0)
    train_classifier(model, train_x, train_y, None, None,
                     TrainConfig(learning_rate=1e-3, epochs=30, seed=0, selection="last"))
    cam = gradcam_rows(model, test_x)
    ig = integrated_gradients_rows(model, test_x)
    assert top_feature_shares(ig.argmax(axis=1), L)[ROW] >= 0.9
    assert top_feature_shares(cam.argmax(axis=1), L)[ROW] < 0.5
    neutral = neutral_image(train_x)
    cam_deletion = deletion_test(model, test_x, cam, neutral, seed=0)
    ig_deletion = deletion_test(model, test_x, ig, neutral, seed=0)
    assert ig_deletion.top_drop > cam_deletion.top_drop > cam_deletion.random_drop


# --------------------------------------------------------------------------- reduced networks


@pytest.mark.parametrize(
    ("name", "cls", "target_shape", "in_features"),
    [
        ("reduced_net1", ReducedNet1, (4, 64, 9, 4), 64 * 9 * 4),
        ("reduced_net2", ReducedNet2, (4, 64, 9, 4), 64 * 9 * 4),
        ("reduced_net3", ReducedNet3, (4, 16, 9, 6), 16 * 9 * 6),
    ],
)
def test_reduced_networks_shapes_and_target_layers(
    name: str, cls: type[nn.Module], target_shape: tuple[int, ...], in_features: int
) -> None:
    model = build_reduced(name, L, M)
    assert type(model) is cls and REDUCED_MODELS[name] is cls
    captured: list[torch.Tensor] = []
    handle = model.target_layer.register_forward_hook(lambda _m, _a, out: captured.append(out))
    try:
        logits = model(torch.rand(4, 3, L, M))
    finally:
        handle.remove()
    assert logits.shape == (4, 2)
    assert captured[0].shape == target_shape
    assert model.classifier.in_features == in_features
    assert isinstance(model.target_layer, nn.Conv2d)
    assert grad_cam(model, torch.rand(3, 3, L, M), model.target_layer).signed.shape == (
        3, L, target_shape[-1])
    assert gradcam_maps(model, torch.rand(3, 3, L, M)).shape == (3, L, M)
    assert build_reduced(name, 5, 8, n_classes=3)(torch.rand(2, 3, 5, 8)).shape == (2, 3)


def test_reduced_network_layers_and_errors() -> None:
    one, two, three = ReducedNet1(), ReducedNet2(), ReducedNet3()
    assert [(c.in_channels, c.out_channels, c.kernel_size) for c in
            (one.conv1, one.conv2, one.conv3)] == [(3, 16, (1, 5)), (16, 32, (1, 3)),
                                                    (32, 64, (1, 1))]
    assert one.target_layer is one.conv3
    assert [(c.in_channels, c.out_channels, c.kernel_size) for c in (two.conv1, two.conv2)] == [
        (3, 32, (1, 5)), (32, 64, (1, 3))]
    assert two.target_layer is two.conv2 and not hasattr(two, "conv3")
    assert (three.conv1.in_channels, three.conv1.out_channels, three.conv1.kernel_size) == (
        3, 16, (1, 5))
    assert three.target_layer is three.conv1
    assert sum(isinstance(m, nn.Conv2d) for m in three.modules()) == 1
    assert layers_top_down(two) == ["classifier", "conv2", "conv1"]
    with pytest.raises(ValueError):
        build_reduced("reduced_net4", L, M)
    with pytest.raises(ValueError):
        ReducedNet1(L, 6)
    with pytest.raises(ValueError):
        ReducedNet3(L, 4)
    assert ReducedNet3(L, 5)(torch.rand(1, 3, L, 5)).shape == (1, 2)
