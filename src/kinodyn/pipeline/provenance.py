"""Where a result came from: code, data, params, packages, seeds and device.

:func:`stable_provenance` holds only content facts (hashes from ``dvc.lock``, params, package
versions), so a rerun of the same inputs writes the same bytes; :func:`run_provenance` adds
the git revision and dirty flag of the working tree that produced the result.
"""

from __future__ import annotations

import hashlib
import json
import platform
import subprocess
from pathlib import Path
from typing import Any

import yaml

from kinodyn.numerics.record import installed_versions, numerics_record
from kinodyn.pipeline.digests import file_md5, tree_digests

PACKAGES: tuple[str, ...] = ("kinodyn", "torch", "numpy", "pandas", "pyarrow", "matplotlib",
                             "scikit-learn", "captum", "hydra-core", "omegaconf", "dvc")


def package_versions() -> dict[str, str]:
    """``{package: version}`` of :data:`PACKAGES` (``not installed`` for a missing one)."""
    return installed_versions(PACKAGES)


def params_digest(params: dict[str, Any]) -> str:
    """SHA-256 of the params that produce results: every section but ``diff`` (it only sets the
    CI tolerance) and ``overrides`` (how the composition was asked for, not what it is)."""
    relevant = {key: value for key, value in params.items() if key not in ("diff", "overrides")}
    return hashlib.sha256(json.dumps(relevant, sort_keys=True).encode()).hexdigest()


def lock_hashes(lock_path: Path, stages: list[str] | None = None) -> dict[str, dict[str, str]]:
    """``{stage: {path: md5}}`` of the deps and outs that ``dvc.lock`` records."""
    if not lock_path.is_file():
        return {}
    lock = yaml.safe_load(lock_path.read_text()) or {}
    hashes: dict[str, dict[str, str]] = {}
    for stage, entry in (lock.get("stages") or {}).items():
        if stages is not None and stage not in stages:
            continue
        files = {}
        for kind in ("deps", "outs"):
            for item in entry.get(kind, []) or []:
                files[f"{kind}:{item['path']}"] = str(item.get("md5", ""))
        hashes[stage] = dict(sorted(files.items()))
    return hashes


def stable_provenance(params: dict[str, Any], lock_path: Path, device: str,
                      stages: list[str] | None = None) -> dict[str, Any]:
    """Content-addressed provenance: equal inputs give equal bytes."""
    return {
        "params_sha256": params_digest(params),
        "overrides": params.get("overrides"),
        "seeds": params.get("train", {}).get("seeds"),
        "device": device,
        "packages": package_versions(),
        "python": platform.python_version(),
        "inputs": lock_hashes(lock_path, stages),
    }


def git_state(root: Path) -> dict[str, Any]:
    """Revision of HEAD and whether tracked files other than the pipeline's own results
    (``dvc.lock``, ``params.yaml``, ``reports/``) differ from it (None outside git)."""
    def git(*args: str) -> str | None:
        result = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True)
        return result.stdout.strip() if result.returncode == 0 else None

    revision = git("rev-parse", "HEAD")
    status = git("status", "--porcelain", "--untracked-files=no", "--", ".",
                 ":(exclude)dvc.lock", ":(exclude)params.yaml", ":(exclude)reports")
    return {"revision": revision, "dirty": None if status is None else bool(status)}


def lock_entries(lock_path: Path, stages: list[str] | None = None) -> dict[str, Any]:
    """The ``dvc.lock`` entries (cmd, deps, params, outs) of ``stages`` (all when None)."""
    if not lock_path.is_file():
        return {}
    recorded = (yaml.safe_load(lock_path.read_text()) or {}).get("stages") or {}
    return {name: entry for name, entry in recorded.items() if stages is None or name in stages}


def tree_md5s(path: Path) -> dict[str, str]:
    """:func:`tree_digests` by MD5, as DVC and the record's ``raw_files`` have them."""
    return tree_digests(path, file_md5)


def raw_inputs(params: dict[str, Any]) -> list[str]:
    """The dataset's raw inputs, as ``dvc.yaml`` names them: its raw folder and descriptions."""
    dataset = params["dataset"]
    return [str(dataset["raw_dir"]), str(dataset["descriptions"])]


def run_provenance(params: dict[str, Any], lock_path: Path, device: str, root: Path,
                   stages: list[str] | None = None,
                   params_path: Path = Path("params.yaml")) -> dict[str, Any]:
    """Everything needed to recreate the run: the stable facts, the git state, the composed
    params (``params_yaml``: the text of ``params_path``, whose key order decides the order of
    models in the report) and their overrides, the upstream stages' ``dvc.lock`` entries, the
    MD5 of every raw input file (``kinodyn.audit`` checks and rebuilds from these) and the
    numerics this machine computes with (:func:`kinodyn.numerics.record.numerics_record`: the
    audit and CI compare a rebuild byte for byte only when they match)."""
    precisions = [model["precision"] for model in (params.get("models") or {}).values()]
    return {**stable_provenance(params, lock_path, device, stages), "git": git_state(root),
            "params_yaml": params_path.read_text(encoding="utf-8"),
            "lock": lock_entries(lock_path, stages),
            "raw_files": {name: tree_md5s(root / name) for name in raw_inputs(params)},
            "numerics": numerics_record(precisions)}


def compact_provenance(full: dict[str, Any]) -> dict[str, Any]:
    """The few provenance facts that belong in a metrics file (``dvc exp show`` stays
    readable): params hash, seeds, device, kinodyn and torch versions, and the hashes of the
    raw data and of the trained models."""
    inputs = full.get("inputs", {})
    raw = {path: md5 for stage in ("simulate", "ingest") for path, md5 in
           inputs.get(stage, {}).items() if path.startswith("deps:data/")}
    models = inputs.get("train", {}).get("outs:models")
    overrides = full.get("overrides")
    return {"params_sha256": full["params_sha256"],
            "overrides": "not recorded" if overrides is None else " ".join(overrides),
            "seeds": ",".join(map(str, full.get("seeds") or [])), "device": full["device"],
            "kinodyn": full["packages"].get("kinodyn"), "torch": full["packages"].get("torch"),
            "raw_data_md5": ";".join(f"{p[5:]}={m}" for p, m in sorted(raw.items())),
            "models_md5": models}
