"""Performance against the project's targets: ``kinodyn benchmark [--pipeline]``.

Each measurement prints beside its reference: the tight PyTorch loop for training (same model,
same preloaded tensors, batch 32, one thread), the fixed targets otherwise. The table and the
machine facts go to ``reports/benchmark.json``. Timings are wall-clock medians of repeats.
"""

from __future__ import annotations

import logging
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.nn import functional

from kinodyn.config import compose_params
from kinodyn.data.blocks import trial_blocks
from kinodyn.data.encoding import color_table
from kinodyn.data.ingest import ingest
from kinodyn.data.splits import encode_blocks, fit_split_scalers, label_blocks
from kinodyn.explain.gradcam import grad_cam, grad_cam_and_hires_cam, grad_cam_sequence
from kinodyn.explain.groundtruth_tasks import run_benchmark
from kinodyn.failures import ArgumentParser
from kinodyn.learn.models import EventNetCLSTM
from kinodyn.learn.training import TrainConfig, seeded_model, train_classifier
from kinodyn.pipeline.artifacts import read_json, write_json
from kinodyn.pipeline.params import Params, read_params
from kinodyn.pipeline.stage import setup_logging
from kinodyn.tools.benchmark_ensemble import (
    ensemble_benchmarks,
    seed_pipelines,
)
from kinodyn.tools.latency import latency_benchmarks
from kinodyn.tools.measure import (
    benchmark_copy,
    convlstm_forward_macs,
    info_row,
    run_measured,
    target_row,
)

logger = logging.getLogger("kinodyn.benchmark")


def pick_device(requested: str) -> torch.device:
    """``auto``: CUDA when present, else CPU."""
    if requested == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(requested)


def median_seconds(function: Callable[[], Any], repeats: int) -> float:
    """Median wall seconds of ``function()``; CUDA work is waited for inside each timing."""
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        if torch.cuda.is_available():
            torch.cuda.synchronize()
        times.append(time.perf_counter() - started)
    return statistics.median(times)


def tight_loop_epoch(model: torch.nn.Module, x: torch.Tensor, y: torch.Tensor, lr: float,
                     seed: int) -> None:
    """The reference: one epoch of the barest loop over preloaded tensors, batch 32."""
    optimiser = torch.optim.Adam(model.parameters(), lr=lr)
    order = torch.randperm(len(x), generator=torch.Generator().manual_seed(seed))
    model.train()
    for start in range(0, len(x), 32):
        batch = order[start : start + 32]
        optimiser.zero_grad()
        functional.cross_entropy(model(x[batch]), y[batch]).backward()
        optimiser.step()


def run_benchmarks(raw_dir: Path, descriptions: Path, device: torch.device, repeats: int,
                   epochs: int) -> list[dict[str, Any]]:
    torch.set_num_threads(1)
    params = read_params(compose_params("conf", ["dataset=cutting"]))  # the real data's
    objects, block_size = params.dataset.objects, params.encode.block_size
    results: list[dict[str, Any]] = []

    def record(name: str, value: float, unit: str, reference: float, kind: str,
               note: str = "") -> None:
        ratio = value / reference
        met = ratio <= 1 if kind == "at most" else ratio >= 1
        results.append({"measurement": name, "value": value, "unit": unit,
                        "reference": reference, "reference_kind": kind, "ratio": ratio,
                        "met": met, "note": note})
        logger.info("%s: %.3g %s (%s %.3g; ratio %.2f)", name, value, unit, kind, reference, ratio)

    layout = params.dataset.layout
    seconds = median_seconds(lambda: ingest(raw_dir, descriptions, objects, "zucchini",
                                            block_size, 3, layout=layout), repeats)
    record("ingest, 44 trials", seconds, "s", 3.0, "at most")
    data = ingest(raw_dir, descriptions, objects, "zucchini", block_size, 3, layout=layout)
    members = data.splits["random"]
    training_scaler, visual_scaler = fit_split_scalers(data.rows, members["train"], block_size,
                                                       layout)
    blocks = trial_blocks(data.rows, members["train"], block_size, layout)
    table = color_table(params.encode.colormap)
    seconds = median_seconds(lambda: encode_blocks(blocks, training_scaler, visual_scaler, table),
                             repeats)
    record("encode (network + visual images)", 2 * len(blocks) / seconds, "images/s", 200_000,
           "at least", f"{len(blocks)} blocks, two images each")

    labelled = label_blocks(blocks, 3, params.label.feature, params.label.threshold,
                            layout)
    images = encode_blocks(blocks, training_scaler, visual_scaler, table)["images"]
    x = torch.from_numpy(images[labelled["image_index"].to_numpy()]).to(device)
    y = torch.tensor(labelled["label"].to_numpy(), dtype=torch.int64, device=device)
    model = seeded_model("eventnet_c", 9, block_size, seed=0).to(device)
    seconds = median_seconds(lambda: grad_cam(model, x, model.target_layer), repeats)
    record("Grad-CAM, EventNetC", len(x) / seconds, "samples/s", 5000, "at least",
           f"{len(x)} samples, batched")

    results += explanation_benchmarks(params, x, repeats)

    # interleaved, one epoch at a time, after one warm-up epoch each: median seconds per epoch
    reference_model = seeded_model("eventnet_c", 9, block_size, seed=0).to(device)
    ours_model = seeded_model("eventnet_c", 9, block_size, seed=0).to(device)
    config = TrainConfig(learning_rate=1e-3, epochs=1, seed=0, selection="last")
    loop_times, ours_times = [], []
    for repeat in range(epochs + 1):
        loop = median_seconds(lambda r=repeat: tight_loop_epoch(reference_model, x, y, 1e-3, r), 1)
        ours = median_seconds(lambda: train_classifier(ours_model, x, y, None, None, config), 1)
        if repeat:  # the first round warms both up
            loop_times.append(loop)
            ours_times.append(ours)
    loop, ours = statistics.median(loop_times), statistics.median(ours_times)
    results.append({"measurement": "tight PyTorch loop, EventNetC1 epoch", "value": loop,
                    "unit": "s/epoch", "reference": None, "reference_kind": "", "ratio": None,
                    "met": None, "note": f"{len(x)} samples, batch 32, 1 thread"})
    record("train_classifier, EventNetC1 epoch", ours, "s/epoch", 1.25 * loop, "at most",
           "reference = 1.25 x the tight loop above; interleaved epochs, median")
    results += ensemble_benchmarks(x, y, block_size, epochs)
    results += convlstm_benchmarks(len(x), block_size, device, repeats)
    latency_benchmarks(params, data.rows, members["train"],
                       raw_dir / "test" / members["test"][0], record,
                       lambda *row: results.append(info_row(*row)))
    return results


def explanation_benchmarks(params: Params, x: torch.Tensor,
                           repeats: int) -> list[dict[str, Any]]:
    """What the explanation methods add to the cutting pipeline: the
    gradcam stage's HiResCAM (shared with Grad-CAM's pass), the explain_benchmark stage.

    ``x`` ``(N, 3, L, M)`` real images. The ConvLSTM is timed on ``N // 8`` random sequences
    (its time does not depend on the values). Target: the stage at most 90 s on 2 cores.
    """
    assert params.explain_benchmark is not None  # conf/config.yaml composes it
    settings = params.explain_benchmark
    block_size, colormap = params.encode.block_size, params.encode.colormap
    stage = median_seconds(lambda: run_benchmark(settings, block_size, colormap), 1)
    rows = [target_row("explain_benchmark stage (4 tasks x 5 seeds, every method)", stage, "s",
                       90.0, "at most", "simulated trials, on 2 cores")]
    model = seeded_model("eventnet_c", 9, block_size, seed=0)
    lstm = seeded_model("eventnet_clstm", 9, block_size, seed=0)
    sequences = torch.rand(max(len(x) // 8, 32), 3, *x.shape[1:],
                           generator=torch.Generator().manual_seed(0))
    for name, net, inputs, layer in (("EventNetC", model, x, model.target_layer),
                                     ("EventNetCLSTM", lstm, sequences, None)):
        alone = median_seconds(
            lambda n=net, i=inputs, la=layer: grad_cam(n, i, la, batch_size=256) if la
            is not None else grad_cam_sequence(n, i, batch_size=256), repeats)
        both = median_seconds(lambda n=net, i=inputs, la=layer: grad_cam_and_hires_cam(
            n, i, la, batch_size=256), repeats)
        rows.append(target_row(f"Grad-CAM + HiResCAM in one pass, {name}", both / alone,
                               "x Grad-CAM", 1.2, "at most", f"{len(inputs)} samples: "
                               f"{alone:.2f} s alone, {both:.2f} s with HiResCAM"))
    return rows


def peak_matmul_flops(dtype: torch.dtype, device: torch.device, repeats: int) -> float:
    """FLOP/s of a 1024 x 1024 matrix product on one thread: what the core sustains."""
    a = torch.rand(1024, 1024, device=device).to(dtype)
    b = torch.rand(1024, 1024, device=device).to(dtype)
    torch.mm(a, b)
    seconds = median_seconds(lambda: torch.mm(a, b), max(repeats, 5))
    return 2 * 1024**3 / seconds


def convlstm_benchmarks(n_samples: int, block_size: int, device: torch.device,
                        repeats: int) -> list[dict[str, Any]]:
    """EventNetCLSTM's training throughput in float32 and bfloat16 against the core's peak.

    Random sequences ``(n, 3, 3, 9, M)`` (the time does not depend on the values), one epoch
    of ``n_samples / 4`` samples per precision after one warm-up batch; the tight loop is the
    float32 reference, ``train_classifier`` runs the configured bfloat16.
    """
    n = max(n_samples // 4, 32)
    generator = torch.Generator().manual_seed(0)
    x = torch.rand(n, 3, 3, 9, block_size, generator=generator).to(device)
    y = torch.randint(0, 2, (n,), generator=generator).to(device)
    model = seeded_model("eventnet_clstm", 9, block_size, seed=0).to(device)
    assert isinstance(model, EventNetCLSTM)
    tight_loop_epoch(model, x[:32], y[:32], 1e-3, 0)
    loop = median_seconds(lambda: tight_loop_epoch(model, x, y, 1e-3, 1), 1)
    bf16 = TrainConfig(learning_rate=1e-3, epochs=1, seed=0, selection="last",
                       precision="bfloat16")
    ours = median_seconds(lambda: train_classifier(model, x, y, None, None, bf16), 1)
    train_flops = 3 * 2 * convlstm_forward_macs(model, 3) * n  # forward + two backward products
    peak32 = peak_matmul_flops(torch.float32, device, repeats)
    peak16 = peak_matmul_flops(torch.bfloat16, device, repeats)
    rows = [
        info_row("EventNetCLSTM training, float32 tight loop", n / loop, "samples/s",
              f"{train_flops / loop / 1e9:.0f} GFLOP/s in the gate convolutions = "
              f"{train_flops / loop / peak32:.0%} of the float32 matmul peak"),
        info_row("EventNetCLSTM train_classifier, bfloat16 autocast", n / ours, "samples/s",
              f"{loop / ours:.2f}x the float32 loop; {train_flops / ours / peak16:.0%} of the "
              f"bfloat16 matmul peak"),
        info_row("matmul peak, float32, one thread", peak32 / 1e9, "GFLOP/s", "1024 x 1024"),
        info_row("matmul peak, bfloat16, one thread", peak16 / 1e9, "GFLOP/s", "1024 x 1024"),
    ]
    for row in rows:
        logger.info("%s: %.4g %s (%s)", row["measurement"], row["value"], row["unit"],
                    row["note"])
    return rows


def measure_pipeline(project: Path, data: Path, seeds: list[int] | None,
                     breakdown: bool = False) -> list[dict[str, Any]]:
    """The real-data reproduction from an empty cache in throwaway copies, and a no-op repro.

    The target's scope is the paper's: C1, C2, CLSTM and the three Gen models with one seed,
    Grad-CAM and the report, with the trust study (beyond the paper) switched off
    (``trust.models=[]``). ``breakdown`` adds a second copy that runs every stage, trust
    included, one ``dvc repro --single-item`` at a time from an empty cache: each stage's wall
    time and peak memory, and their sum. ``seeds`` overrides train.seeds (the target: one seed).
    """
    seed_override = ([f"train.seeds=[{','.join(map(str, seeds))}]"] if seeds is not None
                     else [])
    results: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as folder:
        copy = benchmark_copy(project, data, ["dataset=cutting", *seed_override,
                                              "trust.models=[]", "trust.reduced=[]"],
                              Path(folder) / "paper")
        total, peak_mb = run_measured(["dvc", "repro"], copy)
        results.append(target_row("real-data reproduction of the paper's models, empty cache",
                                  total, "s", 300.0, "at most", f"dataset=cutting, seeds "
                                  f"{seeds}: C1, C2, CLSTM, Gen x 3, Grad-CAM, report; trust "
                                  "study off"))
        started = time.perf_counter()
        subprocess.run(["dvc", "repro"], cwd=copy, check=True, capture_output=True)
        no_op = time.perf_counter() - started
        if breakdown:
            everything = benchmark_copy(project, data, ["dataset=cutting", *seed_override],
                                        Path(folder) / "all")
            stages = stage_breakdown(everything)
            peak_mb = max([peak_mb] + [row["peak_mb"] for row in stages])
            results.append(info_row("every stage, trust included, one at a time", sum(
                row["value"] for row in stages), "s", f"sum of the {len(stages)} stages below "
                "(each its own dvc call), empty cache"))
            results += [{k: v for k, v in row.items() if k != "peak_mb"} for row in stages]
            seconds, _ = run_measured(["dvc", "repro", "--single-item", "scale"], everything)
            results.append(info_row("DVC cost of one up-to-date stage", seconds, "s",
                                 "dvc repro --single-item scale, nothing to run"))
        results.append(target_row("peak memory of any stage", peak_mb, "MB", 2048.0, "at most",
                            "largest resident set of a dvc call, its stage process or the "
                            "stage's workers (wait4)"))
        results.append(target_row("no-op dvc repro", no_op, "s", 5.0, "at most",
                            "every stage up to date"))
    return results


def stage_names(project: Path) -> list[str]:
    """The stages of ``project``'s dvc.yaml in the order written (a topological order)."""
    listed = subprocess.run(["dvc", "stage", "list", "--name-only"], cwd=project, check=True,
                            capture_output=True, text=True).stdout
    return [name for name in listed.split() if name]


def stage_breakdown(copy: Path) -> list[dict[str, Any]]:
    """Every stage of ``copy`` from an empty cache, one ``dvc repro --single-item`` at a time,
    in the graph's order: wall seconds (DVC's own cost for the stage included) and peak RSS
    (also under ``peak_mb``)."""
    rows: list[dict[str, Any]] = []
    for name in stage_names(copy):
        seconds, peak_mb = run_measured(["dvc", "repro", "--single-item", name], copy)
        rows.append({**info_row(f"stage {name}", seconds, "s", f"peak RSS {peak_mb:.0f} MB"),
                     "peak_mb": peak_mb})
        logger.info("stage %s: %.1f s, peak RSS %.0f MB", name, seconds, peak_mb)
    return rows


def markdown(results: list[dict[str, Any]]) -> str:
    """The results as a Markdown table: value, reference, ratio, met, and the note."""
    lines = ["| measurement | value | reference | ratio | met | note |",
             "|---|---:|---:|---:|---|---|"]
    for r in results:
        reference = "" if r["reference"] is None else f"{r['reference_kind']} {r['reference']:.3g}"
        ratio = "" if r["ratio"] is None else f"{r['ratio']:.2f}"
        met = "" if r["met"] is None else ("yes" if r["met"] else "**no**")
        lines.append(f"| {r['measurement']} | {r['value']:.3g} {r['unit']} | {reference} | "
                     f"{ratio} | {met} | {r.get('note', '')} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="kinodyn benchmark", description=__doc__)
    parser.add_argument("--raw-dir", type=Path, default=Path("data/raw/cutting_datasets"))
    parser.add_argument("--device", default="auto", help="auto (CUDA if present), cpu or cuda")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--epochs", type=int, default=2, help="epochs timed for training")
    parser.add_argument("--pipeline", action="store_true",
                        help="also time the full reproduction (one seed), the real-data "
                        "pipeline with three seeds and a fresh clone's dvc repro, each in a "
                        "throwaway copy")
    parser.add_argument("--stages", action="store_true",
                        help="with --pipeline: also run every stage, trust included, one at a "
                        "time from an empty cache (its time and memory)")
    parser.add_argument("--out", type=Path, default=Path("reports/benchmark.json"))
    parser.add_argument("--bags", action="store_true",
                        help="only the read speed of ROS bags against the CSV reader, one real "
                        "trial side by side (kinodyn.tools.bag_benchmark); nothing written")
    parser.add_argument("--bag-trial", type=Path, help="with --bags: this CSV trial folder "
                        "(default: the median train trial of --raw-dir)")
    args = parser.parse_args(argv)
    setup_logging()
    if args.bags:
        from kinodyn.tools.bag_benchmark import bag_benchmark

        bag_benchmark(args.raw_dir, args.repeats, args.bag_trial)
        return 0
    device = pick_device(args.device)
    raw_dir = args.raw_dir.resolve()
    results = run_benchmarks(raw_dir, raw_dir.parent / "dataset_descriptions.csv", device,
                             args.repeats, args.epochs)
    if args.pipeline:
        results += measure_pipeline(Path.cwd(), raw_dir.parent, seeds=[0],
                                    breakdown=args.stages)
        results += seed_pipelines(Path.cwd(), raw_dir.parent, ["dataset=cutting"], [])
    machine = {"device": str(device), "device_name": (torch.cuda.get_device_name(device)
                                                      if device.type == "cuda" else
                                                      platform.processor() or platform.machine()),
               "cpu_count": os.cpu_count(), "torch_threads": torch.get_num_threads(),
               "python": sys.version.split()[0], "torch": torch.__version__,
               "numpy": np.__version__, "platform": platform.platform()}
    # rows of whole commands timed by kinodyn.tools.timed (the sweeps) are not measured here
    kept = ([r for r in read_json(args.out)["results"] if "command" in r]
            if args.out.exists() else [])
    write_json(args.out, {"machine": machine, "results": results + kept})
    sys.stdout.write(f"device: {device}\n{markdown(results)}\n")
    return 0

