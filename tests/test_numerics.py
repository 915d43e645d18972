"""The pinned numerics: which pins apply where, that a stage process and a fresh tool process
really compute with them, that our fingerprint is the shared reference's, and how two runs'
numerics records are compared."""

from __future__ import annotations

import os
import platform
import re
import subprocess
import sys

import pytest
from conftest import KINODYN, PROJECT_ROOT

from kinodyn.errors import ConfigError
from kinodyn.numerics import (
    PIN_VARIABLES,
    THREAD_PINS,
    bfloat16_warning,
    cpu_flags,
    isa_pins,
    wanted_pins,
    x86_avx2,
)
from kinodyn.numerics.record import ACROSS_NUMERICS, metrics_beyond, numerics_differences
from kinodyn.tools.diff import numerics_tolerance

REFERENCE = PROJECT_ROOT.parent / "shared" / "numerics" / "reference.txt"
AVX2 = frozenset({"sse4_2", "avx", "avx2", "fma"})
ON_X86_AVX2 = pytest.mark.skipif(not x86_avx2(platform.machine(), cpu_flags()),
                                 reason="the ISA pins apply on x86-64 CPUs with AVX2 only")


def test_an_x86_cpu_with_avx2_gets_every_libraries_avx2_path():
    assert isa_pins("x86_64", AVX2 | {"avx512f", "avx512_bf16"}) == {
        "ATEN_CPU_CAPABILITY": "avx2",
        "ONEDNN_MAX_CPU_ISA": "AVX2",
        "MKL_CBWR": "AVX2,STRICT",
        "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",
        "OPENBLAS_CORETYPE": "Haswell",
        "ARROW_USER_SIMD_LEVEL": "AVX2",
    }


@pytest.mark.parametrize(("machine", "flags"), [
    ("aarch64", frozenset({"fp", "asimd"})),  # arm64: no AVX2 to pin to
    ("x86_64", frozenset({"sse4_2", "avx"})),  # an x86-64 CPU without AVX2
    ("x86_64", frozenset({"avx2"})),  # AVX2 without FMA: PyTorch's AVX2 kernels need both
])
def test_where_the_isa_pins_cannot_apply_none_are_set(machine: str, flags: frozenset[str]):
    assert isa_pins(machine, flags) == {}


def test_native_mode_keeps_one_thread_per_library_and_drops_the_isa_pins():
    assert wanted_pins({"KINODYN_NUMERICS": "native"}) == THREAD_PINS == {
        "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
        "NUMEXPR_NUM_THREADS": "1", "VECLIB_MAXIMUM_THREADS": "1"}
    with pytest.raises(ValueError, match="KINODYN_NUMERICS='fast': expected one of pinned, "
                                         "native"):
        wanted_pins({"KINODYN_NUMERICS": "fast"})


def test_bfloat16_says_in_one_line_why_it_is_slow_and_nothing_where_it_is_native():
    assert bfloat16_warning(AVX2, {}) == (
        "bfloat16 training on a CPU without native bfloat16 (no avx512_bf16/amx_bf16) is "
        "emulated, about 10x slower than float32, and its bytes depend on the CPU")
    native = AVX2 | {"avx512f", "avx512_bf16"}
    assert "set KINODYN_NUMERICS=native" in bfloat16_warning(native,
                                                              {"ONEDNN_MAX_CPU_ISA": "AVX2"})
    assert bfloat16_warning(native, {}) is None


def unpinned_environment() -> dict[str, str]:
    """This environment without any pin (as a user's shell is), the project importable."""
    env = {k: v for k, v in os.environ.items() if k not in PIN_VARIABLES
           and k != "KINODYN_NUMERICS"}
    env["PYTHONPATH"] = os.pathsep.join([str(PROJECT_ROOT / "src"), str(PROJECT_ROOT)])
    return env


@ON_X86_AVX2
def test_a_stage_process_runs_with_the_pins():
    """``python -m stages.train`` as DVC starts it, from a shell without the pins: the libraries
    themselves report AVX2 kernels and one thread each."""
    result = subprocess.run([sys.executable, "-m", "stages.train", "--help"], cwd=PROJECT_ROOT,
                            env=unpinned_environment(), capture_output=True, text=True,
                            check=True)
    line = re.search(r"INFO (numerics .*)", result.stderr)
    assert line is not None, result.stderr
    assert line.group(1) == ("numerics pinned, ISA pinned: ATen capability AVX2, torch threads "
                             "1, openblas 1 (Haswell), openmp 1")


@ON_X86_AVX2
def test_a_fresh_tool_process_computes_the_shared_reference_fingerprint():
    """``kinodyn fingerprint`` from an unpinned shell prints the ``--pinned``
    lines of ``../shared/numerics/reference.txt`` (measured on an AVX2-only CPU)."""
    if not REFERENCE.is_file():
        pytest.skip(f"no reference at {REFERENCE}")
    text = REFERENCE.read_text()
    versions = re.search(r"torch (\S+), numpy (\S+)", text)
    import numpy
    import torch

    assert versions is not None
    if (torch.__version__, numpy.__version__) != versions.groups():
        pytest.skip(f"the reference is for torch {versions.group(1)}, numpy {versions.group(2)}")
    pinned = text.split("# --pinned:", 1)[1]
    expected = re.findall(r"^([0-9a-f]{16}  .+)$", pinned, flags=re.MULTILINE)
    result = subprocess.run([KINODYN, "fingerprint"],
                            cwd=PROJECT_ROOT, env=unpinned_environment(), capture_output=True,
                            text=True, check=True)
    printed = re.findall(r"INFO ([0-9a-f]{16}  .+)$", result.stderr, flags=re.MULTILINE)
    assert printed == expected == [
        "389a08c53c3d0279  cnn float32, 20 Adam steps",
        "ce71ba06d7ada588  convlstm float32, 8 Adam steps",
        "99a789f76c035d2e  torch float32 matmul",
        "4714c2260223796a  numpy ufuncs exp/log/tanh/sin",
        "9ba997819adac726  numpy float64 matmul"]


def record(cnn: str = "389a", cpu: str = "AMD EPYC", capability: str = "AVX2",
           torch: str = "2.13.0+cpu", precisions: tuple[str, ...] = ("float32",)) -> dict:
    return {"cpu": {"model": cpu}, "capability": capability, "packages": {"torch": torch},
            "precisions": list(precisions), "fingerprint": {"cnn": cnn}}


def test_equal_numerics_have_no_difference_even_on_another_cpu_model():
    assert numerics_differences(record(), record(cpu="Intel Xeon Platinum 8480")) == []


def test_each_difference_is_named():
    assert numerics_differences(record(), record(cnn="ffff", capability="AVX512",
                                                 torch="2.14.0+cpu")) == [
        "fingerprint 'cnn' 389a -> ffff", "capability AVX2 -> AVX512",
        "torch 2.13.0+cpu -> 2.14.0+cpu"]


def test_bfloat16_bytes_belong_to_their_cpu():
    bf16 = ("bfloat16", "float32")
    assert numerics_differences(record(precisions=bf16), record(precisions=bf16)) == []
    assert numerics_differences(record(precisions=bf16), record(cpu="Intel", precisions=bf16)) \
        == ["bfloat16 training on CPU 'AMD EPYC' -> 'Intel'"]


def test_a_run_without_a_record_is_compared_byte_for_byte():
    assert numerics_differences(None, record()) == []
    assert numerics_differences(record(), None) == []


def test_metrics_beyond_the_tolerance():
    old = {"f1": {"c0": 0.58, "c1": 0.83}, "n": 12, "ok": True, "name": "p", "nan": float("nan")}
    new = {"f1": {"c0": 0.61, "c1": 0.83}, "n": 12, "ok": False, "name": "q", "nan": float("nan"),
           "new": 1}
    assert metrics_beyond(old, new, 0.05) == ["new None -> 1.0"]
    assert metrics_beyond(old, new, 0.01) == ["f1.c0 0.58 -> 0.61", "new None -> 1.0"]


def test_the_pins_are_set_in_this_test_process():
    """conftest imports kinodyn first, so the test workers (and what they spawn) are pinned."""
    assert {name: os.environ.get(name) for name in wanted_pins()} == wanted_pins()


def test_the_numerics_tolerance_is_a_number_of_at_least_zero():
    assert numerics_tolerance({"diff": {"tolerance": 0.0, "numerics_tolerance": 0.1}}) == 0.1
    for bad in ({"diff": {"tolerance": 0.0}}, {"diff": {"numerics_tolerance": -0.1}},
                {"diff": {"numerics_tolerance": "0.1"}}):
        with pytest.raises(ConfigError, match="diff.numerics_tolerance must be a number >= 0"):
            numerics_tolerance(bad)


def test_across_numerics_only_the_seed_mean_f1_scores_are_compared():
    old = {"scores": {"p": {"test_f1_1": {"mean": 0.58, "std": 0.02},
                            "test_confusion_per_seed": [{"TN": 595}]}}}
    new = {"scores": {"p": {"test_f1_1": {"mean": 0.61, "std": 0.01},
                            "test_confusion_per_seed": [{"TN": 442}]}}}
    assert metrics_beyond(old, new, 0.1, ACROSS_NUMERICS) == []
    assert metrics_beyond(old, new, 0.02, ACROSS_NUMERICS) == [
        "scores.p.test_f1_1.mean 0.58 -> 0.61"]
