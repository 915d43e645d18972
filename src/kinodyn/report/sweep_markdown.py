"""The sweep report's Markdown, from :class:`~kinodyn.report.sweeps.SweepNumbers`.

No timestamp and no path of the machine: the same experiments give the same bytes.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import pandas as pd

from kinodyn.evaluation import OUTCOME_CONVENTION, OUTCOMES, format_mean_std
from kinodyn.names.architectures import model_title
from kinodyn.names.protocols import OPTIMISTIC
from kinodyn.report.intervals import format_interval
from kinodyn.report.markdown import figure_link, markdown_table
from kinodyn.report.sweeps import SAME_SAMPLES, SAME_TRIALS, SweepNumbers

#: How a difference was paired, as the F1 table says it.
PAIRING_TEXT: dict[str | None, str] = {
    SAME_SAMPLES: "the same test samples",
    SAME_TRIALS: "the same test trials and seeds (other samples)",
    None: "none: other test trials or seeds",
}


def _difference_cell(difference: dict[str, Any] | None, klass: int) -> str:
    if difference is None:
        return "—"
    entry = difference[f"test_f1_{klass}"]
    mark = " *" if entry["excludes_zero"] else ""
    return f"{entry['difference']:+.3f} {format_interval(entry['ci95'], 3)}{mark}"


def f1_frame(numbers: SweepNumbers) -> pd.DataFrame:
    """The F1 table: per value, seed mean ± std and interval per class, the difference to the
    reference with its interval, and how it was paired."""
    rows = []
    for point in numbers.points:
        record = numbers.metrics["per_value"][point.label]
        is_reference = point.label == numbers.reference
        row: dict[str, Any] = {numbers.key: point.label + (" (reference)" if is_reference
                                                            else "")}
        for k in (0, 1):
            entry = record[f"test_f1_{k}"]
            row[f"test F1 C={k}"] = format_mean_std(entry["mean"], entry["std"])
            row[f"C={k} 95 % CI"] = format_interval(entry["ci95"])
        for k in (0, 1):
            row[f"C={k} − {numbers.reference}"] = ("—" if is_reference
                                                   else _difference_cell(record["difference"], k))
        row["paired over"] = ("—" if is_reference else PAIRING_TEXT[
            None if record["difference"] is None else record["difference"]["pairing"]])
        rows.append(row)
    return pd.DataFrame(rows)


def balance_frame(numbers: SweepNumbers) -> pd.DataFrame:
    rows = []
    for point in numbers.points:
        balance = numbers.metrics["per_value"][point.label]["class_balance"]
        row: dict[str, Any] = {numbers.key: point.label}
        for side in ("train", "test"):
            counts = balance[side]
            row[f"{side} C=0"] = counts["C=0"]
            row[f"{side} C=1"] = counts["C=1"]
            row[f"{side} share C=1"] = f"{counts['share_C=1']:.1%}"
        rows.append(row)
    return pd.DataFrame(rows)


def distance_frame(numbers: SweepNumbers) -> pd.DataFrame:
    rows = []
    for point in numbers.points:
        distances = numbers.metrics["per_value"][point.label]["utilisation"][
            "js_distance_to_reference"]
        rows.append({numbers.key: point.label, **{o: distances[o] for o in OUTCOMES}})
    return pd.DataFrame(rows)


def _short(commit: str) -> str:
    return commit[:12]


def experiments_frame(numbers: SweepNumbers) -> pd.DataFrame:
    rows = []
    for point in numbers.points:
        rows.append({numbers.key: point.label, "experiment": f"`{point.name}`",
                     "commit": f"`{_short(point.commit)}`",
                     "baseline": f"`{_short(point.baseline)}`",
                     "overrides": "—" if point.overrides is None
                     else " ".join(f"`{o}`" for o in point.overrides),
                     "params SHA-256": f"`{_short(point.params_sha256)}`"})
    return pd.DataFrame(rows)


def _sections(keys: Sequence[str]) -> str:
    """Dotted keys cut to their first two parts, each once: ``models.c1, models.p, …``."""
    return ", ".join(f"`{k}`" for k in dict.fromkeys(".".join(k.split(".")[:2])
                                                      for k in keys)) or "none"


def _introduction(numbers: SweepNumbers) -> list[str]:
    first = numbers.points[0]
    params = first.params
    seeds = ", ".join(str(r.spec.seed) for r in first.runs)
    kind = "SIMULATED" if params.dataset.simulated else "real"
    bootstrap = numbers.metrics["bootstrap"]
    lines = [f"# Sweep `{numbers.name}`: what `{numbers.key}` changes\n"]
    if params.train is not None and params.train.selection in OPTIMISTIC:
        lines.append("> **OPTIMISTIC.** The test set chose each run's epoch.\n")
    lines.append(
        f"{len(numbers.points)} DVC experiments of {model_title(numbers.model)} "
        f"(`{numbers.model}`) on the {kind} {params.dataset.name} data, "
        f"{first.runs[0].spec.split} split, seeds {seeds}, one per value of "
        f"`{numbers.key}`: {', '.join(p.label for p in numbers.points)} (reference "
        f"{numbers.reference}). Written by `kinodyn sweep-report` from the "
        "experiments' own commits and cached outputs; the last section names them. Every "
        f"interval is the trial-level 95 % cluster bootstrap ({bootstrap['resamples']} "
        f"resamples of the test trials and the seeds, seed {bootstrap['seed']}; "
        "docs/pipeline.md item 19); a difference whose interval excludes 0 is marked `*`.\n")
    return lines


def sweep_markdown(numbers: SweepNumbers, figures: dict[str, str], command: str,
                   sample: tuple[str, int] | None) -> str:
    """The report; ``figures`` maps ``f1``, ``utilisation`` and (where drawn) ``samples`` to
    paths relative to the report's folder; ``command`` is the command that regenerates it."""
    key, reference = numbers.key, numbers.reference
    lines = _introduction(numbers)
    lines += ["## Test F1 per class\n",
              f"Seed mean ± std, its interval, and the difference to {reference} (seed mean "
              "minus seed mean) with its interval, recomputed on the same resamples as the "
              "reference's where the two share test trials and seeds.\n",
              markdown_table(f1_frame(numbers)),
              figure_link(figures["f1"], f"test F1 per class against {key}") + "\n"]
    pairings = {(numbers.metrics["per_value"][p.label]["difference"] or {}).get("pairing")
                for p in numbers.points if p.label != reference}
    if SAME_TRIALS in pairings:
        lines.append(f"Changing `{key}` changes which blocks of a trial are samples, so those "
                     "differences are paired over the test trials and the seeds only, not "
                     "sample by sample.\n")
    lines += ["## Class balance\n",
              "Samples of each class in the model's train and test sides (its first seed; "
              "every seed has the same).\n",
              markdown_table(balance_frame(numbers)),
              "## Feature utilisation\n",
              "The main feature of each outcome (the row most often holding the Grad-CAM "
              "maximum: its seed-mean share of the outcome's test samples and interval), and "
              "the Jensen-Shannon distance (base 2: 0 the same, 1 disjoint) of each outcome's "
              f"utilisation to {reference}'s, as the report's model comparison computes it. "
              f"{OUTCOME_CONVENTION}\n",
              markdown_table(numbers.main_feature_table),
              markdown_table(distance_frame(numbers), float_format="{:.3f}".format),
              figure_link(figures["utilisation"], f"test utilisation per value of {key}") + "\n"]
    if "samples" in figures and sample is not None:
        lines += ["## One test sample in each experiment\n",
                  f"Test trial {sample[0]}, block {sample[1]}, from each experiment's own "
                  "images (stage encode): as the network sees it and as drawn for people.\n",
                  figure_link(figures["samples"], f"test sample in each {key}") + "\n"]
    varying = numbers.metrics["varying_params"]
    common = sorted(set.intersection(*(set(p.changed) for p in numbers.points)) - set(varying))
    lines += ["## Recorded experiments\n",
              markdown_table(experiments_frame(numbers)),
              f"The experiments differ from one another in {_sections(varying)}; besides, "
              f"every one differs from its baseline commit in {_sections(common)} (every key "
              "and value: the JSON's `experiments`). One experiment back in the "
              "workspace: `dvc exp apply <experiment>`; its params: `git show "
              "<commit>:params.yaml`. This report again, from the same experiments:\n",
              f"```bash\n{command}\n```\n"]
    return "\n".join(lines)
