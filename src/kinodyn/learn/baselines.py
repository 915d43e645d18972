"""Baselines for Table I: what a model must beat before its score says it learned anything.

- **Persistence** predicts that the state H blocks ahead is the state of the current block:
  sample k (block k, label = whether block k + H is inhibited) is predicted inhibited when
  block k itself is (``|feature|`` at its last row at most the label threshold,
  :func:`kinodyn.data.labels.inhibited_blocks`). The network sees block k in its own image, so
  this is the rule it could learn first. For k >= H the current state is also the label of
  sample k - H of the same trial, which is how it can be checked from the labels table alone.
- **Block summaries** is a model without images: scikit-learn's histogram gradient boosting on
  five summaries per feature of each scaled relative block (mean, standard deviation, minimum,
  maximum, last minus first row), trained on the split's training side with fixed
  hyperparameters (nothing is chosen, so no protocol can leak the test side into it). Without
  early stopping, with every feature considered at every split and fewer training samples than
  the binning subsamples (200,000), the trees draw nothing at random: one fit stands for every
  seed (``random_state`` is fixed all the same).

Both predict the samples the models predict (one per labelled block of the test side, the
labels table's rows), so their F1 pairs with a model's on the same test trials.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from sklearn.ensemble import HistGradientBoostingClassifier

from kinodyn.data.blocks import BlockSet
from kinodyn.data.labels import inhibited_blocks
from kinodyn.data.scaling import MinMaxScaler

#: The summaries of one feature over a block's M rows, in the order of the summary columns.
SUMMARIES: tuple[str, ...] = ("mean", "std", "min", "max", "change")
#: The boosted trees' fixed hyperparameters (scikit-learn's defaults, early stopping off: it
#: would carve a validation set of its own at random).
BOOSTING: dict[str, object] = {"max_iter": 100, "learning_rate": 0.1, "max_leaf_nodes": 31,
                               "early_stopping": False, "random_state": 0}


@dataclass(frozen=True)
class BaselinePrediction:
    """A baseline's predictions of one side's samples: ``predicted`` ``(N,)`` in {0, 1}, in
    the order of the labels rows it was given (their ``trial``, ``block``, ``label``)."""

    name: str
    trial: np.ndarray
    block: np.ndarray
    label: np.ndarray
    predicted: np.ndarray


def persistence(blocks: BlockSet, samples: pd.DataFrame, row: int,
                threshold: float) -> BaselinePrediction:
    """Persistence on the samples ``samples`` (labels rows of one split side, whose
    ``image_index`` indexes ``blocks``, that side's relative blocks ``(N, M, L)``): each
    predicted as its own block's state; ``row`` the label feature's image row."""
    state = inhibited_blocks(blocks.values, row, threshold).astype(np.int64)
    index = samples["image_index"].to_numpy()
    return BaselinePrediction("persistence", samples["trial"].to_numpy(),
                              samples["block"].to_numpy(), samples["label"].to_numpy(),
                              state[index])


def shifted_labels(samples: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """Persistence from the labels alone: for each sample k with a sample k - H in the same
    trial, that sample's label (the state of block k); ``(mask (N,), predicted (mask.sum(),))``.
    The first H samples of each trial have none."""
    horizon = int(samples["horizon"].iloc[0])
    labels = samples.set_index(["trial", "block"])["label"]
    earlier = pd.MultiIndex.from_arrays([samples["trial"], samples["block"] - horizon])
    found = labels.reindex(earlier)
    mask = found.notna().to_numpy()
    return mask, found.to_numpy()[mask].astype(np.int64)


def block_summaries(values: np.ndarray) -> np.ndarray:
    """``(N, M, L)`` scaled relative blocks -> ``(N, L * 5)`` float64: per feature its
    :data:`SUMMARIES` over the block's rows, feature-major (feature 0's five, then 1's, ...)."""
    values = np.asarray(values, dtype=np.float64)
    columns = [values.mean(axis=1), values.std(axis=1), values.min(axis=1), values.max(axis=1),
               values[:, -1, :] - values[:, 0, :]]
    return np.stack(columns, axis=2).reshape(len(values), -1)


def summary_model(train_blocks: BlockSet, train_samples: pd.DataFrame, test_blocks: BlockSet,
                  test_samples: pd.DataFrame, scaler: MinMaxScaler) -> BaselinePrediction:
    """The block-summary model trained on the training side's samples and applied to the test
    side's: boosted trees (:data:`BOOSTING`) on :func:`block_summaries` of the blocks scaled by
    the split's training ``scaler``."""
    def features(blocks: BlockSet, samples: pd.DataFrame) -> np.ndarray:
        return block_summaries(scaler.transform(blocks.values[samples["image_index"]
                                                               .to_numpy()]))

    model = HistGradientBoostingClassifier(**BOOSTING)  # type: ignore[arg-type]
    model.fit(features(train_blocks, train_samples), train_samples["label"].to_numpy())
    predicted = model.predict(features(test_blocks, test_samples)).astype(np.int64)
    return BaselinePrediction("block_summaries", test_samples["trial"].to_numpy(),
                              test_samples["block"].to_numpy(),
                              test_samples["label"].to_numpy(), predicted)


@dataclass(frozen=True)
class SplitBaselines:
    """Both baselines' predictions of one split's test side."""

    split: str
    persistence: BaselinePrediction
    block_summaries: BaselinePrediction

    @property
    def by_name(self) -> dict[str, BaselinePrediction]:
        """The baselines by name, in the report's order."""
        return {"persistence": self.persistence, "block_summaries": self.block_summaries}


def split_baselines(split: str, blocks: dict[str, BlockSet], samples: pd.DataFrame,
                    scaler: MinMaxScaler, row: int, threshold: float) -> SplitBaselines:
    """Persistence and the block-summary model of one split: ``blocks`` its sides' relative
    blocks ``(N, M, L)`` (:func:`kinodyn.data.splits.side_blocks`), ``samples`` its labels rows
    (both sides, a ``side`` column), ``scaler`` its training scaler, ``row`` and ``threshold``
    the label rule's feature row and threshold."""
    sides = {side: samples[samples["side"] == side] for side in ("train", "test")}
    return SplitBaselines(
        split, persistence(blocks["test"], sides["test"], row, threshold),
        summary_model(blocks["train"], sides["train"], blocks["test"], sides["test"], scaler))
