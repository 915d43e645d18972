"""The committed params.yaml is the Hydra composition of conf/ (DVC composes only on exp run)."""

from __future__ import annotations

import yaml
from conftest import PROJECT_ROOT
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf


def test_params_yaml_equals_the_composition_of_conf():
    with initialize_config_dir(config_dir=str(PROJECT_ROOT / "conf"), version_base="1.3"):
        composed = OmegaConf.to_container(compose(config_name="config"), resolve=True)
    committed = yaml.safe_load((PROJECT_ROOT / "params.yaml").read_text())
    assert committed == composed


def test_dvc_composes_from_conf():
    config = (PROJECT_ROOT / ".dvc" / "config").read_text()
    assert "[hydra]" in config and "enabled = true" in config
