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

- **The hidden-state oracle** (simulated data only) is the same boosted trees on what only the
  simulator knows (:func:`hidden_state_features`): whether the box is stuck at the end of block
  k and for how much of it, its speed, the contact force against the force that would break it
  away and how fast it rises, the commanded velocity now, over the H blocks ahead and at
  the row the label reads (the plan is the robot's own), and how long the block the label
  reads lasts (its rows are the controller's ticks, whose rate wanders). It says how far the
  labels are foreseeable at all; no image model can be expected above it.

All predict the samples the models predict (one per labelled block of the test side, the
labels table's rows), so their F1 pairs with a model's on the same test trials.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.metrics import f1_score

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


def fitted_trees(features: np.ndarray, labels: np.ndarray) -> HistGradientBoostingClassifier:
    """The boosted trees of every baseline here (:data:`BOOSTING`), fitted on ``features``
    ``(N, F)`` and ``labels`` ``(N,)``."""
    model = HistGradientBoostingClassifier(**BOOSTING)  # type: ignore[arg-type]
    return model.fit(features, labels)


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

    model = fitted_trees(features(train_blocks, train_samples), train_samples["label"].to_numpy())
    predicted = model.predict(features(test_blocks, test_samples)).astype(np.int64)
    return BaselinePrediction("block_summaries", test_samples["trial"].to_numpy(),
                              test_samples["block"].to_numpy(),
                              test_samples["label"].to_numpy(), predicted)


def trees_f1(train: tuple[np.ndarray, np.ndarray],
             test: tuple[np.ndarray, np.ndarray]) -> tuple[float, float]:
    """``(train F1 C=1, test F1 C=1)`` of the boosted trees (:func:`fitted_trees`) fitted on
    ``train`` = ``(features, labels)`` and applied to both sides."""
    model = fitted_trees(*train)
    first, second = (float(f1_score(labels, model.predict(features), pos_label=1,
                                    zero_division=0.0)) for features, labels in (train, test))
    return first, second


#: How many label permutations make the chance level of :func:`rows_summary_f1`.
CHANCE_PERMUTATIONS = 5


@dataclass(frozen=True)
class RowsF1:
    """What a few image rows alone let the block-summary trees learn (:func:`rows_summary_f1`):
    ``(train F1 C=1, test F1 C=1)`` on the rows and the same pair for each label permutation."""

    rows: tuple[float, float]
    chance: tuple[tuple[float, float], ...]

    @property
    def gap(self) -> float:
        """Train minus test F1 C=1 on the rows."""
        return self.rows[0] - self.rows[1]

    @property
    def chance_gaps(self) -> np.ndarray:
        """``(P,)``: the gap with the labels permuted, one per permutation."""
        return np.array([train - test for train, test in self.chance])

    @property
    def beyond_chance(self) -> float:
        """The gap minus its mean with the labels permuted: what the rows let the trees learn of
        the training trials that neither carries over to the test trials nor is the trees
        fitting anything at all."""
        return self.gap - float(self.chance_gaps.mean())


def rows_summary_f1(train_blocks: BlockSet, train_samples: pd.DataFrame, test_blocks: BlockSet,
                    test_samples: pd.DataFrame, scaler: MinMaxScaler, rows: tuple[int, ...],
                    permutations: int = CHANCE_PERMUTATIONS) -> RowsF1:
    """How well the image rows ``rows`` alone let the block-summary model (:func:`summary_model`'s
    trees) learn the training trials and how much of it carries over to the test trials: the
    ``(train F1 C=1, test F1 C=1)`` pair on :func:`block_summaries` of those rows of the scaled
    blocks, and its chance level: the same trees on the same features with each side's labels
    permuted (permutation ``k`` from ``default_rng([0, k])``, training side first).

    With the labels permuted no feature can say anything of them, so the chance pairs are the
    gap the trees open by fitting whatever they are given; it depends on the trees' capacity and
    on the share of inhibited samples, not on the rows. A gap beyond it is rows that tell the
    training trials (or their stretches) apart rather than the stalls."""
    def features(blocks: BlockSet, samples: pd.DataFrame) -> np.ndarray:
        scaled = scaler.transform(blocks.values[samples["image_index"].to_numpy()])
        return block_summaries(scaled[:, :, list(rows)])

    train = (features(train_blocks, train_samples), train_samples["label"].to_numpy())
    test = (features(test_blocks, test_samples), test_samples["label"].to_numpy())
    chance = []
    for k in range(permutations):
        rng = np.random.default_rng([0, k])
        chance.append(trees_f1((train[0], rng.permutation(train[1])),
                               (test[0], rng.permutation(test[1]))))
    return RowsF1(trees_f1(train, test), tuple(chance))


#: The columns of :func:`hidden_state_features`.
HIDDEN_STATE: tuple[str, ...] = (
    "stuck", "stuck_share", "box_velocity", "breakaway_ratio", "breakaway_margin", "force_rise",
    "v_d", "plan_mean", "plan_min", "plan_max", "plan_commanded", "v_d_at_label",
    "commanded_at_label", "ramp_end_at_label", "label_block_s", "sliding_travel",
    "commanded_travel")


def hidden_state_features(state: dict[str, np.ndarray], index: int, blocks: np.ndarray,
                          block_size: int, horizon: int) -> np.ndarray:
    """``(N, 14)`` float64 :data:`HIDDEN_STATE` of trial ``index`` of the simulator's hidden-state
    table (:func:`kinodyn.data.simulated_files.contact_table`, rows ``(R,)`` per trial) for the
    samples of relative blocks ``blocks`` ``(N,)``.

    The box at block k's last row ``r = (k + 2) M - 1``: whether it is stuck, the share of the
    block's rows it is stuck, its speed (m/s), the contact force over the static limit (0 where
    the limit is 0) and the limit minus the force (N), and the force's rise over the block
    (N). The plan, which the robot knows ahead: the commanded velocity at ``r`` (m/s); over
    the rows ``r + 1 .. r + H M`` its mean, minimum and maximum and the share of them a phase
    commands; at the label's row ``r + H M`` the velocity, whether a phase commands it and
    whether it is in a phase's final ramp. The controller's clock (``time_s``, each row's
    time): how long the block the label reads lasts (s; its rows are ticks, not a fixed
    time), and that duration times the box's speed now and times the velocity commanded at the
    label's row (m): the travel the label's threshold is held against."""
    blocks = np.asarray(blocks, dtype=np.int64)
    now = (blocks + 2) * block_size - 1
    ahead = now + horizon * block_size
    stuck, force = state["stuck"][index], state["contact_force"][index]
    limit, v_d = state["static_limit"][index][now], state["v_d"][index]
    window = now[:, None] - np.arange(block_size)[None, :]
    coming = now[:, None] + np.arange(1, horizon * block_size + 1)[None, :]
    ratio = np.divide(force[now], limit, out=np.zeros(len(now)), where=limit > 0)
    commanded = state["phase"][index] >= 0
    time_s = state["time_s"][index]
    label_block_s = time_s[ahead] - time_s[ahead - block_size]
    speed = state["box_velocity"][index][now]
    return np.column_stack([
        stuck[now], stuck[window].mean(axis=1), speed, ratio,
        limit - force[now], force[now] - force[now - block_size + 1], v_d[now],
        v_d[coming].mean(axis=1), v_d[coming].min(axis=1), v_d[coming].max(axis=1),
        commanded[coming].mean(axis=1), v_d[ahead], commanded[ahead],
        state["ramp_end"][index][ahead], label_block_s, speed * label_block_s,
        v_d[ahead] * label_block_s]).astype(np.float64)


def hidden_state_oracle(state: dict[str, np.ndarray], train_samples: pd.DataFrame,
                        test_samples: pd.DataFrame, block_size: int) -> BaselinePrediction:
    """The hidden-state oracle (module docstring): boosted trees (:data:`BOOSTING`) on
    :func:`hidden_state_features` of the training side's samples, applied to the test side's;
    ``state`` the simulator's hidden-state table, whose ``trial`` names the samples' trials."""
    position = {str(trial): i for i, trial in enumerate(state["trial"].tolist())}

    def features(samples: pd.DataFrame) -> np.ndarray:
        parts = [np.zeros((0, len(HIDDEN_STATE)))]
        for trial, group in samples.groupby("trial", sort=False):
            if str(trial) not in position:
                raise ValueError(f"trial {trial}: not in the simulator's hidden-state table")
            parts.append(hidden_state_features(state, position[str(trial)],
                                               group["block"].to_numpy(), block_size,
                                               int(group["horizon"].iloc[0])))
        return np.concatenate(parts)

    # sorted, each trial's samples are consecutive: the features come in the frame's order
    train, test = (samples.sort_values(["trial", "block"], kind="stable")
                   for samples in (train_samples, test_samples))
    model = fitted_trees(features(train), train["label"].to_numpy())
    predicted = model.predict(features(test)).astype(np.int64)
    return BaselinePrediction("hidden_state", test["trial"].to_numpy(), test["block"].to_numpy(),
                              test["label"].to_numpy(), predicted)


@dataclass(frozen=True)
class SplitBaselines:
    """The baselines' predictions of one split's test side (the oracle on simulated data)."""

    split: str
    persistence: BaselinePrediction
    block_summaries: BaselinePrediction
    hidden_state: BaselinePrediction | None = None

    @property
    def by_name(self) -> dict[str, BaselinePrediction]:
        """The baselines by name, in the report's order."""
        found = {"persistence": self.persistence, "block_summaries": self.block_summaries}
        if self.hidden_state is not None:
            found["hidden_state"] = self.hidden_state
        return found


def split_baselines(split: str, blocks: dict[str, BlockSet], samples: pd.DataFrame,
                    scaler: MinMaxScaler, row: int, threshold: float,
                    state: dict[str, np.ndarray] | None = None) -> SplitBaselines:
    """Persistence and the block-summary model of one split, and with the simulator's
    hidden-state table ``state`` the oracle: ``blocks`` its sides' relative blocks ``(N, M, L)``
    (:func:`kinodyn.data.splits.side_blocks`), ``samples`` its labels rows (both sides, a
    ``side`` column), ``scaler`` its training scaler, ``row`` and ``threshold`` the label
    rule's feature row and threshold."""
    sides = {side: samples[samples["side"] == side] for side in ("train", "test")}
    block_size = blocks["test"].values.shape[1]
    return SplitBaselines(
        split, persistence(blocks["test"], sides["test"], row, threshold),
        summary_model(blocks["train"], sides["train"], blocks["test"], sides["test"], scaler),
        None if state is None else hidden_state_oracle(state, sides["train"], sides["test"],
                                                       block_size))
