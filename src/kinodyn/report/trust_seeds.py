"""The trust study over every seed (:mod:`kinodyn.explain.study`): each statement about an
analysed model as the mean over its seeds, the per-seed values beside it, and for the per-sample
statistics (top-row agreement of two methods, deletion drops) the interval over test trials and
seeds drawn as Table I's (:mod:`kinodyn.report.intervals`).

These are ``trust.<model>`` of ``metrics.json``, and what the report's trust and "Which
explanation to believe" sections print.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from kinodyn.report.intervals import format_interval, share_intervals, trial_counts
from kinodyn.report.runs import RunResult
from kinodyn.report.uncertainty import Resampling, trial_index


def method_key(name: str) -> str:
    """A method or method pair as a metrics key: ``"Grad-CAM vs Integrated Gradients"`` ->
    ``"grad-cam_vs_integrated_gradients"``."""
    return name.lower().replace(" vs ", "_vs_").replace(" ", "_")


def analysed_models(trust: dict[str, Any] | None) -> dict[str, dict[str, Any]]:
    """The analysed models' entries of the ``trust`` metrics (:func:`trust_metrics`), without
    the reduced networks' (which hold test F1 only)."""
    return {key: entry for key, entry in (trust or {}).items() if "runs" in entry}


def agreement_with_occlusion(entry: dict[str, Any], method: str) -> dict[str, Any] | None:
    """How often ``method``'s top row is row occlusion's in one model's entry (a
    :func:`seed_statistic`); None for occlusion itself."""
    name, occlusion = method_key(method), method_key("Occlusion")
    for key in (f"{name}_vs_{occlusion}_top_feature_agreement",
                f"{occlusion}_vs_{name}_top_feature_agreement"):
        if key in entry:
            return entry[key]
    return None


def seed_statistic(values: Sequence[float | None]) -> dict[str, Any]:
    """``mean`` over the seeds whose value is defined (None where none is) and ``per_seed``."""
    defined = [float(v) for v in values if v is not None]
    return {"mean": float(np.mean(defined)) if defined else None,
            "per_seed": [None if v is None else float(v) for v in values]}


def stated(entry: dict[str, Any], digits: int = 3) -> str:
    """A :func:`seed_statistic` as the report prints it, ``0.520 [0.431, 0.604]`` (its mean
    alone where it has no interval, n/a where it has none)."""
    text = "n/a" if entry["mean"] is None else f"{entry['mean']:.{digits}f}"
    if "ci95" in entry:
        text += " " + format_interval(entry["ci95"], digits)
    return text


def _per_sample(study: dict[str, Any]) -> dict[str, np.ndarray]:
    """One seed's per-sample statistics ``(N,)``, by metrics key: whether two methods' top
    rows agree, and each method's top-row and random-row deletion drop."""
    tops = {row["method"]: np.asarray(row["top_rows"], dtype=np.int64)
            for row in study["deletion"]}
    values: dict[str, np.ndarray] = {}
    for row in study["method_agreement"]:
        first, second = row["methods"].split(" vs ")
        values[f"{method_key(row['methods'])}_top_feature_agreement"] = \
            tops[first] == tops[second]
    for row in study["deletion"]:
        name = method_key(row["method"])
        values[f"deletion_{name}_top_drop"] = np.asarray(row["top_drops"], dtype=np.float64)
        values[f"deletion_{name}_random_drop"] = np.asarray(row["random_drops"],
                                                            dtype=np.float64)
    return values


def model_trust_metrics(studies: Sequence[dict[str, Any]],
                        resampling: Resampling | None) -> dict[str, Any]:
    """``trust.<model>``: one analysed model's studies, one per seed.

    ``methods`` the methods' titles; ``runs``, ``n_explained``, ``cascade_passes`` and
    ``label_randomisation_passes`` per seed; ``cascade_final_spearman``,
    ``label_randomisation_spearman`` and each method pair's ``<pair>_spearman`` as
    :func:`seed_statistic`; each pair's
    ``<pair>_top_feature_agreement`` and each method's ``deletion_<method>_top_drop`` /
    ``_random_drop`` as :func:`seed_statistic` of the per-seed sample means, with ``ci95``
    (trials and seeds resampled by ``resampling``, the model's split's) where it is given.
    """
    entry: dict[str, Any] = {
        "runs": [s["run"] for s in studies],
        "methods": [row["method"] for row in studies[0]["deletion"]],
        "n_explained": [int(s["n_explained"]) for s in studies],
        "cascade_passes": [bool(s["cascade_passes"]) for s in studies],
        "cascade_final_spearman": seed_statistic(
            [s["cascading_randomisation"][-1]["judged_spearman"] for s in studies]),
        "label_randomisation_passes": [bool(s["label_randomisation"]["passes"])
                                       for s in studies],
        "label_randomisation_spearman": seed_statistic(
            [s["label_randomisation"]["judged_spearman"] for s in studies])}
    for i, row in enumerate(studies[0]["method_agreement"]):
        entry[f"{method_key(row['methods'])}_spearman"] = seed_statistic(
            [s["method_agreement"][i]["mean_spearman"] for s in studies])
    samples = [_per_sample(s) for s in studies]
    names = list(samples[0])
    for name in names:
        entry[name] = seed_statistic([float(np.mean(seed[name])) for seed in samples])
    if resampling is not None:
        hits, totals = [], []
        for study, seed in zip(studies, samples, strict=True):
            found, total = trial_counts(
                trial_index(np.asarray(study["samples"]["trial"]), resampling.trials),
                [seed[name] for name in names], resampling)
            hits.append(found)
            totals.append(total)
        for name, bounds in zip(names, share_intervals(hits, totals, resampling), strict=True):
            entry[name]["ci95"] = bounds
    return entry


def trust_metrics(trust: dict[str, Any], model_runs: dict[str, list[RunResult]],
                  samples: dict[str, Resampling] | None) -> dict[str, Any]:
    """``trust`` of ``metrics.json``: per analysed model :func:`model_trust_metrics` (intervals
    from Table I's resampling ``samples`` of the model's split), per reduced network its test
    F1 (trained once, as the reference's first seed)."""
    out: dict[str, Any] = {}
    for key, studies in trust["models"].items():
        runs = model_runs.get(key)
        resampling = samples[runs[0].spec.split] if samples is not None and runs else None
        out[key] = model_trust_metrics(studies, resampling)
    for net in (trust.get("reduction") or {}).get("networks", []):
        out[net["model"]] = {"test_f1_0": net["test_f1_0"], "test_f1_1": net["test_f1_1"]}
    return out
