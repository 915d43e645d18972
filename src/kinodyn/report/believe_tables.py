"""The ground-truth part of the report section "Which explanation to believe"
(:mod:`kinodyn.report.believe`), top down: the tiers' sentence, the normalised components with
their intervals, the raw metrics with their chance levels and ceilings, the reliance gate's
outcome and the standard metrics, discussed from their numbers. Everything is computed from the
stage's per-seed numbers (:mod:`kinodyn.explain.groundtruth_verdict`)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from kinodyn.explain.groundtruth_verdict import COMPONENTS, ordered_methods, verdict
from kinodyn.names.methods import METHODS
from kinodyn.report.markdown import markdown_table

#: How the report names each method (:mod:`kinodyn.names.methods`).
TITLES: dict[str, str] = {name: method.title for name, method in METHODS.items()}
#: The standard metrics (kinodyn.explain.quantus_metrics): column title, and whether lower is
#: better.
STANDARD_COLUMNS: dict[str, tuple[str, bool]] = {
    "infidelity": ("infidelity", True), "emprt": ("eMPRT", False),
    "random_logit": ("Random Logit", True), "max_sensitivity": ("max-sensitivity", True),
    "sparseness": ("sparseness", False)}
#: The raw metrics of the second table: (task, metric, column title).
RAW_COLUMNS: tuple[tuple[str, str, str], ...] = tuple(
    (task, metric, f"{task} {title}") for task in ("zigzag", "edge", "offset")
    for metric, title in (("top_row_precision", "top row"), ("aup", "AUP"), ("aur", "AUR"))
) + (("shortcut", "row_agreement", "shortcut agreement with the reference"),
     ("shortcut", "detection_rate", "shortcut detection (not scored)"))


def _title(method: str) -> str:
    return TITLES.get(method, method) + (" (baseline)" if method == "random" else "")


def _interval(record: dict[str, float | None]) -> str:
    """``mean [low, high]`` (``mean`` alone without an interval)."""
    if record["low"] is None or record["high"] is None:
        return f"{record['mean']:.3f}"
    return f"{record['mean']:.3f} [{record['low']:.3f}, {record['high']:.3f}]"


def reliance_gate(benchmark: dict[str, Any]) -> dict[str, Any]:
    """The reliance gate's outcome: the threshold, the seeds whose shortcut model relies on
    the marker and those that do not, each with its accuracy drop."""
    shortcut = benchmark["tasks"]["shortcut"]
    seeds = shortcut["seeds"]
    return {"min_accuracy_drop": shortcut["min_accuracy_drop"],
            "relying": {str(s["seed"]): s["accuracy_drop"] for s in seeds if s["relies"]},
            "not_relying": {str(s["seed"]): s["accuracy_drop"] for s in seeds
                            if not s["relies"]}}


def components_table(found: dict[str, Any]) -> pd.DataFrame:
    """Per method: its tier, score and components, each ``mean [low, high]`` over seeds."""
    tier_of = {m: i + 1 for i, tier in enumerate(found["tiers"]) for m in tier}
    rows = []
    for method, record in found["methods"].items():
        intervals = record["intervals"]
        rows.append({"method": _title(method), "tier": tier_of[method],
                     "score": _interval(intervals["score"]),
                     **{c: _interval(intervals[c]) if c in intervals else "-"
                        for c in COMPONENTS}})
    return pd.DataFrame(rows)


def raw_table(benchmark: dict[str, Any]) -> pd.DataFrame:
    """Per method the mean over seeds of each raw metric (the shortcut's over the relying
    seeds only), then the rows of the chance levels and the ceilings."""
    tasks = benchmark["tasks"]
    methods = ordered_methods(tasks["zigzag"]["seeds"][0]["methods"])
    rows = []
    for method in methods:
        row: dict[str, Any] = {"method": _title(method)}
        for task, metric, column in RAW_COLUMNS:
            values = [s["methods"][method][metric] for s in tasks[task]["seeds"]
                      if s.get("relies", True)]
            row[column] = float(np.mean(values)) if values else np.nan
        rows.append(row)
    for bound in ("chance", "ceiling"):
        rows.append({"method": bound, **{column: tasks[task][bound][metric]
                                         for task, metric, column in RAW_COLUMNS}})
    return pd.DataFrame(rows)


def standard_means(benchmark: dict[str, Any]) -> dict[str, dict[str, float]]:
    """Per method the mean over seeds of each standard metric."""
    seeds = benchmark["standard"]["seeds"]
    methods = ordered_methods(seeds[0]["methods"])
    return {m: {k: float(np.mean([s["methods"][m][k] for s in seeds])) for k in STANDARD_COLUMNS}
            for m in methods}


def standard_discussion(means: dict[str, dict[str, float]], top: list[str]) -> str:
    """The standard metrics in words: each one's best method (the random map excluded),
    infidelity as a multiple of the random maps', and whether the best is in the top tier."""
    named = [m for m in means if m != "random"]
    parts, outside = [], []
    for key, (title, lower) in STANDARD_COLUMNS.items():
        best = sorted(named, key=lambda m, k=key: means[m][k] * (1 if lower else -1))[0]
        text = f"{title} ({'lower' if lower else 'higher'} is better): {TITLES.get(best, best)}"
        if key == "infidelity" and "random" in means and means["random"][key] > 0:
            text += " (as a multiple of the random maps': " + ", ".join(
                f"{TITLES.get(m, m)} {means[m][key] / means['random'][key]:.2f}x"
                for m in named) + ")"
        parts.append(text)
        if best not in top:
            outside.append(title)
    agreement = ("every one of them names a method of the top tier" if not outside else
                 f"{', '.join(outside)} name{'s' if len(outside) == 1 else ''} a method outside "
                 "the top tier, where the standard metrics and the ground truth disagree")
    return ("The standard metrics' best methods: " + "; ".join(parts) + f". Of them, "
            f"{agreement}. They are not scored: they measure how a map relates to the model "
            "(its logit, its weights, its inputs), not to the known cause.")


def _gate_lines(benchmark: dict[str, Any], found: dict[str, Any]) -> list[str]:
    gate = reliance_gate(benchmark)
    seeds = benchmark["tasks"]["shortcut"]["seeds"]
    relying = [s for s in seeds if s["relies"]]

    def listed(drops: dict[str, float]) -> str:
        return ", ".join(f"{seed} (drop {drop:.3f})" for seed, drop in drops.items())

    text = (f"**Reliance gate** (the shortcut model relies on the marker when its test accuracy "
            f"drops by at least {gate['min_accuracy_drop']:.2f} with a random marker): "
            f"{'seeds ' + listed(gate['relying']) if gate['relying'] else 'no seed'} rely")
    if gate["not_relying"]:
        one = len(gate["not_relying"]) == 1
        text += (f"; {'seed' if one else 'seeds'} {listed(gate['not_relying'])} "
                 f"{'does' if one else 'do'} not, and {'its' if one else 'their'} shortcut "
                 f"{'component is' if one else 'components are'} left out of the score")
    if relying:
        reference = np.mean([s["reference_detection_rate"] for s in relying])
        detected = {m: np.mean([s["methods"][m]["detection_rate"] for s in relying])
                    for m in found["methods"]}
        text += (f". Even where the model relies on it, row occlusion (exact for this "
                 f"network) finds the marker the largest contribution in only {reference:.0%} "
                 "of the samples; the maps name it in " + ", ".join(
                     f"{v:.0%} ({TITLES.get(m, m)})" for m, v in detected.items())
                 + ": a rate far above the reference's over-attributes to the marker, which is "
                 "why the shortcut is scored by the agreement with the reference, not by the "
                 "detection rate")
    return [text + ".\n"]


def ground_truth_lines(benchmark: dict[str, Any]) -> list[str]:
    """The ground-truth part of the section, top down (see the module)."""
    found = verdict(benchmark)
    tasks, n_seeds = benchmark["tasks"], len(benchmark["seeds"])
    best = found["recommended"]
    lines = [f"**Verdict** (tiers from paired {found['confidence']:.0%} t intervals over "
             f"{n_seeds} seed{'s' if n_seeds > 1 else ''} of the normalised score): "
             f"{found['sentence']}"
             + (f" The first of the top tier, {TITLES.get(best, best)}, is the one the numbers "
                "recommend; Fig. 4 and 5 above open with the first of these tiers among the "
                "methods the gradcam stage computed, the paper's Grad-CAM after it." if best
                else "") + "\n"]
    accuracy = {n: [s["test_accuracy"] for s in tasks[n]["seeds"]]
                for n in ("zigzag", "edge", "offset")}
    zigzag = tasks["zigzag"]
    lines.append(
        "*Planted causes* (random labels; row " + zigzag["row"] + "): zigzag in columns "
        f"{zigzag['window'][0]} .. {zigzag['window'][1] - 1} (inside every conv3 column's "
        "receptive field, relational), the same zigzag in columns "
        f"{tasks['edge']['window'][0]} .. {tasks['edge']['window'][1] - 1} (seen by the last "
        "conv3 columns only: localisable in time) and a constant offset of the label's sign in "
        f"columns {tasks['offset']['window'][0]} .. {tasks['offset']['window'][1] - 1} (each "
        "cell alone tells the label); the models' test accuracy, the lowest over seeds: "
        + ", ".join(f"{n} {min(v):.3f}" for n, v in accuracy.items())
        + f", {zigzag['seeds'][0]['n_explained']} samples explained per task and seed. "
        f"*Shortcut*: the pushing labels and a marker row equal to the label in "
        f"{tasks['shortcut']['agreement']:.0%} of the training samples, random at test.\n")
    lines += ["Normalised: (value - chance) / (ceiling - chance), 0 for a random map and 1 for "
              "the truth. Components: each planted task's mean of its normalised top-row "
              "precision, AUP and AUR; *shortcut*: the normalised share of the shortcut "
              "task's samples whose map's top row is row occlusion's (relying seeds only); "
              "*reference*: the same share on the planted tasks (their mean). Row occlusion "
              "gives the exact per-row contribution for EventNetC (rows do not interact "
              "before its linear classifier; exact for the mean-training-image baseline, which "
              "Integrated Gradients and occlusion share, so it favours them). Score: the mean "
              "of the components; mean [95 % t interval] over seeds:\n",
              markdown_table(components_table(found))]
    lines += ["\nThe raw metrics (mean over seeds) with their analytic chance levels (top row "
              "1/L; AUP: the share of true cells; AUR: the mean kept share of cells; the "
              "shortcut's agreement and detection "
              "1/(L + 1)) and ceilings:\n",
              markdown_table(raw_table(benchmark), float_format="{:.3f}".format), "\n"]
    lines += _gate_lines(benchmark, found)
    if benchmark["standard"]["seeds"]:
        means = standard_means(benchmark)
        shown = pd.DataFrame([{"method": _title(m), **{STANDARD_COLUMNS[k][0]: v
                                                         for k, v in row.items()}}
                              for m, row in means.items()])
        lines += [f"Standard metrics, not scored (zigzag task, "
                  f"{benchmark['standard']['n_samples']} samples per seed, mean over seeds): "
                  "infidelity (captum: the squared error of the map, optimally scaled, as a "
                  "predictor of the logit's change under Gaussian cell noise of 0.1), eMPRT "
                  "(Quantus: the relative rise of the map's entropy when every layer is "
                  "re-initialised), Random Logit (Quantus: the Spearman correlation with the "
                  "other class's map), max-sensitivity (captum: the largest relative change of "
                  "the map under uniform input noise of 0.02) and sparseness (Quantus: the Gini "
                  "index of |map|):\n",
                  markdown_table(shown, float_format="{:.3f}".format),
                  "\n" + standard_discussion(means, found["tiers"][0]) + "\n"]
    return lines
