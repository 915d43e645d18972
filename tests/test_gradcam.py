"""Grad-CAM: exact maps on a hand-weighted model, the released variant, captum agreement."""

from __future__ import annotations

import math

import pytest
import torch
from captum.attr import LayerGradCam
from torch import nn

from kinodyn.explain.gradcam import (
    grad_cam,
    grad_cam_sequence,
    normalise_per_sample,
    released_grad_cam,
    relu,
    upsample_width,
)
from kinodyn.learn.models import EventNetC, EventNetCLSTM


class HandWeighted(nn.Module):
    """conv: 1 -> 2 channels, 1x1, no bias, weights (+1, -1): A_0 = x, A_1 = -x, each (1, 2).

    classifier on flatten(A) = [A_0[0,0], A_0[0,1], A_1[0,0], A_1[0,1]]:
    logit 0 weights [1, 3, 2, 0], logit 1 weights [0, 0, 0, 1], no bias.
    Records the training flag it ran with.
    """

    def __init__(self) -> None:
        super().__init__()
        self.conv = nn.Conv2d(1, 2, kernel_size=1, bias=False)
        self.classifier = nn.Linear(4, 2, bias=False)
        self.seen_training: list[bool] = []
        with torch.no_grad():
            self.conv.weight.copy_(torch.tensor([1.0, -1.0]).reshape(2, 1, 1, 1))
            self.classifier.weight.copy_(torch.tensor([[1.0, 3.0, 2.0, 0.0],
                                                       [0.0, 0.0, 0.0, 1.0]]))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        self.seen_training.append(self.training)
        return self.classifier(self.conv(x).flatten(1))


# Input x = [[2, 1]]: A_0 = [2, 1], A_1 = [-2, -1].
# logit 0 = 1*2 + 3*1 + 2*(-2) + 0*(-1) = 1 ; logit 1 = A_1[0,1] = -1 ; predicted class 0.
X = torch.tensor([[[[2.0, 1.0]]]])
# softmax: p0 = sigmoid(2), p1 = sigmoid(-2); d p0 / d logit0 = p0 * p1 = -(d p0 / d logit1).
P0_P1 = (1 / (1 + math.exp(-2))) * (1 / (1 + math.exp(2)))


def test_hand_computed_signed_map_for_the_logit() -> None:
    model = HandWeighted()
    result = grad_cam(model, X, model.conv)
    # d logit0 / d A_0 = [1, 3] -> w_0 = 2 ; d logit0 / d A_1 = [2, 0] -> w_1 = 1
    # signed = 2 * [2, 1] + 1 * [-2, -1] = [2, 1]
    torch.testing.assert_close(result.signed, torch.tensor([[[2.0, 1.0]]]), rtol=0, atol=0)
    torch.testing.assert_close(result.logits, torch.tensor([[1.0, -1.0]]), rtol=0, atol=0)
    assert result.predicted.tolist() == [0]
    assert result.target.tolist() == [0]


def test_hand_computed_map_for_another_target() -> None:
    model = HandWeighted()
    result = grad_cam(model, X, model.conv, target=1)
    # d logit1 / d A_0 = [0, 0] -> w_0 = 0 ; d logit1 / d A_1 = [0, 1] -> w_1 = 0.5
    # signed = 0.5 * [-2, -1] = [-1, -0.5]  (negative: no ReLU is applied)
    torch.testing.assert_close(result.signed, torch.tensor([[[-1.0, -0.5]]]), rtol=0, atol=0)
    assert result.predicted.tolist() == [0]
    assert result.target.tolist() == [1]


def test_probability_score_differs_from_logit_score() -> None:
    model = HandWeighted()
    result = grad_cam(model, X, model.conv, score="probability")
    # d p0 / d A = p0 p1 (d logit0 / d A - d logit1 / d A):
    # A_0: p0p1 * [1, 3] -> w_0 = 2 p0p1 ; A_1: p0p1 * ([2, 0] - [0, 1]) -> w_1 = 0.5 p0p1
    # signed = p0p1 * (2 * [2, 1] + 0.5 * [-2, -1]) = p0p1 * [3, 1.5]
    expected = torch.tensor([[[3.0, 1.5]]]) * P0_P1
    torch.testing.assert_close(result.signed, expected, rtol=0, atol=1e-6)
    assert P0_P1 == pytest.approx(0.104994, abs=1e-6)


def test_released_variant_sums_relu_of_channel_terms() -> None:
    model = HandWeighted()
    # Terms w_k A_k with the logit (w = [2, 1]): [4, 2] and [-2, -1] (negative).
    # sum of ReLU = [4, 2] + [0, 0] = [4, 2], while ReLU of the sum = ReLU([2, 1]) = [2, 1].
    released_logit = released_grad_cam(model, X, model.conv, score="logit")
    torch.testing.assert_close(released_logit.maps, torch.tensor([[[4.0, 2.0]]]),
                               rtol=0, atol=0)
    default = grad_cam(model, X, model.conv)
    torch.testing.assert_close(relu(default.signed), torch.tensor([[[2.0, 1.0]]]),
                               rtol=0, atol=0)
    # Released default is the probability: terms p0p1 * [4, 2] and p0p1 * [-1, -0.5].
    released = released_grad_cam(model, X, model.conv)
    torch.testing.assert_close(released.maps, torch.tensor([[[4.0, 2.0]]]) * P0_P1,
                               rtol=0, atol=1e-6)
    assert released.predicted.tolist() == [0] and released.target.tolist() == [0]


def test_hook_removed_and_mode_restored_in_both_modes() -> None:
    model = HandWeighted()
    for training in (True, False):
        model.train(training)
        model.seen_training.clear()
        grad_cam(model, X, model.conv)
        released_grad_cam(model, X, model.conv)
        assert model.training is training
        assert model.seen_training == [False, False]
        assert len(model.conv._forward_hooks) == 0


def test_hook_removed_and_mode_restored_after_an_exception() -> None:
    model = HandWeighted()
    model.train()
    with pytest.raises(ValueError, match="target classes must be in 0 .. 1"):
        grad_cam(model, X, model.conv, target=5)
    assert model.seen_training == [False]  # the failure happened after the hooked forward
    assert model.training is True
    assert len(model.conv._forward_hooks) == 0


def test_inputs_untouched_and_no_parameter_gradients() -> None:
    model = HandWeighted()
    inputs = X.clone()
    grad_cam(model, inputs, model.conv, score="probability")
    assert torch.equal(inputs, X) and not inputs.requires_grad
    assert all(parameter.grad is None for parameter in model.parameters())


def test_matches_captum_layer_grad_cam_on_random_eventnet_c() -> None:
    torch.manual_seed(0)
    model = EventNetC(n_features=9, block_size=10)
    inputs = torch.rand(64, 3, 9, 10)
    ours = grad_cam(model, inputs, model.target_layer, batch_size=20)
    assert ours.signed.shape == (64, 9, 4)
    captum_maps = LayerGradCam(model, model.target_layer).attribute(
        inputs, target=ours.predicted, relu_attributions=False)
    assert captum_maps.shape == (64, 1, 9, 4)
    torch.testing.assert_close(ours.signed, captum_maps[:, 0], rtol=0, atol=1e-6)
    # a fixed class too, and the batched result equals the one-batch result
    ones = grad_cam(model, inputs, model.target_layer, target=1)
    captum_ones = LayerGradCam(model, model.target_layer).attribute(
        inputs, target=1, relu_attributions=False)
    torch.testing.assert_close(ones.signed, captum_ones[:, 0], rtol=0, atol=1e-6)
    assert torch.equal(ours.predicted, ours.logits.argmax(1))


def test_relu() -> None:
    maps = torch.tensor([[[-1.0, 0.0, 2.5]]])
    torch.testing.assert_close(relu(maps), torch.tensor([[[0.0, 0.0, 2.5]]]), rtol=0, atol=0)


def test_upsample_width_bilinear_half_pixel() -> None:
    maps = torch.tensor([[[0.0, 4.0], [8.0, 0.0]]])
    # scale 2/4: output column j samples input x = (j + 0.5) / 2 - 0.5, clamped to [0, 1]:
    # x = 0 (clamped from -0.25), 0.25, 0.75, 1 (clamped from 1.25); rows unchanged.
    expected = torch.tensor([[[0.0, 1.0, 3.0, 4.0], [8.0, 6.0, 2.0, 0.0]]])
    torch.testing.assert_close(upsample_width(maps, (2, 4)), expected, rtol=0, atol=0)
    assert upsample_width(maps, (2, 2)) is maps
    stacked = upsample_width(maps.expand(3, 5, 2, 2), (2, 4))  # (N, T, h, w) works too
    assert stacked.shape == (3, 5, 2, 4)
    torch.testing.assert_close(stacked[2, 4], expected[0], rtol=0, atol=0)
    with pytest.raises(ValueError, match="keeps the height"):
        upsample_width(maps, (3, 4))


def test_normalise_per_sample() -> None:
    maps = torch.tensor([[[1.0, 2.0, 3.0]], [[7.0, 7.0, 7.0]], [[-2.0, 2.0, 0.0]]])
    expected = torch.tensor([[[0.0, 0.5, 1.0]], [[0.0, 0.0, 0.0]], [[0.0, 1.0, 0.5]]])
    torch.testing.assert_close(normalise_per_sample(maps), expected, rtol=0, atol=0)


def test_sequence_grad_cam_shape_and_last_step_weights() -> None:
    torch.manual_seed(1)
    model = EventNetCLSTM(n_features=2, block_size=3, hidden_channels=4)
    sequences = torch.rand(5, 3, 3, 2, 3)
    result = grad_cam_sequence(model, sequences, batch_size=2)
    assert result.signed.shape == (5, 3, 2, 3)
    # The last step's hidden state feeds only the linear classifier, so d logit_c / d h_T is
    # the classifier row of class c reshaped to (K, L, M).
    with torch.no_grad():
        logits, hidden = model.forward_with_hidden(sequences)
    rows = model.classifier.weight[result.predicted].reshape(5, 4, 2, 3)
    expected_last = (rows.mean(dim=(2, 3), keepdim=True) * hidden[-1]).sum(dim=1)
    torch.testing.assert_close(result.signed[:, -1], expected_last, rtol=0, atol=1e-6)
    torch.testing.assert_close(result.logits, logits, rtol=0, atol=1e-6)
    assert result.signed[:, :2].abs().sum() > 0  # earlier steps matter through the recurrence
    assert all(parameter.grad is None for parameter in model.parameters())


def test_sequence_grad_cam_is_zero_for_steps_the_output_does_not_read() -> None:
    torch.manual_seed(2)
    model = EventNetCLSTM(n_features=2, block_size=3, hidden_channels=4)
    last_cell = model.cells[-1]
    with torch.no_grad():  # the last layer ignores its own previous hidden state
        last_cell.gates.weight[:, last_cell.in_channels:] = 0.0
    model.train()
    result = grad_cam_sequence(model, torch.rand(4, 3, 3, 2, 3))
    assert torch.count_nonzero(result.signed[:, :2]) == 0
    assert torch.count_nonzero(result.signed[:, 2]) > 0
    assert model.training is True
