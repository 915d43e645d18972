"""When the model saw it coming: lead time and false alarms (docs/pipeline.md item 20), and the
timeline figure of one trial (raw signals, P(C = 1) with the true label, the main feature of
each block, the moment the prediction switched against the moment the inhibition happened).

Per trial the inputs are the predicted samples in block order: ``block`` (relative block
numbers), ``label`` and ``predicted`` (C = 1: inhibited H blocks ahead), and ``ends_ns``, the
stamp of the last row of every relative block of the trial (:func:`block_ends`).
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from kinodyn.evaluation import main_feature
from kinodyn.names.architectures import model_title
from kinodyn.names.features import FeatureLayout
from kinodyn.pipeline.artifacts import read_npz
from kinodyn.pipeline.params import Params
from kinodyn.report.baselines import BASELINE_TITLES
from kinodyn.report.figures import _save, feature_label
from kinodyn.report.markdown import figure_link, markdown_table
from kinodyn.report.runs import RunResult, SideResult, by_model

if TYPE_CHECKING:
    from kinodyn.learn.baselines import BaselinePrediction, SplitBaselines

logger = logging.getLogger(__name__)

#: Size in inches of a timeline figure (1000 x 800 pixels at the figures' DPI).
TIMELINE_SIZE: tuple[float, float] = (10.0, 8.0)
NANOSECONDS = 1e9
#: The y-axis label of each of the paper's feature groups, with its unit: the positions are
#: drawn as their change from the trial's first row (the blocks' Δp sum to it), u is the
#: admittance controller's reference force f_ref.
GROUP_AXES: dict[str, str] = {"displacement": "position − start (m)", "force": "force (N)",
                              "input": "u = f_ref (N)",
                              "joint_velocity": "joint velocity (rad/s)"}


@dataclass(frozen=True)
class TrialLead:
    """One trial's events: ``onset`` the block of the first inhibition seen to begin (None:
    none), ``warned`` the block of the first correct C = 1 prediction of it (None: missed),
    lead in blocks and seconds (NaN when missed), its alarms and false alarms, and the seconds
    its predicted blocks span."""

    onset: int | None
    warned: int | None
    lead_blocks: float
    lead_seconds: float
    alarms: int
    false_alarms: int
    seconds: float


def block_ends(stamp_ns: np.ndarray, block_size: int) -> np.ndarray:
    """``(n,)`` stamp of the last row of each relative block of a trial's rows ``(R,)`` (relative
    block k is raw block k + 1: rows (k + 1) M .. (k + 2) M - 1)."""
    n = len(stamp_ns) // block_size - 1
    return np.asarray(stamp_ns, dtype=np.int64)[(np.arange(n) + 2) * block_size - 1]


def trial_lead(block: np.ndarray, label: np.ndarray, predicted: np.ndarray, horizon: int,
               ends_ns: np.ndarray) -> TrialLead:
    """Lead time and alarms of one trial (docs/pipeline.md item 20)."""
    block, label, predicted = (np.asarray(a, dtype=np.int64) for a in (block, label, predicted))
    rises = np.flatnonzero((label[1:] == 1) & (label[:-1] == 0)) + 1
    onset = warned = None
    lead_blocks = lead_seconds = float("nan")
    if rises.size:
        first = int(rises[0])
        onset = int(block[first]) + horizon
        run_end = first + int(np.argmax(np.r_[label[first:], 0] == 0))
        hits = np.flatnonzero(predicted[first:run_end] == 1)
        if hits.size:
            warned = int(block[first + hits[0]])
            lead_blocks = float(onset - warned)
            lead_seconds = float(ends_ns[onset] - ends_ns[warned]) / NANOSECONDS
    starts = (predicted == 1) & np.r_[True, predicted[:-1] == 0]
    block_ns = float(np.median(np.diff(ends_ns))) if len(ends_ns) > 1 else 0.0
    seconds = (float(ends_ns[block[-1]] - ends_ns[block[0]]) + block_ns) / NANOSECONDS
    return TrialLead(onset, warned, lead_blocks, lead_seconds, int(starts.sum()),
                     int((starts & (label == 0)).sum()), seconds)


def lead_text(lead: TrialLead) -> str:
    """``lead 2 blocks (0.081 s)``, ``inhibition not foreseen`` or ``no inhibition onset``."""
    if lead.onset is None:
        return "no inhibition onset"
    if lead.warned is None:
        return "inhibition not foreseen"
    return f"lead {lead.lead_blocks:g} blocks ({lead.lead_seconds:.3f} s)"


def lead_summary(leads: Sequence[TrialLead]) -> dict[str, float | int]:
    """Over trials: counts, median and interquartile range (25th, 75th percentile, numpy's
    linear interpolation) of the lead in blocks and seconds, false alarms per minute."""
    warned = [lead for lead in leads if lead.warned is not None]
    summary: dict[str, float | int] = {
        "trials": len(leads), "with_onset": sum(lead.onset is not None for lead in leads),
        "warned": len(warned)}
    for unit in ("blocks", "seconds"):
        values = np.array([getattr(lead, f"lead_{unit}") for lead in warned], dtype=np.float64)
        quartiles = np.percentile(values, [25, 50, 75]) if values.size else [float("nan")] * 3
        summary.update({f"lead_{unit}_q25": float(quartiles[0]),
                        f"lead_{unit}_median": float(quartiles[1]),
                        f"lead_{unit}_q75": float(quartiles[2])})
    minutes = sum(lead.seconds for lead in leads) / 60
    summary["false_alarms"] = sum(lead.false_alarms for lead in leads)
    summary["false_alarms_per_minute"] = (summary["false_alarms"] / minutes if minutes
                                          else float("nan"))
    return summary


@dataclass(frozen=True)
class Timeline:
    """What one trial's figure draws. ``row_s`` ``(R,)`` and ``features`` ``(R, L)``: the raw
    rows (positions drawn from their first value); per predicted block ``(n,)``: ``end_s``,
    ``probability`` P(C = 1), ``label`` (-1: unknown), ``main`` image row (-1: none)."""

    title: str
    row_s: np.ndarray
    features: np.ndarray
    groups: tuple[tuple[int, ...], ...]
    names: tuple[str, ...]
    relative_rows: tuple[int, ...]
    group_names: tuple[str, ...]
    signal_names: tuple[str, ...]
    end_s: np.ndarray
    probability: np.ndarray
    label: np.ndarray
    main: np.ndarray
    switch_s: float | None
    onset_s: float | None


def axis_label(group: str) -> str:
    """The y-axis label of a feature group's panel, with its unit where the group is one of
    the paper's (:data:`GROUP_AXES`), else the group's name."""
    return GROUP_AXES.get(group, group.replace("_", " "))


def plot_timeline(timeline: Timeline, path: str | os.PathLike[str]) -> None:
    """One trial's timeline (1000 x 800 px): a panel per feature group (a position as its
    change from the trial's first row, named and labelled so), P(C = 1) with the true label
    shaded, and the main-feature strip; dashed: the switch, solid: the inhibition."""
    t = timeline
    fig = Figure(figsize=TIMELINE_SIZE)
    axes = fig.subplots(len(t.groups) + 2, 1, sharex=True,
                        gridspec_kw={"height_ratios": [1.0] * len(t.groups) + [1.2, 1.0]})
    for ax, group, group_name in zip(axes, t.groups, t.group_names, strict=False):
        for row in group:
            values = t.features[:, row]
            if row in t.relative_rows:
                values = values - values[0]
            ax.plot(t.row_s, values, linewidth=0.8, label=feature_label(t.signal_names[row]))
        ax.legend(loc="upper right", fontsize=7, ncol=len(group))
        ax.set_ylabel(axis_label(group_name), fontsize=8)
    ax = axes[-2]
    known = t.label >= 0
    ax.fill_between(t.end_s, 0, 1, where=known & (t.label == 1), step="post", alpha=0.2,
                    color="#d62728", label="true C = 1")
    ax.step(t.end_s, t.probability, where="post", color="black", label="P(C = 1)")
    ax.axhline(0.5, color="grey", linewidth=0.5)
    ax.set_ylim(0, 1)
    ax.set_ylabel("P(C = 1)", fontsize=8)
    ax.legend(loc="upper left", fontsize=7)
    strip = np.zeros((len(t.names), len(t.main)))
    chosen = t.main >= 0
    strip[t.main[chosen], np.flatnonzero(chosen)] = 1
    edges = np.r_[t.end_s, t.end_s[-1] + np.median(np.diff(t.end_s))] if len(t.end_s) > 1 \
        else np.r_[t.end_s, t.end_s + 1]
    axes[-1].pcolormesh(edges, np.arange(len(t.names) + 1), strip, cmap="Greys", vmin=0, vmax=1)
    axes[-1].set_yticks(np.arange(len(t.names)) + 0.5, [feature_label(n) for n in t.names],
                        fontsize=6)
    axes[-1].invert_yaxis()
    axes[-1].set_ylabel("main feature", fontsize=8)
    axes[-1].set_xlabel("time from the trial's first row (s)")
    for ax in axes:
        if t.switch_s is not None:
            ax.axvline(t.switch_s, color="#1f77b4", linestyle="--", linewidth=1)
        if t.onset_s is not None:
            ax.axvline(t.onset_s, color="#d62728", linewidth=1)
    fig.suptitle(t.title, fontsize=10)
    _save(fig, path)


def seeds_lead_summary(per_seed: Sequence[Sequence[TrialLead]]) -> dict[str, float | int]:
    """:func:`lead_summary` over every seed's trials pooled (the lead's quartiles over every
    warned onset of every seed, false alarms per minute over every seed's minutes), with the
    counts per seed: ``trials`` of one seed, ``with_onset``, ``warned`` and ``false_alarms``
    the seeds' mean; ``seeds`` their number."""
    summary = lead_summary([lead for leads in per_seed for lead in leads])
    n = len(per_seed)
    summary["trials"] = len(per_seed[0])
    for key in ("with_onset", "warned", "false_alarms"):
        summary[key] = summary[key] / n if n > 1 else summary[key]
    summary["seeds"] = n
    return summary


def _count(value: float | int) -> str:
    """A count or a seeds' mean count: ``8``, ``8.3``."""
    return f"{value:.1f}".removesuffix(".0")


def lead_table(rows: dict[str, dict[str, float | int]]) -> pd.DataFrame:
    """The report's table: one row per model title of :func:`lead_summary` numbers (``n/a``
    for the lead of a row that warned of nothing)."""
    def quartiles(s: dict[str, float | int], unit: str, digits: int) -> str:
        if not s["warned"]:
            return "n/a"
        return (f"{s[f'lead_{unit}_median']:.{digits}f} [{s[f'lead_{unit}_q25']:.{digits}f}, "
                f"{s[f'lead_{unit}_q75']:.{digits}f}]")

    records = []
    for title, s in rows.items():
        records.append({
            "model": title, "test trials": s["trials"],
            "with an onset": _count(s["with_onset"]), "warned": _count(s["warned"]),
            "lead, blocks: median [IQR]": quartiles(s, "blocks", 1),
            "lead, s: median [IQR]": quartiles(s, "seconds", 3),
            "false alarms / min": s["false_alarms_per_minute"]})
    return pd.DataFrame.from_records(records)


def run_leads(side: SideResult | BaselinePrediction, ends: dict[str, np.ndarray],
              horizon: int) -> dict[str, TrialLead]:
    """:func:`trial_lead` of every trial of one run's (or a baseline's) test side (trials in
    their order)."""
    leads = {}
    for trial in dict.fromkeys(side.trial.tolist()):
        rows = side.trial == trial
        leads[trial] = trial_lead(side.block[rows], side.label[rows], side.predicted[rows],
                                  horizon, ends[trial])
    return leads


def trial_timeline(title: str, trial_rows: pd.DataFrame, block: np.ndarray,
                   probability: np.ndarray, label: np.ndarray, main: np.ndarray,
                   lead: TrialLead, layout: FeatureLayout, block_size: int) -> Timeline:
    """The :class:`Timeline` of one trial from its ingest rows and its predicted blocks."""
    stamps = trial_rows["stamp_ns"].to_numpy(np.int64)
    ends = block_ends(stamps, block_size)
    start = int(stamps[0])

    def seconds(at: int | None) -> float | None:
        return None if at is None else float(ends[at] - start) / NANOSECONDS

    return Timeline(
        title=title, row_s=(stamps - start) / NANOSECONDS,
        features=trial_rows[list(layout.names)].to_numpy(np.float64), groups=layout.groups,
        names=layout.block_names, relative_rows=layout.relative_rows,
        group_names=tuple(layout.features[rows[0]].group for rows in layout.groups),
        signal_names=layout.names,
        end_s=(ends[block] - start) / NANOSECONDS, probability=probability, label=label,
        main=main, switch_s=seconds(lead.warned), onset_s=seconds(lead.onset))


def timeline_section(runs: Sequence[RunResult], params: Params, rows: pd.DataFrame,
                     explanations: Path, figures: Path,
                     baselines: dict[str, SplitBaselines] | None = None,
                     ) -> tuple[list[str], dict[str, Any]]:
    """The report's section (lead-time table, two test trials' timelines) and its metrics,
    over every seed of each model of ``aggregate.compared`` (:func:`seeds_lead_summary`; the
    timelines drawn are the first model's first seed), and for the ``baselines`` of
    the first compared model's split (its rows titled ``baseline: <name>``); ``rows`` is
    ingest's rows table (stamps and raw signals)."""
    seeds = by_model(list(runs))
    firsts = {model: model_runs[0] for model, model_runs in seeds.items()}
    # as every section: the compared models that were trained (a model may be left out)
    compared = [m for m in (params.aggregate.compared if params.aggregate is not None else ())
                if m in firsts]
    if not compared:
        return [], {"lead_time": {}}
    layout, block_size, label = params.dataset.layout, params.encode.block_size, params.label
    grouped = dict(tuple(rows.groupby("trial", sort=False)))
    ends = {trial: block_ends(frame["stamp_ns"].to_numpy(np.int64), block_size)
            for trial, frame in grouped.items()}
    summaries, lines = {}, ["\n## When the model saw it coming\n"]
    lines.append("Lead time: blocks (and seconds) from the first correct C = 1 prediction to "
                 "the block whose own displacement shows the inhibition; false alarms: "
                 "predictions that switch to C = 1 while no inhibition is due within H blocks "
                 "(docs/pipeline.md item 20). Over every test trial and seed: the lead's "
                 "quartiles over every warned onset of every seed, the counts per seed (their "
                 "mean)" + ("; the baselines on every test sample of the same split"
                            if baselines else "") + ":\n")
    drawn: list[str] = []
    for key in compared:
        run = firsts[key]
        horizon = label.horizon_of(run.spec.split)
        side = run.sides["test"]
        leads = run_leads(side, ends, horizon)
        summaries[model_title(key)] = seeds_lead_summary(
            [list(leads.values())] + [list(run_leads(r.sides["test"], ends, horizon).values())
                                      for r in seeds[key][1:]])
        if drawn:
            continue
        logits = read_npz(run.spec.run.explanation(explanations), ("test_logits",))["test_logits"]
        probability = _softmax_positive(logits)
        shown = [t for t, lead in leads.items() if lead.onset is not None][:2] or list(leads)[:2]
        for trial in shown:
            mask = side.trial == trial
            lead = leads[trial]
            name = f"timeline_{run.spec.run_id}_{trial.replace('/', '_')}.png"
            plot_timeline(trial_timeline(
                f"{model_title(key)} ({run.spec.run_id}), test trial {trial}: "
                f"{lead_text(lead)}", grouped[trial],
                side.block[mask], probability[mask], side.label[mask],
                main_feature(side.maps[mask]), lead, layout, block_size), figures / name)
            drawn.append(figure_link(f"figures/{name}", f"timeline of test trial {trial}"))
    split = firsts[compared[0]].spec.split
    if baselines and split in baselines:
        for name, prediction in baselines[split].by_name.items():
            leads = run_leads(prediction, ends, label.horizon_of(split))
            summaries[f"baseline: {BASELINE_TITLES[name]}"] = seeds_lead_summary(
                [list(leads.values())])
    lines.append(markdown_table(lead_table(summaries)))
    lines.append("\nDashed blue: the first correct C = 1 prediction; solid red: the inhibition; "
                 "the bottom strip marks each block's main feature (Grad-CAM).\n")
    lines.extend(drawn)
    metrics = {title: {k: None if isinstance(v, float) and math.isnan(v) else v
                       for k, v in numbers.items()} for title, numbers in summaries.items()}
    return lines, {"lead_time": metrics}


def _softmax_positive(logits: np.ndarray) -> np.ndarray:
    """P(C = 1) of ``(N, 2)`` logits, in float64."""
    shifted = np.asarray(logits, dtype=np.float64)
    shifted = shifted - shifted.max(axis=1, keepdims=True)
    exp = np.exp(shifted)
    return exp[:, 1] / exp.sum(axis=1)
