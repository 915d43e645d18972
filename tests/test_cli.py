"""The one command line, ``kinodyn`` (kinodyn.cli): every tool a subcommand, nothing else a door."""

from __future__ import annotations

import ast
import subprocess

import pytest
from conftest import KINODYN, PROJECT_ROOT

from kinodyn.cli import SUBCOMMANDS, main, usage

PACKAGE = PROJECT_ROOT / "src" / "kinodyn"


def test_the_help_lists_the_twelve_subcommands_in_order():
    names = [line.split()[0] for line in usage().splitlines() if line.startswith("  ")]
    assert names == ["config", "predict", "audit", "diff", "compare-reports", "sweep",
                     "sweep-report", "benchmark", "timed", "protocols", "calibrate",
                     "fingerprint"]


def test_the_console_script_prints_the_help_and_refuses_an_unknown_subcommand():
    """Through the installed script, as a user runs it: 0 with the help, 2 for a typo."""
    helped = subprocess.run([KINODYN, "--help"], capture_output=True, text=True, cwd=PROJECT_ROOT)
    assert (helped.returncode, helped.stdout) == (0, usage())
    wrong = subprocess.run([KINODYN, "audits"], capture_output=True, text=True, cwd=PROJECT_ROOT)
    assert wrong.returncode == 2
    assert wrong.stderr == ("kinodyn: unknown subcommand 'audits' (kinodyn --help lists them: "
                            + ", ".join(sub.name for sub in SUBCOMMANDS) + ")\n")


@pytest.mark.parametrize("sub", [s for s in SUBCOMMANDS if s.name != "sweep"],
                         ids=lambda s: s.name)
def test_each_subcommand_answers_its_help_under_its_own_name(sub, capsys):
    """argparse's help of each tool names it ``kinodyn <name>`` (sweep's help is Hydra's)."""
    with pytest.raises(SystemExit) as stopped:
        main([sub.name, "--help"])
    assert stopped.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: kinodyn {sub.name} ")


def _runs_as_main(path) -> bool:
    tree = ast.parse(path.read_text())
    return any(isinstance(node, ast.If) and "__main__" in ast.unparse(node.test)
               for node in tree.body)


def test_no_module_of_the_package_is_a_door_of_its_own_or_a_re_export():
    """Only kinodyn.cli runs as ``__main__``; no module only imports and hands names on."""
    doors = sorted(str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py") if _runs_as_main(p))
    assert doors == ["cli.py"]
    re_exports = []
    for path in PACKAGE.rglob("*.py"):
        body = [node for node in ast.parse(path.read_text()).body
                if not (isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant))]
        if body and all(isinstance(node, ast.ImportFrom | ast.Import) for node in body):
            re_exports.append(str(path.relative_to(PACKAGE)))
    assert re_exports == []
