"""A trained run as the pipeline left it: checkpoint, fitted scaler, and the params it used.

The paths come from ``dvc.yaml`` (the train stage's ``models`` folder, the scale stage's
``scalers.json``) and ``params.yaml`` beside it, so a run is named as the pipeline names it:
dataset, model key and seed (``cutting``, ``c1``, ``0`` -> ``models/c1-s0.safetensors``).
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
import yaml

from kinodyn.data.encoding import ColorTable, color_table
from kinodyn.data.scaling import MinMaxScaler, scalers_from_json
from kinodyn.errors import ArtifactError, ConfigError
from kinodyn.explain.maps import load_model
from kinodyn.learn.experiment import Run
from kinodyn.pipeline.artifacts import read_json
from kinodyn.pipeline.params import Params, load_params, read_params

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class RunFiles:
    """Where a trained run's three inputs lie."""

    checkpoint: Path
    scalers: Path
    params: Path


@dataclass(frozen=True)
class TrainedRun:
    """What prediction needs: the model (eval mode), its split's training scaler, the colour
    table and the params (layout, block size M, label settings) it was trained with."""

    model: torch.nn.Module
    architecture: str
    split: str
    run: str
    scaler: MinMaxScaler
    table: ColorTable
    params: Params
    files: RunFiles | None = None  # None: built in memory (the latency benchmark)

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
    params = root / "params.yaml"
    found = load_params(params, validate=False)["dataset"]["name"]
    if found != dataset:
        raise ConfigError(f"{params}: the pipeline's outputs are of dataset {found!r}, not "
                          f"{dataset!r}; run `kinodyn config dataset={dataset} && "
                          f"dvc repro train` first, or pass the files' paths")
    return RunFiles(Run(model, seed).checkpoint(root / models), root / scalers, params)


def load_trained(files: RunFiles) -> TrainedRun:
    """Load and cross-check a run: the checkpoint's features and block size must be the
    params', and the scaler's features the layout's (an :class:`ArtifactError` otherwise)."""
    params = read_params(load_params(files.params, validate=False))
    model, metadata = load_model(files.checkpoint)
    spec = json.loads(str(metadata.get("spec", "{}")))
    if "split" not in spec:
        raise ArtifactError(f"{files.checkpoint}: checkpoint metadata has no run spec (split)")
    layout, block_size = params.dataset.layout, params.encode.block_size
    if (int(metadata["n_features"]), int(metadata["block_size"])) != (len(layout), block_size):
        raise ArtifactError(
            f"{files.checkpoint}: trained on {metadata['n_features']} features x "
            f"{metadata['block_size']} columns, but {files.params} has {len(layout)} x "
            f"{block_size}")
    fitted = read_json(files.scalers)
    if spec["split"] not in fitted:
        raise ArtifactError(f"{files.scalers}: no scaler of split {spec['split']!r}")
    scaler, _ = scalers_from_json(fitted[spec["split"]])
    if scaler.features != layout.block_names:
        raise ArtifactError(f"{files.scalers}: scaler features {', '.join(scaler.features)} "
                            f"are not {files.params}'s {', '.join(layout.block_names)}")
    logger.info("loaded run %s (%s, split %s)", metadata.get("run"), metadata["architecture"],
                spec["split"])
    return TrainedRun(model=model, architecture=str(metadata["architecture"]),
                      split=str(spec["split"]), run=str(metadata.get("run", "")),
                      scaler=scaler, table=color_table(params.encode.colormap),
                      params=params, files=files)
