"""Stage trust: sanity checks, second opinions, deletion test and model reduction."""

from __future__ import annotations

from pathlib import Path

from kinodyn.explain.study import json_ready, trust_study
from kinodyn.pipeline.artifacts import write_json
from kinodyn.pipeline.params import Params
from kinodyn.pipeline.stage import run_stage


def main(params: Params, images: Path, labels: Path, models: Path, out: Path) -> None:
    """Write ``out`` (trust.json): the study of every model of ``trust.models``."""
    write_json(out, json_ready(trust_study(params, images, labels, models)))


if __name__ == "__main__":
    run_stage(main, "images", "labels", "models", "out")
