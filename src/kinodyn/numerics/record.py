"""The numerics a run computed with, as its provenance records them, and whether two runs'
numerics match.

Two runs whose records match (:func:`numerics_differences` is empty) computed the same bits:
their reports are compared byte for byte. Otherwise (another CPU kind that the pins cannot make
compute alike, another torch or NumPy, a bfloat16 run on another CPU) they are compared within
``diff.numerics_tolerance`` and the comparison says, in one line, which numerics differ.

Across numerics only the seed-mean F1 scores are compared (:data:`ACROSS_NUMERICS`): other bits
give other trained weights, so per-seed confusion counts, figures and attribution scores move
freely (between an AVX-512 and an AVX2 CPU, EventNetP's test F1 C=1 moved 0.58 -> 0.61, a
held-out model's 0.74 -> 0.69, while single seeds' counts moved by hundreds).
"""

from __future__ import annotations

import json
import platform
import re
from collections.abc import Iterable, Mapping
from functools import cache
from importlib import metadata
from typing import Any

from kinodyn.numerics import cpu_flags, cpu_model, native_bfloat16, numerics_in_force
from kinodyn.numerics.fingerprint import fingerprint

#: The packages whose arithmetic or writers decide a report's bytes.
COMPUTING_PACKAGES: tuple[str, ...] = ("torch", "numpy", "scipy", "pandas", "pyarrow",
                                       "matplotlib", "scikit-learn", "captum", "quantus")
#: The metrics compared when two runs' numerics differ: each model's seed-mean F1 per class.
ACROSS_NUMERICS = re.compile(r"scores\.[^.]+\.(?:train|test)_f1_\d+\.mean")
#: The CPU flags that decide which kernels a library may pick, recorded for the reader.
RECORDED_FLAGS: tuple[str, ...] = ("avx2", "fma", "avx512f", "avx512_bf16", "amx_bf16")


def installed_versions(names: Iterable[str] = COMPUTING_PACKAGES) -> dict[str, str]:
    """``{package: version}`` (``not installed`` for a missing one)."""
    versions = {}
    for name in names:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


@cache
def process_fingerprint() -> dict[str, str]:
    """This process's :func:`~kinodyn.numerics.fingerprint.fingerprint`, computed once (its
    kernels and thread counts are fixed when it starts)."""
    return fingerprint()


def numerics_record(precisions: Iterable[str]) -> dict[str, Any]:
    """What this process computes with (provenance's ``numerics``): the CPU (model, machine,
    the flags of :data:`RECORDED_FLAGS`), the C library, the mode and the pins in force,
    PyTorch's kernel capability, the thread counts of torch and of each loaded BLAS/OpenMP
    library, the computing packages' versions, the fingerprint digests, and the training
    precisions of the run (``precisions``: those of its models). Takes a few seconds (the
    fingerprint)."""
    in_force = numerics_in_force()
    flags = cpu_flags()
    return {
        "cpu": {"model": cpu_model(), "machine": platform.machine(),
                "flags": [flag for flag in RECORDED_FLAGS if flag in flags],
                "native_bfloat16": native_bfloat16(flags)},
        # NumPy's float64 sin/cos without AVX-512 dispatch are the C library's
        "libc": " ".join(platform.libc_ver()),
        "mode": in_force["mode"],
        "pins": in_force["pins"],
        "capability": in_force["capability"],
        "threads": {"torch": in_force["torch_threads"],
                    "torch_interop": in_force["torch_interop_threads"],
                    "libraries": in_force["libraries"]},
        "packages": installed_versions(),
        "precisions": sorted(set(precisions)),
        "fingerprint": dict(process_fingerprint()),
    }


def numerics_differences(recorded: Mapping[str, Any] | None,
                         current: Mapping[str, Any] | None) -> list[str]:
    """What differs between two runs' numerics, one short phrase each; empty when they computed
    the same bits: the same fingerprint, kernel capability and computing packages, and, for a
    run with bfloat16 training (whose bytes depend on the CPU), the same CPU model. A run that
    recorded no numerics (made before they were recorded) gives no evidence of a difference:
    empty, so it is compared byte for byte, the strictest comparison."""
    if not recorded or not current:
        return []
    differences = []
    for name, value in recorded["fingerprint"].items():
        if current["fingerprint"].get(name) != value:
            differences.append(f"fingerprint '{name}' {value} -> "
                               f"{current['fingerprint'].get(name)}")
    if recorded["capability"] != current["capability"]:
        differences.append(f"capability {recorded['capability']} -> {current['capability']}")
    for name, version in recorded["packages"].items():
        if current["packages"].get(name) != version:
            differences.append(f"{name} {version} -> {current['packages'].get(name)}")
    if "bfloat16" in recorded["precisions"] + current["precisions"] and \
            recorded["cpu"]["model"] != current["cpu"]["model"]:
        differences.append(f"bfloat16 training on CPU {recorded['cpu']['model']!r} -> "
                           f"{current['cpu']['model']!r}")
    return differences


def numerics_of_provenance(text: str | bytes | None) -> dict[str, Any] | None:
    """The ``numerics`` entry of a ``provenance.json``'s text (None when absent)."""
    if not text:
        return None
    return json.loads(text).get("numerics")


def metric_values(metrics: Any, prefix: str = "") -> dict[str, float]:
    """``{dotted.key: number}`` of every number in a metrics JSON tree (booleans excluded)."""
    values: dict[str, float] = {}
    if isinstance(metrics, Mapping):
        items: Iterable[tuple[str, Any]] = metrics.items()
    elif isinstance(metrics, list):
        items = ((str(i), v) for i, v in enumerate(metrics))
    else:
        if isinstance(metrics, int | float) and not isinstance(metrics, bool):
            values[prefix] = float(metrics)
        return values
    for key, value in items:
        values.update(metric_values(value, f"{prefix}.{key}" if prefix else key))
    return values


def metrics_beyond(old: Any, new: Any, tolerance: float,
                   compared: re.Pattern[str] | None = None) -> list[str]:
    """The numbers of two metrics trees (those whose dotted key ``compared`` matches in full;
    None: all) that moved by more than ``tolerance`` (NaN equals NaN), appeared or vanished,
    as ``key old -> new``."""
    before, after = metric_values(old), metric_values(new)
    moved = []
    keys = before.keys() | after.keys()
    for key in sorted(k for k in keys if compared is None or compared.fullmatch(k)):
        a, b = before.get(key), after.get(key)
        if a is None or b is None:
            moved.append(f"{key} {a} -> {b}")
        elif a != b and not (a != a and b != b) and not abs(a - b) <= tolerance:
            moved.append(f"{key} {a:g} -> {b:g}")
    return moved
