"""Sequences, validation split, seeded training, validation-only selection, safe checkpoints."""

from __future__ import annotations

import inspect
import pickle
from pathlib import Path

import numpy as np
import pytest
import torch

from kinodyn.learn.checkpoints import load_checkpoint, save_checkpoint
from kinodyn.learn.sequences import sequence_inputs
from kinodyn.learn.training import (
    TrainConfig,
    per_class_f1,
    predict_logits,
    seeded_model,
    split_validation_trials,
    train_classifier,
)

# one torch thread, as the stages run (conftest.py)
pytestmark = pytest.mark.usefixtures("one_torch_thread")


# Two trials: A has blocks 0..4 (frames 0..4), B has blocks 0..3 (frames 5..8); frame i is
# filled with the value i. Samples: A blocks 0..3 and B blocks 0..2 (H = 1).
FRAMES = np.arange(9, dtype=np.float64)[:, None, None, None] * np.ones((9, 3, 2, 4))
IMAGE_INDEX = np.array([0, 1, 2, 3, 5, 6, 7])
BLOCK = np.array([0, 1, 2, 3, 0, 1, 2])


def test_sequence_inputs_three_consecutive_frames_of_one_trial() -> None:
    sequences, keep = sequence_inputs(FRAMES, IMAGE_INDEX, BLOCK, length=3)
    assert keep.tolist() == [False, False, True, True, False, False, True]
    assert sequences.shape == (3, 3, 3, 2, 4) and sequences.dtype == np.float32
    # sample A2 -> frames 0,1,2 ; A3 -> 1,2,3 ; B2 -> 5,6,7 (B0, B1 would reach into trial A)
    assert sequences[:, :, 0, 0, 0].tolist() == [[0, 1, 2], [1, 2, 3], [5, 6, 7]]
    assert np.all(sequences == sequences[:, :, :1, :1, :1])  # each frame is one constant
    assert all(len(set(row)) == 3 for row in sequences[:, :, 0, 0, 0].tolist())


def test_sequence_inputs_other_length_and_bad_index() -> None:
    sequences, keep = sequence_inputs(FRAMES, IMAGE_INDEX, BLOCK, length=2)
    assert keep.tolist() == [False, True, True, True, False, True, True]
    assert sequences[:, :, 0, 0, 0].tolist() == [[0, 1], [1, 2], [2, 3], [5, 6], [6, 7]]
    with pytest.raises(ValueError, match="outside 0 .. 8"):
        sequence_inputs(FRAMES, np.array([9]), np.array([2]))


def test_split_validation_trials_whole_trials_deterministic() -> None:
    trials = [f"trial_{i:02d}" for i in range(10)]
    train, validation = split_validation_trials(trials * 3, fraction=0.2, seed=0)
    assert len(validation) == 2 and len(train) == 8
    assert sorted(train + validation) == trials
    assert (train, validation) == split_validation_trials(trials[::-1], fraction=0.2, seed=0)
    others = {tuple(split_validation_trials(trials, 0.2, seed)[1]) for seed in range(5)}
    assert len(others) > 1
    assert len(split_validation_trials(trials, 0.01, 0)[1]) == 1
    assert len(split_validation_trials(["a", "b", "c"], 0.99, 0)[1]) == 2
    with pytest.raises(ValueError, match="at least 2 distinct trials"):
        split_validation_trials(["a", "a"], 0.5, 0)


def _problem(n: int, seed: int) -> tuple[torch.Tensor, torch.Tensor]:
    """(n, 3, 3, 7) images; class 1 where channel 0 has a positive mean."""
    generator = torch.Generator().manual_seed(seed)
    x = torch.randn(n, 3, 3, 7, generator=generator)
    return x, (x[:, 0].mean(dim=(1, 2)) > 0).long()


def _train(seed: int, init_seed: int, epochs: int, selection: str,
           val: tuple[torch.Tensor, torch.Tensor] | None) -> tuple[object, torch.nn.Module]:
    x, y = _problem(256, 0)
    model = seeded_model("eventnet_c", 3, 7, seed=init_seed)
    val_x, val_y = (None, None) if val is None else val
    config = TrainConfig(learning_rate=1e-3, epochs=epochs, seed=seed, selection=selection)
    return train_classifier(model, x, y, val_x, val_y, config), model


def _as_bytes(state: dict[str, torch.Tensor]) -> dict[str, bytes]:
    return {name: tensor.numpy().tobytes() for name, tensor in state.items()}


def test_same_seed_byte_identical_and_different_seeds_differ() -> None:
    first, _ = _train(seed=3, init_seed=3, epochs=2, selection="last", val=None)
    second, _ = _train(seed=3, init_seed=3, epochs=2, selection="last", val=None)
    assert _as_bytes(first.state_dict) == _as_bytes(second.state_dict)
    assert [r["train_loss"] for r in first.history] == [r["train_loss"] for r in second.history]
    other_shuffle, _ = _train(seed=4, init_seed=3, epochs=2, selection="last", val=None)
    other_init, _ = _train(seed=3, init_seed=4, epochs=2, selection="last", val=None)
    for other in (other_shuffle, other_init):
        assert _as_bytes(other.state_dict)["classifier.weight"] != _as_bytes(
            first.state_dict)["classifier.weight"]


def test_seeded_model_leaves_the_global_rng_alone() -> None:
    torch.manual_seed(123)
    expected = torch.rand(3)
    torch.manual_seed(123)
    seeded_model("eventnet_c", 3, 7, seed=9)
    assert torch.equal(torch.rand(3), expected)


def test_validation_selection_uses_validation_only() -> None:
    x, y = _problem(256, 0)
    # Validation labels are the opposite of the rule the model learns: the more it learns the
    # worse its validation F1, so the first epoch is the best one.
    inverted = (x[:128], 1 - y[:128])
    result, model = _train(seed=0, init_seed=0, epochs=4, selection="validation", val=inverted)
    scores = [r["val_macro_f1"] for r in result.history]
    assert result.selected_epoch == 1 + int(np.argmax(scores)) == 1
    assert scores[0] > max(scores[1:])
    # the returned state (and the model) is exactly the epoch-1 state of the same run
    epoch_one, _ = _train(seed=0, init_seed=0, epochs=1, selection="last", val=None)
    assert _as_bytes(result.state_dict) == _as_bytes(epoch_one.state_dict)
    assert _as_bytes({k: v for k, v in model.state_dict().items()}) == _as_bytes(
        epoch_one.state_dict)
    # with truthful validation labels the same run keeps a later epoch
    truthful, _ = _train(seed=0, init_seed=0, epochs=4, selection="validation",
                         val=(x[:128], y[:128]))
    truthful_scores = [r["val_macro_f1"] for r in truthful.history]
    assert truthful.selected_epoch == 1 + int(np.argmax(truthful_scores)) > 1


def test_train_classifier_has_no_way_in_for_test_data() -> None:
    parameters = inspect.signature(train_classifier).parameters
    assert list(parameters) == ["model", "train_x", "train_y", "val_x", "val_y", "config", "name"]
    assert parameters["name"].kind is inspect.Parameter.KEYWORD_ONLY  # a label for progress
    with pytest.raises(ValueError, match="needs validation data"):
        _train(seed=0, init_seed=0, epochs=1, selection="validation", val=None)
    with pytest.raises(ValueError, match="selection must be one of validation, last"):
        TrainConfig(learning_rate=1e-3, epochs=1, selection="test")


def test_history_records_and_mode_restored() -> None:
    x, y = _problem(64, 1)
    model = seeded_model("eventnet_c", 3, 7, seed=0)
    model.eval()
    deterministic_before = torch.are_deterministic_algorithms_enabled()
    result = train_classifier(model, x, y, x[:16], y[:16], TrainConfig(1e-3, 2, selection="last"))
    assert model.training is False
    assert torch.are_deterministic_algorithms_enabled() is deterministic_before
    assert result.selected_epoch == 2
    assert [r["epoch"] for r in result.history] == [1, 2]
    assert set(result.history[0]) == {"epoch", "train_loss", "val_loss", "val_f1_0", "val_f1_1",
                                      "val_macro_f1", "seconds"}
    record = result.history[1]
    predicted = predict_logits(model, x[:16]).argmax(1).numpy()
    f1 = per_class_f1(y[:16].numpy(), predicted, 2)
    assert (record["val_f1_0"], record["val_f1_1"]) == (f1[0], f1[1])
    assert record["val_macro_f1"] == pytest.approx((f1[0] + f1[1]) / 2, abs=1e-12)


def test_per_class_f1_exact() -> None:
    labels = np.array([0, 0, 1, 1, 1])
    predicted = np.array([0, 1, 1, 1, 0])
    # class 0: TP 1, FP 1, FN 1 -> 2/4 ; class 1: TP 2, FP 1, FN 1 -> 4/6 ; class 2: absent -> 0
    assert per_class_f1(labels, predicted, 3) == [0.5, 4 / 6, 0.0]


def test_predict_logits_restores_mode() -> None:
    model = seeded_model("eventnet_c", 3, 7, seed=0)
    model.train()
    x, _ = _problem(10, 2)
    logits = predict_logits(model, x, batch_size=3)
    assert model.training is True and logits.shape == (10, 2) and not logits.requires_grad
    with torch.no_grad():
        model.eval()
        torch.testing.assert_close(logits, model(x), rtol=0, atol=1e-6)


def test_checkpoint_round_trip_exact(tmp_path: Path) -> None:
    state = seeded_model("eventnet_c", 3, 7, seed=5).state_dict()
    metadata = {"model": "eventnet_c", "epoch": 3, "learning_rate": 0.001, "number_text": "3"}
    path = tmp_path / "models" / "model.safetensors"
    save_checkpoint(path, state, metadata)
    assert [p.name for p in path.parent.iterdir()] == ["model.safetensors"]  # no temp file left
    loaded, loaded_metadata = load_checkpoint(path)
    assert sorted(loaded) == sorted(state)
    assert _as_bytes(loaded) == _as_bytes(state)
    assert all(loaded[name].dtype == state[name].dtype for name in state)
    assert loaded_metadata == metadata
    assert type(loaded_metadata["epoch"]) is int and loaded_metadata["number_text"] == "3"


PAYLOAD_RAN: list[bool] = []


def _set_flag() -> None:
    PAYLOAD_RAN.append(True)


class Payload:
    def __reduce__(self) -> tuple[object, tuple[()]]:
        return _set_flag, ()


def test_pickle_disguised_as_safetensors_is_refused_unexecuted(tmp_path: Path) -> None:
    pickled = tmp_path / "model.safetensors"
    pickled.write_bytes(pickle.dumps({"weight": Payload()}))
    with pytest.raises(ValueError, match="not a safetensors file"):
        load_checkpoint(pickled)
    zipped = tmp_path / "torch_save.safetensors"
    torch.save({"weight": torch.zeros(2)}, zipped)
    with pytest.raises(ValueError, match="not a safetensors file"):
        load_checkpoint(zipped)
    assert PAYLOAD_RAN == []


def test_checkpoint_metadata_types_checked(tmp_path: Path) -> None:
    with pytest.raises(TypeError, match="metadata 'bad'"):
        save_checkpoint(tmp_path / "m.safetensors", {"w": torch.zeros(1)}, {"bad": [1]})
    assert not (tmp_path / "m.safetensors").exists()


def _train_precision(precision: str) -> dict[str, bytes]:
    x, y = _problem(128, 2)
    model = seeded_model("eventnet_c", 3, 7, seed=5)
    config = TrainConfig(learning_rate=1e-3, epochs=1, seed=5, selection="last",
                         precision=precision)
    return _as_bytes(train_classifier(model, x, y, None, None, config).state_dict)


def test_bfloat16_training_is_reproducible_and_really_bfloat16() -> None:
    bf16 = _train_precision("bfloat16")
    assert bf16 == _train_precision("bfloat16")
    fp32 = _train_precision("float32")
    assert bf16["conv1.weight"] != fp32["conv1.weight"]
    # the weights themselves stay float32 (autocast is mixed precision)
    assert len(bf16["conv1.weight"]) == len(fp32["conv1.weight"]) == 32 * 3 * 5 * 4
    with pytest.raises(ValueError, match="precision must be one of float32, bfloat16"):
        TrainConfig(learning_rate=1e-3, epochs=1, precision="float16")


def test_autocast_steps_see_bfloat16_activations() -> None:
    seen: list[torch.dtype] = []
    model = seeded_model("eventnet_c", 3, 7, seed=0)
    handle = model.conv3.register_forward_hook(lambda m, i, o: seen.append(o.dtype))
    x, y = _problem(32, 0)
    try:
        train_classifier(model, x, y, x, y, TrainConfig(1e-3, 1, batch_size=32,
                                                        selection="last", precision="bfloat16"))
    finally:
        handle.remove()
    # one training batch under autocast, then the validation pass in float32
    assert seen == [torch.bfloat16, torch.float32]
