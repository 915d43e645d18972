"""CI's report comparison: versions masked, everything else byte for byte."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import git

from kinodyn.tools.compare_reports import (
    compare_folder,
    differing_files,
    main,
    mask_metrics,
    mask_report,
    numerics_changes,
)

LINE = ("Params SHA-256 `e23584f060fce6ec…` (of the composed params), seeds [0, 1, 2], device "
        "`cpu`, Python 3.11.7; packages: kinodyn 0.1.0, torch 2.13.0+cpu, captum not installed, "
        "dvc 3.67.1.")
MASKED = ("Params SHA-256 `e23584f060fce6ec…` (of the composed params), seeds [0, 1, 2], device "
          "`cpu`, Python <version>; packages: kinodyn <version>, torch <version>, "
          "captum <version>, dvc <version>.")
REPORT = f"# Report\n\n## Provenance\n\n{LINE}\n\nThe table: torch 2.13.0 is text.\n"
METRICS = """{
  "provenance": {
    "device": "cpu",
    "kinodyn": "0.1.0",
    "seeds": "0,1,2",
    "torch": "2.13.0+cpu"
  },
  "scores": {
    "torch": "2.13.0+cpu"
  }
}
"""


def test_report_masks_only_the_versions_of_the_provenance_line():
    assert mask_report(REPORT) == REPORT.replace(LINE, MASKED)
    assert mask_report("Python 3.11.7; packages: torch 2.0.\n") == (
        "Python 3.11.7; packages: torch 2.0.\n")  # not the provenance sentence: kept


def test_metrics_masks_the_provenance_versions_only():
    masked = mask_metrics(METRICS)
    assert masked == METRICS.replace('"kinodyn": "0.1.0"', '"kinodyn": "<version>"').replace(
        '    "torch": "2.13.0+cpu"\n  },\n  "scores"',
        '    "torch": "<version>"\n  },\n  "scores"')
    assert '"torch": "2.13.0+cpu"\n  }\n}' in masked  # the one outside provenance is kept


@pytest.fixture
def repo(tmp_path: Path) -> Path:
    git(tmp_path, "init", "-q")
    folder = tmp_path / "reports" / "toy"
    (folder / "figures").mkdir(parents=True)
    (folder / "report.md").write_text(REPORT)
    (folder / "metrics.json").write_text(METRICS)
    (folder / "provenance.json").write_text('{"git": "abc"}\n')
    (folder / "figures" / "a.png").write_bytes(b"\x89PNG one")
    git(tmp_path, "add", ".")
    git(tmp_path, "commit", "-q", "-m", "report")
    return tmp_path


def test_a_new_patch_release_is_no_difference(repo: Path):
    folder = repo / "reports" / "toy"
    (folder / "report.md").write_text(REPORT.replace("torch 2.13.0+cpu", "torch 2.13.1+cpu")
                                      .replace("Python 3.11.7", "Python 3.11.8"))
    (folder / "metrics.json").write_text(METRICS.replace('"torch": "2.13.0+cpu"\n  },',
                                                         '"torch": "2.13.1+cpu"\n  },'))
    (folder / "provenance.json").write_text('{"git": "def"}\n')
    assert differing_files("reports/toy", repo) == []


@pytest.mark.parametrize(("name", "change"), [
    ("report.md", lambda t: t.replace("seeds [0, 1, 2]", "seeds [0, 1]")),
    ("report.md", lambda t: t.replace("device `cpu`", "device `cuda`")),
    ("report.md", lambda t: t.replace("captum not installed, ", "")),  # a package dropped
    ("report.md", lambda t: t.replace("torch 2.13.0 is text", "torch 2.13.1 is text")),
    ("metrics.json", lambda t: t.replace('"seeds": "0,1,2"', '"seeds": "0,1"')),
    ("metrics.json", lambda t: t.replace('"2.13.0+cpu"\n  }\n}', '"2.13.1+cpu"\n  }\n}')),
    ("figures/a.png", None),
])
def test_any_other_change_is_a_difference(repo: Path, name, change,
                                          monkeypatch: pytest.MonkeyPatch):
    path = repo / "reports" / "toy" / name
    if change is None:
        path.write_bytes(b"\x89PNG two")
    else:
        path.write_text(change(path.read_text()))
    assert differing_files("reports/toy", repo) == [f"reports/toy/{name}"]
    monkeypatch.chdir(repo)
    assert main(["reports/toy", "--numerics-tolerance", "0.05"]) == 1


def test_a_deleted_file_is_a_difference_and_a_match_exits_0(repo: Path,
                                                           monkeypatch: pytest.MonkeyPatch):
    monkeypatch.chdir(repo)
    assert main(["reports/toy", "--numerics-tolerance", "0.05"]) == 0
    (repo / "reports" / "toy" / "figures" / "a.png").unlink()
    assert differing_files("reports/toy", repo) == ["reports/toy/figures/a.png"]


def numerics(cnn: str, cpu: str = "AMD EPYC", precisions: tuple[str, ...] = ("float32",)) -> dict:
    """A provenance ``numerics`` record with one fingerprint row."""
    return {"cpu": {"model": cpu}, "capability": "AVX2", "packages": {"torch": "2.13.0+cpu"},
            "precisions": list(precisions), "fingerprint": {"cnn float32, 20 Adam steps": cnn}}


def regenerate(repo: Path, cnn: str, f1: float) -> None:
    """The toy report as a rebuild on a machine of fingerprint ``cnn`` leaves it: another
    figure, another report text, test F1 C=1 ``f1``, and its numerics recorded."""
    folder = repo / "reports" / "toy"
    (folder / "figures" / "a.png").write_bytes(b"\x89PNG other bits")
    (folder / "report.md").write_text(REPORT + "F1 0.61\n")
    (folder / "metrics.json").write_text(json.dumps({"scores": {"p": {"test_f1_1": {"mean": f1}}}}))
    (folder / "provenance.json").write_text(json.dumps({"numerics": numerics(cnn)}))


@pytest.fixture
def recorded_repo(repo: Path) -> Path:
    """The toy report committed with its numerics and a test F1 C=1 of 0.58."""
    folder = repo / "reports" / "toy"
    scores = {"scores": {"p": {"test_f1_1": {"mean": 0.58}}}}
    (folder / "metrics.json").write_text(json.dumps(scores))
    (folder / "provenance.json").write_text(json.dumps({"numerics": numerics("389a")}))
    git(repo, "commit", "-q", "-am", "numerics")
    return repo


def test_other_numerics_compare_the_metrics_within_the_tolerance(
        recorded_repo: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture):
    monkeypatch.chdir(recorded_repo)
    regenerate(recorded_repo, "ffff", 0.61)  # another CPU kind: F1 moved 0.03
    assert numerics_changes("reports/toy", recorded_repo) == [
        "fingerprint 'cnn float32, 20 Adam steps' 389a -> ffff"]
    assert main(["reports/toy", "--numerics-tolerance", "0.05"]) == 0
    assert "numerics differ from the committed run's (fingerprint 'cnn float32, 20 Adam " \
           "steps' 389a -> ffff): seed-mean F1 compared within 0.05" in caplog.text
    assert compare_folder("reports/toy", recorded_repo, 0.02) == [
        "reports/toy/metrics.json: scores.p.test_f1_1.mean 0.58 -> 0.61 (beyond 0.02)"]


def test_the_same_numerics_compare_byte_for_byte(recorded_repo: Path):
    regenerate(recorded_repo, "389a", 0.58)  # same fingerprint, same F1, other figure bytes
    assert compare_folder("reports/toy", recorded_repo, 0.05) == [
        f"reports/toy/{name} differs from the committed report after dvc repro"
        for name in ("figures/a.png", "report.md")]
