"""kinodyn.tools.timed: a timed command's row in benchmark.json, replaced by name, kept by the
benchmark; a failing command records nothing."""

from __future__ import annotations

import subprocess
import sys

from conftest import KINODYN

from kinodyn.pipeline.artifacts import read_json, write_json
from kinodyn.tools.timed import merge_row, timed_row


def test_a_row_is_replaced_by_name_and_others_stay(tmp_path) -> None:
    path = tmp_path / "benchmark.json"
    write_json(path, {"machine": {"cpu_count": 2}, "results": [
        {"measurement": "ingest", "value": 2.0}, {"measurement": "colormap sweep", "value": 9.0}]})
    merge_row(path, timed_row("colormap sweep", ["echo", "a b"], 12.5, 3.0))
    payload = read_json(path)
    assert payload["machine"] == {"cpu_count": 2}
    assert [r["measurement"] for r in payload["results"]] == ["ingest", "colormap sweep"]
    row = payload["results"][1]
    assert row["value"] == 12.5 and row["unit"] == "s" and row["command"] == "echo 'a b'"
    assert row["met"] is None and "load 3.0 at the start" in row["note"]


def test_the_command_line_times_and_a_failure_records_nothing(tmp_path) -> None:
    path = tmp_path / "benchmark.json"
    ok = subprocess.run([KINODYN, "timed", "pause", "--out",
                         str(path), "--", sys.executable, "-c", "import time; time.sleep(0.2)"],
                        capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    (row,) = read_json(path)["results"]
    assert row["measurement"] == "pause" and 0.2 <= row["value"] < 5.0
    failed = subprocess.run([KINODYN, "timed", "broken", "--out",
                             str(path), "--", sys.executable, "-c", "raise SystemExit(3)"],
                            capture_output=True, text=True)
    assert failed.returncode == 3
    assert [r["measurement"] for r in read_json(path)["results"]] == ["pause"]
