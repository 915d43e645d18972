"""The one place that fixes the numerics of every process that computes.

A float32 convolution, a NumPy ``exp`` or an OpenBLAS product gives other bits on a CPU with
AVX-512 than on one with AVX2 only, and other bits with two threads than with one, because
each library picks its kernels (and so the order of its sums) at run time. The pipeline's
promise (reports that rebuild byte for byte, an audit that reproduces a past run) needs every
process to pick the same ones. :func:`pin_numerics` sets, in ``os.environ``:

- everywhere, one thread per process (``OMP_NUM_THREADS``, ``MKL_NUM_THREADS``,
  ``OPENBLAS_NUM_THREADS``, ``NUMEXPR_NUM_THREADS``, ``VECLIB_MAXIMUM_THREADS``): the
  convolutions are tiny, parallelism is across processes;
- on an x86-64 CPU with AVX2 and FMA, the AVX2 code paths of every library that dispatches on
  the CPU: PyTorch's own kernels (``ATEN_CPU_CAPABILITY=avx2``), oneDNN's convolutions
  (``ONEDNN_MAX_CPU_ISA=AVX2``), MKL (conditional numerical reproducibility,
  ``MKL_CBWR=AVX2,STRICT``), NumPy's ufuncs and reductions (its AVX-512 dispatch targets
  disabled, ``NPY_DISABLE_CPU_FEATURES``), NumPy's OpenBLAS (``OPENBLAS_CORETYPE=Haswell``)
  and Arrow's compute kernels (``ARROW_USER_SIMD_LEVEL=AVX2``). A CPU with AVX-512 then
  computes like one with AVX2 only, at about its speed.

The libraries read these when they load, so the pins must be set before the first
``import numpy`` or ``import torch`` of the process: ``stages/__init__.py`` and
``kinodyn/__init__.py`` call :func:`pin_numerics` first, so every stage (``python -m
stages.<name>``), every ``kinodyn <subcommand>`` and every process they spawn (the
variables are inherited) runs pinned. A process that had already loaded NumPy or torch gets
the thread counts (set at run time) but not the kernels; :func:`numerics_in_force` says what
actually holds.

Where the ISA pins cannot apply (arm64, an x86-64 CPU without AVX2) only the thread pins are
set: such a machine computes its own bits, and the report comparisons fall back to
tolerances (:mod:`kinodyn.numerics.record`). ``KINODYN_NUMERICS=native`` skips the ISA pins on
purpose, e.g. for bfloat16 training on a CPU with native bfloat16 (oneDNN capped at AVX2 has
no bfloat16 instructions).

Standard library only: this module runs before NumPy and torch are imported.
"""

from __future__ import annotations

import os
import platform
import sys
from dataclasses import dataclass
from functools import cache

#: The environment variable that chooses the numerics: ``pinned`` (default) or ``native``.
MODE_VARIABLE = "KINODYN_NUMERICS"
MODES: tuple[str, ...] = ("pinned", "native")

#: One thread per process, for every threading library a stage may load.
THREAD_PINS: dict[str, str] = {
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "NUMEXPR_NUM_THREADS": "1",
    "VECLIB_MAXIMUM_THREADS": "1",
}

#: NumPy's AVX-512 dispatch targets (NumPy >= 2.4 groups them so; it refuses names it does not
#: know, which is why pyproject.toml asks for numpy>=2.4).
NUMPY_AVX512_TARGETS = "X86_V4 AVX512_ICL AVX512_SPR"

#: Every variable a pin may set, in the order provenance lists them.
PIN_VARIABLES: tuple[str, ...] = (
    "ATEN_CPU_CAPABILITY", "ONEDNN_MAX_CPU_ISA", "MKL_CBWR", "NPY_DISABLE_CPU_FEATURES",
    "OPENBLAS_CORETYPE", "ARROW_USER_SIMD_LEVEL", *THREAD_PINS)


@cache
def cpu_flags() -> frozenset[str]:
    """The CPU's feature flags as Linux reports them (``/proc/cpuinfo``); empty elsewhere."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith(("flags", "Features")):
                    return frozenset(line.split(":", 1)[1].split())
    except OSError:
        pass
    return frozenset()


@cache
def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``), or what :mod:`platform` knows."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def x86_avx2(machine: str, flags: frozenset[str]) -> bool:
    """Whether the ISA pins can apply: an x86-64 CPU with AVX2 and FMA (PyTorch's and oneDNN's
    AVX2 kernels need both)."""
    return machine.lower() in ("x86_64", "amd64") and {"avx2", "fma"} <= flags


def native_bfloat16(flags: frozenset[str]) -> bool:
    """Whether the CPU computes bfloat16 natively (AVX-512 BF16 or AMX BF16); without it,
    bfloat16 autocast is emulated and about 10x slower than float32."""
    return bool({"avx512_bf16", "amx_bf16"} & flags)


def isa_pins(machine: str, flags: frozenset[str]) -> dict[str, str]:
    """The variables that give every library its AVX2 code path ({} where none can apply)."""
    if not x86_avx2(machine, flags):
        return {}
    return {
        "ATEN_CPU_CAPABILITY": "avx2",
        "ONEDNN_MAX_CPU_ISA": "AVX2",
        "MKL_CBWR": "AVX2,STRICT",
        "NPY_DISABLE_CPU_FEATURES": NUMPY_AVX512_TARGETS,
        "OPENBLAS_CORETYPE": "Haswell",
        "ARROW_USER_SIMD_LEVEL": "AVX2",
    }


@dataclass(frozen=True)
class Pins:
    """What :func:`pin_numerics` set: ``mode`` (``pinned`` or ``native``), ``variables`` (name
    to value), ``isa`` (whether the ISA pins apply on this CPU) and ``late`` (the libraries
    already loaded, whose kernels the pins came too late for)."""

    mode: str
    variables: dict[str, str]
    isa: bool
    late: tuple[str, ...]


def numerics_mode(environ: dict[str, str] | os._Environ[str] = os.environ) -> str:
    """``KINODYN_NUMERICS``: ``pinned`` unless set to ``native``; anything else is refused."""
    mode = environ.get(MODE_VARIABLE, "pinned") or "pinned"
    if mode not in MODES:
        raise ValueError(f"{MODE_VARIABLE}={mode!r}: expected one of {', '.join(MODES)}")
    return mode


def wanted_pins(environ: dict[str, str] | os._Environ[str] = os.environ) -> dict[str, str]:
    """The variables this machine's processes run with, in mode ``KINODYN_NUMERICS``."""
    isa = {} if numerics_mode(environ) == "native" else isa_pins(
        platform.machine(), cpu_flags())
    return {**isa, **THREAD_PINS}


def pin_numerics() -> Pins:
    """Set the pins in ``os.environ`` (overriding what was there: pins are pins) before NumPy
    and torch load; for a library already loaded, set its thread count at run time.
    Idempotent; returns what it set."""
    mode = numerics_mode()
    variables = wanted_pins()
    os.environ.update(variables)
    late = tuple(name for name in ("numpy", "torch") if name in sys.modules)
    if "torch" in sys.modules:
        import torch

        torch.set_num_threads(1)
    return Pins(mode=mode, variables=variables, isa="ATEN_CPU_CAPABILITY" in variables,
                late=late)


def numerics_in_force() -> dict[str, object]:
    """What this process computes with, read from the libraries themselves: PyTorch's kernel
    capability and thread counts, each loaded BLAS/OpenMP library's threads and kernel
    (threadpoolctl), and the pins in the environment. Imports torch and NumPy."""
    import torch
    from threadpoolctl import threadpool_info

    libraries = sorted(({"api": info.get("internal_api"), "threads": info.get("num_threads"),
                         "architecture": info.get("architecture")}
                        for info in threadpool_info()),
                       key=lambda entry: (str(entry["api"]), str(entry["architecture"])))
    return {
        "mode": numerics_mode(),
        "capability": torch.backends.cpu.get_cpu_capability(),
        "torch_threads": torch.get_num_threads(),
        "torch_interop_threads": torch.get_num_interop_threads(),
        "libraries": libraries,
        "pins": {name: os.environ[name] for name in PIN_VARIABLES if name in os.environ},
    }


def summary_line(in_force: dict[str, object]) -> str:
    """One line of :func:`numerics_in_force` for a stage's log."""
    libraries = ", ".join(f"{entry['api']} {entry['threads']}"
                          + (f" ({entry['architecture']})" if entry["architecture"] else "")
                          for entry in in_force["libraries"])  # type: ignore[union-attr]
    pinned = "ISA pinned" if "ATEN_CPU_CAPABILITY" in in_force["pins"] else "ISA not pinned"  # type: ignore[operator]
    return (f"numerics {in_force['mode']}, {pinned}: ATen capability {in_force['capability']}, "
            f"torch threads {in_force['torch_threads']}, {libraries or 'no BLAS loaded'}")


def bfloat16_warning(flags: frozenset[str] | None = None,
                     environ: dict[str, str] | os._Environ[str] = os.environ) -> str | None:
    """Why bfloat16 training is slow here, in one line, or None where it runs natively: the
    CPU has no native bfloat16, or the ISA pins cap oneDNN at AVX2 (no bfloat16 there)."""
    flags = cpu_flags() if flags is None else flags
    if not native_bfloat16(flags):
        return ("bfloat16 training on a CPU without native bfloat16 (no avx512_bf16/amx_bf16) "
                "is emulated, about 10x slower than float32, and its bytes depend on the CPU")
    if environ.get("ONEDNN_MAX_CPU_ISA") == "AVX2":
        return ("bfloat16 training with the numerics pinned to AVX2 is emulated, about 10x "
                f"slower than float32: set {MODE_VARIABLE}=native for this CPU's native "
                "bfloat16 (its bytes then depend on the CPU)")
    return None
