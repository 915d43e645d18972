"""The report's first section, for a reader who reads one screen: Table I against the paper,
every model against the baselines, which explanation to believe and how sure, the main
features under it, and the lead time; every sentence computed from the numbers of the sections
below it, none written in.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from kinodyn.evaluation import OUTCOMES
from kinodyn.explain.groundtruth_verdict import verdict
from kinodyn.names.architectures import model_title
from kinodyn.names.methods import method_title
from kinodyn.report.baselines import verdict_lines
from kinodyn.report.metrics import main_feature_of, utilisation_of
from kinodyn.report.trust_seeds import agreement_with_occlusion, analysed_models

if TYPE_CHECKING:
    from kinodyn.report.believe import BelieveInputs
    from kinodyn.report.metrics import ReportNumbers


def table_line(numbers: ReportNumbers, paper_f1: dict[str, dict[str, Any]]) -> str | None:
    """How many of the paper's test F1 values lie inside the report's 95 % intervals, and which
    do not; None when the paper reports none of these models."""
    inside, outside = 0, []
    for model in numbers.model_runs:
        paper = paper_f1.get(model, {}).get("test")
        if not paper:
            continue
        for k in (0, 1):
            low, high = numbers.metrics["scores"][model][f"test_f1_{k}"]["ci95"]
            if low <= paper[k] <= high:
                inside += 1
            else:
                mean = numbers.metrics["scores"][model][f"test_f1_{k}"]["mean"]
                outside.append(f"{model_title(model)}'s C={k} ({paper[k]:.2f}; here {mean:.2f} "
                               f"[{low:.2f}, {high:.2f}])")
    total = inside + len(outside)
    if not total:
        return None
    return (f"**Table I against the paper.** {inside} of the paper's {total} test F1 values "
            f"{'lies' if inside == 1 else 'lie'} inside this report's trial-level 95 % intervals"
            + (": every one." if not outside else "; not " + ", ".join(outside) + ".") + "\n")


def explanation_lines(believe: BelieveInputs, numbers: ReportNumbers) -> list[str]:
    """Which explanation method the ground-truth benchmark puts first (and how sure: its
    tiers), and the main feature per outcome of each compared model under the method drawn
    for this report (the paper's Grad-CAM where none other is)."""
    found = verdict(believe.benchmark)
    n_seeds = len(believe.benchmark["seeds"])
    lines = [f"**Which explanation to believe.** The ground-truth benchmark over {n_seeds} "
             f"seeds (tiers from paired 95 % intervals): {found['sentence']}\n"]
    method = believe.drawn
    runs = believe.drawn_runs if method is not None else None
    if runs is None:
        method, runs = believe.cam_methods[0], {m: numbers.model_runs[m]
                                                for m in numbers.compared}
    if not runs:
        return lines
    symbols = numbers.layout.symbol_of
    parts = []
    for model, model_runs in runs.items():
        utilisation = utilisation_of(model_runs, "test", numbers.layout)[0]
        found_features = []
        for outcome in OUTCOMES:
            feature, share = main_feature_of(utilisation, outcome)
            if share > 0:
                found_features.append(f"{outcome} {symbols[feature]} ({share:.0%})")
        parts.append(f"{model_title(model)}: " + ", ".join(found_features))
    lines.append(f"**The main features under {method_title(method)}** (the feature row that "
                 "most often holds a sample's largest map cell, per outcome, seed mean): "
                 + "; ".join(parts) + ".\n")
    return lines


def _share(entry: dict[str, Any]) -> str:
    """A seed-mean share with its interval, as ``52% [45%, 60%]``."""
    text = f"{entry['mean']:.0%}"
    if "ci95" in entry:
        text += f" [{entry['ci95'][0]:.0%}, {entry['ci95'][1]:.0%}]"
    return text


def reference_line(trust: dict[str, Any] | None) -> str | None:
    """How often each method's top row is row occlusion's on the trust study's models (the
    ``trust`` metrics, :mod:`kinodyn.report.trust_seeds`: seed mean and interval over trials
    and seeds); None without a trust study."""
    models = analysed_models(trust)
    if not models:
        return None
    parts = []
    for method in next(iter(models.values()))["methods"]:
        shares = []
        for key, entry in models.items():
            pair = agreement_with_occlusion(entry, method)
            if pair is not None and pair["mean"] is not None:
                shares.append(f"{model_title(key)} {_share(pair)}")
        if shares:
            parts.append(f"{method} " + ", ".join(shares))
    if not parts:
        return None
    return ("**Against the exact reference on this dataset's models** (the trust study, every "
            "seed): how often a method's top row is row occlusion's, the exact per-row "
            "contribution to the logit for EventNetC (seed mean [95 % interval over test trials "
            "and seeds]): " + "; ".join(parts) + ".\n")


def lead_line(lead_time: dict[str, Any]) -> str | None:
    """The median lead of each row of the lead-time table (models and baselines)."""
    parts = [f"{title} {entry['lead_blocks_median']:.1f} blocks "
             f"({entry['lead_seconds_median']:.3f} s; {entry['warned']:.3g} of "
             f"{entry['with_onset']:.3g} onsets warned)"
             for title, entry in lead_time.items()
             if entry.get("lead_blocks_median") is not None]
    if not parts:
        return None
    return ("**Lead time** (median over the test trials' warned onsets, every seed): "
            + "; ".join(parts) + ".\n")


def summary_section(numbers: ReportNumbers, paper_f1: dict[str, dict[str, Any]],
                    believe: BelieveInputs | None,
                    lead_time: dict[str, Any] | None) -> list[str]:
    """The report's ``## Summary`` lines (empty when there is nothing to summarise)."""
    lines: list[str] = []
    table = table_line(numbers, paper_f1)
    if table:
        lines.append(table)
    if numbers.baselines is not None:
        lines += verdict_lines(numbers.baselines, {m: model_title(m) for m in numbers.model_runs})
    if believe is not None:
        lines += explanation_lines(believe, numbers)
    reference = reference_line(numbers.metrics.get("trust"))
    if reference:
        lines.append(reference)
    lead = lead_line(lead_time or {})
    if lead:
        lines.append(lead)
    return ["## Summary\n", *lines] if lines else []
