"""`kinodyn.audit`: a report's record is checked against git, conf/ and the data on disk."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import pytest
import yaml
from conftest import PROJECT_ROOT, commit, git

from kinodyn.config import write_params
from kinodyn.pipeline.provenance import run_provenance
from kinodyn.pipeline.staging import folder_sha256s
from kinodyn.tools.audit import AuditError, audit, compare_folders, main

OVERRIDES = ["dataset=smoke", "dataset.raw_dir=data/raw/mine",
             "dataset.descriptions=data/raw/mine.csv"]
STAGE_CODE = b"print('ingest')\n"


@pytest.fixture()
def repo(tmp_path: Path) -> Path:
    """A committed project of conf/, one stage module and a lock; a report recorded from it."""
    root = tmp_path / "repo"
    shutil.copytree(PROJECT_ROOT / "conf", root / "conf")
    (root / "stages").mkdir()
    (root / "stages" / "ingest.py").write_bytes(STAGE_CODE)
    write_params(root / "params.yaml", root / "conf", OVERRIDES)
    (root / "dvc.lock").write_text(yaml.safe_dump({"schema": "2.0", "stages": {"ingest": {
        "cmd": "python -m stages.ingest",
        "deps": [{"path": "stages/ingest.py", "md5": hashlib.md5(STAGE_CODE).hexdigest()},
                 {"path": "data/raw/mine", "md5": "0" * 32 + ".dir"}],
        "outs": [{"path": "data/interim/rows.parquet", "md5": "1" * 32}]}}}))
    (root / ".gitignore").write_text("/data/\n")
    raw = root / "data" / "raw"
    (raw / "mine" / "train").mkdir(parents=True)
    (raw / "mine" / "train" / "a.txt").write_text("1,2\n")
    (raw / "mine" / "b.txt").write_text("3,4\n")
    (raw / "mine.csv").write_text("Folder name;Object\n")
    git(root, "init", "-q")
    commit(root, "code")
    params = yaml.safe_load((root / "params.yaml").read_text())
    record = run_provenance(params, root / "dvc.lock", "cpu", root, ["ingest"],
                            params_path=root / "params.yaml")
    folder = root / "reports" / "mine"
    (folder / "figures").mkdir(parents=True)
    (folder / "report.md").write_text("| F1 |\n| 0.83 |\n")
    (folder / "metrics.json").write_text('{"f1": 0.83}\n')
    (folder / "figures" / "a.png").write_bytes(b"\x89PNG")
    record["files"] = folder_sha256s(folder, "provenance.json")
    (folder / "provenance.json").write_text(json.dumps(record))
    commit(root, "report")
    return root


def edit_record(root: Path, change) -> None:
    path = root / "reports" / "mine" / "provenance.json"
    record = json.loads(path.read_text())
    change(record)
    path.write_text(json.dumps(record))


def test_a_faithful_record_passes_and_says_what_it_checked(repo):
    revision = git(repo, "rev-parse", "HEAD~1")[:12]
    notes = audit(repo / "reports" / "mine")
    assert notes[0] == f"{repo / 'reports' / 'mine'}: made at {revision}"
    assert notes[1] == "3 files as the run wrote them"
    assert notes[2].startswith(f"overrides [{' '.join(OVERRIDES)}] compose at {revision} to "
                               "the recorded params ")
    assert notes[3:] == [f"1 code and config dependencies match {revision}",
                         "data/raw/mine: 2 files as the run read them",
                         "data/raw/mine.csv: 1 file as the run read it"]


def test_later_commits_of_conf_and_code_do_not_break_the_record(repo):
    (repo / "conf" / "encode" / "seismic.yaml").write_text("colormap: viridis\nblock_size: 10\n")
    (repo / "stages" / "ingest.py").write_text("print('changed')\n")
    commit(repo, "later work")
    assert len(audit(repo / "reports" / "mine")) == 6


@pytest.mark.parametrize(("change", "message"), [
    (lambda r: r.update(params_yaml=r["params_yaml"].replace("block_size: 10", "block_size: 9")),
     "the recorded params hash to "),
    (lambda r: r.update(overrides=["dataset=smoke"]),
     "overrides [dataset=smoke] compose, with conf/ at "),
    (lambda r: r["git"].update(revision="f" * 40),
     f"revision {'f' * 12} is not a commit of "),
    (lambda r: r["inputs"]["ingest"].update({"deps:stages/ingest.py": "2" * 32}),
     f"stages/ingest.py (stage ingest): md5 {hashlib.md5(STAGE_CODE).hexdigest()} at "),
    (lambda r: r.pop("raw_files"), "the record has no raw_files (made before reports "),
    (lambda r: r["git"].update(revision=None),
     "git is not an object with a revision (a run made outside git has none)"),
    (lambda r: r["git"].update(revision=""),
     "git is not an object with a revision (a run made outside git has none)"),
])
def test_a_record_that_does_not_lead_back_is_refused(repo, change, message):
    edit_record(repo, change)
    with pytest.raises(AuditError) as caught:
        audit(repo / "reports" / "mine")
    assert message in str(caught.value)
    assert "\n" not in str(caught.value)


def test_every_file_of_the_folder_must_be_the_one_the_run_wrote(repo, caplog):
    folder = repo / "reports" / "mine"
    (folder / "metrics.json").write_text('{"f1": 0.84}\n')  # one digit of an F1
    (folder / "report.md").write_text("| F1 |\n| 0.84 |\n")
    (folder / "figures" / "a.png").unlink()
    (folder / ".provenance.json.x1.tmp").write_text("{")  # a killed run's temporary file
    with pytest.raises(AuditError) as caught:
        audit(folder)
    assert [line.split(": ", 1)[1].split(" (")[0] for line in caught.value.differences] == [
        "not written by the run", "missing", "changed since the run wrote it",
        "changed since the run wrote it"]
    assert [line.split(": ", 1)[0] for line in caught.value.differences] == [
        str(folder / name) for name in (".provenance.json.x1.tmp", "figures/a.png",
                                        "metrics.json", "report.md")]
    caplog.clear()
    assert main([str(folder)]) == 1
    errors = [r.getMessage() for r in caplog.records if r.levelname == "ERROR"]
    assert len(errors) == 4 and all("\n" not in line for line in errors)


@pytest.mark.parametrize(("content", "message"), [
    (b'{"git": "\xff"}', r"provenance.json: not UTF-8 \(byte 9\)$"),
    (b"[1, 2]", r"provenance.json: the record is not a JSON object$"),
])
def test_a_record_that_is_not_a_json_object_is_one_line(repo, content, message):
    (repo / "reports" / "mine" / "provenance.json").write_bytes(content)
    with pytest.raises(AuditError, match=message):
        audit(repo / "reports" / "mine")


def test_each_entry_of_the_wrong_type_is_one_line(repo):
    edit_record(repo, lambda r: r.update(inputs="ingest", params_sha256=12, files={"a": 1}))
    with pytest.raises(AuditError) as caught:
        audit(repo / "reports" / "mine")
    assert [line.split("provenance.json: ")[1] for line in caught.value.differences] == [
        "params_sha256 is not a SHA-256 in hex", "inputs is not {stage: {path: md5}}",
        "files is not {file: sha256}"]


def test_data_on_disk_must_be_what_the_run_read(repo, capsys):
    raw = repo / "data" / "raw" / "mine"
    (raw / "train" / "a.txt").write_text("1,2 \n")
    with pytest.raises(AuditError, match=r"^data/raw/mine/train/a.txt: md5 [0-9a-f]{32} on disk, "
                                         r"the run read [0-9a-f]{32}$"):
        audit(repo / "reports" / "mine")
    (raw / "train" / "a.txt").write_text("1,2\n")
    (raw / "c.txt").write_text("")
    with pytest.raises(AuditError, match="^data/raw/mine/c.txt: on disk but not read by the run$"):
        audit(repo / "reports" / "mine")
    (raw / "c.txt").unlink()
    (raw / "b.txt").unlink()
    with pytest.raises(AuditError, match="^data/raw/mine/b.txt: missing on disk"):
        audit(repo / "reports" / "mine")
    assert main([str(repo / "reports" / "mine")]) == 1
    shutil.rmtree(raw)  # not on disk at all: said, not checked
    assert audit(repo / "reports" / "mine")[4] == "data/raw/mine: not on disk, not checked"
    assert main([str(repo / "reports" / "mine")]) == 0


@pytest.mark.parametrize("dataset", ["pushing", "cutting", "pushing_joints",
                                     "cutting_authors_protocol"])
def test_every_committed_report_leads_back_to_its_run(dataset):
    notes = audit(PROJECT_ROOT / "reports" / dataset)
    assert any(note.startswith("overrides [") for note in notes)


def test_the_guide_quotes_what_the_audit_of_the_cutting_report_prints():
    """docs/auditing.md "Auditing a past run" quotes the audit of reports/cutting line for line
    (the data lines need the real data linked into data/raw, as CI does)."""
    guide = (PROJECT_ROOT / "docs" / "auditing.md").read_text()
    section = guide[guide.index("## Auditing a past run\n"):]
    quoted = section[section.index("```\n") + 4:section.index("```", section.index("```\n") + 4)]
    notes = audit(PROJECT_ROOT / "reports" / "cutting")
    notes[0] = notes[0].replace(str(PROJECT_ROOT) + "/", "")
    if not (PROJECT_ROOT / "data" / "raw" / "cutting_datasets").exists():
        notes, quoted_lines = notes[:3], quoted.splitlines()[:3]
    else:
        quoted_lines = quoted.splitlines()
    assert notes == quoted_lines


def report_folder(root: Path, cnn: str, f1: float) -> Path:
    """A report folder whose run computed with fingerprint ``cnn`` and scored ``f1``."""
    root.mkdir(parents=True)
    numerics = {"cpu": {"model": "AMD EPYC"}, "capability": "AVX2",
                "packages": {"torch": "2.13.0+cpu"}, "precisions": ["float32"],
                "fingerprint": {"cnn": cnn}}
    (root / "provenance.json").write_text(json.dumps({"git": str(root), "numerics": numerics}))
    (root / "metrics.json").write_text(json.dumps({"scores": {"p": {"test_f1_1": {"mean": f1}},
                                                              "counts": {"TP": 100 * f1}}}))
    (root / "report.md").write_text(f"F1 {f1} on {cnn}\n")
    return root


def test_a_rebuild_with_the_same_numerics_must_be_byte_identical(tmp_path: Path):
    audited = report_folder(tmp_path / "a", "389a", 0.58)
    assert compare_folders(audited, report_folder(tmp_path / "b", "389a", 0.58), 0.05) == (
        "3 files byte-identical")
    with pytest.raises(AuditError, match="metrics.json: the rebuilt file differs"):
        compare_folders(audited, report_folder(tmp_path / "c", "389a", 0.581), 0.05)


def test_a_rebuild_with_other_numerics_compares_the_metrics_within_the_tolerance(
        tmp_path: Path, caplog: pytest.LogCaptureFixture):
    audited = report_folder(tmp_path / "a", "389a", 0.58)
    rebuilt = report_folder(tmp_path / "b", "ffff", 0.61)
    assert compare_folders(audited, rebuilt, 0.05) == (
        "3 files, seed-mean F1 within 0.05 (numerics differ)")
    assert "numerics differ from the run's (fingerprint 'cnn' 389a -> ffff)" in caplog.text
    with pytest.raises(AuditError, match=r"metrics.json: scores.p.test_f1_1.mean 0.58 -> 0.61 "
                                         r"\(beyond 0.02; 1 in all\)"):
        compare_folders(audited, rebuilt, 0.02)
