"""The explanation methods side by side on this dataset's models: for every method of
``gradcam.methods`` besides the paper's Grad-CAM, the transition figure (Fig. 4) and the model
comparison drawn and computed with that method's maps, next to Grad-CAM's, and how often the
method names the same main feature as Grad-CAM on the same samples.

Predictions do not depend on the method, so only what the maps decide moves: the main feature
of each sample, the utilisation distributions and their Jensen-Shannon distances.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from kinodyn.evaluation import OUTCOMES, main_feature
from kinodyn.names.architectures import model_title
from kinodyn.names.features import FeatureLayout
from kinodyn.report.figures import plot_transition
from kinodyn.report.intervals import aligned, format_interval, share_intervals, trial_counts
from kinodyn.report.markdown import figure_link, markdown_table
from kinodyn.report.metrics import (
    comparison,
    defined_records,
    transition_rows,
    utilisation_metrics,
    utilisation_of,
)
from kinodyn.report.runs import RunResult
from kinodyn.report.uncertainty import Resampling, trial_index


def paper_agreement(paper_runs: dict[str, list[RunResult]],
                    method_runs: dict[str, list[RunResult]],
                    samples: dict[str, Resampling] | None = None) -> dict[str, dict[str, Any]]:
    """Per model (test side): the share of samples whose main feature is the same with the
    method's maps as with Grad-CAM's (a sample with no main feature under both counts as the
    same), each seed's method maps against the same seed's Grad-CAM: ``per_seed``, their
    ``mean`` and, given Table I's resamplings ``samples``, its trial-level interval
    ``ci95``."""
    shares: dict[str, dict[str, Any]] = {}
    for model, runs in method_runs.items():
        per_seed, hits, totals = [], [], []
        for paper, method in zip(paper_runs[model], runs, strict=True):
            rows = aligned({"paper": paper, "method": method})
            same = (main_feature(paper.sides["test"].maps[rows["paper"]])
                    == main_feature(method.sides["test"].maps[rows["method"]]))
            per_seed.append(float(np.mean(same)))
            if samples is not None:
                resampling = samples[paper.spec.split]
                found, total = trial_counts(
                    trial_index(paper.sides["test"].trial[rows["paper"]], resampling.trials),
                    [same], resampling)
                hits.append(found)
                totals.append(total)
        entry: dict[str, Any] = {"mean": float(np.mean(per_seed)), "per_seed": per_seed}
        if samples is not None:
            (entry["ci95"],) = share_intervals(hits, totals, samples[runs[0].spec.split])
        shares[model] = entry
    return shares


@dataclass(frozen=True)
class MethodView:
    """One method's maps on the compared models, computed once for the report and its
    metrics: the runs with its display maps, per model its main-feature agreement with
    Grad-CAM (:func:`paper_agreement`), and with two or more compared models the model
    comparison (:func:`~kinodyn.report.metrics.comparison`) drawn from its maps."""

    runs: dict[str, list[RunResult]]
    agreement: dict[str, dict[str, Any]]
    comparison: dict[str, Any] | None


def method_views(paper_runs: dict[str, list[RunResult]],
                 method_runs: dict[str, dict[str, list[RunResult]]], compared: list[str],
                 layout: FeatureLayout,
                 samples: dict[str, Resampling] | None = None) -> dict[str, MethodView]:
    """Per method of ``method_runs`` (besides the paper's): its :class:`MethodView`
    (``samples``: Table I's resamplings, for the intervals of :func:`paper_agreement`)."""
    views = {}
    for method, runs in method_runs.items():
        shown = [m for m in compared if m in runs]
        views[method] = MethodView(runs, paper_agreement(paper_runs, runs, samples),
                                   comparison(runs, shown, layout) if len(shown) >= 2 else None)
    return views


def method_metrics(views: dict[str, MethodView], layout: FeatureLayout) -> dict[str, Any]:
    """``methods.<method>`` of metrics.json: per model its test utilisation with the method's
    maps and its main-feature agreement with Grad-CAM; with two or more compared models, the
    comparison's main-feature agreement and utilisation distances with the method's maps."""
    metrics: dict[str, Any] = {}
    for method, view in views.items():
        entry: dict[str, Any] = {
            "utilisation": {m: utilisation_metrics(utilisation_of(r, "test", layout)[0])
                            for m, r in view.runs.items()},
            "main_feature_agreement_with_grad_cam": view.agreement}
        if view.comparison is not None:
            entry["comparison"] = {
                "agreement": view.comparison["agreement"].to_dict(orient="records"),
                "distance": defined_records(view.comparison["distance"])}
        metrics[method] = entry
    return metrics


def side_by_side_table(paper: dict[str, Any], other: dict[str, Any],
                       title: str) -> pd.DataFrame:
    """Per pair of compared models: main-feature agreement and the utilisation distance per
    outcome, with Grad-CAM's maps (``paper``) and with the method's (``other``, ``title``):
    both :func:`~kinodyn.report.metrics.comparison` of the same models."""
    rows = []
    for (_, a), (_, b), (_, da), (_, db) in zip(
            paper["agreement"].iterrows(), other["agreement"].iterrows(),
            paper["distance"].iterrows(), other["distance"].iterrows(), strict=True):
        row: dict[str, Any] = {"models": f"{a['model_a']} vs {a['model_b']}",
                               "main feature, Grad-CAM": a["main_feature_agreement"],
                               f"main feature, {title}": b["main_feature_agreement"]}
        for outcome in OUTCOMES:
            row[f"JS {outcome}, Grad-CAM / {title}"] = (
                f"{_number(da[outcome])} / {_number(db[outcome])}")
        rows.append(row)
    return pd.DataFrame(rows)


def _agreement_text(entry: dict[str, Any]) -> str:
    """``0.312 [0.210, 0.405] (0.312, 0.180, 0.444)``: mean, interval, per seed."""
    bounds = f" {format_interval(entry['ci95'], 3)}" if "ci95" in entry else ""
    seeds = ", ".join(f"{v:.3f}" for v in entry["per_seed"])
    return f"{entry['mean']:.3f}{bounds} ({seeds})"


def _number(value: float) -> str:
    return "n/a" if np.isnan(value) else f"{value:.3f}"


def methods_section(views: dict[str, MethodView], paper_comparison: dict[str, Any] | None,
                    compared: list[str], layout: FeatureLayout,
                    transition: tuple[Any, Any] | None, offsets: list[int],
                    visual: np.ndarray | None, titles: dict[str, str],
                    figures: Path, colormap_name: str | None = None) -> list[str]:
    """Markdown lines (and the figures ``transition_<method>.png``) of the side-by-side views.

    ``paper_comparison`` is the report's own model comparison of ``compared`` (Grad-CAM's
    maps; None with fewer than two models), ``transition`` its (trial, block) of Fig. 4 and
    ``visual`` ``(B, 3, L, M)`` the test split's visual images (by image index); None: no
    transition figure; ``colormap_name`` their colormap (the figure's colour scale).
    """
    lines: list[str] = []
    for method, view in views.items():
        title = titles.get(method, method)
        shown = [m for m in compared if m in view.runs]
        if not shown:
            continue
        lines += [f"\n**{title} beside Grad-CAM on this dataset's models.** How often the two "
                  "name the same main feature on the same test sample, each seed's maps "
                  "against the same seed's Grad-CAM (seed mean, its trial-level 95 % interval "
                  "where computed, and each seed): "
                  + ", ".join(f"{model_title(m)} {_agreement_text(view.agreement[m])}"
                              for m in shown) + ".\n"]
        if transition is not None and visual is not None:
            trial, block = transition
            path = figures / f"transition_{method}.png"
            first = {m: view.runs[m][0] for m in shown}
            plot_transition(transition_rows(first, visual, trial, block, offsets),
                            [f"b{o:+d}" if o else "b" for o in offsets], path,
                            feature_names=layout.block_names, method=title,
                            colormap_name=colormap_name)
            lines += [f"\nFig. 4 with {title} (the same trial `{trial}` and blocks as the "
                      "transition figure above; contours and box from its maps):\n",
                      figure_link(f"figures/{path.name}", f"transition sequence, {title}")
                      + "\n"]
        if view.comparison is not None and paper_comparison is not None:
            lines += ["\nThe model comparison with each method's maps (seed i against seed i, "
                      "averaged; the prediction agreement does not depend on the method): "
                      "main-feature "
                      "agreement, and the Jensen-Shannon distance between the models' "
                      "utilisation per outcome:\n",
                      markdown_table(side_by_side_table(paper_comparison, view.comparison,
                                                        title),
                                     float_format="{:.3f}".format)]
    return lines
