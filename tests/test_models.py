"""EventNetC / EventNetCLSTM architecture, checked against the paper's description."""

from __future__ import annotations

import math

import pytest
import torch
from torch import nn

from kinodyn.learn.models import (
    ConvLSTMCell,
    EventNetC,
    EventNetCLSTM,
    build_model,
    model_input_kind,
)


def test_eventnet_c_output_shapes() -> None:
    model = EventNetC(n_features=9, block_size=10, n_classes=2)
    captured: list[torch.Tensor] = []
    handle = model.target_layer.register_forward_hook(lambda _m, _a, out: captured.append(out))
    try:
        logits = model(torch.rand(4, 3, 9, 10))
    finally:
        handle.remove()
    assert logits.shape == (4, 2)
    assert captured[0].shape == (4, 128, 9, 4)
    assert model.classifier.in_features == 128 * 9 * 4
    other = EventNetC(n_features=5, block_size=8, n_classes=3)
    assert other(torch.rand(2, 3, 5, 8)).shape == (2, 3)
    assert other.classifier.in_features == 128 * 5 * 2


def test_eventnet_c_layers_exactly_as_specified() -> None:
    model = EventNetC()
    expected = {
        "conv1": (3, 32, (1, 5)),
        "conv2": (32, 64, (1, 3)),
        "conv3": (64, 128, (1, 1)),
    }
    for name, (in_channels, out_channels, kernel) in expected.items():
        conv = getattr(model, name)
        assert isinstance(conv, nn.Conv2d)
        assert (conv.in_channels, conv.out_channels, conv.kernel_size) == (
            in_channels, out_channels, kernel)
        assert conv.stride == (1, 1)
        assert conv.padding == (0, 0)
        assert conv.dilation == (1, 1)
    assert model.target_layer is model.conv3
    assert isinstance(model.classifier, nn.Linear)
    assert model.classifier.out_features == 2
    activations = [m for m in model.modules() if isinstance(m, nn.LeakyReLU)]
    assert len(activations) == 1 and activations[0].negative_slope == 0.01


def _pass_through(model: EventNetC, conv2_bias: float, conv3_bias: float) -> None:
    """Weights that make logit 0 = conv3_bias + leaky(x[0, 0, 2, 1] + conv2_bias).

    conv1 out channel 0 = x channel 0 at kernel column 0; conv2 out channel 0 = conv1 channel 0
    at column 0 + conv2_bias; conv3 out channel 0 = conv2 channel 0 + conv3_bias; the classifier
    reads conv3 channel 0, row 2, column 1 into logit 0 (flat index 0 * 36 + 2 * 4 + 1 = 9).
    """
    with torch.no_grad():
        for parameter in model.parameters():
            parameter.zero_()
        model.conv1.weight[0, 0, 0, 0] = 1.0
        model.conv2.weight[0, 0, 0, 0] = 1.0
        model.conv2.bias[0] = conv2_bias
        model.conv3.weight[0, 0, 0, 0] = 1.0
        model.conv3.bias[0] = conv3_bias
        model.classifier.weight[0, 9] = 1.0


def test_no_nonlinearity_after_conv1_nor_conv3() -> None:
    model = EventNetC()
    images = torch.zeros(1, 3, 9, 10)
    images[0, 0, 2, 1] = -3.0
    # conv2 shifts by +100 so its LeakyReLU sees 97 > 0 (identity); conv3 shifts back by -100.
    # A nonlinearity after conv1 or after conv3 would turn -3 into -0.03 (or 0).
    _pass_through(model, conv2_bias=100.0, conv3_bias=-100.0)
    logits = model(images)
    assert logits[0, 0].item() == pytest.approx(-3.0, abs=1e-5)
    assert logits[0, 1].item() == 0.0


def test_leaky_relu_after_conv2() -> None:
    model = EventNetC()
    images = torch.zeros(1, 3, 9, 10)
    images[0, 0, 2, 1] = -3.0
    # No shifts: conv2 outputs -3, LeakyReLU(0.01) gives -0.03, conv3 passes it through.
    _pass_through(model, conv2_bias=0.0, conv3_bias=0.0)
    assert model(images)[0, 0].item() == pytest.approx(-0.03, abs=1e-7)
    images[0, 0, 2, 1] = 3.0
    assert model(images)[0, 0].item() == pytest.approx(3.0, abs=1e-6)


def test_eventnet_c_refuses_too_narrow_blocks() -> None:
    with pytest.raises(ValueError, match="block_size >= 7.*block_size=6"):
        EventNetC(block_size=6)
    EventNetC(block_size=7)


def test_eventnet_clstm_shapes_and_layers() -> None:
    model = EventNetCLSTM(n_features=9, block_size=10)
    sequences = torch.rand(2, 3, 3, 9, 10)
    logits, hidden = model.forward_with_hidden(sequences)
    assert logits.shape == (2, 2)
    assert len(hidden) == 3 and all(h.shape == (2, 32, 9, 10) for h in hidden)
    torch.testing.assert_close(model(sequences), logits, rtol=0, atol=0)
    assert len(model.cells) == 3
    for layer, cell in enumerate(model.cells):
        assert cell.gates.in_channels == (3 if layer == 0 else 32) + 32
        assert cell.gates.out_channels == 4 * 32
        assert cell.gates.kernel_size == (1, 5)
        assert cell.gates.padding == (0, 2)
    assert model.classifier.in_features == 32 * 9 * 10


def test_classifier_reads_last_hidden_state() -> None:
    model = EventNetCLSTM(n_features=2, block_size=3, hidden_channels=4)
    logits, hidden = model.forward_with_hidden(torch.rand(3, 3, 3, 2, 3))
    expected = hidden[-1].flatten(1) @ model.classifier.weight.T + model.classifier.bias
    torch.testing.assert_close(logits, expected, rtol=0, atol=1e-6)


def test_conv_lstm_cell_gate_order_i_f_o_g() -> None:
    cell = ConvLSTMCell(in_channels=1, hidden_channels=1, kernel=(1, 1), padding=(0, 0))
    with torch.no_grad():
        cell.gates.weight.zero_()
        # Biases in chunk order i, f, o, g: sigmoid(ln 3) = 0.75, sigmoid(-ln 3) = 0.25,
        # sigmoid(ln 4) = 0.8, tanh(atanh 0.6) = 0.6.
        cell.gates.bias.copy_(torch.tensor([math.log(3), -math.log(3), math.log(4),
                                            math.atanh(0.6)]))
    x = torch.zeros(1, 1, 1, 1)
    hidden, cell_state = cell(x, (torch.zeros(1, 1, 1, 1), torch.ones(1, 1, 1, 1)))
    # c = f * c0 + i * g = 0.25 * 1 + 0.75 * 0.6 = 0.7 ; h = o * tanh(c) = 0.8 * tanh(0.7)
    assert cell_state.item() == pytest.approx(0.7, abs=1e-6)
    assert hidden.item() == pytest.approx(0.8 * math.tanh(0.7), abs=1e-6)


def test_conv_lstm_cell_refuses_size_changing_padding() -> None:
    with pytest.raises(ValueError, match="size-preserving"):
        ConvLSTMCell(3, 32, kernel=(1, 5), padding=(0, 0))


def test_build_model_names() -> None:
    assert isinstance(build_model("eventnet_c", 9, 10), EventNetC)
    assert isinstance(build_model("eventnet_clstm", 9, 10), EventNetCLSTM)
    assert model_input_kind("eventnet_c") == "image"
    assert model_input_kind("eventnet_clstm") == "sequence"
    with pytest.raises(ValueError, match="eventnet_c, eventnet_clstm"):
        build_model("resnet", 9, 10)
    with pytest.raises(ValueError, match="unknown model 'resnet'"):
        model_input_kind("resnet")


def test_conv_lstm_first_step_from_zero_state() -> None:
    # Same gate biases as above, and weights on the hidden half that would matter if h != 0:
    # from h = c = 0, c = i * g = 0.75 * 0.6 = 0.45 and h = o * tanh(c) = 0.8 * tanh(0.45).
    cell = ConvLSTMCell(in_channels=1, hidden_channels=1, kernel=(1, 1), padding=(0, 0))
    with torch.no_grad():
        cell.gates.weight.fill_(5.0)
        cell.gates.weight[:, 0].zero_()  # the input channel's weights: x = 1 adds nothing
        cell.gates.bias.copy_(torch.tensor([math.log(3), -math.log(3), math.log(4),
                                            math.atanh(0.6)]))
    x = torch.ones(1, 1, 1, 1)
    hidden, cell_state = cell(x)
    assert cell_state.item() == pytest.approx(0.45, abs=1e-6)
    assert hidden.item() == pytest.approx(0.8 * math.tanh(0.45), abs=1e-6)
    zero = torch.zeros(1, 1, 1, 1)
    full_hidden, full_cell = cell(x, (zero, zero))
    assert (full_hidden.item(), full_cell.item()) == (hidden.item(), cell_state.item())


def test_conv_lstm_first_step_equals_full_step_at_random() -> None:
    torch.manual_seed(3)
    cell = ConvLSTMCell(in_channels=3, hidden_channels=4)
    x = torch.rand(2, 3, 2, 6)
    hidden, cell_state = cell(x)
    full_hidden, full_cell = cell(x, cell.zero_state(x))
    torch.testing.assert_close(hidden, full_hidden, rtol=0, atol=1e-6)
    torch.testing.assert_close(cell_state, full_cell, rtol=0, atol=1e-6)
