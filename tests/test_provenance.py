"""kinodyn.pipeline.provenance: params digest, lock hashes, git state, the compact form."""

from __future__ import annotations

import hashlib
import platform
from pathlib import Path

import pytest
from conftest import git

from kinodyn.pipeline.provenance import (
    PACKAGES,
    compact_provenance,
    git_state,
    lock_entries,
    lock_hashes,
    params_digest,
    stable_provenance,
    tree_md5s,
)

LOCK = """schema: '2.0'
stages:
  ingest:
    cmd: python -m stages.ingest
    deps:
    - path: data/raw/cutting_datasets
      md5: 508f62f01e2dea35d1932b18d82ab6a9.dir
      size: 10
    - path: src/kinodyn/data/ingest.py
      md5: aaaa
    outs:
    - path: data/processed/rows.parquet
      md5: bbbb
  train:
    cmd: python -m stages.train
    deps:
    - path: data/processed/rows.parquet
      md5: bbbb
    outs:
    - path: models
      md5: fb4c.dir
  aggregate:
    cmd: python -m stages.aggregate
    outs:
    - path: reports/x/metrics.json
"""


def test_params_digest_is_the_sha256_of_the_sorted_json_without_diff_and_overrides():
    params = {"b": [2, 3], "a": 1, "diff": {"tolerance": 0.1}, "overrides": ["dataset=x"]}
    # json.dumps({"a": 1, "b": [2, 3]}, sort_keys=True) == '{"a": 1, "b": [2, 3]}'
    expected = "fd28b17488e0d3ec39d085da9a7acf40e0a6e4f3bbc310f112a1e4c5490394fc"
    assert hashlib.sha256(b'{"a": 1, "b": [2, 3]}').hexdigest() == expected
    assert params_digest(params) == expected
    assert params_digest({"a": 1, "b": [2, 3]}) == expected
    assert params_digest({"a": 2, "b": [2, 3]}) != expected


def test_lock_hashes_of_a_written_dvc_lock(tmp_path: Path):
    lock = tmp_path / "dvc.lock"
    lock.write_text(LOCK)
    assert lock_hashes(lock, ["ingest", "train"]) == {
        "ingest": {"deps:data/raw/cutting_datasets": "508f62f01e2dea35d1932b18d82ab6a9.dir",
                   "deps:src/kinodyn/data/ingest.py": "aaaa",
                   "outs:data/processed/rows.parquet": "bbbb"},
        "train": {"deps:data/processed/rows.parquet": "bbbb", "outs:models": "fb4c.dir"}}
    # an entry without md5 is recorded as ""; no lock file, no hashes
    assert lock_hashes(lock)["aggregate"] == {"outs:reports/x/metrics.json": ""}
    assert lock_hashes(tmp_path / "absent.lock") == {}
    assert list(lock_entries(lock, ["train"])) == ["train"]
    assert lock_entries(lock, ["train"])["train"]["cmd"] == "python -m stages.train"


def test_stable_and_compact_provenance(tmp_path: Path):
    lock = tmp_path / "dvc.lock"
    lock.write_text(LOCK)
    params = {"a": 1, "train": {"seeds": [0, 2]}, "overrides": ["dataset=cutting", "x=1"]}
    full = stable_provenance(params, lock, "cpu", ["ingest", "train"])
    assert set(full) == {"params_sha256", "overrides", "seeds", "device", "packages", "python",
                         "inputs"}
    assert full["python"] == platform.python_version()
    assert list(full["packages"]) == list(PACKAGES)
    assert compact_provenance(full) == {
        "params_sha256": params_digest(params), "overrides": "dataset=cutting x=1",
        "seeds": "0,2", "device": "cpu", "kinodyn": full["packages"]["kinodyn"],
        "torch": full["packages"]["torch"],
        # the raw data's hashes only (deps under data/ of simulate or ingest), not the code's
        "raw_data_md5": "data/raw/cutting_datasets=508f62f01e2dea35d1932b18d82ab6a9.dir",
        "models_md5": "fb4c.dir"}
    unrecorded = compact_provenance({**full, "overrides": None, "seeds": None, "inputs": {}})
    assert (unrecorded["overrides"], unrecorded["seeds"], unrecorded["raw_data_md5"],
            unrecorded["models_md5"]) == ("not recorded", "", "", None)


@pytest.fixture
def repo(tmp_path: Path) -> Path:
    git(tmp_path, "init", "-q")
    for name in ("code.py", "dvc.lock", "params.yaml", "reports/x/report.md"):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("one\n")
    git(tmp_path, "add", ".")
    git(tmp_path, "commit", "-q", "-m", "one")
    return tmp_path


def test_git_state_clean_then_dirty(repo: Path):
    head = git(repo, "rev-parse", "HEAD")
    assert git_state(repo) == {"revision": head, "dirty": False}
    # the pipeline's own results and untracked files do not make the tree dirty
    for name in ("dvc.lock", "params.yaml", "reports/x/report.md"):
        (repo / name).write_text("two\n")
    (repo / "untracked.py").write_text("new\n")
    assert git_state(repo) == {"revision": head, "dirty": False}
    (repo / "code.py").write_text("two\n")
    assert git_state(repo) == {"revision": head, "dirty": True}


def test_git_state_outside_git(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("GIT_CEILING_DIRECTORIES", str(tmp_path))
    assert git_state(tmp_path) == {"revision": None, "dirty": None}


def test_tree_md5s(tmp_path: Path):
    (tmp_path / "d" / "e").mkdir(parents=True)
    (tmp_path / "d" / "e" / "b.txt").write_bytes(b"abc")
    (tmp_path / "d" / "a.txt").write_bytes(b"")
    assert tree_md5s(tmp_path / "d") == {"a.txt": "d41d8cd98f00b204e9800998ecf8427e",
                                         "e/b.txt": "900150983cd24fb0d6963f7d28e17f72"}
    assert tree_md5s(tmp_path / "d" / "e" / "b.txt") == {"": "900150983cd24fb0d6963f7d28e17f72"}
    assert tree_md5s(tmp_path / "absent") == {}
