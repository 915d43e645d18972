"""Stage aggregate: Table I, utilisation, transition, comparison, leave-one-object-out report."""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from kinodyn.data.features import layout_from_params
from kinodyn.learn.experiment import run_specs
from kinodyn.pipeline.artifacts import read_json, read_npz, write_json
from kinodyn.pipeline.params import load_params
from kinodyn.pipeline.provenance import run_provenance, stable_provenance
from kinodyn.pipeline.stage import DEVICE, REPORTED_STAGES, run_stage
from kinodyn.report.aggregate import load_run, write_report


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--images", required=True, type=Path)
    parser.add_argument("--explanations", required=True, type=Path)
    parser.add_argument("--trust", required=True, type=Path, help="the trust stage's JSON")
    parser.add_argument("--curves", required=True, type=Path, help="folder of <run>.tsv")
    parser.add_argument("--report", required=True, type=Path, help="report folder")
    parser.add_argument("--metrics", required=True, type=Path)
    parser.add_argument("--provenance", required=True, type=Path,
                        help="JSON with the git revision that produced the report")
    args = parser.parse_args()
    params = load_params()
    specs = run_specs(params)
    size = (len(layout_from_params(params["dataset"]["features"])),
            int(params["encode"]["block_size"]))
    runs = [load_run(spec, read_npz(spec.run.explanation(args.explanations)), size)
            for spec in specs]
    visual = {split: read_npz(args.images / f"{split}.npz")["test_visual"]
              for split in sorted({spec.split for spec in specs})}
    curves = {spec.run_id: pd.read_csv(spec.run.curve(args.curves), sep="\t")
              .to_dict(orient="records") for spec in specs}
    upstream = list(REPORTED_STAGES)
    lock = Path("dvc.lock")
    metrics = write_report(runs, params, visual, curves, args.report,
                           trust=read_json(args.trust),
                           provenance=stable_provenance(params, lock, DEVICE, upstream))
    write_json(args.metrics, metrics)
    write_json(args.provenance, run_provenance(params, lock, DEVICE, Path.cwd(), upstream))


if __name__ == "__main__":
    run_stage(main)
