"""Figures: PNGs of the documented pixel size, byte-identical on re-draw; Markdown helpers."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import matplotlib
import matplotlib.image
import numpy as np
import pandas as pd
import pytest

from kinodyn.evaluation import feature_utilisation
from kinodyn.names.features import PAPER_FEATURES
from kinodyn.report.figures import (
    TransitionRow,
    feature_label,
    plot_training_curves,
    plot_transition,
    plot_utilisation,
    plot_utilisation_grid,
)
from kinodyn.report.markdown import figure_link, markdown_table

FEATURES = PAPER_FEATURES.block_names

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _utilisation(seed: int) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    maps = rng.random((40, 9, 10))
    y_true = rng.integers(0, 2, 40)
    y_pred = rng.integers(0, 2, 40)
    return feature_utilisation(maps, y_true, y_pred, FEATURES)


def _transition_rows() -> list[TransitionRow]:
    rng = np.random.default_rng(1)
    seismic = matplotlib.colormaps["seismic"]
    rows = []
    for model in ("EventNetC1", "EventNetC2"):
        visual = seismic(rng.random((3, 9, 10)))[..., :3].transpose(0, 3, 1, 2)
        maps = rng.random((3, 9, 10))
        maps /= maps.max(axis=(1, 2), keepdims=True)
        rows.append(TransitionRow(model, visual, maps, np.array([0, 0, 1]), np.array([0, 1, 1])))
    return rows


def _histories() -> dict[str, list[dict[str, float]]]:
    return {
        run: [
            {"epoch": e, "train_loss": 1.0 / e + shift, "val_macro_f1": 0.5 + 0.01 * e - shift}
            for e in range(1, 6)
        ]
        for run, shift in (("C1", 0.0), ("C2", 0.05))
    }


# (name, drawing function taking the output path, expected (height, width) in pixels at 100 dpi)
CASES: list[tuple[str, Callable[[Path], None], tuple[int, int]]] = [
    ("utilisation", lambda p: plot_utilisation(_utilisation(0), "EventNetC1", p), (300, 900)),
    (
        "grid",
        lambda p: plot_utilisation_grid({"C1": _utilisation(0), "C2": _utilisation(2)}, p),
        (600, 900),
    ),
    # 2 models x 3 blocks: (3 * 3 + 1.5) x (2.5 * 2 + 0.5) inches
    ("transition", lambda p: plot_transition(_transition_rows(), ["b-1", "b", "b+1"], p,
                                                    FEATURES),
     (550, 1050)),
    ("curves", lambda p: plot_training_curves(_histories(), p), (400, 1200)),
]


@pytest.mark.parametrize(("name", "draw", "size"), CASES, ids=[case[0] for case in CASES])
def test_figure_size_and_reproducible_bytes(
    tmp_path: Path, name: str, draw: Callable[[Path], None], size: tuple[int, int]
) -> None:
    first, second = tmp_path / f"{name}_1.png", tmp_path / f"{name}_2.png"
    draw(first)
    draw(second)
    data = first.read_bytes()
    assert data.startswith(PNG_SIGNATURE)
    assert b"Software" not in data
    assert data == second.read_bytes()
    pixels = matplotlib.image.imread(first)
    assert pixels.shape[:2] == size
    assert float(pixels[..., :3].std()) > 0.05  # something was drawn, not a blank canvas
    assert sorted(p.name for p in tmp_path.iterdir()) == [first.name, second.name]  # no temp


def test_transition_row_checks_shapes() -> None:
    with pytest.raises(ValueError, match="do not match"):
        TransitionRow("m", np.zeros((2, 3, 9, 10)), np.zeros((2, 9, 8)), np.zeros(2), np.zeros(2))


def test_transition_needs_one_label_per_block(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="2 block labels"):
        plot_transition(_transition_rows(), ["b", "b+1"], tmp_path / "t.png", FEATURES)


def test_training_curves_refuse_unknown_selected_epoch(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="selected epoch 9"):
        plot_training_curves(_histories(), tmp_path / "c.png", selected={"C1": 9, "C2": 1})


def test_training_curves_without_validation_scores(tmp_path: Path) -> None:
    # Runs trained with selection="last" record val_macro_f1 = None.
    histories = {"C1": [{"epoch": e, "train_loss": 1.0 / e, "val_macro_f1": None} for e in (1, 2)]}
    plot_training_curves(histories, tmp_path / "c.png")
    assert matplotlib.image.imread(tmp_path / "c.png").shape[:2] == (400, 1200)


def test_feature_labels() -> None:
    assert [feature_label(f) for f in ("dp_x", "F_y", "u_z", "time", "qd_1", "Fd_x")] == [
        r"$\Delta p_{x}$", "$F_{y}$", "$u_{z}$", "time", r"$\dot{q}_{1}$", r"$\dot{F}_{x}$"
    ]


def test_markdown_table_exact() -> None:
    frame = pd.DataFrame({"model": ["C1", "a|b"], "F1": [0.8512, float("nan")]})
    assert markdown_table(frame) == (
        "| model | F1 |\n"
        "|---|---:|\n"
        "| C1 | 0.85 |\n"
        "| a\\|b | n/a |\n"
    )


def test_markdown_table_integers_and_format() -> None:
    frame = pd.DataFrame({"n": [3, 12], "x": [0.5, 1.0]})
    assert markdown_table(frame, float_format="{:.3f}".format) == (
        "| n | x |\n|---:|---:|\n| 3 | 0.500 |\n| 12 | 1.000 |\n"
    )


def test_figure_link() -> None:
    assert figure_link(Path("figures") / "c1.png", "EventNetC1") == "![EventNetC1](figures/c1.png)"
    assert figure_link("a b.png", "x [1]") == "![x \\[1\\]](<a b.png>)"
