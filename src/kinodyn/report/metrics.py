"""The report's numbers: every run's results, Table I, feature utilisation, transition, model
comparison and the trust study's metrics, computed without writing anything
(:func:`report_metrics`); :mod:`kinodyn.report.aggregate` draws and writes them.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from kinodyn.errors import ConfigError
from kinodyn.evaluation import (
    OUTCOMES,
    above_threshold_counts,
    confusion_counts,
    empty_map_counts,
    f1_per_class,
    feature_utilisation,
    format_mean_std,
    main_feature,
    model_agreement,
    seed_summary,
    utilisation_distance,
)
from kinodyn.names.architectures import model_title
from kinodyn.names.features import FeatureLayout
from kinodyn.names.protocols import OPTIMISTIC
from kinodyn.pipeline.params import Params
from kinodyn.pipeline.provenance import compact_provenance
from kinodyn.report.baselines import BaselineNumbers, baseline_numbers
from kinodyn.report.figures import (
    TransitionRow,
)
from kinodyn.report.intervals import (
    agreement_intervals,
    aligned,
    f1_differences,
    f1_intervals,
    format_interval,
    resamplings,
    utilisation_intervals,
)
from kinodyn.report.runs import SIDES, RunResult, by_model
from kinodyn.report.trust_seeds import trust_metrics
from kinodyn.report.uncertainty import Resampling

if TYPE_CHECKING:
    from kinodyn.learn.baselines import SplitBaselines


def score_table(runs: list[RunResult], paper_f1: dict[str, dict[str, tuple[float, float]]],
                ) -> tuple[pd.DataFrame, dict]:
    """Table I: per model, train and test F1 per class, seed mean ± std, the paper's beside.

    Returns the Markdown-ready frame and the metrics (per model: mean, std and per-seed values).
    """
    rows, metrics = [], {}
    for model, model_runs in by_model(runs).items():
        entry: dict[str, Any] = {"seeds": [r.spec.seed for r in model_runs]}
        row: dict[str, Any] = {"model": model_title(model), "split": model_runs[0].spec.split,
                               "seeds": len(model_runs)}
        for side in SIDES:
            per_seed = [f1_per_class(r.sides[side].label, r.sides[side].predicted)
                        for r in model_runs]
            for klass in (0, 1):
                values = [scores[klass] for scores in per_seed]
                mean, std = seed_summary(values)
                entry[f"{side}_f1_{klass}"] = {"mean": mean, "std": std, "per_seed": values}
                paper = paper_f1.get(model, {}).get(side)
                cell = format_mean_std(mean, std)
                row[f"{side} F1 C={klass}"] = cell + (f" ({paper[klass]:.2f})" if paper else "")
        counts = [confusion_counts(r.sides["test"].label, r.sides["test"].predicted)
                  for r in model_runs]
        entry["test_confusion_per_seed"] = counts
        row["test TP/TN/FP/FN (seed mean)"] = " / ".join(
            f"{np.mean([c[o] for c in counts]):.0f}" for o in OUTCOMES)
        entry["test_samples"] = int(len(model_runs[0].sides["test"].label))
        row["test samples"] = entry["test_samples"]
        rows.append(row)
        metrics[model] = entry
    return pd.DataFrame(rows), metrics


def utilisation_of(
    runs: list[RunResult], side: str, layout: FeatureLayout
) -> tuple[pd.DataFrame, dict[str, int]]:
    """Seed-mean share of samples per outcome whose main feature is each row; mean totals."""
    frames = [feature_utilisation(r.sides[side].maps, r.sides[side].label,
                                  r.sides[side].predicted, layout.block_names) for r in runs]
    merged = frames[0][["outcome", "feature"]].copy()
    merged["share"] = np.mean([f["share"].to_numpy() for f in frames], axis=0)
    merged["share_std"] = (np.std([f["share"].to_numpy() for f in frames], axis=0, ddof=1)
                           if len(frames) > 1 else 0.0)
    merged["count"] = np.mean([f["count"].to_numpy() for f in frames], axis=0)
    counts = [confusion_counts(r.sides[side].label, r.sides[side].predicted) for r in runs]
    totals = {o: int(round(float(np.mean([c[o] for c in counts])))) for o in OUTCOMES}
    return merged, totals


def empty_map_table(model_runs: dict[str, list[RunResult]], side: str) -> pd.DataFrame:
    """Seed-mean percentage of each outcome's samples whose map has no positive cell."""
    rows = []
    for model, runs in model_runs.items():
        row: dict[str, Any] = {"model": model_title(model)}
        for outcome in OUTCOMES:
            shares = []
            for run in runs:
                result = run.sides[side]
                total = confusion_counts(result.label, result.predicted)[outcome]
                empty = empty_map_counts(result.maps, result.label, result.predicted)[outcome]
                shares.append(100.0 * empty / total if total else 0.0)
            row[outcome] = float(np.mean(shares))
        rows.append(row)
    return pd.DataFrame(rows)


def main_feature_of(utilisation: pd.DataFrame, outcome: str) -> tuple[str, float]:
    """The feature row most often the main reason of ``outcome``'s samples (the first on a
    tie) and its share of them (0: no sample of the outcome has a main feature)."""
    part = utilisation[utilisation["outcome"] == outcome]
    best = part.loc[part["share"].idxmax()]
    return str(best["feature"]), float(best["share"])


def main_features_table(
    utilisations: dict[str, pd.DataFrame], layout: FeatureLayout,
    intervals: dict[str, dict[str, dict[str, list[float]]]] | None = None,
) -> pd.DataFrame:
    """Per model and outcome, the feature row most often the main reason, with its share (and
    its 95 % interval, ``intervals[model][outcome][feature]``, where given)."""
    symbols = layout.symbol_of
    rows = []
    for model, utilisation in utilisations.items():
        row: dict[str, Any] = {"model": model}
        for outcome in OUTCOMES:
            feature, share = main_feature_of(utilisation, outcome)
            bounds = (intervals or {}).get(model, {}).get(outcome, {}).get(feature)
            spread = f" [{bounds[0]:.0%}, {bounds[1]:.0%}]" if bounds else ""
            row[outcome] = (f"{symbols[feature]} ({share:.0%}{spread})" if share > 0
                            else "n/a")
        rows.append(row)
    return pd.DataFrame(rows)


def utilisation_metrics(utilisation: pd.DataFrame) -> dict[str, dict[str, float]]:
    return {o: {f: float(s) for f, s in zip(g["feature"], g["share"], strict=True)}
            for o, g in utilisation.groupby("outcome", sort=False)}


def above_threshold_table(
    runs: list[RunResult], threshold: float, layout: FeatureLayout
) -> pd.DataFrame:
    """Seed-mean count per outcome of samples with a cell above ``threshold`` in each row."""
    frames = [above_threshold_counts(r.sides["test"].maps, r.sides["test"].label,
                                     r.sides["test"].predicted, threshold, layout.block_names)
              for r in runs]
    merged = frames[0][["outcome", "feature"]].copy()
    merged["count"] = np.mean([f["count"].to_numpy() for f in frames], axis=0)
    table = merged.pivot(index="outcome", columns="feature", values="count")
    return table.loc[list(OUTCOMES), list(layout.block_names)].reset_index()


def comparison(model_runs: dict[str, list[RunResult]], compared: list[str],
               layout: FeatureLayout) -> dict[str, Any]:
    """Agreement of predictions and main features, and utilisation distances, between models.

    Seed i of one model against seed i of the other, on the test samples all compared models
    have, averaged over the seeds every compared model has; the agreement between two seeds of
    the same model (every pair of its seeds, averaged) is given as the baseline of what
    "agree" means.
    """
    n_seeds = min(len(model_runs[m]) for m in compared)
    frames = []
    for i in range(n_seeds):
        runs = {m: model_runs[m][i] for m in compared}
        rows = aligned(runs)
        frames.append(model_agreement(
            {model_title(m): runs[m].sides["test"].predicted[rows[m]] for m in compared},
            {model_title(m): main_feature(runs[m].sides["test"].maps[rows[m]])
             for m in compared}))
    agreement = frames[0][["model_a", "model_b"]].copy()
    for column in ("prediction_agreement", "main_feature_agreement"):
        agreement[column] = np.mean([f[column].to_numpy() for f in frames], axis=0)
    baseline = []
    for m in compared:
        runs = model_runs[m]
        if len(runs) > 1:
            same_class, same_feature = [], []
            for a, b in itertools.combinations(runs, 2):
                seed_rows = aligned({"a": a, "b": b})
                same_class.append(np.mean(a.sides["test"].predicted[seed_rows["a"]]
                                          == b.sides["test"].predicted[seed_rows["b"]]))
                same_feature.append(np.mean(main_feature(a.sides["test"].maps[seed_rows["a"]])
                                            == main_feature(b.sides["test"].maps[
                                                seed_rows["b"]])))
            baseline.append({
                "model": model_title(m),
                "seeds": ", ".join(str(r.spec.seed) for r in runs),
                "prediction_agreement": float(np.mean(same_class)),
                "main_feature_agreement": float(np.mean(same_feature)),
            })
    distances = []
    utilisations = {m: utilisation_of(model_runs[m], "test", layout)[0] for m in compared}
    for a, b in itertools.combinations(compared, 2):
        frame = utilisation_distance(utilisations[a], utilisations[b])
        frame.insert(0, "models", f"{model_title(a)} vs {model_title(b)}")
        distances.append(frame)
    distance = pd.concat(distances, ignore_index=True).pivot(
        index="models", columns="outcome", values="js_distance")[list(OUTCOMES)].reset_index()
    first = {m: model_runs[m][0] for m in compared}
    return {"n_samples": int(len(next(iter(aligned(first).values())))), "n_seeds": n_seeds,
            "agreement": agreement, "seed_baseline": pd.DataFrame(baseline),
            "distance": distance}


def defined_records(frame: pd.DataFrame) -> list[dict[str, Any]]:
    """``frame``'s rows as records, an undefined (NaN) value as ``None`` (JSON ``null``).

    A Jensen-Shannon distance is undefined for an outcome that one of the models never
    produces (no FP in any seed, say); JSON has no NaN, so the metrics say ``null`` there.
    """
    return [{key: None if isinstance(value, float) and math.isnan(value) else value
             for key, value in record.items()}
            for record in frame.to_dict(orient="records")]


def choose_transition(runs: dict[str, RunResult], offsets: list[int], trial: str | int,
                      block: str | int) -> tuple[str, int]:
    """The test trial and block b of the transition figure.

    ``auto`` picks, in trial order, the first block b whose label differs from b - 1's (0 -> 1)
    such that every run has a sample at each block b + offset.
    """
    available = None
    for run in runs.values():
        keys = set(zip(run.sides["test"].trial.tolist(), run.sides["test"].block.tolist(),
                       strict=True))
        available = keys if available is None else available & keys
    assert available is not None
    reference = next(iter(runs.values())).sides["test"]
    labels = dict(zip(zip(reference.trial.tolist(), reference.block.tolist(), strict=True),
                      reference.label.tolist(), strict=True))
    candidates = sorted(available) if trial == "auto" else sorted(
        k for k in available if k[0] == trial)
    for t, b in candidates:
        if block != "auto" and b != int(block):
            continue
        if all((t, b + o) in available for o in offsets) and (t, b - 1) in labels and (
                block != "auto" or (labels[(t, b - 1)] == 0 and labels[(t, b)] == 1)):
            return t, b
    raise ConfigError(f"aggregate.transition: no transition at trial={trial} block={block} "
                      f"that every compared model covers at offsets {offsets}")


def transition_rows(runs: dict[str, RunResult], visual: np.ndarray, trial: str, block: int,
                    offsets: list[int]) -> list[TransitionRow]:
    """Figure rows: for each model, its visual images, maps, predictions at b + offsets.

    ``visual`` ``(B, 3, L, M)`` is the test side's visual images of the split (by image index).
    """
    rows = []
    for model, run in runs.items():
        side = run.sides["test"]
        position = {(t, b): i for i, (t, b) in enumerate(
            zip(side.trial.tolist(), side.block.tolist(), strict=True))}
        picks = [position[(trial, block + o)] for o in offsets]
        rows.append(TransitionRow(model=model_title(model),
                                  visual=visual[side.image_index[picks]],
                                  maps=side.maps[picks], predictions=side.predicted[picks],
                                  labels=side.label[picks]))
    return rows


def _with_f1_intervals(table: pd.DataFrame, score_metrics: dict[str, Any],
                       model_runs: dict[str, list[RunResult]],
                       samples: dict[str, Any]) -> pd.DataFrame:
    """Table I with a trial-level 95 % interval column per class beside the test F1, and the
    intervals in the metrics (``scores.<model>.test_f1_<k>.ci95``)."""
    cells: dict[int, list[str]] = {0: [], 1: []}
    for model, runs in model_runs.items():
        for klass, bounds in enumerate(f1_intervals(runs, samples[runs[0].spec.split])):
            score_metrics[model][f"test_f1_{klass}"]["ci95"] = bounds
            cells[klass].append(format_interval(bounds))
    table = table.copy()
    position = list(table.columns).index("test F1 C=1") + 1
    for klass in (1, 0):
        table.insert(position, f"test F1 C={klass} 95 % CI", cells[klass])
    return table


@dataclass(frozen=True)
class ReportNumbers:
    """What the report shows, computed once: the metrics JSON (``metrics``) and the tables and
    choices the Markdown and figures are drawn from. ``utilisation[model][side]`` is
    :func:`utilisation_of` (frame, totals); ``samples`` Table I's resamplings per split."""

    model_runs: dict[str, list[RunResult]]
    layout: FeatureLayout
    table: pd.DataFrame
    utilisation: dict[str, dict[str, tuple[pd.DataFrame, dict[str, int]]]]
    compared: list[str]
    heldout: list[str]
    empty: pd.DataFrame | None
    transition: tuple[Any, Any] | None
    comparison: dict[str, Any] | None
    metrics: dict[str, Any]
    resamples: int
    baselines: BaselineNumbers | None = None
    samples: dict[str, Resampling] | None = None


def report_metrics(
    runs: list[RunResult], params: Params, trust: dict[str, Any] | None = None,
    provenance: dict[str, Any] | None = None,
    baselines: dict[str, SplitBaselines] | None = None,
) -> ReportNumbers:
    """Every number of the report (and its metrics JSON), without writing a file;
    ``baselines`` (:func:`kinodyn.report.baselines.report_baselines`) adds their rows and
    ``baselines.*``."""
    settings = params.aggregate
    assert settings is not None  # the aggregate stage's params (dvc.yaml)
    model_runs = by_model(runs)
    layout = params.dataset.layout
    table, score_metrics = score_table(runs, settings.paper_f1)
    samples = resamplings(model_runs, settings.bootstrap.resamples, settings.bootstrap.seed)
    table = _with_f1_intervals(table, score_metrics, model_runs, samples)
    metrics: dict[str, Any] = {"scores": score_metrics}
    versus = None
    if baselines:
        versus = baseline_numbers(baselines, model_runs, samples, score_metrics)
        metrics["baselines"] = versus.metrics
    if params.train is not None and params.train.selection in OPTIMISTIC:
        metrics["OPTIMISTIC"] = ("the test set chose each run's epoch (train.selection: "
                                 "test); every test number is optimistic")
    utilisation = {m: {side: utilisation_of(model_runs[m], side, layout) for side in SIDES}
                   for m in model_runs}
    metrics["utilisation"] = {m: {"test": utilisation_metrics(utilisation[m]["test"][0]),
                                  "test_ci95": utilisation_intervals(
                                      model_runs[m], layout, samples[model_runs[m][0].spec.split]),
                                  "train": utilisation_metrics(utilisation[m]["train"][0]),
                                  "test_totals": utilisation[m]["test"][1]}
                              for m in model_runs}
    compared = [m for m in settings.compared if m in model_runs]
    empty = transition = result = None
    if compared:
        empty = empty_map_table(model_runs, "test")
        metrics["empty_maps_percent"] = {r["model"]: {o: r[o] for o in OUTCOMES}
                                         for r in empty.to_dict(orient="records")}
        chosen = settings.transition
        transition = choose_transition({m: model_runs[m][0] for m in compared},
                                       list(chosen.offsets), chosen.trial, chosen.block)
        metrics["transition"] = {"trial": transition[0], "block": int(transition[1])}
    if len(compared) >= 2:
        result = comparison(model_runs, compared, layout)
        pairs = list(itertools.combinations(compared, 2))
        seeds = [{m: model_runs[m][i] for m in compared} for i in range(result["n_seeds"])]
        result["agreement_ci95"] = agreement_intervals(
            seeds, pairs, samples[model_runs[compared[0]][0].spec.split])
        means = {m: (score_metrics[m]["test_f1_0"]["mean"], score_metrics[m]["test_f1_1"]["mean"])
                 for m in compared}
        result["f1_difference"] = f1_differences(model_runs, pairs, samples, means)
        metrics["comparison"] = {
            "agreement": result["agreement"].to_dict(orient="records"),
            "agreement_ci95": result["agreement_ci95"],
            "f1_difference": result["f1_difference"],
            "seed_baseline": result["seed_baseline"].to_dict(orient="records"),
            "distance": defined_records(result["distance"])}
    if trust is not None and trust.get("models"):
        metrics["trust"] = trust_metrics(trust, model_runs, samples)
    if provenance is not None:
        metrics["provenance"] = compact_provenance(provenance)
    heldout = [m for m in settings.heldout if m in model_runs]
    return ReportNumbers(model_runs, layout, table, utilisation, compared, heldout, empty,
                         transition, result, metrics, settings.bootstrap.resamples, versus,
                         samples)
