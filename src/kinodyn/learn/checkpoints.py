"""Safetensors checkpoints: written atomically and byte-reproducibly, read without unpickling.

Only safetensors is read; any other file (a pickle, a ``torch.save`` zip) is refused before a
byte of it is interpreted as anything but a header.
"""

from __future__ import annotations

import json
import os
import struct
from pathlib import Path

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from kinodyn.errors import ArtifactError
from kinodyn.pipeline.artifacts import atomic_path

MetadataValue = str | int | float
METADATA_KEY = "kinodyn"


def save_checkpoint(
    path: str | os.PathLike[str],
    state_dict: dict[str, torch.Tensor],
    metadata: dict[str, MetadataValue],
) -> None:
    """Write ``state_dict`` as safetensors, atomically and byte-reproducibly.

    ``metadata`` is stored as one key-sorted JSON string under the safetensors metadata key
    :data:`METADATA_KEY`: safetensors keeps its string metadata in a hash map whose order
    changes from process to process, so several keys would give different bytes each time.
    """
    for key, value in metadata.items():
        if not isinstance(value, str | int | float):
            raise TypeError(f"metadata {key!r} must be str, int or float, got {type(value)}")
    encoded = {METADATA_KEY: json.dumps(metadata, allow_nan=False, sort_keys=True)}
    tensors = {name: tensor.detach().cpu().contiguous().clone() for name, tensor in
               state_dict.items()}
    with atomic_path(path) as tmp:
        save_file(tensors, str(tmp), metadata=encoded)


def _read_safetensors_header(path: Path) -> dict[str, object]:
    """The JSON header of a safetensors file; :class:`ArtifactError` for anything else (never
    unpickled)."""
    try:
        return _parse_header(path)
    except OSError as error:
        raise ArtifactError(f"{path}: cannot be read ({error.strerror or error})") from None


def _parse_header(path: Path) -> dict[str, object]:
    size = path.stat().st_size
    with open(path, "rb") as handle:
        prefix = handle.read(8)
        if len(prefix) < 8:
            raise ArtifactError(f"{path}: not a safetensors file (shorter than its 8-byte header)")
        (header_length,) = struct.unpack("<Q", prefix)
        if header_length < 2 or header_length > size - 8:
            raise ArtifactError(
                f"{path}: not a safetensors file (header length {header_length} does not fit "
                f"a {size}-byte file; a pickle or torch.save file cannot be read here)"
            )
        raw = handle.read(header_length)
    try:
        header = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise ArtifactError(f"{path}: not a safetensors file (header is not JSON)") from None
    if not isinstance(header, dict):
        raise ArtifactError(f"{path}: not a safetensors file (header is not a JSON object)")
    return header


def checkpoint_metadata(path: str | os.PathLike[str]) -> dict[str, MetadataValue]:
    """The metadata of a checkpoint written by :func:`save_checkpoint`, from its header alone
    (no tensor is read); a file that is not one is an :class:`ArtifactError` naming it."""
    path = Path(path)
    header = _read_safetensors_header(path)
    raw_metadata = header.get("__metadata__", {}) or {}
    if not isinstance(raw_metadata, dict):
        raise ArtifactError(f"{path}: safetensors metadata is not a JSON object")
    try:
        metadata = json.loads(raw_metadata.get(METADATA_KEY, "{}"))
    except (TypeError, json.JSONDecodeError):
        raise ArtifactError(f"{path}: checkpoint metadata is not JSON-encoded") from None
    if not isinstance(metadata, dict):
        raise ArtifactError(f"{path}: checkpoint metadata is not a JSON object")
    return metadata


def load_checkpoint(
    path: str | os.PathLike[str],
) -> tuple[dict[str, torch.Tensor], dict[str, MetadataValue]]:
    """``(state_dict, metadata)`` of a checkpoint written by :func:`save_checkpoint`.

    Only safetensors is read; any other file (a pickle, a ``torch.save`` zip) is refused with an
    :class:`ArtifactError` (a ValueError, one line naming the file) before a byte of it is
    interpreted as anything but a header (:func:`checkpoint_metadata`).
    """
    metadata = checkpoint_metadata(path)
    try:
        state_dict = load_file(str(path))
    except (SafetensorError, OSError) as error:
        raise ArtifactError(f"{path}: not a complete safetensors file ({error})") from None
    return state_dict, metadata
