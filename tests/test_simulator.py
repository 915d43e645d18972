"""The pushing simulator: its physics, its trajectory and the dataset it writes.

Numbers in the assertions come from the module's parameters (kinodyn.data.simulator docstring):
Ka = 0.005 m/(s N), Kp = 1 1/s (fitted on the real trials), contact stiffness 2500 N/m, the end
effector's yielding to a load b = 400 N s/m, the box's viscous friction c_v = 60 N s/m,
g = 9.81 m/s^2.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import PROJECT_ROOT
from rawfactory import HEADERS

from kinodyn.config import compose_params
from kinodyn.data import simulated_files as files
from kinodyn.data import simulator as sim
from kinodyn.data import trajectories as traj
from kinodyn.data.blocks import relative_blocks, trial_blocks
from kinodyn.data.ingest import IngestResult, ingest, read_topic
from kinodyn.data.labels import inhibited_blocks
from kinodyn.names.features import PAPER_FEATURES
from kinodyn.pipeline.params import read_params
from kinodyn.report.contact import read_contact
from stages import simulate

LIGHT_KG = sim.BOX_MASS_KG  # 0.190 kg
HEAVY_KG = sim.BOX_MASS_KG + 0.645  # 0.835 kg
#: Smoothest to roughest.
ROUGHNESS: tuple[str, ...] = ("crafting_paper", "gouache_paper", "felt", "cork", "sandpaper")
THRESHOLD_M = 8e-5  # the paper's pushing threshold, 0.08 mm on y
Y = 1
N_BLOCKS = sim.N_ROWS // 10 - 1  # 399 relative blocks
#: The rows of default trial 05_10/04 (index 3): its controller's ticks in 20 s.
ROWS_05_10_04 = 4204
#: Hand-checkable physics: a uniform track (no friction field), no force bias or drift.
#: It ticks every 5 ms, so that a commanded trajectory can be given row by row.
EXACT = replace(sim.PushParams(), friction_spatial=0.0, friction_repetition=0.0,
                force_bias_n=0.0, force_drift_n_per_s=0.0, row_period_s=None)


def steady(speed: float) -> tuple[np.ndarray, np.ndarray]:
    """A constant commanded push (m/s) for the whole trial, relative to its start."""
    time = np.arange(sim.N_ROWS) / 200
    return speed * time, np.full(sim.N_ROWS, speed)


def hold(distance: float) -> tuple[np.ndarray, np.ndarray]:
    """Push ``distance`` (m) in 1 s at constant speed, then hold."""
    time = np.arange(sim.N_ROWS) / 200
    speed = np.where(time < 1.0, distance, 0.0)
    return np.minimum(time, 1.0) * distance, speed


def static_limit(mass_kg: float, surface: str) -> float:
    """mu_s m g (N)."""
    return sim.SURFACES[surface][0] * mass_kg * 9.81


def inhibited_count(result: dict[str, np.ndarray], trial: int) -> int:
    """Inhibited relative blocks (M = 10, y axis, 0.08 mm) of trial ``trial`` of a simulation,
    its ``rows`` rows of ``p``, ``f_s`` and ``f_r``."""
    rows = int(result["rows"][trial])
    features = np.concatenate([result[name][trial, :rows] for name in ("p", "f_s", "f_r")],
                              axis=1)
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
    # Push 6 mm and hold. At rest the end effector's velocity u - F / b is 0, with
    # u = -Kp (p - p_d) - Ka F and F = k_c delta (delta the contact's compression, p - p_d =
    # delta - D): Kp D = F (Kp / k_c + Ka + 1 / b), so F = 0.006 / (0.0004 + 0.005 + 0.0025)
    # = 0.7595 N, far below mu_s m g = 0.8 * 0.835 * 9.81 = 6.553 N. No bias: it would move
    # the rest force.
    desired = hold(0.006)
    result = sim.simulate_specs([sim.draw_trial(HEAVY_KG, "sandpaper", 0, EXACT)], desired,
                                EXACT)
    assert np.all(result["box"][0] == result["box"][0, 0])  # exactly, not approximately
    assert result["stuck"][0].all() and np.all(result["box_velocity"][0] == 0.0)
    # the last 10 s; the sensor noise (no power below 5 Hz to speak of) leaves < 1 mN on the mean
    assert result["contact_force"][0, -2000:].mean() == pytest.approx(0.006 / 0.0079,
                                                                      rel=1e-3)


def test_the_first_breakaway_is_at_static_friction() -> None:
    # A steady 5 mm/s push on the heavy box on a uniform track (no field, no bias): the box
    # stays stuck until the contact force reaches mu_s m g = 0.8 * 0.835 * 9.81 = 6.553 N.
    result = sim.simulate_specs([sim.draw_trial(HEAVY_KG, (0.80, 0.55), 0, EXACT)],
                                steady(0.005), EXACT)
    first = int(np.argmin(result["stuck"][0]))  # first row after the break-away
    assert first > 0 and result["stuck"][0, :first].all()
    peak = result["contact_force"][0, : first + 1].max()
    assert peak == pytest.approx(0.80 * HEAVY_KG * 9.81, rel=0.02)
    assert result["contact_force"][0, : first - 1].max() <= 0.80 * HEAVY_KG * 9.81


def test_steady_sliding_force_and_lag_with_equal_coefficients() -> None:
    # mu_s = mu_k = 0.55: after the break-away the box slides at the commanded 5 mm/s, the
    # contact force is mu_k m g + c_v v = 0.55 * 0.835 * 9.81 + 60 * 0.005 = 4.8052 N, and the
    # end effector, moving at v_d = u - F / b with u = v_d - Kp e - Ka F, lags p_d by
    # e = F (Ka + 1 / b) / Kp = 4.8052 * 0.0075 = 36.04 mm.
    result = sim.simulate_specs([sim.draw_trial(HEAVY_KG, (0.55, 0.55), 0, EXACT)],
                                steady(0.005), EXACT)
    later = slice(2000, None)  # the last 10 s (the lag settles with 1 / Kp = 1 s)
    force = 0.55 * HEAVY_KG * 9.81 + 60.0 * 0.005
    assert result["contact_force"][0, later].mean() == pytest.approx(force, rel=0.01)
    lag = result["p_d"][0, later] - result["p_true"][0, later, Y]
    assert lag.mean() == pytest.approx(force * (0.005 + 1 / 400) / 1.0, rel=0.01)
    assert not result["stuck"][0, later].any()


def test_stick_slip_emerges_only_when_static_exceeds_kinetic_friction() -> None:
    specs = [sim.draw_trial(HEAVY_KG, (0.80, 0.55), 0, EXACT),
             sim.draw_trial(HEAVY_KG, (0.55, 0.55), 0, EXACT)]
    undamped = replace(EXACT, viscous_friction=0.0)
    result = sim.simulate_specs(specs, steady(0.005), undamped)
    stuck = result["stuck"]
    toggles = np.count_nonzero(np.diff(stuck.astype(np.int8), axis=1), axis=1)
    assert toggles[0] >= 3  # mu_s > mu_k: the box stops dead and moves again
    assert toggles[1] == 1  # mu_s == mu_k: one break-away, then it slides on
    assert np.all(result["box"][:, -1] - result["box"][:, 0] > 0.05)
    # the dataset's viscous friction (60 N s/m) damps the slips out: one break-away each
    damped = sim.simulate_specs(specs, steady(0.005), EXACT)["stuck"]
    assert np.count_nonzero(np.diff(damped.astype(np.int8), axis=1), axis=1).tolist() == [1, 1]


def test_labels_converge_between_5_and_20_substeps() -> None:
    specs = [sim.draw_trial(sim.BOX_MASS_KG + grams / 1000, surface, [0, index])
             for index, (grams, surface) in enumerate(
                 (g, s) for g in (370, 645) for s in ROUGHNESS)]
    fractions = []
    for substeps in (5, 20):
        params = replace(sim.PushParams(), substeps=substeps)
        result = sim.simulate_specs(specs, params=params)
        counts = [inhibited_count(result, i)
                  for i in range(len(specs))]
        fractions.append(sum(counts) / int((result["rows"] // 10 - 1).sum()))
    assert fractions[0] > 0.1  # something to converge
    assert abs(fractions[0] - fractions[1]) <= 0.01, fractions


def test_the_contact_causes_the_inhibition() -> None:
    # default trial 11: combination 11, 645 g (11 mod 4 = 3) on sandpaper (11 mod 5 = 1)
    spec = sim.draw_trial(HEAVY_KG, "sandpaper", [0, 11])
    result = sim.simulate_specs([spec, sim.frictionless(spec)])
    real, free = (inhibited_count(result, i)
                  for i in range(2))
    # without friction the box stops in the rests only: their rows (the ticks outside every
    # phase's 5 ms plan ticks), in blocks of 10
    ticks = spec.ticks_ms
    moving = np.zeros(ticks.shape, dtype=bool)
    for phase in spec.phases:
        moving |= (ticks >= 5 * phase.first) & (ticks <= 5 * phase.last)
    rest_rows = int(np.count_nonzero(~moving))
    assert abs(free - rest_rows / 10) <= 10, (free, rest_rows)
    # with it, it stalls at every phase's start too
    assert real >= 2.5 * free, (real, free)


def test_heavier_boxes_stall_longer_and_surfaces_matter_for_them() -> None:
    specs = [sim.draw_trial(sim.BOX_MASS_KG + grams / 1000, surface, 0)
             for grams in (0, 645) for surface in ROUGHNESS]
    with_friction = sim.simulate_specs(specs)
    without = sim.simulate_specs([sim.frictionless(spec) for spec in specs])
    counts = [np.array([inhibited_count(r, i)
                        for i in range(len(specs))]).reshape(2, 5)  # mass x roughness
              for r in (with_friction, without)]
    caused = counts[0] - counts[1]  # the stalls the contact adds to the rests
    # A light box can stall less than a frictionless one: its friction makes the end effector
    # lag, and the controller makes up the lag in the rest after each phase, pushing the box on.
    # The heavy box stalls more with friction on every surface, and more than the light one.
    assert np.all(counts[0][1] > counts[1][1]) and np.all(caused[1] > caused[0]), counts
    assert caused[1, -1] >= 3 * caused[1, 0], caused  # sandpaper against crafting paper


def test_the_controller_ticks_on_its_clock() -> None:
    # a steady 4.5 ms period on the 3 ms clock: every tick waits for the clock's next one, so
    # the spacings are 3 and 6 ms and they average the period
    steady = replace(sim.PushParams(), row_period_s=(0.0045, 0.0045), row_period_spread=0.0,
                     missed_tick=0.0)
    ticks = sim.controller_ticks(np.random.default_rng(0), steady)
    assert ticks[0] == 0 and ticks[-1] < 20_000 and np.all(ticks % 3 == 0)
    assert set(np.diff(ticks).tolist()) == {3, 6}
    assert abs(ticks[-1] / (len(ticks) - 1) - 4.5) < 0.01
    # missing half the ticks doubles the mean spacing
    halved = sim.controller_ticks(np.random.default_rng(0), replace(steady, missed_tick=0.5))
    assert abs(halved[-1] / (len(halved) - 1) - 9.0) < 0.5
    # a wandering period stays within one clock tick and 2.2 of them (6.6 ms), plus misses
    wandering = sim.controller_ticks(np.random.default_rng(0),
                                     replace(steady, row_period_spread=0.5, missed_tick=0.0))
    assert set(np.diff(wandering).tolist()) == {3, 6, 9}
    # without a period: every 5 ms, and nothing drawn
    rng = np.random.default_rng(0)
    assert np.array_equal(sim.controller_ticks(rng, sim.SHORT_REST_ROBOT),
                          np.arange(4000) * 5)
    assert rng.uniform() == np.random.default_rng(0).uniform()


def test_the_drawn_trajectory_has_three_phases_from_rest_to_rest() -> None:
    phases = traj.draw_phases(np.random.default_rng(0))
    other = traj.draw_phases(np.random.default_rng(1))
    assert phases != other  # drawn per trial
    p_d, v_d = sim.desired_trajectory(phases, start_m=-0.2)
    assert p_d.shape == v_d.shape == (4000,)  # 20 s at 200 Hz
    moving = np.zeros(4000, dtype=bool)
    assert 0.5 * 200 <= phases[0].first <= 1.0 * 200 + 1
    for phase in phases:
        assert v_d[phase.first] == 0.0 and v_d[phase.last] == 0.0  # exactly at rest
        assert np.all(v_d[phase.first + 1 : phase.last] > 0.0)
        assert p_d[phase.last] - p_d[phase.first] == pytest.approx(phase.length_m, abs=1e-15)
        middle = (phase.first + phase.last) // 2
        assert v_d[middle] == pytest.approx(phase.speed, rel=1e-12)  # cruise
        assert 0.004 <= phase.speed <= 0.010
        moving[phase.first + 1 : phase.last] = True
    assert np.all(v_d[~moving] == 0.0)
    for before, after in zip(phases, phases[1:], strict=False):
        assert 1.5 * 200 - 1 <= after.first - before.last <= 3.0 * 200 + 1  # the pauses
    assert p_d[-1] == pytest.approx(-0.2 + sum(p.length_m for p in phases), abs=1e-15)
    # p_d is the integral of v_d (trapezoid rule, 5 ms steps)
    # to the rule's error h^3 max|v_d"| / 12 = 0.005^3 * 0.01 (pi / 0.15)^2 / 2 / 12 < 5e-8 m
    np.testing.assert_allclose(np.diff(p_d), (v_d[1:] + v_d[:-1]) / 2 / 200, atol=5e-8)
    # the explanation benchmark's plan keeps the first simulator's short rests
    short = traj.draw_phases(np.random.default_rng(0), traj.SHORT_REST_PLAN)
    assert 0.05 * 200 <= short[0].first <= 0.12 * 200 + 1
    assert all(0 <= b.first - a.last <= 0.15 * 200 + 1
               for a, b in zip(short, short[1:], strict=False))


def test_files_have_the_authors_layout_units_and_timestamps(dataset: Path) -> None:
    trial = dataset / files.DATASET_FOLDER / "train" / "05_10" / "04"
    if not trial.is_dir():
        trial = dataset / files.DATASET_FOLDER / "test" / "05_10" / "04"
    for name, header in HEADERS.items():
        lines = (trial / name).read_text(encoding="utf-8").split("\n")
        assert lines[0] == header and lines[-1] == "" and len(lines) == ROWS_05_10_04 + 2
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
        # the controller's ticks on the 3 ms clock, each stamp jittered by U(-0.15, 0.15) ms:
        # mostly one or two clock ticks apart (a period wandering in 3-6.6 ms), more where it
        # missed ticks
        spacing = np.diff(topic.stamp_ns)
        clock_ticks = np.round(spacing / 3_000_000)
        assert np.all(np.abs(spacing - 3_000_000 * clock_ticks) <= 300_000)
        assert {1.0, 2.0, 3.0} <= set(clock_ticks.tolist()) and clock_ticks.min() == 1
        assert np.mean(clock_ticks <= 2) > 0.9 and 4_200_000 < spacing.mean() < 5_400_000
        assert np.all(np.diff(topic.time_ns) > 0)
        assert np.all((topic.time_ns - topic.stamp_ns >= 40_000)
                      & (topic.time_ns - topic.stamp_ns < 400_000))
        assert np.all(topic.seq == topics["positions.txt"].seq)
        assert np.all(np.diff(topic.seq) == 1)
    # trial 05_10/04 is combination 3: added mass 645 g (3 mod 4), surface gouache (3 mod 5)
    p, f = topics["positions.txt"].values, topics["forces.txt"].values
    assert np.all(np.abs(p) < 0.5)
    # 20 s at 4 to 10 mm/s, less the final lag (Ka mu_k m g / Kp < 23 mm)
    assert 0.05 < p[-1, Y] - p[0, Y] < 0.20
    # x, z: the admittance follows the sensor bias (sigma 0.45 N), drift and coupling:
    # Ka (3 sigma + drift + coupling) / Kp = 0.005 * (1.35 + 0.3 + 0.2) / 1 < 10 mm
    assert np.all(np.abs(p[:, [0, 2]] - p[0, [0, 2]]) < 1e-2)
    # pushing along +y is resisted: f_s,y falls by about mu m g (3.11 N static) from its bias
    resisted = np.median(f[:20, Y]) - np.median(f[2000:3000, Y])
    assert 0.5 * static_limit(HEAVY_KG, "gouache_paper") < resisted
    assert resisted < 1.5 * static_limit(HEAVY_KG, "gouache_paper")
    # x, z: bias, drift (< 0.2 N in 20 s), noise and 3 % coupling of < 4 N
    assert np.all(np.abs(f[:, [0, 2]] - np.median(f[:20, [0, 2]], axis=0)) < 0.6)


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
    assert lines[1] == "05_10/01;0,005;6,5;0;0;0;cork;cork;0;190"
    assert lines[4] == "05_10/04;0,005;6,5;0;0;0;gouache_paper;gouache paper;645;835"


def test_ingest_reads_the_dataset_into_every_split(ingested: IngestResult) -> None:
    trials = ingested.trials
    # each trial as many rows as its controller ticked (drawn first of its trial's draws after
    # the field: kinodyn.data.simulator.draw_trial)
    ticks = {t.trial_id: len(sim.draw_trial(sim.BOX_MASS_KG + t.added_mass_g / 1000, t.surface,
                                            [0, t.index]).ticks_ms)
             for t in files.trial_layout(48, 0, "felt")}
    assert len(trials) == 48 and trials.set_index("trial")["n_rows"].to_dict() == ticks
    assert ticks["05_10/04"] == ROWS_05_10_04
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
    p_d, v_d = sim.desired_trajectory(spec.phases, spec.start_m[Y], spec.ticks_ms)
    expected = (1.0 * (frame["p_y"].to_numpy() - p_d) - v_d) / 0.005
    np.testing.assert_allclose(frame["u_y"].to_numpy(), expected, rtol=0, atol=1e-8)
    # the blocks the dataset labels inhibited are the simulator's own count
    blocks = trial_blocks(rows, ingested.trials["trial"].tolist(), 10, PAPER_FEATURES)
    inhibited = int(np.count_nonzero(np.abs(blocks.values[:, -1, Y]) <= THRESHOLD_M))
    specs = [sim.draw_trial(sim.BOX_MASS_KG + t.added_mass_g / 1000, t.surface, [0, t.index])
             for t in files.trial_layout(48, 0, "felt")]
    result = sim.simulate_specs(specs)
    assert inhibited == sum(inhibited_count(result, i)
                            for i in range(48))


def test_the_stage_writes_the_trials_and_their_frictionless_replay(tmp_path: Path) -> None:
    params = read_params(compose_params(PROJECT_ROOT / "conf", ["dataset=smoke"]))
    raw = tmp_path / "raw"
    simulate.main(params, raw, raw / files.CONTACT_FILE)
    assert sorted(p.name for p in raw.iterdir()) == [
        files.CONTACT_FILE, files.DATASET_FOLDER, files.DESCRIPTIONS_FILE]
    table = read_contact(raw / files.CONTACT_FILE)
    assert table["trial"].tolist() == [f"05_10/{i:02d}" for i in range(1, 7)]
    rows = table["rows"]
    longest = int(rows.max())
    assert table["p_y"].shape == table["p_y_frictionless"].shape == (6, longest)
    # past a trial's rows: NaN, False, -1
    valid = np.arange(longest)[None, :] < rows[:, None]
    assert np.isnan(table["p_y"][~valid]).all() and not table["stuck"][~valid].any()
    assert np.all(table["phase"][~valid] == -1) and np.isfinite(table["p_y"][valid]).all()
    # p_y is what positions.txt holds (12 significant digits)
    [folder] = (raw / files.DATASET_FOLDER).glob("generalization_*/05_10/02")
    written = read_topic(folder / "positions.txt", "05_10/02",
                         ("field.vector.x", "field.vector.y", "field.vector.z"))
    assert len(written.seq) == rows[1]
    np.testing.assert_allclose(written.values[:, Y], table["p_y"][1, :rows[1]], rtol=1e-11)
    assert not np.array_equal(table["p_y"], table["p_y_frictionless"])
    # what only the simulator knows: a commanded row lies in a phase, a stuck box is at rest
    assert table["stuck"].dtype == bool and table["phase"].shape == (6, longest)
    assert np.all(table["phase"][table["v_d"] > 0] >= 0)
    assert np.all(table["box_velocity"][table["stuck"]] == 0.0)
    assert np.all(table["ramp_end"] <= (table["phase"] >= 0))  # a ramp end is in a phase
    # mu_s phi m g once the first step ran
    assert np.all(table["static_limit"][:, 1:][valid[:, 1:]] > 0)
