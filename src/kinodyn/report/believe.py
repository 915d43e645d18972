"""Report section "Which explanation to believe": the explanation methods side by side, ground
truth first (stage explain_benchmark, docs/pipeline.md item 18), then the real models' deletion
test (stage trust), the method the numbers recommend and Fig. 5 redrawn for it beside the
paper's Grad-CAM.

The recommendation is computed, never written in: the method (random baseline excluded) of the
highest *ground-truth score*, the mean of its top-row precision, area under precision, area
under recall and shortcut detection rate (each in [0, 1], higher is better); ties go to the
earlier method of :data:`~kinodyn.names.methods.ALL_METHODS`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from kinodyn.explain.maps import display_maps
from kinodyn.learn.experiment import run_specs
from kinodyn.names.architectures import model_title
from kinodyn.names.features import FeatureLayout
from kinodyn.names.methods import ALL_METHODS, METHODS
from kinodyn.pipeline.artifacts import read_npz
from kinodyn.pipeline.params import Params
from kinodyn.report.figures import plot_utilisation_grid
from kinodyn.report.markdown import figure_link, markdown_table
from kinodyn.report.methods import MethodView, methods_section
from kinodyn.report.metrics import utilisation_of
from kinodyn.report.runs import RunResult, SideResult

#: How the report names each method (:mod:`kinodyn.names.methods`).
TITLES: dict[str, str] = {name: method.title for name, method in METHODS.items()}
#: The ground-truth columns whose mean is the score.
SCORE_COLUMNS: tuple[str, ...] = ("top-row precision", "AUP", "AUR", "shortcut detection")
#: The standard metrics (kinodyn.explain.quantus_metrics) shown beside them, not scored.
STANDARD_COLUMNS: dict[str, str] = {"sparseness": "sparseness",
                                    "random_logit": "Random Logit", "emprt": "eMPRT",
                                    "infidelity": "infidelity",
                                    "max_sensitivity": "max-sensitivity"}


@dataclass(frozen=True)
class BelieveInputs:
    """The benchmark's result (explain_benchmark.json), the gradcam stage's methods (the first
    the paper's), the method Fig. 5 is redrawn for and, per method besides the paper's, the
    compared models' runs with that method's display maps (test side only; None or empty when
    the report compares no model)."""

    benchmark: dict[str, Any]
    cam_methods: tuple[str, ...]
    drawn: str | None
    method_runs: dict[str, dict[str, list[RunResult]]] | None

    @property
    def drawn_runs(self) -> dict[str, list[RunResult]] | None:
        """The compared models' runs with the drawn method's maps."""
        if self.drawn is None or not self.method_runs:
            return None
        return self.method_runs.get(self.drawn)


@dataclass(frozen=True)
class ReportView:
    """What the side-by-side views need of the report: its runs (Grad-CAM maps), the compared
    models, the transition figure's (trial, block) and offsets, the test split's visual
    images ``(B, 3, L, M)``, its model comparison (Grad-CAM's; None with fewer than two
    compared models) and each other method's :class:`~kinodyn.report.methods.MethodView`."""

    paper_runs: dict[str, list[RunResult]]
    layout: FeatureLayout
    compared: list[str]
    transition: tuple[Any, Any] | None
    offsets: list[int]
    visual: np.ndarray | None
    comparison: dict[str, Any] | None = None
    views: dict[str, MethodView] = field(default_factory=dict)


def ground_truth_table(benchmark: dict[str, Any]) -> pd.DataFrame:
    """Per method: the four ground-truth numbers and their mean (``score``)."""
    planted, shortcut = benchmark["planted"]["methods"], benchmark["shortcut"]["methods"]
    rows = []
    # the JSON's keys are sorted: show them in the benchmark's order, the baseline last
    order = [m for m in ALL_METHODS if m in planted and m != "random"]
    order += sorted(m for m in planted if m not in order and m != "random")
    order += ["random"] if "random" in planted else []
    for method in order:
        scores = planted[method]
        row = {"method": method, "top-row precision": scores["top_row_precision"],
               "AUP": scores["aup"], "AUR": scores["aur"],
               "shortcut detection": shortcut[method]["detection_rate"]}
        row["score"] = float(np.mean([row[c] for c in SCORE_COLUMNS]))
        for key, column in STANDARD_COLUMNS.items():  # reported, not scored
            if key in scores:
                row[column] = scores[key]
        rows.append(row)
    return pd.DataFrame(rows)


def recommended(table: pd.DataFrame, among: tuple[str, ...] | None = None) -> str | None:
    """The method of the highest score, the random baseline excluded (``among``: only those);
    None when no method qualifies."""
    eligible = table[(table["method"] != "random")
                     & (table["method"].isin(among) if among is not None else True)]
    if eligible.empty:
        return None
    return str(eligible.loc[eligible["score"].idxmax(), "method"])


def drawn_method(benchmark: dict[str, Any], cam_methods: tuple[str, ...]) -> str | None:
    """The method Fig. 5 is redrawn for: the best-scoring of the gradcam stage's methods other
    than its first (the paper's, already drawn); None when there is none to draw."""
    return recommended(ground_truth_table(benchmark), tuple(cam_methods[1:]))


def load_method_runs(params: Params, explanations: Path, method: str,
                     models: tuple[str, ...]) -> dict[str, list[RunResult]]:
    """The runs of ``models`` with ``method``'s display maps (``test_raw_map_<method>``)."""
    size = (len(params.dataset.layout), params.encode.block_size)
    runs: dict[str, list[RunResult]] = {}
    for spec in run_specs(params):
        if spec.model not in models:
            continue
        arrays = read_npz(spec.run.explanation(explanations))
        side = SideResult(label=arrays["test_label"], predicted=arrays["test_predicted"],
                          maps=display_maps(arrays[f"test_raw_map_{method}"], size),
                          trial=arrays["test_trial"], block=arrays["test_block"],
                          image_index=arrays["test_image_index"])
        runs.setdefault(spec.model, []).append(RunResult(spec, {"test": side}))
    return runs


def believe_metrics(inputs: BelieveInputs) -> dict[str, Any]:
    """``explain_benchmark.*`` of metrics.json."""
    benchmark, table = inputs.benchmark, ground_truth_table(inputs.benchmark)
    shortcut = benchmark["shortcut"]
    return {
        "planted_test_accuracy": benchmark["planted"]["test_accuracy"],
        "shortcut_test_accuracy_marker_as_train": shortcut["test_accuracy_marker_as_train"],
        "shortcut_test_accuracy_marker_random": shortcut["test_accuracy_marker_random"],
        "shortcut_accuracy_drop": shortcut["accuracy_drop"],
        "recommended": recommended(table),
        "methods": {r["method"]: {"top_row_precision": r["top-row precision"], "aup": r["AUP"],
                                  "aur": r["AUR"], "shortcut_detection_rate":
                                  r["shortcut detection"], "score": r["score"],
                                  **{k: r[c] for k, c in STANDARD_COLUMNS.items() if c in r}}
                    for r in table.to_dict(orient="records")},
    }


def _real_models_table(trust: dict[str, Any] | None) -> pd.DataFrame | None:
    """Per trust-study model and method: deletion drops and top-row agreement with occlusion."""
    if not trust or not trust.get("models"):
        return None
    rows = []
    for key, study in trust["models"].items():
        agreement = {}
        for row in study["method_agreement"]:
            first, second = row["methods"].split(" vs ")
            if "Occlusion" in (first, second):
                agreement[second if first == "Occlusion" else first] = \
                    row["top_feature_agreement"]
        for row in study["deletion"]:
            rows.append({"model": model_title(key), "method": row["method"],
                         "top-row drop": row["top_row_drop"],
                         "random-row drop": row["random_row_drop"],
                         "top row = occlusion's": agreement.get(row["method"], np.nan)})
    return pd.DataFrame(rows)


def believe_section(inputs: BelieveInputs, trust: dict[str, Any] | None, view: ReportView,
                    figures: Path) -> list[str]:
    """The section's Markdown lines (and its figures: Fig. 5 redrawn, and per method besides
    the paper's the transition figure, :mod:`kinodyn.report.methods`)."""
    benchmark = inputs.benchmark
    planted, shortcut = benchmark["planted"], benchmark["shortcut"]
    table = ground_truth_table(benchmark)
    best = recommended(table)
    lines = ["\n## Which explanation to believe\n",
             "First against a known truth (stage explain_benchmark: SIMULATED pushing trials, "
             "one EventNetC per task, docs/pipeline.md item 18), then on this dataset's models "
             "(the trust study's deletion test).\n",
             f"**Ground truth.** *Planted cause*: labels drawn at random and written as a "
             f"zigzag into row {planted['row']}, columns {planted['window'][0]} .. "
             f"{planted['window'][1] - 1}; the model's test accuracy is "
             f"{planted['test_accuracy']:.3f} on {planted['n_test']} samples (the task is "
             f"solvable), {planted['n_explained']} of them explained. *Shortcut*: the pushing "
             f"labels and a marker row equal to the label in {shortcut['agreement']:.0%} of the "
             f"training samples; test accuracy {shortcut['test_accuracy_marker_as_train']:.3f} "
             f"with the marker as in training, {shortcut['test_accuracy_marker_random']:.3f} "
             f"with a random marker: the model relies on it (drop "
             f"{shortcut['accuracy_drop']:.3f}).\n",
             "Top-row precision: share of samples whose map's main feature is the planted row. "
             "AUP, AUR: areas under precision and recall of the true cells as the top k % of "
             "cells are kept, k = 1..100 (Ismail et al. 2020). Shortcut detection: share of "
             "samples whose main feature is the marker row. Score: the mean of the four. "
             "Beside them, not scored, on the planted-cause samples: sparseness (Quantus, the "
             "Gini index of |map|; 1 = one cell), Random Logit (Quantus: the Spearman "
             "correlation of the map of the predicted class with the map of the other class; "
             "lower: the map depends on the class explained; with two classes a map linear in "
             "the class's weights is nearly the other's negated, so it separates little "
             "beyond the random baseline), eMPRT (Quantus: the relative "
             "rise of the map's entropy when every layer is re-initialised; higher: the map "
             "depends on what the model learned), infidelity (captum: the squared error of "
             "the map, optimally scaled, dotted with Gaussian cell noise of 0.1 as a predictor "
             "of the logit's change; lower is more faithful) and max-sensitivity (captum: the "
             "largest relative change of the map under uniform input noise of 0.02, on 64 "
             "samples; lower is steadier).\n"]
    shown = table.copy()
    shown["method"] = [TITLES.get(m, m) + (" (baseline)" if m == "random" else "")
                       for m in shown["method"]]
    lines.append(markdown_table(shown, float_format="{:.3f}".format))
    if best is not None:
        paper = table[table["method"] == "paper"]
        against = (f", against {paper['score'].iloc[0]:.3f} for the paper's Grad-CAM"
                   if not paper.empty and best != "paper" else "")
        lines.append(f"\n**The numbers recommend {TITLES.get(best, best)}**: the highest "
                     f"score, {table.loc[table['method'] == best, 'score'].iloc[0]:.3f}"
                     f"{against}. The paper's figures above stay drawn with Grad-CAM.\n")
    real = _real_models_table(trust)
    if real is not None:
        lines += ["\n**On this dataset's models** (trust study, first seed): the drop of the "
                  "predicted class's probability when each method's top row is deleted "
                  "(higher: the row mattered more), and how often its top row is occlusion's:\n",
                  markdown_table(real, float_format="{:.3f}".format)]
    lines += _redrawn(inputs, view.paper_runs, view.layout, figures)
    if view.views:
        lines += methods_section(view.views, view.comparison, view.compared, view.layout,
                                 view.transition, view.offsets, view.visual, TITLES, figures)
    return lines


def _redrawn(inputs: BelieveInputs, paper_runs: dict[str, list[RunResult]],
             layout: FeatureLayout, figures: Path) -> list[str]:
    """Fig. 5 for the drawn method beside the paper's Grad-CAM, per compared model."""
    if inputs.drawn is None:
        return ["\nFig. 5 is not redrawn: `gradcam.methods` lists no method besides the "
                "paper's Grad-CAM.\n"]
    if not inputs.drawn_runs:
        return ["\nFig. 5 is not redrawn: the report compares no models "
                "(`aggregate.compared`).\n"]
    title = TITLES.get(inputs.drawn, inputs.drawn)
    grids, totals = {}, {}
    for model, runs in inputs.drawn_runs.items():
        for name, model_runs in ((f"{model_title(model)}, Grad-CAM", paper_runs[model]),
                                 (f"{model_title(model)}, {title}", runs)):
            grids[name], totals[name] = utilisation_of(model_runs, "test", layout)
    path = figures / f"utilisation_test_{inputs.drawn}.png"
    plot_utilisation_grid(grids, path, totals=totals)
    return [f"\nFig. 5 (test set, seed mean) with {title}, the best-scoring of the gradcam "
            "stage's other methods, beside the paper's Grad-CAM:\n",
            figure_link(f"figures/{path.name}", f"feature utilisation, {title}") + "\n"]
