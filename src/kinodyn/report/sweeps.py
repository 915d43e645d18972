"""The sweep report's numbers: one model in each experiment of a sweep, against a reference.

A sweep is a set of DVC experiments that differ in one params key (``encode.colormap``,
``label.horizon``); each experiment is one :class:`SweepPoint` (its value of the key and its
runs of the model, one per seed, as :mod:`kinodyn.report.runs` reads them). Everything here is
pure: points in, records and frames out (:mod:`kinodyn.tools.sweep_report` reads the
experiments, :mod:`kinodyn.report.sweep_markdown` writes the report).

Intervals are the report's trial-level cluster bootstrap (docs/pipeline.md item 19), drawn per
point from its own test trials and seeds with the reference's ``aggregate.bootstrap``. The
draws depend only on the sorted trial names, the number of seeds, the resamples and the seed,
so points with the same test trials and seeds share them, and their difference to the
reference is *paired*: both F1s recomputed on the same resamples. A colormap sweep keeps the
test samples identical (pairing ``samples``); a horizon sweep keeps the trials but changes
which blocks have a label, and so the samples (pairing ``trials``: the trials and seeds are
resampled together, the samples within them differ); points with other test trials or seeds
get no difference (pairing ``None``).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from kinodyn.errors import ConfigError
from kinodyn.evaluation import OUTCOMES, f1_per_class, seed_summary, utilisation_distance
from kinodyn.names.features import FeatureLayout
from kinodyn.pipeline.params import Params
from kinodyn.report.intervals import (
    LEVEL,
    f1_difference_record,
    f1_intervals,
    utilisation_intervals,
)
from kinodyn.report.metrics import (
    main_feature_of,
    main_features_table,
    utilisation_metrics,
    utilisation_of,
)
from kinodyn.report.runs import SIDES, RunResult
from kinodyn.report.uncertainty import Resampling, draw_resampling

#: Pairing of a point's difference to the reference (see the module docstring).
SAME_SAMPLES = "samples"
SAME_TRIALS = "trials"


@dataclass(frozen=True)
class SweepPoint:
    """One experiment of a sweep.

    ``runs``: the model's runs, in ``train.seeds`` order; ``params``: the experiment's;
    ``changed``: its params (dotted keys, :func:`flatten`) that differ from its baseline
    commit's params.yaml; ``overrides``: the sweep job's Hydra overrides where known;
    ``images_md5``: the encode stage's output as its dvc.lock records it.
    """

    name: str
    commit: str
    baseline: str
    value: Any
    runs: tuple[RunResult, ...]
    params: Params
    changed: dict[str, Any]
    params_sha256: str
    overrides: tuple[str, ...] | None = None
    images_md5: str | None = None

    @property
    def label(self) -> str:
        return value_label(self.value)

    @property
    def layout(self) -> FeatureLayout:
        return self.params.dataset.layout

    @property
    def flat(self) -> dict[str, Any]:
        """The experiment's params as dotted keys."""
        return flatten(self.params.raw)


def value_label(value: Any) -> str:
    """A params value as the report names it: a string as it is, anything else as JSON
    (``3``, ``[0, 1]``, ``0.001``)."""
    return value if isinstance(value, str) else json.dumps(value)


def flatten(raw: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested params as dotted keys (``{"a": {"b": 1}}`` -> ``{"a.b": 1}``); lists are values."""
    flat: dict[str, Any] = {}
    for key, value in raw.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, Mapping) and value:
            flat.update(flatten(value, f"{dotted}."))
        else:
            flat[dotted] = value
    return flat


def param_value(flat: Mapping[str, Any], key: str, where: str) -> Any:
    """The value of dotted ``key``; a ConfigError naming ``where`` (the experiment) if absent."""
    if key not in flat:
        raise ConfigError(f"{where}: params.yaml has no {key}")
    return flat[key]


def changed_params(flat: Mapping[str, Any], baseline: Mapping[str, Any]) -> dict[str, Any]:
    """The dotted keys whose value differs from ``baseline`` (``overrides`` aside: how the
    composition was asked for), with the experiment's value (None where it has none)."""
    keys = sorted((set(flat) | set(baseline)) - {"overrides"})
    return {k: flat.get(k) for k in keys if flat.get(k) != baseline.get(k)}


def varying_keys(points: Sequence[SweepPoint]) -> list[str]:
    """Dotted params keys whose value is not the same in every point."""
    keys = sorted(set().union(*(p.flat for p in points)) - {"overrides"})
    return [k for k in keys if len({json.dumps(p.flat.get(k), sort_keys=True)
                                    for p in points}) > 1]


def order_points(points: Sequence[SweepPoint]) -> list[SweepPoint]:
    """Numeric values ascending; other values in the order given. Two points with the same
    value are refused (a sweep has one experiment per value)."""
    labels = [p.label for p in points]
    duplicate = sorted({v for v in labels if labels.count(v) > 1})
    if duplicate:
        names = [p.name for p in points if p.label in duplicate]
        raise ConfigError(f"experiments {', '.join(names)} share the value {duplicate[0]}")
    numeric = all(isinstance(p.value, int | float) and not isinstance(p.value, bool)
                  for p in points)
    return sorted(points, key=lambda p: p.value) if numeric else list(points)


def class_balance(run: RunResult) -> dict[str, dict[str, float]]:
    """Per side, the samples of class 0 and 1 and the share of class 1 (the run's own
    samples: the labels of every seed are the same)."""
    balance = {}
    for side in SIDES:
        label = np.asarray(run.sides[side].label)
        n0, n1 = int(np.count_nonzero(label == 0)), int(np.count_nonzero(label == 1))
        balance[side] = {"C=0": n0, "C=1": n1, "share_C=1": n1 / (n0 + n1) if n0 + n1 else 0.0}
    return balance


def _test_trials(point: SweepPoint) -> list[str]:
    return sorted({t for r in point.runs for t in r.sides["test"].trial.tolist()})


def pairing(point: SweepPoint, reference: SweepPoint) -> str | None:
    """How ``point``'s difference to ``reference`` is paired: :data:`SAME_SAMPLES`,
    :data:`SAME_TRIALS`, or None (other test trials or seeds: no paired difference)."""
    if [r.spec.seed for r in point.runs] != [r.spec.seed for r in reference.runs]:
        return None
    if _test_trials(point) != _test_trials(reference):
        return None
    a, b = point.runs[0].sides["test"], reference.runs[0].sides["test"]
    same = np.array_equal(a.trial, b.trial) and np.array_equal(a.block, b.block)
    return SAME_SAMPLES if same else SAME_TRIALS


def draw(point: SweepPoint, resamples: int, seed: int) -> Resampling:
    """The point's resampling of its test trials and seeds (:func:`draw_resampling`)."""
    return draw_resampling(_test_trials(point), len(point.runs), resamples, seed, LEVEL)


def f1_record(point: SweepPoint, resampling: Resampling) -> dict[str, Any]:
    """Seed-mean test F1 per class with its std, per-seed values and trial-level interval."""
    per_seed = [f1_per_class(r.sides["test"].label, r.sides["test"].predicted)
                for r in point.runs]
    record: dict[str, Any] = {"seeds": [r.spec.seed for r in point.runs]}
    for klass, bounds in enumerate(f1_intervals(list(point.runs), resampling)):
        values = [scores[klass] for scores in per_seed]
        mean, std = seed_summary(values)
        record[f"test_f1_{klass}"] = {"mean": mean, "std": std, "per_seed": values,
                                      "ci95": bounds}
    return record


def f1_difference(point: SweepPoint, reference: SweepPoint, resampling: Resampling,
                  point_record: Mapping[str, Any],
                  reference_record: Mapping[str, Any]) -> dict[str, Any] | None:
    """Seed-mean test F1 of ``point`` minus ``reference`` per class, with the interval on the
    reference's resamples (``resampling``); None where :func:`pairing` gives none."""
    paired = pairing(point, reference)
    if paired is None:
        return None
    return {"pairing": paired, **f1_difference_record(
        list(point.runs), list(reference.runs), resampling,
        [point_record[f"test_f1_{k}"]["mean"] for k in (0, 1)],
        [reference_record[f"test_f1_{k}"]["mean"] for k in (0, 1)])}


def js_to_reference(utilisation: pd.DataFrame, reference: pd.DataFrame) -> dict[str, float | None]:
    """Per outcome, the Jensen-Shannon distance (base 2) between two seed-mean test
    utilisations (:func:`~kinodyn.evaluation.utilisation_distance`, as the model
    comparison); None where either has no sample of the outcome."""
    frame = utilisation_distance(utilisation, reference)
    return {o: None if np.isnan(d) else float(d)
            for o, d in zip(frame["outcome"], frame["js_distance"], strict=True)}


def main_features(utilisation: pd.DataFrame) -> dict[str, str | None]:
    """Per outcome, the feature row most often the main reason (the first on a tie; None
    where no sample of the outcome has one), as :func:`~kinodyn.report.metrics.
    main_features_table` picks it: :func:`~kinodyn.report.metrics.main_feature_of`)."""
    chosen: dict[str, str | None] = {}
    for outcome in OUTCOMES:
        feature, share = main_feature_of(utilisation, outcome)
        chosen[outcome] = feature if share > 0 else None
    return chosen


@dataclass(frozen=True)
class SweepNumbers:
    """What the sweep report shows: ``metrics`` (its JSON) and the frames drawn from."""

    name: str
    key: str
    model: str
    reference: str
    points: list[SweepPoint]
    utilisation: dict[str, tuple[pd.DataFrame, dict[str, int]]]
    main_feature_table: pd.DataFrame
    metrics: dict[str, Any]


def experiment_record(point: SweepPoint) -> dict[str, Any]:
    """What leads back to the experiment: its name, commits, overrides and params."""
    return {"name": point.name, "commit": point.commit, "baseline": point.baseline,
            "value": point.value, "overrides": None if point.overrides is None
            else list(point.overrides), "params_sha256": point.params_sha256,
            "changed_from_baseline": point.changed}


def sweep_numbers(name: str, key: str, model: str, points: Sequence[SweepPoint],
                  reference: str, resamples: int, seed: int) -> SweepNumbers:
    """Every number of the sweep report of ``points`` (one per value of ``key``) against the
    point whose value is labelled ``reference``."""
    ordered = order_points(points)
    by_label = {p.label: p for p in ordered}
    if reference not in by_label:
        raise ConfigError(f"--reference {reference}: no experiment has {key} = {reference} "
                          f"(values: {', '.join(by_label)})")
    ref = by_label[reference]
    ref_draw = draw(ref, resamples, seed)
    ref_f1 = f1_record(ref, ref_draw)
    utilisation = {p.label: utilisation_of(list(p.runs), "test", p.layout) for p in ordered}
    intervals = {}
    per_value: dict[str, Any] = {}
    for point in ordered:
        resampling = draw(point, resamples, seed)
        record = f1_record(point, resampling)
        record["difference"] = None if point is ref else f1_difference(
            point, ref, ref_draw, record, ref_f1)
        record["class_balance"] = class_balance(point.runs[0])
        frame, totals = utilisation[point.label]
        intervals[point.label] = utilisation_intervals(list(point.runs), point.layout,
                                                       resampling)
        record["utilisation"] = {
            "test": utilisation_metrics(frame), "test_ci95": intervals[point.label],
            "test_totals": totals,
            "js_distance_to_reference": js_to_reference(frame, utilisation[reference][0])}
        record["main_feature"] = main_features(frame)
        per_value[point.label] = record
    table = main_features_table({k: v[0] for k, v in utilisation.items()}, ref.layout,
                                intervals).rename(columns={"model": key})
    metrics = {"sweep": name, "param": key, "model": model, "reference": reference,
               "values": [p.label for p in ordered],
               "bootstrap": {"resamples": resamples, "seed": seed, "level": LEVEL},
               "per_value": per_value,
               "experiments": [experiment_record(p) for p in ordered],
               "varying_params": varying_keys(ordered)}
    return SweepNumbers(name, key, model, reference, ordered, utilisation, table, metrics)


def sample_key(points: Sequence[SweepPoint],
               preferred: tuple[str, int] | None) -> tuple[str, int] | None:
    """The test sample (trial, block) drawn in every point's images: ``preferred`` (the
    reference's transition block) when every point has it, else the first common one."""
    common = None
    for point in points:
        side = point.runs[0].sides["test"]
        keys = set(zip(side.trial.tolist(), side.block.tolist(), strict=True))
        common = keys if common is None else common & keys
    if not common:
        return None
    return preferred if preferred in common else min(common)


def image_position(point: SweepPoint, sample: tuple[str, int]) -> int:
    """Row of the split's test images that holds ``sample`` (trial, block) in ``point``."""
    side = point.runs[0].sides["test"]
    hits = np.flatnonzero((side.trial == sample[0]) & (side.block == sample[1]))
    return int(side.image_index[hits[0]])
