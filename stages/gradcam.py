"""Stage gradcam: predictions and raw maps of every method of ``gradcam.methods`` for every run,
train and test samples."""

from __future__ import annotations

from pathlib import Path

from kinodyn.explain.maps import explain_run
from kinodyn.learn.experiment import RunSpec, longest_first, run_specs
from kinodyn.learn.identity import check_models_folder
from kinodyn.pipeline.artifacts import read_parquet
from kinodyn.pipeline.parallel import parallel_map
from kinodyn.pipeline.params import Params
from kinodyn.pipeline.stage import run_stage


def explain_one(spec: RunSpec, images: Path, labels: Path, models: Path, out: Path,
                methods: tuple[str, ...], batch_size: int) -> None:
    explain_run(spec, images, read_parquet(labels), spec.run.checkpoint(models),
                spec.run.explanation(out), methods=methods, batch_size=batch_size)


def main(params: Params, images: Path, labels: Path, models: Path, out: Path) -> None:
    """Write ``out``/<run>.npz for every run."""
    settings, train = params.gradcam, params.train
    assert settings is not None and train is not None  # the stage's params (dvc.yaml)
    specs = longest_first(run_specs(params))
    check_models_folder(models, [spec.run.checkpoint(models) for spec in specs])
    parallel_map(explain_one, [(s, images, labels, models, out, settings.methods,
                                settings.batch_size) for s in specs], train.workers)


if __name__ == "__main__":
    run_stage(main, "images", "labels", "models", "out")
