"""Content digests of files and folders: the record's SHA-256 of a report folder
(:mod:`kinodyn.pipeline.staging`), DVC's MD5 of the raw inputs
(:mod:`kinodyn.pipeline.provenance`) and a model's training inputs
(:mod:`kinodyn.learn.identity`). Standard library only, so ``kinodyn config`` stays light."""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Protocol, TypeVar


class _Hash(Protocol):
    def update(self, data: bytes, /) -> None: ...


Digest = TypeVar("Digest", bound=_Hash)


def hash_file(path: str | os.PathLike[str], digest: Digest) -> Digest:
    """``digest`` updated with the bytes of the file ``path``, read 1 MiB at a time; returned."""
    with open(path, "rb") as handle:
        for chunk in iter(lambda: handle.read(1 << 20), b""):
            digest.update(chunk)
    return digest


def file_md5(path: Path) -> str:
    """MD5 of a file's bytes (what DVC 3 records for a file)."""
    # a content hash, as DVC's, not a security measure
    return hash_file(path, hashlib.md5()).hexdigest()  # noqa: S324


def file_sha256(path: Path) -> str:
    return hash_file(path, hashlib.sha256()).hexdigest()


def tree_digests(path: Path, digest: Callable[[Path], str] = file_md5) -> dict[str, str]:
    """``{relative path: digest}`` of every file below ``path`` (links followed, sorted; a file:
    ``{"": digest}``; ``{}`` when it does not exist)."""
    if path.is_file():
        return {"": digest(path)}
    if not path.is_dir():
        return {}
    return {file.relative_to(path).as_posix(): digest(file)
            for file in sorted(path.rglob("*")) if file.is_file()}
