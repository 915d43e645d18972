"""The sweep report, made from the DVC experiments themselves.

``kinodyn sweep-report NAME --param KEY [--reference VALUE] [--model M]
(--sweep OVERRIDE ... | --prefix P | --experiments E ...) [--rev REV] [--out DIR]``

The experiments are those of ``dvc exp show --json`` on the baseline commit REV (HEAD by
default). ``--sweep`` takes the overrides of the sweep command (``kinodyn sweep
--multirun …``) and selects exactly the experiments its jobs made, by the names they gave
(:func:`kinodyn.tools.sweep.sweep_jobs`, :func:`~kinodyn.tools.sweep.experiment_name`), with
their overrides; ``--prefix`` selects by name prefix, ``--experiments`` by name. Each
experiment's value is its params.yaml value of KEY. From each experiment's commit it reads the
params (``git show <commit>:params.yaml``), its dvc.lock (where the gradcam and encode stages'
outputs are) and the report's metrics; from the DVC cache, through ``dvc.api.DVCFileSystem``
at that commit, the model's predictions and Grad-CAM maps (stage gradcam) and, where the
images differ between experiments, one test sample's images (stage encode). It writes
``DIR/NAME.md``, ``DIR/NAME.json`` and ``DIR/figures/NAME_*.png`` (DIR: reports/sweeps),
byte-identical when rerun on the same experiments.

Exit 0 when written, 1 with one line saying what is wrong (an experiment that is not there,
a key it lacks), 2 for unusable arguments.
"""

from __future__ import annotations

import argparse
import json
import logging
import shlex
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from kinodyn.config import dvc_executable
from kinodyn.errors import ConfigError, KinodynError
from kinodyn.failures import ArgumentParser
from kinodyn.learn.experiment import run_specs
from kinodyn.pipeline.artifacts import read_npz, write_json, write_text
from kinodyn.pipeline.params import Params, read_params
from kinodyn.pipeline.provenance import params_digest
from kinodyn.report.figures import plot_utilisation_grid
from kinodyn.report.runs import load_run
from kinodyn.report.sweep_figures import DrawnSample, plot_f1_against, plot_samples
from kinodyn.report.sweep_markdown import sweep_markdown
from kinodyn.report.sweeps import (
    SweepNumbers,
    SweepPoint,
    changed_params,
    flatten,
    image_position,
    param_value,
    sample_key,
    sweep_numbers,
)
from kinodyn.tools.sweep import experiment_name, sweep_jobs

logger = logging.getLogger("kinodyn.sweep_report")


@dataclass(frozen=True)
class ExperimentRef:
    """One experiment of ``dvc exp show``: its name, commit and baseline commit."""

    name: str
    commit: str
    baseline: str


def shown_experiments(root: Path, rev: str | None) -> list[ExperimentRef]:
    """The experiments of baseline ``rev`` (HEAD when None) that ran, as ``dvc exp show
    --json`` lists them."""
    command = [dvc_executable(), "exp", "show", "--json", "--hide-workspace", "--hide-queued",
               "--hide-failed", *(["--rev", rev] if rev else [])]
    result = subprocess.run(command, cwd=root, capture_output=True, text=True)
    if result.returncode != 0:
        raise ConfigError(f"{' '.join(command[1:])} failed: "
                          f"{(result.stderr or result.stdout).strip().splitlines()[-1:]}")
    found = []
    for entry in json.loads(result.stdout):
        for experiment in entry.get("experiments") or []:
            for rev_entry in experiment.get("revs") or []:
                if not rev_entry.get("error") and experiment.get("name"):
                    found.append(ExperimentRef(experiment["name"], rev_entry["rev"],
                                               entry["rev"]))
    return found


def select(shown: list[ExperimentRef], sweep: list[str] | None, prefix: str | None,
           names: list[str] | None) -> list[tuple[ExperimentRef, tuple[str, ...] | None]]:
    """The chosen experiments with their overrides (known for ``sweep`` only), in the sweep's
    job order, the order of ``names``, or by name for ``prefix``."""
    by_name: dict[str, ExperimentRef] = {}
    for ref in shown:
        if ref.name in by_name:
            raise ConfigError(f"experiment {ref.name} is listed twice (two baselines): "
                              "choose one with --rev")
        by_name[ref.name] = ref
    if sweep is not None:
        wanted = [(experiment_name(job), tuple(job)) for job in sweep_jobs(sweep)]
    elif prefix is not None:
        wanted = [(n, None) for n in sorted(by_name) if n.startswith(prefix)]
    else:
        wanted = [(n, None) for n in names or []]
    missing = [n for n, _ in wanted if n not in by_name]
    if missing or not wanted:
        raise ConfigError(f"experiment {missing[0] if missing else prefix} not among the "
                          f"experiments of dvc exp show ({len(by_name)} there)")
    return [(by_name[n], overrides) for n, overrides in wanted]


def git_text(root: Path, commit: str, path: str) -> str:
    result = subprocess.run(["git", "show", f"{commit}:{path}"], cwd=root, capture_output=True,
                            text=True)
    if result.returncode != 0:
        raise ConfigError(f"{commit[:12]}:{path}: {result.stderr.strip()}")
    return result.stdout


def stage_outputs(lock: dict[str, Any]) -> dict[str, dict[str, str]]:
    """Per stage of a dvc.lock, its outputs' paths and MD5s."""
    return {stage: {out["path"]: out.get("md5", "") for out in entry.get("outs") or []}
            for stage, entry in (lock.get("stages") or {}).items()}


def _only_output(outputs: dict[str, dict[str, str]], stage: str, where: str) -> tuple[str, str]:
    paths = outputs.get(stage) or {}
    if len(paths) != 1:
        raise ConfigError(f"{where}: dvc.lock has no single output of stage {stage}")
    return next(iter(paths.items()))


def load_point(root: Path, ref: ExperimentRef, key: str, model: str | None,
               overrides: tuple[str, ...] | None) -> tuple[SweepPoint, dict[str, Any]]:
    """One experiment as a :class:`SweepPoint` of ``model`` (None: its only or first compared
    model), and its recorded metrics."""
    raw = yaml.safe_load(git_text(root, ref.commit, "params.yaml"))
    params = read_params(raw)
    baseline = yaml.safe_load(git_text(root, ref.baseline, "params.yaml"))
    outputs = stage_outputs(yaml.safe_load(git_text(root, ref.commit, "dvc.lock")))
    explanations, _ = _only_output(outputs, "gradcam", ref.name)
    _, images_md5 = _only_output(outputs, "encode", ref.name)
    chosen = model or _default_model(params, ref.name)
    specs = [spec for spec in run_specs(params) if spec.model == chosen]
    if not specs:
        raise ConfigError(f"{ref.name}: no model {chosen} "
                          f"(models: {', '.join(params.models or {})})")
    size = (len(params.dataset.layout), params.encode.block_size)
    from dvc.api import DVCFileSystem

    fs = DVCFileSystem(str(root), rev=ref.commit)
    runs = []
    with tempfile.TemporaryDirectory() as scratch:
        for spec in specs:
            local = Path(scratch) / f"{spec.run_id}.npz"
            fs.get_file(f"{explanations}/{spec.run_id}.npz", str(local))
            runs.append(load_run(spec, read_npz(local), size))
    reports = [path for path in outputs.get("aggregate", {}) if path.endswith("/metrics.json")]
    if len(reports) != 1:
        raise ConfigError(f"{ref.name}: dvc.lock has no single metrics.json of stage aggregate")
    metrics = json.loads(git_text(root, ref.commit, reports[0]))
    flat = flatten(raw)
    point = SweepPoint(name=ref.name, commit=ref.commit, baseline=ref.baseline,
                       value=param_value(flat, key, ref.name), runs=tuple(runs), params=params,
                       changed=changed_params(flat, flatten(baseline)),
                       params_sha256=params_digest(raw), overrides=overrides,
                       images_md5=images_md5)
    return point, metrics


def _default_model(params: Params, where: str) -> str:
    models = list(params.models or {})
    compared = list(params.aggregate.compared) if params.aggregate else []
    if len(models) == 1:
        return models[0]
    if compared:
        return compared[0]
    raise ConfigError(f"{where}: several models ({', '.join(models)}); choose one with --model")


def check_recorded(point: SweepPoint, metrics: dict[str, Any], model: str,
                   numbers: SweepNumbers) -> None:
    """The experiment's own report must say the F1 this report recomputes from its files."""
    recorded = metrics.get("scores", {}).get(model, {})
    for k in (0, 1):
        mine = numbers.metrics["per_value"][point.label][f"test_f1_{k}"]["mean"]
        theirs = recorded.get(f"test_f1_{k}", {}).get("mean")
        if theirs is None or abs(theirs - mine) > 1e-12:
            raise ConfigError(f"{point.name}: its metrics.json says test F1 C={k} {theirs}, "
                              f"its predictions give {mine}")


def drawn_samples(root: Path, points: list[SweepPoint],
                  sample: tuple[str, int]) -> list[DrawnSample]:
    """The test sample's network and visual images from each experiment's encode output."""
    from dvc.api import DVCFileSystem

    drawn = []
    for point in points:
        lock = yaml.safe_load(git_text(root, point.commit, "dvc.lock"))
        images, _ = _only_output(stage_outputs(lock), "encode", point.name)
        split = point.runs[0].spec.split
        with tempfile.TemporaryDirectory() as scratch:
            local = Path(scratch) / f"{split}.npz"
            DVCFileSystem(str(root), rev=point.commit).get_file(f"{images}/{split}.npz",
                                                                str(local))
            arrays = read_npz(local, ("test_images", "test_visual"))
            row = image_position(point, sample)
            drawn.append(DrawnSample(point.label, arrays["test_images"][row],
                                     arrays["test_visual"][row]))
    return drawn


def write_report(root: Path, out: Path, numbers: SweepNumbers, command: str,
                 preferred: tuple[str, int] | None) -> list[Path]:
    """Write the Markdown, the JSON and the figures; returns the files written."""
    name, key, points = numbers.name, numbers.key, numbers.points
    figures = {"f1": f"figures/{name}_f1.png", "utilisation": f"figures/{name}_utilisation.png"}
    (out / "figures").mkdir(parents=True, exist_ok=True)
    per_value = numbers.metrics["per_value"]
    labels = [p.label for p in points]
    plot_f1_against(labels, per_value, key, numbers.reference, out / figures["f1"])
    plot_utilisation_grid({f"{key} = {v}": numbers.utilisation[v][0] for v in labels},
                          out / figures["utilisation"],
                          totals={f"{key} = {v}": numbers.utilisation[v][1] for v in labels})
    sample = sample_key(points, preferred)
    metrics = {**numbers.metrics, "command": command}
    if sample is not None and len({p.images_md5 for p in points}) > 1:
        figures["samples"] = f"figures/{name}_samples.png"
        plot_samples(drawn_samples(root, points, sample), points[0].layout.block_names,
                     f"test trial {sample[0]}, block {sample[1]}", out / figures["samples"])
        metrics["sample"] = {"trial": sample[0], "block": sample[1]}
    write_text(out / f"{name}.md", sweep_markdown(numbers, figures, command, sample))
    write_json(out / f"{name}.json", metrics)
    return [out / f"{name}.md", out / f"{name}.json", *(out / f for f in figures.values())]


def canonical_command(args: argparse.Namespace, model: str, reference: str,
                      baselines: set[str]) -> str:
    """The command that regenerates the report, the same however it was asked for."""
    words = ["kinodyn", "sweep-report", args.name, "--param", args.param,
             "--reference", reference, "--model", model]
    if args.sweep is not None:
        words += ["--sweep", *[o for o in args.sweep if not o.startswith("hydra")]]
    elif args.prefix is not None:
        words += ["--prefix", args.prefix]
    else:
        words += ["--experiments", *args.experiments]
    if len(baselines) == 1:
        words += ["--rev", next(iter(baselines))]
    if args.out != Path("reports/sweeps"):
        words += ["--out", str(args.out)]
    return shlex.join(words)


def run(args: argparse.Namespace, root: Path) -> list[Path]:
    chosen = select(shown_experiments(root, args.rev), args.sweep, args.prefix,
                    args.experiments)
    loaded = [load_point(root, ref, args.param, args.model, overrides)
              for ref, overrides in chosen]
    points = [p for p, _ in loaded]
    model = points[0].runs[0].spec.model
    reference = args.reference if args.reference is not None else points[0].label
    settings = next((p.params.aggregate for p in points if p.label == reference), None)
    if settings is None:
        raise ConfigError(f"--reference {reference}: no experiment has {args.param} = "
                          f"{reference} (values: {', '.join(p.label for p in points)})")
    numbers = sweep_numbers(args.name, args.param, model, points, reference,
                            settings.bootstrap.resamples, settings.bootstrap.seed)
    for point, metrics in loaded:
        check_recorded(point, metrics, model, numbers)
    transition = next(m for p, m in loaded if p.label == reference).get("transition")
    preferred = (transition["trial"], int(transition["block"])) if transition else None
    command = canonical_command(args, model, reference, {p.baseline for p in points})
    return write_report(root, args.out, numbers, command, preferred)


def parser() -> ArgumentParser:
    parse = ArgumentParser(prog="kinodyn sweep-report", description=__doc__,
                                    formatter_class=argparse.RawDescriptionHelpFormatter)
    parse.add_argument("name", help="the report's name: reports/sweeps/<name>.md")
    parse.add_argument("--param", required=True, help="the swept params key, e.g. label.horizon")
    parse.add_argument("--reference", type=str, default=None,
                       help="the value the others are compared with (default: the first)")
    parse.add_argument("--model", default=None, help="the model key (default: the only one)")
    which = parse.add_mutually_exclusive_group(required=True)
    which.add_argument("--sweep", nargs="+", metavar="OVERRIDE",
                       help="the sweep command's overrides: exactly its jobs' experiments")
    which.add_argument("--prefix", help="every experiment whose name starts so")
    which.add_argument("--experiments", nargs="+", metavar="NAME", help="these experiments")
    parse.add_argument("--rev", default=None, help="the experiments' baseline (default HEAD)")
    parse.add_argument("--out", type=Path, default=Path("reports/sweeps"))
    return parse


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        written = run(args, Path.cwd())
    except KinodynError as error:
        logger.error("sweep report %s: %s", args.name, error)
        return 1
    for path in written:
        logger.info("wrote %s", path)
    return 0

