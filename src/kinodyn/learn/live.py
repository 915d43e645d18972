"""The training curves as a dvclive log, for DVC's own views of an experiment.

The train stage writes each run's per-epoch curve as a TSV (what the report reads) and, from
the same records, one dvclive log (``Live(dir, dvcyaml=False, save_dvc_exp=False)``: inside a
DVC stage, dvc.yaml declares its files): ``plots/metrics/<run>/<metric>.tsv`` per metric, the
step being the 1-based epoch, and ``metrics.json`` with each run's selected epoch and its
values there, so ``dvc plots show/diff``, ``dvc exp show`` and the DVC extension of VS Code see
every experiment's curves. No timestamps are logged: the files are byte-stable.
"""

from __future__ import annotations

import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from dvclive import Live

#: The curve columns logged as dvclive metrics (those that have a value in the epoch).
LIVE_METRICS: tuple[str, ...] = ("train_loss", "val_loss", "val_macro_f1")


def live_summary(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """A run's summary: its selected epoch and the logged metrics at that epoch."""
    selected = next(r for r in records if r["selected"])
    return {"selected_epoch": int(selected["epoch"]),
            **{key: selected[key] for key in LIVE_METRICS if selected.get(key) is not None}}


def write_live(folder: Path, curves: Mapping[str, Sequence[Mapping[str, Any]]]) -> None:
    """Write ``curves`` (run name -> per-epoch records with ``epoch``, ``selected`` and
    :data:`LIVE_METRICS`) as one dvclive log in ``folder``, replacing what was there; written
    beside it first, so a failure leaves no half log."""
    staging = folder.with_name(folder.name + ".partial")
    shutil.rmtree(staging, ignore_errors=True)
    epochs = sorted({int(r["epoch"]) for records in curves.values() for r in records})
    with Live(str(staging), dvcyaml=False, save_dvc_exp=False) as live:
        for epoch in epochs:
            live.step = epoch
            for run, records in curves.items():
                for record in records:
                    if int(record["epoch"]) != epoch:
                        continue
                    for key in LIVE_METRICS:
                        if record.get(key) is not None:
                            live.log_metric(f"{run}/{key}", float(record[key]))
        live.summary = {run: live_summary(records) for run, records in curves.items()}
    shutil.rmtree(folder, ignore_errors=True)
    staging.rename(folder)
