"""Table I's baselines in the report: persistence and the block-summary model
(:mod:`kinodyn.learn.baselines`) on each split the models were tested on, their test F1 with
its trial-level interval, every model's F1 minus each baseline's with its paired interval, and
the verdict in plain words, computed from those intervals.

A model *beats* a baseline when its seed-mean test F1 is higher on at least one class by a
paired 95 % interval that excludes 0 and lower on none; it *falls below* it when the reverse
holds; it is *level* with it when no interval excludes 0; anything else is *mixed*. Each model
is compared on its own test samples (the ConvLSTM has none for the first two blocks of a
trial), the baseline's predictions of those same samples, resampled with the same trials and
seeds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from kinodyn.data.scaling import scalers_from_json
from kinodyn.data.splits import side_blocks
from kinodyn.learn.baselines import (
    BaselinePrediction,
    RowsF1,
    SplitBaselines,
    rows_summary_f1,
    split_baselines,
)
from kinodyn.names.architectures import model_title
from kinodyn.pipeline.params import Params
from kinodyn.report.intervals import (
    LEVEL,
    baseline_difference_record,
    baseline_f1,
    baseline_resampled,
    format_interval,
)
from kinodyn.report.markdown import markdown_table
from kinodyn.report.runs import RunResult
from kinodyn.report.uncertainty import Resampling, interval

#: How the report names each baseline.
BASELINE_TITLES: dict[str, str] = {"persistence": "persistence",
                                   "block_summaries": "block summaries (boosted trees)",
                                   "hidden_state": "hidden-state oracle (SIMULATED)"}
#: What each baseline is, in the report's words.
BASELINE_TEXT: dict[str, str] = {
    "persistence": "each sample predicted as the state of its own block, which the model sees "
                   "in its image",
    "block_summaries": "boosted trees on five summaries per feature of the scaled block (mean, "
                       "standard deviation, minimum, maximum, change), no image",
    "hidden_state": "the same trees on what only the simulator knows at the block's end (the "
                    "box stuck or sliding and how fast, the contact force against the force "
                    "that would break it away and its rise), on the plan (the commanded "
                    "velocity now, over the H blocks ahead and at the label's row) and on the "
                    "controller's clock (how long the label's block lasts): how far the labels "
                    "can be foreseen at all",
}


def report_baselines(params: Params, rows: pd.DataFrame, splits: dict[str, Any],
                     scalers: dict[str, Any], labels: pd.DataFrame, names: list[str],
                     state: dict[str, np.ndarray] | None = None) -> dict[str, SplitBaselines]:
    """The baselines of each split in ``names``, from ingest's rows, splits.json, the scale
    stage's scalers and the label stage's labels table; with the simulator's hidden-state
    table ``state`` (:func:`kinodyn.report.contact.simulated_state`) the oracle too."""
    layout, label = params.dataset.layout, params.label
    return {split: split_baselines(
        split, side_blocks(rows, splits[split], params.encode.block_size, layout),
        labels[labels["split"] == split], scalers_from_json(scalers[split])[0],
        layout.row(label.feature), label.threshold, state) for split in names}


#: The rows a classifier of the lateral axes reads (the pushing axis is y).
LATERAL_ROWS: tuple[str, ...] = ("p_x", "p_z", "F_x", "F_z")


def lateral_f1(params: Params, rows: pd.DataFrame, splits: dict[str, Any],
               scalers: dict[str, Any], labels: pd.DataFrame,
               split: str) -> RowsF1 | None:
    """The block-summary trees' F1 C=1 on :data:`LATERAL_ROWS` alone and its chance level
    (:func:`kinodyn.learn.baselines.rows_summary_f1`) on ``split``; None where the dataset's
    layout lacks one of the rows."""
    layout = params.dataset.layout
    if not set(LATERAL_ROWS) <= set(layout.names):
        return None
    blocks = side_blocks(rows, splits[split], params.encode.block_size, layout)
    samples = labels[labels["split"] == split]
    return rows_summary_f1(blocks["train"], samples[samples["side"] == "train"], blocks["test"],
                           samples[samples["side"] == "test"],
                           scalers_from_json(scalers[split])[0],
                           tuple(layout.row(name) for name in LATERAL_ROWS))


def on_samples(baseline: BaselinePrediction, trial: np.ndarray,
               block: np.ndarray) -> BaselinePrediction:
    """The baseline's predictions of the samples ``(trial, block)`` ``(N,)``, in that order
    (each must be one of the baseline's)."""
    index = pd.MultiIndex.from_arrays([baseline.trial, baseline.block])
    rows = index.get_indexer(pd.MultiIndex.from_arrays([trial, block]))
    if (rows < 0).any():
        raise ValueError(f"{baseline.name}: {int((rows < 0).sum())} samples it has no "
                         "prediction of")
    return BaselinePrediction(baseline.name, baseline.trial[rows], baseline.block[rows],
                              baseline.label[rows], baseline.predicted[rows])


def standing(record: dict[str, Any]) -> str:
    """``beats``, ``falls below``, ``level with`` or ``mixed against``: a model's standing
    against a baseline from its per-class difference records (see the module docstring)."""
    signs = [np.sign(record[f"test_f1_{k}"]["difference"]) if
             record[f"test_f1_{k}"]["excludes_zero"] else 0.0 for k in (0, 1)]
    above, below = any(s > 0 for s in signs), any(s < 0 for s in signs)
    if above and not below:
        return "beats"
    if below and not above:
        return "falls below"
    return "mixed against" if above else "level with"


@dataclass(frozen=True)
class BaselineNumbers:
    """The baselines' table, the models-minus-baselines table and the metrics
    (``baselines.*``: per split and baseline the test F1 and its interval, per model and
    baseline the paired differences and the standing)."""

    table: pd.DataFrame
    versus: pd.DataFrame
    metrics: dict[str, Any]


def baseline_numbers(baselines: dict[str, SplitBaselines],
                     model_runs: dict[str, list[RunResult]], samples: dict[str, Resampling],
                     score_metrics: dict[str, Any]) -> BaselineNumbers:
    """The baselines' rows beside Table I (its splits in the order its models first name them)
    and each model against them (``samples``: Table I's resamplings per split;
    ``score_metrics``: Table I's metrics, for the models' seed means)."""
    rows, split_metrics = [], {}
    order = [r[0].spec.split for r in model_runs.values()] + list(baselines)
    for split in dict.fromkeys(s for s in order if s in baselines):
        for name, prediction in baselines[split].by_name.items():
            point = baseline_f1([prediction])[0]
            bounds = interval(baseline_resampled([prediction], samples[split]), LEVEL)
            entry: dict[str, Any] = {"test_samples": int(len(prediction.label))}
            row: dict[str, Any] = {"baseline": BASELINE_TITLES[name], "split": split}
            for k in (0, 1):
                ci = [float(bounds[0, k]), float(bounds[1, k])]
                entry[f"test_f1_{k}"] = {"value": float(point[k]), "ci95": ci}
                row[f"test F1 C={k}"] = f"{point[k]:.2f} {format_interval(ci)}"
            row["test samples"] = entry["test_samples"]
            rows.append(row)
            split_metrics.setdefault(split, {})[name] = entry
    versus_rows, versus_metrics = [], {}
    for model, runs in model_runs.items():
        split = runs[0].spec.split
        if split not in baselines:
            continue
        side = runs[0].sides["test"]
        means = [score_metrics[model][f"test_f1_{k}"]["mean"] for k in (0, 1)]
        for name, prediction in baselines[split].by_name.items():
            record = baseline_difference_record(
                runs, [on_samples(prediction, side.trial, side.block)], samples[split], means)
            record["standing"] = standing(record)
            versus_metrics.setdefault(model, {})[name] = record
            row = {"model": model_title(model), "baseline": BASELINE_TITLES[name],
                   "split": split}
            for k in (0, 1):
                entry = record[f"test_f1_{k}"]
                mark = " *" if entry["excludes_zero"] else ""
                row[f"test F1 C={k}, model − baseline"] = (
                    f"{entry['difference']:+.3f} {format_interval(entry['ci95'], 3)}{mark}")
            row["standing"] = record["standing"]
            versus_rows.append(row)
    return BaselineNumbers(pd.DataFrame(rows), pd.DataFrame(versus_rows),
                           {"splits": split_metrics, "versus": versus_metrics})


def verdict_lines(numbers: BaselineNumbers, titles: dict[str, str]) -> list[str]:
    """The summary's plain words: per baseline, which models beat it (and on which class),
    fall below it, are level or mixed against it (``titles``: model key to its title, in
    Table I's order)."""
    lines = []
    for name in BASELINE_TITLES:
        groups: dict[tuple[str, str], list[str]] = {}
        for model, title in titles.items():
            record = numbers.metrics["versus"].get(model, {}).get(name)
            if record is not None:
                kind = record["standing"]
                groups.setdefault((kind, _classes(record, kind)), []).append(title)
        if not groups:
            continue
        parts = [f"{_listed(names)} {_verb(kind, len(names))}{' ' + where if where else ''}"
                 for kind in ("beats", "falls below", "level with", "mixed against")
                 for (found, where), names in groups.items() if found == kind]
        # the oracle is a ceiling: the question is whether a model reaches it
        verb, reached = (("reach", ("beats", "level with")) if name == "hidden_state" else
                         ("beat", ("beats",)))
        answer = "Yes" if any(kind in reached for kind, _ in groups) else "No"
        article = "the " if name == "hidden_state" else ""
        lines.append(f"**Does any model {verb} {article}{BASELINE_TITLES[name]}?** {answer}: "
                     + "; ".join(parts) + f". ({BASELINE_TITLES[name].capitalize()}: "
                     f"{BASELINE_TEXT[name]}.)\n")
    return lines


def _classes(record: dict[str, Any], kind: str) -> str:
    """``on C=0``, ``on C=1`` or ``on both classes``: where a model that beats (or falls below)
    a baseline does so; empty for the other standings."""
    if kind not in ("beats", "falls below"):
        return ""
    found = [k for k in (0, 1) if record[f"test_f1_{k}"]["excludes_zero"]]
    return "on both classes" if len(found) == 2 else f"on C={found[0]}"


def _verb(standing_name: str, count: int) -> str:
    """The verb phrase of a standing, ``it`` the baseline."""
    plural = count > 1
    return {"beats": "beat it" if plural else "beats it",
            "falls below": "fall below it" if plural else "falls below it",
            "level with": "are level with it" if plural else "is level with it",
            "mixed against": (f"{'are' if plural else 'is'} above it on one class and below it "
                              "on the other")}[standing_name]


def _listed(names: list[str]) -> str:
    """``A``, ``A and B``, ``A, B and C``."""
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


def baseline_section(numbers: BaselineNumbers, resamples: int) -> list[str]:
    """The report's section after Table I: the baselines' scores and every model against
    them."""
    if numbers.table.empty:
        return []
    present = dict.fromkeys(name for split in numbers.metrics["splits"].values()
                            for name in split)
    floors = [name for name in present if name != "hidden_state"]
    ceiling = ("" if "hidden_state" not in present else
               f". What no image model can be expected to beat: **"
               f"{BASELINE_TITLES['hidden_state']}**, {BASELINE_TEXT['hidden_state']}")
    return ["\n## Baselines beside Table I\n",
            "What a model must beat before its score says it learned anything: "
            + "; ".join(f"**{BASELINE_TITLES[n]}**, {BASELINE_TEXT[n]}" for n in floors)
            + ceiling + f". {'Each predicts' if ceiling else 'Both predict'} the models' test "
            "samples (one per labelled block) of the same split; "
            f"{'none' if ceiling else 'neither'} has a seed. Test F1 with its trial-level 95 % "
            f"interval ({resamples} resamples, as Table I):\n",
            markdown_table(numbers.table),
            "\nEach model minus each baseline, on the model's own test samples: its seed-mean "
            "test F1 minus the baseline's, with the paired trial-level 95 % interval (the same "
            "resampled trials and seeds for both); * marks an interval that excludes 0. A "
            "model *beats* a baseline when it is above it on at least one class and below on "
            "none.\n",
            markdown_table(numbers.versus)]

