"""Stage aggregate: Table I, utilisation, transition, comparison, leave-one-object-out report."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from kinodyn.pipeline.artifacts import read_json, read_parquet, write_json
from kinodyn.pipeline.params import Params
from kinodyn.pipeline.provenance import run_provenance, stable_provenance
from kinodyn.pipeline.stage import DEVICE, REPORTED_STAGES, run_stage
from kinodyn.pipeline.staging import staged_folder
from kinodyn.report.aggregate import write_report
from kinodyn.report.baselines import lateral_f1, report_baselines
from kinodyn.report.believe import BelieveInputs, drawn_method, load_method_runs
from kinodyn.report.contact import report_section, simulated_state
from kinodyn.report.runs import load_inputs
from kinodyn.report.timeline import timeline_section


def main(params: Params, images: Path, explanations: Path, trust: Path, benchmark: Path,
         curves: Path, rows: Path, splits: Path, scalers: Path, labels: Path, report: Path,
         metrics: Path, provenance: Path, contact: Path | None = None) -> None:
    """Write the report folder, the metrics and the provenance (with the git revision and the
    SHA-256 of every file of the folder), as a whole or not at all (:func:`staged_folder`);
    ``splits``, ``scalers`` and ``labels`` are what the baselines need (ingest's, scale's and
    label's outputs); ``contact`` is the simulate stage's hidden-state table and frictionless
    replay (read for simulated data only; None: no contact section, no oracle)."""
    raw = params.raw  # the provenance records the composition as such (its text, its digest)
    runs, visual, histories = load_inputs(params, images, explanations, curves)
    lock, upstream = Path("dvc.lock"), list(REPORTED_STAGES)
    table, split_table, scaler_table = read_parquet(rows), read_json(splits), read_json(scalers)
    label_table = read_parquet(labels)
    state = None if contact is None else simulated_state(params, contact)
    baselines = report_baselines(params, table, split_table, scaler_table, label_table,
                                 sorted({r.spec.split for r in runs}), state)
    lateral = None if state is None else lateral_f1(params, table, split_table, scaler_table,
                                                    label_table, runs[0].spec.split)
    with staged_folder(report, "aggregate") as staged:
        timeline, lead_time = timeline_section(runs, params, table, explanations,
                                               staged.path / "figures", baselines)
        written = write_report(runs, params, visual, histories, staged.path,
                               trust=read_json(trust),
                               provenance=stable_provenance(raw, lock, DEVICE, upstream),
                               believe=believe_inputs(params, read_json(benchmark),
                                                      explanations),
                               timeline=timeline,
                               sections=report_section(params, state, lateral),
                               baselines=baselines, lead_time=lead_time["lead_time"])
        write_json(staged.inside(metrics), {**written, **lead_time})
        staged.set_record(provenance, run_provenance(raw, lock, DEVICE, Path.cwd(), upstream))


def believe_inputs(params: Params, benchmark: dict[str, Any],
                   explanations: Path) -> BelieveInputs:
    """The benchmark, the method Fig. 5 is redrawn for, and the compared models' runs with
    each method's maps besides the paper's."""
    assert params.gradcam is not None and params.aggregate is not None  # the stage's params
    methods = params.gradcam.methods
    compared = params.aggregate.compared
    runs = {m: load_method_runs(params, explanations, m, compared) for m in methods[1:]}
    return BelieveInputs(benchmark, methods, drawn_method(benchmark, methods), runs)


if __name__ == "__main__":
    run_stage(main, "images", "explanations", "trust", "benchmark", "curves", "rows", "splits",
              "scalers", "labels", "report", "metrics", "provenance", "contact")
