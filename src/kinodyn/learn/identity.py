"""What a model file was trained for, and the check that it is the run it is loaded for.

A checkpoint's metadata (:mod:`kinodyn.learn.checkpoints`) names its run and seed, its
architecture, its feature layout (the image rows, in order), its block size M, its run spec
(:class:`~kinodyn.learn.experiment.RunSpec`: split, learning rate, epochs, ...), a digest of
those params, and a digest of its training inputs (the split's encoded images and the labels
table). Every loader (the gradcam and trust stages, ``kinodyn predict``, the ONNX export, the
protocols tool) checks a file against the run it is asked for, so that another run's model
copied over this one, a model of another architecture, layout or block size, or a model
trained on other images is refused in one line instead of giving numbers for the wrong run.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from kinodyn.errors import ArtifactError
from kinodyn.names.architectures import ARCHITECTURES
from kinodyn.pipeline.digests import hash_file

#: The metadata keys every checkpoint of the train stage carries (besides the training facts:
#: selected epoch, sample counts, validation trials).
IDENTITY_KEYS: tuple[str, ...] = ("run", "seed", "architecture", "features", "n_features",
                                  "block_size", "spec", "params_sha256", "inputs_sha256")
_RETRAIN = "run `dvc repro train`"


def inputs_sha256(images_file: Path, labels: pd.DataFrame) -> str:
    """SHA-256 of a run's training inputs: the bytes of its split's encoded images
    (``images/<split>.npz``) and the content of the labels table (every split's rows, hashed
    by pandas' stable row hash, so a table read from the same parquet gives the same digest)."""
    digest = hash_file(images_file, hashlib.sha256())
    digest.update(pd.util.hash_pandas_object(labels, index=False).to_numpy().tobytes())
    digest.update(",".join(map(str, labels.columns)).encode())
    return digest.hexdigest()


@dataclass(frozen=True)
class ModelIdentity:
    """What a model was trained for; ``inputs_sha256`` is None where the expected side does not
    have the training inputs at hand (``kinodyn predict`` without ``data/processed``)."""

    run: str
    seed: int
    architecture: str
    features: tuple[str, ...]
    block_size: int
    spec: dict[str, Any]
    inputs_sha256: str | None

    @property
    def params_sha256(self) -> str:
        """SHA-256 of the params the model was trained with: its spec, layout and block size."""
        text = json.dumps({"spec": self.spec, "features": list(self.features),
                           "block_size": self.block_size}, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()

    def metadata(self) -> dict[str, str | int]:
        """The checkpoint metadata entries of :data:`IDENTITY_KEYS`."""
        return {"run": self.run, "seed": self.seed, "architecture": self.architecture,
                "features": ",".join(self.features), "n_features": len(self.features),
                "block_size": self.block_size, "spec": json.dumps(self.spec, sort_keys=True),
                "params_sha256": self.params_sha256, "inputs_sha256": self.inputs_sha256 or ""}


def read_identity(path: Path, metadata: dict[str, Any]) -> ModelIdentity:
    """The identity recorded in ``metadata`` of checkpoint ``path``, its shape checked: one
    :class:`ArtifactError` line naming the file and every missing or mistyped entry."""
    missing = [key for key in IDENTITY_KEYS if key not in metadata]
    if missing:
        raise ArtifactError(f"{path}: not a model file of this pipeline's train stage "
                            f"(its metadata has no {', '.join(missing)}); {_RETRAIN}")
    wrong = [key for key, kind in (("run", str), ("seed", int), ("architecture", str),
                                   ("features", str), ("n_features", int), ("block_size", int),
                                   ("spec", str), ("params_sha256", str),
                                   ("inputs_sha256", str))
             if not isinstance(metadata[key], kind) or isinstance(metadata[key], bool)]
    if wrong:
        raise ArtifactError(f"{path}: checkpoint metadata {', '.join(wrong)} of the wrong type; "
                            f"the file is damaged: {_RETRAIN}")
    try:
        spec = json.loads(metadata["spec"])
    except json.JSONDecodeError:
        raise ArtifactError(f"{path}: checkpoint metadata spec is not JSON; the file is "
                            f"damaged: {_RETRAIN}") from None
    if not isinstance(spec, dict):
        raise ArtifactError(f"{path}: checkpoint metadata spec is not a JSON object; "
                            f"{_RETRAIN}")
    if metadata["architecture"] not in ARCHITECTURES:
        raise ArtifactError(f"{path}: unknown architecture {metadata['architecture']!r} (known: "
                            f"{', '.join(ARCHITECTURES)}); {_RETRAIN}")
    features = tuple(name for name in metadata["features"].split(",") if name)
    found = ModelIdentity(run=metadata["run"], seed=metadata["seed"],
                          architecture=metadata["architecture"], features=features,
                          block_size=metadata["block_size"], spec=spec,
                          inputs_sha256=metadata["inputs_sha256"] or None)
    if len(features) != metadata["n_features"] or found.params_sha256 != metadata[
            "params_sha256"]:
        raise ArtifactError(f"{path}: checkpoint metadata does not agree with itself (features "
                            f"or params digest); the file is damaged: {_RETRAIN}")
    return found


def check_identity(path: Path, found: ModelIdentity, expected: ModelIdentity) -> None:
    """Refuse checkpoint ``path`` unless ``found`` is ``expected``: one :class:`ArtifactError`
    line naming each difference (the training inputs only where ``expected`` has them)."""
    differences = []
    if found.run != expected.run:
        differences.append(f"it is run {found.run}'s model, not {expected.run}'s")
    if found.architecture != expected.architecture:
        differences.append(f"architecture {found.architecture}, the params say "
                           f"{expected.architecture}")
    if found.features != expected.features:
        differences.append(f"features {','.join(found.features)}, the params say "
                           f"{','.join(expected.features)}")
    if found.block_size != expected.block_size:
        differences.append(f"block size M = {found.block_size}, the params say "
                           f"{expected.block_size}")
    changed = sorted(key for key in set(found.spec) | set(expected.spec)
                     if key not in ("model", "seed", "architecture", "features")
                     and found.spec.get(key) != expected.spec.get(key))
    if changed:
        differences.append("trained with other " + ", ".join(
            f"{key} ({found.spec.get(key)!r}, the params say {expected.spec.get(key)!r})"
            for key in changed))
    if expected.inputs_sha256 is not None and found.inputs_sha256 != expected.inputs_sha256:
        differences.append("trained on other images or labels than the ones here")
    if differences:
        raise ArtifactError(f"{path}: not the model of run {expected.run}: "
                            f"{'; '.join(differences)}; {_RETRAIN}")


def check_models_folder(folder: Path, checkpoints: Iterable[Path]) -> None:
    """Refuse a models folder that holds anything besides ``checkpoints`` (the params' runs):
    one :class:`ArtifactError` line naming the first strays. DVC hashes the whole folder, so
    another run's file (left by a train stage that outlived its killed ``dvc repro``, or copied
    in) would be recorded, and reported, as this run's."""
    wanted = {Path(path).name for path in checkpoints}
    strays = sorted(entry.name for entry in folder.iterdir() if entry.name not in wanted)
    if strays:
        shown = ", ".join(strays[:3]) + (f" and {len(strays) - 3} more" if len(strays) > 3
                                         else "")
        raise ArtifactError(f"{folder}: {shown} not of a run of these params (another run's "
                            f"train stage, perhaps one still running after its dvc repro was "
                            f"killed, wrote there); {_RETRAIN}")
