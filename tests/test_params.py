"""The committed params.yaml is the Hydra composition of conf/ with the overrides it records."""

from __future__ import annotations

import yaml
from conftest import PROJECT_ROOT

from kinodyn.config import composed_params


def test_params_yaml_equals_the_composition_of_its_recorded_overrides():
    committed = yaml.safe_load((PROJECT_ROOT / "params.yaml").read_text())
    assert committed["overrides"] == []  # the default dataset, as `dvc repro` runs it
    assert committed == composed_params(PROJECT_ROOT / "conf", committed["overrides"])


def test_dvc_composes_from_conf():
    config = (PROJECT_ROOT / ".dvc" / "config").read_text()
    assert "[hydra]" in config and "enabled = true" in config
