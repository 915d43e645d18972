"""Datasets of any L features: the layout, its config, and the data path read with it."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml
from conftest import PROJECT_ROOT

from kinodyn.config import compose_params
from kinodyn.data.blocks import trial_blocks
from kinodyn.data.ingest import ingest, read_topic
from kinodyn.data.loader import load_split
from kinodyn.data.rawformat import JOINT_HEADER
from kinodyn.data.simulated_files import (
    ARM_LINKS_M,
    joint_states,
    planar_arm_joints,
    write_pushing_dataset,
)
from kinodyn.data.simulator import N_ROWS
from kinodyn.data.splits import fit_split_scalers, label_blocks
from kinodyn.errors import ConfigError
from kinodyn.explain.gradcam import grad_cam
from kinodyn.learn.training import seeded_model
from kinodyn.names.features import PAPER_FEATURES, layout_from_params
from kinodyn.pipeline.params import read_params

CONF = PROJECT_ROOT / "conf" / "features"
OBJECTS = ["cork", "sandpaper", "felt", "gouache_paper", "crafting_paper"]


def test_paper_layout_is_the_nine_rows_of_reference_item_1() -> None:
    assert PAPER_FEATURES.names == ("p_x", "p_y", "p_z", "F_x", "F_y", "F_z", "u_x", "u_y",
                                    "u_z")
    assert PAPER_FEATURES.block_names == ("dp_x", "dp_y", "dp_z", "F_x", "F_y", "F_z", "u_x",
                                          "u_y", "u_z")
    assert PAPER_FEATURES.groups == ((0, 1, 2), (3, 4, 5), (6, 7, 8))
    assert PAPER_FEATURES.relative_rows == (0, 1, 2)
    assert PAPER_FEATURES.sources == (
        ("positions.txt", ("field.vector.x", "field.vector.y", "field.vector.z")),
        ("forces.txt", ("field.wrench.force.x", "field.wrench.force.y", "field.wrench.force.z")),
        ("f_ref.txt", ("field.vector.x", "field.vector.y", "field.vector.z")),
    )
    assert PAPER_FEATURES.row("p_z") == PAPER_FEATURES.row("dp_z") == 2


def test_the_config_files_spell_the_layouts() -> None:
    paper = yaml.safe_load((CONF / "paper.yaml").read_text())
    assert layout_from_params(paper) == PAPER_FEATURES
    joints = layout_from_params(yaml.safe_load((CONF / "paper_joint_velocities.yaml").read_text()))
    assert joints.features[:9] == PAPER_FEATURES.features
    assert joints.names[9:] == ("qd_1", "qd_2")
    assert joints.groups == ((0, 1, 2), (3, 4, 5), (6, 7, 8), (9, 10))
    assert joints.sources[3] == ("joint_states.txt", ("field.velocity0", "field.velocity1"))


@pytest.mark.parametrize(("entries", "message"), [
    ("p_x", "dataset.features must be a list of features"),
    ([{**PAPER_FEATURES.to_params()[0], "unit": "m"}],
     "dataset.features[0]: missing keys [], unknown keys ['unit'] (a feature has name, file, "
     "column, group, relative, symbol, and may have bounds)"),
    ([{**PAPER_FEATURES.to_params()[0], "relative": "yes"}],
     "dataset.features[0].relative must be true or false, got 'yes'"),
    ([{**PAPER_FEATURES.to_params()[0], "name": "1p"}],
     "dataset.features[0].name '1p' must be a letter followed by letters, digits or _"),
    ([{**PAPER_FEATURES.to_params()[0], "file": ""}],
     "dataset.features[0].file must be a non-empty string, got ''"),
    (PAPER_FEATURES.to_params()[:2] + [{**PAPER_FEATURES.to_params()[1], "name": "p_w",
                                        "symbol": "w"}],
     "dataset.features: 'p_w' reads field.vector.y of positions.txt, as 'p_y' does"),
    (PAPER_FEATURES.to_params()[:2] + [{**PAPER_FEATURES.to_params()[2], "name": "p_y"}],
     "dataset.features: 'p_y' appears more than once"),
])
def test_bad_feature_lists_are_one_clear_line(entries: object, message: str) -> None:
    with pytest.raises(ConfigError) as caught:
        layout_from_params(entries)  # type: ignore[arg-type]
    assert str(caught.value) == message


def test_arm_kinematics_round_trip_and_a_known_rotation() -> None:
    l1, l2 = ARM_LINKS_M
    xy = np.array([[0.45, -0.20], [0.40, 0.10], [0.30, -0.05]])
    q = planar_arm_joints(xy)
    forward = np.column_stack([l1 * np.cos(q[:, 0]) + l2 * np.cos(q.sum(1)),
                               l1 * np.sin(q[:, 0]) + l2 * np.sin(q.sum(1))])
    np.testing.assert_allclose(forward, xy, rtol=0, atol=1e-12)
    assert np.all((q[:, 1] >= 0) & (q[:, 1] <= math.pi))
    # a circle about the shoulder at 0.5 rad/s: the shoulder turns at 0.5 rad/s, the elbow
    # holds still (noise-free generator: sigma is added to the exact differences)
    t = np.arange(N_ROWS) / 200.0
    circle = np.column_stack([0.6 * np.cos(0.5 * t), 0.6 * np.sin(0.5 * t), np.zeros(N_ROWS)])
    states = joint_states(circle, t, np.random.default_rng(0))
    np.testing.assert_allclose(states[1:-1, 2], 0.5, atol=1e-3)
    np.testing.assert_allclose(states[1:-1, 3], 0.0, atol=1e-3)
    with pytest.raises(ValueError, match="out of the arm's reach"):
        planar_arm_joints(np.array([[0.9, 0.0]]))


@pytest.fixture(scope="module")
def simulated(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("features")
    write_pushing_dataset(root, seed=0, n_trials=8)
    return root


def test_a_four_feature_layout_reads_its_files_in_its_own_order(simulated: Path) -> None:
    """Rows from three files, in an order that is not the files' order; one relative row."""
    layout = layout_from_params([
        {"name": "F_y", "file": "forces.txt", "column": "field.wrench.force.y",
         "group": "force", "relative": False, "symbol": "F_y"},
        {"name": "qd_1", "file": "joint_states.txt", "column": "field.velocity0",
         "group": "joint", "relative": False, "symbol": "q̇_1"},
        {"name": "p_y", "file": "positions.txt", "column": "field.vector.y",
         "group": "displacement", "relative": True, "symbol": "Δp_y"},
        {"name": "q_2", "file": "joint_states.txt", "column": "field.position1",
         "group": "joint", "relative": False, "symbol": "q_2"},
    ])
    assert layout.groups == ((0,), (1, 3), (2,))
    raw_dir = simulated / "pushing_datasets"
    data = ingest(raw_dir, simulated / "pushing_descriptions.csv", OBJECTS, "felt", 10, 5,
                  "felt_out", layout=layout)
    assert list(data.rows.columns) == ["trial", "row", "seq", "stamp_ns", "F_y", "qd_1", "p_y",
                                       "q_2"]
    trial = data.trials["trial"].iloc[0]
    folder = raw_dir / data.trials["folders"].iloc[0].split(",")[0] / trial
    joints = read_topic(folder / "joint_states.txt", trial,
                        ["field.velocity0", "field.position1"])
    forces = read_topic(folder / "forces.txt", trial, ["field.wrench.force.y"])
    mine = data.rows[data.rows["trial"] == trial]
    np.testing.assert_array_equal(mine["qd_1"], joints.values[:, 0])
    np.testing.assert_array_equal(mine["q_2"], joints.values[:, 1])
    np.testing.assert_array_equal(mine["F_y"], forces.values[:, 0])
    assert (folder / "joint_states.txt").read_text().splitlines()[0] == JOINT_HEADER

    blocks = trial_blocks(data.rows, [trial], 10, layout)
    assert blocks.values.shape == (len(mine) // 10 - 1, 10, 4)
    values = mine[["F_y", "qd_1", "p_y", "q_2"]].to_numpy()
    # relative block 0 is raw block 1; only p_y (row 2) is made relative to raw row 9
    np.testing.assert_array_equal(blocks.values[0, :, [0, 1, 3]], values[10:20, [0, 1, 3]].T)
    np.testing.assert_array_equal(blocks.values[0, :, 2], values[10:20, 2] - values[9, 2])

    training, visual = fit_split_scalers(data.rows, [trial], 10, layout)
    assert training.features == visual.features == ("F_y", "qd_1", "dp_y", "q_2")
    assert visual.groups == ((0,), (1, 3), (2,))
    # q̇_1 and q_2 share one range: the min and max over both columns
    both = blocks.values[:, :, [1, 3]]
    assert visual.group_min[1] == visual.group_min[3] == both.min()
    assert visual.group_max[1] == visual.group_max[3] == both.max()

    # a label on a feature that is no displacement: |F_y| <= 0.05 N at a block's last row
    labelled = label_blocks(blocks, 1, "F_y", 0.05, layout)
    expected = (np.abs(blocks.values[1:, -1, 0]) <= 0.05).astype(np.int64)
    np.testing.assert_array_equal(labelled["label"], expected)
    with pytest.raises(ConfigError, match="no feature 'p_z': the dataset's features are F_y"):
        label_blocks(blocks, 1, "p_z", 0.05, layout)


def test_eleven_rows_from_images_to_grad_cam(simulated: Path) -> None:
    # the same trials, label rule and folds, read with eleven features and with the paper's nine
    files = {"raw_dir": simulated / "pushing_datasets",
             "descriptions": simulated / "pushing_descriptions.csv"}
    joints, pushing = (read_params(compose_params(PROJECT_ROOT / "conf", [f"dataset={name}"]))
                       for name in ("pushing_joints", "pushing"))
    assert (joints.label, joints.dataset.objects) == (pushing.label, tuple(OBJECTS))
    split = load_split(joints, "random", **files)
    nine = load_split(pushing, "random", **files)
    assert split.train.images.shape[1:] == (3, 11, 10)
    # the first nine rows are the paper's images, pixel for pixel; labels are the same
    np.testing.assert_array_equal(split.train.images[:, :, :9], nine.train.images)
    np.testing.assert_array_equal(split.train.labels, nine.train.labels)
    model = seeded_model("eventnet_c", 11, 10, seed=0)
    cam = grad_cam(model, torch.from_numpy(split.test.images[:8]), model.target_layer)
    assert cam.signed.shape == (8, 11, 4)


@pytest.mark.slow
def test_eleven_feature_smoke_pipeline_with_the_real_dvc(smoke_copy: Path) -> None:
    """Every stage, ingest to report, on dataset=smoke with the 11-feature list (a copy of the
    committed smoke baseline: its simulated trials are reused, every later stage reruns)."""
    from pipeline_copy import dvc, ran_stages, set_param

    project = smoke_copy
    features = yaml.safe_load((CONF / "paper_joint_velocities.yaml").read_text())
    set_param(project, "dataset.features", features)
    output = dvc(project, "repro")
    assert {"ingest", "scale", "encode", "label", "train", "gradcam", "trust",
            "aggregate"} <= ran_stages(output), output[-3000:]
    with np.load(project / "data" / "processed" / "images" / "random.npz") as images:
        assert images["train_images"].shape[1:] == (3, 11, 10)
    report = (project / "reports" / "smoke" / "report.md").read_text()
    assert "11 features (Δp_x, Δp_y, Δp_z, F_x, F_y, F_z, u_x, u_y, u_z, q̇_1, q̇_2)" in report
    assert "upsampled to 11 x M" in report
    assert "Data and pipelines are up to date" in dvc(project, "status")


def test_scalers_refuse_names_or_groups_that_do_not_fit_the_rows() -> None:
    from kinodyn.data.scaling import fit_minmax, fit_visual

    rows = np.arange(12.0).reshape(3, 4)
    with pytest.raises(ValueError, match=r"rows must be \(n, 9\) for the features dp_x"):
        fit_minmax(rows, PAPER_FEATURES.block_names)  # the paper's nine names, four columns
    with pytest.raises(ValueError, match=r"groups \[\[0, 1\], \[3\]\] must cover each of the "
                                         "4 features exactly once"):
        fit_visual(rows, [[0, 1], [3]], ["a", "b", "c", "d"])
    visual = fit_visual(rows, [[0, 1], [2, 3]], ["a", "b", "c", "d"])
    # group (a, b) spans 0 .. 9, group (c, d) spans 2 .. 11
    np.testing.assert_array_equal(visual.group_min, [0, 0, 2, 2])
    np.testing.assert_array_equal(visual.group_max, [9, 9, 11, 11])
