"""The committed params.yaml is the Hydra composition of conf/ with the overrides it records."""

from __future__ import annotations

import pytest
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


@pytest.mark.parametrize("overrides", [[], ["dataset=cutting"], ["dataset=smoke"],
                                       ["dataset=pushing_joints"], ["+experiment=table1"],
                                       ["+experiment=generalisation"], ["+experiment=sweep"],
                                       ["+experiment=sweep", "encode.colormap=seismic_offset",
                                        "label.horizon=6"]])
def test_dvc_exp_run_composes_what_kinodyn_config_composes(tmp_path, overrides):
    """DVC resolves the composition in place (OmegaConf.resolve), which refuses some
    interpolations that a plain to_container accepts: compose with DVC's own function."""
    from dvc.utils.hydra import compose_and_dump

    compose_and_dump(tmp_path / "params.yaml", str(PROJECT_ROOT / "conf"), None, "config", "",
                     overrides)
    by_dvc = yaml.safe_load((tmp_path / "params.yaml").read_text())
    assert by_dvc["overrides"] is None  # DVC does not record them
    assert by_dvc == {**composed_params(PROJECT_ROOT / "conf", overrides), "overrides": None}


@pytest.mark.parametrize(("dataset", "sizes"), [
    ("smoke", ([0, 1], 1, 16, 8, 4)),  # conf/dataset/smoke.yaml's explain_benchmark
    ("pushing", ([0, 1, 2, 3, 4], 4, 64, 32, 16)), ("cutting", ([0, 1, 2, 3, 4], 4, 64, 32, 16)),
    ("pushing_joints", ([0, 1, 2, 3, 4], 4, 64, 32, 16))])
def test_only_the_smoke_dataset_shrinks_the_ground_truth_benchmark(dataset, sizes):
    default = composed_params(PROJECT_ROOT / "conf", [])["explain_benchmark"]
    composed = composed_params(PROJECT_ROOT / "conf", [f"dataset={dataset}"])["explain_benchmark"]
    unchanged = {"seeds", "epochs", "max_samples", "standard_samples", "ig_steps"}
    assert tuple(composed[k] for k in sorted(unchanged, key=list(composed).index)) == sizes
    assert {k: v for k, v in composed.items() if k not in unchanged} == {
        k: v for k, v in default.items() if k not in unchanged}
