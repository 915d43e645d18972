"""Atomic writing and safe reading of pipeline artifacts (JSON, parquet, npz; never pickle).

Every writer writes to a temporary file in the destination folder and renames it into place,
so a killed stage leaves either nothing or the previous complete file.
"""

from __future__ import annotations

import contextlib
import glob
import json
import os
import tempfile
import zipfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow

from kinodyn.errors import ArtifactError


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` only on success.

    The temporary files a killed earlier write of ``path`` left (``.<name>.*.tmp``) are
    removed first, so that none outlives the next run of the stage that writes ``path`` (a
    file output's folder, ``data/interim`` say, is not itself a DVC output that DVC would
    clear). The pipeline never writes one path from two processes at once.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    for stale in target.parent.glob(f".{glob.escape(target.name)}.*.tmp"):
        stale.unlink(missing_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual permissions
    try:
        yield tmp
        os.replace(tmp, target)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_json(path: str | os.PathLike[str], payload: Any) -> None:
    """Write ``payload`` as indented, key-sorted JSON (byte-stable for equal content)."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(payload, indent=2, sort_keys=True, allow_nan=False) + "\n")


def write_text(path: str | os.PathLike[str], text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def read_json(path: str | os.PathLike[str]) -> Any:
    """Parse a JSON artifact; anything else (a pickle, say) is refused, never executed."""
    try:
        return json.loads(Path(path).read_bytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ArtifactError(f"{path}: not a JSON file ({error})") from None
    except OSError as error:
        raise ArtifactError(f"{path}: cannot be read ({error.strerror or error})") from None


def write_parquet(path: str | os.PathLike[str], frame: pd.DataFrame) -> None:
    with atomic_path(path) as tmp:
        frame.to_parquet(tmp, index=False, engine="pyarrow", compression="zstd")


def write_tsv(path: str | os.PathLike[str], records: list[dict[str, Any]]) -> None:
    """Write records as a tab-separated table with a header (for DVC plots)."""
    with atomic_path(path) as tmp:
        pd.DataFrame.from_records(records).to_csv(tmp, sep="\t", index=False)


def read_parquet(path: str | os.PathLike[str]) -> pd.DataFrame:
    """A parquet table; a missing, truncated or foreign file is an :class:`ArtifactError`."""
    try:
        return pd.read_parquet(path, engine="pyarrow")
    except pyarrow.ArrowException as error:
        raise ArtifactError(f"{path}: not a parquet file ({_one_line(error)})") from None
    except OSError as error:
        raise ArtifactError(f"{path}: cannot be read ({error.strerror or error})") from None


def read_tsv(path: str | os.PathLike[str]) -> pd.DataFrame:
    """A table of :func:`write_tsv`; a missing or unparsable file is an :class:`ArtifactError`."""
    try:
        return pd.read_csv(path, sep="\t")
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as error:
        raise ArtifactError(f"{path}: not a tab-separated table ({_one_line(error)})") from None
    except OSError as error:
        raise ArtifactError(f"{path}: cannot be read ({error.strerror or error})") from None


def _one_line(error: BaseException) -> str:
    """``error``'s message on one line (some libraries spread theirs over several)."""
    return " ".join(str(error).split())


def write_npz(path: str | os.PathLike[str], arrays: Mapping[str, np.ndarray]) -> None:
    """Write arrays uncompressed; object arrays are refused (they would need pickle)."""
    for name, array in arrays.items():
        if np.asarray(array).dtype == object:
            raise TypeError(f"array {name!r} has dtype object, which npz can only store by pickle")
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as handle:
            np.savez(handle, **arrays)


class NpzArrays(dict[str, np.ndarray]):
    """The arrays of one npz file by name; a name it lacks is an :class:`ArtifactError` naming
    the file (not a bare KeyError)."""

    def __init__(self, path: str | os.PathLike[str], arrays: Mapping[str, np.ndarray]) -> None:
        super().__init__(arrays)
        self.path = path

    def __missing__(self, name: str) -> np.ndarray:
        raise ArtifactError(f"{self.path}: no array {name} in this npz file (it has "
                            f"{', '.join(self) or 'none'})")


def read_npz(path: str | os.PathLike[str],
             names: tuple[str, ...] | None = None) -> NpzArrays:
    """Read the arrays ``names`` (default: every one) of an npz file.

    A pickled (object) array is refused, never executed; a missing, truncated or foreign file,
    or one without an array of ``names``, is an :class:`ArtifactError` naming the file, and so
    is a later look-up of an array the file lacks (:class:`NpzArrays`).
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            if not isinstance(data, np.lib.npyio.NpzFile):
                raise ArtifactError(f"{path}: not an npz file (a single .npy array)")
            missing = [name for name in names or () if name not in data.files]
            if missing:
                raise ArtifactError(f"{path}: no array {', '.join(missing)} in this npz file "
                                    f"(it has {', '.join(data.files) or 'none'})")
            return NpzArrays(path, {name: data[name] for name in (names or data.files)})
    except ArtifactError:
        raise
    except (ValueError, zipfile.BadZipFile, EOFError) as error:
        raise ArtifactError(f"{path}: not a plain-array npz file ({_one_line(error)})") from None
    except OSError as error:
        raise ArtifactError(f"{path}: cannot be read ({error.strerror or error})") from None
