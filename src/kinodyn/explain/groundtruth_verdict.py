"""The ground-truth benchmark's verdict (docs/pipeline.md item 18): every metric normalised
between its chance level and its ceiling, one score per method and seed, intervals over the
seeds and tiers from paired intervals; computed from the stage's per-seed numbers
(explain_benchmark.json, :func:`kinodyn.explain.groundtruth_tasks.run_benchmark`), never
written in.

*Normalised*: ``(value - chance) / (ceiling - chance)``: 0 is a random map, 1 the truth.
*Components* of a seed's score, each normalised: per planted task (``zigzag``, ``edge``,
``offset``) the mean of its top-row precision, AUP and AUR; ``shortcut``, the share of the
shortcut task's samples whose map names row occlusion's top row (only at a seed whose model
relies on the marker: the reliance gate); ``reference``, the same agreement with row occlusion
(the exact per-row contribution) on the planted tasks, their mean. The shortcut's detection
rate (how often the map names the marker) is not scored: its ceiling of 1 rewards naming the
marker on samples where the model's own decomposition says another row decided, and the maps
that name it most do so far more often than row occlusion does. The *score* is the mean of the
components present, so every task weighs alike whatever its metrics' ranges.

*Intervals*: Student's t interval (95 %) of the mean over seeds, ``mean +- t(n-1) s / sqrt(n)``.
Not the bootstrap: with 5 seeds a percentile bootstrap has only 126 distinct resamples and
is too narrow by about ``sqrt((n-1)/n)`` (it uses the plug-in standard deviation); the t
interval is exact for normal per-seed scores and the seeds' means (of 64 samples each) are
near normal. One seed has no interval (None).

*Tiers*: two methods are compared by the t interval of their paired per-seed differences of
score (paired: the same seed's data, models and samples). A *beats* B when that interval lies
above 0. Tier 1 holds the methods no other beats; tier 2 those no other of the rest beats, and
so on. Inside a tier no method beats another (indistinguishable); a method is in a lower tier
only because some method above beats it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy import stats

from kinodyn.names.methods import ALL_METHODS, method_title

CONFIDENCE = 0.95
#: The planted tasks' metrics, averaged (normalised) into the task's component.
PLANTED_METRICS: tuple[str, ...] = ("top_row_precision", "aup", "aur")
#: The components of a seed's score, in the report's order.
COMPONENTS: tuple[str, ...] = ("zigzag", "edge", "offset", "shortcut", "reference")


def normalised(value: float, chance: float, ceiling: float) -> float:
    """``(value - chance) / (ceiling - chance)``: 0 at chance, 1 at the ceiling."""
    return (value - chance) / (ceiling - chance)


def t_interval(values: list[float] | np.ndarray,
               confidence: float = CONFIDENCE) -> dict[str, float | None]:
    """``{mean, low, high}``: Student's t interval of the mean of ``values`` ``(n,)``;
    ``low`` and ``high`` None for n < 2."""
    array = np.asarray(values, dtype=np.float64)
    mean = float(array.mean())
    if len(array) < 2:
        return {"mean": mean, "low": None, "high": None}
    half = (float(stats.t.ppf(0.5 + confidence / 2, len(array) - 1))
            * float(array.std(ddof=1)) / math.sqrt(len(array)))
    return {"mean": mean, "low": mean - half, "high": mean + half}


def ordered_methods(methods: Any) -> list[str]:
    """``methods`` in :data:`ALL_METHODS` order (others after, sorted), the random map last."""
    order = [m for m in ALL_METHODS if m in methods and m != "random"]
    order += sorted(m for m in methods if m not in order and m != "random")
    return order + (["random"] if "random" in methods else [])


def _normalised_metrics(task: dict[str, Any], record: dict[str, Any]) -> dict[str, float]:
    return {k: normalised(v, task["chance"][k], task["ceiling"][k]) for k, v in record.items()
            if k in task["chance"]}


def seed_components(benchmark: dict[str, Any]) -> dict[str, list[dict[str, float]]]:
    """Per method, per seed (in ``benchmark["seeds"]`` order): each normalised metric
    (``<task>.<metric>``), the components and ``score``."""
    tasks = benchmark["tasks"]
    methods = ordered_methods(tasks["zigzag"]["seeds"][0]["methods"])
    result: dict[str, list[dict[str, float]]] = {m: [] for m in methods}
    for i, _ in enumerate(benchmark["seeds"]):
        for method in methods:
            row: dict[str, float] = {}
            agreements = []
            for name, task in tasks.items():
                seed = task["seeds"][i]
                values = _normalised_metrics(task, seed["methods"][method])
                row |= {f"{name}.{k}": v for k, v in values.items()}
                if name == "shortcut":
                    if seed["relies"]:
                        row["shortcut"] = values["row_agreement"]
                else:
                    row[name] = float(np.mean([values[k] for k in PLANTED_METRICS]))
                    agreements.append(values["row_agreement"])
            row["reference"] = float(np.mean(agreements))
            row["score"] = float(np.mean([row[c] for c in COMPONENTS if c in row]))
            result[method].append(row)
    return result


def beats(first: list[float], second: list[float]) -> dict[str, Any]:
    """The paired t interval of ``first - second`` (per seed) and whether it lies above 0
    (``beats``) or below (``beaten``)."""
    interval = t_interval(np.subtract(first, second))
    low, high = interval["low"], interval["high"]
    return {**interval, "beats": low is not None and low > 0,
            "beaten": high is not None and high < 0}


def tiers(scores: dict[str, list[float]]) -> list[list[str]]:
    """Tiers of the methods from their per-seed ``scores`` (paired over the seeds; see the
    module): each tier in ``scores``' order."""
    left = list(scores)
    found = []
    while left:
        top = [m for m in left
               if not any(beats(scores[o], scores[m])["beats"] for o in left if o != m)]
        found.append(top)
        left = [m for m in left if m not in top]
    return found


def _names(methods: list[str]) -> str:
    titles = [method_title(m) for m in methods]
    return titles[0] if len(titles) == 1 else ", ".join(titles[:-1]) + " and " + titles[-1]


def tiers_sentence(found: list[list[str]], scores: dict[str, list[float]]) -> str:
    """The verdict in words, from the tiers and the paired comparisons: per tier, which
    methods below it each of its methods is better than (its paired interval above 0) and
    which it is indistinguishable from."""
    parts = []
    for i, tier in enumerate(found):
        lower = [m for t in found[i + 1:] for m in t]
        subject = (f"{_names(tier)} are indistinguishable from each other"
                   if len(tier) > 1 else f"{method_title(tier[0])} is")
        if not lower:
            parts.append(f"{subject}{',' if len(tier) > 1 else ''} last")
            continue
        better = {m: [o for o in lower if beats(scores[m], scores[o])["beats"]] for m in tier}
        if all(better[m] == better[tier[0]] for m in tier):
            parts.append(subject + (" and" if len(tier) > 1 else "")
                         + _against(better[tier[0]], lower, i == 0))
        else:
            clauses = [f"{method_title(m)} is{_against(better[m], lower, False)}"
                       for m in tier if better[m]]
            rest = [m for m in tier if not better[m]]
            if rest:
                clauses.append(f"{_names(rest)} {'are' if len(rest) > 1 else 'is'} "
                               f"indistinguishable from {_names(lower)}")
            parts.append(subject + "; " + "; ".join(clauses))
    return "; ".join(parts) + "."


def _against(better: list[str], lower: list[str], first: bool) -> str:
    """" better than X, indistinguishable from Y" (X: ``better``, Y: the rest of ``lower``)."""
    same = [m for m in lower if m not in better]
    if not better:
        return f" indistinguishable from {_names(same)}"
    text = (" better than all the others" if first and not same
            else f" better than {_names(better)}")
    return text + (f", indistinguishable from {_names(same)}" if same else "")


def verdict(benchmark: dict[str, Any]) -> dict[str, Any]:
    """Per method the per-seed components and their intervals, the pairwise paired
    comparisons, the tiers and the sentence (``explain_benchmark.*`` of metrics.json)."""
    per_seed = seed_components(benchmark)
    scores = {m: [r["score"] for r in rows] for m, rows in per_seed.items()}
    methods = {}
    for method, rows in per_seed.items():
        keys = [k for k in rows[0] if all(k in r for r in rows)]
        keys += [k for k in COMPONENTS if k not in keys and any(k in r for r in rows)]
        methods[method] = {
            "per_seed": rows,
            "intervals": {k: t_interval([r[k] for r in rows if k in r]) for k in keys}}
    pairs = {f"{a} - {b}": beats(scores[a], scores[b]) for a in scores for b in scores
             if a != b}
    found = tiers(scores)
    ranked = [m for tier in found for m in tier if m != "random"]
    return {"confidence": CONFIDENCE, "interval": "Student t over seeds", "methods": methods,
            "pairs": pairs, "tiers": found, "sentence": tiers_sentence(found, scores),
            "recommended": ranked[0] if ranked else None}
