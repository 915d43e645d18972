"""The pushing simulator: its physics, its trajectory and the dataset it writes.

Numbers in the assertions come from the module's parameters (kinodyn.data.simulator docstring):
Ka = 0.005 m/(s N), Kp = 2 1/s, contact stiffness 5000 N/m, g = 9.81 m/s^2.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rawfactory import HEADERS

from kinodyn.data import simulated_files as files
from kinodyn.data import simulator as sim
from kinodyn.data.blocks import relative_blocks, trial_blocks
from kinodyn.data.features import PAPER_FEATURES
from kinodyn.data.ingest import IngestResult, ingest, read_topic
from kinodyn.data.labels import inhibited_blocks

LIGHT_KG = sim.BOX_MASS_KG  # 0.190 kg
HEAVY_KG = sim.BOX_MASS_KG + 0.645  # 0.835 kg
#: Smoothest to roughest.
ROUGHNESS: tuple[str, ...] = ("crafting_paper", "gouache_paper", "felt", "cork", "sandpaper")
THRESHOLD_M = 8e-5  # the paper's pushing threshold, 0.08 mm on y
Y = 1


def static_limit(mass_kg: float, surface: str) -> float:
    """mu_s m g (N)."""
    return sim.SURFACES[surface][0] * mass_kg * 9.81


def inhibited_count(p: np.ndarray, f_s: np.ndarray, f_r: np.ndarray) -> int:
    """Inhibited relative blocks (M = 10, y axis, 0.08 mm) of one trial's ``(R, 3)`` arrays."""
    features = np.concatenate([p, f_s, f_r], axis=1)
    relative = relative_blocks(features, 10, PAPER_FEATURES.relative_rows)
    return int(inhibited_blocks(relative, Y, THRESHOLD_M).sum())


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The default dataset (seed 0, 48 trials); returns the root holding it."""
    root = tmp_path_factory.mktemp("pushing")
    files.write_pushing_dataset(root, seed=0)
    return root


@pytest.fixture(scope="module")
def ingested(dataset: Path) -> IngestResult:
    return ingest(dataset / files.DATASET_FOLDER, dataset / files.DESCRIPTIONS_FILE,
                  objects=sim.SURFACE_NAMES, unknown_object_fold="felt", block_size=10,
                  max_horizon=5, layout=PAPER_FEATURES)


def test_surface_table_is_ordered_and_static_exceeds_kinetic() -> None:
    assert set(sim.SURFACES) == set(ROUGHNESS)
    static = [sim.SURFACES[name][0] for name in ROUGHNESS]
    assert static == sorted(static) and len(set(static)) == 5
    assert all(mu_s > mu_k > 0 for mu_s, mu_k in sim.SURFACES.values())
    assert sim.ADDED_MASSES_G == (0, 275, 370, 645)


def test_a_push_below_static_friction_never_moves_the_box() -> None:
    # Three pushes of 2 mm each: at the final rest the controller's spring Kp/Ka = 400 N/m
    # and the contact spring 5000 N/m share D = 6 mm, so F = k_c Kp D / (Kp + Ka k_c)
    # = 5000 * 2 * 0.006 / 27 = 2.222 N, far below mu_s m g = 0.8 * 0.835 * 9.81 = 6.553 N.
    small = sim.draw_trial(HEAVY_KG, "sandpaper", 0, amplitudes_m=(0.002, 0.002, 0.002))
    large = sim.draw_trial(HEAVY_KG, "sandpaper", 0, amplitudes_m=(0.03, 0.03, 0.03))
    result = sim.simulate_specs([small, large])
    box = result["box"][0]
    assert np.all(box == box[0])  # exactly, not approximately
    assert result["stuck"][0].all()
    assert np.all(result["box_velocity"][0] == 0.0)
    assert result["contact_force"][0].max() < static_limit(HEAVY_KG, "sandpaper") / 2
    final_force = result["contact_force"][0, -100:].mean()  # the last 0.5 s of rest
    assert final_force == pytest.approx(5000 * 2 * 0.006 / 27, abs=0.01)
    # the same trial pushed 3 x 3 cm does move the box, by centimetres
    assert result["box"][1, -1] - result["box"][1, 0] > 0.05
    assert not result["stuck"][1].all()


def test_heavier_boxes_and_rougher_surfaces_inhibit_more_blocks() -> None:
    specs = [sim.draw_trial(sim.BOX_MASS_KG + grams / 1000, surface, 0)
             for grams in sim.ADDED_MASSES_G for surface in ROUGHNESS]
    result = sim.simulate_specs(specs)
    counts = np.array([inhibited_count(result["p"][i], result["f_s"][i], result["f_r"][i])
                       for i in range(len(specs))]).reshape(4, 5)  # mass x roughness
    n_blocks = sim.N_ROWS // 10 - 1  # 399
    assert np.all(np.diff(counts, axis=0) > 0), counts  # heavier: strictly more, every surface
    assert np.all(np.diff(counts, axis=1) >= 0), counts  # rougher: never fewer
    assert np.all(np.diff(counts[1:], axis=1) > 0), counts  # with added weight: strictly more
    assert counts[-1, -1] - counts[0, 0] > 0.15 * n_blocks, counts
    assert np.all((counts >= 0.2 * n_blocks) & (counts <= 0.6 * n_blocks)), counts


def test_the_desired_trajectory_has_three_phases_from_rest_to_rest() -> None:
    amplitudes = (0.02, 0.03, 0.045)
    p_d, v_d = sim.desired_trajectory(amplitudes, start_m=-0.2)
    assert p_d.shape == v_d.shape == (4000,)  # 20 s at 200 Hz
    bounds = sim.phase_bounds()
    assert bounds == [(200, 1200), (1500, 2500), (2800, 3800)]  # rests 1, 1.5, 1.5, 1 s
    moving = np.zeros(4000, dtype=bool)
    for (first, last), amplitude in zip(bounds, amplitudes, strict=True):
        assert v_d[first] == 0.0 and v_d[last] == 0.0  # exactly at rest at both ends
        assert np.all(v_d[first + 1 : last] > 0.0)
        assert p_d[last] - p_d[first] == pytest.approx(amplitude, abs=1e-15)
        assert v_d[(first + last) // 2] == pytest.approx(amplitude / 4.25, rel=1e-12)  # cruise
        moving[first + 1 : last] = True
    assert np.all(v_d[~moving] == 0.0)
    assert p_d[0] == -0.2 and p_d[-1] == pytest.approx(-0.2 + 0.095, abs=1e-15)
    # p_d is the integral of v_d (trapezoid rule, 5 ms steps)
    np.testing.assert_allclose(np.diff(p_d), (v_d[1:] + v_d[:-1]) / 2 / 200, atol=2e-9)


def test_stick_slip_emerges_only_when_static_exceeds_kinetic_friction() -> None:
    # A constant 5 mm/s commanded push for 20 s on the heavy box.
    time = np.arange(sim.N_ROWS) / 200
    desired = (0.005 * time, np.full(sim.N_ROWS, 0.005))
    specs = [sim.draw_trial(HEAVY_KG, (0.80, 0.55), 0), sim.draw_trial(HEAVY_KG, (0.55, 0.55), 0)]
    result = sim.simulate_specs(specs, desired=desired)
    later = slice(400, None)  # after the first 2 s (the initial breakaway)
    stuck, velocity = result["stuck"], result["box_velocity"]
    toggles = np.count_nonzero(np.diff(stuck.astype(np.int8), axis=1), axis=1)
    # mu_s > mu_k: the box stops dead and moves again, over and over, during the push
    assert np.count_nonzero(np.diff(stuck[0, later].astype(np.int8)) == 1) >= 10
    assert np.any(velocity[0, later] == 0.0) and np.any(velocity[0, later] > 1e-3)
    # mu_s == mu_k: one breakaway, then it slides without ever sticking again
    assert toggles[1] == 1
    assert np.all(velocity[1, later] > 0.0) and not stuck[1, later].any()
    # both boxes travelled with the push (centimetres)
    assert np.all(result["box"][:, -1] - result["box"][:, 0] > 0.05)


def test_files_have_the_authors_layout_units_and_timestamps(dataset: Path) -> None:
    trial = dataset / files.DATASET_FOLDER / "train" / "05_10" / "04"
    if not trial.is_dir():
        trial = dataset / files.DATASET_FOLDER / "test" / "05_10" / "04"
    for name, header in HEADERS.items():
        lines = (trial / name).read_text(encoding="utf-8").split("\n")
        assert lines[0] == header and lines[-1] == "" and len(lines) == 4002
        cells = lines[1].split(",")
        assert cells[3] == ""  # empty frame_id
        if name == "forces.txt":
            assert cells[-3:] == ["0.0", "0.0", "0.0"]  # torques
    topics = {name: read_topic(trial / name, "05_10/04", columns) for name, columns in (
        ("positions.txt", ("field.vector.x", "field.vector.y", "field.vector.z")),
        ("forces.txt", ("field.wrench.force.x", "field.wrench.force.y",
                        "field.wrench.force.z")),
        ("f_ref.txt", ("field.vector.x", "field.vector.y", "field.vector.z")))}
    for topic in topics.values():
        assert np.all(np.diff(topic.stamp_ns) == 5_000_000)  # 200 Hz
        assert np.all(np.diff(topic.time_ns) > 0)
        assert np.all((topic.time_ns - topic.stamp_ns >= 40_000)
                      & (topic.time_ns - topic.stamp_ns < 400_000))
        assert np.all(topic.seq == topics["positions.txt"].seq)
        assert np.all(np.diff(topic.seq) == 1)
    # trial 05_10/04 is combination 3: added mass 645 g (3 mod 4), surface gouache (3 mod 5)
    p, f = topics["positions.txt"].values, topics["forces.txt"].values
    assert np.all(np.abs(p) < 0.5)
    assert 0.02 < p[-1, Y] - p[0, Y] < 0.135  # three pushes of 2 to 4.5 cm, minus the lag
    assert np.all(np.abs(p[:, [0, 2]] - p[0, [0, 2]]) < 1e-3)  # x, z: noise and coupling
    limit = static_limit(HEAVY_KG, "gouache_paper")  # 3.11 N
    assert limit - 0.1 < np.abs(f[:, Y]).max() < 1.1 * limit + 0.15
    assert np.all(f[2000:3000, Y] < 0)  # pushing along +y is resisted: f_s,y < 0
    assert np.all(np.abs(f[:, [0, 2]]) < 0.5)


def test_real_headers_match(dataset: Path, real_data: Path) -> None:
    real = real_data / "cutting_datasets" / "train" / "06_05" / "02"
    ours = dataset / files.DATASET_FOLDER / "generalization_train" / "05_10" / "01"
    for name in HEADERS:
        real_header = (real / name).read_text(encoding="utf-8").split("\n", 1)[0]
        assert (ours / name).read_text(encoding="utf-8").split("\n", 1)[0] == real_header


def test_same_seed_gives_identical_bytes_and_another_seed_differs(
    dataset: Path, tmp_path: Path
) -> None:
    again = tmp_path / "again"
    files.write_pushing_dataset(again, seed=0)
    ours = sorted(p.relative_to(dataset) for p in dataset.rglob("*") if p.is_file())
    theirs = sorted(p.relative_to(again) for p in again.rglob("*") if p.is_file())
    assert ours == theirs and len(ours) == 48 * 2 * 4 + 1  # 4 topic files, 2 folders each
    for path in ours:
        assert (dataset / path).read_bytes() == (again / path).read_bytes(), path
    with pytest.raises(FileExistsError):
        files.write_pushing_dataset(again, seed=0)
    # a trial's physics depends only on (seed, index), not on the batch around it
    few = tmp_path / "few"
    files.write_pushing_dataset(few, seed=0, n_trials=4)
    other = tmp_path / "other"
    files.write_pushing_dataset(other, seed=1, n_trials=4)
    for trial in ("05_10/01", "05_10/04"):
        for name in HEADERS:
            [mine] = (dataset / files.DATASET_FOLDER).glob(f"generalization_*/{trial}/{name}")
            [same] = (few / files.DATASET_FOLDER).glob(f"generalization_*/{trial}/{name}")
            [diff] = (other / files.DATASET_FOLDER).glob(f"generalization_*/{trial}/{name}")
            assert mine.read_bytes() == same.read_bytes()
            assert mine.read_bytes() != diff.read_bytes()


def test_descriptions_file_is_read_and_has_the_extra_columns(dataset: Path) -> None:
    data = (dataset / files.DESCRIPTIONS_FILE).read_bytes()
    lines = data.decode("utf-8").split("\r\n")
    assert lines[0] == ("Folder name;Ka;Duration (s);Sawing range (m);Repetitions;"
                        "Z decrements (m);Object;Surface;Added mass (g);Mass (g)")
    assert lines[-1] == "" and len(lines) == 50 and b"\n" not in data.replace(b"\r\n", b"")
    # trial 0: combination 0 = 0 g on cork; trial 3: 645 g on gouache paper
    assert lines[1] == "05_10/01;0,005;5;0;0;0;cork;cork;0;190"
    assert lines[4] == "05_10/04;0,005;5;0;0;0;gouache_paper;gouache paper;645;835"


def test_ingest_reads_the_dataset_into_every_split(ingested: IngestResult) -> None:
    trials = ingested.trials
    assert len(trials) == 48 and set(trials["n_rows"]) == {4000}
    assert trials["Ka"].tolist() == [0.005] * 48
    surfaces = trials.set_index("trial")["object"]
    assert surfaces["05_10/01"] == "cork" and surfaces["07_10/08"] == "felt"  # c = 0, c = 7
    assert trials["object"].value_counts().to_dict() == {
        "cork": 10, "sandpaper": 10, "felt": 10, "gouache_paper": 9, "crafting_paper": 9}
    splits = ingested.splits
    assert set(splits) == {"random", "zucchini_out", *(f"loo_{s}" for s in sim.SURFACE_NAMES)}
    assert all(sides["train"] and sides["test"] for sides in splits.values())
    assert (len(splits["random"]["train"]), len(splits["random"]["test"])) == (36, 12)
    assert set(splits["random"]["train"]).isdisjoint(splits["random"]["test"])
    held_out = splits["zucchini_out"]["test"]  # the generalization folders hold felt out
    assert sorted(held_out) == sorted(surfaces[surfaces == "felt"].index)
    assert splits["loo_felt"]["test"] == held_out


def test_ingested_rows_obey_the_controller_law_and_label_well(ingested: IngestResult) -> None:
    rows = ingested.rows
    # f_ref = (Kp (p - p_d) - dp_d/dt) / Ka on y, with p_d from the trial's drawn amplitudes
    frame = rows[rows["trial"] == "05_10/04"]
    spec = sim.draw_trial(HEAVY_KG, "gouache_paper", [0, 3])
    p_d, v_d = sim.desired_trajectory(spec.amplitudes_m, spec.start_m[Y])
    expected = (2.0 * (frame["p_y"].to_numpy() - p_d) - v_d) / 0.005
    np.testing.assert_allclose(frame["u_y"].to_numpy(), expected, rtol=0, atol=1e-8)
    # about a third to a half of all blocks are inhibited (rests and stalls)
    blocks = trial_blocks(rows, ingested.trials["trial"].tolist(), 10, PAPER_FEATURES)
    fraction = float(np.mean(np.abs(blocks.values[:, -1, Y]) <= THRESHOLD_M))
    assert 0.2 <= fraction <= 0.6
