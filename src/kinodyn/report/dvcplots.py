"""The report's numbers as DVC plots, beside its matplotlib figures: each compared model's test
confusion (DVC's ``confusion`` template) and its test utilisation per outcome (the
``bar_horizontal`` template), so ``dvc plots show/diff`` and the DVC extension of VS Code
compare them across experiments. dvc.yaml declares the folders (stage aggregate)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from kinodyn.evaluation import OUTCOMES
from kinodyn.pipeline.artifacts import write_json
from kinodyn.report.runs import RunResult

#: The class names DVC's confusion matrix shows for C = 0 and C = 1.
CLASS_NAMES: tuple[str, str] = ("continues", "inhibited")


def confusion_records(run: RunResult) -> list[dict[str, str]]:
    """One record per test sample of ``run``: its true and predicted class, by name."""
    side = run.sides["test"]
    return [{"actual": CLASS_NAMES[int(y)], "predicted": CLASS_NAMES[int(p)]}
            for y, p in zip(side.label.tolist(), side.predicted.tolist(), strict=True)]


def utilisation_records(utilisation: pd.DataFrame, symbols: dict[str, str]) -> list[dict[str,
                                                                                     Any]]:
    """One bar per outcome and feature row: ``"TP: F_y"`` and its seed-mean share."""
    return [{"feature": f"{row.outcome}: {symbols[row.feature]}", "share": float(row.share)}
            for outcome in OUTCOMES
            for row in utilisation[utilisation["outcome"] == outcome].itertuples()]


def write_dvc_plots(folder: Path, first_runs: dict[str, RunResult],
                    utilisations: dict[str, pd.DataFrame], symbols: dict[str, str]) -> None:
    """``folder``/confusion/<model>.json (first seed) and ``folder``/utilisation/<model>.json
    (seed mean) for each compared model."""
    for model, run in first_runs.items():
        write_json(folder / "confusion" / f"{model}.json", confusion_records(run))
        write_json(folder / "utilisation" / f"{model}.json",
                   utilisation_records(utilisations[model], symbols))
