"""Figures of the sweep report: F1 per class against the swept value, and one test sample as
each experiment drew it. Drawn as :mod:`kinodyn.report.figures` draws (own Figure, fixed size,
no software metadata), so the same numbers give the same bytes."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from kinodyn.report.figures import _save, feature_label

#: Size in inches of the F1 figure.
F1_SIZE: tuple[float, float] = (8.0, 4.0)
#: Width in inches of one column of the sample figure, and its height.
SAMPLE_COLUMN: float = 2.2
SAMPLE_HEIGHT: float = 5.0
#: Marker and colour of each class in the F1 figure.
CLASS_STYLE: dict[int, tuple[str, str]] = {0: ("o", "#1f77b4"), 1: ("s", "#d62728")}


def plot_f1_against(labels: Sequence[str], records: Mapping[str, Mapping[str, Any]], key: str,
                    reference: str, path: str | os.PathLike[str]) -> None:
    """Seed-mean test F1 of each class at each value of ``key`` (x, in ``labels`` order), with
    its 95 % interval as bars; the reference value's tick is marked. ``records[label]`` has
    ``test_f1_<k>`` with ``mean`` and ``ci95``. PNG of ``F1_SIZE * DPI`` pixels (800 x 400)."""
    fig = Figure(figsize=F1_SIZE, layout="constrained")
    ax = fig.add_subplot()
    x = np.arange(len(labels), dtype=np.float64)
    for klass, (marker, colour) in CLASS_STYLE.items():
        means = np.array([records[v][f"test_f1_{klass}"]["mean"] for v in labels])
        bounds = np.array([records[v][f"test_f1_{klass}"]["ci95"] for v in labels])
        errors = np.abs(np.stack([means - bounds[:, 0], bounds[:, 1] - means]))
        ax.errorbar(x + (klass - 0.5) * 0.12, means, yerr=errors, fmt=marker, color=colour,
                    capsize=4, label=f"C={klass}")
    ax.set_xticks(x, [f"{v}\n(reference)" if v == reference else v for v in labels])
    ax.set_xlim(-0.5, len(labels) - 0.5)
    ax.set_xlabel(key)
    ax.set_ylabel("test F1 (seed mean, 95 % interval)")
    ax.grid(axis="y", color="0.85", linewidth=0.8)
    ax.set_axisbelow(True)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, title="class")
    _save(fig, path)


@dataclass(frozen=True)
class DrawnSample:
    """One experiment's images of the same test sample: ``network`` and ``visual`` are
    ``(3, L, M)`` RGB in [0, 1], channels first (the encode stage's test_images and
    test_visual rows)."""

    label: str
    network: np.ndarray
    visual: np.ndarray


def plot_samples(samples: Sequence[DrawnSample], feature_names: Sequence[str], title: str,
                 path: str | os.PathLike[str]) -> None:
    """One column per experiment: the sample as the network sees it (top) and as drawn for
    people (bottom, the per-group visual scaler). PNG of ``(SAMPLE_COLUMN n + 1.5) x
    SAMPLE_HEIGHT`` inches at :data:`~kinodyn.report.figures.DPI`."""
    if not samples:
        raise ValueError("no samples to draw")
    fig = Figure(figsize=(SAMPLE_COLUMN * len(samples) + 1.5, SAMPLE_HEIGHT),
                 layout="constrained")
    axes = fig.subplots(2, len(samples), squeeze=False, sharex=True, sharey=True)
    for c, sample in enumerate(samples):
        for r, (image, row_title) in enumerate(((sample.network, "network input"),
                                                (sample.visual, "visual"))):
            ax = axes[r, c]
            rgb = np.clip(np.asarray(image, dtype=np.float64), 0.0, 1.0).transpose(1, 2, 0)
            ax.imshow(rgb, aspect="auto", interpolation="nearest")
            ax.set_yticks(np.arange(rgb.shape[0]), [feature_label(f) for f in feature_names])
            ax.set_xticks(np.arange(rgb.shape[1]))
            ax.tick_params(labelsize=7)
            if r == 0:
                ax.set_title(sample.label, fontsize=10)
            else:
                ax.set_xlabel("timestep")
            if c == 0:
                ax.set_ylabel(row_title, fontsize=10, fontweight="bold")
    fig.suptitle(title, fontsize=10)
    _save(fig, path)
