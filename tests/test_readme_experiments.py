"""docs/experiments.md "Experiments", run as written on a fresh clone: every quoted output line
is produced.

Each ```bash block of the section runs in order (one shell line each); a ```text block right
after it lists lines its output must contain, whitespace runs and abbreviated commit hashes
aside. The section's own commands make the smoke baseline, three experiments, their table and
the diff report.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import PROJECT_ROOT

GUIDE = PROJECT_ROOT / "docs" / "experiments.md"
SECTION = "## Experiments: change one thing, compare\n"


def section_blocks() -> list[tuple[str, str]]:
    """``(language, body)`` of each fenced block of the section, in order."""
    text = GUIDE.read_text()
    start = text.index(SECTION)
    section = text[start:text.index("\n## ", start + 1)]
    return re.findall(r"```(\w+)\n(.*?)```", section, flags=re.S)


def normalised(line: str) -> str:
    line = re.sub(r"\b[0-9a-f]{7}\b", "<hash>", line.strip())
    return re.sub(r"[ \t]+", " ", re.sub(r"-{3,}", "---", line))


def test_the_section_quotes_output_for_each_experiment_command():
    """The baseline, three experiments, the table and the diff; all but the baseline quoted."""
    blocks = section_blocks()
    assert [language for language, _ in blocks] == ["bash"] + ["bash", "text"] * 5
    assert [body.split()[:3] for language, body in blocks if language == "bash"] == [
        ["kinodyn", "config", "dataset=smoke"], ["dvc", "exp", "run"], ["dvc", "exp", "run"],
        ["dvc", "exp", "run"], ["dvc", "exp", "show"], ["kinodyn", "diff;", "head"]]


#: The section's first block: what the session's smoke baseline (conftest.smoke_baseline) is
#: made by, so the test starts from a copy of it instead of rebuilding it.
BASELINE = ('kinodyn config dataset=smoke && dvc repro && git add -A && '
            'git commit -qm "smoke baseline"')


@pytest.mark.slow
def test_readme_experiments_reproduce_on_a_fresh_clone(smoke_copy):
    """The section's commands after its baseline, on a copy of the smoke baseline (a fresh
    copy of the repository, `kinodyn config dataset=smoke`, `dvc repro`, committed)."""
    project = smoke_copy
    env = {**os.environ, "PYTHONPATH": f"{project / 'src'}{os.pathsep}{project}",
           "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
           "GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t",
           "GIT_COMMITTER_EMAIL": "t@t"}
    blocks = section_blocks()
    assert blocks[0] == ("bash", BASELINE + "\n")
    output = ""
    for index, (language, body) in enumerate(blocks):
        if index == 0:
            continue  # the baseline: smoke_copy is it
        if language == "bash":
            output = ""
            for command in body.strip().splitlines():
                result = subprocess.run(command, shell=True,  # noqa: S602
                                        cwd=project, env=env,
                                        capture_output=True, text=True)
                output += result.stdout + result.stderr
                assert result.returncode == 0, f"{command}:\n{output[-3000:]}"
        elif language == "text":
            assert blocks[index - 1][0] == "bash", f"text block {index} follows no command"
            produced = {normalised(line) for line in output.splitlines()}
            for line in body.strip().splitlines():
                assert normalised(line) in produced, (
                    f"guide line not in the output of {blocks[index - 1][1].strip()!r}:\n"
                    f"{line}\n--- output ---\n{output[-4000:]}")
