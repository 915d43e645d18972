"""The train stage's two-half jobs (kinodyn.learn.jobs) and their scheduler
(kinodyn.pipeline.parallel.parallel_then): a refit run split in two writes the checkpoint and
curve that training it whole writes, byte for byte."""

from __future__ import annotations

import dataclasses
import os
import time

import numpy as np
import pytest
from test_experiment import spec as toy_spec
from test_experiment import toy_side

from kinodyn.learn.experiment import train_run
from kinodyn.learn.jobs import first_half, second_half, splits_in_two
from kinodyn.learn.training import TrainResult
from kinodyn.pipeline.artifacts import write_npz, write_parquet
from kinodyn.pipeline.parallel import parallel_then

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _toy(tmp_path):
    frames, labels = toy_side("train", np.random.default_rng(0))
    write_npz(tmp_path / "images" / "toy.npz", {"train_images": frames})
    write_parquet(tmp_path / "labels.parquet", labels)
    (tmp_path / "halves").mkdir()
    return labels


@pytest.mark.parametrize("architecture", ["eventnet_clstm", "eventnet_c"])
def test_a_refit_run_in_two_halves_is_the_run_trained_whole(tmp_path, architecture) -> None:
    labels = _toy(tmp_path)
    spec = dataclasses.replace(toy_spec(architecture), selection="refit", epochs=3)
    whole = train_run(spec, tmp_path / "images", labels, tmp_path / "whole.safetensors")
    group = [spec]
    assert splits_in_two(group)
    choices = first_half(group, tmp_path / "images", tmp_path / "labels.parquet",
                         tmp_path / "halves")
    assert not list((tmp_path / "halves").iterdir())  # the first half writes nothing
    (choice,) = choices
    assert isinstance(choice, TrainResult) and [r["epoch"] for r in choice.history] == [1, 2, 3]
    (curve,) = second_half(group, tmp_path / "images", tmp_path / "labels.parquet",
                           tmp_path / "halves", choices)
    assert curve == whole
    assert (tmp_path / "halves" / "toy-s0.safetensors").read_bytes() == (
        tmp_path / "whole.safetensors").read_bytes()


def test_other_groups_train_whole_in_the_first_half(tmp_path) -> None:
    labels = _toy(tmp_path)
    spec = toy_spec()  # selection: validation, one training
    assert not splits_in_two([spec])
    whole = train_run(spec, tmp_path / "images", labels, tmp_path / "whole.safetensors")
    first = first_half([spec], tmp_path / "images", tmp_path / "labels.parquet",
                       tmp_path / "halves")
    assert first == [whole]
    assert (tmp_path / "halves" / "toy-s0.safetensors").read_bytes() == (
        tmp_path / "whole.safetensors").read_bytes()
    assert second_half([spec], tmp_path / "images", tmp_path / "labels.parquet",
                       tmp_path / "halves", first) is first
    ensemble = [spec, dataclasses.replace(spec, seed=1)]
    assert not splits_in_two([dataclasses.replace(s, selection="refit") for s in ensemble])


def _first(seconds: float, tag: str) -> tuple[str, int]:
    time.sleep(seconds)
    return tag, os.getpid()


def _then(seconds: float, tag: str, first: tuple[str, int]) -> tuple[str, str, int, int]:
    return tag, first[0], first[1], os.getpid()


def test_parallel_then_passes_each_first_result_to_its_then_in_job_order() -> None:
    jobs = [(0.6, "a"), (0.0, "b"), (0.2, "c")]  # a's first half finishes last
    results = parallel_then(_first, _then, jobs, workers=2)
    assert [r[:2] for r in results] == [("a", "a"), ("b", "b"), ("c", "c")]
    assert os.getpid() not in {pid for r in results for pid in r[2:]}  # in the workers
    in_process = parallel_then(_first, _then, jobs, workers=1)
    assert in_process == [(t, t, os.getpid(), os.getpid()) for _, t in jobs]
