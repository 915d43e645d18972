"""Figures of the evaluation: feature utilisation (paper Fig. 5/7), transitions (Fig. 4), curves.

Every function draws on its own :class:`matplotlib.figure.Figure` (no pyplot, no global backend
state) and writes one PNG at :data:`DPI` without the "Software" metadata entry, atomically, so
that drawing the same data twice gives the same bytes. Figure sizes are fixed (no tight bounding
box), so the pixel size of each figure is known in advance; each docstring gives it.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import matplotlib
import numpy as np
import pandas as pd
from matplotlib import patheffects
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from kinodyn.evaluation import OUTCOMES, outcomes
from kinodyn.pipeline.artifacts import atomic_path
from kinodyn.pipeline.rules import colormap

#: Resolution of every PNG, dots per inch.
DPI: int = 100
#: Bar colour of each outcome.
OUTCOME_COLOURS: dict[str, str] = {
    "TP": "#2ca02c",
    "TN": "#1f77b4",
    "FP": "#ff7f0e",
    "FN": "#d62728",
}
#: Size in inches of one utilisation panel (the single plot, or one row of the grid).
UTILISATION_PANEL: tuple[float, float] = (9.0, 3.0)
#: Size in inches of one transition cell; the figure adds :data:`TRANSITION_MARGIN`.
TRANSITION_CELL: tuple[float, float] = (3.0, 2.5)
#: Extra width (row and tick labels) and height (legend) of a transition figure, inches.
TRANSITION_MARGIN: tuple[float, float] = (1.5, 0.5)
#: Size in inches of the training-curves figure.
CURVES_SIZE: tuple[float, float] = (12.0, 4.0)
#: Grad-CAM levels drawn as contour lines over a transition cell, and their line widths.
GRADCAM_LEVELS: tuple[float, ...] = (0.25, 0.5, 0.75)
GRADCAM_WIDTHS: tuple[float, ...] = (0.8, 1.6, 2.8)

_PNG_METADATA: dict[str, str | None] = {"Software": None}


def feature_label(name: str) -> str:
    r"""Math-text label of a feature name: ``dp_x`` -> ``$\Delta p_x$``, ``F_y`` -> ``$F_y$``,
    ``qd_1`` -> ``$\dot{q}_1$`` (a one-letter base followed by ``d`` is a time derivative).

    Names without an underscore are returned unchanged.
    """
    base, sep, sub = name.partition("_")
    if not sep:
        return name
    if base == "dp":
        base = r"\Delta p"
    elif len(base) == 2 and base[0].isalpha() and base[1] == "d":
        base = rf"\dot{{{base[0]}}}"
    return f"${base}_{{{sub}}}$"


def _save(fig: Figure, path: str | os.PathLike[str]) -> None:
    """Write ``fig`` as PNG at :data:`DPI` without software metadata, atomically."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=DPI, metadata=_PNG_METADATA)


def _utilisation_totals(
    utilisation: pd.DataFrame, totals: Mapping[str, int] | None
) -> dict[str, int]:
    """Sample count of each outcome: ``totals`` if given, else the per-outcome sum of counts.

    The sum is the outcome's sample count for :func:`kinodyn.evaluation.feature_utilisation`,
    where every sample has exactly one main feature.
    """
    if totals is not None:
        missing = [name for name in OUTCOMES if name not in totals]
        if missing:
            raise ValueError(f"totals lacks outcomes {missing}")
        return {name: int(totals[name]) for name in OUTCOMES}
    sums = utilisation.groupby("outcome", sort=False)["count"].sum()
    return {name: int(sums.get(name, 0)) for name in OUTCOMES}


def _check_utilisation(utilisation: pd.DataFrame) -> None:
    missing = {"outcome", "feature", "count", "share"} - set(utilisation.columns)
    if missing:
        raise ValueError(f"utilisation frame lacks columns {sorted(missing)}")
    unknown = set(utilisation["outcome"]) - set(OUTCOMES)
    if unknown:
        raise ValueError(f"unknown outcomes {sorted(unknown)}; expected {OUTCOMES}")


def _draw_utilisation(
    ax: Axes, utilisation: pd.DataFrame, title: str, totals: Mapping[str, int] | None
) -> None:
    """Grouped bars on ``ax``: x = features (frame order), one bar per outcome, y = share in %."""
    _check_utilisation(utilisation)
    counts = _utilisation_totals(utilisation, totals)
    features = list(dict.fromkeys(utilisation["feature"]))
    table = utilisation.pivot(index="outcome", columns="feature", values="share")
    table = table.reindex(index=list(OUTCOMES), columns=features).fillna(0.0)
    x = np.arange(len(features), dtype=np.float64)
    width = 0.8 / len(OUTCOMES)
    for k, name in enumerate(OUTCOMES):
        offset = (k - (len(OUTCOMES) - 1) / 2) * width
        ax.bar(
            x + offset,
            table.loc[name].to_numpy(np.float64) * 100.0,
            width=width,
            color=OUTCOME_COLOURS[name],
            label=f"{name} (n={counts[name]})",
        )
    ax.set_xticks(x, [feature_label(feature) for feature in features])
    ax.set_xlim(-0.6, len(features) - 0.4)
    ax.set_ylim(0.0, 100.0)
    ax.set_ylabel("share of outcome (%)")
    ax.set_title(title)
    ax.grid(axis="y", color="0.85", linewidth=0.8)
    ax.set_axisbelow(True)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, title="outcome")


def plot_utilisation(
    utilisation: pd.DataFrame,
    title: str,
    path: str | os.PathLike[str],
    totals: Mapping[str, int] | None = None,
) -> None:
    """Write the feature-utilisation bar chart of one model (paper Fig. 5/7) to ``path``.

    ``utilisation`` is a :func:`kinodyn.evaluation.feature_utilisation` frame (columns
    outcome, feature, count, share). The legend shows each outcome's sample count: ``totals``
    if given, else the per-outcome sum of ``count`` (which is the sample count for that frame).
    The y axis is 0-100 % so that figures of different models compare directly. PNG of
    ``UTILISATION_PANEL * DPI`` pixels (900 x 300).
    """
    fig = Figure(figsize=UTILISATION_PANEL, layout="constrained")
    _draw_utilisation(fig.add_subplot(), utilisation, title, totals)
    _save(fig, path)


def plot_utilisation_grid(
    utilisations: Mapping[str, pd.DataFrame],
    path: str | os.PathLike[str],
    totals: Mapping[str, Mapping[str, int]] | None = None,
) -> None:
    """Write one utilisation panel per model, stacked vertically (paper Fig. 5 a/b/c).

    ``utilisations`` maps model name (the panel title) to its utilisation frame, drawn in the
    mapping's order; ``totals`` optionally maps model name to its per-outcome sample counts (see
    :func:`plot_utilisation`). PNG of ``9 x (3 * n_models)`` inches at :data:`DPI`
    (900 x 300 n pixels).
    """
    if not utilisations:
        raise ValueError("no utilisation frames to plot")
    width, height = UTILISATION_PANEL
    fig = Figure(figsize=(width, height * len(utilisations)), layout="constrained")
    axes = fig.subplots(len(utilisations), 1, squeeze=False)[:, 0]
    for ax, (model, frame) in zip(axes, utilisations.items(), strict=True):
        _draw_utilisation(ax, frame, model, None if totals is None else totals[model])
    _save(fig, path)


_HALO = [patheffects.withStroke(linewidth=1.5, foreground="white")]


def _draw_saliency(ax: Axes, saliency: np.ndarray) -> None:
    """Grad-CAM ``(L, M)`` in [0, 1] over an image on ``ax``: contour lines and the maximum cell.

    Contours are black with a white halo, so they read on any colour of the image beneath; the
    cell of the map's maximum (the main feature, first in row-major order on ties) is boxed.
    """
    n_rows, n_cols = saliency.shape
    if n_rows > 1 and n_cols > 1 and float(saliency.max() - saliency.min()) > 0.0:
        contours = ax.contour(
            np.arange(n_cols), np.arange(n_rows), saliency, levels=list(GRADCAM_LEVELS),
            colors="black", linewidths=list(GRADCAM_WIDTHS),
        )
        contours.set_path_effects(_HALO)
    row, col = np.unravel_index(int(np.argmax(saliency)), saliency.shape)
    ax.add_patch(
        Rectangle(
            (col - 0.5, row - 0.5), 1.0, 1.0, fill=False, edgecolor="black", linewidth=2.0,
            path_effects=[patheffects.withStroke(linewidth=4.0, foreground="white")],
        )
    )


def _saliency_legend_handles(method: str = "Grad-CAM") -> list[Line2D | Rectangle]:
    """Legend entries explaining :func:`_draw_saliency` for the maps of ``method``."""
    handles: list[Line2D | Rectangle] = [
        Line2D([], [], color="black", linewidth=width, path_effects=_HALO,
               label=f"{method} = {level:g}")
        for level, width in zip(GRADCAM_LEVELS, GRADCAM_WIDTHS, strict=True)
    ]
    handles.append(
        Rectangle((0, 0), 1, 1, fill=False, edgecolor="black", linewidth=2.0,
                  label=f"{method} maximum (main feature)")
    )
    return handles


@dataclass(frozen=True)
class TransitionRow:
    """One model's view of K consecutive blocks of a transition.

    ``visual``: ``(K, 3, L, M)`` visual kinodynamic images, RGB in [0, 1], channels first;
    ``maps``: ``(K, L, M)`` Grad-CAM maps normalised to [0, 1] (for a sequence model, e.g. the
    average over its input images); ``predictions`` and ``labels``: ``(K,)`` classes in {0, 1}.
    """

    model: str
    visual: np.ndarray
    maps: np.ndarray
    predictions: np.ndarray
    labels: np.ndarray

    def __post_init__(self) -> None:
        visual = np.asarray(self.visual)
        maps = np.asarray(self.maps)
        if visual.ndim != 4 or visual.shape[1] != 3:
            raise ValueError(f"{self.model}: visual must be (K, 3, L, M), got {visual.shape}")
        if maps.shape != (visual.shape[0], *visual.shape[2:]):
            raise ValueError(
                f"{self.model}: maps {maps.shape} do not match visual images {visual.shape}"
            )
        k = visual.shape[0]
        if np.shape(self.predictions) != (k,) or np.shape(self.labels) != (k,):
            raise ValueError(
                f"{self.model}: predictions {np.shape(self.predictions)} and labels "
                f"{np.shape(self.labels)} must be ({k},)"
            )


def plot_transition(
    rows: Sequence[TransitionRow],
    block_labels: Sequence[str],
    path: str | os.PathLike[str],
    feature_names: Sequence[str],
    method: str = "Grad-CAM",
    colormap_name: str | None = None,
) -> None:
    """Write a transition figure (paper Fig. 4): one row per model, one column per block.

    Each cell shows the visual image with the map of ``method`` (the legend's name for it)
    over it as contour lines at
    :data:`GRADCAM_LEVELS` and a box around its maximum cell, and is titled with its block
    label, prediction, true class and outcome. Row labels are the feature names, x is the timestep.
    With ``colormap_name`` (the images' colormap, ``encode.colormap``) a colour scale beside
    the cells reads a colour back as its place in the feature group's range.
    All rows must have K = ``len(block_labels)`` blocks of the same ``(L, M)`` shape. PNG of
    ``(3 K + 1.5) x (2.5 n_rows + 0.5)`` inches at :data:`DPI`.
    """
    if not rows:
        raise ValueError("no models to plot")
    n_blocks = len(block_labels)
    shape = np.shape(rows[0].maps)[1:]
    for row in rows:
        if np.shape(row.maps) != (n_blocks, *shape):
            raise ValueError(
                f"{row.model}: maps {np.shape(row.maps)}, expected ({n_blocks}, {shape[0]}, "
                f"{shape[1]}) for {n_blocks} block labels"
            )
    n_features, n_steps = shape
    if len(feature_names) != n_features:
        raise ValueError(f"{len(feature_names)} feature names for {n_features} image rows")
    cell_w, cell_h = TRANSITION_CELL
    margin_w, margin_h = TRANSITION_MARGIN
    fig = Figure(
        figsize=(cell_w * n_blocks + margin_w, cell_h * len(rows) + margin_h),
        layout="constrained",
    )
    axes = fig.subplots(len(rows), n_blocks, squeeze=False, sharex=True, sharey=True)
    for r, row in enumerate(rows):
        labels = outcomes(np.asarray(row.labels), np.asarray(row.predictions))
        for c in range(n_blocks):
            ax = axes[r, c]
            image = np.clip(np.asarray(row.visual[c], dtype=np.float64), 0.0, 1.0)
            ax.imshow(image.transpose(1, 2, 0), aspect="auto", interpolation="nearest")
            _draw_saliency(ax, np.asarray(row.maps[c], dtype=np.float64))
            ax.set_title(
                f"{block_labels[c]}: pred C={int(row.predictions[c])} / "
                f"true C={int(row.labels[c])} ({labels[c]})",
                fontsize=9,
            )
            ax.set_yticks(np.arange(n_features), [feature_label(f) for f in feature_names])
            ax.set_xticks(np.arange(n_steps))
            ax.tick_params(labelsize=8)
            if r == len(rows) - 1:
                ax.set_xlabel("timestep")
        axes[r, 0].set_ylabel(row.model, fontsize=10, fontweight="bold")
    if colormap_name is not None:
        scale = ScalarMappable(norm=Normalize(0.0, 1.0), cmap=colormap(colormap_name))
        bar = fig.colorbar(scale, ax=axes, shrink=0.9, pad=0.01, ticks=[0.0, 0.5, 1.0])
        bar.set_label("value in its group's range\n(visual scaler: 0 = min, 1 = max)",
                      fontsize=8)
        bar.ax.tick_params(labelsize=8)
    fig.legend(
        handles=_saliency_legend_handles(method), loc="outside lower center", ncols=4,
        frameon=False,
        fontsize=9,
    )
    _save(fig, path)


def plot_training_curves(
    histories: Mapping[str, Sequence[Mapping[str, float | None]]],
    path: str | os.PathLike[str],
    selected: Mapping[str, int] | None = None,
    loss_key: str = "train_loss",
    score_key: str = "val_macro_f1",
    epoch_key: str = "epoch",
) -> None:
    """Write train loss (left) and validation macro-F1 (right) per epoch, one line per run.

    ``histories`` maps run name to its per-epoch records, each with ``epoch_key``, ``loss_key``
    and ``score_key`` (as :mod:`kinodyn.learn.training` records; a None score, as without
    validation data, is not drawn). Each run's selected epoch (``selected[run]``, an
    ``epoch_key`` value, e.g. the training result's ``selected_epoch``; by default the first
    epoch of highest validation macro-F1, or the last epoch where there is none) is marked with
    a star on both panels. PNG of ``CURVES_SIZE * DPI`` pixels (1200 x 400).
    """
    if not histories:
        raise ValueError("no training histories to plot")
    fig = Figure(figsize=CURVES_SIZE, layout="constrained")
    loss_ax, score_ax = fig.subplots(1, 2)
    colours = matplotlib.colormaps["tab10"]
    for k, (run, records) in enumerate(histories.items()):
        if not records:
            raise ValueError(f"run {run!r} has no epochs")
        try:
            epochs = np.array([record[epoch_key] for record in records], dtype=np.float64)
            loss = np.array([record[loss_key] for record in records], dtype=np.float64)
            score = np.array([record[score_key] for record in records], dtype=np.float64)
        except KeyError as error:
            raise ValueError(f"run {run!r}: an epoch record lacks {error}") from None
        if selected is not None:
            matches = np.flatnonzero(epochs == selected[run])
            if matches.size == 0:
                raise ValueError(f"run {run!r}: selected epoch {selected[run]} not in history")
            chosen = int(matches[0])
        elif np.isnan(score).all():
            chosen = len(records) - 1
        else:
            chosen = int(np.nanargmax(score))
        colour = colours(k % colours.N)
        loss_ax.plot(epochs, loss, color=colour, marker=".", label=run)
        score_ax.plot(epochs, score, color=colour, marker=".", label=run)
        for ax, values in ((loss_ax, loss), (score_ax, score)):
            ax.plot(
                epochs[chosen], values[chosen], marker="*", markersize=14, color=colour,
                markeredgecolor="black", linestyle="none", zorder=3,
            )
    loss_ax.set_title("training loss")
    loss_ax.set_ylabel("cross-entropy")
    score_ax.set_title("validation macro-F1 (star: selected epoch)")
    score_ax.set_ylabel("macro-F1")
    for ax in (loss_ax, score_ax):
        ax.set_xlabel("epoch")
        ax.grid(color="0.9", linewidth=0.8)
    score_ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, title="run")
    _save(fig, path)
