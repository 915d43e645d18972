"""``kinodyn predict``: a trained run on raw trial folders, and its ONNX export.

::

    kinodyn predict --dataset cutting --model c1 --seed 0 \\
        --trial data/raw/cutting_datasets/test/06_05/01 --out predictions
    kinodyn predict --dataset cutting --model c1 --seed 0 --onnx export/c1.onnx
    kinodyn predict --dataset mine --model mine_c --seed 0 --bag new.bag --out predictions

For each ``--trial`` folder (the authors' raw format), and each ``--bag`` (a ROS 1 or ROS 2
bag, replayed row by row through the streaming predictor; topics and fields from the run's
``dataset.bag`` or a ``--topics`` file of the same keys), it writes ``<out>/<day>_<trial>.parquet``
and ``.csv`` (one row per block: :meth:`kinodyn.online.predictor.Predictor.table`) and
``<out>/<day>_<trial>.png`` (its timeline, :func:`kinodyn.report.timeline.plot_timeline`).

An error names what exists and what to run: the known datasets (``conf/dataset/``), the
model keys of ``params.yaml`` and the runs trained under ``models/`` (or ``dvc repro`` where
nothing is yet), the trials beside a trial folder that does not exist.
"""

from __future__ import annotations

import argparse
import difflib
import logging
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import torch
import yaml

from kinodyn.data.bags import BAG_SUFFIXES
from kinodyn.data.ingest import Trial
from kinodyn.errors import ArtifactError, ConfigError, KinodynError, RawDataError
from kinodyn.failures import ArgumentParser
from kinodyn.online.predictor import METHODS, Predictor
from kinodyn.online.run import run_files
from kinodyn.pipeline.artifacts import atomic_path, write_parquet
from kinodyn.pipeline.params import BagParams, load_params, read_section
from kinodyn.pipeline.stage import setup_logging
from kinodyn.report.timeline import (
    block_ends,
    lead_text,
    plot_timeline,
    trial_lead,
    trial_timeline,
)

logger = logging.getLogger("kinodyn.predict")
#: how many names an error lists before "..."
SHOWN = 12
#: what makes the pipeline's outputs (``dvc.yaml``'s train stage and everything before it)
REPRO_HINT = "run `dvc repro train` (or `dvc repro`) first"


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = ArgumentParser(prog="kinodyn predict", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dataset", help="the dataset of the pipeline's outputs (cutting)")
    parser.add_argument("--model", help="the model key (models.<key>: c1, clstm, p ...)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--root", type=Path, default=Path("."), help="the pipeline checkout")
    parser.add_argument("--checkpoint", type=Path, help="instead of the run's name: its files")
    parser.add_argument("--scalers", type=Path)
    parser.add_argument("--params", type=Path)
    parser.add_argument("--trial", type=Path, action="append", default=[],
                        help="a trial folder <day>/<trial> of raw files (repeatable)")
    parser.add_argument("--bag", type=Path, action="append", default=[],
                        help="a ROS 1 or ROS 2 bag of one trial (repeatable; docs/own-data.md)")
    parser.add_argument("--topics", type=Path, help="a YAML file of dataset.bag's keys "
                        "(topics, max_age_s, typestore) for --bag; default: the run's")
    parser.add_argument("--methods", nargs="+", default=["paper"], choices=list(METHODS),
                        help="the explanations whose main feature each block gets (occlusion "
                        "needs the run named in its pipeline checkout)")
    parser.add_argument("--out", type=Path, help="folder of the tables and figures")
    parser.add_argument("--onnx", type=Path, help="also export the model as ONNX here")
    args = parser.parse_args(argv)
    if (args.trial or args.bag) and args.out is None:
        parser.error("--trial and --bag need --out")
    if not args.trial and not args.bag and args.onnx is None:
        parser.error("nothing to do: give --trial or --bag (and --out) or --onnx")
    return args


def load_predictor(args: argparse.Namespace) -> Predictor:
    files = (args.checkpoint, args.scalers, args.params)
    if all(path is not None for path in files):
        return Predictor.from_files(*files, methods=args.methods)
    if args.dataset is None or args.model is None:
        raise ConfigError("name the run (--dataset, --model, --seed) or give --checkpoint, "
                          "--scalers and --params")
    check_run(args.root, args.dataset, args.model, args.seed)
    return Predictor.from_run(args.dataset, args.model, args.seed, args.root, args.methods)


def listed(names: Sequence[str]) -> str:
    """``a, b, c`` (at most :data:`SHOWN`, then how many more)."""
    more = f" and {len(names) - SHOWN} more" if len(names) > SHOWN else ""
    return ", ".join(names[:SHOWN]) + more


def close_to(name: str, names: Sequence[str]) -> str:
    """`` (did you mean 'x'?)`` for the nearest of ``names``, or nothing."""
    near = difflib.get_close_matches(name, names, n=1)
    return f" (did you mean {near[0]!r}?)" if near else ""


def check_run(root: Path, dataset: str, model: str, seed: int) -> None:
    """Before loading run ``<model>-s<seed>``: the error that names what exists instead.

    An unknown dataset lists ``conf/dataset/``'s; an unknown model key lists the params'
    and the runs trained; a run not trained, or no ``models/`` or scalers yet, says to run
    the pipeline. The run's own files are then checked by its loader."""
    conf = root / "conf" / "dataset"
    known = sorted(path.stem for path in conf.glob("*.yaml"))
    if known and dataset not in known:
        raise ConfigError(f"unknown dataset {dataset!r}{close_to(dataset, known)}: the "
                          f"datasets of {conf} are {listed(known)}")
    files = run_files(root, dataset, model, seed)  # the pipeline's outputs are this dataset's
    models_dir = files.checkpoint.parent
    trained = sorted(path.stem for path in models_dir.glob("*.safetensors"))
    runs = (f"the runs trained under {models_dir} are {listed(trained)}" if trained else
            f"no run is trained yet (no {models_dir}/*.safetensors): {REPRO_HINT}")
    keys = list(load_params(files.params, validate=False).get("models") or {})
    if model not in keys:
        raise ConfigError(f"unknown model {model!r}{close_to(model, keys)}: the models of "
                          f"{files.params} (dataset {dataset}) are {listed(keys) or 'none'}; "
                          f"{runs}")
    if not files.checkpoint.is_file():
        raise ArtifactError(f"{files.checkpoint}: run {files.checkpoint.stem} is not trained; "
                            f"{runs if trained else REPRO_HINT}")
    if not files.scalers.is_file():
        raise ArtifactError(f"{files.scalers}: the fitted scalers are missing; {REPRO_HINT}")


def check_trial_folder(folder: Path) -> None:
    """A ``--trial`` folder that is not one: the error lists the folders beside it (or under
    its nearest existing parent), where the trials are."""
    if folder.is_dir():
        return
    parent = folder.parent
    while not parent.is_dir() and parent != parent.parent:
        parent = parent.parent
    beside = sorted(path.name for path in parent.iterdir() if path.is_dir()) if \
        parent.is_dir() else []
    where = (f"the folders under {parent} are {listed(beside)}" if beside else
             f"{parent} holds no folder")
    raise RawDataError(trial_name(folder), str(folder), f"trial folder does not exist; {where} "
                       "(a trial is <raw_dir>/<split folder>/<day>/<trial>)")


def bag_settings(predictor: Predictor, topics: Path | None) -> BagParams:
    """``dataset.bag`` of the run's params, or of the ``--topics`` YAML file; checked as the
    params are (each of the run's features mapped once)."""
    if topics is not None:
        settings = read_section(BagParams, yaml.safe_load(topics.read_text(encoding="utf-8")),
                                str(topics))
    elif predictor.trained.params.dataset.bag is not None:
        settings = predictor.trained.params.dataset.bag
    else:
        raise ConfigError("--bag: the run's dataset reads CSV trial folders (no dataset.bag); "
                          "give --topics FILE, a YAML file of dataset.bag's keys (topics, "
                          "max_age_s, typestore; docs/own-data.md)")
    if set(settings.topics) != set(predictor.layout.names):
        raise ConfigError(f"--bag: the topics must map each of the run's features "
                          f"({', '.join(predictor.layout.names)}) once, got "
                          f"{', '.join(settings.topics)}")
    return settings


def trial_name(folder: Path) -> str:
    """``<day>/<trial>`` of a trial folder (its two last path parts)."""
    resolved = folder.resolve()
    return f"{resolved.parent.name}/{resolved.name}"


def write_trial(predictor: Predictor, trial: Trial, table: pd.DataFrame, out: Path) -> None:
    """The trial's table (parquet and CSV) and timeline figure under ``out``."""
    stem = trial.trial_id.replace("/", "_")
    write_parquet(out / f"{stem}.parquet", table)
    with atomic_path(out / f"{stem}.csv") as tmp:
        table.to_csv(tmp, index=False)
    trained, block = predictor.trained, table["block"].to_numpy(np.int64)
    horizon = trained.params.label.horizon_of(trained.split)
    labels, predicted = table["label"].to_numpy(np.int64), table["predicted"].to_numpy(np.int64)
    known = labels >= 0
    lead = trial_lead(block[known], labels[known], predicted[known], horizon,
                      block_ends(trial.stamp_ns, trained.block_size))
    rows = pd.DataFrame(trial.features, columns=list(predictor.layout.names))
    rows.insert(0, "stamp_ns", trial.stamp_ns)
    first = predictor.methods[0]
    plot_timeline(trial_timeline(
        f"{trained.run}, trial {trial.trial_id}: {lead_text(lead)}; main feature by {first}",
        rows, block, table["p_inhibited"].to_numpy(),
        labels, table[f"{first}_row"].to_numpy(np.int64), lead, predictor.layout,
        trained.block_size), out / f"{stem}.png")
    logger.info("trial %s: %d blocks, %d predicted C = 1; wrote %s.{parquet,csv,png}",
                trial.trial_id, len(table), int(predicted.sum()), out / stem)


def main(argv: Sequence[str] | None = None) -> int:
    setup_logging()
    torch.set_num_threads(1)
    try:
        args = parse_args(argv)
        for folder in args.trial:  # before loading: the cheap mistake first
            check_trial_folder(folder)
        predictor = load_predictor(args)
        if args.onnx is not None:
            from kinodyn.online.export import export_onnx

            export_onnx(predictor.trained, args.onnx)
        for folder in args.trial:
            trial, table = predictor.predict_trial(folder, trial_name(folder))
            write_trial(predictor, trial, table, args.out)
        if args.bag:
            settings = bag_settings(predictor, args.topics)
        for bag in args.bag:
            name = trial_name(bag.with_suffix("") if bag.suffix in BAG_SUFFIXES else bag)
            trial, table = predictor.predict_bag(bag, name, settings.topics, settings.max_age_s,
                                                 settings.typestore)
            write_trial(predictor, trial, table, args.out)
    except KinodynError as error:
        logger.error("%s", error)
        return 1
    return 0
