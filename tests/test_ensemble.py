"""Vectorised ensembles: member k is model k trained alone (same init, batch order, Adam, epoch
selection), to float rounding; checkpoints keep the EventNetC layout."""

from __future__ import annotations

import copy
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
import torch
from test_experiment import spec as toy_spec
from test_experiment import toy_side

from kinodyn.learn.checkpoints import load_checkpoint
from kinodyn.learn.ensemble import MaskedAdam, Member, batched_forward, train_ensemble
from kinodyn.learn.experiment import RunSpec, ensembles, train_ensemble_runs, train_run
from kinodyn.learn.models import EventNetC
from kinodyn.learn.training import TrainConfig, seeded_model, train_classifier
from kinodyn.pipeline.artifacts import write_npz

TOLERANCE = 1e-5


# one torch thread, as the stages run (conftest.py)
pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _data(n: int, shape: tuple[int, ...], seed: int) -> tuple[torch.Tensor, torch.Tensor]:
    generator = torch.Generator().manual_seed(seed)
    x = torch.randn(n, *shape, generator=generator)
    return x, (x.flatten(1)[:, :5].mean(1) > 0).long()


def _members(architecture: str, shape: tuple[int, ...], sizes: list[int],
             precision: str = "float32") -> list[Member]:
    """One member per size: its own data, validation data, seed and learning rate; batch 8,
    one epoch, so a size of 17..24 is 3 steps and 9 is 2 (that member sits the third out)."""
    members = []
    for k, size in enumerate(sizes):
        x, y = _data(size, shape, seed=k)
        val_x, val_y = _data(6 + k, shape, seed=100 + k)
        config = TrainConfig(learning_rate=1e-3 * (k + 1), epochs=1, batch_size=8, seed=10 + k,
                             precision=precision)
        model = seeded_model(architecture, shape[-2], shape[-1], seed=k)
        members.append(Member(model, x, y, val_x, val_y, config))
    return members


def _assert_members_equal_their_own_loops(members: list[Member], probe: torch.Tensor) -> None:
    initial = [copy.deepcopy(member.model.state_dict()) for member in members]
    results = train_ensemble(members)
    for k, member in enumerate(members):
        assert all(torch.equal(value, initial[k][name])  # the members' models are untouched
                   for name, value in member.model.state_dict().items())
        alone = train_classifier(member.model, member.train_x, member.train_y, member.val_x,
                                 member.val_y, member.config)
        together = results[k]
        assert together.state_dict.keys() == alone.state_dict.keys()
        for name, value in alone.state_dict.items():
            assert together.state_dict[name].shape == value.shape
            assert torch.allclose(together.state_dict[name], value, atol=TOLERANCE, rtol=0), name
        assert together.selected_epoch == alone.selected_epoch
        assert together.history[0]["train_loss"] == pytest.approx(
            alone.history[0]["train_loss"], abs=TOLERANCE)
        assert together.history[0]["val_macro_f1"] == alone.history[0]["val_macro_f1"]
        reloaded = copy.deepcopy(member.model)
        reloaded.load_state_dict(together.state_dict)  # the network's own layout, strict
        with torch.no_grad():
            assert torch.allclose(reloaded(probe), member.model(probe), atol=TOLERANCE, rtol=0)


def test_eventnet_c_members_equal_their_own_three_step_loops() -> None:
    members = _members("eventnet_c", (3, 4, 9), [24, 20, 17, 9])
    # the trained weights really moved: 3 Adam steps of lr 1e-3 move a weight by up to 3e-3
    before = members[0].model.state_dict()["conv1.weight"].clone()
    _assert_members_equal_their_own_loops(members, _data(5, (3, 4, 9), seed=7)[0])
    assert not torch.allclose(members[0].model.state_dict()["conv1.weight"], before)


def test_a_member_trains_bit_for_bit_as_it_would_alone_in_the_ensemble() -> None:
    # Members of 1, 3 and 2 epochs: from epoch 2 on the first sits out and is not computed,
    # from epoch 3 the third too. Each member's weights and losses are bit for bit those of an
    # ensemble of that member alone: the others' presence changes none of its arithmetic.
    members = _members("eventnet_c", (3, 4, 9), [24, 20, 17])
    members = [replace(m, config=replace(m.config, epochs=e, selection="last"))
               for m, e in zip(members, (1, 3, 2), strict=True)]
    together = train_ensemble(members)
    for k, member in enumerate(members):
        [alone] = train_ensemble([member])
        assert [len(r.history) for r in (alone, together[k])] == [member.config.epochs] * 2
        for name, value in alone.state_dict.items():
            assert torch.equal(together[k].state_dict[name], value), (k, name)
        assert [e["train_loss"] for e in together[k].history] == [
            e["train_loss"] for e in alone.history]


def test_batched_forward_is_each_members_forward() -> None:
    models = [seeded_model("eventnet_c", 9, 10, seed=k) for k in range(3)]
    params = {name: torch.stack([m.state_dict()[name] for m in models])
              for name in models[0].state_dict()}
    x = _data(3 * 4, (3, 9, 10), seed=1)[0].view(3, 4, 3, 9, 10)
    with torch.no_grad():
        logits = batched_forward(models[0])(params, x)
        expected = torch.stack([model(x[k]) for k, model in enumerate(models)])
    assert logits.shape == (3, 4, 2)
    assert torch.allclose(logits, expected, atol=1e-6, rtol=0)


def test_masked_adam_leaves_an_inactive_row_exactly_alone() -> None:
    flat = torch.tensor([[1.0, 2.0], [3.0, 4.0]])
    adam = MaskedAdam(flat, [0.1, 0.1])
    adam.step(torch.tensor([[0.5, -0.5], [7.0, 7.0]]), torch.tensor([True, False]))
    # Adam's first step moves each weight by lr against its gradient's sign (to ~1e-7)
    assert torch.allclose(flat[0], torch.tensor([0.9, 2.1]), atol=1e-6)
    assert flat[1].tolist() == [3.0, 4.0]
    assert adam.steps.flatten().tolist() == [1.0, 0.0]
    assert adam.m[1].tolist() == [0.0, 0.0] and adam.v[1].tolist() == [0.0, 0.0]


def _spec(model: str, seed: int, architecture: str = "eventnet_c", epochs: int = 25) -> RunSpec:
    return RunSpec(model=model, seed=seed, architecture=architecture, split="random",
                   learning_rate=1e-3, epochs=epochs, batch_size=32, selection="validation",
                   validation_fraction=0.2)


def test_ensembles_group_by_architecture_epochs_and_balance_workers() -> None:
    c1 = [_spec("c1", s) for s in range(3)]
    c2 = [_spec("c2", s) for s in range(3)]
    lstm = [_spec("clstm", s, "eventnet_clstm") for s in range(3)]
    short = [_spec("p", s, epochs=2) for s in range(2)]
    assert ensembles(lstm + c1 + c2, workers=2) == [[lstm[0]], [lstm[1]], [lstm[2]], c1 + c2]
    assert ensembles(c1 + c2, workers=2) == [c1, c2]  # one group, cut in two
    assert ensembles(c1 + c2, workers=1) == [c1 + c2]
    assert ensembles(c1 + short, workers=2) == [c1, short]
    assert ensembles(c1[:1], workers=4) == [c1[:1]]


def test_ensemble_runs_write_the_checkpoints_of_runs_trained_alone(tmp_path) -> None:
    frames, labels = toy_side("train", np.random.default_rng(0))
    write_npz(tmp_path / "images" / "toy.npz", {"train_images": frames})
    specs = [toy_spec(), RunSpec(**{**toy_spec().__dict__, "seed": 1, "learning_rate": 3e-3})]
    together = [tmp_path / f"together-{s.seed}.safetensors" for s in specs]
    curves = train_ensemble_runs(specs, tmp_path / "images", pd.DataFrame(labels), together)
    for spec, path, curve in zip(specs, together, curves, strict=True):
        alone = tmp_path / f"alone-{spec.seed}.safetensors"
        alone_curve = train_run(spec, tmp_path / "images", labels, alone)
        state, metadata = load_checkpoint(path)
        expected_state, expected_metadata = load_checkpoint(alone)
        assert metadata == expected_metadata  # spec, epoch kept, validation trials, counts
        assert list(state) == list(expected_state)
        assert all(torch.allclose(state[n], expected_state[n], atol=TOLERANCE, rtol=0)
                   for n in state)
        assert [r["selected"] for r in curve] == [r["selected"] for r in alone_curve]
        assert [r["val_macro_f1"] for r in curve] == [r["val_macro_f1"] for r in alone_curve]
        EventNetC(9, 10).load_state_dict(state)
