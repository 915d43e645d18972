"""Stage aggregate: Table I, utilisation, transition, comparison, leave-one-object-out report."""

from __future__ import annotations

from pathlib import Path

from kinodyn.pipeline.artifacts import read_json, write_json
from kinodyn.pipeline.provenance import run_provenance, stable_provenance
from kinodyn.pipeline.stage import DEVICE, REPORTED_STAGES, run_stage
from kinodyn.pipeline.vocabulary import Params
from kinodyn.report.aggregate import write_report
from kinodyn.report.contact import report_section
from kinodyn.report.runs import load_inputs


def main(params: Params, images: Path, explanations: Path, trust: Path, curves: Path,
         report: Path, metrics: Path, provenance: Path, contact: Path | None = None) -> None:
    """Write the report folder, the metrics and the provenance (with the git revision);
    ``contact`` is the simulate stage's frictionless replay (read for simulated data only;
    None: no contact section)."""
    raw = params.raw  # the provenance records the composition as such (its text, its digest)
    runs, visual, histories = load_inputs(params, images, explanations, curves)
    lock, upstream = Path("dvc.lock"), list(REPORTED_STAGES)
    written = write_report(runs, params, visual, histories, report, trust=read_json(trust),
                           provenance=stable_provenance(raw, lock, DEVICE, upstream),
                           sections=[] if contact is None else report_section(params, contact))
    write_json(metrics, written)
    write_json(provenance, run_provenance(raw, lock, DEVICE, Path.cwd(), upstream))


if __name__ == "__main__":
    run_stage(main, "images", "explanations", "trust", "curves", "report", "metrics",
              "provenance", "contact")
