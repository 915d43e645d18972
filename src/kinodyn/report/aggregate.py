"""The Markdown report of stage aggregate and its figures: Table I, feature utilisation,
transitions, model comparison, leave-one-object-out results, the trust study and provenance.

The numbers come from :mod:`kinodyn.report.metrics`; this module draws and writes them.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from kinodyn.evaluation import (
    OUTCOME_CONVENTION,
)
from kinodyn.names.architectures import model_title
from kinodyn.names.protocols import OPTIMISTIC
from kinodyn.pipeline.artifacts import write_text
from kinodyn.pipeline.params import Params, TransitionParams
from kinodyn.report.baselines import baseline_section
from kinodyn.report.believe import BelieveInputs, ReportView, believe_metrics, believe_section
from kinodyn.report.believe_tables import TITLES
from kinodyn.report.dvcplots import write_dvc_plots
from kinodyn.report.figures import (
    plot_training_curves,
    plot_transition,
    plot_utilisation_grid,
)
from kinodyn.report.intervals import format_interval
from kinodyn.report.markdown import figure_link, markdown_table
from kinodyn.report.methods import MethodView, method_metrics, method_views
from kinodyn.report.metrics import (
    ReportNumbers,
    above_threshold_table,
    main_features_table,
    report_metrics,
    transition_rows,
)
from kinodyn.report.runs import RunResult
from kinodyn.report.summary import summary_section
from kinodyn.report.trust import trust_sections

if TYPE_CHECKING:
    from kinodyn.learn.baselines import SplitBaselines

logger = logging.getLogger(__name__)


def write_report(
    runs: list[RunResult],
    params: Params,
    visual_by_split: dict[str, np.ndarray],
    curves: dict[str, list[dict[str, Any]]],
    out_dir: Path,
    trust: dict[str, Any] | None = None,
    provenance: dict[str, Any] | None = None,
    believe: BelieveInputs | None = None,
    timeline: list[str] | None = None,
    sections: list[str] | None = None,
    baselines: dict[str, SplitBaselines] | None = None,
    lead_time: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Write ``report.md`` and its figures under ``out_dir``; return the metrics
    (:func:`kinodyn.report.metrics.report_metrics`, which computes them without writing).

    ``curves`` maps run name to its per-epoch records (the train stage's TSV rows);
    ``trust`` is the trust stage's study (:mod:`kinodyn.explain.study`), reported when given;
    ``provenance`` (:func:`kinodyn.pipeline.provenance.stable_provenance`) closes the report;
    ``believe`` (the ground-truth benchmark, :mod:`kinodyn.report.believe`) adds "Which
    explanation to believe" and ``explain_benchmark`` to the metrics.
    ``timeline`` (:func:`kinodyn.report.timeline.timeline_section`'s lines) precedes it.
    ``sections`` are Markdown lines put before the trust study (e.g. :mod:`kinodyn.report.contact`).
    ``baselines`` (:func:`kinodyn.report.baselines.report_baselines`) add their section after
    Table I; they, ``believe`` and ``lead_time`` (the timeline section's ``lead_time``
    metrics) open the report with its summary (:mod:`kinodyn.report.summary`).
    """
    numbers = report_metrics(runs, params, trust, provenance, baselines)
    figures = out_dir / "figures"
    lines = _introduction(runs, params, numbers)
    settings = params.aggregate
    assert settings is not None  # the aggregate stage's params (dvc.yaml)
    lines += summary_section(numbers, settings.paper_f1, believe, lead_time)
    lines += _scores(numbers, curves, figures)
    if numbers.baselines is not None:
        lines += baseline_section(numbers.baselines, numbers.resamples)
    drawn = _drawn_title(believe)
    lines += _utilisation(numbers, settings.threshold, figures, drawn)
    lines += _transition(numbers, settings.transition, visual_by_split, figures,
                         params.encode.colormap, drawn)
    lines += _comparison(numbers)
    lines += _heldout(numbers, figures)
    lines += sections or []
    if trust is not None and trust.get("models"):
        lines.extend(trust_sections(trust, numbers.metrics["trust"], numbers.model_runs,
                                    figures, numbers.layout))
    if believe is not None:
        views = method_views(numbers.model_runs, believe.method_runs or {}, numbers.compared,
                             numbers.layout, numbers.samples)
        view = _view(numbers, settings.transition, visual_by_split, views,
                     params.encode.colormap)
        lines += believe_section(believe, numbers.metrics.get("trust"), view, figures)
        numbers.metrics["explain_benchmark"] = believe_metrics(believe)
        if views:
            numbers.metrics["methods"] = method_metrics(views, numbers.layout)
    lines += timeline or []
    compared = numbers.compared
    write_dvc_plots(out_dir / "plots", {m: numbers.model_runs[m][0] for m in compared},
                    {m: numbers.utilisation[m]["test"][0] for m in compared},
                    numbers.layout.symbol_of)
    if provenance is not None:
        lines += _provenance(provenance)
    write_text(out_dir / "report.md", "\n".join(lines))
    return numbers.metrics


def _drawn_title(believe: BelieveInputs | None) -> tuple[str, str] | None:
    """The method Fig. 4 and 5 are drawn with first (the benchmark's, of the gradcam stage's
    other methods, :func:`kinodyn.report.believe.drawn_method`) and its title; None when the
    report draws none (no such method, or no compared model)."""
    if believe is None or believe.drawn is None or not believe.drawn_runs:
        return None
    return believe.drawn, TITLES.get(believe.drawn, believe.drawn)


def _view(numbers: ReportNumbers, settings: TransitionParams,
          visual_by_split: dict[str, np.ndarray], views: dict[str, MethodView],
          colormap_name: str) -> ReportView:
    """The report as the side-by-side views of the explanation methods need it."""
    compared = numbers.compared
    visual = (visual_by_split[numbers.model_runs[compared[0]][0].spec.split]
              if compared else None)
    return ReportView(numbers.model_runs, numbers.layout, compared, numbers.transition,
                      list(settings.offsets), visual, numbers.comparison, views, colormap_name)


def _introduction(runs: list[RunResult], params: Params,
                  numbers: ReportNumbers) -> list[str]:
    model_runs, layout = numbers.model_runs, numbers.layout
    dataset, encode, label, train = params.dataset, params.encode, params.label, params.train
    assert train is not None  # the aggregate stage's params (dvc.yaml)
    label_symbol = layout.features[layout.row(label.feature)].symbol
    lines: list[str] = []
    add = lines.append
    seeds = train.seeds
    kind = "SIMULATED" if dataset.simulated else "real"
    add(f"# Kinodynamic images: results on the {kind} {dataset.name} data\n")
    if train.selection in OPTIMISTIC:
        add("> **OPTIMISTIC.** Each run kept the epoch of best macro-F1 on the *test* trials "
            "(the authors' released protocol, `train.selection: test`): the test set chose "
            "the model, so every test number below overstates what a new trial would give. "
            "It exists to match the paper's Table I, not to estimate anything.\n")
    if dataset.simulated:
        # the module's old name: the committed reports carry this sentence byte for byte
        add("> **Simulated data.** Every number and figure below comes from trials written by "
            "`kinodyn.simulator` (stage simulate), not from a robot. They show what the "
            "pipeline finds on a known physics; they are not a reproduction of the paper's "
            "pushing results.\n")
    add(f"Generated by `dvc repro` (stage aggregate) from {len(runs)} trained runs: "
        f"{len(model_runs)} models x {len(seeds)} seeds ({', '.join(map(str, seeds))}). "
        f"Block length M = {encode.block_size}, colormap "
        f"`{encode.colormap}`, {len(layout)} features "
        f"({', '.join(layout.symbols)}), label C = 1 when |{label_symbol}| <= "
        f"{label.threshold} at the last row of the block H ahead, "
        f"H = {label.horizon} (random split) and "
        f"{label.heldout_horizon} (held-out objects).\n")
    add(_selection_text(train.selection, train.validation_fraction))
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
            "float32 throughout. bfloat16 arithmetic differs between CPUs, so this report's "
            "bytes depend on the CPU that trained it; float32 runs rebuild byte for byte on "
            "any x86-64 CPU with AVX2 (the numerics are pinned, `kinodyn.numerics`).\n")
    add(f"**Outcomes.** {OUTCOME_CONVENTION}\n")
    return lines


def _selection_text(selection: str, validation_fraction: float) -> str:
    """The report's sentence on how each run chose its epoch (docs/pipeline.md item 13)."""
    if selection == "validation":
        return (f"**Model selection.** Each run keeps the epoch of best macro-F1 on validation "
                f"trials ({validation_fraction:.0%} of the training trials, drawn per "
                "seed); the test trials choose nothing. The authors kept the epoch of best "
                "*test* F1, so their numbers are optimistic.\n")
    if selection == "refit":
        return (f"**Model selection (refit).** Each run chooses its number of epochs E on "
                f"validation trials ({validation_fraction:.0%} of the training trials, drawn "
                "per seed; the epoch of best macro-F1), then trains again from the same "
                "initial weights on every training trial for E epochs and keeps that model; "
                "the test trials choose nothing. The curves are the first training's.\n")
    if selection == "test":
        return ("**Model selection (OPTIMISTIC).** Each run trains on every training trial "
                "and keeps the epoch of best macro-F1 on the test trials, as the authors' "
                "released code did.\n")
    return ("**Model selection.** Each run keeps its last epoch; the test trials choose "
            "nothing.\n")


def _scores(numbers: ReportNumbers, curves: dict[str, list[dict[str, Any]]],
            figures: Path) -> list[str]:
    model_runs = numbers.model_runs
    lines = ["## Table I: F1 scores\n",
             "Seed mean ± standard deviation; the paper's value in parentheses. The 95 % "
             "intervals resample whole test trials and the seeds (a cluster bootstrap, "
             f"{numbers.resamples} resamples; docs/pipeline.md item 19): the samples of one "
             "trial are consecutive blocks, so the trial, not the sample, is what would change "
             "on other data.\n",
             markdown_table(numbers.table)]
    for model in model_runs:
        histories = {r.spec.run_id: curves[r.spec.run_id] for r in model_runs[model]
                     if r.spec.run_id in curves}
        if histories:
            selected = {r: next(int(e["epoch"]) for e in h if e["selected"])
                        for r, h in histories.items()}
            plot_training_curves(histories, figures / f"training_{model}.png", selected)
    lines.append("\nTraining curves (train loss, validation macro-F1; the star marks the kept "
                 "epoch): "
                 + ", ".join(f"[{model_title(m)}](figures/training_{m}.png)" for m in model_runs)
                 + ".\n")
    return lines


def _utilisation(numbers: ReportNumbers, threshold: float, figures: Path,
                 drawn: tuple[str, str] | None) -> list[str]:
    model_runs, layout, compared = numbers.model_runs, numbers.layout, numbers.compared
    lines: list[str] = []
    add = lines.append
    add("\n## Feature utilisation on the test set (Fig. 5)\n")
    if drawn is not None and compared:
        add(f"With {drawn[1]}, the first of the explanation methods computed here in the "
            "ground-truth benchmark's tiers (\"Which explanation to believe\"), beside the "
            "paper's Grad-CAM, per model (test set, seed mean):\n")
        add(figure_link(f"figures/utilisation_test_{drawn[0]}.png",
                        f"feature utilisation, {drawn[1]}") + "\n")
        add("\n**As in the paper (Grad-CAM).**")
    add("Share of the samples of each outcome whose Grad-CAM maximum lies in each feature row "
        f"(seed mean). Maps: ReLU of the signed Grad-CAM, upsampled to {len(layout)} x M, "
        "averaged over the three frames for the ConvLSTM, min-max normalised per sample.\n")
    if not compared or numbers.empty is None:
        return lines
    shown = [m for m in model_runs if m in compared]  # in model order, as the metrics
    grids = {model_title(m): numbers.utilisation[m]["test"][0] for m in shown}
    totals = {model_title(m): numbers.utilisation[m]["test"][1] for m in shown}
    plot_utilisation_grid(grids, figures / "utilisation_test.png", totals=totals)
    add(figure_link("figures/utilisation_test.png", "feature utilisation per outcome") + "\n")
    add("\nWhat each model leans on most, per outcome (share of that outcome's samples, its "
        "trial-level 95 % interval in brackets):\n")
    intervals = {model_title(m): numbers.metrics["utilisation"][m]["test_ci95"] for m in shown}
    add(markdown_table(main_features_table(grids, layout, intervals)))
    add("\nSamples whose Grad-CAM map has no positive cell (every weighted activation "
        "negative: no evidence *for* the predicted class), in % of each outcome. They have "
        "no main feature and are left out of the bars, which then sum to less than 100 %:\n")
    add(markdown_table(numbers.empty, float_format="{:.1f}".format))
    add(f"\nSamples per outcome with a cell above {threshold} in each feature row "
        "(seed mean):\n")
    for m in compared:
        add(f"\n**{model_title(m)}**\n")
        add(markdown_table(above_threshold_table(model_runs[m], threshold, layout),
                           float_format="{:.0f}".format))
    train_grids = {model_title(m): numbers.utilisation[m]["train"][0] for m in compared}
    train_totals = {model_title(m): numbers.utilisation[m]["train"][1] for m in compared}
    plot_utilisation_grid(train_grids, figures / "utilisation_train.png", totals=train_totals)
    add("\nThe same on the training samples: "
        + figure_link("figures/utilisation_train.png", "feature utilisation on train") + "\n")
    return lines


def _transition(numbers: ReportNumbers, settings: TransitionParams,
                visual_by_split: dict[str, np.ndarray], figures: Path,
                colormap_name: str, drawn: tuple[str, str] | None) -> list[str]:
    compared = numbers.compared
    if not compared or numbers.transition is None:
        return []
    first = {m: numbers.model_runs[m][0] for m in compared}
    trial, block = numbers.transition
    split = first[compared[0]].spec.split
    offsets = list(settings.offsets)
    plot_transition(transition_rows(first, visual_by_split[split], trial, block, offsets),
                    [f"b{o:+d}" if o else "b" for o in settings.offsets],
                    figures / "transition.png", feature_names=numbers.layout.block_names,
                    colormap_name=colormap_name)
    lines = ["\n## Transition sequence (Fig. 4)\n",
             f"Test trial `{trial}`, label switch at relative block b = {block} (seed "
             f"{first[compared[0]].spec.seed} of each model). Each cell: the visual "
             "kinodynamic image, the map's contours, and the box on the main feature.\n"]
    if drawn is not None:
        lines += [f"With {drawn[1]} (as Fig. 5 above):\n",
                  figure_link(f"figures/transition_{drawn[0]}.png",
                              f"transition sequence, {drawn[1]}") + "\n",
                  "\n**As in the paper (Grad-CAM).**\n"]
    return lines + [figure_link("figures/transition.png", "transition sequence") + "\n"]


def _comparison(numbers: ReportNumbers) -> list[str]:
    result = numbers.comparison
    if result is None:
        return []
    lines = ["\n## Model comparison\n",
             f"On the {result['n_samples']} test samples that every compared model has: how "
             "often two models predict the same class and name the same main feature, seed i "
             f"of one against seed i of the other, averaged over {result['n_seeds']} seeds; "
             "the intervals resample trials and seeds as Table I's.\n",
             markdown_table(_with_agreement_intervals(result))]
    differences = _f1_difference_table(result["f1_difference"])
    if not differences.empty:
        lines += ["\nDifference in test F1 (seed means, first model minus second), with its "
                  "paired trial-level 95 % interval (both models on the same resampled trials "
                  "and seeds); * marks an interval that excludes 0, a difference that chance "
                  "alone would rarely give.\n", markdown_table(differences)]
    if not result["seed_baseline"].empty:
        lines += ["\nBaseline: the same model against itself, every pair of its seeds "
                  "(averaged).\n",
                  markdown_table(result["seed_baseline"])]
    lines += ["\nJensen-Shannon distance (base 2; 0 = same, 1 = disjoint) between the models' "
              "utilisation distributions, per outcome:\n",
              markdown_table(result["distance"])]
    return lines


def _with_agreement_intervals(result: dict[str, Any]) -> pd.DataFrame:
    """The agreement table with the trial-level 95 % interval of each agreement."""
    table = result["agreement"].copy()
    bounds = result["agreement_ci95"]
    table.insert(3, "prediction 95 % CI",
                 [format_interval(b["prediction_agreement"]) for b in bounds])
    table["main feature 95 % CI"] = [format_interval(b["main_feature_agreement"])
                                     for b in bounds]
    return table


def _f1_difference_table(records: list[dict[str, Any]]) -> pd.DataFrame:
    """One row per compared pair: the F1 difference per class with its interval."""
    rows = []
    for record in records:
        row = {"models": record["models"]}
        for klass in (0, 1):
            entry = record[f"test_f1_{klass}"]
            mark = " *" if entry["excludes_zero"] else ""
            row[f"test F1 C={klass}"] = (f"{entry['difference']:+.3f} "
                                         f"{format_interval(entry['ci95'], 3)}{mark}")
        rows.append(row)
    return pd.DataFrame(rows)


def _heldout(numbers: ReportNumbers, figures: Path) -> list[str]:
    heldout, table = numbers.heldout, numbers.table
    if not heldout:
        return []
    grid = {model_title(m): numbers.utilisation[m]["test"][0] for m in heldout}
    grid_totals = {model_title(m): numbers.utilisation[m]["test"][1] for m in heldout}
    plot_utilisation_grid(grid, figures / "utilisation_heldout.png", totals=grid_totals)
    return ["\n## Leave one object out (EventNetGen, Fig. 7)\n",
            "Each row trains on the other objects and tests on every trial of the held-out "
            "one. The paper reports the zucchini fold only.\n",
            markdown_table(table[table["model"].isin([model_title(m) for m in heldout])]),
            "\n" + figure_link("figures/utilisation_heldout.png",
                               "utilisation per held-out object") + "\n"]


def _provenance(provenance: dict[str, Any]) -> list[str]:
    rows = [{"stage": stage, "path": path.split(":", 1)[1], "md5": md5}
            for stage, files in provenance["inputs"].items()
            for path, md5 in files.items()
            if path.startswith("outs:") or (stage in ("simulate", "ingest") and not
                                             path.split(":", 1)[1].startswith(
                                                 ("src/", "stages/")))]
    overrides = provenance.get("overrides")
    composed = ("Params composed by `kinodyn config "
                + (" ".join(overrides) if overrides else "--reset") + "`.\n"
                if overrides is not None else
                "Params composed by `dvc exp run` (its overrides are the experiment's `-S` "
                "values, not recorded here).\n")
    return ["\n## Provenance\n", composed,
            f"Params SHA-256 `{provenance['params_sha256'][:16]}…` (of the composed params), "
            f"seeds {provenance['seeds']}, device `{provenance['device']}`, Python "
            f"{provenance['python']}; packages: "
            + ", ".join(f"{k} {v}" for k, v in provenance["packages"].items()) + ".\n",
            "Raw inputs and every stage's outputs, as `dvc.lock` recorded them (MD5; `.dir` = "
            "a folder; the code files' hashes too are in `provenance.json`):\n",
            markdown_table(pd.DataFrame(rows)),
            "\nThe git revision that produced this report, its composed params and its "
            "stages' `dvc.lock` entries are in `provenance.json` beside it; `kinodyn audit` "
            "checks them and `--reproduce` rebuilds the report from them (docs/auditing.md)."
            "\n"]
