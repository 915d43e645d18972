"""Stage aggregate: Table I, utilisation, transition, comparison, leave-one-object-out report."""

from __future__ import annotations

from pathlib import Path

from kinodyn.pipeline.artifacts import read_json, read_parquet, write_json
from kinodyn.pipeline.provenance import run_provenance, stable_provenance
from kinodyn.pipeline.stage import DEVICE, REPORTED_STAGES, run_stage
from kinodyn.pipeline.vocabulary import Params
from kinodyn.report.aggregate import write_report
from kinodyn.report.runs import load_inputs
from kinodyn.report.timeline import timeline_section


def main(params: Params, images: Path, explanations: Path, trust: Path, curves: Path,
         rows: Path, report: Path, metrics: Path, provenance: Path) -> None:
    """Write the report folder, the metrics and the provenance (with the git revision)."""
    raw = params.raw  # the provenance records the composition as such (its text, its digest)
    runs, visual, histories = load_inputs(params, images, explanations, curves)
    lock, upstream = Path("dvc.lock"), list(REPORTED_STAGES)
    timeline, lead_time = timeline_section(runs, params, read_parquet(rows), explanations,
                                           report / "figures")
    written = write_report(runs, params, visual, histories, report, trust=read_json(trust),
                           provenance=stable_provenance(raw, lock, DEVICE, upstream),
                           timeline=timeline)
    write_json(metrics, {**written, **lead_time})
    write_json(provenance, run_provenance(raw, lock, DEVICE, Path.cwd(), upstream))


if __name__ == "__main__":
    run_stage(main, "images", "explanations", "trust", "curves", "rows", "report", "metrics",
              "provenance")
