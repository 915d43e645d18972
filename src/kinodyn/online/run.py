"""A trained run as the pipeline left it: checkpoint, fitted scaler, and the params it used.

The paths come from ``dvc.yaml`` (the train stage's ``models`` folder, the scale stage's
``scalers.json``) and ``params.yaml`` beside it, so a run is named as the pipeline names it:
dataset, model key and seed (``cutting``, ``c1``, ``0`` -> ``models/c1-s0.safetensors``).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
import yaml

from kinodyn.data.encoding import ColorTable, color_table
from kinodyn.data.scaling import MinMaxScaler, scalers_from_json
from kinodyn.errors import ArtifactError, ConfigError
from kinodyn.explain.attributions import neutral_image
from kinodyn.explain.maps import expected_identity, load_model
from kinodyn.learn.checkpoints import checkpoint_metadata
from kinodyn.learn.experiment import Run, run_specs, side_inputs, side_labels
from kinodyn.learn.identity import read_identity
from kinodyn.pipeline.artifacts import read_json, read_npz, read_parquet
from kinodyn.pipeline.params import Params, load_params, read_params

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class RunFiles:
    """Where a trained run's inputs lie: checkpoint, fitted scalers and params; ``run`` names
    the run the checkpoint must be (None: the run its metadata names, which must be one of the
    params' runs); ``images`` and ``labels``, where given and present, are the encode and label
    stages' outputs the checkpoint must have been trained on."""

    checkpoint: Path
    scalers: Path
    params: Path
    run: str | None = None
    images: Path | None = None
    labels: Path | None = None


@dataclass(frozen=True)
class TrainedRun:
    """What prediction needs: the model (eval mode), its split's training scaler, the colour
    table and the params (layout, block size M, label settings) it was trained with; ``neutral``
    ``(3, L, M)`` the mean of its training images per row and channel (the trust study's
    neutral image, :func:`~kinodyn.explain.attributions.neutral_image`), which row occlusion
    puts in place of a row: None where the run was loaded without its pipeline's images."""

    model: torch.nn.Module
    architecture: str
    split: str
    run: str
    scaler: MinMaxScaler
    table: ColorTable
    params: Params
    files: RunFiles | None = None  # None: built in memory (the latency benchmark)
    neutral: torch.Tensor | None = None

    @property
    def block_size(self) -> int:
        return self.params.encode.block_size


def _substitute(text: str, variables: dict[str, Any]) -> str:
    for name, value in variables.items():
        text = text.replace(f"${{{name}}}", str(value))
    return text


def run_files(root: Path, dataset: str, model: str, seed: int) -> RunFiles:
    """The files of run ``<model>-s<seed>`` in the pipeline checkout ``root``.

    ``root``/params.yaml must be the composition of ``dataset`` (the pipeline's outputs are
    those of the dataset last reproduced): otherwise a :class:`ConfigError` says how to switch.
    """
    stages_file = root / "dvc.yaml"
    if not stages_file.is_file():
        raise ConfigError(f"{stages_file}: no dvc.yaml (pass --checkpoint, --scalers, --params)")
    pipeline = yaml.safe_load(stages_file.read_text(encoding="utf-8"))
    variables: dict[str, Any] = {}
    for entry in pipeline.get("vars", []):
        variables.update(entry)
    stages = pipeline["stages"]
    scalers = _substitute(str(stages["scale"]["outs"][0]), variables)
    models = _substitute(str(stages["train"]["outs"][0]), variables)
    images, labels = (_substitute(str(stages[name]["outs"][0]), variables)
                      for name in ("encode", "label"))
    params = root / "params.yaml"
    found = load_params(params, validate=False)["dataset"]["name"]
    if found != dataset:
        raise ConfigError(f"{params}: the pipeline's outputs are of dataset {found!r}, not "
                          f"{dataset!r}; run `kinodyn config dataset={dataset} && "
                          f"dvc repro train` first, or pass the files' paths")
    run = Run(model, seed)
    return RunFiles(run.checkpoint(root / models), root / scalers, params, run=run.name,
                    images=root / images, labels=root / labels)


def load_trained(files: RunFiles) -> TrainedRun:
    """Load and cross-check a run: the checkpoint must be the params' run ``files.run`` (or the
    params' run its metadata names) with the params' architecture, features, block size and
    training settings, trained on ``files.images`` and ``files.labels`` where they are there
    (:func:`~kinodyn.learn.identity.check_identity`); the scaler's features must be the
    layout's. An :class:`ArtifactError` or :class:`ConfigError` line otherwise. Where the
    images and labels are there, the run's neutral image is computed from its training side."""
    params = read_params(load_params(files.params, validate=False))
    # the run the file names, from its header (load_model reads the tensors once)
    recorded = read_identity(files.checkpoint, checkpoint_metadata(files.checkpoint)).run
    specs = {spec.run_id: spec for spec in run_specs(params)}
    name = files.run or recorded
    if name not in specs:
        raise ConfigError(f"{files.params}: no run {name} (its runs: {', '.join(specs)}); the "
                          f"checkpoint {files.checkpoint} is of run {recorded}")
    spec = specs[name]
    labels = (read_parquet(files.labels) if files.images is not None and files.labels is not None
              and (files.images / f"{spec.split}.npz").is_file() and files.labels.is_file()
              else None)
    model, metadata = load_model(files.checkpoint, expected_identity(
        spec, params.encode.block_size, files.images if labels is not None else None, labels))
    layout = params.dataset.layout
    fitted = read_json(files.scalers)
    if spec.split not in fitted:
        raise ArtifactError(f"{files.scalers}: no scaler of split {spec.split!r}")
    scaler, _ = scalers_from_json(fitted[spec.split])
    if scaler.features != layout.block_names:
        raise ArtifactError(f"{files.scalers}: scaler features {', '.join(scaler.features)} "
                            f"are not {files.params}'s {', '.join(layout.block_names)}")
    neutral = None
    if labels is not None and files.images is not None:
        encoded = read_npz(files.images / f"{spec.split}.npz")
        train = side_inputs(encoded["train_images"], side_labels(labels, spec.split, "train"),
                            spec.architecture)
        neutral = neutral_image(torch.from_numpy(train.x))
    logger.info("loaded run %s (%s, split %s)", name, spec.architecture, spec.split)
    return TrainedRun(model=model, architecture=spec.architecture, split=spec.split, run=name,
                      scaler=scaler, table=color_table(params.encode.colormap),
                      params=params, files=files, neutral=neutral)
