"""The sweep report: its pure functions on hand-built runs (values computed by hand), and one
2-value colormap sweep on smoke data with the real Hydra, DVC and git (slow)."""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import KINODYN, PROJECT_ROOT, git

from kinodyn.errors import ConfigError
from kinodyn.learn.experiment import RunSpec
from kinodyn.pipeline.params import load_params, read_params
from kinodyn.report.runs import RunResult, SideResult
from kinodyn.report.sweep_markdown import f1_frame
from kinodyn.report.sweeps import (
    SweepPoint,
    changed_params,
    class_balance,
    flatten,
    js_to_reference,
    order_points,
    pairing,
    sweep_numbers,
    varying_keys,
)
from kinodyn.tools.sweep import experiment_name, experiment_ref, stage_lines, sweep_jobs
from kinodyn.tools.sweep_report import ExperimentRef, select, stage_outputs

PARAMS = read_params(load_params(PROJECT_ROOT / "params.yaml"))  # 9 features, M = 10
L, M = len(PARAMS.dataset.layout), PARAMS.encode.block_size


def side(label, predicted, trial, block=None, main_rows=None) -> SideResult:
    """A side whose display map of sample i has its maximum in row ``main_rows[i]``."""
    n = len(label)
    maps = np.zeros((n, L, M))
    for i, row in enumerate(main_rows if main_rows is not None else [0] * n):
        maps[i, row, 0] = 1.0
    return SideResult(label=np.array(label), predicted=np.array(predicted), maps=maps,
                      trial=np.array(trial), block=np.array(block if block is not None
                                                            else range(n)),
                      image_index=np.arange(n))


def run(seed: int, test: SideResult, train: SideResult | None = None) -> RunResult:
    spec = RunSpec(model="p", seed=seed, architecture="eventnet_c", split="random",
                   learning_rate=1e-3, epochs=1, batch_size=32, selection="refit",
                   validation_fraction=0.2)
    return RunResult(spec, {"train": train or test, "test": test})


def point(value, *runs: RunResult, name: str | None = None) -> SweepPoint:
    return SweepPoint(name=name or f"exp-{value}", commit="c" * 40, baseline="b" * 40,
                      value=value, runs=runs, params=PARAMS, changed={}, params_sha256="0" * 64)


# six test samples of trial t1, true classes 0, 0, 0, 1, 1, 1
TRUE = [0, 0, 0, 1, 1, 1]
T1 = ["t1"] * 6


def test_js_distance_of_a_hand_built_utilisation():
    """TP: (1, 0) against (1/2, 1/2): M = (3/4, 1/4), JSD = (log2(4/3) + (1/2 log2(2/3) +
    1/2 log2 2)) / 2 = 0.311278, distance its square root 0.557923; TN identical: 0; FP and FN
    without samples in one of them: undefined (None)."""
    def frame(shares):
        rows = [{"outcome": o, "feature": f, "share": s}
                for o, pair in shares.items() for f, s in zip(("a", "b"), pair, strict=True)]
        return pd.DataFrame(rows)
    mine = frame({"TP": (1.0, 0.0), "TN": (0.2, 0.8), "FP": (0.0, 0.0), "FN": (0.5, 0.5)})
    reference = frame({"TP": (0.5, 0.5), "TN": (0.2, 0.8), "FP": (0.3, 0.7), "FN": (0.0, 0.0)})
    distances = js_to_reference(mine, reference)
    expected = math.sqrt((math.log2(4 / 3) + 0.5 * math.log2(2 / 3) + 0.5) / 2)
    assert expected == pytest.approx(0.557923, abs=1e-6)
    assert distances["TP"] == pytest.approx(expected, abs=1e-12)
    assert distances["TN"] == pytest.approx(0.0, abs=1e-12)
    assert distances["FP"] is None and distances["FN"] is None


def test_class_balance_counts_each_side():
    result = run(0, side([0, 1, 1, 1], [0, 0, 0, 0], ["t"] * 4),
                 train=side([0, 0, 1, 1, 1], [0] * 5, ["u"] * 5))
    assert class_balance(result) == {"train": {"C=0": 2, "C=1": 3, "share_C=1": 0.6},
                                     "test": {"C=0": 1, "C=1": 3, "share_C=1": 0.75}}


def test_the_difference_table_by_hand():
    """Reference predictions 0 0 1 1 1 0: per class 2 hits of 3 true and 3 predicted, F1 2/3.
    A perfect point on the same samples: F1 1, difference +1/3; one trial and one seed leave
    nothing to resample, so its interval is [1/3, 1/3] and excludes 0. A perfect point on
    other blocks of the same trial is paired over the trials; one on another trial is not
    paired at all."""
    reference = point("seismic", run(0, side(TRUE, [0, 0, 1, 1, 1, 0], T1)))
    same = point("viridis", run(0, side(TRUE, TRUE, T1)))
    shifted = point("gray", run(0, side(TRUE, TRUE, T1, block=range(1, 7))))
    elsewhere = point("coolwarm", run(0, side(TRUE, TRUE, ["t2"] * 6)))
    assert [pairing(p, reference) for p in (same, shifted, elsewhere)] == [
        "samples", "trials", None]
    numbers = sweep_numbers("colormap", "encode.colormap", "p",
                            [reference, same, shifted, elsewhere], "seismic", 50, 0)
    per_value = numbers.metrics["per_value"]
    assert per_value["seismic"]["test_f1_0"]["mean"] == pytest.approx(2 / 3)
    assert per_value["seismic"]["test_f1_1"]["ci95"] == pytest.approx([2 / 3, 2 / 3])
    assert per_value["seismic"]["difference"] is None
    difference = per_value["viridis"]["difference"]
    assert difference["pairing"] == "samples"
    for k in (0, 1):
        assert difference[f"test_f1_{k}"]["difference"] == pytest.approx(1 / 3)
        assert difference[f"test_f1_{k}"]["ci95"] == pytest.approx([1 / 3, 1 / 3])
        assert difference[f"test_f1_{k}"]["excludes_zero"] is True
    assert per_value["gray"]["difference"]["pairing"] == "trials"
    assert per_value["coolwarm"]["difference"] is None
    table = f1_frame(numbers)
    assert table["encode.colormap"].tolist() == ["seismic (reference)", "viridis", "gray",
                                                 "coolwarm"]
    assert table["test F1 C=0"].tolist()[:2] == ["0.67 ± 0.00", "1.00 ± 0.00"]
    assert table["C=0 − seismic"].tolist() == ["—", "+0.333 [0.333, 0.333] *",
                                               "+0.333 [0.333, 0.333] *", "—"]
    assert table["paired over"].tolist() == [
        "—", "the same test samples", "the same test trials and seeds (other samples)",
        "none: other test trials or seeds"]


def test_identical_predictions_differ_by_exactly_zero_on_many_trials():
    """Paired: the same resamples for both, so equal predictions give [0, 0] (the interval
    of each alone is not a point: two trials and two seeds are resampled)."""
    trials = ["t1", "t1", "t1", "t2", "t2", "t2"]
    predictions = ([0, 1, 0, 1, 1, 0], [0, 0, 0, 1, 0, 1])
    def runs():
        return [run(s, side(TRUE, predictions[s], trials)) for s in (0, 1)]
    reference, twin = point("a", *runs()), point("b", *runs())
    numbers = sweep_numbers("s", "encode.colormap", "p", [reference, twin], "a", 200, 0)
    record = numbers.metrics["per_value"]["b"]
    assert record["difference"]["test_f1_0"]["ci95"] == [0.0, 0.0]
    assert record["difference"]["test_f1_1"]["excludes_zero"] is False
    low, high = record["test_f1_0"]["ci95"]
    assert low < high


def test_main_feature_and_utilisation_shift_per_value():
    """Reference: every TP sample's map peaks in row 0 (Δp_x), the other point's in row 4 (F_y):
    the main feature moves, and the TP distributions are disjoint (JS distance 1)."""
    reference = point(3, run(0, side(TRUE, TRUE, T1, main_rows=[0, 0, 0, 1, 1, 1])))
    other = point(5, run(0, side(TRUE, TRUE, T1, main_rows=[4, 4, 4, 1, 1, 1])))
    numbers = sweep_numbers("horizon", "label.horizon", "p", [other, reference], "3", 20, 0)
    assert numbers.metrics["values"] == ["3", "5"]  # numeric values ascending
    per_value = numbers.metrics["per_value"]
    names = PARAMS.dataset.layout.block_names
    assert per_value["3"]["main_feature"] == {"TP": names[0], "TN": names[1], "FP": None,
                                              "FN": None}
    assert per_value["5"]["main_feature"]["TP"] == names[4]
    distance = per_value["5"]["utilisation"]["js_distance_to_reference"]
    assert distance["TP"] == pytest.approx(1.0) and distance["TN"] == pytest.approx(0.0)
    assert numbers.main_feature_table["label.horizon"].tolist() == ["3", "5"]


def test_a_reference_no_experiment_has_is_refused():
    with pytest.raises(ConfigError, match="--reference nope: no experiment has"):
        sweep_numbers("s", "encode.colormap", "p", [point("a", run(0, side(TRUE, TRUE, T1)))],
                      "nope", 10, 0)


def test_two_experiments_of_one_value_are_refused():
    one, two = (point("a", run(0, side(TRUE, TRUE, T1)), name=n) for n in ("x", "y"))
    with pytest.raises(ConfigError, match="experiments x, y share the value a"):
        order_points([one, two])


def test_params_flattened_and_compared_with_the_baseline():
    flat = flatten({"a": {"b": 1, "c": [1, 2]}, "d": {}, "overrides": None})
    assert flat == {"a.b": 1, "a.c": [1, 2], "d": {}, "overrides": None}
    baseline = {"a.b": 2, "a.c": [1, 2], "e": 3, "overrides": ["x"]}
    assert changed_params(flat, baseline) == {"a.b": 1, "d": {}, "e": None}
    first = point("a", run(0, side(TRUE, TRUE, T1)))
    assert varying_keys([first, point("b", run(0, side(TRUE, TRUE, T1)))]) == []


def test_sweep_jobs_are_the_basic_sweepers_and_name_their_experiments():
    jobs = sweep_jobs(["hydra/launcher=joblib", "hydra.launcher.n_jobs=2", "+experiment=sweep",
                       "label.horizon=1,2", "train.seeds=[0],[1]"])
    assert jobs == [["+experiment=sweep", "label.horizon=1", "train.seeds=[0]"],
                    ["+experiment=sweep", "label.horizon=1", "train.seeds=[1]"],
                    ["+experiment=sweep", "label.horizon=2", "train.seeds=[0]"],
                    ["+experiment=sweep", "label.horizon=2", "train.seeds=[1]"]]
    assert experiment_name(jobs[0]).startswith(
        "sweep-experiment-sweep-label.horizon-1-train.seeds-0-")


def test_select_by_sweep_prefix_or_names():
    shown = [ExperimentRef(experiment_name(["encode.colormap=" + v]), v * 5, "b" * 40)
             for v in ("gray", "seismic")] + [ExperimentRef("other", "o" * 40, "b" * 40)]
    chosen = select(shown, ["encode.colormap=seismic,gray"], None, None)
    assert [(ref.commit, overrides) for ref, overrides in chosen] == [
        ("seismic" * 5, ("encode.colormap=seismic",)), ("gray" * 5, ("encode.colormap=gray",))]
    by_prefix = select(shown, None, "sweep-encode.colormap-", None)
    assert [ref.commit for ref, _ in by_prefix] == ["gray" * 5, "seismic" * 5]
    assert select(shown, None, None, ["other"])[0][0].commit == "o" * 40
    with pytest.raises(ConfigError, match="experiment sweep-encode.colormap-viridis-"):
        select(shown, ["encode.colormap=viridis"], None, None)


def test_stage_lines_and_lock_outputs():
    output = ("Reproducing experiment 'x'\nStage 'ingest' didn't change, skipping\n"
              "2026 kinodyn.learn.training INFO epoch 1/2\nRunning stage 'train':\n"
              "> python -m stages.train\nStage 'gradcam' is cached - skipping run, checking "
              "out outputs\nRan experiment(s): x\n")
    assert stage_lines(output) == [
        "Reproducing experiment 'x'", "Stage 'ingest' didn't change, skipping",
        "Running stage 'train':",
        "Stage 'gradcam' is cached - skipping run, checking out outputs",
        "Ran experiment(s): x"]
    lock = {"stages": {"encode": {"outs": [{"path": "data/processed/images",
                                            "md5": "ab.dir"}]}, "scale": {}}}
    assert stage_outputs(lock) == {"encode": {"data/processed/images": "ab.dir"}, "scale": {}}


def test_the_sweep_experiment_is_c1_alone_three_seeds_in_one_ensemble():
    from kinodyn.config import composed_params
    from kinodyn.learn.experiment import ensembles, longest_first, run_specs

    raw = composed_params(PROJECT_ROOT / "conf", ["+experiment=sweep"])
    params = read_params(raw)
    assert list(params.models) == ["c1"] and params.models["c1"].split == "random"
    assert params.dataset.name == "cutting_sweep" and params.label.horizon == 3
    assert params.train.seeds == (0, 1, 2) and params.train.workers == 1
    assert [[s.run_id for s in group] for group in ensembles(
        longest_first(run_specs(params)), params.train.workers)] == [["c1-s0", "c1-s1", "c1-s2"]]
    assert params.trust.models == ("c1",) and params.trust.reduced == ()
    assert params.aggregate.compared == ("c1",) and params.aggregate.heldout == ()
    assert params.aggregate.bootstrap.resamples == 2000


def test_an_experiment_that_is_not_there_is_one_line_and_exit_1(monkeypatch, caplog):
    from kinodyn.tools.sweep_report import main

    monkeypatch.chdir(PROJECT_ROOT)
    assert main(["x", "--param", "encode.colormap", "--experiments", "no-such-experiment"]) == 1
    assert "sweep report x: experiment no-such-experiment not among the experiments of dvc exp " \
           "show" in caplog.text
    assert not (PROJECT_ROOT / "reports" / "sweeps" / "x.md").exists()


SMOKE_SWEEP = ["dataset=smoke", "train.seeds=[0]", "trust.models=[]", "trust.reduced=[]",
               "encode.colormap=seismic,viridis"]


def multirun(project: Path, sweep_dir: Path) -> None:
    """The documented sweep command, two jobs at once."""
    result = subprocess.run(
        [KINODYN, "sweep", "--multirun", "hydra/launcher=joblib",
         "hydra.launcher.n_jobs=2", f"hydra.sweep.dir={sweep_dir}", *SMOKE_SWEEP],
        cwd=project, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]


def sweep_report(project: Path, out: str) -> None:
    result = subprocess.run(
        [KINODYN, "sweep-report", "colormap", "--param", "encode.colormap",
         "--reference", "seismic", "--out", out, "--sweep", *SMOKE_SWEEP],
        cwd=project, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]


@pytest.mark.slow
def test_a_two_value_sweep_gives_the_report_and_its_repeat_trains_nothing(smoke_copy,
                                                                           tmp_path):
    from pipeline_copy import ran_stages

    project = smoke_copy  # the committed smoke baseline (conftest.smoke_baseline), a copy
    multirun(project, tmp_path / "first")
    # the report outside the workspace: `dvc exp run` takes the workspace's uncommitted files
    # into its experiments, so a report written into the clone's reports/sweeps/ (committed
    # there: the real sweeps') would change the repeated sweep's trees
    sweeps = tmp_path / "sweeps"
    sweep_report(project, str(sweeps))
    metrics = json.loads((sweeps / "colormap.json").read_text())
    assert metrics["values"] == ["seismic", "viridis"] and metrics["model"] == "p"
    for value in ("seismic", "viridis"):
        for k in (0, 1):
            entry = metrics["per_value"][value][f"test_f1_{k}"]
            low, high = entry["ci95"]
            assert 0.0 <= low <= entry["mean"] <= high <= 1.0
    assert metrics["per_value"]["viridis"]["difference"]["pairing"] == "samples"
    assert metrics["per_value"]["seismic"]["class_balance"] == metrics["per_value"][
        "viridis"]["class_balance"]
    text = (sweeps / "colormap.md").read_text()
    assert "| seismic (reference) |" in text and "| viridis |" in text
    for figure in ("colormap_f1.png", "colormap_utilisation.png", "colormap_samples.png"):
        assert (sweeps / "figures" / figure).stat().st_size > 1000
    # the same experiments give the same bytes
    first = {p.relative_to(sweeps): p.read_bytes() for p in sweeps.rglob("*") if p.is_file()}
    sweep_report(project, str(sweeps))
    assert {p.relative_to(sweeps): p.read_bytes() for p in sweeps.rglob("*")
            if p.is_file()} == first
    # the same sweep again: every stage but aggregate restored from the run-cache (DVC keeps
    # no stage with git-tracked outputs there, and the report's are), the same trees committed
    trees = {name: tree(project, name) for name in experiment_names(project)}
    multirun(project, tmp_path / "second")
    logs = sorted((tmp_path / "second").glob("*/sweep.log"))
    assert len(logs) == 2
    for log in logs:
        text = log.read_text()
        assert "exists on this commit: running it again" in text, text
        assert ran_stages(text) == {"aggregate"}, text
        assert "Stage 'train' is cached - skipping run, checking out outputs" in text, text
    assert sorted(trees) == sorted(experiment_name(job) for job in sweep_jobs(SMOKE_SWEEP))
    assert {name: tree(project, name) for name in experiment_names(project)} == trees


def experiment_names(project: Path) -> list[str]:
    return subprocess.run(["dvc", "exp", "list", "--name-only"], cwd=project,
                          capture_output=True, text=True, check=True).stdout.split()


def tree(project: Path, name: str) -> str:
    """The git tree of experiment ``name`` of the current commit."""
    ref = experiment_ref(project, name)
    assert ref is not None, name
    return git(project, "rev-parse", f"{ref}^{{tree}}")
