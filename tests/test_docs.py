"""The README and the guides in docs/: short README, no history markers, working links, and
every command the README tells a newcomer to run is run by something named here."""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

from conftest import PROJECT_ROOT

from kinodyn.cli import BY_NAME
from kinodyn.numerics.record import COMPUTING_PACKAGES

README = PROJECT_ROOT / "README.md"
DOCS = PROJECT_ROOT / "docs"
#: the guides; docs/performance.md keeps a date per measurement, so it alone may hold dates
GUIDES = ("architecture", "auditing", "configuration", "experiments", "explanations",
          "online", "own-data", "performance", "pipeline")
ISSUE_NUMBER = re.compile(r"#\d\d")
DATE = re.compile(r"20\d\d-\d\d-\d\d")

CI = ".ci/run"
#: Every command line of README.md's ```bash blocks, and what runs it: ``(".ci/run", None)``
#: where CI runs the line itself; ``(test file, test function)`` where a test runs it. Nothing
#: else: a README command that nothing runs is a defect (the network's ``dvc get`` lines are in
#: docs/architecture.md).
README_COMMANDS: dict[str, tuple[str, str | None]] = {
    # offline: --no-index --no-deps --no-build-isolation, into a fresh venv
    "pip install -e '.[dev]'": ("tests/test_fresh_clone.py",
                                "test_fresh_clone_installs_and_reproduces_offline"),
    "python -m pytest": (CI, None),
    "dvc repro": (CI, None),  # the default; tests/test_fresh_clone.py runs it on dataset=smoke
    'shared_data="$(cd ../shared/data && pwd)"': (CI, None),
    "mkdir -p data/raw": (CI, None),
    'ln -sfn "$shared_data/cutting_datasets" data/raw/cutting_datasets': (CI, None),
    'ln -sfn "$shared_data/dataset_descriptions.csv" data/raw/dataset_descriptions.csv': (
        CI, None),
    # then its data stages through the real dvc (tests/test_pipeline_hashing.py); CI rebuilds
    # the real data's stages and the authors' protocol on them, not the whole cutting report
    "kinodyn config dataset=cutting": ("tests/conftest.py", "cutting_data_stages"),
}


def guide_paths() -> list[Path]:
    return [DOCS / f"{name}.md" for name in GUIDES]


def bash_lines(text: str) -> list[str]:
    """The command lines of the ```bash blocks of ``text`` (comments and blank lines aside)."""
    lines = []
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        lines += [line.strip() for line in block.splitlines()
                  if line.strip() and not line.strip().startswith("#")]
    return lines


def links(text: str) -> list[str]:
    """The relative targets of the Markdown links of ``text`` (code spans and blocks aside)."""
    prose = re.sub(r"`[^`\n]*`", "", re.sub(r"```.*?```", "", text, flags=re.S))
    return [link for link in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", prose)
            if ":" not in link]


def test_the_readme_is_at_most_250_lines():
    assert len(README.read_text().splitlines()) <= 250


def test_the_guides_exist_and_nothing_else_is_in_docs():
    assert sorted(p.name for p in DOCS.glob("*.md")) == sorted(p.name for p in guide_paths())


def test_no_issue_numbers_or_dates_outside_the_performance_log():
    found = []
    for path in [README, *guide_paths()]:
        if path.name == "performance.md":
            continue
        for number, line in enumerate(path.read_text().splitlines(), 1):
            if ISSUE_NUMBER.search(line) or DATE.search(line):
                found.append(f"{path.relative_to(PROJECT_ROOT)}:{number}: {line}")
    assert not found, "\n".join(found)


def test_the_checks_would_catch_what_they_look_for():
    assert ISSUE_NUMBER.search("as issue #15 asked") and DATE.search("measured 2026-12-15")
    assert not ISSUE_NUMBER.search("## Results") and not DATE.search("H = 1 … 6")
    assert links("[a](docs/a.md) `f(x)[:3]` [b](https://x.org/y) [c](../c.md#part)") == [
        "docs/a.md", "../c.md"]
    assert bash_lines("```bash\n# note\nkinodyn config x\n\ndvc repro\n```\n```text\nout\n```") == [
        "kinodyn config x", "dvc repro"]


def test_every_relative_link_of_the_readme_to_docs_exists():
    to_docs = [link for link in links(README.read_text()) if link.startswith("docs/")]
    assert to_docs, "the README links no guide"
    missing = [link for link in to_docs if not (PROJECT_ROOT / link).is_file()]
    assert not missing, missing
    # every guide is linked from the README
    assert {Path(link).name for link in to_docs} >= {p.name for p in guide_paths()}


def test_every_relative_link_of_the_guides_exists():
    missing = []
    for path in guide_paths():
        for link in links(path.read_text()):
            if not (path.parent / link).exists():
                missing.append(f"{path.name}: {link}")
    assert not missing, missing


def test_every_readme_command_is_listed_with_what_runs_it():
    assert sorted(set(bash_lines(README.read_text()))) == sorted(README_COMMANDS)


def test_the_readme_starts_with_the_install_and_the_test_command_that_ci_runs():
    text = README.read_text()
    first = re.search(r"```bash\n(.*?)```", text, flags=re.S)
    assert first and text[:first.start()].count("\n") <= 2
    assert first.group(1).splitlines() == ["pip install -e '.[dev]'", "python -m pytest"]
    ci = (PROJECT_ROOT / CI).read_text().splitlines()
    assert "python -m pytest" in [line.strip() for line in ci]
    assert "python -m pip install -q -e '.[dev]'" in [line.strip() for line in ci]


def test_what_runs_each_readme_command_runs_it():
    ci = [line.strip() for line in (PROJECT_ROOT / CI).read_text().splitlines()]
    for command, (runner, detail) in README_COMMANDS.items():
        if runner == CI:
            assert command in ci, f"{command!r}: not a line of {CI}"
        else:
            source = (PROJECT_ROOT / runner).read_text()
            assert f"def {detail}(" in source, f"{command!r}: no {detail} in {runner}"


def test_the_docs_write_commands_in_the_console_script_form():
    """No ``python -m kinodyn…`` command in the README or the guides, and every ``kinodyn
    <subcommand>`` a ```bash block names is one the console script has."""
    old = re.compile(r"python -m kinodyn\b")
    for path in [README, *guide_paths()]:
        text = path.read_text()
        assert not old.search(text), f"{path.name}: {old.search(text).group()}"
        for sub in re.findall(r"(?:^|&&|;)\s*kinodyn ([a-z][a-z-]*)", "\n".join(
                bash_lines(text)), flags=re.M):
            assert sub in BY_NAME, f"{path.name}: kinodyn {sub}"


def test_the_folders_that_commands_write_by_default_are_ignored_at_the_root():
    # `dvc plots show` writes dvc_plots/, the guides' predict and export lines predictions/
    # and export/: none of them is source, and `git add .` must not take them
    ignored = subprocess.run(
        ["git", "check-ignore", "--no-index", "dvc_plots/index.html", "export/c1.onnx",
         "predictions/06_05_01.csv", "src/export/x.py"],
        cwd=PROJECT_ROOT, capture_output=True, text=True, check=False).stdout.split()
    assert ignored == ["dvc_plots/index.html", "export/c1.onnx", "predictions/06_05_01.csv"]


def test_ci_pins_the_computing_packages_the_default_report_was_made_with():
    # .ci/report-numerics.txt: one ``name==version`` per computing package, each the version
    # the committed default report's numerics record names (torch without its +cpu label)
    text = (PROJECT_ROOT / ".ci" / "report-numerics.txt").read_text()
    pins = dict(line.split("==") for line in text.splitlines()
                if line and not line.startswith("#"))
    recorded = json.loads((PROJECT_ROOT / "reports" / "pushing" / "provenance.json").read_text())
    packages = recorded["numerics"]["packages"]
    assert sorted(pins) == sorted(COMPUTING_PACKAGES) == sorted(packages)
    assert pins == {name: version.split("+")[0] for name, version in packages.items()}
    assert "python -m pip install -q -r .ci/report-numerics.txt" in (PROJECT_ROOT / CI).read_text()
