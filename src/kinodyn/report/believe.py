"""Report section "Which explanation to believe": the explanation methods side by side, ground
truth first (stage explain_benchmark, docs/pipeline.md item 18), then the real models' deletion
test (stage trust), the method the numbers recommend and Fig. 5 redrawn for it beside the
paper's Grad-CAM.

The verdict is computed, never written in (:mod:`kinodyn.explain.groundtruth_verdict`):
tiers from paired t intervals over the seeds of each method's normalised score (every metric
mapped to 0 at its chance level and 1 at its ceiling), the sentence built from them; the
recommended method is the first (in :data:`~kinodyn.names.methods.ALL_METHODS` order) of the
top tier, the random baseline excluded. The tables (:mod:`kinodyn.report.believe_tables`) give
the normalised components with their intervals, the raw metrics with their chance levels and
ceilings, the reliance gate's outcome and the standard metrics, discussed from their numbers.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from kinodyn.explain.groundtruth_verdict import verdict
from kinodyn.explain.maps import display_maps
from kinodyn.learn.experiment import run_specs
from kinodyn.names.architectures import model_title
from kinodyn.names.features import FeatureLayout
from kinodyn.pipeline.artifacts import read_npz
from kinodyn.pipeline.params import Params
from kinodyn.report.believe_tables import TITLES, ground_truth_lines, reliance_gate
from kinodyn.report.figures import plot_utilisation_grid
from kinodyn.report.markdown import figure_link, markdown_table
from kinodyn.report.methods import MethodView, methods_section
from kinodyn.report.metrics import utilisation_of
from kinodyn.report.runs import RunResult, SideResult
from kinodyn.report.trust_seeds import (
    agreement_with_occlusion,
    analysed_models,
    method_key,
    stated,
)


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
    compared models), each other method's :class:`~kinodyn.report.methods.MethodView` and the
    images' colormap (for the transition figures' colour scale)."""

    paper_runs: dict[str, list[RunResult]]
    layout: FeatureLayout
    compared: list[str]
    transition: tuple[Any, Any] | None
    offsets: list[int]
    visual: np.ndarray | None
    comparison: dict[str, Any] | None = None
    views: dict[str, MethodView] = field(default_factory=dict)
    colormap_name: str | None = None


def recommended(found: dict[str, Any], among: tuple[str, ...] | None = None) -> str | None:
    """The first method (in the tiers' order, :data:`ALL_METHODS`') of the highest tier of the
    verdict ``found`` (:func:`~kinodyn.explain.groundtruth_verdict.verdict`) that holds a
    method other than the random baseline (``among``: only those); None when none
    qualifies."""
    for tier in found["tiers"]:
        eligible = [m for m in tier if m != "random" and (among is None or m in among)]
        if eligible:
            return eligible[0]
    return None


def drawn_method(benchmark: dict[str, Any], cam_methods: tuple[str, ...]) -> str | None:
    """The method Fig. 5 is redrawn for: among the gradcam stage's methods other than its first
    (the paper's, already drawn), the first, in :data:`ALL_METHODS` order, of the highest tier
    that holds any of them; None when there is none to draw."""
    return recommended(verdict(benchmark), tuple(cam_methods[1:]))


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
    """``explain_benchmark.*`` of metrics.json: the seeds, per task its chance levels,
    ceilings and per-seed results (the shortcut's with the reliance gate's outcome), the gate
    in short, the standard metrics per seed, and the verdict (per method the per-seed
    normalised components and their intervals, the paired comparisons, the tiers, their
    sentence and the recommended method)."""
    benchmark = inputs.benchmark
    found = verdict(benchmark)
    return {"seeds": benchmark["seeds"], "tasks": benchmark["tasks"],
            "reliance_gate": reliance_gate(benchmark), "standard": benchmark["standard"],
            **found}


def _real_models_table(trust: dict[str, Any] | None) -> pd.DataFrame | None:
    """Per trust-study model and method (``trust`` of metrics.json,
    :func:`kinodyn.report.trust_seeds.trust_metrics`): the seed-mean deletion drops and top-row
    agreement with occlusion, each with its interval over trials and seeds."""
    models = analysed_models(trust)
    if not models:
        return None
    rows = []
    for key, entry in models.items():
        for method in entry["methods"]:
            name = method_key(method)
            pair = agreement_with_occlusion(entry, method)
            rows.append({"model": model_title(key), "method": method,
                         "top-row drop": stated(entry[f"deletion_{name}_top_drop"]),
                         "random-row drop": stated(entry[f"deletion_{name}_random_drop"]),
                         "top row = occlusion's": "n/a" if pair is None else stated(pair)})
    return pd.DataFrame(rows)


def believe_section(inputs: BelieveInputs, trust: dict[str, Any] | None, view: ReportView,
                    figures: Path) -> list[str]:
    """The section's Markdown lines (and its figures: Fig. 5 redrawn, and per method besides
    the paper's the transition figure, :mod:`kinodyn.report.methods`)."""
    lines = ["\n## Which explanation to believe\n",
             "First against a known truth (stage explain_benchmark: SIMULATED pushing trials, "
             "one EventNetC per task and seed, docs/pipeline.md item 18), then on this "
             "dataset's models (the trust study's deletion test).\n",
             *ground_truth_lines(inputs.benchmark)]
    real = _real_models_table(trust)
    if real is not None:
        lines += ["\n**On this dataset's models** (trust study, every seed: the mean over "
                  "the seeds and the 95% interval over test trials and seeds): the drop of the "
                  "predicted class's probability when each method's top row is deleted "
                  "(higher: the row mattered more), and how often its top row is occlusion's, "
                  "the exact per-row contribution to the logit for EventNetC:\n",
                  markdown_table(real)]
    lines += _redrawn(inputs, view.paper_runs, view.layout, figures)
    if view.views:
        lines += methods_section(view.views, view.comparison, view.compared, view.layout,
                                 view.transition, view.offsets, view.visual, TITLES, figures,
                                 view.colormap_name)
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
    return [f"\nFig. 5 (test set, seed mean) with {title} (of the gradcam stage's other "
            "methods, the first of the highest ground-truth tier), beside the paper's "
            "Grad-CAM:\n",
            figure_link(f"figures/{path.name}", f"feature utilisation, {title}") + "\n"]
