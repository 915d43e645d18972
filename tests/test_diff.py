"""kinodyn.diff on canned ``dvc --json`` output in a throwaway git repository."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
import yaml
from conftest import PROJECT_ROOT, git

from kinodyn.tools import diff
from kinodyn.tools.diff import beyond_tolerance, metric_rows, metrics_targets


def write(root: Path, path: str, text: str = "{}\n") -> None:
    (root / path).parent.mkdir(parents=True, exist_ok=True)
    (root / path).write_text(text)


@pytest.fixture
def repo(tmp_path: Path) -> Path:
    """Commit 1: reports/kept and reports/gone; commit 2 (HEAD): kept and added; the
    workspace: kept and fresh (untracked), gone and added deleted."""
    git(tmp_path, "init", "-q")
    params = yaml.safe_load((PROJECT_ROOT / "params.yaml").read_text())
    params["diff"]["tolerance"] = 0.01
    write(tmp_path, "params.yaml", yaml.safe_dump(params, sort_keys=False))
    write(tmp_path, "reports/kept/metrics.json")
    write(tmp_path, "reports/gone/metrics.json")
    write(tmp_path, "reports/kept/figures/metrics.json")  # not a report's metrics file
    git(tmp_path, "add", ".")
    git(tmp_path, "commit", "-q", "-m", "one")
    git(tmp_path, "rm", "-q", "reports/gone/metrics.json")
    write(tmp_path, "reports/added/metrics.json")
    git(tmp_path, "add", ".")
    git(tmp_path, "commit", "-q", "-m", "two")
    git(tmp_path, "rm", "-q", "reports/added/metrics.json")
    write(tmp_path, "reports/fresh/metrics.json")
    return tmp_path


def test_targets_come_from_both_revisions(repo: Path):
    assert metrics_targets("HEAD~1", "HEAD", repo) == [
        "reports/added/metrics.json", "reports/gone/metrics.json", "reports/kept/metrics.json"]
    # the workspace: what is on disk, against HEAD's files
    assert metrics_targets("HEAD", None, repo) == [
        "reports/added/metrics.json", "reports/fresh/metrics.json", "reports/kept/metrics.json"]
    with pytest.raises(RuntimeError, match="git ls-tree nope failed"):
        metrics_targets("nope", None, repo)


#: ``dvc metrics diff --json``: exactly at, just past and within the tolerance 0.01; a
#: metric that appears, one that vanishes, text that changes, appears and vanishes.
METRICS = {"reports/kept/metrics.json": {
    "at": {"old": 0.5, "new": 0.51, "diff": 0.01},
    "past": {"old": 0.5, "new": 0.49, "diff": -0.010001},
    "within": {"old": 0.5, "new": 0.505, "diff": 0.005},
    "appears": {"old": None, "new": 3},
    "vanishes": {"old": 0.25, "new": None},
    "text": {"old": "2.13.0", "new": "2.13.1"},
    "text_appears": {"old": None, "new": "abc"},
    "text_vanishes": {"old": "abc", "new": None},
}, "reports/added/metrics.json": {"n": {"old": None, "new": 1.5}}}


def test_rows_and_tolerance_edge():
    rows = metric_rows(METRICS)
    assert [(r["path"], r["metric"]) for r in rows][:2] == [
        ("reports/added/metrics.json", "n"), ("reports/kept/metrics.json", "appears")]
    assert rows[0] == {"path": "reports/added/metrics.json", "metric": "n", "old": None,
                       "new": 1.5, "delta": None}
    moved = [(r["path"].split("/")[1], r["metric"]) for r in beyond_tolerance(rows, 0.01)]
    # exactly at the tolerance is not beyond it; text never fails
    assert moved == [("added", "n"), ("kept", "appears"), ("kept", "past"),
                     ("kept", "vanishes")]
    assert beyond_tolerance(metric_rows({"m.json": {"x": {"old": 1, "new": 1, "diff": 0}}}),
                            0.0) == []


def canned(calls: list[tuple[str, ...]], metrics: dict[str, Any]):
    def dvc_json(*args: str, cwd: Path) -> dict[str, Any]:
        calls.append(args)
        if args[:2] == ("params", "diff"):
            return {"params.yaml": {"train.seeds": {"old": [0], "new": [0, 1]}}}
        return metrics
    return dvc_json


def test_main_exits_1_past_tolerance_and_lists_both_sides(repo, monkeypatch, capsys):
    calls: list[tuple[str, ...]] = []
    monkeypatch.setattr(diff, "dvc_json", canned(calls, METRICS))
    monkeypatch.setattr(diff, "plots_diff", lambda revs, out, cwd: False)
    monkeypatch.chdir(repo)
    assert diff.main(["HEAD~1", "HEAD", "--out", "out/diff.md"]) == 1
    assert calls == [("params", "diff", "HEAD~1", "HEAD"),
                     ("metrics", "diff", "HEAD~1", "HEAD", "--targets",
                      "reports/added/metrics.json", "reports/gone/metrics.json",
                      "reports/kept/metrics.json")]
    report = (repo / "out" / "diff.md").read_text()
    assert report == capsys.readouterr().out
    assert "| params.yaml | `train.seeds` | [0] | [0, 1] |" in report
    assert "| reports/kept/metrics.json | `at` | 0.5 | 0.51 | 0.01 |  |" in report
    assert "| reports/kept/metrics.json | `past` | 0.5 | 0.49 | -0.01 | **yes** |" in report
    assert "| reports/kept/metrics.json | `vanishes` | 0.25 | — | — | **yes** |" in report
    assert "| reports/kept/metrics.json | `text` | 2.13.0 | 2.13.1 | — |  |" in report


def test_main_exits_0_within_tolerance(repo, monkeypatch):
    calls: list[tuple[str, ...]] = []
    within = {"reports/kept/metrics.json": {k: METRICS["reports/kept/metrics.json"][k]
                                            for k in ("at", "within", "text", "text_vanishes")}}
    monkeypatch.setattr(diff, "dvc_json", canned(calls, within))
    monkeypatch.setattr(diff, "plots_diff", lambda revs, out, cwd: False)
    monkeypatch.chdir(repo)
    diff.main(["--out", "out/diff.md"])  # HEAD against the workspace: returns, exit 0
    assert calls[1] == ("metrics", "diff", "HEAD", "--targets", "reports/added/metrics.json",
                        "reports/fresh/metrics.json", "reports/kept/metrics.json")
    assert "No figure changed." in (repo / "out" / "diff.md").read_text()


def test_numerics_changes_name_what_differs_between_a_revision_and_the_workspace(tmp_path):
    """A report whose committed run and rebuilt run recorded other fingerprints gets the
    looser tolerance; equal records, or a report absent on one side, get none."""
    git(tmp_path, "init", "-q")

    def provenance(cnn: str) -> str:
        return json.dumps({"numerics": {"cpu": {"model": "AMD EPYC"}, "capability": "AVX2",
                                        "packages": {}, "precisions": ["float32"],
                                        "fingerprint": {"cnn": cnn}}})

    write(tmp_path, "reports/a/provenance.json", provenance("389a"))
    write(tmp_path, "reports/b/provenance.json", provenance("389a"))
    git(tmp_path, "add", ".")
    git(tmp_path, "commit", "-q", "-m", "runs")
    write(tmp_path, "reports/a/provenance.json", provenance("ffff"))
    assert diff.numerics_changes("reports/a/metrics.json", "HEAD", None, tmp_path) == [
        "fingerprint 'cnn' 389a -> ffff"]
    assert diff.numerics_changes("reports/b/metrics.json", "HEAD", None, tmp_path) == []
    assert diff.numerics_changes("reports/c/metrics.json", "HEAD", None, tmp_path) == []
