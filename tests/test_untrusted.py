"""Artifacts carrying a pickle payload are refused without executing it."""

from __future__ import annotations

import io
import pickle
import zipfile
from pathlib import Path

import numpy as np
import pytest

from kinodyn.errors import ArtifactError
from kinodyn.learn.checkpoints import load_checkpoint
from kinodyn.pipeline.artifacts import read_json, read_npz


class Payload:
    """Unpickling this object would create the file ``flag``."""

    def __init__(self, flag: Path) -> None:
        self.flag = flag

    def __reduce__(self):
        return (Path.touch, (self.flag,))


def payload_bytes(flag: Path) -> bytes:
    return pickle.dumps(Payload(flag))


def test_payload_is_live(tmp_path):
    """The control: unpickling the payload does create the flag (so the tests below mean it)."""
    flag = tmp_path / "flag"
    pickle.loads(payload_bytes(flag))  # noqa: S301 - the deliberate control
    assert flag.exists()


def test_scaler_file_with_a_pickle_payload_is_refused(tmp_path):
    flag = tmp_path / "flag"
    scalers = tmp_path / "scalers.json"
    scalers.write_bytes(payload_bytes(flag))
    with pytest.raises(ArtifactError, match="scalers.json: not a JSON file"):
        read_json(scalers)
    assert not flag.exists()


def test_npz_with_a_pickled_object_array_is_refused(tmp_path):
    flag = tmp_path / "flag"
    images = tmp_path / "random.npz"
    np.savez(images, train_images=np.array([Payload(flag)], dtype=object))
    with pytest.raises(ArtifactError, match="random.npz: not a plain-array npz file"):
        read_npz(images)
    assert not flag.exists()


def test_checkpoint_that_is_a_torch_save_zip_with_a_payload_is_refused(tmp_path):
    flag = tmp_path / "flag"
    checkpoint = tmp_path / "c1-s0.safetensors"
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:  # the layout torch.save writes
        archive.writestr("archive/data.pkl", payload_bytes(flag))
    checkpoint.write_bytes(buffer.getvalue())
    with pytest.raises(ValueError, match="not a safetensors file"):
        load_checkpoint(checkpoint)
    assert not flag.exists()


def test_no_pickle_in_the_project_code():
    root = Path(__file__).resolve().parents[1]
    for source in [*root.glob("src/**/*.py"), *root.glob("stages/*.py")]:
        text = source.read_text()
        assert "import pickle" not in text and "allow_pickle=True" not in text, source
        assert "torch.load(" not in text or "weights_only=True" in text, source
