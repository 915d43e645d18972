"""Aggregation of every run into Table I, feature utilisation, transitions, model comparison and
leave-one-object-out results: the numbers (metrics JSON) and the Markdown report.
"""

from __future__ import annotations

import itertools
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from kinodyn.data.features import PAPER_FEATURES, FeatureLayout, layout_from_params
from kinodyn.explain.maps import display_maps
from kinodyn.learn.experiment import RunSpec, run_specs
from kinodyn.learn.registry import model_title
from kinodyn.pipeline.artifacts import read_npz, write_text
from kinodyn.pipeline.provenance import compact_provenance
from kinodyn.report.evaluation import (
    OUTCOME_CONVENTION,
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
from kinodyn.report.figures import (
    TransitionRow,
    plot_training_curves,
    plot_transition,
    plot_utilisation_grid,
)
from kinodyn.report.markdown import figure_link, markdown_table

logger = logging.getLogger(__name__)

SIDES = ("train", "test")


@dataclass(frozen=True)
class SideResult:
    """One side of one run: labels, predictions ``(N,)``, display maps ``(N, L, M)``."""

    label: np.ndarray
    predicted: np.ndarray
    maps: np.ndarray
    trial: np.ndarray
    block: np.ndarray
    image_index: np.ndarray


@dataclass(frozen=True)
class RunResult:
    spec: RunSpec
    sides: dict[str, SideResult]


def load_run(
    spec: RunSpec, explanations: dict[str, np.ndarray], size: tuple[int, int]
) -> RunResult:
    """Display maps and predictions of a run from its gradcam arrays."""
    sides = {}
    for side in SIDES:
        sides[side] = SideResult(
            label=explanations[f"{side}_label"], predicted=explanations[f"{side}_predicted"],
            maps=display_maps(explanations[f"{side}_raw_map"], size),
            trial=explanations[f"{side}_trial"], block=explanations[f"{side}_block"],
            image_index=explanations[f"{side}_image_index"])
    return RunResult(spec, sides)


def load_inputs(
    params: dict[str, Any], images: Path, explanations: Path, curves: Path,
) -> tuple[list[RunResult], dict[str, np.ndarray], dict[str, list[dict[str, Any]]]]:
    """What the report reads: every run (:func:`load_run`), each split's test visual images and
    each run's per-epoch curve records (keyed by run name)."""
    specs = run_specs(params)
    size = (len(layout_from_params(params["dataset"]["features"])),
            int(params["encode"]["block_size"]))
    runs = [load_run(spec, read_npz(spec.run.explanation(explanations)), size)
            for spec in specs]
    visual = {split: read_npz(images / f"{split}.npz")["test_visual"]
              for split in sorted({spec.split for spec in specs})}
    histories = {spec.run_id: pd.read_csv(spec.run.curve(curves), sep="\t")
                 .to_dict(orient="records") for spec in specs}
    return runs, visual, histories


def by_model(runs: list[RunResult]) -> dict[str, list[RunResult]]:
    grouped: dict[str, list[RunResult]] = {}
    for run in runs:
        grouped.setdefault(run.spec.model, []).append(run)
    return grouped


def score_table(runs: list[RunResult], paper_f1: dict[str, Any]) -> tuple[pd.DataFrame, dict]:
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
    runs: list[RunResult], side: str, layout: FeatureLayout = PAPER_FEATURES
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


def main_features_table(
    utilisations: dict[str, pd.DataFrame], layout: FeatureLayout = PAPER_FEATURES
) -> pd.DataFrame:
    """Per model and outcome, the feature row most often the main reason, with its share."""
    symbols = layout.symbol_of
    rows = []
    for model, utilisation in utilisations.items():
        row: dict[str, Any] = {"model": model}
        for outcome in OUTCOMES:
            part = utilisation[utilisation["outcome"] == outcome]
            best = part.loc[part["share"].idxmax()]
            row[outcome] = (f"{symbols[best['feature']]} ({best['share']:.0%})"
                            if best["share"] > 0 else "n/a")
        rows.append(row)
    return pd.DataFrame(rows)


def utilisation_metrics(utilisation: pd.DataFrame) -> dict[str, dict[str, float]]:
    return {o: {f: float(s) for f, s in zip(g["feature"], g["share"], strict=True)}
            for o, g in utilisation.groupby("outcome", sort=False)}


def above_threshold_table(
    runs: list[RunResult], threshold: float, layout: FeatureLayout = PAPER_FEATURES
) -> pd.DataFrame:
    """Seed-mean count per outcome of samples with a cell above ``threshold`` in each row."""
    frames = [above_threshold_counts(r.sides["test"].maps, r.sides["test"].label,
                                     r.sides["test"].predicted, threshold, layout.block_names)
              for r in runs]
    merged = frames[0][["outcome", "feature"]].copy()
    merged["count"] = np.mean([f["count"].to_numpy() for f in frames], axis=0)
    table = merged.pivot(index="outcome", columns="feature", values="count")
    return table.loc[list(OUTCOMES), list(layout.block_names)].reset_index()


def aligned(runs: dict[str, RunResult], side: str = "test") -> dict[str, np.ndarray]:
    """Row positions of the (trial, block) samples that every run has, in a common order."""
    keys = {name: pd.MultiIndex.from_arrays([r.sides[side].trial, r.sides[side].block])
            for name, r in runs.items()}
    common = None
    for index in keys.values():
        common = index if common is None else common.intersection(index)
    assert common is not None
    common = common.sort_values()
    return {name: index.get_indexer(common) for name, index in keys.items()}


def comparison(model_runs: dict[str, list[RunResult]], compared: list[str],
               layout: FeatureLayout = PAPER_FEATURES) -> dict[str, Any]:
    """Agreement of predictions and main features, and utilisation distances, between models.

    Uses each model's first seed on the test samples all compared models have; the agreement
    between two seeds of the same model is given as the baseline of what "agree" means.
    """
    first = {m: model_runs[m][0] for m in compared}
    rows = aligned(first)
    predictions = {model_title(m): first[m].sides["test"].predicted[rows[m]] for m in compared}
    features = {model_title(m): main_feature(first[m].sides["test"].maps[rows[m]])
                for m in compared}
    agreement = model_agreement(predictions, features)
    baseline = []
    for m in compared:
        if len(model_runs[m]) > 1:
            pair = {"a": model_runs[m][0], "b": model_runs[m][1]}
            seed_rows = aligned(pair)
            baseline.append({
                "model": model_title(m),
                "seeds": f"{pair['a'].spec.seed} vs {pair['b'].spec.seed}",
                "prediction_agreement": float(np.mean(
                    pair["a"].sides["test"].predicted[seed_rows["a"]]
                    == pair["b"].sides["test"].predicted[seed_rows["b"]])),
                "main_feature_agreement": float(np.mean(
                    main_feature(pair["a"].sides["test"].maps[seed_rows["a"]])
                    == main_feature(pair["b"].sides["test"].maps[seed_rows["b"]]))),
            })
    distances = []
    utilisations = {m: utilisation_of(model_runs[m], "test", layout)[0] for m in compared}
    for a, b in itertools.combinations(compared, 2):
        frame = utilisation_distance(utilisations[a], utilisations[b])
        frame.insert(0, "models", f"{model_title(a)} vs {model_title(b)}")
        distances.append(frame)
    distance = pd.concat(distances, ignore_index=True).pivot(
        index="models", columns="outcome", values="js_distance")[list(OUTCOMES)].reset_index()
    return {"n_samples": int(len(next(iter(rows.values())))), "agreement": agreement,
            "seed_baseline": pd.DataFrame(baseline), "distance": distance}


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
    raise ValueError(f"no transition at trial={trial} block={block} that every model covers")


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


def write_report(
    runs: list[RunResult],
    params: dict[str, Any],
    visual_by_split: dict[str, np.ndarray],
    curves: dict[str, list[dict[str, Any]]],
    out_dir: Path,
    trust: dict[str, Any] | None = None,
    provenance: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Write ``report.md`` and its figures under ``out_dir``; return the metrics.

    ``curves`` maps run id to its per-epoch records (the train stage's TSV rows);
    ``trust`` is the trust stage's study (:mod:`kinodyn.explain.study`), reported when given;
    ``provenance`` (:func:`kinodyn.provenance.stable_provenance`) closes the report.
    """
    settings = params["aggregate"]
    figures = out_dir / "figures"
    model_runs = by_model(runs)
    dataset = params["dataset"]["name"]
    layout = layout_from_params(params["dataset"]["features"])
    label_symbol = layout.features[layout.row(params["label"]["feature"])].symbol
    lines: list[str] = []
    add = lines.append
    table, score_metrics = score_table(runs, settings.get("paper_f1", {}))
    metrics: dict[str, Any] = {"scores": score_metrics}
    seeds = params["train"]["seeds"]
    selection = params["train"]["selection"]
    simulated = bool(params["dataset"].get("simulated", False))
    kind = "SIMULATED" if simulated else "real"
    add(f"# Kinodynamic images: results on the {kind} {dataset} data\n")
    if simulated:
        add("> **Simulated data.** Every number and figure below comes from trials written by "
            "`kinodyn.data.simulator` (stage simulate), not from a robot. They show what the "
            "pipeline finds on a known physics; they are not a reproduction of the paper's "
            "pushing results.\n")
    add(f"Generated by `dvc repro` (stage aggregate) from {len(runs)} trained runs: "
        f"{len(model_runs)} models x {len(seeds)} seeds ({', '.join(map(str, seeds))}). "
        f"Block length M = {params['encode']['block_size']}, colormap "
        f"`{params['encode']['colormap']}`, {len(layout)} features "
        f"({', '.join(layout.symbols)}), label C = 1 when |{label_symbol}| <= "
        f"{params['label']['threshold']} at the last row of the block H ahead, "
        f"H = {params['label']['horizon']} (random split) and "
        f"{params['label']['heldout_horizon']} (held-out objects).\n")
    if selection == "validation":
        add(f"**Model selection.** Each run keeps the epoch of best macro-F1 on validation trials "
            f"({params['train']['validation_fraction']:.0%} of the training trials, drawn per "
            "seed); the test trials choose nothing. The authors kept the epoch of best *test* "
            "F1, so their numbers are optimistic.\n")
    else:
        add("**Model selection.** Each run keeps its last epoch; the test trials choose "
            "nothing.\n")
    if "clstm" in model_runs:
        add("**EventNetCLSTM differs from the published model.** The released loader fed the "
            "same image three times; here the ConvLSTM sees the three consecutive blocks k-2, "
            "k-1, k of one trial, so the samples of each test trial's first two blocks are "
            "left out.\n")
    mixed = [m for m in model_runs if model_runs[m][0].spec.precision != "float32"]
    if mixed:
        add("**Precision.** " + ", ".join(model_title(m) for m in mixed) + " trained its steps "
            "under bfloat16 autocast (mixed precision: float32 weights and optimiser state); "
            "validation, test predictions and Grad-CAM are float32. The other models are "
            "float32 throughout.\n")
    add(f"**Outcomes.** {OUTCOME_CONVENTION}\n")

    add("## Table I: F1 scores\n")
    add("Seed mean ± standard deviation; the paper's value in parentheses.\n")
    add(markdown_table(table))
    for model in model_runs:
        histories = {r.spec.run_id: curves[r.spec.run_id] for r in model_runs[model]
                     if r.spec.run_id in curves}
        if histories:
            selected = {r: next(int(e["epoch"]) for e in h if e["selected"])
                        for r, h in histories.items()}
            plot_training_curves(histories, figures / f"training_{model}.png", selected)
    add("\nTraining curves (train loss, validation macro-F1; the star marks the kept epoch): "
        + ", ".join(f"[{model_title(m)}](figures/training_{m}.png)" for m in model_runs)
        + ".\n")

    add("\n## Feature utilisation on the test set (Fig. 5)\n")
    add("Share of the samples of each outcome whose Grad-CAM maximum lies in each feature row "
        f"(seed mean). Maps: ReLU of the signed Grad-CAM, upsampled to {len(layout)} x M, "
        "averaged over the three frames for the ConvLSTM, min-max normalised per sample.\n")
    compared = [m for m in settings["compared"] if m in model_runs]
    utilisation_metrics_all: dict[str, Any] = {}
    grids, totals = {}, {}
    for m in model_runs:
        util, total = utilisation_of(model_runs[m], "test", layout)
        train_util, _ = utilisation_of(model_runs[m], "train", layout)
        utilisation_metrics_all[m] = {"test": utilisation_metrics(util),
                                      "train": utilisation_metrics(train_util),
                                      "test_totals": total}
        if m in compared:
            grids[model_title(m)], totals[model_title(m)] = util, total
    metrics["utilisation"] = utilisation_metrics_all
    if grids:
        plot_utilisation_grid(grids, figures / "utilisation_test.png", totals=totals)
        add(figure_link("figures/utilisation_test.png", "feature utilisation per outcome") + "\n")
        add("\nWhat each model leans on most, per outcome (share of that outcome's samples):\n")
        add(markdown_table(main_features_table(grids, layout)))
        empty = empty_map_table(model_runs, "test")
        metrics["empty_maps_percent"] = {r["model"]: {o: r[o] for o in OUTCOMES}
                                         for r in empty.to_dict(orient="records")}
        add("\nSamples whose Grad-CAM map has no positive cell (every weighted activation "
            "negative: no evidence *for* the predicted class), in % of each outcome. They have "
            "no main feature and are left out of the bars, which then sum to less than 100 %:\n")
        add(markdown_table(empty, float_format="{:.1f}".format))
        threshold = float(settings["threshold"])
        add(f"\nSamples per outcome with a cell above {threshold} in each feature row "
            "(seed mean):\n")
        for m in compared:
            add(f"\n**{model_title(m)}**\n")
            add(markdown_table(above_threshold_table(model_runs[m], threshold, layout),
                               float_format="{:.0f}".format))
        train_grids = {model_title(m): utilisation_of(model_runs[m], "train", layout)[0]
                       for m in compared}
        train_totals = {model_title(m): utilisation_of(model_runs[m], "train", layout)[1]
                        for m in compared}
        plot_utilisation_grid(train_grids, figures / "utilisation_train.png",
                              totals=train_totals)
        add("\nThe same on the training samples: "
            + figure_link("figures/utilisation_train.png", "feature utilisation on train")
            + "\n")

    if compared:
        add("\n## Transition sequence (Fig. 4)\n")
        transition = settings["transition"]
        first = {m: model_runs[m][0] for m in compared}
        trial, block = choose_transition(first, list(transition["offsets"]),
                                         transition["trial"], transition["block"])
        split = first[compared[0]].spec.split
        plot_transition(transition_rows(first, visual_by_split[split], trial, block,
                                        list(transition["offsets"])),
                        [f"b{o:+d}" if o else "b" for o in transition["offsets"]],
                        figures / "transition.png", feature_names=layout.block_names)
        metrics["transition"] = {"trial": trial, "block": int(block)}
        add(f"Test trial `{trial}`, label switch at relative block b = {block} (seed "
            f"{first[compared[0]].spec.seed} of each model). Each cell: the visual kinodynamic "
            "image, Grad-CAM contours, and the box on the main feature.\n")
        add(figure_link("figures/transition.png", "transition sequence") + "\n")

    if len(compared) >= 2:
        add("\n## Model comparison\n")
        result = comparison(model_runs, compared, layout)
        add(f"On the {result['n_samples']} test samples that every compared model has (first "
            "seed): how often two models predict the same class and name the same main "
            "feature.\n")
        add(markdown_table(result["agreement"]))
        if not result["seed_baseline"].empty:
            add("\nBaseline: the same model, two seeds.\n")
            add(markdown_table(result["seed_baseline"]))
        add("\nJensen-Shannon distance (base 2; 0 = same, 1 = disjoint) between the models' "
            "utilisation distributions, per outcome:\n")
        add(markdown_table(result["distance"]))
        metrics["comparison"] = {
            "agreement": result["agreement"].to_dict(orient="records"),
            "seed_baseline": result["seed_baseline"].to_dict(orient="records"),
            "distance": result["distance"].to_dict(orient="records")}

    heldout = [m for m in settings["heldout"] if m in model_runs]
    if heldout:
        add("\n## Leave one object out (EventNetGen, Fig. 7)\n")
        add("Each row trains on the other objects and tests on every trial of the held-out "
            "one. The paper reports the zucchini fold only.\n")
        add(markdown_table(table[table["model"].isin([model_title(m) for m in heldout])]))
        grid = {model_title(m): utilisation_of(model_runs[m], "test", layout)[0]
                for m in heldout}
        grid_totals = {model_title(m): utilisation_of(model_runs[m], "test", layout)[1]
                       for m in heldout}
        plot_utilisation_grid(grid, figures / "utilisation_heldout.png", totals=grid_totals)
        add("\n" + figure_link("figures/utilisation_heldout.png",
                               "utilisation per held-out object") + "\n")
    if trust is not None and trust.get("models"):
        lines.extend(trust_sections(trust, model_runs, figures, layout))
        metrics["trust"] = trust_metrics(trust)
    if provenance is not None:
        add("\n## Provenance\n")
        add(f"Params SHA-256 `{provenance['params_sha256'][:16]}…` (of the composed params), "
            f"seeds {provenance['seeds']}, device `{provenance['device']}`, Python "
            f"{provenance['python']}; packages: "
            + ", ".join(f"{k} {v}" for k, v in provenance["packages"].items()) + ".\n")
        add("Raw inputs and every stage's outputs, as `dvc.lock` recorded them (MD5; `.dir` = "
            "a folder; the code files' hashes too are in `provenance.json`):\n")
        rows = [{"stage": stage, "path": path.split(":", 1)[1], "md5": md5}
                for stage, files in provenance["inputs"].items()
                for path, md5 in files.items()
                if path.startswith("outs:") or (stage in ("simulate", "ingest") and not
                                                 path.split(":", 1)[1].startswith(
                                                     ("src/", "stages/")))]
        add(markdown_table(pd.DataFrame(rows)))
        add("\nThe git revision that produced this report is in `provenance.json` beside it; "
            "README, \"Auditing a past run\", says how to get back to it.\n")
        metrics["provenance"] = compact_provenance(provenance)
    write_text(out_dir / "report.md", "\n".join(lines))
    return metrics


def trust_sections(trust: dict[str, Any], model_runs: dict[str, list[RunResult]],
                   figures: Path, layout: FeatureLayout = PAPER_FEATURES) -> list[str]:
    """Report sections of the trust study: sanity checks, second opinion, deletion, reduction."""
    symbols = layout.symbol_of
    lines = ["\n## Can the explanations be trusted?\n"]
    settings = trust["settings"]
    limit = settings["max_rank_correlation"]
    for key, study in trust["models"].items():
        lines.append(f"\n### {model_title(key)} (run `{study['run']}`, "
                     f"{study['n_explained']} test samples)\n")
        lines.append("**Sanity checks** (Adebayo et al. 2018). Cascading randomisation "
                     "re-initialises the layers from the top down; an explanation that does not "
                     f"move (rank correlation of the row scores with the original >= {limit}) "
                     "fails. `judged_spearman` counts a map emptied by the randomisation as "
                     "correlation 0.\n")
        cascade = pd.DataFrame(study["cascading_randomisation"])[
            ["randomised", "judged_spearman", "top_feature_agreement", "share_distance",
             "prediction_agreement", "passes"]]
        lines.append(markdown_table(cascade))
        verdict = "passes" if study["cascade_passes"] else "**fails**"
        label = study["label_randomisation"]
        label_verdict = "passes" if label["passes"] else "**fails**"
        lines.append(f"\nThe cascading check {verdict}. Label randomisation (a copy retrained "
                     f"on permuted labels for {settings['label_randomisation_epochs']} epochs, "
                     f"train accuracy {label['permuted_label_train_accuracy']:.2f} against "
                     f"{label['true_label_train_accuracy']:.2f} on true labels): rank "
                     f"correlation {label['judged_spearman']:.2f}, top-feature agreement "
                     f"{label['top_feature_agreement']:.2f}; the check {label_verdict}.\n")
        lines.append("**Second opinion.** Integrated Gradients (captum, baseline: the mean "
                     "training image, positive attributions summed per row) and row occlusion "
                     "(captum FeatureAblation, each row replaced by its mean training value; the "
                     "drop of the target logit) against Grad-CAM's row maxima:\n")
        agreement = pd.DataFrame(study["method_agreement"])[
            ["methods", "top_feature_agreement", "mean_spearman", "n_undefined"]]
        agreement["n_undefined"] = agreement["n_undefined"].astype(int).astype(str)
        lines.append(markdown_table(agreement))
        shares = pd.DataFrame(study["top_feature_shares"]).T[list(layout.block_names)]
        shares.columns = [symbols[c] for c in shares.columns]
        shares = (shares * 100).round(0).reset_index(names="top row (%)")
        lines.append("\nShare of samples whose top row is each feature, per method:\n")
        lines.append(markdown_table(shares, float_format="{:.0f}".format))
        favourite = {name: symbols[max(s, key=s.get)]
                     for name, s in study["top_feature_shares"].items()}
        lines.append("\nMost frequent top row: " + "; ".join(
            f"{name} {feature}" for name, feature in favourite.items()) + ".\n")
        lines.append("\n**Faithfulness** (deletion test): the mean drop of the predicted "
                     "class's probability when each sample's top-ranked row is replaced by its "
                     "neutral value, against a uniformly random row.\n")
        deletion = pd.DataFrame(study["deletion"])[["method", "top_row_drop", "random_row_drop",
                                                     "n"]]
        deletion["n"] = deletion["n"].astype(str)
        lines.append(markdown_table(deletion, float_format="{:.3f}".format))
    reduction = trust.get("reduction") or {}
    if reduction.get("networks"):
        reference = reduction["reference"]
        lines.append("\n### Model reduction (the authors' README)\n")
        ref_runs = model_runs.get(reference, [])
        # the trust stage trains them as the reference's first seed
        seed = ref_runs[0].spec.seed if ref_runs else "of its first run"
        lines.append(f"Each reduced network is trained exactly as {model_title(reference)} "
                     f"(same split, validation trials, learning rate, epochs, seed {seed}): "
                     "ReducedNet1 has half the channels, ReducedNet2 no third conv, ReducedNet3 "
                     "one conv of 16 channels.\n")
        rows = []
        utilisations: dict[str, pd.DataFrame] = {}
        if ref_runs:
            run = ref_runs[0].sides["test"]
            f1 = f1_per_class(run.label, run.predicted)
            rows.append({"model": f"{model_title(reference)} (seed {ref_runs[0].spec.seed})",
                         "test F1 C=0": f1[0], "test F1 C=1": f1[1]})
            utilisations[f"{model_title(reference)} (seed {ref_runs[0].spec.seed})"] = \
                feature_utilisation(
                run.maps, run.label, run.predicted, layout.block_names)
        for net in reduction["networks"]:
            rows.append({"model": model_title(net["model"]), "test F1 C=0": net["test_f1_0"],
                         "test F1 C=1": net["test_f1_1"]})
            frame = pd.DataFrame([{"outcome": o, "feature": f, "share": v}
                                  for o, shares in net["utilisation"].items()
                                  for f, v in shares.items()])
            utilisations[model_title(net["model"])] = frame
        lines.append(markdown_table(pd.DataFrame(rows)))
        lines.append("\nWhat each leans on most, per outcome:\n")
        lines.append(markdown_table(main_features_table(utilisations, layout)))
    return lines


def trust_metrics(trust: dict[str, Any]) -> dict[str, Any]:
    """The trust study's headline numbers, for ``dvc metrics diff``."""
    out: dict[str, Any] = {}
    for key, study in trust["models"].items():
        entry: dict[str, Any] = {
            "cascade_final_spearman": study["cascading_randomisation"][-1]["judged_spearman"],
            "cascade_passes": study["cascade_passes"],
            "label_randomisation_spearman": study["label_randomisation"]["judged_spearman"],
            "label_randomisation_passes": study["label_randomisation"]["passes"]}
        for row in study["method_agreement"]:
            name = row["methods"].lower().replace(" vs ", "_vs_").replace(" ", "_")
            entry[f"{name}_top_feature_agreement"] = row["top_feature_agreement"]
            entry[f"{name}_spearman"] = row["mean_spearman"]
        for row in study["deletion"]:
            name = row["method"].lower().replace(" ", "_")
            entry[f"deletion_{name}_top_drop"] = row["top_row_drop"]
            entry[f"deletion_{name}_random_drop"] = row["random_row_drop"]
        out[key] = entry
    for net in (trust.get("reduction") or {}).get("networks", []):
        out[net["model"]] = {"test_f1_0": net["test_f1_0"], "test_f1_1": net["test_f1_1"]}
    return out
