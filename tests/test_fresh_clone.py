"""A fresh clone, no ../shared and no network: the README's install, then dvc repro."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from pipeline_copy import compose, copy_project


@pytest.mark.slow
def test_fresh_clone_installs_and_reproduces_offline(tmp_path):
    project = copy_project(tmp_path / "clone", None)
    assert not (project.parent / "shared").exists()
    # the README's install line, offline: a venv that sees the dependencies of the running
    # environment (a virtualenv's or the base interpreter's; --system-site-packages would reach
    # the base interpreter's only, whatever venv runs the tests)
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    parents = [p for p in sys.path if Path(p).name in ("site-packages", "dist-packages")]
    (venv / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "site-packages"
     / "_running_environment.pth").write_text(
        "".join(f"import site; site.addsitedir({p!r})\n" for p in parents))
    install = subprocess.run(
        [str(venv / "bin" / "python"), "-m", "pip", "install", "--no-index", "--no-deps",
         "--no-build-isolation", "-e", ".[dev]"], cwd=project, capture_output=True, text=True)
    assert install.returncode == 0, install.stderr
    env = {**os.environ, "PATH": f"{venv / 'bin'}{os.pathsep}{os.environ['PATH']}"}
    where = subprocess.run([str(venv / "bin" / "python"), "-c",
                            "import kinodyn; print(kinodyn.__file__)"], env=env,
                           capture_output=True, text=True, check=True).stdout
    assert where.startswith(str(project))
    compose(project, "dataset=smoke")  # the reduced config; the default is the same pipeline
    result = subprocess.run(["dvc", "repro"], cwd=project, env=env, capture_output=True,
                            text=True)
    output = result.stdout + result.stderr
    assert result.returncode == 0, output[-3000:]
    assert "Running stage 'simulate'" in output and "Running stage 'aggregate'" in output
    report = (project / "reports" / "smoke" / "report.md").read_text()
    assert report.startswith("# Kinodynamic images: results on the SIMULATED smoke data")
    assert "**Simulated data.**" in report
    assert (project / "reports" / "smoke" / "figures" / "utilisation_test.png").is_file()
