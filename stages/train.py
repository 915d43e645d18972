"""Stage train: every model of params' `models`, once per seed, as vectorised ensembles (runs
that share architecture, epochs, batch size and precision train together,
:mod:`kinodyn.learn.ensemble`) in parallel processes, a lone refit run's two trainings as two
tasks (:mod:`kinodyn.learn.jobs`)."""

from __future__ import annotations

from pathlib import Path

from kinodyn.learn.experiment import ensembles, longest_first, run_specs
from kinodyn.learn.identity import check_models_folder
from kinodyn.learn.jobs import first_half, second_half
from kinodyn.learn.live import write_live
from kinodyn.learn.training import warn_if_precision_is_slow
from kinodyn.pipeline.artifacts import write_tsv
from kinodyn.pipeline.parallel import parallel_then
from kinodyn.pipeline.params import Params
from kinodyn.pipeline.stage import run_stage


def main(params: Params, images: Path, labels: Path, models: Path, curves: Path,
         live: Path) -> None:
    """Write ``models``/<run>.safetensors, the per-epoch curves ``curves``/<run>.tsv and the
    same curves as one dvclive log in ``live``."""
    assert params.train is not None  # the stage's params (dvc.yaml)
    specs = run_specs(params)
    warn_if_precision_is_slow([spec.precision for spec in specs])
    groups = ensembles(longest_first(specs), params.train.workers)
    results = parallel_then(first_half, second_half,
                            [(group, images, labels, models) for group in groups],
                            params.train.workers)
    logs = {}
    for group, curves_of_group in zip(groups, results, strict=True):
        for spec, curve in zip(group, curves_of_group, strict=True):
            write_tsv(spec.run.curve(curves), curve)
            logs[spec.run_id] = curve
    check_models_folder(models, [spec.run.checkpoint(models) for spec in specs])
    write_live(live, {run: logs[run] for run in sorted(logs)})


if __name__ == "__main__":
    run_stage(main, "images", "labels", "models", "curves", "live")
