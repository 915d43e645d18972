"""The checks of the values themselves: a cell far outside what the data spans stops it, a gap
in ``field.header.seq`` is a warning (:func:`warn_seq_gaps`).

The plausibility rule is one (:func:`plausible_limits`, tested by :func:`first_implausible`),
applied by ingest to the raw rows of every trial (:func:`check_plausible`, reference: their
median and spread) and by prediction to the rows the network sees, a trial folder's
(``kinodyn predict --trial``) or a stream's (:meth:`kinodyn.online.predictor.Predictor.push`),
against the run's training rows (:func:`scaler_limits`, reference: the range its scaler was
fitted on). A feature's configured ``bounds`` replace the rule; a feature of zero spread is
bounded too (:func:`zero_spread_scale`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import pandas as pd

from kinodyn.errors import RawDataError
from kinodyn.names.features import FeatureLayout

logger = logging.getLogger("kinodyn.data.ingest")


def seq_gaps(seq: np.ndarray) -> np.ndarray:
    """Rows ``i`` (0-based) after which ``field.header.seq`` does not go on by 1 (``(G,)``)."""
    return np.flatnonzero(np.diff(seq) != 1)


def warn_seq_gaps(trial_id: str, file: str, seq: np.ndarray, line_numbers: np.ndarray) -> None:
    """Log a warning naming the trial, rows and lines where ``seq`` (``(R,)``) skips or repeats.

    The files agree on ``seq`` row by row (checked before), so the same rows are missing from
    every file; the trial is kept whole: its blocks span the gap as if time were continuous.
    """
    gaps = seq_gaps(seq)
    if not gaps.size:
        return
    shown = "; ".join(
        f"rows {i}-{i + 1} (lines {line_numbers[i]}-{line_numbers[i + 1]}): "
        f"{seq[i]} -> {seq[i + 1]}" for i in gaps[:3].tolist())
    more = f"; and {gaps.size - 3} more" if gaps.size > 3 else ""
    logger.warning("trial %s, %s: field.header.seq is not consecutive at %d place(s): %s%s; "
                   "the rows are kept as they are, so blocks span the gap", trial_id, file,
                   gaps.size, shown, more)


#: How many times the feature's spread a value may lie from the reference's centre.
PLAUSIBILITY_FACTOR = 1e3
#: The percentile of the absolute deviations that measures a feature's spread (ingest).
SPREAD_PERCENTILE = 99.9
#: The scale, in the feature's own unit, of a feature whose whole group has zero spread and
#: whose centre is 0 (:func:`zero_spread_scale`): with the factor, +-1000 units.
UNIT_SCALE = 1.0


@dataclass(frozen=True)
class Reference:
    """What the rule measures a feature against: ``center`` and ``spread`` ``(L,)``, and how
    a message names them: ``spread_text`` with ``{spread}`` where the number goes ("the 99.9th
    percentile ({spread}) of the absolute deviations"), ``center_text`` ("median") and ``of``
    ("of every trial")."""

    center: np.ndarray
    spread: np.ndarray
    spread_text: str
    center_text: str
    of: str


@dataclass(frozen=True)
class Limits:
    """Per feature ``(L,)``: a value is implausible below ``low``, above ``high`` or further
    than ``radius`` from ``center`` (infinite where it does not apply); ``rules`` say why."""

    low: np.ndarray
    high: np.ndarray
    center: np.ndarray
    radius: np.ndarray
    rules: tuple[str, ...]

    def outside(self, values: np.ndarray) -> np.ndarray:
        """``(R, L)`` values -> ``(R, L)`` bool, True where implausible (NaN: never)."""
        values = np.asarray(values, dtype=np.float64)
        with np.errstate(invalid="ignore", over="ignore"):
            return ((values < self.low) | (values > self.high)
                    | (np.abs(values - self.center) > self.radius))


def zero_spread_scale(index: int, layout: FeatureLayout, reference: Reference) -> tuple[float,
                                                                                         str]:
    """The scale of feature ``index`` whose spread is 0, and how a message names it.

    A feature constant but for a glitch would otherwise have no bound: one 1e300 would pass
    and squash its scale. Its group's features share a unit and one visual range (that is what
    a group is), so the largest spread of the group stands in for its own; a group that is
    constant throughout falls back to the centre's magnitude, and a centre of 0 to
    :data:`UNIT_SCALE` (with the factor 1000: +-1000 units, loose for any sensor in SI units,
    tight against the glitch).
    """
    group = [i for i in range(len(layout)) if layout.features[i].group
             == layout.features[index].group]
    largest = float(max(reference.spread[i] for i in group))
    if largest > 0:
        return largest, (f"the largest spread of its group {layout.features[index].group!r} "
                         f"({largest:.4g}; its own is 0)")
    center = abs(float(reference.center[index]))
    if center > 0:
        return center, f"the magnitude of the {reference.center_text} ({center:.4g}; no spread)"
    return UNIT_SCALE, f"{UNIT_SCALE:g} unit (the feature and its group have no spread)"


def plausible_limits(layout: FeatureLayout, reference: Reference,
                     factor: float = PLAUSIBILITY_FACTOR) -> Limits:
    """The one plausibility rule: per feature of ``layout``, the values it accepts.

    A feature with configured ``bounds`` accepts ``[low, high]``; any other, the values whose
    absolute deviation from ``reference.center`` is at most ``factor`` x its spread (of zero
    spread: :func:`zero_spread_scale`). A value that passes is not changed.
    """
    n = len(layout)
    low, high = np.full(n, -np.inf), np.full(n, np.inf)
    center, radius = np.zeros(n), np.full(n, np.inf)
    rules = []
    for index, feature in enumerate(layout.features):
        if feature.bounds is not None:
            low[index], high[index] = feature.bounds
            rules.append(f"outside dataset.features[{index}].bounds "
                         f"[{feature.bounds[0]:g}, {feature.bounds[1]:g}]")
            continue
        center[index], spread = float(reference.center[index]), float(reference.spread[index])
        if spread > 0:
            scale, scale_text = spread, reference.spread_text.format(spread=f"{spread:.4g}")
        else:
            scale, scale_text = zero_spread_scale(index, layout, reference)
        radius[index] = factor * scale
        rules.append(f"more than {factor:g} x {scale_text} from the {reference.center_text} "
                     f"({center[index]:.6g}) {reference.of}; set dataset.features[{index}]"
                     ".bounds if it is real")
    return Limits(low, high, center, radius, tuple(rules))


def first_implausible(values: np.ndarray, limits: Limits) -> tuple[int, int] | None:
    """``(row, feature)`` of the first implausible cell of ``(R, L)`` values, feature by
    feature (in row order within one), or None."""
    bad = limits.outside(np.atleast_2d(values))
    for index in range(bad.shape[1]):
        rows = np.flatnonzero(bad[:, index])
        if rows.size:
            return int(rows[0]), index
    return None


def implausible_error(trial: str, layout: FeatureLayout, limits: Limits, index: int,
                      value: float, line: int, context: str = "") -> RawDataError:
    """The one-line error of an implausible ``value`` of feature ``index`` at ``line`` of its
    file in ``trial`` (ingest, a trial folder, a stream); ``context`` leads the reason (a
    stream's message seq and stamp)."""
    feature = layout.features[index]
    return RawDataError(trial, feature.file, f"{context}implausible {feature.name} value "
                        f"{float(value)!r}: {limits.rules[index]}", line=line,
                        column=feature.column)


def rows_reference(values: np.ndarray) -> Reference:
    """Ingest's reference of ``(R, L)`` raw rows: the median and the :data:`SPREAD_PERCENTILE`
    th percentile of the absolute deviations from it. One wild cell barely moves that
    percentile (in a dataset of over 1000 rows)."""
    median = np.median(values, axis=0)
    spread = np.percentile(np.abs(values - median), SPREAD_PERCENTILE, axis=0)
    return Reference(median, spread, f"the {SPREAD_PERCENTILE:g}th percentile ({{spread}}) of "
                     "the absolute deviations", "median", "of every trial")


def check_plausible(rows: pd.DataFrame, layout: FeatureLayout,
                    line_numbers: dict[str, dict[str, np.ndarray]],
                    factor: float = PLAUSIBILITY_FACTOR) -> None:
    """Stop at the first implausible cell of ``rows`` (feature by feature, then trial and row
    order) by :func:`plausible_limits` against :func:`rows_reference`.

    The spread is taken over every trial, test trials included, since ingest precedes the
    splits' use. ``line_numbers``: per trial, per file, each row's 1-based line.
    """
    values = rows[list(layout.names)].to_numpy(dtype=np.float64)
    limits = plausible_limits(layout, rows_reference(values), factor)
    found = first_implausible(values, limits)
    if found is None:
        return
    first, index = found
    trial, row = str(rows["trial"].iat[first]), int(rows["row"].iat[first])
    line = int(line_numbers[trial][layout.features[index].file][row])
    raise implausible_error(trial, layout, limits, index, values[first, index], line)


def scaler_limits(data_min: np.ndarray, data_max: np.ndarray, layout: FeatureLayout, run: str,
                  factor: float = PLAUSIBILITY_FACTOR) -> Limits:
    """Prediction's limits of the values the network sees (:func:`network_values`), against
    the relative rows of the run's training trials: the centre and half of the range ``(L,)``
    its scaler was fitted on (:class:`kinodyn.data.scaling.MinMaxScaler`). A relative
    feature's value in a block's first row is a one-row step, so the range spans steps of the
    training trials' size; a training row far outside would have squashed the scaler itself."""
    reference = Reference((data_min + data_max) / 2,
                          (data_max - data_min) / 2, "the half range ({spread})",
                          "midrange", f"of run {run}'s training rows (its scaler)")
    return plausible_limits(layout, reference, factor)


def network_values(features: np.ndarray, layout: FeatureLayout) -> np.ndarray:
    """``(R, L)`` raw rows -> what prediction checks: a relative feature's step from the row
    before (the value it has in the first row of a block; NaN in row 0, not checked), the
    others as they are. A step, not the position, since a position is only ever seen made
    relative, and a glitch then stands out at its own row."""
    values = np.array(features, dtype=np.float64, copy=True)
    for index in layout.relative_rows:
        values[1:, index] = np.diff(features[:, index])
        values[0, index] = np.nan
    return values
