"""Stage explain_benchmark: every explanation method scored against known true causes."""

from __future__ import annotations

from pathlib import Path

from kinodyn.explain.groundtruth_tasks import run_benchmark
from kinodyn.pipeline.artifacts import write_json
from kinodyn.pipeline.params import Params
from kinodyn.pipeline.stage import run_stage


def main(params: Params, out: Path) -> None:
    """Write ``out`` (explain_benchmark.json): the planted-cause and shortcut tasks' models and
    each method's scores (explain_benchmark.*, encode.block_size, encode.colormap)."""
    settings = params.explain_benchmark
    assert settings is not None  # the stage's params (dvc.yaml)
    write_json(out, run_benchmark(settings, params.encode.block_size, params.encode.colormap))


if __name__ == "__main__":
    run_stage(main, "out")
