"""The figures show their data: bar heights are the shares, the star sits on the kept epoch.

Each figure is caught before it is written (``_save`` replaced), and its artists are read.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from kinodyn.report import figures
from kinodyn.report.figures import plot_training_curves, plot_utilisation_grid


@pytest.fixture
def drawn(monkeypatch: pytest.MonkeyPatch) -> list[Figure]:
    caught: list[Figure] = []
    monkeypatch.setattr(figures, "_save", lambda fig, path: caught.append(fig))
    return caught


def utilisation(shares: dict[tuple[str, str], float]) -> pd.DataFrame:
    return pd.DataFrame([{"outcome": o, "feature": f, "count": 1, "share": s}
                         for (o, f), s in shares.items()])


def test_bar_heights_are_the_shares_in_percent(drawn: list[Figure]):
    # TP: 3/4 on dp_x, 1/4 on F_y; TN all on F_y; FP half and half; FN has no sample (no
    # rows at all: its bars are 0)
    frame = utilisation({("TP", "dp_x"): 0.75, ("TP", "F_y"): 0.25, ("TN", "dp_x"): 0.0,
                         ("TN", "F_y"): 1.0, ("FP", "dp_x"): 0.5, ("FP", "F_y"): 0.5})
    plot_utilisation_grid({"EventNetC1": frame, "EventNetC2": frame.iloc[::-1]}, Path("x.png"),
                          totals={"EventNetC1": {"TP": 4, "TN": 2, "FP": 2, "FN": 0},
                                  "EventNetC2": {"TP": 1, "TN": 1, "FP": 1, "FN": 1}})
    (fig,) = drawn
    first, second = fig.axes[:2]
    assert [first.get_title(), second.get_title()] == ["EventNetC1", "EventNetC2"]
    bars = {c.get_label(): [b.get_height() for b in c] for c in first.containers}
    assert bars == {"TP (n=4)": [75.0, 25.0], "TN (n=2)": [0.0, 100.0],
                    "FP (n=2)": [50.0, 50.0], "FN (n=0)": [0.0, 0.0]}
    # features in the frame's order: the reversed frame puts F_y first
    assert [t.get_text() for t in second.get_xticklabels()] == ["$F_{y}$", r"$\Delta p_{x}$"]
    assert [b.get_height() for b in second.containers[0]] == [25.0, 75.0]
    # four bars of width 0.2 centred on each feature: TP leftmost, FN rightmost
    centres = [[round(b.get_x() + b.get_width() / 2, 6) for b in c] for c in first.containers]
    assert centres == [[-0.3, 0.7], [-0.1, 0.9], [0.1, 1.1], [0.3, 1.3]]
    assert first.get_ylim() == (0.0, 100.0)


HISTORY = [{"epoch": 1, "train_loss": 0.9, "val_macro_f1": 0.5},
           {"epoch": 2, "train_loss": 0.6, "val_macro_f1": 0.8},
           {"epoch": 3, "train_loss": 0.4, "val_macro_f1": 0.8}]


def stars(fig: Figure) -> list[list[tuple[float, float]]]:
    """Per panel, the (x, y) of each star marker."""
    return [[(float(line.get_xdata()[0]), float(line.get_ydata()[0]))
             for line in ax.get_lines() if line.get_marker() == "*"] for ax in fig.axes[:2]]


def test_the_star_marks_the_kept_epoch(drawn: list[Figure]):
    plot_training_curves({"c1-s0": HISTORY, "c1-s1": HISTORY}, Path("x.png"),
                         selected={"c1-s0": 3, "c1-s1": 1})
    plot_training_curves({"c1-s0": HISTORY}, Path("y.png"))  # default: first best F1
    kept, default = drawn
    assert stars(kept) == [[(3.0, 0.4), (1.0, 0.9)], [(3.0, 0.8), (1.0, 0.5)]]
    assert stars(default) == [[(2.0, 0.6)], [(2.0, 0.8)]]
    loss_line = next(line for line in kept.axes[0].get_lines() if line.get_marker() == ".")
    np.testing.assert_array_equal(loss_line.get_xdata(), [1, 2, 3])
    np.testing.assert_array_equal(loss_line.get_ydata(), [0.9, 0.6, 0.4])
    assert [t.get_text() for t in kept.axes[1].get_legend().get_texts()] == ["c1-s0", "c1-s1"]


def test_without_validation_the_star_is_on_the_last_epoch(drawn: list[Figure]):
    history = [{**record, "val_macro_f1": None} for record in HISTORY]
    plot_training_curves({"c1-s0": history}, Path("x.png"))
    (fig,) = drawn
    assert stars(fig)[0] == [(3.0, 0.4)]
