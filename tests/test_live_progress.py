"""The dvclive log of the training curves and the progress lines, with exact contents."""

from __future__ import annotations

import json
import logging

import pytest

from kinodyn.learn.live import write_live
from kinodyn.pipeline.progress import Progress

CURVES = {
    "c1-s0": [{"epoch": 1, "train_loss": 0.5, "val_loss": 0.4, "val_macro_f1": 0.8, "selected": 0},
              {"epoch": 2, "train_loss": 0.25, "val_loss": 0.3, "val_macro_f1": 0.9,
               "selected": 1}],
    "p-s1": [{"epoch": 1, "train_loss": 0.75, "val_loss": None, "val_macro_f1": None,
              "selected": 1}],
}


def test_the_live_log_has_one_tsv_per_run_and_metric_and_the_selected_epoch(tmp_path) -> None:
    folder = tmp_path / "live"
    write_live(folder, CURVES)
    files = sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())
    assert files == ["metrics.json", "plots/metrics/c1-s0/train_loss.tsv",
                     "plots/metrics/c1-s0/val_loss.tsv", "plots/metrics/c1-s0/val_macro_f1.tsv",
                     "plots/metrics/p-s1/train_loss.tsv"]
    assert (folder / "plots/metrics/c1-s0/train_loss.tsv").read_text() == (
        "step\ttrain_loss\n1\t0.5\n2\t0.25\n")
    assert json.loads((folder / "metrics.json").read_text()) == {
        "c1-s0": {"selected_epoch": 2, "train_loss": 0.25, "val_loss": 0.3,
                  "val_macro_f1": 0.9},
        "p-s1": {"selected_epoch": 1, "train_loss": 0.75}, "step": 2}
    first = {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()}
    write_live(folder, CURVES)  # rewritten in place: the same bytes, nothing left over
    assert {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()} == first
    assert not (tmp_path / "live.partial").exists()


def test_progress_logs_one_line_per_unit_with_the_time_left(caplog) -> None:
    logger = logging.getLogger("kinodyn.test")
    with caplog.at_level(logging.INFO, logger="kinodyn.test"):
        with Progress("train c1-s0: epoch", 3, logger, interactive=False) as progress:
            for epoch in range(3):
                progress.done(f"loss {epoch}")
    lines = [r.getMessage() for r in caplog.records]
    assert len(lines) == 3
    assert lines[0].startswith("train c1-s0: epoch 1/3 loss 0 (")
    assert lines[2].startswith("train c1-s0: epoch 3/3 loss 2 (")
    assert lines[2].endswith("about 0 s left)")


def test_progress_in_a_terminal_is_a_bar_not_log_lines(caplog) -> None:
    logger = logging.getLogger("kinodyn.test")
    with caplog.at_level(logging.INFO, logger="kinodyn.test"):
        with Progress("gradcam", 2, logger, interactive=True) as progress:
            progress.done()
            progress.done()
            assert progress.bar is not None and progress.bar.n == 2
    assert caplog.records == []


@pytest.mark.parametrize("total", [1, 5])
def test_progress_counts_what_is_done(total) -> None:
    with Progress("x", total, logging.getLogger("kinodyn.test"), interactive=False) as progress:
        for _ in range(total):
            progress.done()
    assert progress.count == total
