"""HiResCAM: the logit's decomposition on real images, captum agreement, the ConvLSTM per frame,
and the gradcam stage's methods (docs/pipeline.md item 17)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from captum.attr import LayerGradientXActivation

from kinodyn.data.blocks import relative_blocks
from kinodyn.data.encoding import color_table, encode_images
from kinodyn.data.ingest import read_trial
from kinodyn.data.labels import binary_labels, inhibited_blocks
from kinodyn.data.scaling import fit_minmax
from kinodyn.errors import ConfigError
from kinodyn.explain.gradcam import (
    grad_cam,
    grad_cam_and_hires_cam,
    grad_cam_sequence,
    hires_cam,
)
from kinodyn.explain.maps import cam_map
from kinodyn.learn.models import EventNetC, EventNetCLSTM
from kinodyn.learn.training import TrainConfig, seeded_model, train_classifier
from kinodyn.names.features import PAPER_FEATURES

BLOCK = 10


def real_images(real_data: Path, n: int = 384) -> tuple[torch.Tensor, torch.Tensor]:
    """The first ``n`` images of the real cutting trial 06_05/02 as the pipeline encodes them
    (relative blocks, min-max scaled on the trial's own rows, seismic), and their labels
    (|Δp_z| <= 0.05 mm three blocks ahead: the cutting rule)."""
    trial = read_trial(real_data / "cutting_datasets" / "train" / "06_05" / "02", "06_05/02",
                       PAPER_FEATURES)
    blocks = relative_blocks(trial.features, BLOCK, PAPER_FEATURES.relative_rows)
    scaler = fit_minmax(blocks.reshape(-1, blocks.shape[2]), PAPER_FEATURES.block_names)
    images = encode_images(scaler.transform(blocks), color_table("seismic"))
    labels = binary_labels(inhibited_blocks(blocks, 2, 5e-5), 3)
    n = min(n, len(labels))  # the sample of block k needs block k + H
    return torch.from_numpy(images[:n]), torch.from_numpy(labels[:n])


@pytest.fixture(scope="module")
def real_sample(real_data: Path) -> tuple[torch.Tensor, torch.Tensor]:
    return real_images(real_data)


def _decomposition_error(model: EventNetC, images: torch.Tensor) -> float:
    result = hires_cam(model, images, model.target_layer)
    bias = model.classifier.bias.detach()[result.target]
    own = result.logits.gather(1, result.target[:, None])[:, 0] - bias
    return float((result.signed.sum(dim=(1, 2)) - own).abs().max())


def test_hirescam_sums_to_logit_minus_bias_on_real_images_random_model(real_sample) -> None:
    images, _ = real_sample
    assert images.shape == (86, 3, 9, BLOCK)  # its 89 relative blocks - H (3)
    model = seeded_model("eventnet_c", 9, BLOCK, seed=3)
    assert _decomposition_error(model, images) < 1e-5


def test_hirescam_sums_to_logit_minus_bias_on_real_images_trained_model(real_sample) -> None:
    images, labels = real_sample
    model = seeded_model("eventnet_c", 9, BLOCK, seed=0)
    train_classifier(model, images, labels, None, None,
                     TrainConfig(learning_rate=1e-3, epochs=2, selection="last"))
    result = hires_cam(model, images, model.target_layer)
    assert result.logits.abs().max() > 0.1  # a trained model, not a zero one
    assert _decomposition_error(model, images) < 1e-5
    # Grad-CAM's map does not decompose the logit (it averages the gradient over positions)
    gradcam = grad_cam(model, images, model.target_layer)
    bias = model.classifier.bias.detach()[gradcam.target]
    own = gradcam.logits.gather(1, gradcam.target[:, None])[:, 0] - bias
    assert float((gradcam.signed.sum(dim=(1, 2)) - own).abs().max()) > 1e-2


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_hirescam_equals_captum_gradient_x_activation_summed_over_channels(seed: int) -> None:
    model = seeded_model("eventnet_c", 9, BLOCK, seed=seed)
    generator = torch.Generator().manual_seed(seed)
    images = torch.rand(16, 3, 9, BLOCK, generator=generator)
    ours = hires_cam(model, images, model.target_layer, target=1)
    captum = LayerGradientXActivation(model, model.target_layer).attribute(images, target=1)
    assert captum.shape == (16, 128, 9, BLOCK - 6)
    torch.testing.assert_close(ours.signed, captum.sum(dim=1), atol=1e-6, rtol=1e-5)


def test_hand_computed_hirescam() -> None:
    """Conv3 output A is known: with all-zero weights before the classifier and a bias b in
    conv3, A = b everywhere; the logit c is sum W_c * A + beta, so the map at cell (i, j)
    is sum_k W_c[k, i, j] * b_k."""
    model = EventNetC(n_features=1, block_size=7)
    with torch.no_grad():
        for layer in (model.conv1, model.conv2, model.conv3):
            layer.weight.zero_()
            layer.bias.zero_()
        model.conv3.bias[:2] = torch.tensor([1.0, 2.0])  # channels 0, 1; the rest 0
        model.classifier.weight.zero_()
        model.classifier.weight[1, 0] = 3.0     # (channel 0, row 0, column 0)
        model.classifier.weight[1, 1 * 1 + 0] = -0.5  # flatten: channel 1, column 0
        model.classifier.bias[:] = torch.tensor([0.0, 0.25])
    result = hires_cam(model, torch.zeros(1, 3, 1, 7), model.target_layer, target=1)
    assert result.signed.shape == (1, 1, 1)
    assert result.signed[0, 0, 0].item() == pytest.approx(3.0 * 1.0 - 0.5 * 2.0)
    assert result.logits[0, 1].item() == pytest.approx(2.0 + 0.25)


def test_convlstm_hirescam_last_frame_decomposes_the_logit_earlier_frames_do_not() -> None:
    torch.manual_seed(0)
    model = EventNetCLSTM(n_features=4, block_size=6, hidden_channels=8, n_layers=2)
    sequences = torch.rand(8, 3, 3, 4, 6)
    result = grad_cam_sequence(model, sequences, method="hirescam")
    assert result.signed.shape == (8, 3, 4, 6)
    bias = model.classifier.bias.detach()[result.target]
    own = result.logits.gather(1, result.target[:, None])[:, 0] - bias
    last = result.signed[:, -1].sum(dim=(1, 2))
    torch.testing.assert_close(last, own, atol=1e-5, rtol=1e-5)
    for frame in (0, 1):
        assert float((result.signed[:, frame].sum(dim=(1, 2)) - own).abs().max()) > 1e-3
    paper = grad_cam_sequence(model, sequences)
    assert not torch.allclose(paper.signed, result.signed)


def test_cam_map_methods_and_unknown_method() -> None:
    model = seeded_model("eventnet_c", 9, BLOCK, seed=0)
    x = torch.rand(4, 3, 9, BLOCK, generator=torch.Generator().manual_seed(1))
    hires, logits, predicted = cam_map(model, x, "hirescam", False, 2)
    torch.testing.assert_close(hires, hires_cam(model, x, model.target_layer).signed)
    assert logits.shape == (4, 2) and torch.equal(predicted, logits.argmax(1))
    released, _, _ = cam_map(model, x, "released", False, 2)
    assert (released >= 0).all()
    with pytest.raises(ConfigError, match="gradcam.methods must name methods of paper, "
                                          "hirescam, released, got 'guided'"):
        cam_map(model, x, "guided", False, 2)
    assert np.isfinite(hires.numpy()).all()


def test_one_pass_gives_grad_cam_and_hirescam_exactly_as_apart() -> None:
    model = seeded_model("eventnet_c", 9, BLOCK, seed=4)
    x = torch.rand(6, 3, 9, BLOCK, generator=torch.Generator().manual_seed(2))
    paper, hires = grad_cam_and_hires_cam(model, x, model.target_layer, batch_size=4)
    torch.testing.assert_close(paper.signed, grad_cam(model, x, model.target_layer).signed)
    torch.testing.assert_close(hires.signed, hires_cam(model, x, model.target_layer).signed)
    torch.manual_seed(0)
    lstm = EventNetCLSTM(n_features=4, block_size=6, hidden_channels=8, n_layers=2)
    sequences = torch.rand(5, 3, 3, 4, 6)
    paper, hires = grad_cam_and_hires_cam(lstm, sequences, None, batch_size=2)
    torch.testing.assert_close(paper.signed, grad_cam_sequence(lstm, sequences).signed)
    torch.testing.assert_close(hires.signed,
                               grad_cam_sequence(lstm, sequences, method="hirescam").signed)
    assert torch.equal(paper.logits, hires.logits)
