"""The robot's per-axis, per-trial measurements (kinodyn.data.robot_fit) on synthetic trials
whose answers are known, on the authors' real trials, and as `kinodyn calibrate` prints them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import PROJECT_ROOT

from kinodyn.data.robot_fit import (
    RobotTrial,
    block_speeds,
    delay_windows,
    inhibited_runs,
    inhibition_summary,
    rest_noise,
    robot_fits,
    robot_summary,
    robot_trials,
    spectrum_slopes,
)
from kinodyn.data.simulated_files import DESCRIPTIONS_FILE, write_pushing_dataset
from kinodyn.data.simulator import SURFACE_NAMES
from kinodyn.errors import ConfigError
from kinodyn.tools.calibrate import dataset_files, inhibition_line, robot_lines

DT = 0.005


def _trial(p: np.ndarray, f_s: np.ndarray, ka: float = 0.005) -> RobotTrial:
    stamps = np.arange(len(p)) * DT
    return RobotTrial("x/01", ka, stamps, p, f_s, np.zeros_like(f_s))


def test_block_speeds_are_the_slope_over_the_block_and_its_neighbours() -> None:
    # 10 blocks at 1 mm/s on y, then 10 at rest: interior blocks have exactly those speeds
    y = np.concatenate([np.arange(100) * DT * 1e-3, np.full(100, 99 * DT * 1e-3)])
    p = np.column_stack([np.zeros(200), y, np.zeros(200)])
    speeds = block_speeds(_trial(p, np.zeros((200, 3))))
    assert speeds.shape == (20, 3)
    np.testing.assert_allclose(speeds[:9, 1], 1e-3, rtol=1e-9)
    np.testing.assert_allclose(speeds[11:, 1], 0.0, atol=1e-15)
    assert 0 < speeds[9, 1] < 1e-3 and 0 < speeds[10, 1] < 1e-3  # windows across the stop
    n_rest, _, _ = rest_noise(_trial(p, np.zeros((200, 3))))
    assert n_rest == 9  # blocks 11-19: block 10's window holds block 9's motion


def test_rest_noise_is_the_within_block_residual_spread_per_axis() -> None:
    rng = np.random.default_rng(0)
    rows = 40000
    p = 0.3 + rng.normal(0, [0.5e-6, 1e-6, 2e-6], (rows, 3))
    f = np.linspace(0, 1, rows)[:, None] + rng.normal(0, [0.01, 0.05, 0.02], (rows, 3))
    n_rest, force, position = rest_noise(_trial(p, f))
    assert n_rest == 4000  # noise of a few µm moves no block's speed near 0.2 mm/s
    # a block's residual std from its line has 8 degrees of freedom: its median is sigma times
    # sqrt(median of chi2(8) / 8) = 0.958; the force's slow ramp (1 N over 200 s) is a line,
    # removed within each block
    np.testing.assert_allclose(force / [0.01, 0.05, 0.02], 0.958, atol=0.01)
    np.testing.assert_allclose(position / [0.5e-6, 1e-6, 2e-6], 0.958, atol=0.01)


def _power_law(rows: int, exponent: float, seed: int) -> np.ndarray:
    """Noise whose power falls as f^exponent (white noise shaped in frequency)."""
    spectrum = np.fft.rfft(np.random.default_rng(seed).normal(size=rows))
    frequency = np.fft.rfftfreq(rows, DT)
    frequency[0] = frequency[1]
    return np.fft.irfft(spectrum * frequency ** (exponent / 2), n=rows)


@pytest.mark.parametrize("exponent", [0.0, -1.0, -1.5])
def test_the_spectrum_slope_recovers_a_power_law(exponent: float) -> None:
    rows = 8192
    values = np.column_stack([_power_law(rows, exponent, seed) for seed in range(3)])
    moving = np.ones(rows, dtype=bool)
    moving[4000:4100] = False  # two runs, both long enough
    slopes = spectrum_slopes(np.arange(rows) * DT, values, moving)
    np.testing.assert_allclose(slopes, exponent, atol=0.15)
    assert np.isnan(spectrum_slopes(np.arange(rows) * DT, values, moving & False)).all()


def test_the_windowed_delay_and_gain_of_a_known_robot() -> None:
    # the robot makes 80 % of the commanded motion, 70 ms late; the command is smooth
    rng = np.random.default_rng(1)
    stamps = np.arange(4000) * DT
    command = np.convolve(rng.normal(0, 0.01, 4000), np.ones(40) / 40, mode="same")
    integral = np.concatenate([[0.0], np.cumsum((command[1:] + command[:-1]) / 2 * DT)])
    position = 0.8 * np.interp(stamps - 0.070, stamps, integral)
    windows = delay_windows(stamps, position, command)
    # 1 s windows every 0.5 s from 0.3 s (the largest lag) while one fits in the 20 s
    assert len(windows) == 38
    np.testing.assert_allclose(windows["delay_s"], 0.070, atol=1e-9)
    np.testing.assert_allclose(windows["gain"], 0.8, rtol=0.03)
    assert (windows["correlation"] > 0.95).all()


DATASETS = PROJECT_ROOT / "conf" / "dataset"


def test_inhibited_runs_follow_the_label_rule_block_by_block() -> None:
    # y steps per 10-row block (relative to the block before): 6 of 8 within 0.08 mm
    steps = np.array([1e-3, 0, 0, 2e-3, 5e-5, 1e-3, 0, 0, 0]) * 1.0
    y = np.repeat(np.cumsum(steps), 10)
    p = np.column_stack([np.zeros(90), y, np.zeros(90)])
    share, lengths = inhibited_runs(_trial(p, np.zeros((90, 3))), 1, 8e-5)
    # relative block k is raw block k + 1: steps 0, 0, 2e-3, 5e-5, 1e-3, 0, 0, 0
    assert share == 6 / 8 and lengths.tolist() == [2, 1, 3]
    summary = inhibition_summary([_trial(p, np.zeros((90, 3)))] * 2, 1, 8e-5)
    assert (summary["share"], summary["runs"], summary["median"]) == (6 / 8, 6, 2.0)
    assert summary["single"] == pytest.approx(1 / 3)


@pytest.fixture(scope="module")
def real_trials(real_data: Path) -> list[RobotTrial]:
    return robot_trials(real_data / "cutting_datasets", real_data / "dataset_descriptions.csv",
                        dataset_files("cutting", DATASETS).objects)


@pytest.fixture(scope="module")
def real_fits(real_trials: list[RobotTrial]):
    return robot_fits(real_trials)


def test_the_real_stalls_last_under_the_cutting_label_rule(real_trials) -> None:
    cutting = dataset_files("cutting", DATASETS)
    assert (cutting.label_axis, cutting.threshold) == (2, 5e-5)
    found = inhibition_summary(real_trials, cutting.label_axis, cutting.threshold)
    assert found["runs"] == 687 and (found["median"], found["p90"]) == (3.0, 21.0)
    assert found["share"] == pytest.approx(0.4429, abs=1e-4)
    assert found["single"] == pytest.approx(197 / 687)
    assert inhibition_line({"real": found, "other": None}) == (
        "inhibited blocks, under each dataset's label rule: real 44.3% of the blocks (per trial "
        "35 [16, 52] %), runs 3 / 21 blocks (median / 90 %), 29% of 687 runs one block long; "
        "other n/a")


def test_the_real_robot_per_axis_and_the_trial_its_description_contradicts(real_fits) -> None:
    per_trial, windows = real_fits
    summary = robot_summary(per_trial, windows)
    assert summary["trials"] == 43  # 44 trials, 12_05/25 undescribed
    # one trial's motion contradicts its description: Ka 0.0001 described, 0.005 moved
    (flag,) = summary["flagged"]
    assert flag["trial"] == "06_05/02" and flag["ka"] == 0.0001
    assert flag["ka_motion"] == pytest.approx(0.0048, abs=1e-4)
    assert summary["delay_s"]["median"] == pytest.approx(0.080, abs=1e-9)  # a 2 ms grid
    assert (summary["delay_s"]["n"], summary["delay_s"]["trials"]) == (517, 41)
    assert summary["gain"]["trials"] == 40  # 06_05/02's gains left out
    assert 0.80 < summary["gain"]["median"] < 0.88
    # y, the sawing axis, is the noisy one at rest; x and z are alike
    force = {axis: summary["force_rest"][axis]["median"] for axis in "xyz"}
    assert force["y"] > 4 * force["x"] and force["y"] > 4 * force["z"]
    assert summary["force_rest"]["x"]["n"] == 21
    assert all(summary["position_rest"][axis]["median"] < 1e-6 for axis in "xyz")
    assert summary["spacing_s"]["min"] < 0.0031 and summary["spacing_s"]["max"] > 0.0059


def test_calibrate_prints_each_quantity_side_by_side(real_fits) -> None:
    summary = robot_summary(*real_fits)
    lines = robot_lines({"real": summary, "again": summary})
    assert lines[0] == "per trial, median [25 %, 75 %] over trials; x / y / z:"
    # the rows' timing: their mean spacing, a block's spread of durations, the 3 ms clock
    assert lines[5:8] == [
        "row spacing (ms, each trial's mean): real 4.76 [4.63, 4.98]; again 4.76 [4.63, 4.98]",
        "a 10-row block's duration: coefficient of variation within a trial: real 0.202 "
        "[0.158, 0.214]; again 0.202 [0.158, 0.214]",
        "share of spacings below 4.5 ms / above 7.5 ms: real 0.48 [0.40, 0.51] / 0.046 "
        "[0.037, 0.050]; again 0.48 [0.40, 0.51] / 0.046 [0.037, 0.050]"]
    assert lines[8].startswith("command-to-motion delay (ms; windowed cross-correlation of "
                               "u_y and dp_y/dt): real 80 [70, 120] (517 windows of 41 trials)"
                               "; again 80 [70, 120]")
    assert lines[-1] == ("again: 06_05/02: Ka 0.0001 described, 0.0048 in its motion (48.1x); "
                         "its gains are left out above")


def test_against_names_a_datasets_files_or_says_which_exist() -> None:
    pushing = dataset_files("pushing", DATASETS)
    assert (pushing.raw_dir, pushing.descriptions) == (Path("data/raw/pushing_datasets"),
                                                       Path("data/raw/pushing_descriptions.csv"))
    assert pushing.objects == ("cork", "sandpaper", "felt", "gouache_paper", "crafting_paper")
    assert (pushing.label_axis, pushing.threshold) == (1, 8e-5)
    with pytest.raises(ConfigError, match=r"pushng\.yaml: no such dataset file \(known: .*"
                                          r"cutting, .*pushing, "):
        dataset_files("pushng", DATASETS)


@pytest.fixture(scope="module")
def simulated_trials(tmp_path_factory: pytest.TempPathFactory) -> list[RobotTrial]:
    """The default pushing dataset's first 16 trials, as files, read like the real ones."""
    root = tmp_path_factory.mktemp("pushing")
    raw = write_pushing_dataset(root, seed=0, n_trials=16)
    return robot_trials(raw, root / DESCRIPTIONS_FILE, SURFACE_NAMES)


def test_the_simulated_robot_measures_like_the_real_one(real_fits, simulated_trials) -> None:
    # what the pushing dataset must show (the simulator's calibration, conf/config.yaml)
    real, ours = robot_summary(*real_fits), robot_summary(*robot_fits(simulated_trials))
    for axis in "xyz":
        real_force, our_force = (s["force_rest"][axis]["median"] for s in (real, ours))
        assert abs(our_force / real_force - 1) <= 0.25, (axis, our_force, real_force)
        real_slope, our_slope = (s["slope"][axis]["median"] for s in (real, ours))
        assert abs(our_slope - real_slope) <= 0.3, (axis, our_slope, real_slope)
        real_position, our_position = (s["position_rest"][axis]["median"] for s in (real, ours))
        assert 0.5 <= our_position / real_position <= 2, (axis, our_position, real_position)
    # the rows' timing (medians over trials): mean spacing within 0.2 ms, a block's spread of
    # durations within 0.05, the shares of one-tick spacings within 0.1 and of long ones 0.02
    for name, tolerance in (("mean_spacing_s", 0.0002), ("block_cv", 0.05),
                            ("short_spacing", 0.1), ("long_spacing", 0.02)):
        assert abs(ours[name]["median"] - real[name]["median"]) <= tolerance, (name, ours[name])
    assert abs(ours["delay_s"]["median"] - real["delay_s"]["median"]) <= 0.008
    assert 0.65 <= ours["gain"]["median"] <= 0.85
    assert ours["flagged"] == []  # every simulated trial moves as its Ka says
    # long stalls under the pushing label rule (|Δp_y| <= 0.08 mm), few one-block flickers
    stalls = inhibition_summary(simulated_trials, 1, 8e-5)
    assert 0.30 <= stalls["share"] <= 0.45 and stalls["median"] >= 10
    assert stalls["single"] <= 0.30
