"""Every entry point ends an error in one line and a non-zero exit; the traceback only with
``--debug`` or ``KINODYN_DEBUG=1`` (kinodyn.failures): each ``kinodyn`` subcommand driven into
an error path, an unexpected error, a full disk, and a stage in-process and under ``python -m``.
"""

from __future__ import annotations

import errno
import logging
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from conftest import KINODYN, PROJECT_ROOT

import kinodyn.config
from kinodyn import cli
from kinodyn.errors import ConfigError
from kinodyn.failures import DEBUG_VARIABLE, one_line
from kinodyn.pipeline.stage import run_stage

CONF = str(PROJECT_ROOT / "conf")


@pytest.fixture(autouse=True)
def own_logging() -> object:
    """The commands run here in-process set up logging on the stderr pytest captures for this
    test; their handlers go with it."""
    root = logging.getLogger()
    before = list(root.handlers)
    yield
    for handler in [h for h in root.handlers if h not in before]:
        root.removeHandler(handler)


def error_lines(capsys: pytest.CaptureFixture[str], caplog: pytest.LogCaptureFixture
                ) -> list[str]:
    """What the command said of its error: stderr's lines and the ERROR records."""
    stderr = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    return stderr + [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR]


@pytest.mark.parametrize(("argv", "code", "expected"), [
    (["config", "--conf", CONF, "--params", "p.yaml", "dataset=nope"], 2,
     "dataset=nope: unknown choice 'nope' for dataset (choose from cutting, pushing, "
     "pushing_joints, smoke, smoke_bags) (p.yaml left as it was)"),
    (["predict", "--dataset", "pushing", "--model", "p"], 2,
     "kinodyn predict: error: nothing to do"),
    (["audit", "nothing"], 1, "nothing/provenance.json: no provenance record"),
    (["diff", "HEAD"], 1, "kinodyn diff: error: params.yaml: No such file or directory"),
    (["compare-reports", "nothing"], 1, "kinodyn compare-reports: error: params.yaml: No such"),
    (["sweep-report", "x", "--param", "a", "--experiments", "none"], 1,
     "you are not inside of a DVC repository"),
    (["benchmark", "--nonsense"], 2, "kinodyn benchmark: error: unrecognized arguments: "
     "--nonsense (kinodyn benchmark --help shows the arguments)"),
    (["timed"], 2, "kinodyn timed: error: the following arguments are required: name"),
    (["protocols", "--bogus"], 2, "kinodyn protocols: error: unrecognized arguments: --bogus"),
    (["calibrate", "--bogus"], 2, "kinodyn calibrate: error: unrecognized arguments: --bogus"),
    (["fingerprint", "extra"], 2, "kinodyn fingerprint: error: unrecognized arguments: extra"),
    (["nosuch"], 2, "kinodyn: unknown subcommand 'nosuch' (kinodyn --help lists them: config,"),
])
def test_each_subcommand_ends_an_error_in_one_line(argv, code, expected, tmp_path, monkeypatch,
                                                   capsys, caplog) -> None:
    monkeypatch.chdir(tmp_path)  # no project here: no params.yaml, no DVC repository
    monkeypatch.delenv(DEBUG_VARIABLE, raising=False)
    assert exit_code(argv) == code
    lines = error_lines(capsys, caplog)
    assert len(lines) == 1, lines
    assert expected in lines[0]
    assert "Traceback" not in lines[0]


def exit_code(argv: list[str]) -> int:
    """``kinodyn ARGV``'s exit code (a usage error exits from argparse, as on the console)."""
    try:
        return cli.main(argv)
    except SystemExit as exited:
        return int(exited.code or 0)


def test_a_sweep_job_refused_by_the_vocabulary_is_one_line(tmp_path) -> None:
    """Hydra raises the job's error (HYDRA_FULL_ERROR) instead of printing it over lines; in a
    process of its own, as Hydra reads conf/ from the folder it starts in."""
    result = subprocess.run([KINODYN, "sweep", f"hydra.run.dir={tmp_path}",
                             "encode.colormap=virdis"], cwd=PROJECT_ROOT, capture_output=True,
                            text=True, env={**os.environ, DEBUG_VARIABLE: "0"})
    assert result.returncode == 1
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert lines == ["kinodyn sweep: error: job [encode.colormap=virdis]: encode.colormap: "
                     "unknown colormap 'virdis' (any name of matplotlib.colormaps, e.g. "
                     "seismic, viridis, coolwarm)"], result.stderr


def boom(*args: object, **kwargs: object) -> None:
    raise TypeError("boom\nsecond line")


def test_an_unexpected_error_is_one_line_and_debug_shows_its_traceback(
        tmp_path, monkeypatch, capsys, caplog) -> None:
    monkeypatch.chdir(tmp_path)
    # setenv, not delenv: --debug sets the variable in this process, and monkeypatch then
    # puts it back as it was, so later tests' subprocesses do not inherit it
    monkeypatch.setenv(DEBUG_VARIABLE, "0")
    monkeypatch.setattr(kinodyn.config, "save_params", boom)
    assert cli.main(["config", "--conf", CONF]) == 1
    assert error_lines(capsys, caplog) == [
        "kinodyn config: error: unexpected TypeError: boom (run with KINODYN_DEBUG=1 for the "
        "traceback, and please report it)"]
    with pytest.raises(TypeError, match="boom"):
        cli.main(["config", "--debug", "--conf", CONF])
    assert os.environ[DEBUG_VARIABLE] == "1"


def test_a_full_disk_is_one_line_naming_the_file(tmp_path, monkeypatch, capsys, caplog) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv(DEBUG_VARIABLE, raising=False)

    def full(*args: object, **kwargs: object) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), "params.yaml")
    monkeypatch.setattr(kinodyn.config, "save_params", full)
    assert cli.main(["config", "--conf", CONF]) == 1
    assert error_lines(capsys, caplog) == [
        "kinodyn config: error: params.yaml: No space left on device"]


def test_one_line_of_each_kind() -> None:
    assert one_line(ConfigError("a\n  b")) == "a b"
    assert one_line(FileNotFoundError(2, "No such file or directory", "x.csv")) == (
        "x.csv: No such file or directory")
    assert one_line(OSError(18, "Invalid cross-device link", "a", None, "b")) == (
        "a -> b: Invalid cross-device link")
    assert one_line(KeyError("F_y")).startswith("unexpected KeyError: 'F_y' (run with ")


def failing_stage(params: object, out: Path) -> None:
    """A stage whose disk is full."""
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(out))


def test_a_stage_ends_a_full_disk_in_one_line(tmp_path, monkeypatch, capsys, caplog) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv(DEBUG_VARIABLE, raising=False)
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(
        kinodyn.config.compose_params(PROJECT_ROOT / "conf", [])))
    with pytest.raises(SystemExit) as exited:
        run_stage(failing_stage, "out", argv=["--out", "rows.parquet"])
    assert exited.value.code == 1
    assert error_lines(capsys, caplog) == [
        "stage test_failures: error: rows.parquet: No space left on device"]
    monkeypatch.setenv(DEBUG_VARIABLE, "1")
    with pytest.raises(OSError, match="No space left"):
        run_stage(failing_stage, "out", argv=["--out", "rows.parquet"])


def test_a_stage_run_as_dvc_runs_it_says_its_error_in_one_line(tmp_path) -> None:
    """``python -m stages.ingest`` on a dataset whose raw folder is missing: the project's own
    line (with where to get the data), exit 1, no traceback."""
    params = kinodyn.config.compose_params(PROJECT_ROOT / "conf", ["dataset=cutting"])
    params["dataset"].update(raw_dir=str(tmp_path / "missing"))
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params))
    result = subprocess.run(
        [sys.executable, "-m", "stages.ingest", "--rows", "r.parquet", "--trials", "t.parquet",
         "--splits", "s.json"], cwd=tmp_path, capture_output=True, text=True,
        env={**os.environ, "PYTHONPATH": f"{PROJECT_ROOT / 'src'}{os.pathsep}{PROJECT_ROOT}",
             DEBUG_VARIABLE: "0"})
    assert result.returncode == 1
    errors = [line for line in result.stderr.splitlines() if " ERROR " in line
              or ": error: " in line]
    assert len(errors) == 1, result.stderr
    assert "missing" in errors[0] and "Traceback" not in result.stderr


def test_a_params_file_that_is_not_yaml_is_one_line_naming_where(tmp_path, monkeypatch,
                                                                 capsys, caplog) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv(DEBUG_VARIABLE, raising=False)
    (tmp_path / "params.yaml").write_text("dataset:\n  name: [cutting\n")
    with pytest.raises(SystemExit) as exited:
        run_stage(failing_stage, "out", argv=["--out", "rows.parquet"])
    assert exited.value.code == 1
    assert error_lines(capsys, caplog) == [
        "stage test_failures: error: params.yaml: not YAML (line 3, column 1): expected ',' or "
        "']', but got '<stream end>'; `kinodyn config --reset` writes it anew"]
