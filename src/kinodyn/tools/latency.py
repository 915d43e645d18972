"""Per-block latency on the robot: predict + explain one block as it completes, one thread.

Rows of :mod:`kinodyn.tools.benchmark`: p50 and p99 over the blocks of one real test trial
(pushed three times after a warm-up pass), for PyTorch (:meth:`kinodyn.online.Predictor.push`:
the row that completes a block, its image, the forward and Grad-CAM's backward pass, the
display map and main feature) and onnxruntime (the same image, the exported graph, whose
EventNetC output holds the Grad-CAM map; the ConvLSTM's graph predicts only). The timings
do not depend on the weights: the networks are freshly initialised.
"""

from __future__ import annotations

import logging
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from kinodyn.data.encoding import color_table
from kinodyn.data.ingest import Trial, read_trial
from kinodyn.data.splits import fit_split_scalers
from kinodyn.evaluation import main_feature
from kinodyn.explain.maps import display_maps
from kinodyn.learn.experiment import SEQUENCE_LENGTH
from kinodyn.learn.training import seeded_model
from kinodyn.names.features import FeatureLayout
from kinodyn.online.export import export_onnx, onnx_session
from kinodyn.online.predictor import Predictor
from kinodyn.online.run import TrainedRun
from kinodyn.online.stream import RowStream
from kinodyn.pipeline.params import Params

logger = logging.getLogger(__name__)

#: How many times the trial is pushed (after one warm-up pass).
PASSES = 3


def _rows(trial: Trial, layout: FeatureLayout) -> list[dict[str, object]]:
    return [{"seq": int(s), "stamp_ns": int(t), **dict(zip(layout.names, f.tolist(),
                                                            strict=True))}
            for s, t, f in zip(trial.seq, trial.stamp_ns, trial.features, strict=True)]


def torch_block_seconds(predictor: Predictor, rows: list[dict[str, object]]) -> np.ndarray:
    """Seconds of each :meth:`Predictor.push` that returned a block's result."""
    times = []
    for repeat in range(PASSES + 1):
        predictor.reset()
        for row in rows:
            started = time.perf_counter()
            result = predictor.push(row)
            seconds = time.perf_counter() - started
            if result is not None and repeat:
                times.append(seconds)
    return np.array(times)


def onnx_block_seconds(predictor: Predictor, session: Any,
                       rows: list[dict[str, object]]) -> np.ndarray:
    """Seconds per completed block of the same path through onnxruntime (rows checked and
    assembled by :class:`RowStream`, the image, the graph, the main feature of its map)."""
    stream = RowStream(predictor.layout, predictor.trained.block_size)
    size = (len(predictor.layout), predictor.trained.block_size)
    frames: list[np.ndarray] = []
    times = []
    for repeat in range(PASSES + 1):
        stream.reset()
        frames.clear()
        for row in rows:
            started = time.perf_counter()
            completed = stream.push(row)
            if completed is None:
                continue
            frames = [*frames, predictor.images(completed.values[None])[0]][-SEQUENCE_LENGTH:]
            if predictor.sequence and len(frames) < SEQUENCE_LENGTH:
                continue
            x = np.stack(frames)[None] if predictor.sequence else frames[-1][None]
            outputs = session.run(None, {"images": x})
            if len(outputs) > 1:
                main_feature(display_maps(outputs[1], size))
            if repeat:
                times.append(time.perf_counter() - started)
    return np.array(times)


def latency_benchmarks(params: Params, rows_table: Any, train_trials: list[str],
                       trial_folder: Path, record: Any, info: Any) -> None:
    """Add the latency rows through the benchmark's ``record`` (with a target) and ``info``."""
    layout, block_size = params.dataset.layout, params.encode.block_size
    scaler, _ = fit_split_scalers(rows_table, train_trials, block_size, layout)
    trial = read_trial(trial_folder, f"{trial_folder.parent.name}/{trial_folder.name}", layout)
    rows = _rows(trial, layout)
    for architecture, title in (("eventnet_c", "EventNetC"), ("eventnet_clstm", "EventNetCLSTM")):
        model = seeded_model(architecture, len(layout), block_size, seed=0).eval()
        trained = TrainedRun(model, architecture, "random", f"{architecture}-benchmark", scaler,
                             color_table(params.encode.colormap), params)
        predictor = Predictor(trained)
        with tempfile.TemporaryDirectory() as folder:
            session = onnx_session(export_onnx(trained, Path(folder) / "model.onnx")[0])
            for engine, seconds in (("PyTorch", torch_block_seconds(predictor, rows)),
                                    ("onnxruntime", onnx_block_seconds(predictor, session,
                                                                       rows))):
                what = "predict + Grad-CAM" if engine == "PyTorch" or architecture == \
                    "eventnet_c" else "predict only"
                name = f"per-block {what}, {title}, {engine}, one thread"
                note = (f"trial {trial.trial_id}: {len(seconds)} blocks ({PASSES} passes); "
                        "from the row completing a block to its result")
                p50, p99 = (float(np.percentile(seconds, q)) * 1e3 for q in (50, 99))
                info(f"{name}, p50", p50, "ms", note)
                if architecture == "eventnet_c":
                    record(f"{name}, p99", p99, "ms", 1.0, "at most", note)
                else:
                    info(f"{name}, p99", p99, "ms", note)
        torch.set_num_threads(1)
