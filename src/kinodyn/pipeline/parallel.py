"""Process parallelism for the stages: one thread per process (these convolutions are tiny)."""

from __future__ import annotations

import ctypes
import logging
import signal
import sys
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from typing import Any, TypeVar

from kinodyn.pipeline.stage import setup_logging

T = TypeVar("T")
PR_SET_PDEATHSIG = 1


def _init_worker() -> None:
    """Log like the parent, and die with it: a killed stage leaves no worker writing on."""
    setup_logging()
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
        except OSError:  # no glibc: workers then outlive a killed parent
            logging.getLogger(__name__).warning("could not tie workers to the parent process")


def parallel_map(function: Callable[..., T], jobs: list[tuple[Any, ...]], workers: int) -> list[T]:
    """``[function(*job) for job in jobs]`` in ``workers`` spawned processes, results in order.

    ``workers <= 1`` runs in this process. Spawned (not forked) workers start clean of the
    parent's torch thread pools.
    """
    if workers <= 1:
        return [function(*job) for job in jobs]
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"),
                             initializer=_init_worker) as pool:
        futures = [pool.submit(function, *job) for job in jobs]
        return [future.result() for future in futures]
