"""The two checks ingest makes of the values themselves (:mod:`kinodyn.data.ingest`): a cell
far outside what the data of every trial spans stops it (:func:`check_plausible`), a gap in
``field.header.seq`` is a warning (:func:`warn_seq_gaps`)."""

from __future__ import annotations

import logging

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


#: How many times the 99.9th-percentile deviation from the median a value may lie from it.
PLAUSIBILITY_FACTOR = 1e3
#: The percentile of the absolute deviations that measures a feature's spread.
SPREAD_PERCENTILE = 99.9


def check_plausible(rows: pd.DataFrame, layout: FeatureLayout,
                    line_numbers: dict[str, dict[str, np.ndarray]],
                    factor: float = PLAUSIBILITY_FACTOR) -> None:
    """Stop at the first implausible cell of ``rows`` (trial order, then row order).

    For a feature with ``bounds``, a value outside ``[low, high]``; for the others, a value
    whose absolute deviation from the feature's median (over every trial's rows) exceeds
    ``factor`` x the :data:`SPREAD_PERCENTILE` th percentile of those deviations. One wild cell
    barely moves that percentile (in a dataset of over 1000 rows); a feature whose spread is
    0 (constant but for under 0.1 % of its rows) has no such bound. The spread is taken over
    every trial, test trials included, since ingest precedes the splits' use; a value that
    passes is not changed. ``line_numbers``: per trial, per file, each row's 1-based line.
    """
    for index, feature in enumerate(layout.features):
        values = rows[feature.name].to_numpy(dtype=np.float64)
        if feature.bounds is not None:
            low, high = feature.bounds
            bad = np.flatnonzero((values < low) | (values > high))
            rule = f"outside dataset.features[{index}].bounds [{low:g}, {high:g}]"
        else:
            median = float(np.median(values))
            deviation = np.abs(values - median)
            spread = float(np.percentile(deviation, SPREAD_PERCENTILE))
            if spread == 0:
                continue
            bad = np.flatnonzero(deviation > factor * spread)
            rule = (f"more than {factor:g} x the {SPREAD_PERCENTILE:g}th percentile "
                    f"({spread:.4g}) of the absolute deviations from the median ({median:.6g}) "
                    f"of every trial; set dataset.features[{index}].bounds if it is real")
        if bad.size:
            first = int(bad[0])
            trial, row = str(rows["trial"].iat[first]), int(rows["row"].iat[first])
            raise RawDataError(
                trial, feature.file, f"implausible {feature.name} value {float(values[first])!r}: "
                f"{rule}", line=int(line_numbers[trial][feature.file][row]),
                column=feature.column)
